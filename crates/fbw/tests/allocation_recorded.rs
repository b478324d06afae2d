//! The WLS allocator on a recorded problem of the eVTOL at its thrust limit
//! (`data/wls_thrust_limit_case.txt`: six rotors on their upper speed limit, the tilts on
//! the edges of their rate windows), in both precisions: `cargo test -p fbw --test
//! allocation_recorded`, and with `--features f32` in the flight build's.
//!
//! In double precision the command must meet the optimality conditions, checked
//! independently of the allocator: the gradient of the cost, formed in f64 from the
//! problem's data, against each actuator's role. In single precision the multipliers'
//! rounding once made the primal active-set method free and hold the same two tilts in a
//! cycle until the iteration cap (and the point it then gave cost 9 times the start's),
//! and the damped Newton method on the dual alternate between two roles about one dual
//! point; it must stop before the cap. Single precision does not resolve this problem's
//! dual: the active-set method's command is the start (cost 9.93, the double-precision
//! optimum's 0.7834; README "Flight computer"), and the allocator's closing
//! coordinate-descent sweeps take it to 0.8046, which must stay within 5 % of the
//! optimum.
#![allow(clippy::useless_conversion)] // `f64::from(Real)` converts in the f32 build

use fbw::allocation::wls::{
    ActuatorLimits, ActuatorRole, AllocationStatus, WlsAllocator, WlsSettings,
};
use fbw::Real;
use nalgebra::{SMatrix, SVector};

const M: usize = 5;
const N: usize = 24;
const SINGLE: bool = core::mem::size_of::<Real>() == 4;

fn values(name: &str) -> Vec<Real> {
    let text = include_str!("data/wls_thrust_limit_case.txt");
    let line = text
        .lines()
        .find(|l| l.split_whitespace().next() == Some(name))
        .unwrap_or_else(|| panic!("no `{name}` in the case file"));
    line.split_whitespace()
        .skip(1)
        .map(|x| Real::from(f32::from_bits(x.parse().expect("a u32 bit pattern"))))
        .collect()
}

/// Cost `‖W_v (B δu − δv)‖² + γ ‖W_u (u − u_pref)‖²` and its gradient, in f64.
fn cost_and_gradient(
    b: &SMatrix<Real, M, N>,
    request: &SVector<Real, M>,
    origin: &SVector<Real, N>,
    limits: &ActuatorLimits<N>,
    weights: (&[f64; M], &[f64; N], f64),
    command: &SVector<Real, N>,
) -> (f64, [(f64, f64); N]) {
    let (w_v, w_u, gamma) = weights;
    let f = |x: Real| f64::from(x);
    let mut residual = [0.0_f64; M];
    for j in 0..M {
        residual[j] = -f(request[j]);
        for i in (0..N).filter(|&i| !limits.failed[i]) {
            residual[j] += f(b[(j, i)]) * (f(command[i]) - f(origin[i]));
        }
    }
    let mut cost: f64 = (0..M).map(|j| (w_v[j] * residual[j]).powi(2)).sum();
    let mut gradient = [(0.0, 0.0); N];
    for i in (0..N).filter(|&i| !limits.failed[i]) {
        let wu2 = gamma * w_u[i] * w_u[i];
        let d = f(command[i]) - f(limits.preferred[i]);
        cost += wu2 * d * d;
        let (mut g, mut scale) = (2.0 * wu2 * d, 2.0 * (wu2 * d).abs());
        for j in 0..M {
            let t = 2.0 * w_v[j] * w_v[j] * f(b[(j, i)]) * residual[j];
            g += t;
            scale += t.abs();
        }
        gradient[i] = (g, scale);
    }
    (cost, gradient)
}

#[test]
fn a_recorded_problem_at_the_thrust_limit_converges() {
    let b = SMatrix::<Real, M, N>::from_column_slice(&values("b"));
    let request = SVector::<Real, M>::from_column_slice(&values("request_increment"));
    let origin = SVector::<Real, N>::from_column_slice(&values("origin"));
    let mut limits = ActuatorLimits::<N>::symmetric(1.0, 1.0);
    limits.position_min = SVector::from_column_slice(&values("position_min"));
    limits.position_max = SVector::from_column_slice(&values("position_max"));
    limits.rate_max_per_s = SVector::from_column_slice(&values("rate_max_per_s"));
    limits.position = SVector::from_column_slice(&values("position"));
    limits.preferred = SVector::from_column_slice(&values("preferred"));
    for failed in &mut limits.failed[20..] {
        *failed = true; // the four surfaces the eVTOL does not have
    }
    let dt_s = values("dt")[0];
    let w_v = [1.0, 1.0, 1.0, 0.1, 0.3];
    let w_u: [f64; N] = core::array::from_fn(|i| if i < 8 { 0.006 } else { 1.145_915_6 });
    let gamma = 0.001;
    let settings = WlsSettings::<M, N> {
        virtual_weights: SVector::from(w_v.map(|w| w as Real)),
        actuator_weights: SVector::from(w_u.map(|w| w as Real)),
        gamma: gamma as Real,
        max_iterations: 40,
    };
    let mut allocator = WlsAllocator::new(settings).expect("valid settings");
    let out = allocator.allocate_about(&b, &request, &origin, &limits, dt_s);
    let weights = (&w_v, &w_u, f64::from(settings.gamma));
    let (cost, gradient) = cost_and_gradient(&b, &request, &origin, &limits, weights, &out.command);
    let (start_cost, _) =
        cost_and_gradient(&b, &request, &origin, &limits, weights, &limits.position);
    println!(
        "{} precision: {} iterations, {:?}, cost {cost:.4} (holding the positions {start_cost:.4})",
        if SINGLE { "single" } else { "double" },
        out.iterations,
        out.status
    );
    assert_eq!(
        out.status,
        AllocationStatus::Converged,
        "after {} iterations",
        out.iterations
    );
    if SINGLE {
        /// The double-precision build's cost on this problem.
        const OPTIMUM: f64 = 0.7834;
        assert!(
            cost <= 1.05 * OPTIMUM,
            "cost {cost}, the optimum's {OPTIMUM}, the start's {start_cost}"
        );
        return;
    }
    assert!(cost < start_cost);
    // Optimality: g ≥ 0 on a lower bound, ≤ 0 on an upper one, 0 when free, relative to
    // the terms that make it up; and the roles are where the command is: on its bound
    // (position limit or the rate limit over dt, computed here) or inside both.
    let mut worst = 0.0_f64;
    for i in (0..N).filter(|&i| !limits.failed[i]) {
        let f = |x: Real| f64::from(x);
        let pos = f(limits.position[i]);
        let step = f(limits.rate_max_per_s[i]) * f(dt_s);
        let lower = f(limits.position_min[i]).max(pos - step);
        let upper = f(limits.position_max[i]).min(pos + step);
        let u = f(out.command[i]);
        let tol = 1e-9 * (1.0 + lower.abs().max(upper.abs()));
        let placed = match out.roles[i] {
            ActuatorRole::AtLower => (u - lower).abs() <= tol,
            ActuatorRole::AtUpper => (u - upper).abs() <= tol,
            ActuatorRole::Free => u >= lower - tol && u <= upper + tol,
            ActuatorRole::Failed | ActuatorRole::Excluded => false,
        };
        assert!(
            placed,
            "actuator {i}: {:?} at {u}, bounds [{lower}, {upper}]",
            out.roles[i]
        );
        let (g, scale) = gradient[i];
        let violation = match out.roles[i] {
            ActuatorRole::AtLower => (-g).max(0.0),
            ActuatorRole::AtUpper => g.max(0.0),
            ActuatorRole::Free => g.abs(),
            ActuatorRole::Failed | ActuatorRole::Excluded => f64::INFINITY,
        };
        worst = worst.max(violation / scale.max(f64::MIN_POSITIVE));
    }
    println!("largest relative violation of the optimality conditions: {worst:.1e}");
    assert!(worst < 1e-6, "largest relative violation {worst:.1e}");
}
