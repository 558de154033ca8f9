//! Movement primitives (stage `[primitive]`): encode a reference pattern so
//! the robot can play it back, scale and restart it.
//!
//! (Owned by the movement-primitives work; the trait is defined there.)

use crate::registry::StageListing;

/// Listings of the stages declared in this module.
pub fn listings() -> Vec<StageListing> {
    Vec::new()
}
