//! First-order low-pass and washout (high-pass) filters.
//!
//! # Equations
//! Continuous low-pass `G(s) = 1 / (τ s + 1)` (time constant τ \[s\]), discretized by
//! matching the pole, `z_p = a = e^{−T/τ}`, with unit DC gain:
//!
//! ```text
//! y[k] = a · y[k−1] + (1 − a) · x[k]
//! ```
//!
//! Its response to a unit step applied at k = 0 from rest is `y[k] = 1 − a^{k+1}
//! = 1 − e^{−(k+1) T/τ}`: the continuous step response sampled one period ahead (the
//! current input acts at once). τ = 0 passes the input through.
//!
//! The washout is the complement `τ s / (τ s + 1) = 1 − G(s)`, in discrete form
//! `y_w[k] = x[k] − y[k]` with the low-pass state above, i.e.
//! `y_w[k] = a · (y_w[k−1] + x[k] − x[k−1])`: zero DC gain (steady inputs are washed
//! out), step response `a^{k+1}`.
//!
//! Convenience constructors: from a cut-off frequency `f_c` \[Hz\] (τ = 1 / (2π f_c)) and
//! from a 10–90 % rise time `t_r` \[s\] (τ = t_r / ln 9; the 0.45 s rise-time low-pass of
//! [B §6.6] on the pitot airspeed).
use super::{Filter, SampleHealth};
use crate::error::{non_negative, positive};
use crate::math::Real;
use crate::FbwError;

/// First-order low-pass `1 / (τ s + 1)`, pole-matched (see the module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPass {
    pole: Real,
    time_constant_s: Real,
    output: Real,
    health: SampleHealth,
}

impl LowPass {
    /// Low-pass with time constant `time_constant_s` ≥ 0 at sample period
    /// `sample_period_s` > 0, starting at rest (output 0).
    pub fn new(time_constant_s: Real, sample_period_s: Real) -> Result<Self, FbwError> {
        let tau = non_negative("time_constant_s", time_constant_s)?;
        let dt = positive("sample_period_s", sample_period_s)?;
        let pole = if tau == 0.0 {
            0.0
        } else {
            crate::math::exp(-dt / tau)
        };
        Ok(Self {
            pole,
            time_constant_s: tau,
            output: 0.0,
            health: SampleHealth::default(),
        })
    }

    /// Low-pass with cut-off (−3 dB of the continuous filter) at `cutoff_hz`:
    /// τ = 1 / (2π f_c).
    pub fn from_cutoff_hz(cutoff_hz: Real, sample_period_s: Real) -> Result<Self, FbwError> {
        let fc = positive("cutoff_hz", cutoff_hz)?;
        Self::new(1.0 / (2.0 * crate::math::consts::PI * fc), sample_period_s)
    }

    /// Low-pass with 10–90 % step rise time `rise_time_s`: τ = t_r / ln 9.
    pub fn from_rise_time_s(rise_time_s: Real, sample_period_s: Real) -> Result<Self, FbwError> {
        let tr = positive("rise_time_s", rise_time_s)?;
        Self::new(tr / crate::math::log(9.0), sample_period_s)
    }

    /// Discrete pole `a = e^{−T/τ}`.
    pub fn pole(&self) -> Real {
        self.pole
    }

    /// Time constant τ \[s\].
    pub fn time_constant_s(&self) -> Real {
        self.time_constant_s
    }
}

impl Filter for LowPass {
    fn update(&mut self, input: Real) -> Real {
        let next = self.output + (1.0 - self.pole) * (input - self.output);
        if input.is_finite() && next.is_finite() {
            self.output = next;
            self.health.accept();
        } else {
            self.health.reject();
        }
        self.output
    }

    fn reset(&mut self, input: Real) {
        if input.is_finite() {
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

/// Washout (first-order high-pass) `τ s / (τ s + 1)`: the input minus its [`LowPass`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Washout {
    low_pass: LowPass,
    output: Real,
}

impl Washout {
    /// Washout with time constant `time_constant_s` ≥ 0 at sample period
    /// `sample_period_s` > 0, starting at rest (steady input 0, output 0).
    pub fn new(time_constant_s: Real, sample_period_s: Real) -> Result<Self, FbwError> {
        Ok(Self {
            low_pass: LowPass::new(time_constant_s, sample_period_s)?,
            output: 0.0,
        })
    }

    /// Discrete pole `a = e^{−T/τ}`.
    pub fn pole(&self) -> Real {
        self.low_pass.pole()
    }
}

impl Filter for Washout {
    fn update(&mut self, input: Real) -> Real {
        let low = self.low_pass.update(input);
        if !self.low_pass.health().holding {
            let next = input - low;
            if next.is_finite() {
                self.output = next;
            }
        }
        self.output
    }

    fn reset(&mut self, input: Real) {
        self.low_pass.reset(input);
        self.output = 0.0;
    }

    fn output(&self) -> Real {
        self.output
    }

    fn health(&self) -> SampleHealth {
        self.low_pass.health()
    }
}
