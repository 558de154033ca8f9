//! Integration tests of the simulated robots and contact environments.

#[path = "suite/environments.rs"]
mod environments;
#[path = "suite/lwr.rs"]
mod lwr;
#[path = "suite/point_mass.rs"]
mod point_mass;
