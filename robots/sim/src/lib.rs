//! taskframe simulated robots and contact environments.
//!
//! Robot backends (stage `[robot]`, trait
//! [`taskframe_core::robot::RobotBackend`]):
//! - `sim-lwr` ([`lwr`]): the 7-DOF KUKA LWR 4+ from the project URDF with
//!   a tool on a 6-axis F/T sensor, torque-controlled with joint friction,
//!   gravity compensation, joint and torque limits.
//! - `sim-point-mass` ([`point_mass`]): a Cartesian mass-damper robot for
//!   quick controller tests.
//!
//! Contact environments (stage `[environment]`, trait
//! [`taskframe_core::robot::ContactEnvironment`]; [`env`]): `plane`
//! (wiping), `beam` (sawing), `material` (drilling) and `free`. The
//! simulated backends build theirs from the recipe's `[environment]` table
//! (default `plane`).
//!
//! Models, equations, parameters and the integrator choice:
//! `docs/simulation.md`.
#![forbid(unsafe_code)]

pub mod common;
pub mod env;
pub mod linalg;
pub mod lwr;
pub mod mismatch;
pub mod point_mass;
pub mod speed;

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[
    ("robot", "sim-lwr"),
    ("robot", "sim-point-mass"),
    ("environment", "plane"),
    ("environment", "beam"),
    ("environment", "material"),
    ("environment", "free"),
];
