//! The inner loop on a synthetic quad tilt-rotor: random and non-finite sensor and pilot
//! inputs never give non-finite or out-of-limit commands (property test), and a roll-rate
//! request produces a roll moment of the right sign.
//!
//! The loop runs in the crate's [`Real`]; the closed forms are evaluated in `f64` from the
//! values it was given, and its outputs compared as `f64`.
#![allow(clippy::useless_conversion)] // `f64::from(Real)` converts in the f32 build

mod common;

use common::real;
use fbw::attitude_level::AttitudeLevelParams;
use fbw::effectiveness::{
    ActuatorVector, EngineModel, SurfaceModel, VehicleModel, ACTUATORS, MAX_ENGINES, MAX_SURFACES,
    SURFACE_OFFSET, TILT_OFFSET,
};
use fbw::inner_loop::{
    AllocationParams, DampingParams, InnerLoop, InnerLoopInput, InnerLoopParams, InnerMode,
    SurfaceScheduleParams,
};
use fbw::math::consts::FRAC_PI_2;
use fbw::rate_level::RateLevelParams;
use fbw::reference_model::ReferenceModelParams;
use fbw::Real;
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

// Bounds of the closed-form checks of the requested moments [N·m, relative beyond 1 N·m].
#[cfg(not(feature = "f32"))]
const WEATHERCOCK_MOMENT: f64 = 1e-9;
/// Single-precision rounding of the two requests (8.4e-8 seen).
#[cfg(feature = "f32")]
const WEATHERCOCK_MOMENT: f64 = 1e-6;
#[cfg(not(feature = "f32"))]
const CROSS_DAMPING_MOMENT: f64 = 1e-9;
/// Single-precision rounding of the two requests (3.2e-8 seen).
#[cfg(feature = "f32")]
const CROSS_DAMPING_MOMENT: f64 = 1e-6;

fn params() -> InnerLoopParams {
    let engine = |x: Real, y: Real, spin: Real| EngineModel {
        pivot_b_m: Vector3::new(x, y, -0.05),
        pylon_b_m: Vector3::new(0.1, 0.0, 0.0),
        tilt_axis_b: Vector3::y(),
        thrust_axis_b: Vector3::x(),
        diameter_m: 0.5,
        thrust_coefficients: [0.1, -0.175, 0.0],
        power_coefficients: [0.045, 0.0, -0.12],
        advance_ratio_max: 0.66,
        spin_sign: spin,
        speed_min_revps: 9.0,
        speed_max_revps: 95.0,
        speed_rate_revps2: Real::INFINITY,
        tilt_min_rad: -0.09,
        tilt_max_rad: 1.66,
        tilt_rate_radps: 0.52,
        thrust_offset_gain: 1.0,
        h_force_coefficient: 0.01,
    };
    let mut engines = [engine(0.0, 0.0, 1.0); MAX_ENGINES];
    engines[0] = engine(0.5, -0.5, 1.0);
    engines[1] = engine(0.5, 0.5, -1.0);
    engines[2] = engine(-0.5, -0.5, -1.0);
    engines[3] = engine(-0.5, 0.5, 1.0);
    let surface = SurfaceModel {
        moment_coefficients_per_rad: Vector3::new(0.14, -0.02, 0.0),
        lift_per_rad: 0.3,
        min_rad: -0.44,
        max_rad: 0.44,
        rate_radps: 7.0,
    };
    let mut surfaces = [surface; MAX_SURFACES];
    surfaces[1].moment_coefficients_per_rad[0] = -0.14;
    let reference = ReferenceModelParams {
        natural_frequency_radps: 20.0,
        damping_ratio: 1.0,
        command_limit: 1.6,
    };
    InnerLoopParams {
        vehicle: VehicleModel {
            engines,
            engine_count: 4,
            surfaces,
            surface_count: 2,
            cg_b_m: Vector3::zeros(),
            reference_area_m2: 1.0,
            span_m: 3.0,
            chord_m: 0.33,
            density_kgpm3: 1.225,
        },
        rate: RateLevelParams {
            inertia_kgm2: Matrix3::from_diagonal(&Vector3::new(2.0, 2.5, 4.0)),
            reference: [reference; 3],
            kp_per_s: [10.0; 3],
            ki_per_s2: [20.0; 3],
            integrator_limit_radps2: [2.0; 3],
            actuator_lag_s: 0.05,
            disturbance_bandwidth_radps: [0.0; 3],
        },
        attitude: AttitudeLevelParams {
            reference: [ReferenceModelParams {
                natural_frequency_radps: 8.4,
                ..reference
            }; 3],
            kp_per_s: [3.0; 2],
            ki_per_s2: [0.5; 2],
            integrator_limit_radps: [0.2; 2],
            turn_coordination_speed_mps: 15.0,
            rate_loop_lag_s: 0.08,
            command_filter_s: 0.0,
        },
        allocation: AllocationParams {
            virtual_weights: [1.0, 1.0, 1.0, 0.3, 0.3],
            speed_weight_per_revps: 0.006,
            tilt_weight_per_rad: 1.1,
            surface_weight_per_rad: 1.1,
            gamma: 1e-3,
            max_iterations: 40,
            motor_lag_s: 0.06,
        },
        surfaces: SurfaceScheduleParams {
            pitot_noise_variance_m2ps2: 0.48,
            min_airspeed_mps: 5.0,
            fade_width_mps: 3.0,
        },
        damping: DampingParams {
            coefficients: [-0.5, -12.0, -0.1],
            cross_coefficients: [0.15, -0.05],
            pitch_stiffness_per_rad: -0.6,
            yaw_stiffness_per_rad: 0.07,
            sideslip_leak_per_s: 0.05,
            fraction: 0.8,
        },
        rate_turn_coordination: 0.0,
        rate_turn_coordination_bank_s: 0.0,
    }
}

fn hover_actuators() -> ActuatorVector {
    let mut u = ActuatorVector::zeros();
    for i in 0..4 {
        u[i] = 60.0;
        u[TILT_OFFSET + i] = FRAC_PI_2;
    }
    u
}

fn input(mode: InnerMode) -> InnerLoopInput {
    InnerLoopInput {
        mode,
        command: Vector3::zeros(),
        omega_b_radps: Vector3::zeros(),
        attitude_rad: [0.0; 2],
        airspeed_mps: 0.0,
        alpha_rad: Real::NAN,
        force_request_n: [0.0, -100.0],
        preferred_tilt_rad: [FRAC_PI_2; MAX_ENGINES],
        preferred_speed_revps: [Real::NAN; MAX_ENGINES],
        failed: [false; ACTUATORS],
        excitation_nm: [0.0; 3],
        lateral_specific_force_mps2: 0.0,
    }
}

fn check_limits(p: &InnerLoopParams, out: &fbw::inner_loop::InnerLoopOutput) {
    for (i, e) in p
        .vehicle
        .engines
        .iter()
        .enumerate()
        .take(p.vehicle.engine_count)
    {
        let n = out.speed_cmd_revps[i];
        let d = out.tilt_cmd_rad[i];
        assert!(
            n.is_finite() && n >= e.speed_min_revps && n <= e.speed_max_revps,
            "n {n}"
        );
        assert!(
            d.is_finite() && d >= e.tilt_min_rad && d <= e.tilt_max_rad,
            "tilt {d}"
        );
    }
    for (j, s) in p
        .vehicle
        .surfaces
        .iter()
        .enumerate()
        .take(p.vehicle.surface_count)
    {
        let x = out.surface_cmd_rad[j];
        assert!(
            x.is_finite() && x >= s.min_rad && x <= s.max_rad,
            "surface {x}"
        );
    }
    assert!(out.request.iter().take(3).all(|m| m.is_finite()));
}

#[test]
fn a_roll_rate_command_asks_for_and_gets_a_positive_roll_moment() {
    let p = params();
    let mut lp = InnerLoop::new(p, 0.01).unwrap();
    lp.reset(&hover_actuators(), &Vector3::zeros(), [0.0; 2], 0.0, 0.0);
    let mut i = input(InnerMode::Rate);
    i.command = Vector3::new(0.3, 0.0, 0.0);
    let out = lp.step(&i);
    assert!(out.request[0] > 0.0 && out.achieved[0] > 0.0);
    // Right rotors slow down, left ones speed up (positive roll = right wing down).
    assert!(out.speed_cmd_revps[0] > out.speed_cmd_revps[1]);
    check_limits(&p, &out);
}

#[test]
fn the_sideslip_estimate_follows_a_flat_skid_and_its_weathercock_moment_is_cancelled() {
    // Wings level, no side force, α = 0, a steady yaw rate r: β̇ = −r − λβ, so
    // β(t) = −(r/λ)(1 − e^{−λt}), the closed form the estimate must follow.
    let (dt, r, v, lambda): (Real, Real, Real, f64) = (0.01, 0.2, 25.0, 0.05);
    let p = params();
    let mut off = p;
    off.damping.yaw_stiffness_per_rad = 0.0;
    let mut lp = InnerLoop::new(p, dt).unwrap();
    let mut lp_off = InnerLoop::new(off, dt).unwrap();
    for l in [&mut lp, &mut lp_off] {
        l.reset(&hover_actuators(), &Vector3::zeros(), [0.0; 2], v, 0.0);
    }
    let mut i = input(InnerMode::Rate);
    i.airspeed_mps = v;
    i.alpha_rad = 0.0;
    i.omega_b_radps = Vector3::new(0.0, 0.0, r);
    i.command = Vector3::new(0.0, 0.0, r);
    for k in 1..=200 {
        let out = lp.step(&i);
        let out_off = lp_off.step(&i);
        let t = k as f64 * f64::from(dt);
        let exact = -(f64::from(r) / lambda) * (1.0 - (-lambda * t).exp());
        let estimate = f64::from(out.sideslip_est_rad);
        assert!(
            (estimate - exact).abs() < 1e-3 * exact.abs(),
            "t {t}: {estimate} vs {exact}"
        );
        // The request differs by the weathercock moment ½ρV²S b c_nβ β̂ taken away
        // (a fraction k_d of it), as long as the inputs are the same.
        if k == 1 {
            let f = |x: Real| f64::from(x);
            let q_s_b = 0.5
                * f(p.vehicle.density_kgpm3)
                * f(v)
                * f(v)
                * f(p.vehicle.reference_area_m2)
                * f(p.vehicle.span_m);
            let n_beta = q_s_b * f(p.damping.yaw_stiffness_per_rad) * estimate;
            let expected = -f(p.damping.fraction) * n_beta;
            let got = f(out.request[2]) - f(out_off.request[2]);
            assert!(
                (got - expected).abs() < WEATHERCOCK_MOMENT * (1.0 + expected.abs()),
                "{got} vs {expected}"
            );
        }
    }
    // Below the surfaces' fade-in it decays and does not integrate.
    i.airspeed_mps = 4.0;
    let before = lp.step(&i).sideslip_est_rad;
    let after = lp.step(&i).sideslip_est_rad;
    assert!(after.abs() < before.abs() && after.abs() > 0.99 * before.abs());
}

#[test]
fn the_cross_rate_damping_is_cancelled_with_the_direct_terms() {
    // A steady yaw rate at 25 m/s: the roll request differs from that of a vehicle
    // without c_lr by k_d ¼ρVS b² c_lr r (and the yaw request by the c_np p of a roll rate).
    let (dt, v): (Real, Real) = (0.01, 25.0);
    let p = params();
    let mut off = p;
    off.damping.cross_coefficients = [0.0, 0.0];
    for (omega, axis, c) in [
        (
            Vector3::new(0.0, 0.0, 0.2),
            0,
            p.damping.cross_coefficients[0],
        ),
        (
            Vector3::new(0.2, 0.0, 0.0),
            2,
            p.damping.cross_coefficients[1],
        ),
    ] {
        let mut lp = InnerLoop::new(p, dt).unwrap();
        let mut lp_off = InnerLoop::new(off, dt).unwrap();
        let mut i = input(InnerMode::Rate);
        i.airspeed_mps = v;
        i.omega_b_radps = omega;
        i.command = omega;
        for l in [&mut lp, &mut lp_off] {
            l.reset(&hover_actuators(), &omega, [0.0; 2], v, 0.0);
        }
        let (out, out_off) = (lp.step(&i), lp_off.step(&i));
        let f = |x: Real| f64::from(x);
        let q_v = 0.25 * f(p.vehicle.density_kgpm3) * f(v) * f(p.vehicle.reference_area_m2);
        let rate = f(if axis == 0 { omega[2] } else { omega[0] });
        let expected = -f(p.damping.fraction) * q_v * f(p.vehicle.span_m).powi(2) * f(c) * rate;
        let got = f(out.request[axis]) - f(out_off.request[axis]);
        assert!(
            (got - expected).abs() < CROSS_DAMPING_MOMENT * (1.0 + expected.abs()),
            "axis {axis}: {got} vs {expected}"
        );
        assert!(expected.abs() > 0.01);
    }
}

#[test]
fn rate_mode_adds_the_steady_turn_rate_of_the_commanded_bank_above_the_coordination_speed() {
    // A bank Φ held at 25 m/s, no stick: the yaw-rate reference settles on
    // k g sin Φ cos Θ / V (METHODS §3.3); at 10 m/s, below the coordination speed, on 0.
    let (dt, bank, pitch): (Real, Real, Real) = (0.01, 0.3, 0.05);
    let (bank_f, pitch_f) = (f64::from(bank), f64::from(pitch));
    let mut p = params();
    p.rate_turn_coordination = 0.8;
    p.rate_turn_coordination_bank_s = 2.0;
    for (v, expected) in [
        (25.0, 0.8 * 9.80665 * bank_f.sin() * pitch_f.cos() / 25.0),
        (10.0, 0.0),
    ] {
        let mut lp = InnerLoop::new(p, dt).unwrap();
        lp.reset(&hover_actuators(), &Vector3::zeros(), [bank, pitch], v, 0.0);
        let mut i = input(InnerMode::Rate);
        i.airspeed_mps = v;
        i.attitude_rad = [bank, pitch];
        let mut r_ref = f64::NAN;
        for _ in 0..200 {
            r_ref = f64::from(lp.step(&i).rate.rate_ref_radps[2]);
        }
        assert!(
            (r_ref - expected).abs() < 1e-6,
            "V {v}: {r_ref} vs {expected}"
        );
    }
    // The coordination's bank integrates the roll-rate reference (0 here) and follows
    // the measured bank with its time constant τ: after a jump of the measured bank to
    // Φ it is Φ (1 − (1 − Δt/τ)^k) k steps later, not Φ at once.
    let mut lp = InnerLoop::new(p, dt).unwrap();
    lp.reset(&hover_actuators(), &Vector3::zeros(), [0.0, 0.0], 25.0, 0.0);
    let mut i = input(InnerMode::Rate);
    i.airspeed_mps = 25.0;
    lp.step(&i);
    i.attitude_rad = [bank, 0.0];
    let steps = 400;
    let mut r_ref = f64::NAN;
    for _ in 0..steps {
        r_ref = f64::from(lp.step(&i).rate.rate_ref_radps[2]);
    }
    let tau = f64::from(p.rate_turn_coordination_bank_s);
    let bank_k = bank_f * (1.0 - (1.0 - f64::from(dt) / tau).powi(steps));
    let expected = 0.8 * 9.80665 * bank_k.sin() / 25.0;
    let full = 0.8 * 9.80665 * bank_f.sin() / 25.0;
    // (the yaw reference model lags the slowly rising command by about 2ζ/ω_n = 0.1 s)
    assert!(
        (r_ref - expected).abs() < 0.01 * full,
        "{r_ref} vs {expected}"
    );
    assert!(expected < 0.9 * full);
}

fn maybe_nan(x: Real, nan: bool) -> Real {
    if nan {
        Real::NAN
    } else {
        x
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn any_inputs_give_finite_commands_within_the_limits(
        steps in prop::collection::vec(
            (prop::array::uniform3(real(-50.0, 50.0)), prop::array::uniform3(real(-20.0, 20.0)),
             prop::array::uniform2(real(-4.0, 4.0)), real(-10.0, 100.0), any::<u16>(), any::<bool>(),
             real(-1000.0, 1000.0), any::<u8>()),
            1..25),
    ) {
        let mut p = params();
        // With the rate mode's turn coordination on (its bank integrates whatever comes).
        p.rate_turn_coordination = 0.7;
        p.rate_turn_coordination_bank_s = 2.0;
        let mut lp = InnerLoop::new(p, 0.01).unwrap();
        lp.reset(&hover_actuators(), &Vector3::zeros(), [0.0; 2], 0.0, 0.0);
        for (cmd, omega, att, v, nan_mask, rate_mode, fz, failed) in steps {
            let mut i = input(if rate_mode { InnerMode::Rate } else { InnerMode::Attitude });
            let m = |k: u16| nan_mask & (1 << k) != 0;
            i.command = Vector3::new(maybe_nan(cmd[0], m(0)), maybe_nan(cmd[1], m(1)), maybe_nan(cmd[2], m(2)));
            i.omega_b_radps = Vector3::new(maybe_nan(omega[0], m(3)), maybe_nan(omega[1], m(4)), maybe_nan(omega[2], m(5)));
            i.attitude_rad = [maybe_nan(att[0], m(6)), maybe_nan(att[1], m(7))];
            i.airspeed_mps = maybe_nan(v, m(8));
            i.alpha_rad = maybe_nan(att[1] * 0.3, m(14));
            i.force_request_n = [maybe_nan(0.0, m(9)), maybe_nan(fz, m(10))];
            if m(11) {
                i.preferred_tilt_rad = [Real::NAN; MAX_ENGINES];
            }
            if m(12) { i.omega_b_radps[0] = Real::INFINITY; }
            if m(13) { i.airspeed_mps = Real::NEG_INFINITY; }
            i.excitation_nm = [maybe_nan(fz, m(15)), if m(9) { Real::INFINITY } else { 0.0 }, cmd[2] * 100.0];
            i.lateral_specific_force_mps2 = if m(1) && m(2) { Real::NAN } else { 0.01 * fz };
            i.failed[(failed as usize) % ACTUATORS] = failed % 3 == 0;
            if failed % 5 == 0 { i.failed[SURFACE_OFFSET] = true; }
            let out = lp.step(&i);
            check_limits(&p, &out);
        }
    }
}
