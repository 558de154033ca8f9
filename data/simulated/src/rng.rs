//! A small, documented pseudo-random number generator, so that a seed gives
//! the same demonstration bit for bit on every platform and every version of
//! every dependency.
//!
//! - [`SplitMix64`] (Steele, Lea and Flood, "Fast splittable pseudorandom
//!   number generators", OOPSLA 2014) expands a 64-bit seed into state.
//! - [`Xoshiro256`] is xoshiro256** 1.0 (Blackman and Vigna, "Scrambled
//!   linear pseudorandom number generators", ACM TOMS 2021), seeded from
//!   SplitMix64 as its authors recommend.
//! - Normal variates by the Box–Muller transform (Box and Muller 1958),
//!   both values of each pair used.

/// SplitMix64: `z = (s += 0x9E3779B97F4A7C15)`, then two xor-shift-multiply
/// rounds (`z ^= z >> 30; z *= 0xBF58476D1CE4E5B9; z ^= z >> 27;
/// z *= 0x94D049BB133111EB; z ^= z >> 31`).
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator starting at `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    /// The next 64-bit value.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

/// xoshiro256** 1.0 with a cached second Box–Muller normal variate.
#[derive(Debug, Clone)]
pub struct Xoshiro256 {
    s: [u64; 4],
    spare: Option<f64>,
}

impl Xoshiro256 {
    /// Seeds the four state words from SplitMix64(`seed`).
    pub fn new(seed: u64) -> Self {
        let mut sm = SplitMix64::new(seed);
        let s = [sm.next_u64(), sm.next_u64(), sm.next_u64(), sm.next_u64()];
        Xoshiro256 { s, spare: None }
    }

    /// An independent stream for `(seed, stream)`: the stream label is mixed
    /// into the seed through SplitMix64 so that neighbouring labels give
    /// unrelated sequences.
    pub fn stream(seed: u64, stream: u64) -> Self {
        let mut sm = SplitMix64::new(stream.wrapping_mul(0xD1B5_4A32_D192_ED03) ^ seed);
        Xoshiro256::new(sm.next_u64() ^ seed.rotate_left(17))
    }

    /// The next 64-bit value: `result = rotl(s1 * 5, 7) * 9`, then the
    /// xoshiro state transition.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in `[0, 1)` with 53 random bits: `(u >> 11) · 2⁻⁵³`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[-1, 1)`.
    pub fn symmetric(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }

    /// Standard normal by Box–Muller: with `u1 ∈ (0, 1]`, `u2 ∈ [0, 1)`,
    /// `r = √(−2 ln u1)`, the pair `(r cos 2πu2, r sin 2πu2)`; the sine
    /// value is kept for the next call.
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_values() {
        // First outputs of SplitMix64 seeded with 1234567, from a Python
        // transcription of Vigna's reference C code (scripts/prng_reference.py).
        let mut g = SplitMix64::new(1_234_567);
        assert_eq!(g.next_u64(), 6_457_827_717_110_365_317);
        assert_eq!(g.next_u64(), 3_203_168_211_198_807_973);
        assert_eq!(g.next_u64(), 9_817_491_932_198_370_423);
    }

    #[test]
    fn xoshiro_reference_values() {
        // xoshiro256** from state [1, 2, 3, 4], from a Python transcription
        // of Vigna's reference C code (scripts/prng_reference.py).
        let mut g = Xoshiro256 {
            s: [1, 2, 3, 4],
            spare: None,
        };
        assert_eq!(g.next_u64(), 11_520);
        assert_eq!(g.next_u64(), 0);
        assert_eq!(g.next_u64(), 1_509_978_240);
        assert_eq!(g.next_u64(), 1_215_971_899_390_074_240);
    }

    #[test]
    fn normal_moments() {
        let mut g = Xoshiro256::new(42);
        let n = 200_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let z = g.normal();
            s1 += z;
            s2 += z * z;
        }
        let mean = s1 / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // Standard errors: 1/sqrt(n) = 0.0022 for the mean, sqrt(2/n) =
        // 0.0032 for the variance; 5 standard errors.
        assert!(mean.abs() < 0.011, "{mean}");
        assert!((var - 1.0).abs() < 0.016, "{var}");
    }

    #[test]
    fn streams_differ() {
        let a = Xoshiro256::stream(7, 1).next_u64();
        let b = Xoshiro256::stream(7, 2).next_u64();
        let c = Xoshiro256::stream(8, 1).next_u64();
        assert!(a != b && a != c && b != c);
    }
}
