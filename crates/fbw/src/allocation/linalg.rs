//! Small dense linear algebra on fixed-size arrays (no heap, no panics).
#![allow(clippy::needless_range_loop)] // index loops read like the matrix algebra they implement

use crate::math::Real;
/// Solves `G x = r` for a symmetric positive-definite `M × M` matrix `G` by Cholesky.
///
/// Returns `Err(ratio)` when a pivot `l_kk²` falls below `min_pivot_ratio` times its
/// diagonal entry `G_kk` (row k is, to that precision, a combination of the earlier
/// ones; scale-invariant per row), or when anything is not finite (`ratio = 0`).
pub(crate) fn cholesky_solve<const M: usize>(
    g: &[[Real; M]; M],
    r: &[Real; M],
    min_pivot_ratio: Real,
) -> Result<([Real; M], Real), Real> {
    let mut l = [[0.0 as Real; M]; M];
    let mut worst = 1.0 as Real;
    for k in 0..M {
        let mut d = g[k][k];
        for p in 0..k {
            d -= l[k][p] * l[k][p];
        }
        let ratio = if g[k][k] > 0.0 { d / g[k][k] } else { 0.0 };
        if !(ratio.is_finite() && ratio > min_pivot_ratio && d.is_finite()) {
            return Err(if ratio.is_finite() {
                ratio.max(0.0)
            } else {
                0.0
            });
        }
        worst = worst.min(ratio);
        let lkk = crate::math::sqrt(d);
        l[k][k] = lkk;
        for i in (k + 1)..M {
            let mut s = g[i][k];
            for p in 0..k {
                s -= l[i][p] * l[k][p];
            }
            l[i][k] = s / lkk;
        }
    }
    // L y = r, then Lᵀ x = y.
    let mut y = [0.0 as Real; M];
    for i in 0..M {
        let mut s = r[i];
        for p in 0..i {
            s -= l[i][p] * y[p];
        }
        y[i] = s / l[i][i];
    }
    let mut x = [0.0 as Real; M];
    for i in (0..M).rev() {
        let mut s = y[i];
        for p in (i + 1)..M {
            s -= l[p][i] * x[p];
        }
        x[i] = s / l[i][i];
    }
    if x.iter().all(|v| v.is_finite()) {
        Ok((x, worst))
    } else {
        Err(0.0)
    }
}
