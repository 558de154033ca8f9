//! Sections within the period (issue #18): the change-point search on
//! synthetic phase data with known change points, its bad inputs, and
//! `sections = false` leaving the paper's result unchanged.

#[allow(dead_code)] // the shared helpers: this file uses a few
use crate::support;

use support::{noise, phase_set, Columns, Signal, TrialSpec};
use taskframe_authority::sections::{
    arc_points, optimal_circular_partition, optimal_partition, robustness, Grid,
};
use taskframe_authority::{Peternel2017, Peternel2017Params};
use taskframe_core::plugin::{Derivation, StiffnessParams};
use taskframe_core::strategy::{ControllerKind, Reference, Strategy};
use taskframe_core::{Axis, PhaseSet};
use taskframe_dynamics as _;
use taskframe_friction as _;

/// Smooth step from 0 to 1 around `at` over ±`w` (cosine ramp).
fn ramp(phi: f64, at: f64, w: f64) -> f64 {
    if phi <= at - w {
        0.0
    } else if phi >= at + w {
        1.0
    } else {
        0.5 - 0.5 * (std::f64::consts::PI * (phi - at + w) / (2.0 * w)).cos()
    }
}

/// Lift-wiping on the phase grid: pressing (z on the surface, fz a force
/// offset per trial, friction in x) over [0, `c`], lifted (z rises `lift`
/// and comes back, no force) over [`c`, 1]; x goes out over [0, c] and
/// back over [c, 1].
fn lift_wiping(c: f64, lift: f64) -> PhaseSet {
    let trials = [
        TrialSpec {
            name: "low",
            segments: 10,
            emg: None,
        },
        TrialSpec {
            name: "high",
            segments: 10,
            emg: None,
        },
    ];
    let level = [12.0, 20.0];
    let press = move |phi: f64| 1.0 - ramp(phi, c, 0.02);
    let x: Signal = Box::new(move |t, s, phi| {
        let u = if phi <= c {
            phi / c
        } else {
            1.0 - (phi - c) / (1.0 - c)
        };
        0.15 * (0.5 - 0.5 * (std::f64::consts::PI * u).cos()) * (1.0 + 0.02 * noise(t, s, 1))
            + 0.002 * noise(t, s, (phi * 1e4) as u64)
    });
    let z: Signal = Box::new(move |t, s, phi| {
        let up = if phi > c {
            (std::f64::consts::PI * (phi - c) / (1.0 - c)).sin()
        } else {
            0.0
        };
        lift * up * (1.0 + 0.05 * noise(t, s, 2)) + 0.0005 * noise(t, s, 3 + (phi * 1e4) as u64)
    });
    let fz: Signal = Box::new(move |t, s, phi| {
        -press(phi) * level[t] * (1.0 + 0.05 * noise(t, s, 4))
            + 0.3 * noise(t, s, 5 + (phi * 1e4) as u64)
    });
    let fx: Signal = Box::new(move |t, s, phi| {
        -0.2 * press(phi) * level[t] + 0.3 * noise(t, s, 6 + (phi * 1e4) as u64)
    });
    let y: Signal = Box::new(|t, s, phi| 0.001 * noise(t, s, 7 + (phi * 1e4) as u64));
    let fy: Signal = Box::new(|t, s, phi| 0.3 * noise(t, s, 8 + (phi * 1e4) as u64));
    phase_set(
        &trials,
        &Columns {
            duration: 2.0,
            motion: vec![("x", x), ("y", y), ("z", z)],
            force: vec![("fx", fx), ("fy", fy), ("fz", fz)],
        },
    )
}

fn derivation(extra: &str) -> Peternel2017 {
    let text = format!("[derivation]\n{extra}\n");
    let source = taskframe_core::params::RecipeSource::new("t.toml", text.as_str());
    let table: toml::Table = toml::from_str(&text).unwrap();
    let params = taskframe_core::params::PluginParams {
        table_path: vec!["derivation".into()],
        source: Some(source),
        table: table["derivation"].as_table().unwrap().clone(),
    };
    Peternel2017::from_recipe(&params, &Default::default()).unwrap()
}

fn derive(d: &Peternel2017, phase: &PhaseSet) -> Strategy {
    d.derive(phase, &StiffnessParams::default()).unwrap()
}

fn show(s: &Strategy) -> String {
    let mut out = String::new();
    for (a, d) in &s.axes {
        out.push_str(&format!("{a}: {}\n", d.controller));
        for x in &d.sections {
            out.push_str(&format!("   {:?} {} {}\n", x.phase, x.controller, x.reason));
        }
    }
    out
}

fn ax(s: &Strategy, a: Axis) -> &taskframe_core::strategy::AxisDecision {
    &s.axes[&a]
}

/// Sections are in phase order, cover [0, 1] exactly, share their
/// boundaries, each is at least `min_len` intervals, neighbours differ, and
/// each reference is the slice of the whole period's.
fn check_structure(s: &Strategy, phase: &PhaseSet, min_len: usize) {
    let n = phase.points();
    for (a, d) in &s.axes {
        let secs = &d.sections;
        assert!(!secs.is_empty(), "{a}: no sections");
        assert_eq!(secs[0].index[0], 0);
        assert_eq!(secs[0].phase[0], 0.0);
        assert_eq!(secs.last().unwrap().index[1], n - 1);
        assert_eq!(secs.last().unwrap().phase[1], 1.0);
        for w in secs.windows(2) {
            assert_eq!(w[0].index[1], w[1].index[0], "{a}: gap or overlap");
            assert_eq!(w[0].phase[1], w[1].phase[0]);
            assert_ne!(w[0].controller, w[1].controller, "{a}: unmerged neighbours");
        }
        for x in secs {
            let [i, j] = x.index;
            assert!(
                j - i >= min_len,
                "{a}: section {:?} shorter than {min_len}",
                x.index
            );
            assert_eq!(
                x.phase,
                [i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64]
            );
            match &x.reference {
                Reference::Pattern {
                    variable,
                    values,
                    duration_s,
                } => {
                    assert_eq!(values.as_slice(), &phase.var(variable).unwrap().mu[i..=j]);
                    let want = phase.mean_duration * (j - i) as f64 / (n - 1) as f64;
                    assert!((duration_s - want).abs() < 1e-12);
                }
                Reference::Offset { offset, per_trial } => {
                    let f = phase.var(a.force()).unwrap();
                    let m = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
                    assert!((offset - m(&f.mu[i..=j])).abs() < 1e-12);
                    for (t, v) in f.trial_mu.iter().zip(per_trial) {
                        assert!((v - m(&t[i..=j])).abs() < 1e-12);
                    }
                }
                Reference::None => assert_eq!(x.controller, ControllerKind::Free),
            }
            assert!(x.metrics.contains_key("f1") && x.metrics.contains_key("w_pos"));
            assert!(x
                .metrics
                .values()
                .all(|m| !m.value.is_nan() && !m.margin.is_nan()));
        }
    }
}

/// The case: pressing on the way out, lifted on the way back. z is
/// one force offset over the whole period (the paper), and two sections
/// with sections on: a force offset over [0, ~0.52] (contact ends at
/// c + 0.02) and position after; the boundary lands within one candidate
/// step (0.02) of the contact's end.
#[test]
fn lift_wiping_z_splits_where_contact_ends() {
    for c in [0.5, 0.3, 0.65] {
        let phase = lift_wiping(c, 0.03);
        let s = derive(&derivation("sections = true"), &phase);
        check_structure(&s, &phase, 10);
        let z = ax(&s, Axis::Z);
        assert_eq!(z.controller, ControllerKind::ForceOffset, "{}", show(&s));
        let kinds: Vec<ControllerKind> = z.sections.iter().map(|x| x.controller).collect();
        assert_eq!(
            kinds,
            [ControllerKind::ForceOffset, ControllerKind::Position],
            "c = {c}: {}",
            show(&s)
        );
        let b = z.sections[0].phase[1];
        assert!((b - (c + 0.02)).abs() <= 0.03, "c = {c}: boundary {b}");
        // The pressing section's offset is the mean over the slice: the
        // trials' levels (12, 20 N) almost exactly, not the period's mean.
        let Reference::Offset { per_trial, .. } = &z.sections[0].reference else {
            panic!("offset")
        };
        assert!(
            (per_trial[0] + 12.0).abs() < 1.5 && (per_trial[1] + 20.0).abs() < 2.0,
            "{per_trial:?}"
        );
        // y (noise only) is one free section, as over the whole period.
        let y = ax(&s, Axis::Y);
        assert_eq!(y.sections.len(), 1);
        assert_eq!(y.sections[0].controller, y.controller);
        assert_eq!(y.sections[0].metrics, y.metrics);
    }
}

/// A larger penalty than any gain keeps one section per axis, equal to the
/// whole-period decision; `min_section = 1` does the same.
#[test]
fn penalty_and_min_section_bound_the_split() {
    let phase = lift_wiping(0.5, 0.03);
    for extra in [
        "section_penalty = 10.0",
        "min_section = 1.0\nsection_step = 0.05",
    ] {
        let s = derive(&derivation(&format!("sections = true\n{extra}")), &phase);
        for (a, d) in &s.axes {
            assert_eq!(d.sections.len(), 1, "{extra}: {a}: {}", show(&s));
            assert_eq!(d.sections[0].controller, d.controller);
            assert_eq!(d.sections[0].metrics, d.metrics);
        }
    }
    // min_section 0.6 cannot hold two sections: one.
    let s = derive(&derivation("sections = true\nmin_section = 0.6"), &phase);
    assert_eq!(ax(&s, Axis::Z).sections.len(), 1);
}

/// `sections = false` (and no key) is the paper: no sections, and the
/// whole-period decisions are the same with sections on.
#[test]
fn sections_off_is_the_paper_and_on_keeps_the_top_level() {
    let phase = lift_wiping(0.5, 0.03);
    let paper = derive(&support::default_derivation(), &phase);
    let off = derive(&derivation("sections = false"), &phase);
    assert_eq!(paper, off);
    assert!(paper.axes.values().all(|d| d.sections.is_empty()));
    let json = serde_json::to_string(&paper).unwrap();
    assert!(!json.contains("sections"), "{json}");
    let mut on = derive(&derivation("sections = true"), &phase);
    for d in on.axes.values_mut() {
        assert!(!d.sections.is_empty());
        d.sections.clear();
    }
    assert_eq!(on.axes, paper.axes);
    assert_eq!(on.stiffness, paper.stiffness);
}

/// The strategy with sections round-trips through serde (JSON).
#[test]
fn sections_round_trip_through_json() {
    let phase = lift_wiping(0.5, 0.03);
    let s = derive(&derivation("sections = true"), &phase);
    let mut z = ax(&s, Axis::Z).clone();
    let text = serde_json::to_string(&z.sections).unwrap();
    let back: Vec<taskframe_core::strategy::Section> = serde_json::from_str(&text).unwrap();
    // serde_json parses floats to within an ulp (no float_roundtrip).
    assert_eq!(back.len(), z.sections.len());
    for (b, a) in back.iter().zip(&z.sections) {
        assert_eq!(
            (
                b.index,
                b.controller,
                b.decided_by,
                &b.explained_by,
                &b.reason
            ),
            (
                a.index,
                a.controller,
                a.decided_by,
                &a.explained_by,
                &a.reason
            )
        );
        assert_eq!(b.phase, a.phase);
        for (k, m) in &a.metrics {
            assert!(
                (b.metrics[k].value - m.value).abs() <= 1e-12 * m.value.abs(),
                "{k}"
            );
        }
    }
    z.sections = back;
    assert_eq!(
        z.section_at(0.1).unwrap().controller,
        ControllerKind::ForceOffset
    );
    assert_eq!(
        z.section_at(0.9).unwrap().controller,
        ControllerKind::Position
    );
    assert_eq!(
        z.section_at(1.0).unwrap().controller,
        ControllerKind::Position
    );
    assert_eq!(
        z.section_at(1.1).unwrap().controller,
        ControllerKind::ForceOffset
    );
}

/// The exact optimal partition on a score with known change points: a
/// section scores its length where it lies inside one of the true pieces
/// [0, 40], [40, 70], [70, 99] and half its length where it straddles a
/// change, so the optimum is exactly the true pieces; `min_len` and the
/// penalty bound it.
#[test]
fn optimal_partition_finds_known_change_points() {
    let truth = [0usize, 40, 70, 99];
    let inside = |i: usize, j: usize| truth.windows(2).any(|w| w[0] <= i && j <= w[1]);
    let score = |i: usize, j: usize| {
        Ok(if inside(i, j) {
            (j - i) as f64
        } else {
            0.5 * (j - i) as f64
        })
    };
    let cand: Vec<usize> = (0..99).step_by(5).chain([99]).collect();
    assert_eq!(optimal_partition(&cand, 10, 1.0, score).unwrap(), truth);
    // Each change point gains 0.5 × (shorter piece) at most: a penalty of
    // 20 keeps the whole; 12 allows only the split at 40 (gain 0.5 × 40 −
    // the best straddle); min_len 35 forbids [40, 70].
    assert_eq!(optimal_partition(&cand, 10, 100.0, score).unwrap(), [0, 99]);
    let p = optimal_partition(&cand, 35, 1.0, score).unwrap();
    assert!(p.windows(2).all(|w| w[1] - w[0] >= 35), "{p:?}");
    // Change points off the candidate grid land on the nearest candidates.
    let cand: Vec<usize> = (0..99).step_by(4).chain([99]).collect();
    let p = optimal_partition(&cand, 10, 1.0, score).unwrap();
    assert!(p.contains(&40), "{p:?}");
    assert!(p.iter().any(|b| b.abs_diff(70) <= 2), "{p:?}");
    // A score error stops the search.
    let e = optimal_partition(&cand, 10, 1.0, |_, _| {
        Err(taskframe_core::Error::stage("derivation", "boom"))
    });
    assert!(e.is_err());
    // Degenerate grids: a single section.
    assert_eq!(optimal_partition(&[0, 9], 20, 0.0, score).unwrap(), [0, 9]);
}

/// g = 1 − 1/ρ with ρ the nearest threshold's factor; s_th, ends without
/// a flip and zero thresholds impose nothing.
#[test]
fn robustness_is_one_minus_the_inverse_factor() {
    use taskframe_core::strategy::RobustRange;
    let r = |value: f64, lo: f64, hi: f64, flips: bool| RobustRange {
        value,
        lo,
        lo_closed: true,
        hi,
        hi_closed: false,
        below: flips.then(|| "free".to_string()),
        above: flips.then(|| "force".to_string()),
    };
    let mut m = std::collections::BTreeMap::new();
    assert_eq!(robustness(&m), 1.0);
    m.insert("f_th1".to_string(), r(2.0, 0.5, 4.0, true));
    assert!((robustness(&m) - 0.5).abs() < 1e-15);
    m.insert("w_th".to_string(), r(5.0, 4.0, f64::INFINITY, true));
    assert!((robustness(&m) - 0.2).abs() < 1e-15);
    m.insert("s_th".to_string(), r(2.0, 1.9, 2.1, true));
    m.insert("q_th".to_string(), r(0.3, 0.0, 0.31, false));
    m.insert("f_th2".to_string(), r(0.0, 0.0, 0.0, true));
    assert!((robustness(&m) - 0.2).abs() < 1e-15);
    m.insert("w_th".to_string(), r(5.0, 5.0, 6.0, true));
    assert_eq!(robustness(&m), 0.0);
}

/// The sizes of the search on the grid, and a `min_section` too short for it.
#[test]
fn grid_sizes_and_too_short_sections() {
    let g = Grid::new(100, 0.1, 0.02).unwrap();
    assert_eq!((g.min_len, g.step), (10, 2));
    let c = g.candidates();
    assert_eq!((c[0], c[1], *c.last().unwrap()), (0, 2, 99));
    let e = Grid::new(100, 0.01, 0.01).unwrap_err().to_string();
    assert!(
        e.contains("min_section = 0.01") && e.contains("at least 2"),
        "{e}"
    );
    let phase = lift_wiping(0.5, 0.03);
    let e = derivation("sections = true\nmin_section = 0.01\nsection_step = 0.01")
        .derive(&phase, &StiffnessParams::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("min_section = 0.01 spans 0.99"), "{e}");
}

/// Bad keys of `[derivation]` name the key and what is expected.
#[test]
fn bad_section_keys_are_recipe_errors() {
    let err = |extra: &str| {
        let text = format!("[derivation]\n{extra}\n");
        let table: toml::Table = toml::from_str(&text).unwrap();
        let params = taskframe_core::params::PluginParams {
            table_path: vec!["derivation".into()],
            source: Some(taskframe_core::params::RecipeSource::new(
                "t.toml",
                text.as_str(),
            )),
            table: table["derivation"].as_table().unwrap().clone(),
        };
        Peternel2017::from_recipe(&params, &Default::default())
            .err()
            .unwrap_or_else(|| panic!("{extra}: accepted"))
            .to_string()
    };
    for (extra, want) in [
        (
            "min_section = 0.0",
            "min_section = 0: expected a fraction of the period in (0, 1]",
        ),
        ("min_section = 1.5", "min_section = 1.5"),
        ("min_section = nan", "min_section = NaN"),
        ("min_section = -0.1", "min_section = -0.1"),
        (
            "section_step = 0.2",
            "section_step = 0.2: expected a fraction of the period in (0, min_section = 0.1]",
        ),
        ("section_step = 0.0", "section_step = 0"),
        ("section_penalty = -1.0", "section_penalty = -1"),
        ("section_penalty = inf", "section_penalty = inf"),
        (
            "sections = \"yes\"",
            "t.toml:2 (`derivation`): invalid type: string \"yes\", expected a boolean",
        ),
        ("min_sections = 0.1", "min_sections"),
    ] {
        let e = err(extra);
        assert!(e.contains(want), "{extra}: {e}");
        assert!(e.contains("t.toml"), "{extra}: {e}");
    }
    // The line of the key is named.
    let e = err("sections = true\nmin_section = 2.0");
    assert!(e.contains(":3"), "{e}");
    // Defaults are the documented ones.
    let p = Peternel2017Params::default();
    assert!(!p.sections);
    assert_eq!(
        (p.min_section, p.section_step, p.section_penalty),
        (0.1, 0.05, 0.1)
    );
}

/// The periodic search on a score with known arcs, one of them across the
/// period's end: on a period of 100 intervals the true arcs are [30, 80]
/// and [80, 130] (= [80, 100] ∪ [0, 30]); a section scores its length
/// inside one true arc and half its length across a change. The optimum is
/// exactly the true arcs whatever the candidates' origin.
#[test]
fn circular_partition_finds_a_section_across_the_end() {
    let inside = |s: usize, l: usize| {
        let (a, b) = (s, s + l);
        (30 <= a && b <= 80) || (80 <= a && b <= 130) || (a + 100 >= 80 && b + 100 <= 130)
    };
    let score = |s: usize, l: usize| {
        Ok(if inside(s, l) {
            l as f64
        } else {
            0.5 * l as f64
        })
    };
    let cand: Vec<usize> = (0..100).step_by(5).collect();
    let (v, arcs) = optimal_circular_partition(&cand, 100, 10, 1.0, score)
        .unwrap()
        .unwrap();
    assert_eq!(arcs, [(30, 50), (80, 50)]);
    assert!((v - (100.0 - 2.0)).abs() < 1e-9, "{v}");
    // A penalty above the gain: no partition into two or more arcs beats
    // the whole (the caller keeps it); min_len over half the period: none.
    let (v, _) = optimal_circular_partition(&cand, 100, 10, 40.0, score)
        .unwrap()
        .unwrap();
    assert!(v < 0.5 * 100.0);
    assert!(optimal_circular_partition(&cand, 100, 60, 0.0, score)
        .unwrap()
        .is_none());
    // The grid points of an arc across the end skip point 0 (= point N−1).
    assert_eq!(arc_points(97, 4, 99), [97, 98, 99, 1, 2]);
    assert_eq!(arc_points(10, 3, 99), [10, 11, 12, 13]);
}
