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

/// Square root (correctly rounded, as IEEE 754 requires: every implementation gives the
/// same bits). With the crate feature `core-float-math` (the firmware build, which
/// compiles `core` itself and may use its unstable float functions) it is the FPU's
/// `vsqrt.f32` on a Cortex-M4F, one instruction instead of libm's 69.
#[inline]
pub fn sqrt(x: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    return libm::sqrt(x);
    #[cfg(all(feature = "f32", feature = "core-float-math"))]
    return core::f32::math::sqrt(x);
    #[cfg(all(feature = "f32", not(feature = "core-float-math")))]
    return libm::sqrtf(x);
}

unary! {
    /// Arc tangent.
    atan => atan, atanf;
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
    return sincos_f32(x);
}

/// Sine.
#[inline]
pub fn sin(x: Real) -> Real {
    sincos(x).0
}

/// Cosine.
#[inline]
pub fn cos(x: Real) -> Real {
    sincos(x).1
}

/// Tangent.
#[inline]
pub fn tan(x: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    return libm::tan(x);
    #[cfg(feature = "f32")]
    {
        let (s, c) = sincos_f32(x);
        s / c
    }
}

/// Largest |x| reduced in single precision by [`sincos_f32`]; beyond, `libm::sincosf`.
#[cfg(feature = "f32")]
const SINCOS_F32_REDUCED_MAX: f32 = 8192.0;

/// Sine and cosine in single precision throughout (libm's `sinf`/`cosf` evaluate in
/// double precision, which a single-precision FPU emulates in software at about 1 200
/// instructions a call on a Cortex-M4F).
///
/// `x = k π/2 + r`, `|r| ≤ π/4`, with π/2 split in three parts (1.5703125 +
/// 4.837512969970703125e-4 + 7.549789954891882e-8; the first two have few enough
/// significant bits that `k` times them is exact for |k| < 2¹³); then the
/// single-precision minimax polynomials of the Cephes library (S. L. Moshier,
/// *Methods and Programs for Mathematical Functions*, 1989) on `[−π/4, π/4]`:
/// `sin r = r + r³ (s₁ + r² (s₂ + r² s₃))`, `cos r = 1 − r²/2 + r⁴ (c₁ + r² (c₂ + r² c₃))`,
/// and the quadrant `k mod 4` picks the signs. Within 2 ulp of the exact values for
/// |x| ≤ 8192 (test against libm's double precision); NaN for a non-finite x.
#[cfg(feature = "f32")]
#[allow(clippy::excessive_precision)] // the constants as published
fn sincos_f32(x: f32) -> (f32, f32) {
    const TWO_OVER_PI: f32 = core::f32::consts::FRAC_2_PI;
    const PIO2_1: f32 = 1.570_312_5;
    const PIO2_2: f32 = 4.837_512_969_970_703e-4;
    const PIO2_3: f32 = 7.549_789_954_891_882e-8;
    const S1: f32 = -1.666_665_461_1e-1;
    const S2: f32 = 8.332_160_873_6e-3;
    const S3: f32 = -1.951_529_589_1e-4;
    const C1: f32 = 4.166_664_568_298_827e-2;
    const C2: f32 = -1.388_731_625_493_765e-3;
    const C3: f32 = 2.443_315_711_809_948e-5;
    if !(x.abs() <= SINCOS_F32_REDUCED_MAX) {
        return libm::sincosf(x);
    }
    // The nearest integer by adding and taking away 1.5 · 2²³ (exact for |x 2/π| < 2²²;
    // a tie goes to the even integer, where either is as good): libm's `roundf` took
    // about 35 instructions more a call on the Cortex-M4F.
    const ROUNDING: f32 = 12_582_912.0;
    let k = (x * TWO_OVER_PI + ROUNDING) - ROUNDING;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let s = r + r * z * (S1 + z * (S2 + z * S3));
    let c = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * C3));
    match (k as i32) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(all(test, feature = "f32"))]
mod tests {
    use super::*;

    /// The error in units of the last place of the exact (double-precision) value.
    fn ulps(got: f32, exact: f64) -> f64 {
        let ulp = f64::from(f32::EPSILON) * exact.abs().max(f64::from(f32::MIN_POSITIVE));
        ((f64::from(got) - exact) / ulp).abs()
    }

    #[test]
    fn single_precision_sine_and_cosine_are_within_two_ulps_of_libm_double() {
        let mut worst = 0.0_f64;
        for k in -200_000..=200_000 {
            let x = k as f32 * 1.0e-4; // [−20, 20] rad, every quadrant many times
            let (s, c) = sincos(x);
            let (se, ce) = libm::sincos(f64::from(x));
            // Near a zero of the function, count against the argument's scale.
            let scale = |e: f64| e.abs().max(1e-3);
            worst = worst.max(ulps(s, se) * se.abs() / scale(se));
            worst = worst.max(ulps(c, ce) * ce.abs() / scale(ce));
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
        assert!(sin(f32::NAN).is_nan() && cos(f32::INFINITY).is_nan());
        let big = 1.0e6_f32;
        assert!((f64::from(sin(big)) - libm::sin(f64::from(big))).abs() < 1e-6);
    }

    #[test]
    fn single_precision_hypot_is_within_two_ulps_and_never_overflows_early() {
        let mut worst = 0.0_f64;
        for i in -60..=60 {
            for j in 0..=40 {
                let x = 1.37_f32 * (i as f32) * 10f32.powi(j % 7 - 3);
                let y = -0.71_f32 * (j as f32 + 0.5);
                let exact = libm::hypot(f64::from(x), f64::from(y));
                worst = worst.max(ulps(hypot(x, y), exact));
            }
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
        assert_eq!(hypot(3.0e30, 4.0e30), 5.0e30); // x² alone would overflow
        assert_eq!(hypot(0.0, -0.0), 0.0);
        assert_eq!(hypot(f32::NAN, f32::INFINITY), f32::INFINITY);
        assert!(hypot(f32::NAN, 1.0).is_nan());
    }
}

/// `√(x² + y²)` without overflow.
#[inline]
pub fn hypot(x: Real, y: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    return libm::hypot(x, y);
    #[cfg(feature = "f32")]
    return hypot_f32(x, y);
}

/// `√(x² + y²)` in single precision throughout (libm's `hypotf` sums the squares in
/// double precision): `m √(1 + (n/m)²)` with `m = max(|x|, |y|)`, `n = min(|x|, |y|)`,
/// so nothing overflows or underflows before the result does; within 2 ulp; +∞ if either
/// is infinite, else NaN if either is NaN.
#[cfg(feature = "f32")]
fn hypot_f32(x: f32, y: f32) -> f32 {
    let (a, b) = (x.abs(), y.abs());
    if a == f32::INFINITY || b == f32::INFINITY {
        return f32::INFINITY;
    }
    let (m, n) = if a >= b { (a, b) } else { (b, a) };
    if !(m > 0.0) {
        // Both zero, or a NaN.
        return m + n;
    }
    let q = n / m;
    m * sqrt(1.0 + q * q)
}
