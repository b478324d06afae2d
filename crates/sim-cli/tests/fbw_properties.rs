//! Property test of the FBW as the SIL flies it ([`FbwController`] built from the eVTOL
//! file's FBW data): whatever the sensor frames (any value, NaN, ±∞, valid or not) and
//! pilot inputs (sticks beyond their travel or NaN, any tilt set-point, any set of failed
//! actuators), over a sequence of ticks, every command is finite and inside the limits
//! the aircraft file gives its actuators — motor speed range, tilt and surface position
//! limits — which are read here from the built model, not from the FBW's own data.
use fdm_core::actuator::ActuatorMode;
use fdm_core::motor::MotorHealth;
use fdm_core::tiltrotor::{Commands, Faults};
use fdm_core::Vector3;
use proptest::prelude::*;
use sim_cli::controller::{Controller, ControllerSetup, PilotInput};
use sim_cli::fbw_controller::FbwController;
use sim_cli::scenario_file::Scenario;
use sim_cli::sensors::SensorFrame;
use sim_cli::sil_run::initial_point;
use std::path::Path;
use std::sync::OnceLock;

fn hover() -> &'static (Scenario, Commands) {
    static S: OnceLock<(Scenario, Commands)> = OnceLock::new();
    S.get_or_init(|| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/scenarios/evtol_fbw_hover_attitude.toml");
        let s = Scenario::load(&path).unwrap();
        let (_, c) = initial_point(&s).unwrap();
        (s, c)
    })
}

/// Mostly ordinary values, sometimes garbage.
fn value(r: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -r..r,
        1 => Just(f64::NAN),
        1 => prop_oneof![Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(1e300), Just(-1e300)],
    ]
}

fn vec3(r: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(value(r)).prop_map(Vector3::from)
}

prop_compose! {
    fn frame()(omega in vec3(10.0), f in vec3(50.0), att in prop::array::uniform3(value(4.0)),
               v in value(60.0), alt in value(500.0), alpha in value(3.0),
               valid in prop::array::uniform5(any::<bool>())) -> SensorFrame {
        let mut s = SensorFrame::default();
        s.imu.value.omega_b_radps = omega;
        s.imu.value.specific_force_b_mps2 = f;
        s.imu.value.euler.roll_rad = att[0];
        s.imu.value.euler.pitch_rad = att[1];
        s.imu.value.euler.yaw_rad = att[2];
        s.imu.valid = valid[0];
        s.airspeed_mps.value = v;
        s.airspeed_mps.valid = valid[1];
        s.baro_altitude_m.value = alt;
        s.baro_altitude_m.valid = valid[2];
        s.alpha_rad.value = alpha;
        s.alpha_rad.valid = valid[3];
        s.gps.valid = valid[4];
        s
    }
}

prop_compose! {
    fn pilot()(sticks in prop::array::uniform4(value(3.0)), tilt_deg in prop::option::of(value(200.0)),
               motor in prop::array::uniform8(0u8..8), tilt in prop::array::uniform8(0u8..8),
               surface in prop::array::uniform4(0u8..8)) -> PilotInput {
        let mut p = PilotInput { roll: sticks[0], pitch: sticks[1], yaw: sticks[2], throttle: sticks[3], ..PilotInput::default() };
        if let Some(t) = tilt_deg {
            p.autopilot.push(("tilt_deg".into(), t));
        }
        let mut h = Faults::default();
        for i in 0..8 {
            h.motor[i] = match motor[i] { 0 => MotorHealth::Failed, 1 => MotorHealth::Degraded { max_speed_factor: 0.5 }, _ => MotorHealth::Healthy };
            h.tilt[i] = match tilt[i] { 0 => ActuatorMode::Stuck, 1 => ActuatorMode::Floating { rest_position: 0.0 }, _ => ActuatorMode::Nominal };
        }
        for (slot, s) in h.surface.iter_mut().zip(surface) {
            *slot = if s == 0 { ActuatorMode::Stuck } else { ActuatorMode::Nominal };
        }
        p.actuator_health = h;
        p
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn any_sensors_and_pilot_inputs_give_finite_commands_within_the_actuator_limits(
        ticks in prop::collection::vec((frame(), pilot()), 1..30),
        rate_mode in any::<bool>(),
    ) {
        let (s, c0) = hover();
        let m = &s.aircraft.model;
        let mode = if rate_mode { fbw::inner_loop::InnerMode::Rate } else { fbw::inner_loop::InnerMode::Attitude };
        let period_s = 0.01;
        let mut fbw = FbwController::new(&s.aircraft, mode, period_s).unwrap();
        fbw.reset(&ControllerSetup {
            aircraft: &s.aircraft,
            initial_commands: *c0,
            initial_attitude: Default::default(),
            initial_airspeed_mps: 0.0,
            initial_altitude_m: 0.0,
            period_s,
        });
        for (k, (frame, pilot)) in ticks.iter().enumerate() {
            let cmd = fbw.step(k as f64 * period_s, frame, pilot);
            for i in 0..m.rotors_used() {
                let motor = &m.rotors[i].motor;
                let n = cmd.rotor_speed_revps[i];
                prop_assert!(n.is_finite() && n >= motor.min_speed_revps - 1e-9 && n <= motor.max_speed_revps + 1e-9,
                    "tick {}: rotor {} speed {} outside [{}, {}]", k, i, n, motor.min_speed_revps, motor.max_speed_revps);
                let t = &m.rotors[i].tilt;
                let d = cmd.tilt_rad[i];
                prop_assert!(d.is_finite() && d >= t.min - 1e-12 && d <= t.max + 1e-12,
                    "tick {}: tilt {} = {} outside [{}, {}]", k, i, d, t.min, t.max);
            }
            for j in 0..m.surface_count() {
                let a = &m.surface_actuators[j];
                let x = cmd.surface_rad[j];
                prop_assert!(x.is_finite() && x >= a.min - 1e-12 && x <= a.max + 1e-12,
                    "tick {}: surface {} = {} outside [{}, {}]", k, j, x, a.min, a.max);
            }
            prop_assert!(cmd.rotor_speed_revps.iter().chain(&cmd.tilt_rad).chain(&cmd.surface_rad).all(|v| v.is_finite()));
        }
    }
}
