//! Algebraic Riccati equations and the LQR and Kalman gains built on them (METHODS §3.5),
//! dense, on faer.
//!
//! - Continuous (CARE): `Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0`. Solved through the matrix
//!   sign function of the Hamiltonian `H = [[A, −G], [−Q, −Aᵀ]]`, `G = B R⁻¹ Bᵀ` (Newton
//!   iteration `Z ← (c Z + (c Z)⁻¹)/2` with determinant scaling `c = |det Z|^{−1/2n}`):
//!   the stabilizing `P` spans the stable invariant subspace `[I; P]`, the null space of
//!   `sign(H) + I`, so `[W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁]` (least squares).
//! - Discrete (DARE): `P = Aᵀ P A − Aᵀ P B (R + Bᵀ P B)⁻¹ Bᵀ P A + Q`, by the structure-
//!   preserving doubling algorithm: `A₀ = A, G₀ = B R⁻¹ Bᵀ, H₀ = Q`,
//!   `W = I + G H`, `A ← A W⁻¹ A`, `G ← G + A W⁻¹ G Aᵀ`, `H ← H + Aᵀ H W⁻¹ A`; `H → P`.
//! - LQR: `K = R⁻¹ Bᵀ P` (continuous), `K = (R + Bᵀ P B)⁻¹ Bᵀ P A` (discrete), `u = −K x`.
//! - Kalman: the dual problems, `P` of `(Aᵀ, Cᵀ, W, V)`: `L = P Cᵀ V⁻¹` (continuous);
//!   discrete predictor `L = A P Cᵀ (C P Cᵀ + V)⁻¹` (P the a-priori covariance).
//!
//! Every solution is returned with its residual, relative to the equation's terms; a
//! problem that is not stabilizable (or detectable) shows as no convergence or a
//! non-stabilizing result and is an error naming the reason: the closed loop of each
//! solution is checked, `A − B R⁻¹ Bᵀ P` Hurwitz (continuous) and
//! `A − B (R + Bᵀ P B)⁻¹ Bᵀ P A` Schur (discrete).
use crate::error::{Error, Result};
use faer::linalg::solvers::Solve;
use faer::Mat;

/// A dense matrix of the solvers.
pub type Matrix = Mat<f64>;

/// Iteration cap of both solvers.
pub const MAX_ITERATIONS: usize = 100;

/// A Riccati solution.
#[derive(Clone, Debug)]
pub struct RiccatiSolution {
    /// The stabilizing solution P (symmetric).
    pub p: Matrix,
    /// Largest entry of the equation's residual over the largest entry of its terms.
    pub relative_residual: f64,
    /// Iterations used.
    pub iterations: usize,
}

fn fail(reason: impl Into<String>) -> Error {
    Error::Run(format!("Riccati equation: {}", reason.into()))
}

fn max_abs(m: &Matrix) -> f64 {
    let mut x = 0.0_f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            x = x.max(m[(i, j)].abs());
        }
    }
    x
}

fn finite(m: &Matrix) -> bool {
    (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
}

/// `m⁻¹` by partial-pivoting LU, or an error when singular.
fn inverse(m: &Matrix, what: &str) -> Result<Matrix> {
    let n = m.nrows();
    let lu = m.partial_piv_lu();
    let inv = lu.solve(Mat::<f64>::identity(n, n));
    if finite(&inv) {
        Ok(inv)
    } else {
        Err(fail(format!("{what} is singular")))
    }
}

fn symmetrize(p: &Matrix) -> Matrix {
    Mat::from_fn(p.nrows(), p.ncols(), |i, j| 0.5 * (p[(i, j)] + p[(j, i)]))
}

fn check(a: &Matrix, b: &Matrix, q: &Matrix, r: &Matrix) -> Result<()> {
    let n = a.nrows();
    let m = b.ncols();
    let shape = |x: &Matrix| format!("{}×{}", x.nrows(), x.ncols());
    if a.ncols() != n || b.nrows() != n || q.nrows() != n || q.ncols() != n {
        return Err(fail(format!(
            "A must be n×n, B n×m, Q n×n (A {}, B {}, Q {})",
            shape(a),
            shape(b),
            shape(q)
        )));
    }
    if r.nrows() != m || r.ncols() != m {
        return Err(fail(format!(
            "R must be m×m with m = {m} the columns of B (R {})",
            shape(r)
        )));
    }
    if n == 0 || m == 0 {
        return Err(fail("empty system"));
    }
    if ![a, b, q, r].iter().all(|x| finite(x)) {
        return Err(fail("non-finite entries"));
    }
    Ok(())
}

/// The eigenvalues of `m` as (re, im).
fn eigenvalues(m: &Matrix) -> Result<Vec<(f64, f64)>> {
    let e = m
        .eigenvalues()
        .map_err(|e| fail(format!("closed-loop eigenvalues: {e:?}")))?;
    Ok(e.iter().map(|z| (z.re, z.im)).collect())
}

/// An error unless every eigenvalue of the closed loop `m` is stable: real part < 0
/// (continuous) or modulus < 1 (discrete).
fn stabilizing(m: &Matrix, discrete: bool) -> Result<()> {
    for (re, im) in eigenvalues(m)? {
        let (stable, what) = if discrete {
            (re.hypot(im) < 1.0, format!("modulus {:.3e}", re.hypot(im)))
        } else {
            (re < 0.0, format!("real part {re:.3e}"))
        };
        if !stable {
            return Err(fail(format!(
                "the solution is not stabilizing (closed-loop eigenvalue {re:.4} {im:+.4}j, \
                 {what}): not stabilizable or not detectable"
            )));
        }
    }
    Ok(())
}

/// `det(m)` magnitude through LU (product of U's diagonal).
fn abs_det(m: &Matrix) -> f64 {
    let lu = m.partial_piv_lu();
    let u = lu.U();
    let mut d = 1.0_f64;
    for i in 0..m.nrows() {
        d *= u[(i, i)].abs();
    }
    d
}

/// The continuous algebraic Riccati equation (module header).
pub fn care(a: &Matrix, b: &Matrix, q: &Matrix, r: &Matrix) -> Result<RiccatiSolution> {
    check(a, b, q, r)?;
    let n = a.nrows();
    let r_inv = inverse(r, "R")?;
    let g = b * &r_inv * b.transpose();
    let mut z = Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)],
        (true, false) => -g[(i, j - n)],
        (false, true) => -q[(i - n, j)],
        (false, false) => -a[(j - n, i - n)],
    });
    let mut iterations = 0;
    let mut converged = false;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let det = abs_det(&z);
        let c = if det.is_finite() && det > 0.0 {
            det.powf(-1.0 / (2.0 * n as f64))
        } else {
            1.0
        };
        let z_inv = inverse(&z, "the Hamiltonian (an eigenvalue on the imaginary axis)")?;
        let next = Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| {
            0.5 * (c * z[(i, j)] + z_inv[(i, j)] / c)
        });
        let change = max_abs(&(&next - &z)) / max_abs(&next).max(1e-300);
        z = next;
        if change < 1e-13 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(fail(format!(
            "the sign iteration did not converge in {MAX_ITERATIONS} iterations"
        )));
    }
    // [W12; W22 + I] P = −[W11 + I; W21].
    let lhs = Mat::<f64>::from_fn(2 * n, n, |i, j| {
        z[(i, j + n)] + if i >= n && i - n == j { 1.0 } else { 0.0 }
    });
    let rhs = Mat::<f64>::from_fn(2 * n, n, |i, j| {
        -(z[(i, j)] + if i == j { 1.0 } else { 0.0 })
    });
    let normal = lhs.transpose() * &lhs;
    let p = inverse(
        &normal,
        "the stable subspace (not stabilizable or detectable)",
    )? * lhs.transpose()
        * &rhs;
    let p = symmetrize(&p);
    let residual = a.transpose() * &p + &p * a - &p * &g * &p + q;
    let scale = max_abs(&(a.transpose() * &p))
        .max(max_abs(&(&p * &g * &p)))
        .max(max_abs(q))
        .max(1e-300);
    let sol = RiccatiSolution {
        relative_residual: max_abs(&residual) / scale,
        p,
        iterations,
    };
    if sol.relative_residual.is_nan() || sol.relative_residual >= 1e-6 {
        return Err(fail(format!(
            "no stabilizing solution (relative residual {:.1e})",
            sol.relative_residual
        )));
    }
    stabilizing(&(a - &g * &sol.p), false)?;
    Ok(sol)
}

/// The discrete algebraic Riccati equation (module header).
pub fn dare(a: &Matrix, b: &Matrix, q: &Matrix, r: &Matrix) -> Result<RiccatiSolution> {
    check(a, b, q, r)?;
    let n = a.nrows();
    let r_inv = inverse(r, "R")?;
    let mut ak = a.clone();
    let mut gk = b * &r_inv * b.transpose();
    let mut hk = q.clone();
    let eye = Mat::<f64>::identity(n, n);
    let mut iterations = 0;
    let mut converged = false;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let w_inv = inverse(&(&eye + &gk * &hk), "I + G H")?;
        let a_next = &ak * &w_inv * &ak;
        let g_next = &gk + &ak * &w_inv * &gk * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &w_inv * &ak;
        let change = max_abs(&(&h_next - &hk)) / max_abs(&h_next).max(1e-300);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if !finite(&hk) {
            return Err(fail("the doubling iteration diverged (not stabilizable)"));
        }
        if change < 1e-14 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(fail(format!(
            "the doubling iteration did not converge in {MAX_ITERATIONS} iterations"
        )));
    }
    let p = symmetrize(&hk);
    let s = r + b.transpose() * &p * b;
    let s_inv = inverse(&s, "R + Bᵀ P B")?;
    let atpb = a.transpose() * &p * b;
    let residual = a.transpose() * &p * a - &atpb * &s_inv * atpb.transpose() + q - &p;
    let scale = max_abs(&(a.transpose() * &p * a))
        .max(max_abs(&p))
        .max(1e-300);
    stabilizing(&(a - b * &s_inv * atpb.transpose()), true)?;
    Ok(RiccatiSolution {
        relative_residual: max_abs(&residual) / scale,
        p,
        iterations,
    })
}

/// Continuous LQR: `K = R⁻¹ Bᵀ P` (u = −K x) and the Riccati solution.
pub fn lqr(a: &Matrix, b: &Matrix, q: &Matrix, r: &Matrix) -> Result<(Matrix, RiccatiSolution)> {
    let sol = care(a, b, q, r)?;
    let k = inverse(r, "R")? * b.transpose() * &sol.p;
    Ok((k, sol))
}

/// Discrete LQR: `K = (R + Bᵀ P B)⁻¹ Bᵀ P A` (u = −K x) and the Riccati solution.
pub fn dlqr(a: &Matrix, b: &Matrix, q: &Matrix, r: &Matrix) -> Result<(Matrix, RiccatiSolution)> {
    let sol = dare(a, b, q, r)?;
    let s = r + b.transpose() * &sol.p * b;
    let k = inverse(&s, "R + Bᵀ P B")? * b.transpose() * &sol.p * a;
    Ok((k, sol))
}

/// Continuous Kalman gain `L = P Cᵀ V⁻¹` for `ẋ = A x + w`, `y = C x + v` with
/// covariances W, V (x̂̇ = A x̂ + L (y − C x̂)); P the steady error covariance.
pub fn kalman(a: &Matrix, c: &Matrix, w: &Matrix, v: &Matrix) -> Result<(Matrix, RiccatiSolution)> {
    let sol = care(&a.transpose().to_owned(), &c.transpose().to_owned(), w, v)?;
    let l = &sol.p * c.transpose() * inverse(v, "V")?;
    Ok((l, sol))
}

/// Discrete Kalman predictor gain `L = A P Cᵀ (C P Cᵀ + V)⁻¹`
/// (x̂ₖ₊₁ = A x̂ₖ + L (yₖ − C x̂ₖ)); P the steady a-priori covariance.
pub fn dkalman(
    a: &Matrix,
    c: &Matrix,
    w: &Matrix,
    v: &Matrix,
) -> Result<(Matrix, RiccatiSolution)> {
    let sol = dare(&a.transpose().to_owned(), &c.transpose().to_owned(), w, v)?;
    let s = c * &sol.p * c.transpose() + v;
    let l = a * &sol.p * c.transpose() * inverse(&s, "C P Cᵀ + V")?;
    Ok((l, sol))
}

/// A matrix from rows (tests, small designs).
pub fn from_rows(rows: &[&[f64]]) -> Matrix {
    let n = rows.len();
    let m = rows.first().map_or(0, |r| r.len());
    Mat::from_fn(n, m, |i, j| rows[i][j])
}
