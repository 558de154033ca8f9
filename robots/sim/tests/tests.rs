//! Integration tests of the simulated robots and contact environments.

#[path = "suite/environments.rs"]
mod environments;
#[path = "suite/lwr.rs"]
mod lwr;
#[path = "suite/point_mass.rs"]
mod point_mass;
#[path = "suite/realism.rs"]
mod realism;

/// Every plugin in `PLUGINS` is in the registry, once, with documented
/// parameters.
#[test]
fn plugins_are_registered() {
    let listings = taskframe_core::registry::all_listings();
    for (table, name) in taskframe_robot_sim::PLUGINS {
        let l = listings
            .iter()
            .find(|l| l.table == *table)
            .unwrap_or_else(|| panic!("no stage [{table}]"));
        assert!(l.duplicates.is_empty(), "{:?}", l.duplicates);
        let (_, summary, params) = l
            .plugins
            .iter()
            .find(|(n, _, _)| n == name)
            .unwrap_or_else(|| panic!("[{table}] {name} not registered"));
        assert!(!summary.is_empty());
        for p in params.iter() {
            assert!(
                !p.doc.is_empty() && !p.default.is_empty(),
                "{name}.{}",
                p.name
            );
        }
    }
}
