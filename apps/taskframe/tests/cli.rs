//! End-to-end tests of the `taskframe` binary: recipe errors give a non-zero
//! exit, a message naming the file and line or key, no panic and no output.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_taskframe"))
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    bin().args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A failed command: non-zero exit, no panic, nothing on stdout.
fn assert_clean_failure(o: &Output) -> String {
    let err = stderr(o);
    assert!(
        !o.status.success(),
        "expected failure, got success; stderr: {err}"
    );
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        o.stdout.is_empty(),
        "stdout not empty: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(err.starts_with("error: "), "{err}");
    err
}

#[test]
fn unknown_plugin_lists_the_registered_ones() {
    let d = tempfile::tempdir().unwrap();
    let r = write(
        d.path(),
        "r.toml",
        "[data]\nplugin = \"recorded\"\ntrials = []\n\n[segmenter]\nplugin = \"mnual\"\n",
    );
    let o = run(&["analyze".as_ref(), r.as_os_str(), "--json".as_ref()]);
    let err = assert_clean_failure(&o);
    assert!(err.contains("r.toml:6"), "{err}");
    assert!(err.contains("segmenter.plugin"), "{err}");
    assert!(
        err.contains("unknown segmenter plugin `mnual`; registered: "),
        "{err}"
    );
    assert!(err.contains("manual"), "{err}");
    assert!(err.contains("did you mean `manual`?"), "{err}");
}

#[test]
fn unknown_key_names_key_table_and_line() {
    let d = tempfile::tempdir().unwrap();
    let r = write(
        d.path(),
        "r.toml",
        "[data]\nplugin = \"recorded\"\ntrials = []\n\n[segmenter]\nplugin = \"manual\"\nwindow = 3\n",
    );
    let o = run(&["analyze".as_ref(), r.as_os_str()]);
    let err = assert_clean_failure(&o);
    assert!(err.contains("r.toml:7"), "{err}");
    assert!(err.contains("`segmenter`"), "{err}");
    assert!(err.contains("unknown field `window`"), "{err}");
}

#[test]
fn wrong_type_says_what_is_allowed() {
    let d = tempfile::tempdir().unwrap();
    let r = write(
        d.path(),
        "r.toml",
        "[data]\nplugin = \"recorded\"\ntrials = []\n[stiffness]\nk_const = [1.0, 2.0]\n",
    );
    let o = run(&["analyze".as_ref(), r.as_os_str()]);
    let err = assert_clean_failure(&o);
    assert!(err.contains("r.toml:5"), "{err}");
    assert!(
        err.contains("expected") || err.contains("invalid length"),
        "{err}"
    );
}

#[test]
fn every_problem_is_reported_at_once() {
    let d = tempfile::tempdir().unwrap();
    let r = write(
        d.path(),
        "r.toml",
        "[data]\nplugin = \"nosuch\"\n\n[segmenter]\nplugin = \"manual\"\nbogus = 1\n\n[derivation]\nplugin = \"peternel2018\"\n",
    );
    let o = run(&["analyze".as_ref(), r.as_os_str()]);
    let err = assert_clean_failure(&o);
    assert!(err.contains("recipe has 3 errors"), "{err}");
    assert!(err.contains("r.toml:2"), "{err}");
    assert!(err.contains("r.toml:6"), "{err}");
    assert!(err.contains("r.toml:9"), "{err}");
}

#[test]
fn missing_recipe_file_is_named() {
    let o = run(&["analyze".as_ref(), "/nonexistent/recipe.toml".as_ref()]);
    let err = assert_clean_failure(&o);
    assert!(err.contains("/nonexistent/recipe.toml"), "{err}");
}

#[test]
fn failed_simulate_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let r = write(d.path(), "r.toml", "[data]\nplugin = \"nosuch\"\n");
    let out = d.path().join("out");
    let o = run(&[
        "simulate".as_ref(),
        r.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_clean_failure(&o);
    assert!(!out.exists());
    let entries: Vec<_> = std::fs::read_dir(d.path()).unwrap().collect();
    assert_eq!(entries.len(), 1, "only the recipe may remain: {entries:?}");
}

#[test]
fn plugins_lists_every_stage() {
    let o = run(&["plugins".as_ref()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    for stage in ["[data]", "[segmenter]", "[derivation]", "[dynamics]"] {
        assert!(text.contains(stage), "{text}");
    }
    assert!(text.contains("manual"), "{text}");
}

#[test]
fn usage_error_exits_with_two() {
    let o = run(&["analyze".as_ref()]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn plugin_reference_page_is_generated_from_the_registry() {
    // docs/plugins.md is `taskframe plugins --markdown`; regenerate it with
    //   cargo run -p taskframe -- plugins --markdown > docs/plugins.md
    let o = run(&["plugins".as_ref(), "--markdown".as_ref()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let generated = String::from_utf8(o.stdout).unwrap();
    let committed = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/plugins.md"))
        .unwrap()
        .replace("\r\n", "\n");
    assert!(
        generated == committed,
        "docs/plugins.md is out of date: regenerate it with `cargo run -p taskframe -- plugins --markdown > docs/plugins.md`"
    );
}
