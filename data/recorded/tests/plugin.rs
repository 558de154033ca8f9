//! The `recorded` plugin through the registry, as a recipe builds it.

use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::plugin::{BuildContext, DataSource, TrialFormat};
use taskframe_core::registry::Registry;
use taskframe_core::RecipeError;

use crate::common::*;

fn build(recipe_dir: &std::path::Path, text: &str) -> Result<Box<dyn DataSource>, RecipeError> {
    let file = recipe_dir.join("recipe.toml");
    let params = PluginParams {
        table_path: vec!["data".into()],
        source: Some(RecipeSource::new(&file, text)),
        table: toml::Table::new(),
    };
    let ctx = BuildContext {
        recipe_dir: recipe_dir.to_path_buf(),
        recipe_file: file,
    };
    Registry::<dyn DataSource>::get().build("recorded", &params, &ctx)
}

#[test]
fn plugins_constant_is_registered() {
    let data = Registry::<dyn DataSource>::get().names();
    let formats = Registry::<dyn TrialFormat>::get().names();
    for (table, name) in taskframe_data_recorded::PLUGINS {
        let names = match *table {
            "data" => &data,
            "format" => &formats,
            other => panic!("unexpected table {other}"),
        };
        assert!(names.contains(name), "[{table}] {name} not in {names:?}");
    }
    assert_eq!(
        taskframe_data_recorded::PLUGINS,
        [("data", "recorded"), ("format", "csv")]
    );
}

/// The `csv` trial format (`taskframe convert --to csv`) recognises a CSV
/// trial and not a bag trial, and reads a trial as the data source does.
#[test]
fn the_csv_format_recognises_csv_trials_and_reads_them() {
    let f = taskframe_core::registry::build_format("csv").unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/data");
    assert!(f.recognises(&root.join("wiping/low")));
    assert!(!f.recognises(&root.join("wiping-bag/low")));
    assert!(!f.recognises(&root.join("no-such-trial")));
    let t = f.read(&root.join("wiping/low"), "low").unwrap();
    let want = taskframe_data_recorded::read_trial(&root.join("wiping/low"), "low").unwrap();
    assert_eq!(t.motion.t, want.motion.t);
    assert_eq!(t.force.columns, want.force.columns);
}

#[test]
fn loads_trials_relative_to_recipe_with_names_as_written() {
    let root = tempfile::tempdir().unwrap();
    for (sub, fz) in [("sub/low", "-1"), ("high", "-7")] {
        let d = root.path().join(sub);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("trial.toml"), MANIFEST).unwrap();
        std::fs::write(d.join("motion.csv"), MOTION).unwrap();
        std::fs::write(
            d.join("force.csv"),
            FORCE.replace("-1\n", &format!("{fz}\n")),
        )
        .unwrap();
        std::fs::write(d.join("emg.csv"), EMG).unwrap();
    }
    let src = build(
        root.path(),
        "name = \"r\"\n[data]\nplugin = \"recorded\"\ntrials = [\"sub/low\", \"./high\"]\n",
    );
    // "./high" does not exist as written? It does: ./high resolves to high.
    let trials = src.unwrap().load().unwrap();
    assert_eq!(trials.len(), 2);
    // A trial's name is its directory's last component (issue #13).
    assert_eq!(trials[0].name, "low");
    assert_eq!(trials[1].name, "high");
    assert_eq!(trials[0].force.columns[2][0], -1.0);
    assert_eq!(trials[1].force.columns[2][0], -7.0);
    assert_eq!(trials[1].source, root.path().join("./high"));
}

#[test]
fn errors_of_a_trial_in_the_list_name_its_file() {
    let root = tempfile::tempdir().unwrap();
    let d = root.path().join("a");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("trial.toml"), "").unwrap();
    std::fs::write(d.join("motion.csv"), MOTION).unwrap();
    std::fs::write(d.join("force.csv"), "t,fx,fy,fz\n0,0,0,0\n1,0,inf,0\n").unwrap();
    let src = build(
        root.path(),
        "[data]\nplugin = \"recorded\"\ntrials = [\"a\", \"b\"]\n",
    )
    .unwrap();
    let e = data_err(src.load().unwrap_err());
    // trial `a` comes first in the list: its error is the one reported.
    assert_at(&e, "force.csv", Some(3), Some("fy"), "not a finite number");
}

#[test]
fn recipe_errors_have_lines() {
    let root = tempfile::tempdir().unwrap();
    let e = build(
        root.path(),
        "[data]\nplugin = \"recorded\"\ntrails = [\"a\"]\n",
    )
    .err()
    .unwrap();
    assert_eq!(e.problems[0].location.line, Some(3), "{e}");
    assert!(e.to_string().contains("trails"), "{e}");

    let e = build(
        root.path(),
        "[data]\nplugin = \"recorded\"\ntrials = \"a\"\n",
    )
    .err()
    .unwrap();
    assert_eq!(e.problems[0].location.line, Some(3), "{e}");
    // The message names the key and the value, and shows the list form.
    assert!(
        e.to_string().contains("`trials = \"a\"` is a string"),
        "{e}"
    );
    assert!(e.to_string().contains("trials = [\"a\"]"), "{e}");

    // Two directories with the same last component: one name, an error.
    let e = build(
        root.path(),
        "[data]\nplugin = \"recorded\"\ntrials = [\"x/low\", \"y/low\"]\n",
    )
    .err()
    .unwrap();
    assert_eq!(e.problems[0].location.line, Some(3), "{e}");
    assert!(
        e.to_string()
            .contains("`x/low` and `y/low` both have the name `low`"),
        "{e}"
    );

    let e = build(root.path(), "[data]\nplugin = \"recorded\"\n")
        .err()
        .unwrap();
    assert!(e.to_string().contains("at least one trial"), "{e}");

    let e = build(
        root.path(),
        "[data]\nplugin = \"recorded\"\ntrials = [\"a\", \"a\"]\n",
    )
    .err()
    .unwrap();
    assert_eq!(e.problems[0].location.line, Some(3), "{e}");
    assert!(e.to_string().contains("listed twice"), "{e}");
}

#[test]
fn recipe_bias_errors_have_lines() {
    let root = tempfile::tempdir().unwrap();
    for (bias, what) in [
        ("{ window = [1.0, 0.5] }", "t0 < t1"),
        ("{ window = [1.0] }", "1 values"),
        ("{ offsets = [1.0, 2.0] }", "2 values"),
        ("{ window = [0.0, 1.0], offsets = [0, 0, 0] }", "not both"),
        ("{ }", "expected `bias"),
        ("{ windw = [0.0, 1.0] }", "windw"),
    ] {
        let text = format!("[data]\nplugin = \"recorded\"\ntrials = [\"a\"]\nbias = {bias}\n");
        let e = build(root.path(), &text).err().unwrap();
        assert_eq!(e.problems[0].location.line, Some(4), "{bias}: {e}");
        assert!(e.to_string().contains(what), "{bias}: {e}");
    }
}

#[test]
fn recipe_bias_applies_and_its_load_errors_name_the_recipe_line() {
    let root = tempfile::tempdir().unwrap();
    let d = root.path().join("a");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("trial.toml"), "[bias]\noffsets = [9, 9, 9]\n").unwrap();
    std::fs::write(d.join("motion.csv"), MOTION).unwrap();
    std::fs::write(d.join("force.csv"), FORCE).unwrap();
    // The recipe's offsets replace the manifest's.
    let src = build(
        root.path(),
        "[data]\nplugin = \"recorded\"\ntrials = [\"a\"]\nbias = { offsets = [0.0, 0.0, -1.0] }\n",
    )
    .unwrap();
    let t = src.load().unwrap();
    assert_eq!(t[0].force.columns[2], [0.0, -1.0, -2.0]);
    // A window with no force sample: a data error at the recipe's line.
    let src = build(
        root.path(),
        "[data]\nplugin = \"recorded\"\ntrials = [\"a\"]\nbias = { window = [5.0, 6.0] }\n",
    )
    .unwrap();
    let e = data_err(src.load().unwrap_err());
    assert_at(
        &e,
        "recipe.toml",
        Some(4),
        Some("data.bias"),
        "no sample of",
    );
}
