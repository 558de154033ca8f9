//! The integration tests of this crate, linked into one test binary: each
//! file of `tests/` is a module here, so the crate and its dependencies
//! are linked once for all of them. Run one file's tests with a filter,
//! e.g. `cargo test -p taskframe-data-simulated --test integration errors::`.

mod errors;
mod lift;
mod oneway;
mod realism;
mod roundtrip;
mod simulator;
