//! Test helpers: a seeded random stream and a steady-state sine response measurement.
#![allow(dead_code)]

use fbw::filters::Filter;
use std::f64::consts::PI;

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
/// a whole number of periods).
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
        filter.update((w * k as f64).sin());
    }
    let (mut s, mut c) = (0.0, 0.0);
    for k in settle..settle + measure {
        let y = filter.update((w * k as f64).sin());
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
