//! Test helpers: a seeded random stream, a steady-state sine response measurement, and
//! the garbage values of the property tests in the crate's scalar type [`Real`].
//!
//! The helpers compute in `f64` whatever the build; values enter the crate as [`Real`]
//! and its outputs come back as `f64`, the type every reference number is formed in.
#![allow(dead_code)]
#![allow(clippy::useless_conversion)] // `f64::from(Real)` converts in the f32 build

use fbw::filters::Filter;
use fbw::Real;
use std::f64::consts::PI;

/// A huge finite sample: squaring it overflows (1e300 overflows `f32` itself, so the
/// single-precision build takes 1e30, whose square overflows `f32` as 1e300's does `f64`).
#[cfg(not(feature = "f32"))]
pub const HUGE: Real = 1e300;
/// A huge finite sample (see the `f64` build's): 1e30, whose square overflows `f32`.
#[cfg(feature = "f32")]
pub const HUGE: Real = 1e30;

/// A tiny positive normal sample: 1e-300 in the `f64` build, 1e-30 in the `f32` build
/// (1e-300 would be 0 in `f32`).
#[cfg(not(feature = "f32"))]
pub const TINY: Real = 1e-300;
/// A tiny positive normal sample (see the `f64` build's).
#[cfg(feature = "f32")]
pub const TINY: Real = 1e-30;

/// A property-test strategy for [`Real`] uniform in `[lo, hi)`, drawn in `f64` and
/// rounded (proptest's own `f32` range sampler can fail on some draws; in the `f64` build
/// this is the plain range).
pub fn real(lo: f64, hi: f64) -> impl proptest::strategy::Strategy<Value = Real> {
    use proptest::strategy::Strategy;
    (lo..hi).prop_map(|x| x as Real)
}

/// SplitMix64: small, seeded, reproducible.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.unit();
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }

    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Steady-state gain and phase \[rad\] of `filter` at `frequency_hz`, sampled every
/// `dt_s`: a unit sine is run through for `settle` samples, then the output is
/// correlated with sin and cos over `measure` samples (choose `measure` so that it holds
/// a whole number of periods). The sine is formed and the correlation summed in `f64`.
pub fn sine_response<F: Filter>(
    filter: &mut F,
    frequency_hz: f64,
    dt_s: f64,
    settle: usize,
    measure: usize,
) -> (f64, f64) {
    filter.reset(0.0);
    let w = 2.0 * PI * frequency_hz * dt_s;
    for k in 0..settle {
        filter.update((w * k as f64).sin() as Real);
    }
    let (mut s, mut c) = (0.0, 0.0);
    for k in settle..settle + measure {
        let y = f64::from(filter.update((w * k as f64).sin() as Real));
        s += y * (w * k as f64).sin();
        c += y * (w * k as f64).cos();
    }
    let (s, c) = (2.0 * s / measure as f64, 2.0 * c / measure as f64);
    // y ≈ s sin(wk) + c cos(wk) = g sin(wk + φ)
    ((s * s + c * c).sqrt(), c.atan2(s))
}

pub fn db(gain: f64) -> f64 {
    20.0 * gain.log10()
}
