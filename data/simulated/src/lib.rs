//! taskframe data source `simulated`: a human demonstrator acting on
//! wiping, sawing and drilling environments, recorded like a lab records
//! it (motion capture at 100 Hz, a force sensor at 100–1000 Hz, 8 EMG
//! channels at 1 kHz).
//!
//! The demonstrator's hand follows an intended trajectory through an arm
//! impedance (mass–spring–damper whose stiffness grows with muscle
//! co-contraction) with a learned feed-forward model; the tool and the
//! environment physics (contact stiffness and damping, regularised Coulomb
//! friction, the kerf's arc, the drill bit's yield-and-feed) produce the
//! forces. Nothing draws the expected analysis result: the per-axis
//! strategy of Peternel et al. 2017 (method.md §6) follows from the physics.
//! Everything is integrated at 1 kHz and seeded with a documented PRNG
//! ([`rng`]), so a seed gives the same bits everywhere.
//!
//! The models, their equations and every parameter are in
//! `docs/simulated-demonstrator.md`.
//!
//! ```toml
//! [data]
//! plugin = "simulated"
//! task = "wiping"      # wiping | sawing | drilling
//! trials = 2
//! seed = 7
//! ```
#![forbid(unsafe_code)]

pub mod human;
pub mod params;
pub mod rng;
pub mod sim;
pub mod tasks;

pub use params::{SimParams, Task};
pub use sim::{simulate, simulate_trial, trial_names};

use taskframe_core::error::Result;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::{BuildContext, DataSource};
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::{RecipeError, Trial};

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[("data", "simulated")];

/// The `simulated` data source: [`simulate`] with the recipe's parameters.
#[derive(Debug, Clone, Default)]
pub struct Simulated {
    /// The parameters.
    pub params: SimParams,
}

impl DataSource for Simulated {
    fn load(&self) -> Result<Vec<Trial>> {
        Ok(simulate(&self.params))
    }
}

fn build(
    params: &PluginParams,
    _: &BuildContext,
) -> std::result::Result<Box<dyn DataSource>, RecipeError> {
    Ok(Box::new(Simulated {
        params: SimParams::from_recipe(params)?,
    }))
}

/// The documented parameters (docs/simulated-demonstrator.md has the
/// full list with the models they enter).
pub const PARAMS: &[ParamDoc] = &[
    ParamDoc { name: "task", ty: "string", default: "\"wiping\"", doc: "wiping | sawing | drilling" },
    ParamDoc { name: "trials", ty: "integer", default: "2", doc: "number of trials, named low/high; trial i uses the i-th force level" },
    ParamDoc { name: "seed", ty: "integer", default: "7", doc: "seed of every random process (xoshiro256** via SplitMix64)" },
    ParamDoc { name: "repetitions", ty: "integer", default: "10", doc: "segmented repetitions (strokes, pushes) per trial" },
    ParamDoc { name: "lead_in_s", ty: "float", default: "1.0", doc: "recorded time before the first segmented repetition, s" },
    ParamDoc { name: "tail_s", ty: "float", default: "0.5", doc: "recorded time after the last segmented repetition, s" },
    ParamDoc { name: "motion_rate_hz", ty: "float", default: "100.0", doc: "motion capture rate, Hz" },
    ParamDoc { name: "force_rate_hz", ty: "float", default: "500.0", doc: "force sensor rate, Hz (100 to 1000)" },
    ParamDoc { name: "emg_rate_hz", ty: "float", default: "1000.0", doc: "EMG rate, Hz" },
    ParamDoc { name: "emg", ty: "bool", default: "true", doc: "record the 8 EMG channels" },
    ParamDoc { name: "human.*", ty: "table", default: "see docs", doc: "arm impedance, co-contraction stiffness, feed-forward gain, variability, tremor, motor noise" },
    ParamDoc { name: "sensor.*", ty: "table", default: "see docs", doc: "motion, force and EMG noise" },
    ParamDoc { name: "muscles.*", ty: "table", default: "see docs", doc: "activation from effort, EMG–force exponent, carrier, gains" },
    ParamDoc { name: "wiping.* / sawing.* / drilling.*", ty: "table", default: "see docs", doc: "the task's strokes, force levels per trial, co-contraction per trial and environment physics" },
];

taskframe_core::inventory::submit! {
    PluginEntry::<dyn DataSource> {
        name: "simulated",
        summary: "a simulated human demonstrator wiping, sawing or drilling (motion, force, EMG)",
        params: PARAMS,
        build,
    }
}
