//! Cheap bounds for the hot paths of the derivative.
//!
//! `at_least(x, lo)` equals `x.max(lo)` and `at_most(x, hi)` equals `x.min(hi)` whenever the
//! bound is not NaN (a NaN `x` gives the bound). Written as one comparison and a select
//! they compile to a single `maxsd`/`minsd` on x86-64, where `f64::max`/`f64::min` add the
//! IEEE `maxNum` handling of a NaN in either argument. A NaN bound gives the bound or NaN
//! (never a panic); callers whose bounds may be NaN (unvalidated parameters) check the
//! result for finiteness as before.

/// `x`, or `lo` when `x < lo` or `x` is NaN.
#[inline(always)]
pub(crate) fn at_least(x: f64, lo: f64) -> f64 {
    if x > lo {
        x
    } else {
        lo
    }
}

/// `x`, or `hi` when `x > hi` or `x` is NaN.
#[inline(always)]
pub(crate) fn at_most(x: f64, hi: f64) -> f64 {
    if x < hi {
        x
    } else {
        hi
    }
}

/// `x` limited to `[lo, hi]`: `at_most(at_least(x, lo), hi)` (a NaN `x` gives `lo`).
#[inline(always)]
pub(crate) fn within(x: f64, lo: f64, hi: f64) -> f64 {
    at_most(at_least(x, lo), hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_to_f64_max_and_min_for_bounds_that_are_not_nan() {
        let xs = [
            f64::NEG_INFINITY,
            -1e300,
            -2.5,
            -0.0,
            0.0,
            1e-310,
            3.0,
            f64::INFINITY,
            f64::NAN,
        ];
        for &x in &xs {
            for &b in xs.iter().filter(|b| !b.is_nan()) {
                let same = |a: f64, c: f64| a == c || (a == 0.0 && c == 0.0);
                assert!(same(at_least(x, b), x.max(b)), "{x} {b}");
                assert!(same(at_most(x, b), x.min(b)), "{x} {b}");
                for &h in xs.iter().filter(|h| !h.is_nan() && **h >= b) {
                    assert!(same(within(x, b, h), x.max(b).min(h)), "{x} {b} {h}");
                }
            }
        }
    }
}
