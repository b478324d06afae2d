//! The WLS allocator against an independent QP solver (clarabel, interior point), on
//! random feasible and infeasible requests, with failed actuators, rate limits, warm
//! starts, the iteration cap, and on garbage input (property test).
//!
//! The allocator runs in the crate's [`Real`]; its problems are drawn in `f64` and
//! rounded to [`Real`], clarabel solves the rounded problem in `f64`, and the commands are
//! compared as `f64`.
#![allow(clippy::needless_range_loop)] // index loops read like the matrix algebra they check
#![allow(clippy::useless_conversion)] // `f64::from(Real)` converts in the f32 build
mod common;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use common::{real, Rng, HUGE, TINY};
use fbw::allocation::{
    ActuatorLimits, ActuatorRole, Allocation, AllocationStatus, WlsAllocator, WlsSettings,
};
use fbw::Real;
use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;

const DT_S: Real = 0.01;

// Bounds of the checks where the f32 build needs looser ones.
#[cfg(not(feature = "f32"))]
mod bound {
    pub const ACHIEVED: f64 = 1e-13;
    /// Each command against clarabel's (the double-precision build only: with γ down to
    /// 1e-4 the cost is flat along some directions, and single precision does not place
    /// the commands along them; its costs are checked instead).
    pub const AGAINST_CLARABEL: f64 = 1e-6;
    /// The cost over clarabel's, relative to `1 +` clarabel's: requests within reach,
    /// partly out of reach (the warm-start test's) and mostly out of reach.
    pub const COST_FEASIBLE: f64 = 1e-12;
    pub const COST_PARTLY_OUT_OF_REACH: f64 = 1e-12;
    pub const COST_OUT_OF_REACH: f64 = 1e-12;
    pub const WARM_AND_COLD: f64 = 1e-9;
    pub const RATE_LIMITED: f64 = 1e-12;
    pub const SQUARE_SUBPROBLEM: f64 = 1e-6;
    /// Relative to `1 +` the hold's cost: the allocator picks between the hold and its
    /// answer by their costs formed in `Real`, whose rounding is a few `ε` (1.8e-13
    /// relative seen in 140 000 random steps).
    pub const NO_WORSE_THAN_HOLDING: f64 = 1e-9;
}
#[cfg(feature = "f32")]
mod bound {
    pub const ACHIEVED: f64 = 1e-6;
    /// See the `f64` build's. Within reach up to 1.6e-9 seen (1 200 problems), partly
    /// out of reach 7.7e-7 (10 steps), mostly out of reach 1.1e-4 (900 problems); before
    /// the allocator's closing coordinate-descent sweeps 8.3e-8, 7.7e-5 and 9.2e-2.
    pub const COST_FEASIBLE: f64 = 1e-8;
    pub const COST_PARTLY_OUT_OF_REACH: f64 = 1e-5;
    pub const COST_OUT_OF_REACH: f64 = 1e-3;
    pub const WARM_AND_COLD: f64 = 1e-9;
    /// 0.52 and −0.48 rounded to `f32` (6e-8 away).
    pub const RATE_LIMITED: f64 = 1e-7;
    pub const SQUARE_SUBPROBLEM: f64 = 1e-6;
    /// See the `f64` build's: up to 9.5e-8 relative seen in 140 000 random steps.
    pub const NO_WORSE_THAN_HOLDING: f64 = 1e-6;
}
use bound::*;

/// Step bounds computed here, independently of the allocator (in [`Real`], as the
/// allocator is given them).
fn bounds(pmin: Real, pmax: Real, pos: Real, rate: Real, dt: Real) -> (Real, Real) {
    let lo = if pmin > pos - rate * dt {
        pmin
    } else {
        pos - rate * dt
    };
    let hi = if pmax < pos + rate * dt {
        pmax
    } else {
        pos + rate * dt
    };
    (lo, hi)
}

struct Problem<const M: usize, const N: usize> {
    b: SMatrix<Real, M, N>,
    v: SVector<Real, M>,
    limits: ActuatorLimits<N>,
    settings: WlsSettings<M, N>,
}

/// The allocator's problem solved by clarabel: failed actuators removed at their position
/// and their effect taken from the request, the rest a box-constrained QP
/// The WLS cost `‖W_v (B u − v)‖² + γ ‖W_u (u − u_pref)‖²` of `u`, in `f64`.
fn cost<const M: usize, const N: usize>(p: &Problem<M, N>, u: &[f64]) -> f64 {
    let u = SVector::<f64, N>::from_column_slice(u);
    let r = p.b.cast::<f64>() * u - p.v.cast::<f64>();
    let (w_v, w_u) = (
        p.settings.virtual_weights.cast::<f64>(),
        p.settings.actuator_weights.cast::<f64>(),
    );
    let pref = p.limits.preferred.cast::<f64>();
    let primary: f64 = (0..M).map(|j| (w_v[j] * r[j]).powi(2)).sum();
    let secondary: f64 = (0..N).map(|i| (w_u[i] * (u[i] - pref[i])).powi(2)).sum();
    primary + f64::from(p.settings.gamma) * secondary
}

/// The command `u` against clarabel's `reference`: its cost no more than `cost_bound`
/// above, relative to `1 +` clarabel's, and (double precision) each command within
/// `AGAINST_CLARABEL`. Returns the cost's excess, relative.
fn check_against_reference<const M: usize, const N: usize>(
    p: &Problem<M, N>,
    u: &SVector<Real, N>,
    reference: &[f64],
    cost_bound: f64,
    what: &str,
) -> f64 {
    let u = u.cast::<f64>();
    let (j_u, j_ref) = (cost(p, u.as_slice()), cost(p, reference));
    let excess = (j_u - j_ref) / (1.0 + j_ref);
    assert!(
        excess <= cost_bound,
        "{what}: cost {j_u} against clarabel's {j_ref}"
    );
    #[cfg(not(feature = "f32"))]
    for i in 0..N {
        assert!(
            (u[i] - reference[i]).abs() < AGAINST_CLARABEL,
            "{what}, actuator {i}: {} vs {}",
            u[i],
            reference[i]
        );
    }
    excess
}

/// `min ½ uᵀ P u + qᵀ u`, `P = Bᵀ W_v² B + γ W_u²`, `q = −(Bᵀ W_v² v' + γ W_u² u_pref)`.
/// Returns the polished solution and clarabel's own.
fn reference_solution<const M: usize, const N: usize>(p: &Problem<M, N>) -> (Vec<f64>, Vec<f64>) {
    let l = &p.limits;
    let b = p.b.cast::<f64>();
    let active: Vec<usize> = (0..N).filter(|&i| !l.failed[i]).collect();
    let mut u = vec![0.0; N];
    let mut v = p.v.cast::<f64>();
    for i in 0..N {
        if l.failed[i] {
            u[i] = f64::from(l.position[i]);
            for j in 0..M {
                v[j] -= b[(j, i)] * u[i];
            }
        }
    }
    let n = active.len();
    let wv2: Vec<f64> = p
        .settings
        .virtual_weights
        .iter()
        .map(|&w| f64::from(w) * f64::from(w))
        .collect();
    let mut pm = vec![vec![0.0; n]; n];
    let mut q = vec![0.0; n];
    for (a, &i) in active.iter().enumerate() {
        for (c, &k) in active.iter().enumerate() {
            pm[a][c] = (0..M).map(|j| b[(j, i)] * wv2[j] * b[(j, k)]).sum();
        }
        let wu2 = f64::from(p.settings.gamma) * f64::from(p.settings.actuator_weights[i]).powi(2);
        pm[a][a] += wu2;
        q[a] = -(0..M).map(|j| b[(j, i)] * wv2[j] * v[j]).sum::<f64>()
            - wu2 * f64::from(l.preferred[i]);
    }
    let mut a_rows = vec![vec![0.0; n]; 2 * n];
    let mut b_vec = vec![0.0; 2 * n];
    for (a, &(lo, hi)) in lo_hi(p, &active).iter().enumerate() {
        a_rows[a][a] = 1.0; // u ≤ hi
        b_vec[a] = hi;
        a_rows[n + a][a] = -1.0; // −u ≤ −lo
        b_vec[n + a] = -lo;
    }
    let p_csc = CscMatrix::from(&pm).to_triu();
    let a_csc = CscMatrix::from(&a_rows);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-13)
        .tol_gap_rel(1e-13)
        .tol_feas(1e-13)
        .tol_ktratio(1e-10)
        .max_iter(400)
        .build()
        .unwrap();
    let cones = [NonnegativeConeT(2 * n)];
    let mut solver = DefaultSolver::new(&p_csc, &q, &a_csc, &b_vec, &cones, settings).unwrap();
    solver.solve();
    assert!(
        matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ),
        "clarabel: {:?}",
        solver.solution.status
    );
    let x = polish(
        &pm,
        &q,
        &lo_hi(p, &active),
        &solver.solution.z,
        &solver.solution.s,
    );
    let mut raw = u.clone();
    for (a, &i) in active.iter().enumerate() {
        u[i] = x[a];
        raw[i] = solver.solution.x[a];
    }
    (u, raw)
}

/// The step bounds of the `active` actuators, as `f64`.
fn lo_hi<const M: usize, const N: usize>(p: &Problem<M, N>, active: &[usize]) -> Vec<(f64, f64)> {
    let l = &p.limits;
    active
        .iter()
        .map(|&i| {
            let (lo, hi) = bounds(
                l.position_min[i],
                l.position_max[i],
                l.position[i],
                l.rate_max_per_s[i],
                DT_S,
            );
            (f64::from(lo), f64::from(hi))
        })
        .collect()
}

/// Interior-point iterates approach active bounds only as fast as the barrier shrinks,
/// and in directions where the cost is flat (small γ) they stop measurably short of the
/// exact optimum (1e-6 … 1e-4 here while clarabel reports `Solved`). Polish: take the
/// active set clarabel found (a bound is active where its multiplier z exceeds its slack
/// s), solve the equality-constrained problem on it exactly (Gaussian elimination), and
/// correct the guess where the result is not a KKT point (a free variable beyond a bound
/// is fixed there, a fixed one with a wrong-sign multiplier freed). The result must pass
/// the KKT check — feasible, multipliers of the right sign: for a strictly convex QP that
/// is the unique optimum, whichever way it was found.
fn polish(pm: &[Vec<f64>], q: &[f64], lo_hi: &[(f64, f64)], z: &[f64], slack: &[f64]) -> Vec<f64> {
    let n = q.len();
    let mut fixed: Vec<Option<f64>> = vec![None; n];
    for a in 0..n {
        let (lo, hi) = lo_hi[a];
        if z[a] > slack[a] {
            fixed[a] = Some(hi);
        } else if z[n + a] > slack[n + a] {
            fixed[a] = Some(lo);
        }
    }
    for _round in 0..4 * n + 4 {
        let y = solve_on_active_set(pm, q, &fixed);
        let mut changed = false;
        for a in 0..n {
            let (lo, hi) = lo_hi[a];
            let g: f64 = (0..n).map(|k| pm[a][k] * y[k]).sum::<f64>() + q[a];
            let tol = 1e-10 * (1.0 + q[a].abs());
            match fixed[a] {
                None if y[a] > hi + 1e-13 => fixed[a] = Some(hi),
                None if y[a] < lo - 1e-13 => fixed[a] = Some(lo),
                None => continue,
                Some(v) if v == lo && v != hi && g < -tol => fixed[a] = None,
                Some(v) if v == hi && v != lo && g > tol => fixed[a] = None,
                Some(_) => continue,
            }
            changed = true;
            break;
        }
        if !changed {
            return y;
        }
    }
    panic!("polishing clarabel's solution found no KKT point");
}

/// Minimizer of `½ yᵀ P y + qᵀ y` with the `fixed` entries held.
fn solve_on_active_set(pm: &[Vec<f64>], q: &[f64], fixed: &[Option<f64>]) -> Vec<f64> {
    let n = q.len();
    let free: Vec<usize> = (0..n).filter(|&a| fixed[a].is_none()).collect();
    let nf = free.len();
    // [P_FF | −q_F − P_FX y_X]
    let mut m = vec![vec![0.0; nf + 1]; nf];
    for (r, &a) in free.iter().enumerate() {
        for (c, &k) in free.iter().enumerate() {
            m[r][c] = pm[a][k];
        }
        m[r][nf] = -q[a]
            - (0..n)
                .filter_map(|k| fixed[k].map(|v| pm[a][k] * v))
                .sum::<f64>();
    }
    for c in 0..nf {
        let pivot = (c..nf)
            .max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))
            .unwrap();
        m.swap(c, pivot);
        for r in 0..nf {
            if r != c {
                let f = m[r][c] / m[c][c];
                for k in c..=nf {
                    m[r][k] -= f * m[c][k];
                }
            }
        }
    }
    let mut y: Vec<f64> = fixed.iter().map(|f| f.unwrap_or(0.0)).collect();
    for (r, &a) in free.iter().enumerate() {
        y[a] = m[r][nf] / m[r][r];
    }
    y
}

/// A random problem: B with columns of mixed scale, limits around 0, the position inside
/// them, some actuators failed; `request_scale` 1 gives a request that some bounded u
/// meets exactly (feasible), larger values push it out of reach.
fn random_problem<const M: usize, const N: usize>(
    rng: &mut Rng,
    request_scale: f64,
    failures: usize,
) -> Problem<M, N> {
    let mut b = SMatrix::<Real, M, N>::zeros();
    for i in 0..N {
        let scale = 10f64.powf(rng.uniform(-1.0, 1.0));
        for j in 0..M {
            b[(j, i)] = (scale * rng.normal()) as Real;
        }
    }
    let mut limits = ActuatorLimits::<N>::symmetric(1.0, 1.0);
    for i in 0..N {
        limits.position_min[i] = rng.uniform(-1.5, -0.2) as Real;
        limits.position_max[i] = rng.uniform(0.2, 1.5) as Real;
        limits.position[i] = rng.uniform(
            f64::from(limits.position_min[i]),
            f64::from(limits.position_max[i]),
        ) as Real;
        // Rate window from a few percent of the range to beyond it.
        limits.rate_max_per_s[i] = 10f64.powf(rng.uniform(0.5, 2.5)) as Real;
        limits.preferred[i] = rng.uniform(-0.5, 0.5) as Real;
    }
    for _ in 0..failures {
        limits.failed[rng.below(N)] = true;
    }
    let mut feasible = SVector::<Real, N>::zeros();
    for i in 0..N {
        let (lo, hi) = bounds(
            limits.position_min[i],
            limits.position_max[i],
            limits.position[i],
            limits.rate_max_per_s[i],
            DT_S,
        );
        feasible[i] = if limits.failed[i] {
            limits.position[i]
        } else {
            rng.uniform(f64::from(lo), f64::from(hi)) as Real
        };
    }
    let v = (b * feasible) * request_scale as Real;
    let mut settings = WlsSettings::<M, N>::uniform(10f64.powf(rng.uniform(-4.0, -1.0)) as Real);
    for j in 0..M {
        settings.virtual_weights[j] = rng.uniform(0.5, 2.0) as Real;
    }
    for i in 0..N {
        settings.actuator_weights[i] = rng.uniform(0.5, 2.0) as Real;
    }
    Problem {
        b,
        v,
        limits,
        settings,
    }
}

fn check_bounds_and_residual<const M: usize, const N: usize>(
    p: &Problem<M, N>,
    out: &Allocation<M, N>,
) {
    let l = &p.limits;
    for i in 0..N {
        let (lo, hi) = bounds(
            l.position_min[i],
            l.position_max[i],
            l.position[i],
            l.rate_max_per_s[i],
            DT_S,
        );
        let u = out.command[i];
        assert!(u >= lo && u <= hi, "actuator {i}: {u} outside [{lo}, {hi}]");
        if l.failed[i] {
            assert_eq!(u, l.position[i], "failed actuator {i} moved");
            assert_eq!(out.roles[i], ActuatorRole::Failed);
        }
    }
    let achieved = p.b.cast::<f64>() * out.command.cast::<f64>();
    // The sum's rounding is relative to the sum of its terms' magnitudes.
    let magnitude = p.b.cast::<f64>().abs() * out.command.cast::<f64>().abs();
    let residual = p.v.cast::<f64>() - achieved;
    for j in 0..M {
        let scale = 1.0 + f64::from(p.v[j]).abs() + magnitude[j];
        let (got, unachieved) = (f64::from(out.achieved[j]), f64::from(out.unachieved[j]));
        assert!(
            (got - achieved[j]).abs() <= ACHIEVED * scale,
            "achieved {got} vs {}",
            achieved[j]
        );
        assert!(
            (unachieved - residual[j]).abs() <= ACHIEVED * scale,
            "unachieved {unachieved} vs {}",
            residual[j]
        );
    }
}

/// `cases` random problems (seeded), each against clarabel ([`check_against_reference`]).
fn compare_with_clarabel<const M: usize, const N: usize>(
    seed: u64,
    cases: usize,
    request_scale: f64,
    failures: usize,
) -> (f64, f64, usize) {
    let mut rng = Rng::new(seed);
    let mut worst = 0.0_f64;
    let mut worst_raw = 0.0_f64;
    let mut worst_cost = 0.0_f64;
    let cost_bound = if request_scale > 1.0 {
        COST_OUT_OF_REACH
    } else {
        COST_FEASIBLE
    };
    let mut iterations = 0.0;
    let mut unmet = 0;
    for case in 0..cases {
        let p = random_problem::<M, N>(&mut rng, request_scale, failures);
        let mut allocator = WlsAllocator::new(p.settings).unwrap();
        let out = allocator.allocate(&p.b, &p.v, &p.limits, DT_S);
        assert_eq!(out.status, AllocationStatus::Converged, "case {case}");
        check_bounds_and_residual(&p, &out);
        let (reference, raw) = reference_solution(&p);
        let excess = check_against_reference(
            &p,
            &out.command,
            &reference,
            cost_bound,
            &format!("case {case}"),
        );
        worst_cost = worst_cost.max(excess);
        for i in 0..N {
            let u = f64::from(out.command[i]);
            worst = worst.max((u - reference[i]).abs());
            worst_raw = worst_raw.max((u - raw[i]).abs());
        }
        iterations += out.iterations as f64;
        if f64::from(out.unachieved.norm()) > 1e-3 * f64::from(p.v.norm()).max(1.0) {
            unmet += 1;
        }
    }
    println!(
        "{M} x {N}, request x{request_scale}, {failures} failed, {cases} cases: \
         max |u − u_clarabel| = {worst:.1e} (clarabel before polishing {worst_raw:.1e}), \
         cost above clarabel's at most {worst_cost:.1e} (relative), \
         mean iterations {:.1}, {unmet} requests not met",
        iterations / cases as f64
    );
    (worst, iterations / cases as f64, unmet)
}

#[test]
fn feasible_requests_match_clarabel() {
    compare_with_clarabel::<3, 8>(1, 300, 1.0, 0);
    compare_with_clarabel::<4, 12>(2, 300, 1.0, 0);
    compare_with_clarabel::<6, 24>(3, 300, 1.0, 0);
}

#[test]
fn infeasible_requests_match_clarabel_and_report_the_true_residual() {
    for (name, (worst, iters, unmet)) in [
        ("3 x 8", compare_with_clarabel::<3, 8>(11, 300, 4.0, 0)),
        ("6 x 24", compare_with_clarabel::<6, 24>(12, 300, 4.0, 0)),
        (
            "6 x 24, 3 failed",
            compare_with_clarabel::<6, 24>(13, 300, 4.0, 3),
        ),
    ] {
        println!(
            "infeasible {name}: max |u − u_clarabel| = {worst:.2e}, mean iterations {iters:.1}, \
             {unmet} of 300 not met"
        );
        // The requests at 4× are mostly out of reach (what the test is about).
        assert!(
            unmet > 150,
            "{name}: only {unmet} of 300 requests out of reach"
        );
    }
}

#[test]
fn failed_actuators_stay_put_and_the_others_compensate() {
    compare_with_clarabel::<6, 24>(21, 300, 1.0, 2);
    // Four actuators, three moments: one failed at a deflected position, the request is
    // still met by the other three (a square, invertible sub-problem).
    let b = SMatrix::<Real, 3, 4>::new(
        1.0, 0.0, 0.0, 0.5, //
        0.0, 1.0, 0.0, 0.5, //
        0.0, 0.0, 1.0, 0.5,
    );
    let mut limits = ActuatorLimits::<4>::symmetric(1.0, Real::INFINITY);
    limits.position[3] = 0.4;
    limits.failed[3] = true;
    let v = SVector::<Real, 3>::new(0.3, -0.2, 0.1);
    let mut allocator = WlsAllocator::new(WlsSettings::uniform(1e-9)).unwrap();
    let out = allocator.allocate(&b, &v, &limits, DT_S);
    assert_eq!(out.command[3], 0.4);
    for j in 0..3 {
        let (u, exact) = (f64::from(out.command[j]), f64::from(v[j]) - 0.2);
        assert!((u - exact).abs() < SQUARE_SUBPROBLEM, "{u} vs {exact}");
    }
    let unachieved = f64::from(out.unachieved.norm());
    assert!(unachieved < SQUARE_SUBPROBLEM, "{unachieved}");
}

#[test]
fn warm_start_follows_a_slowly_changing_request_in_fewer_iterations() {
    let mut rng = Rng::new(31);
    let mut p = random_problem::<6, 24>(&mut rng, 1.0, 0);
    let base = p.v * 3.0; // partly out of reach: several actuators on bounds
    let mut warm = WlsAllocator::new(p.settings).unwrap();
    let (mut warm_iterations, mut cold_iterations) = (0u32, 0u32);
    let steps = 200;
    for k in 0..steps {
        let t = k as f64 * f64::from(DT_S);
        p.v = base * (1.0 + 0.2 * (2.0 * std::f64::consts::PI * 0.5 * t).sin()) as Real;
        let out = warm.allocate(&p.b, &p.v, &p.limits, DT_S);
        let mut cold = WlsAllocator::new(p.settings).unwrap();
        let cold_out = cold.allocate(&p.b, &p.v, &p.limits, DT_S);
        assert_eq!(out.status, AllocationStatus::Converged);
        assert_eq!(cold_out.status, AllocationStatus::Converged);
        for i in 0..24 {
            let (warm_u, cold_u) = (f64::from(out.command[i]), f64::from(cold_out.command[i]));
            assert!(
                (warm_u - cold_u).abs() < WARM_AND_COLD,
                "step {k}, actuator {i}: warm {warm_u}, cold {cold_u}"
            );
        }
        if k % 20 == 0 {
            let (reference, _) = reference_solution(&p);
            let excess = check_against_reference(
                &p,
                &out.command,
                &reference,
                COST_PARTLY_OUT_OF_REACH,
                &format!("step {k}"),
            );
            println!("step {k}: cost above clarabel's {excess:.1e} (relative)");
        }
        // The actuators follow their commands: the next step's rate window moves.
        check_bounds_and_residual(&p, &out);
        p.limits.position = out.command;
        warm_iterations += out.iterations as u32;
        cold_iterations += cold_out.iterations as u32;
    }
    println!(
        "warm start: {:.2} iterations per step, cold start {:.2}",
        warm_iterations as f64 / steps as f64,
        cold_iterations as f64 / steps as f64
    );
    assert!(warm_iterations * 2 < cold_iterations);
}

#[test]
fn rate_limits_bound_the_step() {
    let b = SMatrix::<Real, 1, 2>::new(1.0, 1.0);
    let mut limits = ActuatorLimits::<2>::symmetric(1.0, 2.0); // 2 /s → 0.02 per 10 ms step
    limits.position = SVector::<Real, 2>::new(0.5, -0.5);
    let mut allocator = WlsAllocator::new(WlsSettings::uniform(1e-6)).unwrap();
    let out = allocator.allocate(&b, &SVector::<Real, 1>::new(1.5), &limits, DT_S);
    let u = out.command.cast::<f64>();
    assert!(
        (u[0] - 0.52).abs() < RATE_LIMITED && (u[1] + 0.48).abs() < RATE_LIMITED,
        "{u:?}"
    );
    assert_eq!(out.roles, [ActuatorRole::AtUpper, ActuatorRole::AtUpper]);
    let unachieved = f64::from(out.unachieved[0]);
    assert!(
        (unachieved - (1.5 - 0.04)).abs() < RATE_LIMITED,
        "{unachieved}"
    );
    // A position beyond a limit that has just moved in: the window collapses onto it.
    limits.position_max[0] = 0.3;
    let out = allocator.allocate(&b, &SVector::<Real, 1>::new(0.0), &limits, DT_S);
    assert_eq!(out.command[0], 0.3);
}

#[test]
fn iteration_cap_still_gives_a_feasible_improvement() {
    let mut rng = Rng::new(41);
    let p = random_problem::<6, 24>(&mut rng, 5.0, 0);
    let mut settings = p.settings;
    settings.max_iterations = 2;
    let mut allocator = WlsAllocator::new(settings).unwrap();
    let out = allocator.allocate(&p.b, &p.v, &p.limits, DT_S);
    assert_eq!(out.status, AllocationStatus::IterationCap);
    assert_eq!(out.iterations, 2);
    check_bounds_and_residual(&p, &out);
    let cost = |u: &SVector<Real, 24>| {
        let u = u.cast::<f64>();
        let r = (p.b.cast::<f64>() * u - p.v.cast::<f64>())
            .component_mul(&p.settings.virtual_weights.cast::<f64>());
        let d = (u - p.limits.preferred.cast::<f64>())
            .component_mul(&p.settings.actuator_weights.cast::<f64>());
        r.norm_squared() + f64::from(p.settings.gamma) * d.norm_squared()
    };
    assert!(cost(&out.command) < cost(&p.limits.position));
}

#[test]
fn a_non_finite_request_axis_is_ignored_and_flagged() {
    let b = SMatrix::<Real, 2, 2>::identity();
    let limits = ActuatorLimits::<2>::symmetric(1.0, Real::INFINITY);
    let mut allocator = WlsAllocator::new(WlsSettings::uniform(1e-6)).unwrap();
    let out = allocator.allocate(&b, &SVector::<Real, 2>::new(0.5, Real::NAN), &limits, DT_S);
    assert_eq!(out.ignored_axes, [false, true]);
    assert!((out.command[0] - 0.5).abs() < 1e-5);
    assert!(out.command[1].abs() < 1e-12); // only the preference acts on it
    assert_eq!(out.unachieved[1], 0.0);
}

#[test]
fn overflow_ends_in_the_degenerate_status_with_bounded_commands() {
    let b = SMatrix::<Real, 2, 3>::repeat(HUGE);
    let limits = ActuatorLimits::<3>::symmetric(1.0, 10.0);
    let mut allocator = WlsAllocator::new(WlsSettings::uniform(1e-3)).unwrap();
    let out = allocator.allocate(&b, &SVector::<Real, 2>::new(HUGE, -HUGE), &limits, DT_S);
    assert_eq!(out.status, AllocationStatus::Degenerate);
    assert!(out.command.iter().all(|u| u.is_finite() && u.abs() <= 0.1));
    // Negative rate and dt: no rate window, position limits only.
    let b = SMatrix::<Real, 1, 1>::new(1.0);
    let mut limits = ActuatorLimits::<1>::symmetric(1.0, -10.0);
    let out = allocator_1().allocate(&b, &SVector::<Real, 1>::new(0.5), &limits, -DT_S);
    assert!((out.command[0] - 0.5).abs() < 1e-3);
    limits.rate_max_per_s[0] = Real::INFINITY;
    let out = allocator_1().allocate(&b, &SVector::<Real, 1>::new(0.5), &limits, 0.0);
    assert!((out.command[0] - 0.5).abs() < 1e-3); // ∞ · 0: no window
}

fn allocator_1() -> WlsAllocator<1, 1> {
    WlsAllocator::new(WlsSettings::uniform(1e-6)).unwrap()
}

#[test]
fn invalid_settings_are_refused() {
    assert!(WlsAllocator::<3, 4>::new(WlsSettings::uniform(0.0)).is_err());
    assert!(WlsAllocator::<3, 4>::new(WlsSettings::uniform(Real::NAN)).is_err());
    let mut s = WlsSettings::<3, 4>::uniform(1e-3);
    s.actuator_weights[2] = 0.0;
    assert!(WlsAllocator::new(s).is_err());
    let mut s = WlsSettings::<3, 4>::uniform(1e-3);
    s.virtual_weights[0] = -1.0;
    assert!(WlsAllocator::new(s).is_err());
    let mut s = WlsSettings::<3, 4>::uniform(1e-3);
    s.max_iterations = 0;
    assert!(WlsAllocator::new(s).is_err());
}

fn garbage() -> impl Strategy<Value = Real> {
    prop_oneof![
        6 => real(-2.0, 2.0),
        1 => Just(Real::NAN),
        1 => Just(Real::INFINITY),
        1 => Just(Real::NEG_INFINITY),
        1 => prop_oneof![Just(HUGE), Just(-HUGE), Just(Real::MAX), Just(0.0), Just(TINY)],
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    /// Whatever the data, the commands are finite and within every usable limit.
    #[test]
    fn garbage_in_never_gives_nan_or_out_of_bound_commands(
        b in prop::collection::vec(garbage(), 18),
        v in prop::collection::vec(garbage(), 3),
        pmin in prop::collection::vec(garbage(), 6),
        pmax in prop::collection::vec(garbage(), 6),
        rate in prop::collection::vec(garbage(), 6),
        pos in prop::collection::vec(garbage(), 6),
        pref in prop::collection::vec(garbage(), 6),
        failed in prop::collection::vec(any::<bool>(), 6),
        dt in garbage(),
        steps in 1usize..4,
    ) {
        let b = SMatrix::<Real, 3, 6>::from_column_slice(&b);
        let v = SVector::<Real, 3>::from_column_slice(&v);
        let mut limits = ActuatorLimits::<6>::symmetric(1.0, 1.0);
        for i in 0..6 {
            // Half of the limits well-formed, so that the bound checks below bite.
            let (lo, hi) = if i % 2 == 0 { (pmin[i].min(pmax[i]), pmin[i].max(pmax[i])) } else { (pmin[i], pmax[i]) };
            limits.position_min[i] = lo;
            limits.position_max[i] = hi;
            limits.rate_max_per_s[i] = rate[i];
            limits.position[i] = pos[i];
            limits.preferred[i] = pref[i];
            limits.failed[i] = failed[i];
        }
        let mut allocator = WlsAllocator::new(WlsSettings::<3, 6>::uniform(1e-3)).unwrap();
        for _ in 0..steps {
            let out = allocator.allocate(&b, &v, &limits, dt);
            for i in 0..6 {
                let u = out.command[i];
                prop_assert!(u.is_finite(), "actuator {}: {}", i, u);
                let (lo, hi) = (limits.position_min[i], limits.position_max[i]);
                let usable = !lo.is_nan() && !hi.is_nan() && lo <= hi && lo < Real::INFINITY && hi > Real::NEG_INFINITY;
                if usable {
                    prop_assert!(u >= lo && u <= hi, "actuator {}: {} outside [{}, {}]", i, u, lo, hi);
                    let p = limits.position[i];
                    let rate = limits.rate_max_per_s[i];
                    let step = rate * dt;
                    let window = p.is_finite() && rate >= 0.0 && dt >= 0.0 && dt.is_finite() && step >= 0.0;
                    if window && p - step <= hi && p + step >= lo {
                        prop_assert!(u >= p - step && u <= p + step, "actuator {}: {} off the rate window {} ± {}", i, u, p, step);
                    }
                }
                prop_assert!(u >= out.lower[i] && u <= out.upper[i]);
            }
            limits.position = out.command;
        }
    }
}

/// `‖W_v (v − B u)‖²`, computed here from the definition.
fn weighted_residual2<const M: usize, const N: usize>(
    b: &SMatrix<Real, M, N>,
    v: &SVector<Real, M>,
    w_v: &SVector<Real, M>,
    u: &SVector<Real, N>,
) -> f64 {
    let (b, v, w_v, u) = (
        b.cast::<f64>(),
        v.cast::<f64>(),
        w_v.cast::<f64>(),
        u.cast::<f64>(),
    );
    let r = v - b * u;
    (0..M).map(|j| (w_v[j] * r[j]).powi(2)).sum()
}

/// `γ ‖W_u (u − u_pref)‖²`.
fn secondary_cost<const N: usize>(
    gamma: Real,
    w_u: &SVector<Real, N>,
    u: &SVector<Real, N>,
    pref: &SVector<Real, N>,
) -> f64 {
    let (w_u, u, pref) = (w_u.cast::<f64>(), u.cast::<f64>(), pref.cast::<f64>());
    f64::from(gamma)
        * (0..N)
            .map(|i| (w_u[i] * (u[i] - pref[i])).powi(2))
            .sum::<f64>()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, failure_persistence: None, ..ProptestConfig::default() })]

    /// Holding every actuator at its current position is always a feasible answer (it is
    /// inside both the position limits and the rate window), so the allocator can never
    /// do worse than it. With the preferred position at the current one the secondary
    /// term is 0 there, so the weighted residual `‖W_v (v − B u)‖` itself is never larger
    /// than with all actuators held; with any preferred position the whole WLS cost is
    /// never larger. Over several warm-started steps, failed actuators included.
    #[test]
    fn the_residual_is_never_larger_than_holding_every_actuator(
        b in prop::collection::vec(real(-10.0, 10.0), 4 * 8),
        column_scale in prop::collection::vec(real(-2.0, 1.0), 8),
        requests in prop::collection::vec(prop::collection::vec(real(-200.0, 200.0), 4), 1..5),
        pmin in prop::collection::vec(real(-2.0, -0.01), 8),
        pmax in prop::collection::vec(real(0.01, 2.0), 8),
        start in prop::collection::vec(real(0.0, 1.0), 8),
        pref in prop::collection::vec(real(-1.0, 1.0), 8),
        rate in prop::collection::vec(real(0.0, 100.0), 8),
        failed in prop::collection::vec(any::<bool>(), 8),
        w_v in prop::collection::vec(real(0.0, 3.0), 4),
        w_u in prop::collection::vec(real(0.1, 3.0), 8),
        log_gamma in real(-6.0, 0.0),
        dt in real(0.0, 0.05),
        preferred_at_position in any::<bool>(),
    ) {
        let mut bm = SMatrix::<Real, 4, 8>::from_column_slice(&b);
        for i in 0..8 {
            let s = Real::powf(10.0, column_scale[i]);
            for j in 0..4 {
                bm[(j, i)] *= s;
            }
        }
        let mut settings = WlsSettings::<4, 8>::uniform(Real::powf(10.0, log_gamma));
        settings.virtual_weights = SVector::from_column_slice(&w_v);
        settings.actuator_weights = SVector::from_column_slice(&w_u);
        let mut allocator = WlsAllocator::new(settings).unwrap();
        let mut limits = ActuatorLimits::<8>::symmetric(1.0, 1.0);
        for i in 0..8 {
            limits.position_min[i] = pmin[i];
            limits.position_max[i] = pmax[i];
            limits.position[i] = pmin[i] + start[i] * (pmax[i] - pmin[i]);
            limits.rate_max_per_s[i] = rate[i];
            limits.preferred[i] = pref[i];
            // One failed actuator in four on average.
            limits.failed[i] = failed[i] && start[i] < 0.5;
        }
        let w_v = settings.virtual_weights;
        for r in &requests {
            let v = SVector::<Real, 4>::from_column_slice(r);
            if preferred_at_position {
                limits.preferred = limits.position;
            }
            let out = allocator.allocate(&bm, &v, &limits, dt);
            let held = limits.position;
            let r_u = weighted_residual2(&bm, &v, &w_v, &out.command);
            let r_held = weighted_residual2(&bm, &v, &w_v, &held);
            let tol = NO_WORSE_THAN_HOLDING * (1.0 + r_held);
            let j_u = r_u + secondary_cost(settings.gamma, &settings.actuator_weights, &out.command, &limits.preferred);
            let j_held = r_held + secondary_cost(settings.gamma, &settings.actuator_weights, &held, &limits.preferred);
            prop_assert!(j_u <= j_held + NO_WORSE_THAN_HOLDING * (1.0 + j_held), "cost {} > {} held", j_u, j_held);
            if preferred_at_position {
                prop_assert!(r_u <= r_held + tol, "residual² {} > {} held", r_u, r_held);
            }
            for i in 0..8 {
                prop_assert!(out.command[i] >= limits.position_min[i] && out.command[i] <= limits.position_max[i]);
                if limits.failed[i] {
                    prop_assert_eq!(out.command[i], held[i]);
                }
            }
            limits.position = out.command;
        }
    }
}

/// Allocates `requests` in turn, warm-started, each step's position the last command
/// (the preferred position at it where `preferred_at_position`), and checks every step's
/// WLS cost against holding every actuator, as the property test above does.
fn never_worse_than_holding<const M: usize, const N: usize>(
    b: &SMatrix<Real, M, N>,
    settings: WlsSettings<M, N>,
    mut limits: ActuatorLimits<N>,
    requests: &[[Real; M]],
    dt: Real,
    preferred_at_position: bool,
) {
    let mut allocator = WlsAllocator::new(settings).unwrap();
    for (step, r) in requests.iter().enumerate() {
        let v = SVector::<Real, M>::from_column_slice(r);
        if preferred_at_position {
            limits.preferred = limits.position;
        }
        let out = allocator.allocate(b, &v, &limits, dt);
        let w_v = &settings.virtual_weights;
        let w_u = &settings.actuator_weights;
        let cost = |u: &SVector<Real, N>| {
            weighted_residual2(b, &v, w_v, u)
                + secondary_cost(settings.gamma, w_u, u, &limits.preferred)
        };
        let (j_u, j_held) = (cost(&out.command), cost(&limits.position));
        assert!(
            j_u <= j_held + NO_WORSE_THAN_HOLDING * (1.0 + j_held),
            "step {step}: cost {j_u} > {j_held} held ({:?}, {} iterations)",
            out.status,
            out.iterations
        );
        for i in 0..N {
            assert!(out.command[i] >= out.lower[i] && out.command[i] <= out.upper[i]);
        }
        limits.position = out.command;
    }
}

/// A shrunk case of `the_residual_is_never_larger_than_holding_every_actuator` that single
/// precision failed (cost 28 745 against 22 163 held in its second step): a column whose
/// `‖W_v b_i‖² / (γ w_u,i²)` ≈ 1.5e11 is far above `1/ε`, so the dual cannot place the
/// actuator strictly inside its bounds; the line search's slope cancelled to 0 (no step),
/// the iteration stopped as converged to rounding and fell back to its start, in the
/// second step the start from the first step's dual, which put two actuators on the
/// wrong bounds. Every other actuator is frozen (rate limit 0).
#[test]
fn a_stall_where_the_dual_is_not_resolved_falls_back_no_worse_than_holding() {
    let mut b = SMatrix::<Real, 4, 8>::zeros();
    b[(0, 2)] = -3.4445808;
    b[(1, 2)] = -4.4476886;
    let scale = Real::powf(10.0, 0.78852254);
    for (j, x) in [5.505203, -1.1650356, 0.0, -9.80331]
        .into_iter()
        .enumerate()
    {
        b[(j, 4)] = x * scale;
    }
    b[(0, 5)] = 3.956495;
    let mut settings = WlsSettings::<4, 8>::uniform(Real::powf(10.0, -5.1000657));
    settings.virtual_weights = SVector::from([2.83857, 0.0, 0.0, 0.8250639]);
    settings.actuator_weights = SVector::repeat(0.1);
    let mut limits = ActuatorLimits::<8>::symmetric(0.01, 0.0);
    limits.position = SVector::repeat(-0.01);
    limits.position_max[4] = 1.5697017;
    limits.position[4] = -0.01 + 0.8779798 * (1.5697017 + 0.01);
    limits.rate_max_per_s[2] = 16.080343;
    limits.rate_max_per_s[4] = 91.107666;
    let requests = [[0.0, 0.0, 0.0, -115.139275], [0.0; 4]];
    never_worse_than_holding(&b, settings, limits, &requests, 0.0123229325, false);
}

/// A random problem (drawn as in the property test) whose third warm-started step
/// single precision ended as converged at a point costing 2.4 % more than holding
/// (9 470 against 9 249): where `ε σ_max(Ã)²` is not small the subproblem's solution
/// `Ãᵀ w` keeps few digits, and a point that meets the optimality conditions to them can
/// cost more than the hold.
#[test]
fn a_converged_step_that_single_precision_does_not_resolve_is_no_worse_than_holding() {
    let b = SMatrix::<Real, 4, 8>::from_column_slice(&[
        -1.2856526,
        -1.0671505,
        -1.1487507,
        0.1623697,
        -0.13152267,
        0.44206724,
        -0.4037322,
        -0.46481788,
        -0.090042055,
        -0.03954722,
        0.11245316,
        0.063434355,
        0.23800594,
        -0.18411553,
        -0.010125377,
        0.15273568,
        -21.335697,
        46.45336,
        -13.900473,
        39.632923,
        3.3461308,
        20.7103,
        13.72676,
        -26.087654,
        0.348024,
        -0.9372776,
        -0.5205443,
        1.169348,
        -6.329381,
        2.83195,
        -1.2299304,
        -0.11350319,
    ]);
    let mut settings = WlsSettings::<4, 8>::uniform(1.8954064e-5);
    settings.virtual_weights = SVector::from([0.13044067, 1.2271425, 1.7784693, 2.9864664]);
    settings.actuator_weights = SVector::from([
        2.6313624, 2.2040143, 2.6027143, 1.4933947, 2.0817873, 1.2523818, 1.3546506, 0.51917195,
    ]);
    let limits = ActuatorLimits::<8> {
        position_min: SVector::from([
            -1.8319765,
            -0.06954197,
            -1.6024013,
            -1.1204975,
            -1.9199895,
            -0.03059536,
            -1.833216,
            -0.57148165,
        ]),
        position_max: SVector::from([
            1.5004131,
            1.2061503,
            1.5128891,
            1.012498,
            0.6650905,
            0.031179074,
            0.5097422,
            1.3036165,
        ]),
        rate_max_per_s: SVector::from([
            57.694565, 34.965084, 33.088264, 10.616218, 62.83955, 57.76057, 12.503965, 9.656346,
        ]),
        position: SVector::from([
            -1.6277623,
            0.6901069,
            -0.42161286,
            0.7668263,
            -0.84918535,
            -0.02588161,
            -1.2924168,
            0.4913593,
        ]),
        preferred: SVector::zeros(),
        failed: [false; 8],
    };
    let requests = [
        [8.821892, -50.145824, 159.43283, 168.2035],
        [140.03484, 38.89719, -112.04082, 104.66402],
        [-29.86798, -16.672375, 44.00601, -9.872415],
    ];
    never_worse_than_holding(&b, settings, limits, &requests, 0.011759712, true);
}
