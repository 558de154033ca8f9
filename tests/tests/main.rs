//! The cross-crate end-to-end tests, linked into one test binary (`e2e`):
//! each file of `tests/tests/` is a module here, so the workspace is linked
//! once for all of them instead of once per file. Run one file's tests with
//! a filter, e.g. `cargo test -p taskframe-tests --test e2e cli::`.

mod architecture;
mod cli;
mod dependency_rule;
mod errors;
mod fri1_emulator_cli;
mod paper_results;
mod plugins;
mod rosbag2_mcap;
mod sweep;
