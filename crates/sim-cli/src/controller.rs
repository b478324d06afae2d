//! The controller interface of the SIL runner, and the open-loop pass-through.
//!
//! A controller is sampled: at each of its ticks `t_k = k T_c` the runner hands it the
//! latest sensor frame (what the flight computer sees, [`crate::sensors`]) and the pilot
//! and autopilot inputs of that instant ([`PilotInput`]); it returns the actuator
//! [`Commands`], which the runner holds until the next tick (zero-order hold), or applies
//! one tick later with the scenario's computation delay. The controller sees no truth
//! state and no clock other than `t_k`: exactly the contract of a flight-computer loop, so
//! a firmware-style loop (the same FBW code stepping once per interrupt) plugs in through
//! the same trait.
use crate::aircraft_file::Aircraft;
use crate::sensors::SensorFrame;
use fdm_core::tiltrotor::Commands;

/// The pilot's (or the autopilot schedule's) inputs at one controller tick.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PilotInput {
    /// Roll stick, -1 (left) to 1 (right).
    pub roll: f64,
    /// Pitch stick, -1 (push) to 1 (pull).
    pub pitch: f64,
    /// Yaw pedals, -1 (left) to 1 (right).
    pub yaw: f64,
    /// Throttle or collective, 0 to 1.
    pub throttle: f64,
    /// Conversion (tilt) lever, 0 (cruise) to 1 (hover).
    pub tilt: f64,
    /// Direct actuator commands: the initial (trim) commands with the scenario's
    /// `rotor_speed_revps.*`, `tilt_deg.*` and `surface_deg.*` channels applied.
    pub actuators: Commands,
    /// Named autopilot set-points (`autopilot.<name>` channels, units in the names).
    pub autopilot: Vec<(String, f64)>,
    /// Actuator health as the motor controllers' and servos' monitors report it: the
    /// failures in force at this tick (a controller may use or ignore it).
    pub actuator_health: fdm_core::tiltrotor::Faults,
}

impl PilotInput {
    /// The autopilot set-point `name`, if the scenario schedules it.
    pub fn autopilot(&self, name: &str) -> Option<f64> {
        self.autopilot
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
    }
}

/// What a controller is told before the run starts.
#[derive(Clone, Copy, Debug)]
pub struct ControllerSetup<'a> {
    /// The aircraft flown.
    pub aircraft: &'a Aircraft,
    /// The commands of the initial condition (the trim, or idle on the ground).
    pub initial_commands: Commands,
    /// The attitude of the initial condition (the trimmed attitude a controller engages
    /// at, as a pilot knows it from the trim sheet).
    pub initial_attitude: fdm_core::quaternion::EulerAngles,
    /// The airspeed of the initial condition \[m/s\] (from the same trim sheet).
    pub initial_airspeed_mps: f64,
    /// The altitude of the initial condition \[m\].
    pub initial_altitude_m: f64,
    /// The controller's sample period \[s\].
    pub period_s: f64,
}

/// A sampled flight controller (module header).
pub trait Controller {
    /// Name, as written in logs and summaries.
    fn name(&self) -> &str;

    /// Prepares a run: clears every internal state.
    fn reset(&mut self, setup: &ControllerSetup<'_>);

    /// One tick at `t_s` \[s\]: the actuator commands from the sensors and the pilot.
    fn step(&mut self, t_s: f64, sensors: &SensorFrame, pilot: &PilotInput) -> Commands;

    /// The active mode or flight phase (logged on `/controller`).
    fn mode(&self) -> &str {
        ""
    }

    /// Named internal signals after the last tick (logged on `/controller`; units in the
    /// names).
    fn internals(&self, out: &mut Vec<(&'static str, f64)>) {
        let _ = out;
    }

    /// Moves the controller's events since the last call (time \[s\], text: e.g. a
    /// solver failure and the fallback taken) into `out`; the runner logs them as
    /// warnings on `/events` and in the run's events.
    fn take_events(&mut self, out: &mut Vec<(f64, String)>) {
        let _ = out;
    }
}

/// Passes the pilot's direct actuator commands through unchanged.
#[derive(Clone, Copy, Debug, Default)]
pub struct OpenLoop;

impl Controller for OpenLoop {
    fn name(&self) -> &str {
        "open_loop"
    }

    fn reset(&mut self, _setup: &ControllerSetup<'_>) {}

    fn step(&mut self, _t_s: f64, _sensors: &SensorFrame, pilot: &PilotInput) -> Commands {
        pilot.actuators
    }

    fn mode(&self) -> &str {
        "open loop"
    }
}
