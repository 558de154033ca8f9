//! Criterion bench: RNEA + CRBA + Jacobian + Lambda for the 7-joint LWR 4+.
fn main() {}
