//! Frame and sign checks against closed forms (each can fail if a convention flips).
use fdm_core::earth::{EarthModel, FlatEarth, Geodetic, Wgs84};
use fdm_core::integrator::rk4_step;
use fdm_core::quaternion::{EulerAngles, Quaternion};
use fdm_core::rigid_body::{derivative, Loads, MassProperties, RigidBodyState, STATE_LEN};
use fdm_core::{Matrix3, Vector3};
use nalgebra::SVector;

#[test]
fn body_pitched_up_10_degrees_feels_gravity_along_minus_x_and_plus_z() {
    let env = EarthModel::Flat(FlatEarth::default());
    let q = Quaternion::from_euler(&EulerAngles {
        pitch_rad: 10f64.to_radians(),
        ..Default::default()
    });
    let g_b = q.inverse_rotate(&env.gravitation_e(&Vector3::zeros()));
    let g = 9.80665;
    let th = 10f64.to_radians();
    assert!(
        (g_b - Vector3::new(-g * th.sin(), 0.0, g * th.cos())).norm() < 1e-14,
        "{g_b}"
    );
}

#[test]
fn quaternion_through_a_constant_rate_matches_the_closed_form_rotation() {
    // q̇ = ½ q ⊗ ω with constant ω has the solution q(t) = q0 ⊗ exp(½ ω t):
    // a rotation by |ω| t about ω̂ composed on the body side.
    let omega = Vector3::new(0.3, -0.8, 1.1);
    let q0 = Quaternion::from_euler(&EulerAngles {
        roll_rad: 0.2,
        pitch_rad: -0.4,
        yaw_rad: 1.3,
    });
    let mut x = SVector::<f64, 4>::from(q0.to_array());
    let mut f = |_t: f64, x: &SVector<f64, 4>| {
        let d = Quaternion::new(x[0], x[1], x[2], x[3]).derivative(&omega);
        SVector::<f64, 4>::from(d.to_array())
    };
    let (h, n) = (1e-3, 10_000);
    for i in 0..n {
        x = rk4_step(&mut f, i as f64 * h, &x, h);
    }
    let t = h * n as f64;
    let axis = omega.normalize();
    let exact = q0.mul(&Quaternion::from_axis_angle(&axis, omega.norm() * t));
    let err = (x - SVector::<f64, 4>::from(exact.to_array())).norm();
    assert!(err < 1e-11, "quaternion error after {t} s: {err}");
}

#[test]
fn geodetic_ecef_geodetic_round_trips_to_a_millimetre() {
    let w = Wgs84::default();
    for lat in [-90.0, -89.999, -45.0, 0.0, 0.001, 37.5, 89.9999, 90.0] {
        for lon in [-180.0, -90.0, 0.0, 11.0, 179.9] {
            for h in [-1_000.0, 0.0, 9_144.0, 100_000.0] {
                let g = Geodetic {
                    latitude_rad: f64::to_radians(lat),
                    longitude_rad: f64::to_radians(lon),
                    altitude_m: h,
                };
                let r = w.geodetic_to_ecef(&g);
                let back = w.ecef_to_geodetic(&r);
                assert!((w.geodetic_to_ecef(&back) - r).norm() < 1e-3);
                assert!(
                    (back.altitude_m - h).abs() < 1e-3,
                    "{lat} {lon} {h}: {}",
                    back.altitude_m
                );
            }
        }
    }
}

#[test]
fn torque_free_rigid_body_conserves_angular_momentum_and_energy() {
    // Euler's equations with products of inertia and ω × Iω: with no loads, H = Iω is
    // constant in inertial axes and ½ ωᵀIω is constant.
    let i = Matrix3::new(2.0, -0.1, -0.3, -0.1, 3.0, 0.05, -0.3, 0.05, 4.0);
    let mass = MassProperties {
        mass_kg: 1.0,
        cg_b_m: Vector3::zeros(),
        inertia_cg_b_kgm2: i,
    };
    let s0 = RigidBodyState {
        omega_b_radps: Vector3::new(0.5, 2.0, -0.7),
        ..Default::default()
    };
    let mut f = |_t: f64, x: &SVector<f64, STATE_LEN>| {
        derivative(
            &RigidBodyState::from_vector(x),
            &mass,
            &Loads::default(),
            &Vector3::zeros(),
            &Vector3::zeros(),
        )
        .to_vector()
    };
    let h_of = |x: &SVector<f64, STATE_LEN>| {
        let s = RigidBodyState::from_vector(x);
        s.q_eb.rotate(&(i * s.omega_b_radps))
    };
    let e_of = |x: &SVector<f64, STATE_LEN>| {
        let w = RigidBodyState::from_vector(x).omega_b_radps;
        0.5 * w.dot(&(i * w))
    };
    let mut x = s0.to_vector();
    let (h0, e0) = (h_of(&x), e_of(&x));
    for k in 0..20_000 {
        x = rk4_step(&mut f, k as f64 * 1e-3, &x, 1e-3);
    }
    assert!((h_of(&x) - h0).norm() / h0.norm() < 1e-9);
    assert!((e_of(&x) - e0).abs() / e0 < 1e-9);
}
