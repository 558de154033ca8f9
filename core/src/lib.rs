//! taskframe-core: the data types, plugin traits, registry, recipe loading
//! and the analysis pipeline of taskframe.
//!
//! taskframe derives, per task-frame axis, whether a robot must control
//! position, a constant force offset, a force pattern, or leave the axis
//! free, from repeated human demonstrations (Peternel, Rozo, Caldwell and
//! Ajoudani, IEEE RA-L 2(2), 2017). The stages are plugins:
//!
//! `Recipe` → [`plugin::DataSource`] → `Vec<`[`trial::Trial`]`>` →
//! [`plugin::Segmenter`] → [`phase::PhaseSet`] → [`plugin::Derivation`]
//! (using [`plugin::DynamicsModel`]s) → [`strategy::Strategy`] → report.
//!
//! Plugins register a [`registry::PluginEntry`] with `inventory::submit!`;
//! the registry collects them once, sorted by name, and treats a duplicate
//! name as an error.
#![forbid(unsafe_code)]

pub mod axis;
pub mod control;
pub mod error;
pub mod frame;
pub mod output;
pub mod params;
pub mod phase;
pub mod pipeline;
pub mod plugin;
pub mod primitive;
pub mod recipe;
pub mod recorder;
pub mod recording;
pub mod registry;
pub mod report;
pub mod robot;
pub mod segmentation;
pub mod sensor;
pub mod signal;
pub mod strategy;
pub mod trial;
pub mod warning;

pub use axis::Axis;
pub use error::{Error, Location, RecipeError, Result};
pub use inventory;
pub use phase::{PhaseSet, Segment};
pub use recipe::Recipe;
pub use trial::Trial;

/// Listings of the stages declared outside `registry` (primitive,
/// controller, robot, …), appended to `taskframe plugins`.
pub fn extra_listings() -> Vec<registry::StageListing> {
    let mut v = primitive::listings();
    v.extend(control::listings());
    v.extend(robot::listings());
    v.extend(sensor::listings());
    v.extend(recorder::listings());
    v
}
