//! Small dense matrices for discrete-time control design: the exact zero-order-hold
//! discretization and the discrete algebraic Riccati equation (METHODS §5).
//!
//! # Zero-order hold
//! For `ẋ = A x + B u` with `u` held over `[0, T]`, `x(T) = A_d x(0) + B_d u` with
//! `[A_d B_d; 0 I] = exp([A B; 0 0] T)` (the augmented matrix exponential). The
//! exponential is computed by scaling and squaring: `M = [A B; 0 0] T / 2^s` with `s` the
//! smallest integer making `‖M‖₁ ≤ 1/2`, then the Taylor series `Σ_{k≤K} M^k / k!` until
//! the next term is below `1e-18` relative to the sum (K ≤ 30; with `‖M‖₁ ≤ 1/2` the
//! truncation error is below `2^-30`), then `s` squarings. At `T` = 1 ms and the rates
//! of an aircraft model (`‖A T‖₁` well below 1) there are no squarings and about ten
//! terms.
//!
//! # Discrete Riccati equation
//! `P = Aᵀ P A − Aᵀ P B (R + Bᵀ P B)⁻¹ Bᵀ P A + Q` on these matrices, solved by
//! [`crate::riccati::dare`] (structure-preserving doubling on faer; each step doubles the
//! horizon, so a 1 ms model with 100 s time constants needs about 17 steps). Requires
//! (A, B) stabilizable and (A, Q^½) detectable; the result is checked by its residual.
//!
//! Matrices are row-major `Vec<f64>` with their dimensions ([`Mat`]); sizes here are
//! tens, so the plain triple loops are the fast choice.

/// A dense row-major matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct Mat {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Entries, row by row.
    pub data: Vec<f64>,
}

impl Mat {
    /// The `rows × cols` zero matrix.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Self {
            rows,
            cols,
            data: vec![0.0; rows * cols],
        }
    }

    /// The `n × n` identity.
    pub fn identity(n: usize) -> Self {
        let mut m = Self::zeros(n, n);
        for i in 0..n {
            m.data[i * n + i] = 1.0;
        }
        m
    }

    /// A matrix from a function of (row, column).
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> f64) -> Self {
        let mut m = Self::zeros(rows, cols);
        for i in 0..rows {
            for j in 0..cols {
                m.data[i * cols + j] = f(i, j);
            }
        }
        m
    }

    /// A diagonal matrix.
    pub fn diag(d: &[f64]) -> Self {
        Self::from_fn(d.len(), d.len(), |i, j| if i == j { d[i] } else { 0.0 })
    }

    /// Entry (i, j).
    #[inline]
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.cols + j]
    }

    /// Mutable entry (i, j).
    #[inline]
    pub fn at_mut(&mut self, i: usize, j: usize) -> &mut f64 {
        &mut self.data[i * self.cols + j]
    }

    /// The transpose.
    pub fn t(&self) -> Self {
        Self::from_fn(self.cols, self.rows, |i, j| self.at(j, i))
    }

    /// `self · other`.
    pub fn mul(&self, other: &Self) -> Self {
        assert_eq!(self.cols, other.rows, "matrix product dimensions");
        let mut out = Self::zeros(self.rows, other.cols);
        for i in 0..self.rows {
            for k in 0..self.cols {
                let a = self.at(i, k);
                if a == 0.0 {
                    continue;
                }
                let row = &other.data[k * other.cols..(k + 1) * other.cols];
                let o = &mut out.data[i * other.cols..(i + 1) * other.cols];
                for (oj, bj) in o.iter_mut().zip(row) {
                    *oj += a * bj;
                }
            }
        }
        out
    }

    /// `self · v`.
    pub fn mul_vec(&self, v: &[f64]) -> Vec<f64> {
        (0..self.rows)
            .map(|i| {
                self.data[i * self.cols..(i + 1) * self.cols]
                    .iter()
                    .zip(v)
                    .map(|(a, b)| a * b)
                    .sum()
            })
            .collect()
    }

    /// `self + s · other`.
    pub fn add_scaled(&self, s: f64, other: &Self) -> Self {
        assert_eq!((self.rows, self.cols), (other.rows, other.cols));
        Self {
            rows: self.rows,
            cols: self.cols,
            data: self
                .data
                .iter()
                .zip(&other.data)
                .map(|(a, b)| a + s * b)
                .collect(),
        }
    }

    /// `s · self`.
    pub fn scale(&self, s: f64) -> Self {
        Self {
            rows: self.rows,
            cols: self.cols,
            data: self.data.iter().map(|a| s * a).collect(),
        }
    }

    /// The largest absolute column sum.
    pub fn norm1(&self) -> f64 {
        (0..self.cols)
            .map(|j| (0..self.rows).map(|i| self.at(i, j).abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    /// The largest absolute entry.
    pub fn max_abs(&self) -> f64 {
        self.data.iter().fold(0.0, |m, a| m.max(a.abs()))
    }

    /// `(self + selfᵀ)/2`.
    pub fn symmetrized(&self) -> Self {
        Self::from_fn(self.rows, self.cols, |i, j| {
            0.5 * (self.at(i, j) + self.at(j, i))
        })
    }

    /// `self⁻¹ · rhs` by Gaussian elimination with partial pivoting; `None` when a pivot
    /// is below `1e-300` or not finite (singular).
    pub fn solve(&self, rhs: &Self) -> Option<Self> {
        assert_eq!(self.rows, self.cols, "solve needs a square matrix");
        assert_eq!(self.rows, rhs.rows, "solve dimensions");
        let n = self.rows;
        let m = rhs.cols;
        let mut a = self.data.clone();
        let mut b = rhs.data.clone();
        for c in 0..n {
            let (p, big) = (c..n)
                .map(|r| (r, a[r * n + c].abs()))
                .fold((c, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
            if !(big > 1e-300 && big.is_finite()) {
                return None;
            }
            if p != c {
                for j in 0..n {
                    a.swap(c * n + j, p * n + j);
                }
                for j in 0..m {
                    b.swap(c * m + j, p * m + j);
                }
            }
            let piv = a[c * n + c];
            for r in c + 1..n {
                let f = a[r * n + c] / piv;
                if f == 0.0 {
                    continue;
                }
                for j in c..n {
                    a[r * n + j] -= f * a[c * n + j];
                }
                for j in 0..m {
                    b[r * m + j] -= f * b[c * m + j];
                }
            }
        }
        for c in (0..n).rev() {
            let piv = a[c * n + c];
            for j in 0..m {
                let mut s = b[c * m + j];
                for k in c + 1..n {
                    s -= a[c * n + k] * b[k * m + j];
                }
                b[c * m + j] = s / piv;
            }
        }
        Some(Self {
            rows: n,
            cols: m,
            data: b,
        })
    }

    /// The inverse, `None` when singular.
    pub fn inverse(&self) -> Option<Self> {
        self.solve(&Self::identity(self.rows))
    }
}

/// `exp(M)` by scaling and squaring with a Taylor series (module header).
pub fn expm(m: &Mat) -> Mat {
    assert_eq!(m.rows, m.cols, "expm needs a square matrix");
    let n = m.rows;
    let norm = m.norm1();
    let mut s = 0u32;
    while norm / f64::from(1u32 << s.min(30)) > 0.5 && s < 60 {
        s += 1;
    }
    let scaled = m.scale(0.5f64.powi(s as i32));
    let mut sum = Mat::identity(n);
    let mut term = Mat::identity(n);
    for k in 1..=30 {
        term = term.mul(&scaled).scale(1.0 / k as f64);
        sum = sum.add_scaled(1.0, &term);
        if term.max_abs() <= 1e-18 * sum.max_abs() {
            break;
        }
    }
    for _ in 0..s {
        sum = sum.mul(&sum);
    }
    sum
}

/// The exact zero-order-hold discretization `(A_d, B_d)` of `(A, B)` over `t_s`
/// (module header).
pub fn zoh(a: &Mat, b: &Mat, t_s: f64) -> (Mat, Mat) {
    let (n, m) = (a.rows, b.cols);
    let aug = Mat::from_fn(n + m, n + m, |i, j| {
        if i >= n {
            0.0
        } else if j < n {
            a.at(i, j) * t_s
        } else {
            b.at(i, j - n) * t_s
        }
    });
    let e = expm(&aug);
    (
        Mat::from_fn(n, n, |i, j| e.at(i, j)),
        Mat::from_fn(n, m, |i, j| e.at(i, n + j)),
    )
}

/// The residual `‖Aᵀ P A − Aᵀ P B (R + Bᵀ P B)⁻¹ Bᵀ P A + Q − P‖_max` of a DARE solution.
pub fn dare_residual(a: &Mat, b: &Mat, q: &Mat, r: &Mat, p: &Mat) -> f64 {
    let at = a.t();
    let pb = p.mul(b);
    let s = r.add_scaled(1.0, &b.t().mul(&pb));
    let Some(k) = s.solve(&pb.t().mul(a)) else {
        return f64::INFINITY;
    };
    let rhs = at
        .mul(p)
        .mul(a)
        .add_scaled(-1.0, &at.mul(&pb).mul(&k))
        .add_scaled(1.0, q);
    rhs.add_scaled(-1.0, p).max_abs()
}

/// The stabilizing solution of the discrete Riccati equation (module header), by
/// [`crate::riccati::dare`]; `None` when that fails (not stabilizable or detectable, a
/// singular `I + G H`, no convergence).
pub fn dare(a: &Mat, b: &Mat, q: &Mat, r: &Mat) -> Option<Mat> {
    let to = |m: &Mat| faer::Mat::<f64>::from_fn(m.rows, m.cols, |i, j| m.at(i, j));
    let sol = crate::riccati::dare(&to(a), &to(b), &to(q), &to(r)).ok()?;
    let p = &sol.p;
    Some(Mat::from_fn(p.nrows(), p.ncols(), |i, j| p[(i, j)]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoh_of_a_scalar_lag_is_exact() {
        // ẋ = −x/τ + u/τ: A_d = e^{−T/τ}, B_d = 1 − e^{−T/τ}.
        let (tau, t) = (0.25, 0.001);
        let (ad, bd) = zoh(&Mat::diag(&[-1.0 / tau]), &Mat::diag(&[1.0 / tau]), t);
        let e = (-t / tau).exp();
        assert!((ad.at(0, 0) - e).abs() < 1e-15);
        assert!((bd.at(0, 0) - (1.0 - e)).abs() < 1e-15);
    }

    #[test]
    fn zoh_of_a_double_integrator_is_exact() {
        // ẍ = u: A_d = [1 T; 0 1], B_d = [T²/2; T], with squarings (T = 10 s).
        let a = Mat::from_fn(2, 2, |i, j| if i == 0 && j == 1 { 1.0 } else { 0.0 });
        let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 1.0 } else { 0.0 });
        let (ad, bd) = zoh(&a, &b, 10.0);
        assert!((ad.at(0, 1) - 10.0).abs() < 1e-12 && (ad.at(0, 0) - 1.0).abs() < 1e-12);
        assert!((bd.at(0, 0) - 50.0).abs() < 1e-11 && (bd.at(1, 0) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn dare_of_a_scalar_matches_the_quadratic_formula() {
        // p = a²p − a²p²b²/(r + b²p) + q  ⇔  b² p² + (r(1 − a²) − q b²) p − q r = 0.
        let (a, b, q, r) = (1.2, 0.5, 2.0, 0.3);
        let p = dare(
            &Mat::diag(&[a]),
            &Mat::diag(&[b]),
            &Mat::diag(&[q]),
            &Mat::diag(&[r]),
        )
        .unwrap();
        let (qa, qb, qc) = (b * b, r * (1.0 - a * a) - q * b * b, -q * r);
        let exact = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        assert!((p.at(0, 0) - exact).abs() < 1e-10 * exact);
    }
}
