//! Property test of the assembled tilt-rotor model: for any finite state, command, fault
//! and wind inside the flight envelope of a tilt-rotor — altitudes −500 m … 20 km above
//! the datum, any attitude, speeds up to 300 m/s in any direction, body rates up to
//! 20 rad/s, rotor speeds up to twice the motors' maximum, tilts and surfaces beyond
//! their limits, winds up to 50 m/s, any motor, tilt or surface fault — the state
//! derivative and the loads are finite, and the quaternion derivative keeps the norm
//! (`qᵀ q̇ = 0` for a unit `q`: the kinematics `q̇ = ½ q ⊗ ω`, independently of the loads).
//!
//! The quad tilt-rotor is the one of `common/mod.rs` (with aerodynamics and surfaces);
//! the grid sweep in `tiltrotor_physics.rs` covers the corners, this covers the inside.
mod common;
use common::*;
use fdm_core::actuator::ActuatorMode;
use fdm_core::earth::Geodetic;
use fdm_core::motor::MotorHealth;
use fdm_core::quaternion::Quaternion;
use fdm_core::tiltrotor::{AircraftState, Commands, Faults};
use fdm_core::Vector3;
use proptest::prelude::*;

fn vec3(r: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-r..r).prop_map(Vector3::from)
}

fn motor_health() -> impl Strategy<Value = MotorHealth> {
    prop_oneof![
        2 => Just(MotorHealth::Healthy),
        1 => (0.0..1.0f64).prop_map(|f| MotorHealth::Degraded { max_speed_factor: f }),
        1 => Just(MotorHealth::Failed),
    ]
}

fn actuator_mode() -> impl Strategy<Value = ActuatorMode> {
    prop_oneof![
        2 => Just(ActuatorMode::Nominal),
        1 => Just(ActuatorMode::Stuck),
        1 => (-2.0..2.0f64).prop_map(|r| ActuatorMode::Floating { rest_position: r }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn finite_in_range_inputs_give_finite_derivatives(
        altitude_m in -500.0..20_000.0f64,
        q in prop::array::uniform4(-1.0..1.0f64).prop_filter("non-zero", |q| q.iter().map(|x| x * x).sum::<f64>() > 1e-3),
        v_b in vec3(300.0),
        omega_b in vec3(20.0),
        speeds in prop::array::uniform4(0.0..300.0f64),
        tilts in prop::array::uniform4(-0.5..2.2f64),
        surfaces in prop::array::uniform4(-1.0..1.0f64),
        speed_cmd in prop::array::uniform4(-50.0..400.0f64),
        tilt_cmd in prop::array::uniform4(-1.0..3.0f64),
        surface_cmd in prop::array::uniform4(-1.0..1.0f64),
        motors in prop::array::uniform4(motor_health()),
        tilt_modes in prop::array::uniform4(actuator_mode()),
        surface_modes in prop::array::uniform4(actuator_mode()),
        wind in vec3(50.0),
    ) {
        let ac = quad(true);
        let env = env();
        let mut s = AircraftState::default();
        s.body.pos_e_m = env.earth.position_e(&Geodetic { latitude_rad: 0.0, longitude_rad: 0.0, altitude_m });
        s.body.q_eb = Quaternion::new(q[0], q[1], q[2], q[3]).normalized();
        s.body.v_b_mps = v_b;
        s.body.omega_b_radps = omega_b;
        let mut c = Commands::default();
        let mut f = Faults::default();
        s.rotor_speed_revps[..4].copy_from_slice(&speeds);
        s.tilt_rad[..4].copy_from_slice(&tilts);
        s.surface_rad[..4].copy_from_slice(&surfaces);
        c.rotor_speed_revps[..4].copy_from_slice(&speed_cmd);
        c.tilt_rad[..4].copy_from_slice(&tilt_cmd);
        c.surface_rad[..4].copy_from_slice(&surface_cmd);
        f.motor[..4].copy_from_slice(&motors);
        f.tilt[..4].copy_from_slice(&tilt_modes);
        f.surface[..4].copy_from_slice(&surface_modes);
        let x = s.to_vector();
        let (dx, out) = ac.derivative(&env, &x, &c, &f, &wind);
        for (i, d) in dx.iter().enumerate() {
            prop_assert!(d.is_finite(), "derivative entry {} = {}", i, d);
        }
        prop_assert!(out.external.force_b_n.iter().chain(out.external.moment_b_nm.iter()).all(|v| v.is_finite()));
        prop_assert!(out.load_factor_b.iter().all(|v| v.is_finite()));
        prop_assert!(out.flight.airspeed_mps.is_finite() && out.flight.alpha_rad.is_finite());
        // The rate-only evaluation is the same function.
        prop_assert_eq!(ac.rate(&env, &x, &c, &f, &wind), dx);
        // Unit-norm kinematics: q · q̇ = 0.
        let q_dot_q: f64 = (3..7).map(|i| x[i] * dx[i]).sum();
        prop_assert!(q_dot_q.abs() <= 1e-9 * (1.0 + omega_b.norm()), "q·q̇ = {}", q_dot_q);
    }
}
