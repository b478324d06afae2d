//! Second-order section (biquad) in direct form II transposed.
//!
//! # Equations
//! ```text
//!          b0 + b1 z⁻¹ + b2 z⁻²
//! H(z) = ------------------------          (coefficients normalized so that a0 = 1)
//!          1 + a1 z⁻¹ + a2 z⁻²
//!
//! y[k]    = b0 x[k] + s1[k−1]
//! s1[k]   = b1 x[k] − a1 y[k] + s2[k−1]
//! s2[k]   = b2 x[k] − a2 y[k]
//! ```
//! Stability (both poles strictly inside the unit circle) is checked at construction
//! with the Jury conditions `|a2| < 1`, `|a1| < 1 + a2`. The steady state of a constant
//! input x₀ is `y = H(1) x₀`, `s2 = (b2 − a2 H(1)) x₀`, `s1 = (b1 − a1 H(1)) x₀ + s2`.
use super::{Filter, SampleHealth};
use crate::math::Real;
use crate::FbwError;

/// A stable second-order IIR section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Biquad {
    b: [Real; 3],
    a: [Real; 2],
    s1: Real,
    s2: Real,
    output: Real,
    health: SampleHealth,
}

impl Biquad {
    /// Section with numerator `b = [b0, b1, b2]` and denominator `a = [a0, a1, a2]`
    /// (divided through by `a0 ≠ 0`), starting at rest. Fails on non-finite coefficients
    /// or poles on or outside the unit circle.
    pub fn from_coefficients(b: [Real; 3], a: [Real; 3]) -> Result<Self, FbwError> {
        for (parameter, value) in [
            ("b0", b[0]),
            ("b1", b[1]),
            ("b2", b[2]),
            ("a0", a[0]),
            ("a1", a[1]),
            ("a2", a[2]),
        ] {
            if !value.is_finite() {
                return Err(FbwError::InvalidParameter {
                    parameter,
                    value,
                    reason: "must be finite",
                });
            }
        }
        if a[0] == 0.0 {
            return Err(FbwError::InvalidParameter {
                parameter: "a0",
                value: a[0],
                reason: "must be non-zero",
            });
        }
        let nb = [b[0] / a[0], b[1] / a[0], b[2] / a[0]];
        let na = [a[1] / a[0], a[2] / a[0]];
        if !(na[1].abs() < 1.0 && na[0].abs() < 1.0 + na[1]) || nb.iter().any(|v| !v.is_finite()) {
            return Err(FbwError::InvalidParameter {
                parameter: "a1",
                value: na[0],
                reason: "poles must lie strictly inside the unit circle (|a2| < 1, |a1| < 1 + a2)",
            });
        }
        Ok(Self {
            b: nb,
            a: na,
            s1: 0.0,
            s2: 0.0,
            output: 0.0,
            health: SampleHealth::default(),
        })
    }

    /// Normalized numerator `[b0, b1, b2]`.
    pub fn numerator(&self) -> [Real; 3] {
        self.b
    }

    /// Normalized denominator `[1, a1, a2]`.
    pub fn denominator(&self) -> [Real; 3] {
        [1.0, self.a[0], self.a[1]]
    }

    /// DC gain `H(1) = (b0 + b1 + b2) / (1 + a1 + a2)` (finite: the poles are inside the
    /// unit circle).
    pub fn dc_gain(&self) -> Real {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }
}

impl Filter for Biquad {
    fn update(&mut self, input: Real) -> Real {
        let y = self.b[0] * input + self.s1;
        let s1 = self.b[1] * input - self.a[0] * y + self.s2;
        let s2 = self.b[2] * input - self.a[1] * y;
        if input.is_finite() && y.is_finite() && s1.is_finite() && s2.is_finite() {
            self.output = y;
            self.s1 = s1;
            self.s2 = s2;
            self.health.accept();
        } else {
            self.health.reject();
        }
        self.output
    }

    fn reset(&mut self, input: Real) {
        let g = self.dc_gain();
        let y = g * input;
        let s2 = (self.b[2] - self.a[1] * g) * input;
        let s1 = (self.b[1] - self.a[0] * g) * input + s2;
        if y.is_finite() && s1.is_finite() && s2.is_finite() {
            self.output = y;
            self.s1 = s1;
            self.s2 = s2;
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
