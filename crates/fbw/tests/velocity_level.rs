//! The velocity level (METHODS §3.5) against closed forms: the observers converge on
//! exact measurements of a known motion, the schedule interpolates linearly, the
//! incremental inversion asks for `m Δa` more force, the propellers' body-z band and the
//! pitch correction's limits hold, and arbitrary inputs give finite outputs.
//!
//! The level runs in the crate's [`Real`]; the closed forms are evaluated in `f64` from
//! the values the level was given, and its outputs compared as `f64`.
#![allow(clippy::useless_conversion)] // `f64::from(Real)` converts in the f32 build
mod common;

use common::{real, HUGE};
use fbw::effectiveness::MAX_ENGINES;
use fbw::velocity_level::{
    SchedulePoint, TransitionSchedule, VelocityLevel, VelocityLevelInput, VelocityLevelParams,
};
use fbw::Real;
use nalgebra::Vector3;
use proptest::prelude::*;

const G: Real = 9.806_65;

// Bounds of the closed-form checks where the f32 build needs looser ones.
#[cfg(not(feature = "f32"))]
mod bound {
    pub const ON_THE_FLOOR: f64 = 1e-9;
    pub const BANDED_REQUEST: f64 = 1e-9;
    pub const AT_A_LIMIT: f64 = 1e-12;
}
#[cfg(feature = "f32")]
mod bound {
    // Single-precision rounding (ε = 1.2e-7); the worst error seen in brackets.
    /// The level forms the floor `−r |Z|` in f32, the test in f64 (3.0e-8 on 2 N).
    pub const ON_THE_FLOOR: f64 = 1e-6;
    /// The band's 2 s low-pass: `1 − e^(−Δt/τ)` = 0.005 carries f32's rounding of 1 as
    /// 1.2e-5 of itself, and the centre's error grows with it (5.2e-4 N of ~300 N by step 100).
    pub const BANDED_REQUEST: f64 = 2e-3;
    /// A correction held at its limit is the limit in f32, 0.14 or 0.2 rounded (3.0e-9).
    pub const AT_A_LIMIT: f64 = 1e-7;
}
use bound::*;

fn point(v: Real, tilt: Real, pitch: Real, z: Real, share: Real) -> SchedulePoint {
    SchedulePoint {
        airspeed_mps: v,
        tilt_rad: tilt,
        pitch_rad: pitch,
        force_z_n: z,
        airframe_share: share,
        speed_revps: [v; MAX_ENGINES],
    }
}

fn params() -> VelocityLevelParams {
    VelocityLevelParams {
        mass_kg: 39.0,
        gravity_mps2: G,
        airspeed_observer_radps: 0.5,
        pitot_min_airspeed_mps: 5.0,
        climb_observer_radps: 1.0,
        airspeed_ref_time_constant_s: 2.0,
        airspeed_accel_limit_mps2: 1.0,
        airspeed_decel_limit_mps2: 0.5,
        airspeed_ref_lead_mps: 2.0,
        airspeed_jerk_limit_mps3: 0.5,
        airspeed_gains: [0.8, 0.1],
        climb_limits_mps: [-3.0, 6.0],
        climb_accel_limit_mps2: 1.0,
        climb_gains: [1.2, 0.9, 0.1],
        inversion_filter_s: 0.1,
        actuator_lag_s: 0.05,
        pitch_gain_radps: 0.1,
        pitch_brake_gain_radps: 0.5,
        backward_force_ratio: 0.05,
        pitch_washout_s: 3.0,
        pitch_correction_limit_rad: 0.14,
        integrator_limit_mps2: 2.0,
        cruise_force_z_band: 0.0,
        cruise_force_z_band_time_constant_s: 0.0,
        pitch_brake_limit_rad: 0.0,
        alpha_limit_rad: 0.0,
        pitch_correction_down_limit_rad: 0.0,
        schedule: TransitionSchedule::new(&[
            point(0.0, 1.5, 0.0, -380.0, 0.0),
            point(20.0, 0.5, 0.1, -40.0, 0.8),
            point(26.0, 0.0, 0.06, 0.0, 1.0),
        ])
        .unwrap(),
    }
}

fn level_input(
    pitot: Real,
    baro: Real,
    f_b: Vector3<Real>,
    force: [Real; 2],
) -> VelocityLevelInput {
    VelocityLevelInput {
        airspeed_cmd_mps: 10.0,
        climb_cmd_mps: 0.0,
        pitot_mps: pitot,
        ground_speed_mps: Real::NAN,
        baro_altitude_m: baro,
        specific_force_b_mps2: f_b,
        attitude_rad: [0.0, 0.0],
        achieved_force_n: force,
        requested_force_n: force,
    }
}

#[test]
fn the_schedule_interpolates_linearly_and_clamps_at_its_ends() {
    let s = params().schedule;
    let m = s.at(10.0);
    let (tilt, force_z) = (f64::from(m.tilt_rad), f64::from(m.force_z_n));
    assert!(
        (tilt - 1.0).abs() < 1e-12 && (force_z + 210.0).abs() < 1e-12,
        "tilt {tilt}, force {force_z}"
    );
    let speed = f64::from(m.speed_revps[3]);
    assert!((speed - 10.0).abs() < 1e-12, "speed {speed}");
    assert_eq!(s.at(-3.0).tilt_rad, 1.5);
    assert_eq!(s.at(40.0).tilt_rad, 0.0);
    assert_eq!(s.at(Real::NAN).tilt_rad, 1.5);
    assert!(TransitionSchedule::new(&[
        point(5.0, 0.0, 0.0, 0.0, 0.0),
        point(5.0, 0.0, 0.0, 0.0, 0.0)
    ])
    .is_err());
}

#[test]
fn the_observers_converge_to_a_known_accelerating_climb() {
    // Truth: V(t) = 6 + 0.5 t, h(t) = 50 + 0.3 t² / 2 (up), level attitude, accelerometer
    // bias 0.05 m/s² on x and −0.04 m/s² on z (specific force = a − g + bias).
    let dt: Real = 0.01;
    let mut vl = VelocityLevel::new(params(), dt).unwrap();
    vl.reset(6.0, 50.0, [0.0, 0.0], [0.0, -382.0]);
    let mut out = None;
    for k in 1..=3000 {
        let t = k as f64 * f64::from(dt);
        let f_b = Vector3::new(0.5 + 0.05, 0.0, -(0.3 + G) - 0.04);
        let o = vl.step(&level_input(
            (6.0 + 0.5 * t) as Real,
            (50.0 + 0.15 * t * t) as Real,
            f_b,
            [0.0, -382.0],
        ));
        out = Some((t, o));
    }
    let (t, o) = out.unwrap();
    let (airspeed, climb, altitude) = (
        f64::from(o.airspeed_mps),
        f64::from(o.climb_mps),
        f64::from(o.altitude_m),
    );
    assert!((airspeed - (6.0 + 0.5 * t)).abs() < 0.01, "V̂ {airspeed}");
    assert!((climb - 0.3 * t).abs() < 0.01, "ḣ {climb}");
    assert!(
        (altitude - (50.0 + 0.15 * t * t)).abs() < 0.01,
        "ĥ {altitude}"
    );
}

#[test]
fn the_inversion_asks_for_the_mass_times_the_missing_acceleration() {
    // Engaged at rest in hover with the propellers holding the weight: a step of the
    // climb reference is absent, so the request stays the hover force; then an airspeed
    // command asks for forward acceleration a_cmd: X rises by m a_cmd once the filters
    // settle, while nothing accelerates (the measured acceleration stays 0).
    let dt = 0.01;
    let p = params();
    let mut vl = VelocityLevel::new(p, dt).unwrap();
    let hover = [0.0, -p.mass_kg * G];
    vl.reset(0.0, 50.0, [0.0, 0.0], hover);
    let f_b = Vector3::new(0.0, 0.0, -G);
    let mut input = level_input(0.0, 50.0, f_b, hover);
    input.airspeed_cmd_mps = 0.0;
    input.ground_speed_mps = 0.0;
    let o = vl.step(&input);
    let request = o.force_request_n.map(f64::from);
    assert!(
        request[0].abs() < 1e-9 && (request[1] - f64::from(hover[1])).abs() < 1e-9,
        "request {request:?}, hover {hover:?}"
    );
    input.airspeed_cmd_mps = 10.0;
    let o = vl.step(&input);
    let mass = f64::from(p.mass_kg);
    let expected = mass * f64::from(o.accel_cmd_mps2[0]);
    assert!(o.accel_cmd_mps2[0] > 0.0);
    let x = f64::from(o.force_request_n[0]);
    assert!((x - expected).abs() < 1e-9 * mass, "{x} vs {expected}");
}

#[test]
fn a_braking_request_beyond_the_backward_force_goes_to_the_nose_up_brake() {
    // Engaged at 20 m/s in level flight with the propellers holding the schedule's
    // force; the pilot asks for 5 m/s: the inversion wants m a_cmd of backward force,
    // more than the propellers can push backwards (r |Z|), so the request stops at
    // −r |Z| and the pitch correction grows nose-up by k_ΘX (unmet)/(m g) per second.
    let dt = 0.01;
    let p = params();
    let mut vl = VelocityLevel::new(p, dt).unwrap();
    let z: Real = -40.0;
    vl.reset(20.0, 50.0, [0.0, 0.1], [0.0, z]);
    let f_b = Vector3::new(0.0, 0.0, z / p.mass_kg);
    let mut input = level_input(20.0, 50.0, f_b, [0.0, z]);
    input.airspeed_cmd_mps = 5.0;
    let floor = -f64::from(p.backward_force_ratio) * f64::from(z).abs();
    let mut last_correction = Real::NAN;
    for k in 0..300 {
        let o = vl.step(&input);
        let x = f64::from(o.force_request_n[0]);
        assert!(
            x >= floor - 1e-12,
            "step {k}: X request {x} below the floor {floor}"
        );
        // The allocator meets the floor, not the raw request; the propellers' z force
        // (so the floor) stays.
        input.requested_force_n = o.force_request_n;
        input.achieved_force_n = [o.force_request_n[0], z];
        last_correction = o.pitch_correction_rad;
        if f64::from(o.accel_cmd_mps2[0]) * f64::from(p.mass_kg) < 2.0 * floor {
            assert!(
                x <= floor + ON_THE_FLOOR,
                "step {k}: X request {x}, floor {floor}"
            );
        }
    }
    // The deceleration asked for is m × 0.5 m/s² ≈ 19.5 N beyond the floor's 2 N: the
    // nose comes up (to the correction's limit within 3 s at k_ΘX = 0.5 rad/s).
    assert!(last_correction > 0.05, "pitch correction {last_correction}");
}

#[test]
fn commands_outside_the_envelope_are_limited_and_reported() {
    let dt = 0.01;
    let p = params();
    let mut vl = VelocityLevel::new(p, dt).unwrap();
    let hover = [0.0, -p.mass_kg * G];
    vl.reset(0.0, 50.0, [0.0, 0.0], hover);
    let mut input = level_input(0.0, 50.0, Vector3::new(0.0, 0.0, -G), hover);
    input.ground_speed_mps = 0.0;
    input.airspeed_cmd_mps = 40.0; // the schedule ends at 26 m/s
    input.climb_cmd_mps = 9.0; // above the 6 m/s limit
    let mut o = vl.step(&input);
    assert!(o.airspeed_cmd_limited && o.climb_cmd_limited);
    for _ in 0..2000 {
        o = vl.step(&input);
    }
    assert!(
        f64::from(o.climb_ref_mps) <= 6.0 + 1e-12,
        "{}",
        o.climb_ref_mps
    );
    // The airspeed reference leads the (still zero) airspeed by at most its lead …
    assert!(
        f64::from(o.airspeed_ref_mps) <= f64::from(p.airspeed_ref_lead_mps) + 1e-9,
        "{}",
        o.airspeed_ref_mps
    );
    // … and, with the aircraft at 30 m/s, the command capped at the schedule's 26 m/s
    // pulls it below the airspeed by the lead (40 m/s would have pushed it above).
    input.pitot_mps = 30.0;
    input.ground_speed_mps = 30.0;
    for _ in 0..2000 {
        o = vl.step(&input);
    }
    assert!(
        (f64::from(o.airspeed_ref_mps) - (30.0 - f64::from(p.airspeed_ref_lead_mps))).abs() < 0.01,
        "{}",
        o.airspeed_ref_mps
    );
    input.airspeed_cmd_mps = 20.0;
    input.climb_cmd_mps = -1.0;
    let o = vl.step(&input);
    assert!(!o.airspeed_cmd_limited && !o.climb_cmd_limited);
}

/// `params()` with the limits and the body-z band of wing-borne flight on.
fn limited_params() -> VelocityLevelParams {
    VelocityLevelParams {
        pitch_correction_down_limit_rad: 0.2,
        pitch_brake_limit_rad: 0.25,
        cruise_force_z_band: 0.3,
        cruise_force_z_band_time_constant_s: 2.0,
        alpha_limit_rad: 0.17,
        ..params()
    }
}

#[test]
fn an_updraft_beyond_the_band_is_not_asked_of_the_propellers_at_once() {
    // Cruise at 26 m/s, wings and nose level (airframe share 1, schedule Z 0) with the
    // propellers at the schedule's force; an updraft lifts the aircraft at 6 m/s²: the
    // inversion asks for m × 6 ≈ 234 N of downward force (0.61 of the weight) and the
    // altitude law for more. Without the band the request goes to the allocator; with it
    // the request stays within 0.3 m g (the band's half-width at share 1) of its centre,
    // the request low-passed at 2 s.
    let dt = 0.01;
    let pf = params();
    let pb = VelocityLevelParams {
        cruise_force_z_band: 0.3,
        cruise_force_z_band_time_constant_s: 2.0,
        ..pf
    };
    let mut banded = VelocityLevel::new(pb, dt).unwrap();
    let mut free = VelocityLevel::new(pf, dt).unwrap();
    for vl in [&mut banded, &mut free] {
        vl.reset(26.0, 50.0, [0.0, 0.0], [0.0, 0.0]);
    }
    let mut input = level_input(26.0, 50.0, Vector3::new(0.0, 0.0, -(G + 6.0)), [0.0, 0.0]);
    input.airspeed_cmd_mps = 26.0;
    let band = 0.3 * f64::from(pb.mass_kg) * f64::from(G);
    let k = 1.0 - (-f64::from(dt) / 2.0f64).exp();
    let mut centre = 0.0;
    let mut widest = 0.0f64;
    for step in 0..100 {
        let (b, f) = (banded.step(&input), free.step(&input));
        let raw = f64::from(f.force_request_n[1]);
        centre += k * (raw - centre);
        let expected = centre + (raw - centre).clamp(-band, band);
        let banded_z = f64::from(b.force_request_n[1]);
        assert!(
            (banded_z - expected).abs() < BANDED_REQUEST,
            "step {step}: {banded_z} vs {expected}"
        );
        // The wing is asked for the rest: the pitch correction sees the whole request.
        assert_eq!(b.pitch_correction_rad, f.pitch_correction_rad);
        widest = widest.max(raw - banded_z);
    }
    assert!(widest > 50.0, "the band never bound ({widest} N)");
    let f = free.step(&input).force_request_n[1];
    // Without the band the propellers are asked for the gust's m × 6 and more (the
    // altitude law adds its own as the estimate rises).
    assert!(f > pf.mass_kg * 6.0, "free request {f}");
}

#[test]
fn the_pitch_correction_keeps_its_nose_up_nose_down_and_brake_limits() {
    // Level cruise at 26 m/s (share 1): a request beyond the schedule's Z drives the
    // correction at k_Θ (Z_req − Z_s)/(m g); it stops at 0.14 rad nose-up and at 0.2 rad
    // nose-down. While the airspeed reference decelerates the nose-up limit is the brake's
    // 0.25 rad; once the deceleration ends the correction returns to 0.14 rad with the
    // washout's time constant, never rising meanwhile.
    let dt = 0.01;
    let p = limited_params();
    let run = |a_up: Real, cmd: Real, steps: usize, vl: &mut VelocityLevel| {
        let mut input = level_input(26.0, 50.0, Vector3::new(0.0, 0.0, -(G + a_up)), [0.0, 0.0]);
        input.airspeed_cmd_mps = cmd;
        (0..steps)
            .map(|_| f64::from(vl.step(&input).pitch_correction_rad))
            .collect::<Vec<f64>>()
    };
    let mut vl = VelocityLevel::new(p, dt).unwrap();
    vl.reset(26.0, 50.0, [0.0, 0.06], [0.0, 0.0]);
    // A downdraft (the aircraft sinks at 2 m/s²): the request asks for lift, nose up.
    let up = run(-2.0, 26.0, 3000, &mut vl);
    assert!(
        (up.last().unwrap() - 0.14).abs() < AT_A_LIMIT,
        "{}",
        up.last().unwrap()
    );
    assert!(up.iter().all(|&c| c <= 0.14 + AT_A_LIMIT));
    // An updraft: nose down, to 0.2 rad.
    let down = run(2.0, 26.0, 3000, &mut vl);
    assert!(
        (down.last().unwrap() + 0.2).abs() < AT_A_LIMIT,
        "{}",
        down.last().unwrap()
    );
    // Braking (5 m/s commanded) with the downdraft's lift request: up to the brake's
    // 0.25 rad.
    let brake = run(-2.0, 5.0, 3000, &mut vl);
    let top = brake.iter().cloned().fold(f64::MIN, f64::max);
    assert!(top > 0.14 + 0.05 && top <= 0.25 + AT_A_LIMIT, "{top}");
    // The command back at the estimate: the deceleration ends, the correction returns.
    let back = run(-2.0, 26.0, 3000, &mut vl);
    assert!(
        back.windows(2).all(|w| w[1] <= w[0] + 1e-12),
        "rose while returning (by up to {})",
        back.windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::MIN, f64::max)
    );
    assert!(
        (back.last().unwrap() - 0.14).abs() < 0.01,
        "{}",
        back.last().unwrap()
    );
}

#[test]
fn past_the_angle_of_attack_limit_the_pitch_correction_comes_down() {
    // Level at 26 m/s, nose 12° up in a 30° bank (α̂ = 0.209/cos 30° = 13.9°), a
    // downdraft's lift request driving the correction nose-up: with a 10° limit the
    // correction falls at (α̂ − 10°)/0.5 s instead of rising to its 0.14 rad limit.
    let dt = 0.01;
    let limited = VelocityLevelParams {
        alpha_limit_rad: Real::to_radians(10.0),
        ..params()
    };
    let attitude = [Real::to_radians(30.0), Real::to_radians(12.0)];
    let mut input = level_input(26.0, 50.0, Vector3::new(0.0, 0.0, -(G - 2.0)), [0.0, 0.0]);
    input.airspeed_cmd_mps = 26.0;
    input.attitude_rad = attitude;
    let (mut with, mut without) = (
        VelocityLevel::new(limited, dt).unwrap(),
        VelocityLevel::new(params(), dt).unwrap(),
    );
    with.reset(26.0, 50.0, attitude, [0.0, 0.0]);
    without.reset(26.0, 50.0, attitude, [0.0, 0.0]);
    let (mut c_with, mut c_without) = (0.0, 0.0);
    for _ in 0..100 {
        c_with = with.step(&input).pitch_correction_rad;
        c_without = without.step(&input).pitch_correction_rad;
    }
    assert!(c_without > 0.0, "without the limit: {c_without}");
    assert!(c_with < -0.05, "with the limit: {c_with}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn any_inputs_give_finite_outputs(
        steps in prop::collection::vec(prop::array::uniform12(prop_oneof![
            Just(Real::NAN), Just(Real::INFINITY), Just(-HUGE), Just(HUGE), real(-1e3, 1e3),
        ]), 1..40),
    ) {
        let mut vl = VelocityLevel::new(params(), 0.01).unwrap();
        let mut vl_limited = VelocityLevel::new(limited_params(), 0.01).unwrap();
        for x in steps {
            let input = VelocityLevelInput {
                airspeed_cmd_mps: x[0],
                climb_cmd_mps: x[1],
                pitot_mps: x[2],
                ground_speed_mps: x[3],
                baro_altitude_m: x[4],
                specific_force_b_mps2: Vector3::new(x[5], x[6], x[7]),
                attitude_rad: [x[8], x[9]],
                achieved_force_n: [x[10], x[11]],
                requested_force_n: [x[11], x[10]],
            };
            for o in [vl.step(&input), vl_limited.step(&input)] {
                let all = [o.force_request_n[0], o.force_request_n[1], o.pitch_cmd_rad,
                    o.preferred_tilt_rad, o.airspeed_mps, o.altitude_m, o.climb_mps];
                prop_assert!(all.iter().all(|v| v.is_finite()), "{:?}", o);
            }
        }
    }
}
