//! Controllers (stage `[controller]`).
//!
//! (Owned by the hybrid-controller work; the trait is defined there.)

use crate::registry::StageListing;

/// Listings of the stages declared in this module.
pub fn listings() -> Vec<StageListing> {
    Vec::new()
}
