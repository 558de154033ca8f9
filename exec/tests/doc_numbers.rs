//! Every figure that docs/derivation.md, docs/user-guide.md and
//! docs/simulated-demonstrator.md quote from the example analyses is
//! recomputed here and must appear in the doc as written (whitespace
//! normalised), so the docs cannot drift from the build (issue 17).

use std::collections::BTreeMap;

use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline::{self, Analysis};
use taskframe_core::strategy::Reference;
use taskframe_core::{Axis, Recipe};
use taskframe_plugins as _;

fn analysis(task: &str, seed: Option<u64>) -> Analysis {
    let path = format!("{}/../examples/{task}.toml", env!("CARGO_MANIFEST_DIR"));
    let mut text = std::fs::read_to_string(&path).unwrap();
    if let Some(s) = seed {
        text = text
            .replacen("seed = 7\n", &format!("seed = {s}\n"), 1)
            .replacen("repetitions = 10\n", "repetitions = 8\n", 1);
    }
    pipeline::analyze(&Recipe::parse(RecipeSource::new(path, text)).unwrap()).unwrap()
}

fn doc(name: &str) -> String {
    let path = format!("{}/../docs/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Metric `m` of `axis`.
fn m(a: &Analysis, axis: Axis, name: &str) -> f64 {
    a.strategy.axes[&axis]
        .metrics
        .get(name)
        .unwrap_or_else(|| panic!("{axis} {name}"))
        .value
}

fn per_trial(a: &Analysis, axis: Axis) -> (f64, Vec<f64>) {
    match &a.strategy.axes[&axis].reference {
        Reference::Offset { offset, per_trial } => (*offset, per_trial.clone()),
        _ => panic!("{axis} is not an offset"),
    }
}

/// "−16.63" for −16.628.
fn neg(v: f64, d: usize) -> String {
    format!("{:.*}", d, v).replace('-', "−")
}

#[test]
fn the_figures_quoted_in_the_docs_are_the_current_output() {
    let w = analysis("wiping", None);
    let s = analysis("sawing", None);
    let d = analysis("drilling", None);
    let (x, y, z) = (Axis::X, Axis::Y, Axis::Z);
    let (w_off, w_tr) = per_trial(&w, z);
    let (_, s_tr) = per_trial(&s, z);
    let w_s = w.strategy.stiffness.s.unwrap();
    let k = |f: f64| 400.0 + 40.0 * f.abs();
    let s_cand = &s.strategy.stiffness.candidates;
    let mut checks: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    checks.insert(
        "derivation.md",
        vec![
            format!("q_m {:.2} / {:.2}", m(&w, x, "q_m"), m(&w, y, "q_m")),
            format!("f1 {:.2}, f2 {:.2};", m(&w, z, "f1"), m(&w, z, "f2")),
            format!("{} / {} N per trial", neg(w_tr[0], 2), neg(w_tr[1], 2)),
            format!(
                "s = {w_s:.2}, K_x = K_y = {:.0} / {:.0} N/m",
                k(w_tr[0]),
                k(w_tr[1])
            ),
            format!("x position (q_k {:.2})", m(&s, x, "q_k")),
            format!(
                "(w_force {:.2}, w_pos {:.2})",
                m(&s, y, "w_force"),
                m(&s, y, "w_pos")
            ),
            format!(
                "s_z = {:.2} chosen over s_y = {:.2}",
                s_cand[&z], s_cand[&y]
            ),
            format!(
                "(f1 {:.2} > 2, f2 {:.3} < 0.1, w_force {:.2}, w_pos {:.2})",
                m(&d, x, "f1"),
                m(&d, x, "f2"),
                m(&d, x, "w_force"),
                m(&d, x, "w_pos")
            ),
        ],
    );
    let mean_duration = w.phase.mean_duration;
    checks.insert(
        "user-guide.md",
        vec![
            format!("\"mean_duration_s\": {mean_duration:.2} }}"),
            format!(
                "\"f1\": {:.2}, \"f2\": {:.3}, \"w_pos\": {:.1}, \"w_force\": {:.1},",
                m(&w, x, "f1"),
                m(&w, x, "f2"),
                m(&w, x, "w_pos"),
                m(&w, x, "w_force")
            ),
            format!(
                "\"q_k\": {:.2}, \"q_b\": {:.2}, \"q_m\": {:.2},",
                m(&w, x, "q_k"),
                m(&w, x, "q_b"),
                m(&w, x, "q_m")
            ),
            format!(
                "\"margins\": {{ \"f1\": {:.2}, ..., \"q_m\": {:.2} }}",
                m(&w, x, "f1") - 2.0,
                0.3 - m(&w, x, "q_m")
            ),
            format!("\"duration_s\": {mean_duration:.2}, \"values\""),
            format!("q_m = {:.3} < 0.3", m(&w, x, "q_m")),
            format!(
                "\"offset\": {w_off:.2}, \"per_trial\": [{:.2}, {:.2}]",
                w_tr[0], w_tr[1]
            ),
            format!("\"s\": {w_s:.2}, \"candidates\": {{ \"z\": {w_s:.2} }}"),
            format!(
                "\"force_reference\": {:.2}, \"k\": [{:.1}, {:.1}, 400,",
                -w_tr[0],
                k(w_tr[0]),
                k(w_tr[0])
            ),
        ],
    );
    // Over 20 seeds (1000–1019) with 8 repetitions per trial, as the
    // robustness test of data/simulated: mean s_z, and how often the
    // closest-to-1 rule couples sawing to y.
    let mut mean_s = Vec::new();
    let mut sawing_y = 0;
    for task in ["wiping", "sawing"] {
        let mut sum = 0.0;
        for seed in 1000..1020 {
            let a = analysis(task, Some(seed));
            sum += a.strategy.stiffness.candidates[&z];
            if task == "sawing" && a.strategy.stiffness.variable == Some(y) {
                sawing_y += 1;
            }
        }
        mean_s.push(sum / 20.0);
    }
    checks.insert(
        "simulated-demonstrator.md",
        vec![
            format!("({:.3} vs 1.44; {:.3} vs 0.90)", mean_s[0], mean_s[1]),
            format!("({sawing_y} of 20 seeds,"),
            format!(
                "| wiping | z | force_offset, condition 1 | f1 {:.2}, f2 {:.2}; per trial {}, {} N |",
                m(&w, z, "f1"),
                m(&w, z, "f2"),
                neg(w_tr[0], 2),
                neg(w_tr[1], 2)
            ),
            format!(
                "| wiping | x / y | position, condition 3 | w_x {:.0} / {:.0}, w_F {:.0} / {:.0}, q_m {:.3} / {:.3} |",
                m(&w, x, "w_pos"),
                m(&w, y, "w_pos"),
                m(&w, x, "w_force"),
                m(&w, y, "w_force"),
                m(&w, x, "q_m"),
                m(&w, y, "q_m")
            ),
            format!(
                "| wiping | stiffness | coupled to fz | s {w_s:.3}; K_x,y {:.0} and {:.0} N/m |",
                k(w_tr[0]),
                k(w_tr[1])
            ),
            format!(
                "| sawing | z | force_offset, condition 1 | f1 {:.2}, f2 {:.2}; per trial {}, {} N |",
                m(&s, z, "f1"),
                m(&s, z, "f2"),
                neg(s_tr[0], 2),
                neg(s_tr[1], 2)
            ),
            format!(
                "| sawing | x | position, condition 3 | w_x {:.0}, w_F {:.1}, q_k {:.3} |",
                m(&s, x, "w_pos"),
                m(&s, x, "w_force"),
                m(&s, x, "q_k")
            ),
            format!(
                "| sawing | y | force, condition 2 | w_x {:.2}, w_F {:.1} |",
                m(&s, y, "w_pos"),
                m(&s, y, "w_force")
            ),
            format!(
                "| sawing | stiffness | coupled to fz | s {:.3} |",
                s.strategy.stiffness.s.unwrap()
            ),
            format!(
                "| drilling | x | force, condition 2 | f1 {:.2}, f2 {:.3}, w_F {:.1}, w_x {:.2} |",
                m(&d, x, "f1"),
                m(&d, x, "f2"),
                m(&d, x, "w_force"),
                m(&d, x, "w_pos")
            ),
        ],
    );
    let mut missing = Vec::new();
    for (file, snippets) in &checks {
        let text = doc(file);
        for s in snippets {
            if !text.contains(s.as_str()) {
                missing.push(format!("docs/{file}: `{s}`"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "not in the docs as computed now:\n{}",
        missing.join("\n")
    );
}
