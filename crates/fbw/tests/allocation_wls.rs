//! The WLS allocator against an independent QP solver (clarabel, interior point), on
//! random feasible and infeasible requests, with failed actuators, rate limits, warm
//! starts, the iteration cap, and on garbage input (property test).
#![allow(clippy::needless_range_loop)] // index loops read like the matrix algebra they check
mod common;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use common::Rng;
use fbw::allocation::{
    ActuatorLimits, ActuatorRole, Allocation, AllocationStatus, WlsAllocator, WlsSettings,
};
use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;

const DT_S: f64 = 0.01;

/// Step bounds computed here, independently of the allocator.
fn bounds(pmin: f64, pmax: f64, pos: f64, rate: f64, dt: f64) -> (f64, f64) {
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
    b: SMatrix<f64, M, N>,
    v: SVector<f64, M>,
    limits: ActuatorLimits<N>,
    settings: WlsSettings<M, N>,
}

/// The allocator's problem solved by clarabel: failed actuators removed at their position
/// and their effect taken from the request, the rest a box-constrained QP
/// `min ½ uᵀ P u + qᵀ u`, `P = Bᵀ W_v² B + γ W_u²`, `q = −(Bᵀ W_v² v' + γ W_u² u_pref)`.
/// Returns the polished solution and clarabel's own.
fn reference_solution<const M: usize, const N: usize>(p: &Problem<M, N>) -> (Vec<f64>, Vec<f64>) {
    let l = &p.limits;
    let active: Vec<usize> = (0..N).filter(|&i| !l.failed[i]).collect();
    let mut u = vec![0.0; N];
    let mut v = p.v;
    for i in 0..N {
        if l.failed[i] {
            u[i] = l.position[i];
            for j in 0..M {
                v[j] -= p.b[(j, i)] * u[i];
            }
        }
    }
    let n = active.len();
    let wv2: Vec<f64> = p.settings.virtual_weights.iter().map(|w| w * w).collect();
    let mut pm = vec![vec![0.0; n]; n];
    let mut q = vec![0.0; n];
    for (a, &i) in active.iter().enumerate() {
        for (c, &k) in active.iter().enumerate() {
            pm[a][c] = (0..M).map(|j| p.b[(j, i)] * wv2[j] * p.b[(j, k)]).sum();
        }
        let wu2 = p.settings.gamma * p.settings.actuator_weights[i].powi(2);
        pm[a][a] += wu2;
        q[a] = -(0..M).map(|j| p.b[(j, i)] * wv2[j] * v[j]).sum::<f64>() - wu2 * l.preferred[i];
    }
    let mut a_rows = vec![vec![0.0; n]; 2 * n];
    let mut b_vec = vec![0.0; 2 * n];
    for (a, &i) in active.iter().enumerate() {
        let (lo, hi) = bounds(
            l.position_min[i],
            l.position_max[i],
            l.position[i],
            l.rate_max_per_s[i],
            DT_S,
        );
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

fn lo_hi<const M: usize, const N: usize>(p: &Problem<M, N>, active: &[usize]) -> Vec<(f64, f64)> {
    let l = &p.limits;
    active
        .iter()
        .map(|&i| {
            bounds(
                l.position_min[i],
                l.position_max[i],
                l.position[i],
                l.rate_max_per_s[i],
                DT_S,
            )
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
    let mut b = SMatrix::<f64, M, N>::zeros();
    for i in 0..N {
        let scale = 10f64.powf(rng.uniform(-1.0, 1.0));
        for j in 0..M {
            b[(j, i)] = scale * rng.normal();
        }
    }
    let mut limits = ActuatorLimits::<N>::symmetric(1.0, 1.0);
    for i in 0..N {
        limits.position_min[i] = rng.uniform(-1.5, -0.2);
        limits.position_max[i] = rng.uniform(0.2, 1.5);
        limits.position[i] = rng.uniform(limits.position_min[i], limits.position_max[i]);
        // Rate window from a few percent of the range to beyond it.
        limits.rate_max_per_s[i] = 10f64.powf(rng.uniform(0.5, 2.5));
        limits.preferred[i] = rng.uniform(-0.5, 0.5);
    }
    for _ in 0..failures {
        limits.failed[rng.below(N)] = true;
    }
    let mut feasible = SVector::<f64, N>::zeros();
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
            rng.uniform(lo, hi)
        };
    }
    let v = (b * feasible) * request_scale;
    let mut settings = WlsSettings::<M, N>::uniform(10f64.powf(rng.uniform(-4.0, -1.0)));
    for j in 0..M {
        settings.virtual_weights[j] = rng.uniform(0.5, 2.0);
    }
    for i in 0..N {
        settings.actuator_weights[i] = rng.uniform(0.5, 2.0);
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
    let achieved = p.b * out.command;
    let residual = p.v - achieved;
    for j in 0..M {
        let scale = 1.0 + p.v[j].abs() + achieved[j].abs();
        assert!((out.achieved[j] - achieved[j]).abs() <= 1e-13 * scale);
        assert!((out.unachieved[j] - residual[j]).abs() <= 1e-13 * scale);
    }
}

/// `cases` random problems (seeded); every command within 1e-6 of clarabel's.
fn compare_with_clarabel<const M: usize, const N: usize>(
    seed: u64,
    cases: usize,
    request_scale: f64,
    failures: usize,
) -> (f64, f64, usize) {
    let mut rng = Rng::new(seed);
    let mut worst = 0.0_f64;
    let mut worst_raw = 0.0_f64;
    let mut iterations = 0.0;
    let mut unmet = 0;
    for case in 0..cases {
        let p = random_problem::<M, N>(&mut rng, request_scale, failures);
        let mut allocator = WlsAllocator::new(p.settings).unwrap();
        let out = allocator.allocate(&p.b, &p.v, &p.limits, DT_S);
        assert_eq!(out.status, AllocationStatus::Converged, "case {case}");
        check_bounds_and_residual(&p, &out);
        let (reference, raw) = reference_solution(&p);
        for i in 0..N {
            let e = (out.command[i] - reference[i]).abs();
            worst = worst.max(e);
            worst_raw = worst_raw.max((out.command[i] - raw[i]).abs());
            assert!(
                e < 1e-6,
                "case {case}, actuator {i}: {} vs {}",
                out.command[i],
                reference[i]
            );
        }
        iterations += out.iterations as f64;
        if out.unachieved.norm() > 1e-3 * p.v.norm().max(1.0) {
            unmet += 1;
        }
    }
    println!(
        "{M} x {N}, request x{request_scale}, {failures} failed, {cases} cases: \
         max |u − u_clarabel| = {worst:.1e} (clarabel before polishing {worst_raw:.1e}), \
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
    let b = SMatrix::<f64, 3, 4>::new(
        1.0, 0.0, 0.0, 0.5, //
        0.0, 1.0, 0.0, 0.5, //
        0.0, 0.0, 1.0, 0.5,
    );
    let mut limits = ActuatorLimits::<4>::symmetric(1.0, f64::INFINITY);
    limits.position[3] = 0.4;
    limits.failed[3] = true;
    let v = SVector::<f64, 3>::new(0.3, -0.2, 0.1);
    let mut allocator = WlsAllocator::new(WlsSettings::uniform(1e-9)).unwrap();
    let out = allocator.allocate(&b, &v, &limits, DT_S);
    assert_eq!(out.command[3], 0.4);
    for j in 0..3 {
        assert!((out.command[j] - (v[j] - 0.2)).abs() < 1e-6);
    }
    assert!(out.unachieved.norm() < 1e-6);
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
        let t = k as f64 * DT_S;
        p.v = base * (1.0 + 0.2 * (2.0 * std::f64::consts::PI * 0.5 * t).sin());
        let out = warm.allocate(&p.b, &p.v, &p.limits, DT_S);
        let mut cold = WlsAllocator::new(p.settings).unwrap();
        let cold_out = cold.allocate(&p.b, &p.v, &p.limits, DT_S);
        assert_eq!(out.status, AllocationStatus::Converged);
        assert_eq!(cold_out.status, AllocationStatus::Converged);
        for i in 0..24 {
            assert!((out.command[i] - cold_out.command[i]).abs() < 1e-9);
        }
        if k % 20 == 0 {
            let (reference, _) = reference_solution(&p);
            for i in 0..24 {
                assert!((out.command[i] - reference[i]).abs() < 1e-6);
            }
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
    let b = SMatrix::<f64, 1, 2>::new(1.0, 1.0);
    let mut limits = ActuatorLimits::<2>::symmetric(1.0, 2.0); // 2 /s → 0.02 per 10 ms step
    limits.position = SVector::<f64, 2>::new(0.5, -0.5);
    let mut allocator = WlsAllocator::new(WlsSettings::uniform(1e-6)).unwrap();
    let out = allocator.allocate(&b, &SVector::<f64, 1>::new(1.5), &limits, DT_S);
    assert!((out.command[0] - 0.52).abs() < 1e-12 && (out.command[1] + 0.48).abs() < 1e-12);
    assert_eq!(out.roles, [ActuatorRole::AtUpper, ActuatorRole::AtUpper]);
    assert!((out.unachieved[0] - (1.5 - 0.04)).abs() < 1e-12);
    // A position beyond a limit that has just moved in: the window collapses onto it.
    limits.position_max[0] = 0.3;
    let out = allocator.allocate(&b, &SVector::<f64, 1>::new(0.0), &limits, DT_S);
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
    let cost = |u: &SVector<f64, 24>| {
        let r = (p.b * u - p.v).component_mul(&p.settings.virtual_weights);
        let d = (u - p.limits.preferred).component_mul(&p.settings.actuator_weights);
        r.norm_squared() + p.settings.gamma * d.norm_squared()
    };
    assert!(cost(&out.command) < cost(&p.limits.position));
}

#[test]
fn a_non_finite_request_axis_is_ignored_and_flagged() {
    let b = SMatrix::<f64, 2, 2>::identity();
    let limits = ActuatorLimits::<2>::symmetric(1.0, f64::INFINITY);
    let mut allocator = WlsAllocator::new(WlsSettings::uniform(1e-6)).unwrap();
    let out = allocator.allocate(&b, &SVector::<f64, 2>::new(0.5, f64::NAN), &limits, DT_S);
    assert_eq!(out.ignored_axes, [false, true]);
    assert!((out.command[0] - 0.5).abs() < 1e-5);
    assert!(out.command[1].abs() < 1e-12); // only the preference acts on it
    assert_eq!(out.unachieved[1], 0.0);
}

#[test]
fn overflow_ends_in_the_degenerate_status_with_bounded_commands() {
    let b = SMatrix::<f64, 2, 3>::repeat(1e300);
    let limits = ActuatorLimits::<3>::symmetric(1.0, 10.0);
    let mut allocator = WlsAllocator::new(WlsSettings::uniform(1e-3)).unwrap();
    let out = allocator.allocate(&b, &SVector::<f64, 2>::new(1e300, -1e300), &limits, DT_S);
    assert_eq!(out.status, AllocationStatus::Degenerate);
    assert!(out.command.iter().all(|u| u.is_finite() && u.abs() <= 0.1));
    // Negative rate and dt: no rate window, position limits only.
    let b = SMatrix::<f64, 1, 1>::new(1.0);
    let mut limits = ActuatorLimits::<1>::symmetric(1.0, -10.0);
    let out = allocator_1().allocate(&b, &SVector::<f64, 1>::new(0.5), &limits, -DT_S);
    assert!((out.command[0] - 0.5).abs() < 1e-3);
    limits.rate_max_per_s[0] = f64::INFINITY;
    let out = allocator_1().allocate(&b, &SVector::<f64, 1>::new(0.5), &limits, 0.0);
    assert!((out.command[0] - 0.5).abs() < 1e-3); // ∞ · 0: no window
}

fn allocator_1() -> WlsAllocator<1, 1> {
    WlsAllocator::new(WlsSettings::uniform(1e-6)).unwrap()
}

#[test]
fn invalid_settings_are_refused() {
    assert!(WlsAllocator::<3, 4>::new(WlsSettings::uniform(0.0)).is_err());
    assert!(WlsAllocator::<3, 4>::new(WlsSettings::uniform(f64::NAN)).is_err());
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

fn garbage() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -2.0..2.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(f64::MAX), Just(0.0), Just(1e-300)],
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
        let b = SMatrix::<f64, 3, 6>::from_column_slice(&b);
        let v = SVector::<f64, 3>::from_column_slice(&v);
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
                let usable = !lo.is_nan() && !hi.is_nan() && lo <= hi && lo < f64::INFINITY && hi > f64::NEG_INFINITY;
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
    b: &SMatrix<f64, M, N>,
    v: &SVector<f64, M>,
    w_v: &SVector<f64, M>,
    u: &SVector<f64, N>,
) -> f64 {
    let r = v - b * u;
    (0..M).map(|j| (w_v[j] * r[j]).powi(2)).sum()
}

/// `γ ‖W_u (u − u_pref)‖²`.
fn secondary_cost<const N: usize>(
    gamma: f64,
    w_u: &SVector<f64, N>,
    u: &SVector<f64, N>,
    pref: &SVector<f64, N>,
) -> f64 {
    gamma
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
        b in prop::collection::vec(-10.0..10.0f64, 4 * 8),
        column_scale in prop::collection::vec(-2.0..1.0f64, 8),
        requests in prop::collection::vec(prop::collection::vec(-200.0..200.0f64, 4), 1..5),
        pmin in prop::collection::vec(-2.0..-0.01f64, 8),
        pmax in prop::collection::vec(0.01..2.0f64, 8),
        start in prop::collection::vec(0.0..1.0f64, 8),
        pref in prop::collection::vec(-1.0..1.0f64, 8),
        rate in prop::collection::vec(0.0..100.0f64, 8),
        failed in prop::collection::vec(any::<bool>(), 8),
        w_v in prop::collection::vec(0.0..3.0f64, 4),
        w_u in prop::collection::vec(0.1..3.0f64, 8),
        log_gamma in -6.0..0.0f64,
        dt in 0.0..0.05f64,
        preferred_at_position in any::<bool>(),
    ) {
        let mut bm = SMatrix::<f64, 4, 8>::from_column_slice(&b);
        for i in 0..8 {
            let s = 10f64.powf(column_scale[i]);
            for j in 0..4 {
                bm[(j, i)] *= s;
            }
        }
        let mut settings = WlsSettings::<4, 8>::uniform(10f64.powf(log_gamma));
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
            let v = SVector::<f64, 4>::from_column_slice(r);
            if preferred_at_position {
                limits.preferred = limits.position;
            }
            let out = allocator.allocate(&bm, &v, &limits, dt);
            let held = limits.position;
            let r_u = weighted_residual2(&bm, &v, &w_v, &out.command);
            let r_held = weighted_residual2(&bm, &v, &w_v, &held);
            let tol = 1e-9 * (1.0 + r_held);
            let j_u = r_u + secondary_cost(settings.gamma, &settings.actuator_weights, &out.command, &limits.preferred);
            let j_held = r_held + secondary_cost(settings.gamma, &settings.actuator_weights, &held, &limits.preferred);
            prop_assert!(j_u <= j_held + 1e-9 * (1.0 + j_held), "cost {} > {} held", j_u, j_held);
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
