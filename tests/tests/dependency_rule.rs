//! The crate-dependency rule (docs/architecture.md, "Crate graph"): a
//! plugin crate (a member that registers plugins) depends, outside
//! `[dev-dependencies]`, only on `taskframe-core`, `taskframe-robot-model`
//! and small libraries that register no plugins and themselves depend only
//! on those; a library that registers no plugins depends on no plugin
//! crate (except the link crate and the FRI emulator, which put plugins
//! together); the binary reaches plugin crates only through the link crate
//! `taskframe-plugins`. From `cargo metadata --no-deps`.

use taskframe_tests::workspace::{Workspace, BINARY};

// ---- TEMPORARY EXCEPTIONS -------------------------------------------------
// Known violations still to be fixed (issue #20). Delete an entry in the
// same commit as the fix (an entry that is no longer needed fails the test
// too); add none.
/// `(plugin crate or library, workspace dependency)` pairs still allowed.
const TEMPORARY_EXCEPTIONS: &[(&str, &str)] = &[];
/// Plugin crates the binary still depends on directly (none: `taskframe
/// record` finds the robot's recorder and `taskframe convert` the trial
/// formats through the registry).
const TEMPORARY_BINARY_EXCEPTIONS: &[&str] = &[];
// ---- END OF TEMPORARY EXCEPTIONS ------------------------------------------

#[test]
fn plugin_crates_depend_only_on_core_the_model_and_small_libraries_and_libraries_on_no_plugin() {
    let ws = Workspace::load();
    let mut found = ws.plugin_dependency_violations();
    found.extend(ws.library_dependency_violations());
    let new: Vec<String> = found
        .iter()
        .filter(|(p, d)| !TEMPORARY_EXCEPTIONS.contains(&(p.as_str(), d.as_str())))
        .map(|(p, d)| format!("{p} depends on {d}"))
        .collect();
    let allowed = ws.allowed_libraries();
    assert!(
        new.is_empty(),
        "plugin crates may depend only on {allowed:?}, and libraries on no plugin crate (outside [dev-dependencies]):\n{}",
        new.join("\n")
    );
    let stale: Vec<String> = TEMPORARY_EXCEPTIONS
        .iter()
        .filter(|(p, d)| !found.iter().any(|(fp, fd)| fp == p && fd == d))
        .map(|(p, d)| format!("({p:?}, {d:?})"))
        .collect();
    assert!(
        stale.is_empty(),
        "fixed, delete from TEMPORARY_EXCEPTIONS: {}",
        stale.join(", ")
    );
}

#[test]
fn the_binary_reaches_plugin_crates_only_through_the_link_crate() {
    let ws = Workspace::load();
    let found = ws.direct_plugin_deps(BINARY);
    let new: Vec<&String> = found
        .iter()
        .filter(|d| !TEMPORARY_BINARY_EXCEPTIONS.contains(&d.as_str()))
        .collect();
    assert!(
        new.is_empty(),
        "the binary ({BINARY}) depends directly on the plugin crates {new:?}: reach them through taskframe-plugins (or move what it needs into a non-plugin library)"
    );
    let stale: Vec<&&str> = TEMPORARY_BINARY_EXCEPTIONS
        .iter()
        .filter(|d| !found.iter().any(|f| f == *d))
        .collect();
    assert!(
        stale.is_empty(),
        "fixed, delete from TEMPORARY_BINARY_EXCEPTIONS: {stale:?}"
    );
}

#[test]
fn the_rule_sees_plugin_crates_and_what_they_may_use() {
    // The inputs are what the rule assumes (not an empty workspace that
    // passes by itself).
    let ws = Workspace::load();
    let plugins: Vec<&str> = ws.plugin_crates().iter().map(|p| p.name.as_str()).collect();
    for must in [
        "taskframe-friction",
        "taskframe-segmenter-dtw",
        "taskframe-robot-sim",
    ] {
        assert!(
            plugins.contains(&must),
            "{must} not a plugin crate: {plugins:?}"
        );
    }
    for not in [
        "taskframe-core",
        "taskframe-robot-model",
        "taskframe-plugins",
        "taskframe",
    ] {
        assert!(!plugins.contains(&not), "{not} is not a plugin crate");
    }
    let allowed = ws.allowed_libraries();
    assert!(allowed.contains("taskframe-core") && allowed.contains("taskframe-robot-model"));
    assert!(
        !allowed.contains("taskframe-plugins"),
        "the link crate depends on plugins"
    );
    assert!(
        !allowed.contains("taskframe-dynamics"),
        "a plugin crate is never a library here"
    );
}

#[test]
fn a_plugin_crate_on_another_plugin_crate_is_a_violation() {
    // The real workspace plus one synthetic edge: dtw on afo.
    let mut ws = Workspace::load();
    let dtw = ws
        .packages
        .iter_mut()
        .find(|p| p.name == "taskframe-segmenter-dtw")
        .unwrap();
    dtw.deps.push(taskframe_tests::workspace::Dep {
        name: "taskframe-segmenter-afo".into(),
        kind: taskframe_tests::workspace::DepKind::Normal,
    });
    assert!(ws.plugin_dependency_violations().contains(&(
        "taskframe-segmenter-dtw".to_string(),
        "taskframe-segmenter-afo".to_string()
    )));
    // As a dev-dependency it is allowed (tests may link anything).
    let dtw = ws
        .packages
        .iter_mut()
        .find(|p| p.name == "taskframe-segmenter-dtw")
        .unwrap();
    dtw.deps.last_mut().unwrap().kind = taskframe_tests::workspace::DepKind::Dev;
    assert!(!ws
        .plugin_dependency_violations()
        .iter()
        .any(|(p, d)| p == "taskframe-segmenter-dtw" && d == "taskframe-segmenter-afo"));
}

#[test]
fn a_library_on_a_plugin_crate_is_a_violation_unless_it_assembles_plugins() {
    let mut ws = Workspace::load();
    for name in ["taskframe-exec", "taskframe-plugins"] {
        let p = ws.packages.iter_mut().find(|p| p.name == name).unwrap();
        p.deps.push(taskframe_tests::workspace::Dep {
            name: "taskframe-dynamics".into(),
            kind: taskframe_tests::workspace::DepKind::Normal,
        });
    }
    let v = ws.library_dependency_violations();
    assert!(v.contains(&(
        "taskframe-exec".to_string(),
        "taskframe-dynamics".to_string()
    )));
    assert!(!v.iter().any(|(p, _)| p == "taskframe-plugins"), "{v:?}");
}
