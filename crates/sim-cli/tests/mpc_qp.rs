//! The condensed MPC QP (sim_cli::mpc) against independent formulations on seeded random
//! data: the uncondensed QP (states as variables, the dynamics as equality constraints,
//! solved by clarabel), the unconstrained optimum from the backward Riccati recursion of
//! the finite-horizon LQ problem, and the discrete Riccati solution (sim_cli::discrete)
//! against its defining equation and against a long backward recursion.
#![allow(clippy::needless_range_loop)] // matrix assembly reads best with indices
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT};
use fdm_core::random::{stream, Pcg32};
use sim_cli::discrete::{dare, dare_residual, zoh, Mat};
use sim_cli::mpc::{condense, condensed_cost, csc_of, solver_settings, MpcData, QpSolver};

struct Case {
    a: Mat,
    b: Mat,
    q: Mat,
    p: Mat,
    r: Mat,
    x0: Vec<f64>,
    x_ref: Vec<f64>,
    u_min: Vec<f64>,
    u_max: Vec<f64>,
    du_max: Vec<f64>,
    u_prev: Vec<f64>,
}

impl Case {
    fn data(&self) -> MpcData<'_> {
        MpcData {
            a: &self.a,
            b: &self.b,
            q: &self.q,
            p: &self.p,
            r: &self.r,
            x0: &self.x0,
            x_ref: &self.x_ref,
            u_min: &self.u_min,
            u_max: &self.u_max,
            du_max: &self.du_max,
            u_prev: &self.u_prev,
        }
    }
}

fn psd(rng: &mut Pcg32, n: usize, floor: f64) -> Mat {
    let l = Mat::from_fn(n, n, |_, _| rng.normal());
    l.mul(&l.t()).add_scaled(floor, &Mat::identity(n))
}

/// A random case; `tight` makes some bounds active.
fn case(rng: &mut Pcg32, n: usize, m: usize, tight: bool) -> Case {
    let a = Mat::from_fn(n, n, |i, j| {
        0.3 * rng.normal() / (n as f64).sqrt() + if i == j { 0.9 } else { 0.0 }
    });
    let b = Mat::from_fn(n, m, |_, _| rng.normal());
    let scale = if tight { 0.3 } else { 100.0 };
    let u_prev: Vec<f64> = (0..m).map(|_| 0.1 * rng.normal()).collect();
    Case {
        q: psd(rng, n, 0.1),
        p: psd(rng, n, 1.0),
        r: psd(rng, m, 0.5),
        x0: (0..n).map(|_| 3.0 * rng.normal()).collect(),
        x_ref: (0..n).map(|_| rng.normal()).collect(),
        u_min: (0..m).map(|_| -scale * (0.5 + rng.uniform())).collect(),
        u_max: (0..m).map(|_| scale * (0.5 + rng.uniform())).collect(),
        du_max: (0..m).map(|_| scale * (0.2 + rng.uniform())).collect(),
        u_prev,
        a,
        b,
    }
}

/// The uncondensed QP: variables `[u_0 … u_{N−1}, x_1 … x_N]`, the dynamics as
/// equalities, the same input and rate bounds.
fn solve_uncondensed(c: &Case, horizon: usize) -> (SolverStatus, Vec<f64>) {
    let (n, m) = (c.a.rows, c.b.cols);
    let (nu, nx) = (m * horizon, n * horizon);
    let nz = nu + nx;
    // Objective ½ zᵀ H z + gᵀ z with H = 2 blockdiag(R…, Q…, P), g = −2 W r.
    let mut h = Mat::zeros(nz, nz);
    let mut g = vec![0.0; nz];
    for k in 0..horizon {
        for i in 0..m {
            for j in 0..m {
                *h.at_mut(k * m + i, k * m + j) = 2.0 * c.r.at(i, j);
            }
        }
        let w = if k + 1 == horizon { &c.p } else { &c.q };
        let wr = w.mul_vec(&c.x_ref);
        for i in 0..n {
            for j in 0..n {
                *h.at_mut(nu + k * n + i, nu + k * n + j) = 2.0 * w.at(i, j);
            }
            g[nu + k * n + i] = -2.0 * wr[i];
        }
    }
    let h_upper = Mat::from_fn(nz, nz, |i, j| if i <= j { h.at(i, j) } else { 0.0 });
    // Equalities: x_{k+1} − A x_k − B u_k = 0 (x_0 given), then the inequalities.
    let rows = nx + 4 * nu;
    let mut a = Mat::zeros(rows, nz);
    let mut b = vec![0.0; rows];
    let ax0 = c.a.mul_vec(&c.x0);
    for k in 0..horizon {
        for i in 0..n {
            let r = k * n + i;
            *a.at_mut(r, nu + k * n + i) = 1.0;
            for j in 0..m {
                *a.at_mut(r, k * m + j) = -c.b.at(i, j);
            }
            if k == 0 {
                b[r] = ax0[i];
            } else {
                for j in 0..n {
                    *a.at_mut(r, nu + (k - 1) * n + j) = -c.a.at(i, j);
                }
            }
        }
    }
    for k in 0..horizon {
        for j in 0..m {
            let v = k * m + j;
            let base = nx;
            *a.at_mut(base + v, v) = 1.0;
            b[base + v] = c.u_max[j];
            *a.at_mut(base + nu + v, v) = -1.0;
            b[base + nu + v] = -c.u_min[j];
            *a.at_mut(base + 2 * nu + v, v) = 1.0;
            *a.at_mut(base + 3 * nu + v, v) = -1.0;
            if k == 0 {
                b[base + 2 * nu + v] = c.du_max[j] + c.u_prev[j];
                b[base + 3 * nu + v] = c.du_max[j] - c.u_prev[j];
            } else {
                *a.at_mut(base + 2 * nu + v, v - m) = -1.0;
                *a.at_mut(base + 3 * nu + v, v - m) = 1.0;
                b[base + 2 * nu + v] = c.du_max[j];
                b[base + 3 * nu + v] = c.du_max[j];
            }
        }
    }
    let p: CscMatrix<f64> = csc_of(&h_upper);
    let cones = [ZeroConeT(nx), NonnegativeConeT(4 * nu)];
    let mut s = DefaultSolver::new(&p, &g, &csc_of(&a), &b, &cones, solver_settings(200, 1e-10))
        .expect("uncondensed QP set-up");
    s.solve();
    (s.solution.status, s.solution.x[..nu].to_vec())
}

/// The unconstrained optimum by the backward Riccati recursion of the finite-horizon LQ
/// problem with a constant reference (an affine value function `xᵀ S x − 2 sᵀ x`).
fn unconstrained_lq(c: &Case, horizon: usize) -> Vec<f64> {
    let (n, m) = (c.a.rows, c.b.cols);
    // V_N(x) = (x − r)ᵀ P (x − r): S = P, s = P r.
    let mut s_mat = c.p.clone();
    let mut s_vec = c.p.mul_vec(&c.x_ref);
    let mut gains: Vec<(Mat, Vec<f64>)> = Vec::new();
    for k in (0..horizon).rev() {
        // u_k = −K x_k + k_ff with K = (R + Bᵀ S B)⁻¹ Bᵀ S A, k_ff = (R + Bᵀ S B)⁻¹ Bᵀ s.
        let bt = c.b.t();
        let h = c.r.add_scaled(1.0, &bt.mul(&s_mat).mul(&c.b));
        let k_mat = h.solve(&bt.mul(&s_mat).mul(&c.a)).unwrap();
        let kff = h
            .solve(&Mat::from_fn(m, 1, |i, _| bt.mul_vec(&s_vec)[i]))
            .unwrap()
            .data;
        gains.push((k_mat.clone(), kff.clone()));
        if k == 0 {
            break;
        }
        // Closed loop A_c = A − B K; V_k(x) = stage (x − r)ᵀQ(x − r) + uᵀRu + V_{k+1}(A x + B u).
        let acl = c.a.add_scaled(-1.0, &c.b.mul(&k_mat));
        let bk = c.b.mul_vec(&kff);
        let new_s =
            c.q.add_scaled(1.0, &k_mat.t().mul(&c.r).mul(&k_mat))
                .add_scaled(1.0, &acl.t().mul(&s_mat).mul(&acl));
        // Linear term: Q r + Kᵀ R k_ff + A_clᵀ (s − S B k_ff).
        let sbk = s_mat.mul_vec(&bk);
        let t: Vec<f64> = s_vec.iter().zip(&sbk).map(|(a, b)| a - b).collect();
        let lin1 = c.q.mul_vec(&c.x_ref);
        let lin2 = k_mat.t().mul(&c.r).mul_vec(&kff);
        let lin3 = acl.t().mul_vec(&t);
        s_vec = (0..n).map(|i| lin1[i] + lin2[i] + lin3[i]).collect();
        s_mat = new_s;
    }
    gains.reverse();
    let mut x = c.x0.clone();
    let mut u_all = Vec::new();
    for (k_mat, kff) in &gains {
        let kx = k_mat.mul_vec(&x);
        let u: Vec<f64> = (0..m).map(|i| kff[i] - kx[i]).collect();
        let bu = c.b.mul_vec(&u);
        x =
            c.a.mul_vec(&x)
                .iter()
                .zip(&bu)
                .map(|(a, b)| a + b)
                .collect();
        u_all.extend(u);
    }
    u_all
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn condensed_qp_matches_the_uncondensed_qp_on_random_cases() {
    let mut rng = stream(9, 1);
    let mut active_cases = 0;
    for i in 0..12 {
        let (n, m, horizon) = (2 + i % 5, 1 + i % 3, 1 + i % 6);
        let c = case(&mut rng, n, m, true);
        let cond = condense(&c.data(), horizon);
        let mut solver = QpSolver::new(m, horizon, 200, 1e-10);
        let sol = solver.solve(&cond);
        let (status, u_ref) = solve_uncondensed(&c, horizon);
        assert_eq!(sol.status, status, "case {i}: statuses differ");
        if status != SolverStatus::Solved {
            continue;
        }
        // Both are optimal: plans agree, and so do their costs under the condensed cost.
        let scale = 1.0 + u_ref.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        assert!(
            max_diff(&sol.u, &u_ref) < 1e-4 * scale,
            "case {i} (n {n}, m {m}, N {horizon}): {:?} vs {:?}",
            sol.u,
            u_ref
        );
        let (j1, j2) = (condensed_cost(&cond, &sol.u), condensed_cost(&cond, &u_ref));
        assert!(
            (j1 - j2).abs() < 1e-7 * (1.0 + j1.abs()),
            "case {i}: {j1} vs {j2}"
        );
        // Some bound is active in this case (the tight bounds are meant to bite).
        let w = &cond.w;
        let gu = sim_cli::mpc::constraint_matrix(m, horizon).mul_vec(&sol.u);
        if gu.iter().zip(w).any(|(g, w)| (w - g).abs() < 1e-6) {
            active_cases += 1;
        }
    }
    assert!(
        active_cases >= 4,
        "only {active_cases} cases had an active bound"
    );
}

#[test]
fn condensed_qp_without_active_bounds_is_the_finite_horizon_lq_law() {
    let mut rng = stream(9, 2);
    for i in 0..8 {
        let (n, m, horizon) = (2 + i % 4, 1 + i % 3, 2 + i % 5);
        let c = case(&mut rng, n, m, false);
        let cond = condense(&c.data(), horizon);
        let sol = QpSolver::new(m, horizon, 200, 1e-10).solve(&cond);
        assert_eq!(sol.status, SolverStatus::Solved);
        let u_lq = unconstrained_lq(&c, horizon);
        let scale = 1.0 + u_lq.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        assert!(
            max_diff(&sol.u, &u_lq) < 1e-6 * scale,
            "case {i}: {:?} vs {:?}",
            sol.u,
            u_lq
        );
    }
}

#[test]
fn conflicting_bounds_are_reported_infeasible() {
    let mut rng = stream(9, 3);
    let mut c = case(&mut rng, 3, 2, true);
    c.u_min[1] = 1.0;
    c.u_max[1] = -1.0;
    let sol = QpSolver::new(2, 5, 200, 1e-10).solve(&condense(&c.data(), 5));
    assert!(!sol.accepted(), "status {:?}", sol.status);
    assert!(matches!(
        sol.status,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
    ));
}

#[test]
fn dare_solves_its_equation_and_is_the_limit_of_the_recursion() {
    let mut rng = stream(9, 4);
    for i in 0..5 {
        let (n, m) = (2 + i, 1 + i % 2);
        // A 1 ms discretization of a random (partly unstable) continuous model.
        let ac = Mat::from_fn(n, n, |_, _| rng.normal());
        let bc = Mat::from_fn(n, m, |_, _| rng.normal());
        let (a, b) = zoh(&ac, &bc, 0.05);
        let q = psd(&mut rng, n, 0.5);
        let r = psd(&mut rng, m, 0.5);
        let p = dare(&a, &b, &q, &r).expect("DARE");
        let size = p.max_abs();
        assert!(dare_residual(&a, &b, &q, &r, &p) < 1e-8 * size, "case {i}");
        // The backward recursion P ← Q + Aᵀ P A − Aᵀ P B (R + Bᵀ P B)⁻¹ Bᵀ P A from 0.
        let mut pk = Mat::zeros(n, n);
        for _ in 0..20_000 {
            let pb = pk.mul(&b);
            let s = r.add_scaled(1.0, &b.t().mul(&pb));
            let k = s.solve(&pb.t().mul(&a)).unwrap();
            pk = q
                .add_scaled(1.0, &a.t().mul(&pk).mul(&a))
                .add_scaled(-1.0, &a.t().mul(&pb).mul(&k))
                .symmetrized();
        }
        assert!(
            pk.add_scaled(-1.0, &p).max_abs() < 1e-6 * size,
            "case {i}: recursion and doubling differ"
        );
    }
}
