//! The crate's one error type.
//!
//! Constructors validate their parameters once (finite, positive where a physical
//! quantity must be, frequencies below the Nyquist frequency, …) and return
//! [`FbwError::InvalidParameter`] naming the parameter, its value and the rule it broke.
//! Numerical outcomes of a step (an allocator that hit its iteration cap) are statuses
//! in the step's output, not errors; the few step functions that cannot produce an
//! answer at all (a singular `C Cᵀ`) return [`FbwError::Singular`].
use crate::math::Real;
use core::fmt;

/// Errors of the fly-by-wire blocks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FbwError {
    /// A configuration value broke its rule.
    InvalidParameter {
        /// Name of the parameter, with its unit (`time_constant_s`).
        parameter: &'static str,
        /// The value given (the first offending element for arrays).
        value: Real,
        /// The rule it broke (`must be finite and > 0`).
        reason: &'static str,
    },
    /// An input needed for the answer was NaN or infinite.
    NonFiniteInput {
        /// Name of the input.
        input: &'static str,
    },
    /// A matrix that must be inverted is singular or too close to it.
    Singular {
        /// Which matrix (`C Cᵀ`).
        matrix: &'static str,
        /// Smallest Cholesky pivot relative to its diagonal entry (0 … 1; small = singular).
        pivot_ratio: Real,
    },
}

impl fmt::Display for FbwError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FbwError::InvalidParameter {
                parameter,
                value,
                reason,
            } => write!(f, "{parameter}: {reason}, got {value}"),
            FbwError::NonFiniteInput { input } => write!(f, "{input}: not finite"),
            FbwError::Singular {
                matrix,
                pivot_ratio,
            } => write!(
                f,
                "{matrix} is singular (relative Cholesky pivot {pivot_ratio:e})"
            ),
        }
    }
}

impl core::error::Error for FbwError {}

/// Checks that `value` is finite and `> 0`.
pub(crate) fn positive(parameter: &'static str, value: Real) -> Result<Real, FbwError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(FbwError::InvalidParameter {
            parameter,
            value,
            reason: "must be finite and > 0",
        })
    }
}

/// Checks that `value` is finite and `>= 0`.
pub(crate) fn non_negative(parameter: &'static str, value: Real) -> Result<Real, FbwError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(FbwError::InvalidParameter {
            parameter,
            value,
            reason: "must be finite and >= 0",
        })
    }
}
