//! The integration tests of this crate, linked into one test binary: each
//! file of `tests/` is a module here, so the crate and its dependencies
//! are linked once for all of them. Run one file's tests with a filter,
//! e.g. `cargo test -p taskframe-exec --test integration doc_numbers::`.
//! `alloc_loop.rs` stays a binary of its own (it counts allocations).

mod common;

mod doc_numbers;
mod limits;
mod mismatch;
mod run;
mod sections;
mod wiping_rail;
mod wiping_ur5e;
