//! The small fixed-size Cholesky factorisation of the simulation's inner
//! loop (7×7 joint inertia, 6×6 Cartesian mobility): one implementation,
//! in `taskframe-robot-model` ([`taskframe_robot_model::chol`]), shared
//! with the model's Λ.

pub use taskframe_robot_model::chol::Chol;
