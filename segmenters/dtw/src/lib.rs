//! taskframe segmenter `dtw`: finds every repetition of a template in the
//! trials by subsequence dynamic time warping, and warps each found
//! repetition onto the template's time axis for phase normalisation.
//!
//! - [`dtw`]: a DTW core usable on its own (distance, path, Sakoe-Chiba
//!   band, squared or absolute cost, root or not, multivariate).
//! - [`simd`]: the run-time choice of instruction set (AVX-512, AVX2,
//!   SSE2) for the DTW kernels.
//! - [`spring`]: subsequence DTW by SPRING (Sakurai, Faloutsos and
//!   Yamamuro, ICDE 2007), streaming, O(m) work and memory per sample.
//! - [`segmenter`]: the `dtw` segmenter plugin (recipe.md), with its
//!   resampling onto a common clock and z-normalisation.
//! - [`discover`]: the automatic template (most repeated stretch at the
//!   autocorrelation period) and the active windows.
//! - [`synth`]: synthetic drilling-like recordings with known bounds.
//!
//! Conventions and the effect of alignment on σ: docs/segmentation-dtw.md.
#![forbid(unsafe_code)]

mod chain;
pub mod discover;
pub mod dtw;
pub mod rest_ends;
pub mod segmenter;
pub mod simd;
pub mod spring;
mod strip;
pub mod subsequence;
pub mod synth;
#[cfg(test)]
mod test_series;

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[("segmenter", "dtw")];
