//! Linearization checks: the rigid-body Jacobian entries known in closed form at a hover
//! trim, a spring-mass-damper (the quad standing on sprung wheels), the Richardson error
//! estimate, and the unstable hover modes of a vehicle without augmentation.
mod common;
use common::*;
use fdm_core::landing_gear::{LandingGear, Wheel};
use fdm_core::linearize::{linearize, OperatingPoint, LIN_STATE_LEN};
use fdm_core::quaternion::EulerAngles;
use fdm_core::tiltrotor::{AircraftState, Commands, Faults, MAX_ROTORS};
use fdm_core::trim::{Condition, Problem, Status, Unknown};
use fdm_core::Vector3;
use nalgebra::{Complex, Matrix4};

const U: usize = 0;
const V: usize = 1;
const W: usize = 2;
const Q: usize = 4;
const PHI: usize = 6;
const THETA: usize = 7;
const NORTH: usize = 9;
const DOWN: usize = 11;
const N0: usize = 12;

fn hover_trim() -> (fdm_core::tiltrotor::TiltRotor, OperatingPoint) {
    let ac = quad(true);
    let (base, _) = hover_state_and_commands();
    let mut p = Problem::new(Condition::default(), base, EulerAngles::default());
    p.add_with_limits(&ac, Unknown::Pitch, 0.0);
    p.add_with_limits(&ac, Unknown::Roll, 0.0);
    for i in 0..4 {
        p.add_with_limits(&ac, Unknown::RotorSpeed(1 << i), 45.0);
    }
    let r = p.solve(&ac, &env());
    assert_eq!(r.status, Status::Converged);
    let op = OperatingPoint {
        state: r.state,
        commands: r.commands,
        faults: Faults::default(),
        wind_ned_mps: Vector3::zeros(),
    };
    (ac, op)
}

#[test]
fn hover_jacobian_matches_the_rigid_body_closed_forms() {
    let (ac, op) = hover_trim();
    let lin = linearize(&ac, &env(), &op);
    let a = &lin.a;
    let close = |x: f64, y: f64, tol: f64| (x - y).abs() <= tol * y.abs().max(1.0);
    assert!(
        lin.x_dot.amax() < 1e-8,
        "a trim point has no rates: {}",
        lin.x_dot.amax()
    );
    assert!(close(a[(U, THETA)], -G, 1e-8), "du/dθ = {}", a[(U, THETA)]);
    assert!(close(a[(V, PHI)], G, 1e-8), "dv/dφ = {}", a[(V, PHI)]);
    assert!(close(a[(NORTH, U)], 1.0, 1e-10) && close(a[(DOWN, W)], 1.0, 1e-10));
    assert!(close(a[(PHI, 3)], 1.0, 1e-10) && close(a[(THETA, Q)], 1.0, 1e-10));
    // Heave from one rotor's speed: dẇ/dn = -2 c_T0 n / m.
    let n = op.state.rotor_speed_revps[0];
    let m = AIRFRAME_KG + 4.0 * ROTOR_KG;
    assert!(
        close(a[(W, N0)], -2.0 * C_T0 * n / m, 1e-7),
        "{}",
        a[(W, N0)]
    );
    // Motor lag: dṅ/dn = -1/τ and dṅ/dn_cmd = 1/τ.
    assert!(close(a[(N0, N0)], -1.0 / 0.05, 1e-8) && close(lin.b[(0, 0)], 0.0, 1e-12));
    assert!(close(lin.b[(N0, 0)], 1.0 / 0.05, 1e-8));
    // Entries of rotors the vehicle does not have stay zero.
    assert!(a.column(N0 + 5).iter().all(|v| *v == 0.0));
    assert!(
        lin.a_error < 1e-5 && lin.b_error < 1e-5,
        "{} {}",
        lin.a_error,
        lin.b_error
    );
}

#[test]
fn standing_on_sprung_wheels_is_a_spring_mass_damper() {
    let mut ac = quad(false);
    let (k, c) = (2_000.0, 150.0);
    let mut gear = LandingGear::new();
    for (x, y) in [(0.4, 0.4), (0.4, -0.4), (-0.4, 0.4), (-0.4, -0.4)] {
        gear.add_wheel(Wheel::new(Vector3::new(x, y, 0.3), k, c))
            .unwrap();
    }
    ac.gear = gear;
    let m = AIRFRAME_KG + 4.0 * ROTOR_KG;
    let mut s = AircraftState::default();
    for i in 0..4 {
        s.tilt_rad[i] = std::f64::consts::FRAC_PI_2;
    }
    // Wheels at 0.3 m below the reference point; ground at altitude 0 of the flat Earth:
    // static penetration m g / (4 k) puts the reference point at this height.
    let penetration = m * G / (4.0 * k);
    s.body.pos_e_m = Vector3::new(0.0, 0.0, -(0.3 - penetration));
    let mut env = env();
    env.ground_altitude_m = 0.0;
    let mut cmd = Commands::default();
    cmd.tilt_rad[..4].copy_from_slice(&[std::f64::consts::FRAC_PI_2; 4]);
    let op = OperatingPoint {
        state: s,
        commands: cmd,
        faults: Faults::default(),
        wind_ned_mps: Vector3::zeros(),
    };
    let lin = linearize(&ac, &env, &op);
    assert!(
        lin.x_dot[W].abs() < 1e-9,
        "static equilibrium: ẇ = {}",
        lin.x_dot[W]
    );
    let kz = lin.a[(W, DOWN)];
    let cz = lin.a[(W, W)];
    assert!(
        (kz + 4.0 * k / m).abs() < 1e-6 * 4.0 * k / m,
        "dẇ/dz = {kz}, expected {}",
        -4.0 * k / m
    );
    assert!(
        (cz + 4.0 * c / m).abs() < 1e-6 * 4.0 * c / m,
        "dẇ/dw = {cz}, expected {}",
        -4.0 * c / m
    );
}

#[test]
fn hover_without_augmentation_has_an_unstable_oscillation() {
    let (ac, op) = hover_trim();
    let lin = linearize(&ac, &env(), &op);
    // Longitudinal rigid-body subset (u, w, q, θ).
    let idx = [U, W, Q, THETA];
    let a4 = Matrix4::from_fn(|r, c| lin.a[(idx[r], idx[c])]);
    let eig = a4.complex_eigenvalues();
    eprintln!("hover longitudinal eigenvalues: {eig:?}");
    let unstable: Vec<_> = eig.iter().filter(|l| l.re > 1e-6).collect();
    let pair = unstable
        .iter()
        .find(|l| l.im > 1e-3)
        .unwrap_or_else(|| panic!("expected an unstable oscillatory hover mode, {eig:?}"));
    // Its cause, the classical hover cubic (speed stability and pitch damping, the heave
    // decoupled at hover): s³ − (X_u + M_q) s² + X_u M_q s − g_θ M_u = 0 with
    // g_θ = ∂u̇/∂θ = −g; a forward speed pitches the nose up (M_u > 0) and pitch is
    // damped (M_q < 0). Its complex root, by Newton from the eigenvalue, stays within 1 %
    // of it (the neglected couplings X_q, X_w, M_w, Z_u vanish or nearly so here).
    let (x_u, x_th) = (lin.a[(U, U)], lin.a[(U, THETA)]);
    let (m_u, m_q) = (lin.a[(Q, U)], lin.a[(Q, Q)]);
    assert!(m_u > 0.0 && m_q < 0.0, "M_u = {m_u}, M_q = {m_q}");
    assert!((x_th + G).abs() < 1e-6 * G, "∂u̇/∂θ = {x_th}");
    let c = [-(x_u + m_q), x_u * m_q, -x_th * m_u];
    let cubic = |z: Complex<f64>| ((z + c[0]) * z + c[1]) * z + c[2];
    let slope = |z: Complex<f64>| (z * 3.0 + c[0] * 2.0) * z + c[1];
    let mut z = **pair;
    for _ in 0..50 {
        z -= cubic(z) / slope(z);
    }
    let abs = |z: Complex<f64>| z.norm_sqr().sqrt();
    eprintln!("hover cubic root {z} (X_u {x_u:.4}, M_u {m_u:.4}, M_q {m_q:.4})");
    assert!(abs(cubic(z)) < 1e-12, "no root near {pair}");
    assert!(
        abs(z - **pair) < 0.01 * abs(**pair) && z.re > 0.0,
        "hover cubic root {z} against the eigenvalue {pair}"
    );
    let _ = (LIN_STATE_LEN, MAX_ROTORS);
}
