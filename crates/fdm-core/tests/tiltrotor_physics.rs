//! Physics checks of the assembled tilt-rotor on a small, symmetric quad tilt-rotor built
//! here: free fall, hover balance, the sign of every actuator's moment, mirror symmetry
//! and a no-NaN sweep over extreme flight conditions. Each compares with a closed form or
//! a sign fixed by the frame convention (body x forward, y right, z down).
//!
//! The quad and its hover balance speed are defined in `common/mod.rs`.
mod common;
use common::*;
use fdm_core::integrator::rk4_step;
use fdm_core::quaternion::{EulerAngles, Quaternion};
use fdm_core::rigid_body::Loads;
use fdm_core::tiltrotor::{
    AircraftState, Commands, Faults, StateVector, TiltRotor, SURFACE_OFFSET,
};
use fdm_core::Vector3;
use std::f64::consts::FRAC_PI_2;

fn fly(ac: &TiltRotor, x0: StateVector, cmd: &Commands, seconds: f64, h: f64) -> StateVector {
    let env = env();
    let faults = Faults::default();
    let mut f = |_t: f64, x: &StateVector| ac.rate(&env, x, cmd, &faults, &Vector3::zeros());
    let mut x = x0;
    for k in 0..(seconds / h).round() as usize {
        x = rk4_step(&mut f, k as f64 * h, &x, h);
        let q = Quaternion::new(x[3], x[4], x[5], x[6]).normalized();
        x.fixed_rows_mut::<4>(3).copy_from_slice(&q.to_array());
    }
    x
}

#[test]
fn free_fall_follows_half_g_t_squared() {
    let ac = quad(false);
    let x = fly(
        &ac,
        AircraftState::default().to_vector(),
        &Commands::default(),
        2.0,
        1e-3,
    );
    let s = AircraftState::from_vector(&x);
    assert!(
        (s.body.pos_e_m.z - 0.5 * G * 4.0).abs() < 1e-9,
        "{}",
        s.body.pos_e_m
    );
    assert!((s.body.v_b_mps.z - G * 2.0).abs() < 1e-9);
    assert!(s.body.pos_e_m.x.abs() < 1e-12 && s.body.omega_b_radps.norm() < 1e-12);
}

#[test]
fn hover_at_the_balance_speed_holds_position_within_a_millimetre_for_10_s() {
    let ac = quad(true);
    let (s, c) = hover_state_and_commands();
    let x = fly(&ac, s.to_vector(), &c, 10.0, 1e-3);
    let end = AircraftState::from_vector(&x);
    let drift = end.body.pos_e_m.norm();
    assert!(drift < 1e-3, "hover drift {drift} m");
    // And a 1 % lower speed must sink measurably (the test can fail).
    let mut c_low = c;
    let mut s_low = s;
    for i in 0..4 {
        c_low.rotor_speed_revps[i] *= 0.99;
        s_low.rotor_speed_revps[i] *= 0.99;
    }
    let x = fly(&ac, s_low.to_vector(), &c_low, 2.0, 1e-3);
    assert!(AircraftState::from_vector(&x).body.pos_e_m.z > 0.05);
}

/// External moment (aero + rotors + gear) at a state, body axes.
fn moment(ac: &TiltRotor, s: &AircraftState, c: &Commands) -> Loads {
    ac.derivative(
        &env(),
        &s.to_vector(),
        c,
        &Faults::default(),
        &Vector3::zeros(),
    )
    .1
    .external
}

#[test]
fn each_actuator_gives_the_moment_its_sign_convention_says() {
    let ac = quad(true);
    let (s0, c0) = hover_state_and_commands();
    let base = moment(&ac, &s0, &c0).moment_b_nm;
    assert!(base.norm() < 1e-9, "balanced hover has no moment: {base}");
    let with = |f: &dyn Fn(&mut AircraftState)| {
        let mut s = s0;
        f(&mut s);
        moment(&ac, &s, &c0).moment_b_nm
    };
    // Right rotors faster: right side up, roll left (negative L).
    let m = with(&|s| {
        s.rotor_speed_revps[0] *= 1.02;
        s.rotor_speed_revps[2] *= 1.02;
    });
    assert!(m.x < -0.1 && m.y.abs() < 1e-9 && m.z.abs() < 1e-9, "{m}");
    // Front rotors faster: nose up (positive M).
    let m = with(&|s| {
        s.rotor_speed_revps[0] *= 1.02;
        s.rotor_speed_revps[1] *= 1.02;
    });
    assert!(m.y > 0.1 && m.x.abs() < 1e-9, "{m}");
    // Counter-clockwise rotors (1, 2) faster: their reaction torque yaws the nose left.
    let m = with(&|s| {
        s.rotor_speed_revps[1] *= 1.02;
        s.rotor_speed_revps[2] *= 1.02;
    });
    assert!(m.z < -1e-3 && m.x.abs() < 1e-9 && m.y.abs() < 1e-9, "{m}");
    // Right rotors tilted 10° forward: the right side pushes forward, nose yaws left.
    let m = with(&|s| {
        s.tilt_rad[0] = 80f64.to_radians();
        s.tilt_rad[2] = 80f64.to_radians();
    });
    assert!(m.z < -0.1, "{m}");

    // Surfaces in wing-borne flight at 20 m/s with the rotors stopped.
    let mut cruise = AircraftState::default();
    cruise.body.v_b_mps = Vector3::new(20.0, 0.0, 0.0);
    let c = Commands::default();
    let base = moment(&ac, &cruise, &c).moment_b_nm;
    let surface = |j: usize, deflection: f64| {
        let mut s = cruise;
        s.surface_rad[j] = deflection;
        moment(&ac, &s, &c).moment_b_nm - base
    };
    let roll = surface(0, 0.1) + surface(1, -0.1); // left TE down, right TE up
    assert!(roll.x > 1.0, "ailerons roll right: {roll}");
    let pitch = surface(2, 0.1);
    assert!(
        pitch.y < -1.0 && pitch.x.abs() < 1e-9,
        "elevator TE down pitches nose down: {pitch}"
    );
    let yaw = surface(3, 0.1);
    assert!(
        yaw.z < -0.1 && yaw.y.abs() < 1e-9,
        "rudder TE left yaws nose left: {yaw}"
    );
}

#[test]
fn mirror_image_inputs_give_mirror_image_loads() {
    let ac = quad(true);
    let mut s = AircraftState::default();
    s.body.q_eb = Quaternion::from_euler(&EulerAngles {
        roll_rad: 0.2,
        pitch_rad: 0.1,
        yaw_rad: 0.7,
    });
    s.body.v_b_mps = Vector3::new(12.0, 3.0, 1.5);
    s.body.omega_b_radps = Vector3::new(0.3, -0.2, 0.4);
    let speeds = [40.0, 55.0, 47.0, 61.0];
    let tilts = [1.2, 0.9, 1.4, 1.0];
    let mut c = Commands::default();
    for i in 0..4 {
        s.rotor_speed_revps[i] = speeds[i];
        s.tilt_rad[i] = tilts[i];
        c.rotor_speed_revps[i] = speeds[i] + 5.0;
        c.tilt_rad[i] = tilts[i] - 0.1;
    }
    s.surface_rad[..4].copy_from_slice(&[0.05, -0.02, 0.1, 0.03]);

    let mut m = s;
    let e = s.body.q_eb.to_euler();
    m.body.q_eb = Quaternion::from_euler(&EulerAngles {
        roll_rad: -e.roll_rad,
        pitch_rad: e.pitch_rad,
        yaw_rad: -e.yaw_rad,
    });
    let (v, w) = (s.body.v_b_mps, s.body.omega_b_radps);
    m.body.v_b_mps = Vector3::new(v.x, -v.y, v.z);
    m.body.omega_b_radps = Vector3::new(-w.x, w.y, -w.z);
    let mut mc = c;
    for (i, &j) in ROTOR_MIRROR.iter().enumerate() {
        m.rotor_speed_revps[j] = s.rotor_speed_revps[i];
        m.tilt_rad[j] = s.tilt_rad[i];
        mc.rotor_speed_revps[j] = c.rotor_speed_revps[i];
        mc.tilt_rad[j] = c.tilt_rad[i];
    }
    m.surface_rad[0] = s.surface_rad[1];
    m.surface_rad[1] = s.surface_rad[0];
    m.surface_rad[3] = -s.surface_rad[3];

    let env = env();
    let f = Faults::default();
    let (_, a) = ac.derivative(&env, &s.to_vector(), &c, &f, &Vector3::zeros());
    let (_, b) = ac.derivative(&env, &m.to_vector(), &mc, &f, &Vector3::zeros());
    let flip = Vector3::new(1.0, -1.0, 1.0);
    let flip_m = Vector3::new(-1.0, 1.0, -1.0);
    for (la, lb, what) in [
        (a.external, b.external, "external"),
        (a.internal, b.internal, "internal"),
    ] {
        let scale = la.force_b_n.norm() + la.moment_b_nm.norm() + 1.0;
        let df = (la.force_b_n.component_mul(&flip) - lb.force_b_n).norm();
        let dm = (la.moment_b_nm.component_mul(&flip_m) - lb.moment_b_nm).norm();
        assert!(
            df < 1e-12 * scale && dm < 1e-12 * scale,
            "{what}: {df} {dm}"
        );
    }
    assert!(
        a.external.force_b_n.y.abs() > 1e-3,
        "the case must be asymmetric to test anything"
    );
}

#[test]
fn no_nan_for_any_finite_flight_condition() {
    let ac = quad(true);
    let env = env();
    let f = Faults::default();
    let mut count = 0;
    for &speed in &[0.0, 1e-9, 0.5, 8.0, 30.0, 150.0, 1e4] {
        for alpha_deg in (-180..=180).step_by(30) {
            for beta_deg in [-90.0, -30.0, 0.0, 45.0, 90.0] {
                for &n in &[0.0, 1e-6, 60.0, 1e4] {
                    for &tilt in &[-0.2, 0.0, 0.8, FRAC_PI_2, 2.0] {
                        let a = (alpha_deg as f64).to_radians();
                        let b = f64::to_radians(beta_deg);
                        let mut s = AircraftState::default();
                        s.body.v_b_mps =
                            Vector3::new(a.cos() * b.cos(), b.sin(), a.sin() * b.cos()) * speed;
                        s.body.omega_b_radps = Vector3::new(1.0, -2.0, 0.5);
                        let mut c = Commands::default();
                        for i in 0..4 {
                            s.rotor_speed_revps[i] = n;
                            s.tilt_rad[i] = tilt;
                            c.rotor_speed_revps[i] = 200.0;
                            c.tilt_rad[i] = 0.0;
                        }
                        for j in 0..4 {
                            s.surface_rad[j] = 0.3;
                        }
                        let (dx, out) =
                            ac.derivative(&env, &s.to_vector(), &c, &f, &Vector3::zeros());
                        assert!(
                            dx.iter().all(|v| v.is_finite())
                                && out.external.force_b_n.iter().all(|v| v.is_finite())
                                && out.load_factor_b.iter().all(|v| v.is_finite()),
                            "V {speed} α {alpha_deg} β {beta_deg} n {n} tilt {tilt}"
                        );
                        assert!(dx.iter().skip(SURFACE_OFFSET + 4).all(|v| *v == 0.0));
                        count += 1;
                    }
                }
            }
        }
    }
    assert_eq!(count, 7 * 13 * 5 * 4 * 5);
}

#[test]
fn total_mass_and_cg_follow_the_tilt() {
    let ac = quad(false);
    let mut s = AircraftState::default();
    let cg_at = |s: &AircraftState| {
        ac.derivative(
            &env(),
            &s.to_vector(),
            &Commands::default(),
            &Faults::default(),
            &Vector3::zeros(),
        )
        .1
        .mass
    };
    let cruise = cg_at(&s);
    for i in 0..4 {
        s.tilt_rad[i] = FRAC_PI_2;
    }
    let hover = cg_at(&s);
    let m = AIRFRAME_KG + 4.0 * ROTOR_KG;
    assert!((cruise.mass_kg - m).abs() < 1e-12 && (hover.mass_kg - m).abs() < 1e-12);
    // Pylons of 0.08 m swing from +x (cruise) to -z (hover).
    let k = 4.0 * ROTOR_KG / m;
    assert!((cruise.cg_b_m - Vector3::new(0.08 * k, 0.0, -0.05 * k)).norm() < 1e-12);
    assert!((hover.cg_b_m - Vector3::new(0.0, 0.0, -0.13 * k)).norm() < 1e-12);
}
