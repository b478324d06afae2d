//! Trim solver checks on the quad tilt-rotor of `common/mod.rs`, against statics worked
//! by hand: hover speeds from thrust = weight and the lever rule, redundant unknowns,
//! wing-borne trim, and clear failures on infeasible requests.
mod common;
use common::*;
use fdm_core::quaternion::EulerAngles;
use fdm_core::tiltrotor::AircraftState;
use fdm_core::trim::{Condition, Problem, ResidualSet, Status, Unknown};
use fdm_core::Vector3;
use std::f64::consts::FRAC_PI_2;

fn hover_base() -> AircraftState {
    let (s, _) = hover_state_and_commands();
    s
}

fn hover_problem(ac: &fdm_core::tiltrotor::TiltRotor) -> Problem {
    let mut p = Problem::new(Condition::default(), hover_base(), EulerAngles::default());
    p.add_with_limits(ac, Unknown::Pitch, 0.05);
    p.add_with_limits(ac, Unknown::Roll, -0.05);
    for i in 0..4 {
        p.add_with_limits(ac, Unknown::RotorSpeed(1 << i), 40.0);
    }
    p
}

#[test]
fn hover_trim_finds_the_thrust_equals_weight_speed() {
    let ac = quad(true);
    let r = hover_problem(&ac).solve(&ac, &env());
    assert_eq!(r.status, Status::Converged, "{r:?}");
    assert!(r.residual_norm < 1e-10);
    let n = hover_speed_revps();
    for i in 0..4 {
        let got = r.state.rotor_speed_revps[i];
        assert!((got - n).abs() < 1e-7 * n, "rotor {i}: {got} vs {n}");
    }
    assert!(r.values[0].abs() < 1e-9 && r.values[1].abs() < 1e-9);
    assert!(r.iterations < 20, "{} iterations", r.iterations);
}

#[test]
fn an_offset_cg_shifts_thrust_to_the_near_rotors_by_the_lever_rule() {
    let mut ac = quad(true);
    ac.airframe.cg_b_m = Vector3::new(0.1, 0.0, 0.0);
    let r = hover_problem(&ac).solve(&ac, &env());
    assert_eq!(r.status, Status::Converged, "{r:?}");
    // Whole-vehicle CG x: airframe 10 kg at 0.1 m, rotors symmetric in x at hover tilt.
    let m = AIRFRAME_KG + 4.0 * ROTOR_KG;
    let xc = AIRFRAME_KG * 0.1 / m;
    // Front pair at x = 0.5, rear at -0.5: T_f (0.5 - xc) = T_r (0.5 + xc), 2T_f + 2T_r = W.
    let w = m * G;
    let tf = w * (0.5 + xc) / 1.0;
    let tr = w * (0.5 - xc) / 1.0;
    let nf = (tf / 2.0 / C_T0).sqrt();
    let nr = (tr / 2.0 / C_T0).sqrt();
    let s = &r.state.rotor_speed_revps;
    assert!(
        (s[0] - nf).abs() < 1e-6 * nf && (s[1] - nf).abs() < 1e-6 * nf,
        "{s:?} vs {nf}"
    );
    assert!(
        (s[2] - nr).abs() < 1e-6 * nr && (s[3] - nr).abs() < 1e-6 * nr,
        "{s:?} vs {nr}"
    );
}

#[test]
fn redundant_unknowns_get_the_lowest_peak_speed() {
    // Tilt as an extra unknown with the vertical residuals only: many solutions; the
    // lowest peak speed is all four equal at thrust = weight / 4 with the rotors upright.
    let ac = quad(true);
    let mut p = Problem::new(Condition::default(), hover_base(), EulerAngles::default());
    p.residuals = ResidualSet::VERTICAL;
    p.add(Unknown::RotorSpeed(0b0001), 60.0, 0.0, 150.0);
    p.add(Unknown::RotorSpeed(0b0010), 40.0, 0.0, 150.0);
    p.add(Unknown::RotorSpeed(0b0100), 35.0, 0.0, 150.0);
    p.add(Unknown::RotorSpeed(0b1000), 55.0, 0.0, 150.0);
    p.add(Unknown::Tilt(0b1111), 1.4, 1.2, FRAC_PI_2);
    let r = p.solve(&ac, &env());
    assert_eq!(r.status, Status::Converged, "{r:?}");
    let n = hover_speed_revps();
    let peak = r.state.rotor_speed_revps[..4]
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    assert!(
        peak < n * 1.001,
        "peak {peak} vs the equal-speed optimum {n}: {:?}",
        r.state.rotor_speed_revps
    );
}

#[test]
fn wing_borne_trim_at_25_mps_converges_with_lift_carrying_the_weight() {
    let ac = quad(true);
    let mut base = AircraftState::default();
    for i in 0..4 {
        base.rotor_speed_revps[i] = 30.0;
    }
    let cond = Condition {
        airspeed_mps: 25.0,
        altitude_m: 100.0,
        ..Condition::default()
    };
    let mut p = Problem::new(cond, base, EulerAngles::default());
    p.residuals = ResidualSet::LONGITUDINAL;
    p.add_with_limits(&ac, Unknown::Pitch, 0.05);
    p.add_with_limits(&ac, Unknown::Surface(2), 0.0);
    p.add_with_limits(&ac, Unknown::RotorSpeed(0b1111), 30.0);
    let r = p.solve(&ac, &env());
    assert_eq!(r.status, Status::Converged, "{r:?}");
    let (_, out) = ac.derivative(
        &env(),
        &r.state.to_vector(),
        &r.commands,
        &Default::default(),
        &Vector3::zeros(),
    );
    assert!(
        out.airframe_load_factor > 0.95,
        "{}",
        out.airframe_load_factor
    );
}

#[test]
fn infeasible_requests_fail_with_a_status_and_the_best_point() {
    let mut ac = quad(true);
    for i in 0..4 {
        ac.rotors[i].motor.max_speed_revps = 30.0; // well below the hover speed
    }
    let r = hover_problem(&ac).solve(&ac, &env());
    assert!(r.status != Status::Converged, "{r:?}");
    assert!(r.residual_norm.is_finite() && r.residual_norm > 0.1);
    assert!(
        r.active[2..6].iter().all(|a| *a),
        "speeds end on their bound: {:?}",
        r.active
    );

    // Unknowns that do not affect the residuals: a surface at zero airspeed (from a
    // base point that is not balanced).
    let ac = quad(true);
    let mut base = hover_base();
    base.rotor_speed_revps[..4].copy_from_slice(&[40.0; 4]);
    let mut p = Problem::new(Condition::default(), base, EulerAngles::default());
    p.add_with_limits(&ac, Unknown::Surface(0), 0.0);
    let r = p.solve(&ac, &env());
    assert_eq!(r.status, Status::SingularJacobian, "{r:?}");

    // A malformed problem.
    let p = Problem::new(Condition::default(), hover_base(), EulerAngles::default());
    assert_eq!(p.solve(&ac, &env()).status, Status::InvalidProblem);
}

#[test]
fn an_unknown_held_on_its_bound_leaves_the_others_a_full_newton_step() {
    // The heave balance alone, with the front pair starting on its upper bound below the
    // hover speed: the minimum-norm step would raise both pairs equally; with the front
    // pair frozen on its bound the rear pair takes the whole step and Newton converges
    // in a few iterations (clamping the step alone only halves the residual per
    // iteration: about 30 iterations to 1e-10).
    let ac = quad(true);
    let n_h = hover_speed_revps();
    let mut p = Problem::new(Condition::default(), hover_base(), EulerAngles::default());
    p.residuals = ResidualSet { mask: 0b100 };
    p.settings.minimize_peak_speed = false;
    p.add(Unknown::RotorSpeed(0b0011), 0.95 * n_h, 0.0, 0.95 * n_h);
    p.add(Unknown::RotorSpeed(0b1100), 0.95 * n_h, 0.0, 150.0);
    let r = p.solve(&ac, &env());
    assert_eq!(r.status, Status::Converged, "{r:?}");
    // Heave statics: 2 c_T0 (n_f² + n_r²) = W, with the front pair within its bound.
    let (n_f, n_r) = (r.values[0], r.values[1]);
    assert!(n_f <= 0.95 * n_h);
    let w = 4.0 * C_T0 * n_h * n_h;
    let t = 2.0 * C_T0 * (n_f * n_f + n_r * n_r);
    assert!((t - w).abs() < 1e-8 * w, "{t} vs {w}");
    assert!(r.iterations <= 8, "{} iterations", r.iterations);
}
