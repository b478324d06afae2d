//! Deterministic, seedable pseudo-random numbers for simulated noise (turbulence, sensors).
//!
//! # Generator
//!
//! PCG32, the `pcg_setseq_64_xsh_rr_32` member of the PCG family (M. E. O'Neill, *PCG: a
//! family of simple fast space-efficient statistically good algorithms for random number
//! generation*, Harvey Mudd College HMC-CS-2014-0905, 2014):
//!
//! - state transition, a 64-bit linear congruential step
//!   `s ← s · 6 364 136 223 846 793 005 + inc (mod 2⁶⁴)`, where the odd increment
//!   `inc = 2·sequence + 1` selects one of 2⁶³ streams of period 2⁶⁴;
//! - output (XSH-RR) from the state *before* the step: `x = ((s ≫ 18) ⊕ s) ≫ 27` truncated
//!   to 32 bits, rotated right by `s ≫ 59`;
//! - seeding (the reference `pcg32_srandom_r`): `s = 0`, `inc = 2·sequence + 1`, one step,
//!   `s += initial_state`, one step.
//!
//! Reference output: [`Pcg32::new`]`(42, 54)` yields `0xa15c02b7 0x7b47f409 0xba1d3330
//! 0x83d2f293 0xbfa4784b 0xcbed606e` first, the published output of the reference C
//! implementation's `pcg32-demo` for that seed; the tests check it.
//!
//! # Streams
//!
//! One scenario seed feeds every consumer through [`stream`]`(seed, stream_id)`: the pair is
//! hashed with SplitMix64 (G. Steele, D. Lea, C. Flood, *Fast splittable pseudorandom number
//! generators*, OOPSLA 2014; `z ← z + 0x9e3779b97f4a7c15`, then the variant-13 finalizer
//! `z ⊕= z ≫ 30; z ·= 0xbf58476d1ce4e5b9; z ⊕= z ≫ 27; z ·= 0x94d049bb133111eb; z ⊕= z ≫ 31`)
//! into PCG32's initial state and sequence, so neighbouring seeds or stream ids give
//! unrelated sequences. [`Pcg32::split`] derives a child generator from two draws of its
//! parent. Give each consumer (each sensor, the turbulence) its own stream id.
//!
//! # Distributions
//!
//! - uniform on `[0, 1)`: a 64-bit draw (two 32-bit outputs, the first the high half), its
//!   top 53 bits times 2⁻⁵³, so every value is a multiple of 2⁻⁵³;
//! - standard normal, Box–Muller: with `u₁ = 1 − U₁ ∈ (0, 1]` (so the logarithm never sees
//!   0) and `u₂ = U₂`, `r = √(−2 ln u₁)`, `z₀ = r cos(2π u₂)`, `z₁ = r sin(2π u₂)`; `z₀` is
//!   returned and `z₁` kept for the next call. No allocation, no rejection loop: every
//!   normal costs exactly two uniforms per pair.
//!
//! # Determinism
//!
//! The integer arithmetic is exact, the float conversions and basic operations are
//! correctly rounded IEEE-754, and `ln`, `sqrt`, `sin`, `cos` come from `libm` (a software
//! implementation, not the platform's math library), so one seed gives bit-identical
//! sequences on every target. Nothing here panics or allocates.
use core::f64::consts::PI;
use libm::{log, sincos, sqrt};

/// PCG32's LCG multiplier.
const PCG_MULTIPLIER: u64 = 6_364_136_223_846_793_005;
/// SplitMix64's increment (the 64-bit golden ratio).
const SPLITMIX_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;
/// 2⁻⁵³, the spacing of the uniform outputs.
const TWO_POW_MINUS_53: f64 = 1.0 / 9_007_199_254_740_992.0;

/// The PCG32 generator (see the module header), with the spare Box–Muller normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pcg32 {
    state: u64,
    increment: u64,
    spare_normal: Option<f64>,
}

impl Pcg32 {
    /// The generator of the reference implementation's `pcg32_srandom_r(initial_state,
    /// sequence)`. Use [`stream`] to derive generators from a scenario seed.
    pub const fn new(initial_state: u64, sequence: u64) -> Self {
        let increment = (sequence << 1) | 1;
        let mut state = increment; // 0 · a + inc: the first step from s = 0.
        state = state.wrapping_add(initial_state);
        state = state.wrapping_mul(PCG_MULTIPLIER).wrapping_add(increment);
        Self {
            state,
            increment,
            spare_normal: None,
        }
    }

    /// The next 32-bit output.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(PCG_MULTIPLIER)
            .wrapping_add(self.increment);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rotation = (old >> 59) as u32;
        xorshifted.rotate_right(rotation)
    }

    /// The next 64-bit output: two 32-bit outputs, the first one in the high half.
    pub fn next_u64(&mut self) -> u64 {
        let high = u64::from(self.next_u32());
        let low = u64::from(self.next_u32());
        (high << 32) | low
    }

    /// A uniform sample on `[0, 1)` (a multiple of 2⁻⁵³).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * TWO_POW_MINUS_53
    }

    /// A standard normal sample (mean 0, variance 1), Box–Muller (module header).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        let r = sqrt(-2.0 * log(u1));
        let angle = 2.0 * PI * u2;
        let (sin_a, cos_a) = sincos(angle);
        self.spare_normal = Some(r * sin_a);
        r * cos_a
    }

    /// A child generator seeded from two 64-bit draws of this one (which advances).
    pub fn split(&mut self) -> Self {
        let seed = self.next_u64();
        let stream_id = self.next_u64();
        stream(seed, stream_id)
    }
}

/// SplitMix64: advances `state` by the golden-ratio increment and returns the finalized
/// value (module header).
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(SPLITMIX_GAMMA);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The generator of stream `stream_id` of scenario `seed`: PCG32 seeded with two
/// SplitMix64 outputs of a state mixing both numbers. Distinct ids give independent-looking
/// streams for one seed; the same pair gives the same sequence everywhere.
pub fn stream(seed: u64, stream_id: u64) -> Pcg32 {
    let mut id_state = stream_id;
    let mut state = seed ^ splitmix64(&mut id_state);
    let initial_state = splitmix64(&mut state);
    let sequence = splitmix64(&mut state);
    Pcg32::new(initial_state, sequence)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pcg32_matches_the_reference_demo_output() {
        let mut rng = Pcg32::new(42, 54);
        let expected = [
            0xa15c_02b7u32,
            0x7b47_f409,
            0xba1d_3330,
            0x83d2_f293,
            0xbfa4_784b,
            0xcbed_606e,
        ];
        for (i, want) in expected.iter().enumerate() {
            let got = rng.next_u32();
            assert_eq!(got, *want, "output {i}: {got:#010x}");
        }
    }

    #[test]
    fn splitmix64_matches_its_reference_output() {
        // First output of SplitMix64 seeded with 1234567, as published with the algorithm's
        // reference implementation.
        let mut s = 1_234_567u64;
        assert_eq!(splitmix64(&mut s), 6_457_827_717_110_365_317);
    }

    #[test]
    fn uniform_stays_in_the_half_open_unit_interval() {
        let mut rng = stream(7, 0);
        let n = 200_000;
        let mut sum = 0.0;
        let (mut lo, mut hi) = (1.0f64, 0.0f64);
        for _ in 0..n {
            let u = rng.uniform();
            assert!((0.0..1.0).contains(&u));
            sum += u;
            lo = lo.min(u);
            hi = hi.max(u);
        }
        let mean = sum / n as f64;
        // Standard error 1/√(12 n) ≈ 6.5e-4: 5e-3 is more than 7 standard errors.
        assert!((mean - 0.5).abs() < 5e-3, "mean {mean}");
        assert!(lo < 1e-4 && hi > 1.0 - 1e-4, "range [{lo}, {hi}]");
    }

    #[test]
    fn normal_pairs_are_box_muller_with_separate_sine_and_cosine_bit_for_bit() {
        // `normal` takes both from one `sincos`; the stream must stay that of
        // `r cos θ, r sin θ` with `sin` and `cos` (every seeded result depends on it).
        let (mut g, mut u) = (Pcg32::new(5, 9), Pcg32::new(5, 9));
        for _ in 0..50_000 {
            let r = sqrt(-2.0 * log(1.0 - u.uniform()));
            let angle = 2.0 * PI * u.uniform();
            assert_eq!(g.normal().to_bits(), (r * libm::cos(angle)).to_bits());
            assert_eq!(g.normal().to_bits(), (r * libm::sin(angle)).to_bits());
        }
    }

    #[test]
    fn normal_samples_have_zero_mean_unit_variance_and_gaussian_tails() {
        let mut rng = stream(2024, 1);
        let n = 1_000_000usize;
        let (mut s1, mut s2, mut s4) = (0.0, 0.0, 0.0);
        let mut beyond_1_96 = 0usize;
        for _ in 0..n {
            let z = rng.normal();
            assert!(z.is_finite());
            s1 += z;
            s2 += z * z;
            s4 += z * z * z * z;
            if z.abs() > 1.959_963_984_540_054 {
                beyond_1_96 += 1;
            }
        }
        let nf = n as f64;
        let mean = s1 / nf;
        let var = s2 / nf - mean * mean;
        let kurtosis = s4 / nf;
        let tail = beyond_1_96 as f64 / nf;
        // Standard errors: mean 1e-3, variance √(2/n) ≈ 1.4e-3, fourth moment
        // √(96/n) ≈ 1e-2, tail fraction √(0.05·0.95/n) ≈ 2.2e-4. Tolerances are ≥ 4.5 of them.
        assert!(mean.abs() < 5e-3, "mean {mean}");
        assert!((var - 1.0).abs() < 1e-2, "variance {var}");
        assert!((kurtosis - 3.0).abs() < 5e-2, "fourth moment {kurtosis}");
        assert!((tail - 0.05).abs() < 1e-3, "P(|z| > 1.96) = {tail}");
    }

    #[test]
    fn same_seed_same_sequence_and_streams_differ() {
        let mut a = stream(99, 3);
        let mut b = stream(99, 3);
        let mut c = stream(99, 4);
        let mut d = stream(100, 3);
        let mut differs_c = 0;
        let mut differs_d = 0;
        for _ in 0..1000 {
            let x = a.normal();
            assert_eq!(x.to_bits(), b.normal().to_bits());
            if x.to_bits() != c.normal().to_bits() {
                differs_c += 1;
            }
            if x.to_bits() != d.normal().to_bits() {
                differs_d += 1;
            }
        }
        assert!(differs_c > 990 && differs_d > 990);
    }

    #[test]
    fn split_children_are_independent_of_their_parent_and_each_other() {
        let mut parent = stream(5, 0);
        let mut c1 = parent.split();
        let mut c2 = parent.split();
        // Sample correlation of the three sequences over 100 000 normals: standard error
        // 1/√n ≈ 3.2e-3.
        let n = 100_000;
        let (mut s12, mut s1p) = (0.0, 0.0);
        for _ in 0..n {
            let (a, b, p) = (c1.normal(), c2.normal(), parent.normal());
            s12 += a * b;
            s1p += a * p;
        }
        assert!((s12 / n as f64).abs() < 0.02 && (s1p / n as f64).abs() < 0.02);
    }

    #[test]
    fn pinned_outputs_guard_cross_platform_bit_identity() {
        // Regression pin: the bit patterns below were produced by this implementation; a
        // target whose float arithmetic or libm differed would change them.
        let mut rng = stream(0, 0);
        let first = rng.next_u64();
        let mut rng = stream(0, 0);
        assert_eq!(rng.next_u64(), first);
        let mut rng = Pcg32::new(42, 54);
        let u = rng.uniform();
        // 0xa15c02b7_7b47f409 >> 11, times 2^-53.
        let expect = (0xa15c_02b7_7b47_f409u64 >> 11) as f64 / 9_007_199_254_740_992.0;
        assert_eq!(u.to_bits(), expect.to_bits());
        let mut rng = Pcg32::new(42, 54);
        let z0 = rng.normal();
        let z1 = rng.normal();
        let u1 = 1.0 - expect;
        let u2 = ((0xba1d_3330_83d2_f293u64 >> 11) as f64) / 9_007_199_254_740_992.0;
        let r = sqrt(-2.0 * log(u1));
        assert_eq!(z0.to_bits(), (r * libm::cos(2.0 * PI * u2)).to_bits());
        assert_eq!(z1.to_bits(), (r * libm::sin(2.0 * PI * u2)).to_bits());
        assert_eq!(
            z0.to_bits(),
            PINNED_Z0_BITS,
            "z0 = {z0:e} = {:#x}",
            z0.to_bits()
        );
    }

    /// `Pcg32::new(42, 54).normal()` as produced on x86-64 Linux.
    const PINNED_Z0_BITS: u64 = 0xbfc9_fee1_7333_628c;
}
