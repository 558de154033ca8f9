//! Every plugin the linked crates declare is in the registry (inventory
//! entries are silently dropped when a crate is not referenced), and no
//! name is registered twice.

use taskframe_core::registry::all_listings;

#[test]
fn every_expected_plugin_is_registered() {
    let listings = all_listings();
    let mut missing = Vec::new();
    for (table, name) in taskframe_plugins::expected() {
        let found = listings
            .iter()
            .any(|l| l.table == table && l.plugins.iter().any(|(n, _, _)| *n == name));
        if !found {
            missing.push(format!("[{table}] {name}"));
        }
    }
    assert!(missing.is_empty(), "not registered: {missing:?}");
    for l in &listings {
        assert!(
            l.duplicates.is_empty(),
            "duplicates in [{}]: {:?}",
            l.table,
            l.duplicates
        );
    }
}

#[test]
fn the_core_pipeline_plugins_are_expected() {
    let e = taskframe_plugins::expected();
    for must in [
        ("data", "recorded"),
        ("data", "simulated"),
        ("segmenter", "manual"),
        ("segmenter", "afo"),
        ("segmenter", "dtw"),
        ("derivation", "peternel2017"),
        ("dynamics", "mass-spring-damper"),
        ("primitive", "dmp"),
    ] {
        assert!(e.contains(&must), "{must:?} not declared");
    }
}
