//! The rate level's disturbance observer against the closed forms of the loop it closes:
//! one axis `ω̇ = a + d`, `ȧ = (α − a)/τ_a` (the lag the rate level models), a constant or
//! ramp disturbance `d`, stepped at 100 Hz with the plant integrated exactly in between.
//!
//! - P only, no observer: the steady rate error against a constant `d` is `d/K_p`;
//! - P and the observer: no steady error against a constant `d`;
//! - PI, no observer: against a ramp `d = ḋ t` the error tends to `ḋ/K_i`;
//! - PI and the observer: no steady error against the ramp;
//! - the observer's estimate converges to the disturbance, and stays while held.
//!
//! The plant is integrated and the closed forms evaluated in `f64` in either build; the
//! level runs in the crate's [`Real`].
#![allow(clippy::useless_conversion)] // `f64::from(Real)` converts in the f32 build

use fbw::rate_level::{RateLevel, RateLevelParams};
use fbw::reference_model::ReferenceModelParams;
use fbw::Real;
use nalgebra::{Matrix3, Vector3};

const DT_S: Real = 0.01;
const LAG_S: Real = 0.05;
const KP: Real = 8.0;

fn level(ki: Real, bandwidth_radps: Real) -> RateLevel {
    let reference = ReferenceModelParams {
        natural_frequency_radps: 20.0,
        damping_ratio: 1.0,
        command_limit: 2.0,
    };
    RateLevel::new(
        RateLevelParams {
            inertia_kgm2: Matrix3::identity(),
            reference: [reference; 3],
            kp_per_s: [KP; 3],
            ki_per_s2: [ki; 3],
            integrator_limit_radps2: [1.0e3; 3],
            actuator_lag_s: LAG_S,
            disturbance_bandwidth_radps: [bandwidth_radps; 3],
        },
        DT_S,
    )
    .unwrap()
}

/// Flies `seconds` against `d(t)` on the roll axis with a zero rate command; returns the
/// final rate error and disturbance estimate.
fn fly(level: &mut RateLevel, seconds: f64, d: impl Fn(f64) -> f64) -> (f64, f64) {
    // Plant state: rate ω and delivered acceleration a.
    let (mut w, mut a) = (0.0_f64, 0.0_f64);
    let mut estimate = 0.0;
    let sub = 100;
    let h = f64::from(DT_S) / sub as f64;
    let steps = (seconds / f64::from(DT_S)).round() as usize;
    for k in 0..steps {
        let out = level.update(
            &Vector3::zeros(),
            &Vector3::new(w as Real, 0.0, 0.0),
            &[false; 3],
        );
        estimate = f64::from(out.disturbance_radps2[0]);
        let alpha = f64::from(out.accel_cmd_radps2[0]);
        for j in 0..sub {
            let t = (k * sub + j) as f64 * h;
            // Exact over the sub-step for the lag; midpoint for the rate.
            let a_next = alpha + (a - alpha) * (-h / f64::from(LAG_S)).exp();
            w += h * (0.5 * (a + a_next) + d(t + 0.5 * h));
            a = a_next;
        }
    }
    (-w, estimate)
}

#[test]
fn proportional_only_leaves_the_closed_form_error_against_a_constant_disturbance() {
    let d = 0.8;
    let kp = f64::from(KP);
    let (e, _) = fly(&mut level(0.0, 0.0), 10.0, |_| d);
    // ω̇ = −K_p ω + d at rest: ω = d/K_p, the error −ω.
    assert!(
        (e + d / kp).abs() < 1e-3 * d / kp,
        "error {e}, closed form {}",
        -d / kp
    );
}

#[test]
fn the_observer_removes_the_error_against_a_constant_disturbance() {
    let d = 0.8;
    let mut l = level(0.0, 3.0);
    let (e, estimate) = fly(&mut l, 10.0, |_| d);
    assert!(e.abs() < 1e-4 * d / f64::from(KP), "error {e}");
    // The estimate is the disturbance, as an acceleration of the axis.
    assert!((estimate - d).abs() < 1e-3 * d, "estimate {estimate}");
}

#[test]
fn a_ramp_disturbance_leaves_rate_over_ki_with_pi_and_nothing_with_the_observer() {
    let (ki, slope) = (20.0, 0.5);
    let (e_pi, _) = fly(&mut level(ki as Real, 0.0), 20.0, |t| slope * t);
    // Type-1 loop against a ramp: the integral of the error grows with the ramp, the
    // error itself tends to −ḋ/K_i.
    assert!(
        (e_pi + slope / ki).abs() < 0.02 * slope / ki,
        "PI error {e_pi}, closed form {}",
        -slope / ki
    );
    let (e_dob, _) = fly(&mut level(ki as Real, 3.0), 20.0, |t| slope * t);
    assert!(e_dob.abs() < 0.01 * slope / ki, "observer error {e_dob}");
}

#[test]
fn an_invalid_rate_clears_the_estimate() {
    let mut l = level(0.0, 3.0);
    let _ = fly(&mut l, 3.0, |_| 0.8);
    let out = l.update(
        &Vector3::zeros(),
        &Vector3::new(Real::NAN, 0.0, 0.0),
        &[false; 3],
    );
    assert_eq!(out.disturbance_radps2[0], 0.0);
    assert!(out.accel_cmd_radps2.iter().all(|v| v.is_finite()));
}

#[test]
fn a_held_observer_keeps_its_estimate() {
    // Converged on 0.8, then held while the disturbance doubles: the estimate stays; once
    // released it moves on to the new disturbance.
    let mut l = level(0.0, 3.0);
    let (_, before) = fly(&mut l, 10.0, |_| 0.8);
    l.hold_observer(true);
    let (_, held) = fly(&mut l, 2.0, |_| 1.6);
    assert_eq!(held, before);
    l.hold_observer(false);
    let (_, released) = fly(&mut l, 10.0, |_| 1.6);
    assert!((released - 1.6).abs() < 1e-2, "estimate {released}");
}
