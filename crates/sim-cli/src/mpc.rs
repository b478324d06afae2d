//! The condensed model-predictive QP (METHODS §5, [S 53–55]) and its solution with
//! clarabel.
//!
//! # The problem
//! In deviations from the equilibrium (`x̃ = x − x₀`, `ũ = u − u₀`), with the discrete
//! model `x̃(k+1) = A x̃(k) + B ũ(k)`, the horizon `N`, the stage weight `Q`, the terminal
//! weight `P` and the input weight `R`:
//!
//! `min Σ_{k=1}^{N−1} (x̃_k − r)ᵀ Q (x̃_k − r) + (x̃_N − r)ᵀ P (x̃_N − r) + Σ_{k=0}^{N−1} ũ_kᵀ R ũ_k`
//!
//! subject to `u_min ≤ ũ_k ≤ u_max` and `|ũ_k − ũ_{k−1}| ≤ Δu_max` (`ũ_{−1}` the input
//! applied last), `r` the reference (held over the horizon).
//!
//! # Condensing [S 54–55]
//! `X = Φ x̃₀ + Γ U` with `Φ = [A; A²; …; A^N]` and `Γ` lower block-triangular, block
//! `(k, j) = A^{k−1−j} B` for `j < k`. Then the cost is `Uᵀ H U + 2 fᵀ U + const` with
//! `H = Γᵀ Q̄ Γ + R̄`, `f = Γᵀ Q̄ (Φ x̃₀ − r̄)` (`Q̄ = diag(Q, …, Q, P)`, `R̄ = diag(R, …)`),
//! solved as `min ½ Uᵀ H U + fᵀ U` subject to `G U ≤ w`:
//! `G = [I; −I; D; −D]`, `w = [u_max; −u_min; Δu_max + e ũ_{−1}; Δu_max − e ũ_{−1}]` with
//! `D` the first-difference matrix and `e` the first block of ones. The blocks of `H`
//! are accumulated from `G_i = A^i B` without forming `Γ`.
//!
//! # The solver
//! clarabel (an interior-point method) is set up once; each step only the values of `H`
//! (its dense upper triangle, a fixed pattern), `f` and `w` are overwritten
//! ([`clarabel::solver::DefaultSolver::update_P`] and friends), so there is no
//! allocation or symbolic factorization per step. clarabel has no warm start (interior
//! point methods restart from their central point), so none is used; the previous plan
//! is kept for the fallback instead ([`crate::mpc_controller`]). `Solved` and
//! `AlmostSolved` are accepted; every other status is returned to the caller.
use crate::discrete::Mat;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus,
};

/// The data of one MPC step (module header), all in deviation coordinates.
#[derive(Clone, Copy, Debug)]
pub struct MpcData<'a> {
    /// Discrete A (n × n).
    pub a: &'a Mat,
    /// Discrete B (n × m).
    pub b: &'a Mat,
    /// Stage weight Q (n × n, symmetric positive semi-definite).
    pub q: &'a Mat,
    /// Terminal weight P (n × n).
    pub p: &'a Mat,
    /// Input weight R (m × m, symmetric positive definite).
    pub r: &'a Mat,
    /// The initial state x̃₀.
    pub x0: &'a [f64],
    /// The reference r.
    pub x_ref: &'a [f64],
    /// Lower input bounds.
    pub u_min: &'a [f64],
    /// Upper input bounds.
    pub u_max: &'a [f64],
    /// Input-rate bounds per step (≥ 0).
    pub du_max: &'a [f64],
    /// The input applied last, ũ_{−1}.
    pub u_prev: &'a [f64],
}

/// A condensed QP: `min ½ Uᵀ H U + fᵀ U` subject to `G U ≤ w`.
#[derive(Clone, Debug, PartialEq)]
pub struct Condensed {
    /// Horizon N.
    pub horizon: usize,
    /// Inputs per step m.
    pub inputs: usize,
    /// Hessian (Nm × Nm).
    pub h: Mat,
    /// Linear term (Nm).
    pub f: Vec<f64>,
    /// Right-hand side of the constraints (4 Nm).
    pub w: Vec<f64>,
}

/// The constraint matrix `G = [I; −I; D; −D]` of a horizon (module header).
pub fn constraint_matrix(inputs: usize, horizon: usize) -> Mat {
    let nm = inputs * horizon;
    let mut g = Mat::zeros(4 * nm, nm);
    for i in 0..nm {
        *g.at_mut(i, i) = 1.0;
        *g.at_mut(nm + i, i) = -1.0;
        *g.at_mut(2 * nm + i, i) = 1.0;
        *g.at_mut(3 * nm + i, i) = -1.0;
        if i >= inputs {
            *g.at_mut(2 * nm + i, i - inputs) = -1.0;
            *g.at_mut(3 * nm + i, i - inputs) = 1.0;
        }
    }
    g
}

/// Condenses one step's data over `horizon` steps (module header).
pub fn condense(d: &MpcData<'_>, horizon: usize) -> Condensed {
    let (n, m) = (d.a.rows, d.b.cols);
    let nh = horizon.max(1);
    let nm = m * nh;
    // G_i = A^i B, i = 0..N−1, and the free response A^k x̃₀ − r, k = 1..N.
    let mut gs: Vec<Mat> = Vec::with_capacity(nh);
    gs.push(d.b.clone());
    for i in 1..nh {
        gs.push(d.a.mul(&gs[i - 1]));
    }
    let mut free: Vec<Vec<f64>> = Vec::with_capacity(nh);
    let mut xk = d.x0.to_vec();
    for _ in 0..nh {
        xk = d.a.mul_vec(&xk);
        free.push(xk.iter().zip(d.x_ref).map(|(x, r)| x - r).collect());
    }
    // W_k G_{k−1−j} for each k, j ≤ k−1, then the blocks of H and f.
    let weight = |k: usize| if k == nh { d.p } else { d.q };
    let mut h = Mat::zeros(nm, nm);
    let mut f = vec![0.0; nm];
    for k in 1..=nh {
        let wk = weight(k);
        let wfree = wk.mul_vec(&free[k - 1]);
        for j in 0..k {
            let wg = wk.mul(&gs[k - 1 - j]); // n × m
                                             // f_j += G_{k−1−j}ᵀ W_k free_k
            for c in 0..m {
                let s: f64 = wfree
                    .iter()
                    .enumerate()
                    .map(|(r, w)| gs[k - 1 - j].at(r, c) * w)
                    .sum();
                f[j * m + c] += s;
            }
            // H_{lj} += G_{k−1−l}ᵀ W_k G_{k−1−j} for l ≤ j (upper blocks), mirrored.
            for l in 0..=j {
                let gl = &gs[k - 1 - l];
                for c1 in 0..m {
                    for c2 in 0..m {
                        let mut s = 0.0;
                        for r in 0..n {
                            s += gl.at(r, c1) * wg.at(r, c2);
                        }
                        *h.at_mut(l * m + c1, j * m + c2) += s;
                        if l != j {
                            *h.at_mut(j * m + c2, l * m + c1) += s;
                        }
                    }
                }
            }
        }
    }
    for k in 0..nh {
        for c1 in 0..m {
            for c2 in 0..m {
                *h.at_mut(k * m + c1, k * m + c2) += d.r.at(c1, c2);
            }
        }
    }
    let mut w = vec![0.0; 4 * nm];
    for k in 0..nh {
        for c in 0..m {
            let i = k * m + c;
            w[i] = d.u_max[c];
            w[nm + i] = -d.u_min[c];
            let prev = if k == 0 { d.u_prev[c] } else { 0.0 };
            w[2 * nm + i] = d.du_max[c] + prev;
            w[3 * nm + i] = d.du_max[c] - prev;
        }
    }
    Condensed {
        horizon: nh,
        inputs: m,
        h,
        f,
        w,
    }
}

/// The cost `Uᵀ H U + 2 fᵀ U` of a plan under a condensed QP (the MPC cost without its
/// constant).
pub fn condensed_cost(c: &Condensed, u: &[f64]) -> f64 {
    let hu = c.h.mul_vec(u);
    u.iter()
        .zip(&hu)
        .zip(&c.f)
        .map(|((u, hu), f)| u * hu + 2.0 * f * u)
        .sum()
}

/// The outcome of one QP solve.
#[derive(Clone, Debug, PartialEq)]
pub struct QpSolution {
    /// clarabel's status.
    pub status: SolverStatus,
    /// The plan `U` (N m), valid when [`Self::accepted`].
    pub u: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
}

impl QpSolution {
    /// True for `Solved` and `AlmostSolved`.
    pub fn accepted(&self) -> bool {
        matches!(
            self.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        )
    }
}

/// The settings of every MPC solve: no presolve and no zero dropping (so the data can be
/// updated in place), quiet, at most `max_iter` iterations, the duality gap (absolute
/// and relative) and feasibility tolerances `tol` (clarabel's default is 1e-8), and no
/// equilibration (its scaling would be computed from the first step's data and kept;
/// without it the transition's QPs take 9 instead of 10 iterations at the median).
pub fn solver_settings(max_iter: u32, tol: f64) -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .max_iter(max_iter)
        .tol_gap_abs(tol)
        .tol_gap_rel(tol)
        .tol_feas(tol)
        .equilibrate_enable(false)
        .build()
        .unwrap_or_default()
}

/// A clarabel solver reused across steps (module header).
pub struct QpSolver {
    inputs: usize,
    horizon: usize,
    max_iter: u32,
    tol: f64,
    g: CscMatrix<f64>,
    solver: Option<DefaultSolver<f64>>,
    p_values: Vec<f64>,
}

impl std::fmt::Debug for QpSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpSolver")
            .field("inputs", &self.inputs)
            .field("horizon", &self.horizon)
            .finish_non_exhaustive()
    }
}

/// A dense matrix as a clarabel CSC matrix, its nonzeros only.
pub fn csc_of(m: &Mat) -> CscMatrix<f64> {
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..m.cols {
        for i in 0..m.rows {
            let v = m.at(i, j);
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m.rows, m.cols, colptr, rowval, nzval)
}

/// The full upper triangle of a square matrix as CSC (every entry stored, zeros too).
pub fn upper_csc(m: &Mat) -> CscMatrix<f64> {
    let n = m.rows;
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        for i in 0..=j {
            rowval.push(i);
            nzval.push(m.at(i, j));
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

impl QpSolver {
    /// A solver for `inputs` inputs over `horizon` steps ([`solver_settings`]).
    pub fn new(inputs: usize, horizon: usize, max_iter: u32, tol: f64) -> Self {
        Self {
            inputs,
            horizon,
            max_iter,
            tol,
            g: csc_of(&constraint_matrix(inputs, horizon)),
            solver: None,
            p_values: Vec::new(),
        }
    }

    /// Solves `c` (module header).
    pub fn solve(&mut self, c: &Condensed) -> QpSolution {
        assert_eq!((c.inputs, c.horizon), (self.inputs, self.horizon));
        let nm = self.inputs * self.horizon;
        let finite =
            c.h.data
                .iter()
                .chain(&c.f)
                .chain(&c.w)
                .all(|v| v.is_finite());
        if !finite {
            return QpSolution {
                status: SolverStatus::NumericalError,
                u: vec![0.0; nm],
                iterations: 0,
            };
        }
        self.p_values.clear();
        for j in 0..nm {
            for i in 0..=j {
                self.p_values.push(c.h.at(i, j));
            }
        }
        let updated = match self.solver.as_mut() {
            Some(s) => {
                s.update_P(&self.p_values).is_ok()
                    && s.update_q(&c.f).is_ok()
                    && s.update_b(&c.w).is_ok()
            }
            None => false,
        };
        if !updated {
            let p = upper_csc(&c.h);
            let cones = [NonnegativeConeT(4 * nm)];
            self.solver = DefaultSolver::new(
                &p,
                &c.f,
                &self.g,
                &c.w,
                &cones,
                solver_settings(self.max_iter, self.tol),
            )
            .ok();
        }
        let Some(s) = self.solver.as_mut() else {
            return QpSolution {
                status: SolverStatus::NumericalError,
                u: vec![0.0; nm],
                iterations: 0,
            };
        };
        s.solve();
        let sol = &s.solution;
        QpSolution {
            status: sol.status,
            u: sol.x.clone(),
            iterations: sol.iterations,
        }
    }
}
