//! `taskframe analyze --json` of the recorded example sets
//! (`examples/data/{wiping,sawing,drilling}`: CSV trials read by this
//! crate, EMG envelope, phase set, derivation) byte for byte against the
//! documents the binary printed before the loading and phase work of
//! issue 21 (`tests/golden/analyze_<set>.json`, written by
//! `data/recorded/scripts/golden_analyze.sh`). A faster reader or filter
//! must not move a single bit of the report. Where a change of the report
//! is intended, `TASKFRAME_BLESS=1 cargo test -p taskframe-data-recorded
//! golden` rewrites the files (and the diff shows what moved).

use std::path::Path;

use taskframe_core::{pipeline, report, Recipe};

fn check(set: &str) {
    // Keep the stage crates linked (their `inventory` registrations).
    std::hint::black_box((
        taskframe_data_recorded::PLUGINS,
        taskframe_authority::PLUGINS,
        taskframe_dynamics::PLUGINS,
        taskframe_segmenter_manual::Manual,
    ));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let recipe = root.join(format!("../../examples/data/{set}/recipe.toml"));
    let recipe = Recipe::load(&recipe).expect("example recipe");
    let analysis = pipeline::analyze(&recipe).expect("analysis");
    let doc = report::analysis_json(&analysis);
    // As `taskframe analyze --json` prints it (pretty, then a newline) when
    // run from the workspace root: trial sources relative to it.
    let got = format!("{}\n", serde_json::to_string_pretty(&doc).unwrap())
        .replace(&format!("{}/../../", root.display()), "");
    let golden = root.join(format!("tests/golden/analyze_{set}.json"));
    if std::env::var_os("TASKFRAME_BLESS").is_some() {
        std::fs::write(&golden, &got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&golden).unwrap();
    if got != want {
        let line = got
            .lines()
            .zip(want.lines())
            .position(|(a, b)| a != b)
            .map_or(got.lines().count().min(want.lines().count()), |i| i);
        panic!(
            "analyze --json of examples/data/{set} differs from {} at line {}:\n  got:  {}\n  want: {}",
            golden.display(),
            line + 1,
            got.lines().nth(line).unwrap_or("(end)"),
            want.lines().nth(line).unwrap_or("(end)")
        );
    }
}

#[test]
fn wiping_report_is_bit_identical() {
    check("wiping");
}

#[test]
fn sawing_report_is_bit_identical() {
    check("sawing");
}

#[test]
fn drilling_report_is_bit_identical() {
    check("drilling");
}
