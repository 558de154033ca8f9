//! Run-time choice of the instruction set for the DTW kernels, so that one
//! binary built for baseline x86-64 runs the wavefront with AVX-512 or
//! AVX2 + FMA where the CPU has them, and with SSE2 elsewhere.
//!
//! The kernels ([`crate::dtw`]) are plain Rust loops over anti-diagonals,
//! written once; [`dispatch`] runs them inside a function compiled with the
//! chosen target features (the `pulp` crate's `Arch::dispatch`, which does
//! the CPU detection and the one unsafe call behind a safe API), so the
//! compiler vectorises the same loop with 2, 4 or 8 lanes of f64.
//!
//! # Results are the same on every level
//! Each cell is computed with the same scalar operations in the same order
//! on every level: `c + min(min(a, b), c')` per cell, the local cost summed
//! over channels in channel order, `sqrt` correctly rounded; Rust never
//! contracts `a * b + c` into a fused multiply-add, and a lane of a vector
//! `min`/`sub`/`mul`/`add`/`sqrt` rounds exactly as the scalar instruction.
//! The cells of one anti-diagonal are independent, so the lane count only
//! changes how many are computed at once. Distances and paths are therefore
//! bit-identical across levels (tested: `tests/levels.rs`).

/// An instruction-set level the DTW kernels can run at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Level {
    /// The target's baseline (SSE2 on x86-64): 2 lanes of f64.
    Baseline,
    /// x86-64-v3: AVX2 + FMA (+ BMI, LZCNT, MOVBE): 4 lanes.
    Avx2,
    /// x86-64-v4: AVX-512 F/BW/CD/DQ/VL: 8 lanes.
    Avx512,
}

impl Level {
    /// The best level this CPU supports (detected at run time).
    pub fn best() -> Level {
        #[cfg(target_arch = "x86_64")]
        {
            match pulp::Arch::new() {
                pulp::Arch::V4(_) => return Level::Avx512,
                pulp::Arch::V3(_) => return Level::Avx2,
                _ => {}
            }
        }
        Level::Baseline
    }

    /// Every level this CPU supports, baseline first.
    pub fn available() -> Vec<Level> {
        let mut v = vec![Level::Baseline];
        #[cfg(target_arch = "x86_64")]
        {
            if pulp::x86::V3::try_new().is_some() {
                v.push(Level::Avx2);
            }
            if pulp::x86::V4::try_new().is_some() {
                v.push(Level::Avx512);
            }
        }
        v
    }

    /// Name of the level, as in the benchmark ids.
    pub fn name(self) -> &'static str {
        match self {
            Level::Baseline => "baseline",
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }
}

/// Runs `op` compiled for `level`; a level the CPU lacks falls back to the
/// best one it has below it (never to an instruction it cannot execute).
#[inline(always)]
pub(crate) fn dispatch<Op: pulp::WithSimd>(level: Level, op: Op) -> Op::Output {
    #[cfg(target_arch = "x86_64")]
    {
        if level == Level::Avx512 {
            if let Some(s) = pulp::x86::V4::try_new() {
                return pulp::Arch::V4(s).dispatch(op);
            }
        }
        if level != Level::Baseline {
            if let Some(s) = pulp::x86::V3::try_new() {
                return pulp::Arch::V3(s).dispatch(op);
            }
        }
        pulp::Arch::Scalar.dispatch(op)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = level;
        op.with_simd(pulp::Scalar)
    }
}
