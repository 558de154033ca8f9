//! Integration tests of taskframe-robot-model (one binary, modules as in ripgrep).

mod it;
