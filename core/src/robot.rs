//! Robot backends (stage `[robot]`) and contact environments.
//!
//! (Owned by the simulated-robot work; the traits are defined there.)

use crate::registry::StageListing;

/// Listings of the stages declared in this module.
pub fn listings() -> Vec<StageListing> {
    Vec::new()
}
