//! Discrete-time signal filters for the sensor and command paths (METHODS §3.3, §3.6).
//!
//! Every filter runs at a fixed sample period `T` given at construction (the flight
//! computer's loop period; 0.01 s for the 100 Hz loop of [B §6.5]) and implements
//! [`Filter`]: `update(x) → y` once per sample, `reset(x₀)` to the steady state of a
//! constant input `x₀`, `output()` for the last output.
//!
//! | block | transfer function | discretization |
//! |---|---|---|
//! | [`LowPass`] | `1 / (τ s + 1)` | pole matched, `z_p = e^{−T/τ}`, unit DC gain |
//! | [`Washout`] | `τ s / (τ s + 1)` | `1 −` the low-pass above |
//! | [`Notch`] | `(s² + ω₀²) / (s² + 2ζω₀ s + ω₀²)` [B 6.8] | Tustin pre-warped at ω₀ |
//! | [`DelayBandStop`] | sum of delayed samples, null at f₀ [B 6.9] | FIR |
//! | [`MovingAverage`] | mean of the last `W` samples | FIR |
//! | [`Biquad`] | any second-order section | direct form II transposed |
//!
//! # Bad samples
//! A non-finite input (NaN, ±∞) is never propagated: the filter keeps its state, returns
//! its previous output and counts the sample in [`SampleHealth`]. The same happens when a
//! finite input would overflow the state to ±∞. A filter constructed with valid
//! parameters therefore only ever outputs finite values.
use crate::math::Real;
mod band_stop;
mod biquad;
mod low_pass;
mod moving_average;
mod notch;

pub use band_stop::DelayBandStop;
pub use biquad::Biquad;
pub use low_pass::{LowPass, Washout};
pub use moving_average::MovingAverage;
pub use notch::Notch;

/// Count of rejected (non-finite or overflowing) input samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SampleHealth {
    /// Samples rejected since construction or the last [`Filter::reset`] (saturating).
    pub rejected: u32,
    /// Whether the most recent `update` rejected its input (the output is held).
    pub holding: bool,
}

impl SampleHealth {
    pub(crate) fn accept(&mut self) {
        self.holding = false;
    }

    pub(crate) fn reject(&mut self) {
        self.rejected = self.rejected.saturating_add(1);
        self.holding = true;
    }
}

/// A single-input, single-output discrete filter.
pub trait Filter {
    /// Takes the next input sample and returns the output at this sample. A non-finite
    /// input leaves the state unchanged and returns the previous output.
    fn update(&mut self, input: Real) -> Real;
    /// Sets the state to the steady state of a constant input `input` (a non-finite
    /// value is ignored) and clears the [`SampleHealth`] counters.
    fn reset(&mut self, input: Real);
    /// The output of the last `update` (or the steady-state output after `reset`).
    fn output(&self) -> Real;
    /// Rejected-sample counters.
    fn health(&self) -> SampleHealth;
}

/// Checks a sample period `T > 0` and a frequency `0 < f < f_max · (1 / T)`.
pub(crate) fn check_frequency(
    parameter: &'static str,
    frequency_hz: Real,
    sample_period_s: Real,
    max_fraction_of_sample_rate: Real,
) -> Result<(), crate::FbwError> {
    crate::error::positive("sample_period_s", sample_period_s)?;
    crate::error::positive(parameter, frequency_hz)?;
    if frequency_hz * sample_period_s < max_fraction_of_sample_rate {
        Ok(())
    } else {
        Err(crate::FbwError::InvalidParameter {
            parameter,
            value: frequency_hz,
            reason: if max_fraction_of_sample_rate == 0.5 {
                "must lie below the Nyquist frequency 1 / (2 T)"
            } else {
                "must lie below 1 / (3 T) (the delay line needs at least 1.5 samples per half period)"
            },
        })
    }
}
