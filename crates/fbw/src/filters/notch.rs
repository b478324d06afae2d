//! Notch filter against a structural mode (METHODS §3.6, [B 6.8]).
//!
//! # Equations
//! Continuous notch at ω₀ = 2π f₀ \[rad/s\] with damping ζ (ζ = 1 in [B 6.8]):
//!
//! ```text
//! N(s) = (s² + ω₀²) / (s² + 2ζω₀ s + ω₀²)
//! ```
//!
//! Discretized by the bilinear (Tustin) map with frequency pre-warping,
//! `s = K (z − 1)/(z + 1)`, `K = ω₀ / tan(ω₀ T / 2)`, so that the discrete frequency
//! ω₀ maps exactly onto the continuous ω₀ and the zeros sit on the unit circle at
//! `z = e^{±jω₀T}`: the discrete filter nulls the mode frequency itself. (With the plain
//! `K = 2/T` the null lands at `(2/T) atan(ω₀T/2) < ω₀` — 6.41 Hz for a 6.5 Hz mode at
//! 100 Hz — and the attenuation at the mode is far weaker; the weakness [B §6.6] met.)
//! With `Ω = ω₀/K = tan(ω₀T/2)`, divided by `a0 = 1 + 2ζΩ + Ω²`:
//!
//! ```text
//! b0 = b2 = (1 + Ω²)/a0,   b1 = a1 = 2(Ω² − 1)/a0,   a2 = (1 − 2ζΩ + Ω²)/a0
//! ```
//!
//! DC gain 1, gain 1 at the Nyquist frequency, gain 0 at f₀; any other discrete
//! frequency ω has the gain of the continuous notch at `K tan(ωT/2)`.
use super::{check_frequency, Biquad, Filter, SampleHealth};
use crate::error::positive;
use crate::math::Real;
use crate::FbwError;

/// Pre-warped Tustin notch `(s² + ω₀²)/(s² + 2ζω₀ s + ω₀²)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Notch {
    section: Biquad,
    centre_hz: Real,
    damping: Real,
}

impl Notch {
    /// The notch of [B 6.8] (ζ = 1) at `centre_hz`, sampled every `sample_period_s`;
    /// requires `0 < f₀ < 1/(2T)`.
    pub fn new(centre_hz: Real, sample_period_s: Real) -> Result<Self, FbwError> {
        Self::with_damping(centre_hz, 1.0, sample_period_s)
    }

    /// Notch with damping ζ > 0 (the −3 dB width of the continuous notch is 2ζω₀).
    pub fn with_damping(
        centre_hz: Real,
        damping: Real,
        sample_period_s: Real,
    ) -> Result<Self, FbwError> {
        check_frequency("centre_hz", centre_hz, sample_period_s, 0.5)?;
        let zeta = positive("damping", damping)?;
        let omega = crate::math::tan(crate::math::consts::PI * centre_hz * sample_period_s);
        let o2 = omega * omega;
        let b = [1.0 + o2, 2.0 * (o2 - 1.0), 1.0 + o2];
        let a = [
            1.0 + 2.0 * zeta * omega + o2,
            2.0 * (o2 - 1.0),
            1.0 - 2.0 * zeta * omega + o2,
        ];
        Ok(Self {
            section: Biquad::from_coefficients(b, a)?,
            centre_hz,
            damping: zeta,
        })
    }

    /// Centre frequency f₀ \[Hz\].
    pub fn centre_hz(&self) -> Real {
        self.centre_hz
    }

    /// Damping ζ.
    pub fn damping(&self) -> Real {
        self.damping
    }

    /// The underlying second-order section.
    pub fn section(&self) -> &Biquad {
        &self.section
    }
}

impl Filter for Notch {
    fn update(&mut self, input: Real) -> Real {
        self.section.update(input)
    }

    fn reset(&mut self, input: Real) {
        self.section.reset(input);
    }

    fn output(&self) -> Real {
        self.section.output()
    }

    fn health(&self) -> SampleHealth {
        self.section.health()
    }
}
