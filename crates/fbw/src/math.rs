//! The FBW's scalar type and the elementary functions it uses.
//!
//! [`Real`] is `f64` by default and `f32` with the crate feature `f32`, the flight build
//! for processors whose floating-point unit is single precision only (a Cortex-M4F
//! emulates every `f64` operation in software, at tens of instructions each). The
//! functions below are `libm`'s of the matching precision, so a build computes the same
//! bits on any IEEE-754 machine: the host build with `--features f32` reproduces the
//! firmware's commands exactly (`firmware/`, `scripts/run-firmware-pil`).
//!
//! The feature is for the flight build alone: enabling it in a workspace that also builds
//! the host simulator changes the simulator's FBW too (Cargo unifies features).

/// The FBW's floating-point type.
#[cfg(not(feature = "f32"))]
pub type Real = f64;
/// The FBW's floating-point type.
#[cfg(feature = "f32")]
pub type Real = f32;

/// Constants of [`Real`].
pub mod consts {
    #[cfg(feature = "f32")]
    pub use core::f32::consts::{FRAC_PI_2, PI, SQRT_2, TAU};
    #[cfg(not(feature = "f32"))]
    pub use core::f64::consts::{FRAC_PI_2, PI, SQRT_2, TAU};
}

macro_rules! unary {
    ($($(#[$doc:meta])* $name:ident => $f64:ident, $f32:ident;)*) => {$(
        $(#[$doc])*
        #[inline]
        pub fn $name(x: Real) -> Real {
            #[cfg(not(feature = "f32"))]
            return libm::$f64(x);
            #[cfg(feature = "f32")]
            return libm::$f32(x);
        }
    )*};
}

unary! {
    /// Sine.
    sin => sin, sinf;
    /// Cosine.
    cos => cos, cosf;
    /// Tangent.
    tan => tan, tanf;
    /// Arc tangent.
    atan => atan, atanf;
    /// Square root.
    sqrt => sqrt, sqrtf;
    /// Exponential.
    exp => exp, expf;
    /// Natural logarithm.
    log => log, logf;
    /// Rounding half away from zero.
    round => round, roundf;
}

/// Sine and cosine.
#[inline]
pub fn sincos(x: Real) -> (Real, Real) {
    #[cfg(not(feature = "f32"))]
    return libm::sincos(x);
    #[cfg(feature = "f32")]
    return libm::sincosf(x);
}

/// `√(x² + y²)` without overflow.
#[inline]
pub fn hypot(x: Real, y: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    return libm::hypot(x, y);
    #[cfg(feature = "f32")]
    return libm::hypotf(x, y);
}
