//! Band-stop from a sum of delayed samples (METHODS §3.6, [B 6.9]).
//!
//! # Equations
//! A mode at f₀ \[Hz\] sampled every T \[s\] has the discrete frequency `ω₀ = 2π f₀ T`
//! \[rad/sample\] and a half period of `d = π/ω₀ = 1/(2 f₀ T)` samples. Averaging a
//! sample with the one half a period earlier, `(x[k] + x[k−d])/2`, cancels the mode; as
//! `d` is rarely an integer, two such pairs with spans `n + 1` and `n − 1` around it
//! (n = round(d) ≥ 2), centred on the same sample, are weighted so that the null falls
//! exactly on ω₀:
//!
//! ```text
//! y[k] = α (x[k] + x[k−n−1]) + β (x[k−1] + x[k−n])
//!
//! amplitude  A(ω) = 2α cos(ω (n+1)/2) + 2β cos(ω (n−1)/2)   (linear phase, delay (n+1)/2)
//! A(0) = 1:   α + β = 1/2
//! A(ω₀) = 0:  α = ½ c_b / (c_b − c_a),  β = ½ − α,
//!             c_a = cos(ω₀ (n+1)/2) ≤ 0,  c_b = cos(ω₀ (n−1)/2) ≥ 0
//! ```
//!
//! Both weights are non-negative, so `|A(ω)| ≤ 1` at every frequency: the filter never
//! amplifies. For an integer `d` the two pairs weigh the same (α = β = 1/4). The price
//! is the delay of (n+1)/2 samples (45 ms for 6.5 Hz at 100 Hz), a phase lag that grows
//! linearly with frequency. Requires d ≥ 1.5 (f₀ < 1/(3T)) and a delay line of
//! `N ≥ n + 1` past samples.
use super::{check_frequency, Filter, SampleHealth};
use crate::math::Real;
use crate::FbwError;

/// Delayed-sample band-stop with a null at f₀ (delay line of `N` samples).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelayBandStop<const N: usize> {
    history: [Real; N],
    newest: usize,
    span: usize,
    outer_weight: Real,
    inner_weight: Real,
    centre_hz: Real,
    output: Real,
    health: SampleHealth,
}

impl<const N: usize> DelayBandStop<N> {
    const CAPACITY_OK: () = assert!(N >= 4, "DelayBandStop needs a delay line of at least 4");

    /// Band-stop with its null at `centre_hz`, sampled every `sample_period_s`, starting at
    /// rest. Fails if `f₀ ≥ 1/(3T)` or the delay line `N` is shorter than `n + 1`.
    pub fn new(centre_hz: Real, sample_period_s: Real) -> Result<Self, FbwError> {
        #[allow(clippy::let_unit_value)]
        let () = Self::CAPACITY_OK;
        check_frequency("centre_hz", centre_hz, sample_period_s, 1.0 / 3.0)?;
        let half_period_samples = 0.5 / (centre_hz * sample_period_s);
        let n_real = crate::math::round(half_period_samples);
        if n_real + 1.0 > N as Real {
            return Err(FbwError::InvalidParameter {
                parameter: "centre_hz",
                value: centre_hz,
                reason:
                    "half period too long for the delay line N (needs N >= round(1/(2 f0 T)) + 1)",
            });
        }
        // 2 ≤ n ≤ N − 1: exact in usize.
        let n = n_real as usize;
        let omega = 2.0 * crate::math::consts::PI * centre_hz * sample_period_s;
        let c_outer = crate::math::cos(omega * (n as Real + 1.0) / 2.0);
        let c_inner = crate::math::cos(omega * (n as Real - 1.0) / 2.0);
        let outer_weight = 0.5 * c_inner / (c_inner - c_outer);
        Ok(Self {
            history: [0.0; N],
            newest: 0,
            span: n,
            outer_weight,
            inner_weight: 0.5 - outer_weight,
            centre_hz,
            output: 0.0,
            health: SampleHealth::default(),
        })
    }

    /// The integer n of the module header (taps at 0, 1, n, n + 1 samples).
    pub fn span_samples(&self) -> usize {
        self.span
    }

    /// Weights `(α, β)` of the outer (0, n+1) and inner (1, n) tap pairs.
    pub fn weights(&self) -> (Real, Real) {
        (self.outer_weight, self.inner_weight)
    }

    /// Group delay (n + 1)/2 \[samples\].
    pub fn delay_samples(&self) -> Real {
        (self.span as Real + 1.0) / 2.0
    }

    /// Centre (null) frequency f₀ \[Hz\].
    pub fn centre_hz(&self) -> Real {
        self.centre_hz
    }

    fn past(&self, samples_back: usize) -> Real {
        // samples_back ≤ n < N: x[k−1−samples_back]
        self.history[(self.newest + N - samples_back % N) % N]
    }
}

impl<const N: usize> Filter for DelayBandStop<N> {
    fn update(&mut self, input: Real) -> Real {
        if !input.is_finite() {
            self.health.reject();
            return self.output;
        }
        let n = self.span;
        // y = α (x[k] + x[k−n−1]) + β (x[k−1] + x[k−n]), x[k] = input not yet stored.
        let y = self.outer_weight * (input + self.past(n))
            + self.inner_weight * (self.past(0) + self.past(n - 1));
        if y.is_finite() {
            self.newest = (self.newest + 1) % N;
            self.history[self.newest] = input;
            self.output = y;
            self.health.accept();
        } else {
            self.health.reject();
        }
        self.output
    }

    fn reset(&mut self, input: Real) {
        if input.is_finite() {
            self.history = [input; N];
            self.output = input;
        }
        self.health = SampleHealth::default();
    }

    fn output(&self) -> Real {
        self.output
    }

    fn health(&self) -> SampleHealth {
        self.health
    }
}
