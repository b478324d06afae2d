//! The FBW as a SIL controller (`[controller] kind = "fbw"`): the scenario's sensors
//! and pilot channels in, [`fbw::cascade::Cascade`] in between (its module header has
//! the laws), the plant's commands out.
//!
//! - sensors: an invalid sample is passed on as NaN (the IMU's rates, attitude and
//!   specific force together), so the fallbacks of the FBW apply;
//! - pilot: the sticks, and the autopilot channels `airspeed_mps`, `climb_mps` (velocity
//!   mode) and `tilt_deg` (the preferred tilt outside it); actuators the health monitors
//!   report failed ([`PilotInput::actuator_health`]: a motor out, a stuck or floating tilt
//!   or surface) are removed from the allocation;
//! - parameters ([`cascade_params`]): `[fbw]` of the aircraft file, and in velocity mode
//!   `[fbw.velocity]` with its schedule trimmed when the controller is built
//!   ([`crate::transition_schedule`]);
//! - engagement happens on the first tick, from that tick's sensors and the initial
//!   commands of [`ControllerSetup`].
use crate::controller::{Controller, ControllerSetup, PilotInput};
use crate::error::Result;
use crate::fbw_config::fbw_data;
use crate::sensors::SensorFrame;
use fbw::cascade::{
    Cascade, CascadeEngagement, CascadeMode, CascadeParams, CascadePilot, CascadeSensors,
};
use fbw::effectiveness::{ActuatorVector, ACTUATORS, MAX_ENGINES, SURFACE_OFFSET, TILT_OFFSET};
use fbw::flight_record;
use fbw::inner_loop::{InnerLoopOutput, InnerMode};
use fbw::velocity_level::{FlightPhase, VelocityLevelOutput};
use fdm_core::tiltrotor::{Commands, MAX_ROTORS, MAX_SURFACES};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The actuators the health monitors report unusable: a failed motor, a stuck or
/// floating tilt or surface (a degraded motor stays in the problem).
fn failed_actuators(h: &fdm_core::tiltrotor::Faults) -> [bool; ACTUATORS] {
    use fdm_core::actuator::ActuatorMode;
    use fdm_core::motor::MotorHealth;
    let mut failed = [false; ACTUATORS];
    for i in 0..MAX_ENGINES.min(MAX_ROTORS) {
        failed[i] = matches!(h.motor[i], MotorHealth::Failed);
        failed[TILT_OFFSET + i] = !matches!(h.tilt[i], ActuatorMode::Nominal);
    }
    for j in 0..MAX_SURFACES.min(ACTUATORS - SURFACE_OFFSET) {
        failed[SURFACE_OFFSET + j] = !matches!(h.surface[j], ActuatorMode::Nominal);
    }
    failed
}

/// The FBW's actuator vector (speeds, tilts, surfaces) of the plant's commands.
pub fn actuator_vector(c: &Commands) -> ActuatorVector {
    let mut u = ActuatorVector::zeros();
    for i in 0..MAX_ENGINES.min(MAX_ROTORS) {
        u[i] = c.rotor_speed_revps[i];
        u[TILT_OFFSET + i] = c.tilt_rad[i];
    }
    for j in 0..MAX_SURFACES.min(ACTUATORS - SURFACE_OFFSET) {
        u[SURFACE_OFFSET + j] = c.surface_rad[j];
    }
    u
}

/// The plant's commands of the FBW's actuator vector `u` (speeds, tilts, surfaces); the
/// plant's actuators beyond the FBW's keep their `initial` commands.
pub fn plant_commands(initial: &Commands, u: &[f64; ACTUATORS]) -> Commands {
    let mut cmd = *initial;
    let (n, m) = (
        MAX_ENGINES.min(MAX_ROTORS),
        MAX_SURFACES.min(ACTUATORS - SURFACE_OFFSET),
    );
    cmd.rotor_speed_revps[..n].copy_from_slice(&u[..n]);
    cmd.tilt_rad[..n].copy_from_slice(&u[TILT_OFFSET..TILT_OFFSET + n]);
    cmd.surface_rad[..m].copy_from_slice(&u[SURFACE_OFFSET..SURFACE_OFFSET + m]);
    cmd
}

/// What the pilot commands (module header).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FbwMode {
    /// Body rates.
    Rate,
    /// Roll and pitch attitude, yaw rate.
    #[default]
    Attitude,
    /// Airspeed and climb rate, bank, yaw rate.
    Velocity,
}

impl FbwMode {
    /// The mode named `name` in a scenario file (`rate`, `attitude`, `velocity`).
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "rate" => Some(Self::Rate),
            "attitude" => Some(Self::Attitude),
            "velocity" => Some(Self::Velocity),
            _ => None,
        }
    }

    /// The inner-loop mode it flies.
    pub fn inner(self) -> InnerMode {
        match self {
            Self::Rate => InnerMode::Rate,
            Self::Attitude | Self::Velocity => InnerMode::Attitude,
        }
    }

    /// The cascade's mode.
    pub fn cascade(self) -> CascadeMode {
        match self {
            Self::Rate => CascadeMode::Rate,
            Self::Attitude => CascadeMode::Attitude,
            Self::Velocity => CascadeMode::Velocity,
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rate => "rate",
            Self::Attitude => "attitude",
            Self::Velocity => "velocity",
        }
    }
}

impl From<InnerMode> for FbwMode {
    fn from(m: InnerMode) -> Self {
        match m {
            InnerMode::Rate => Self::Rate,
            InnerMode::Attitude => Self::Attitude,
        }
    }
}

/// The FBW controller (module header).
#[derive(Clone, Debug)]
pub struct FbwController {
    mode: FbwMode,
    cascade: Cascade,
    initial: Commands,
    /// The flight record being written ([`FbwController::record`]).
    recording: Option<Recording>,
}

/// A flight record in memory ([`fbw::flight_record`]).
#[derive(Clone, Debug, Default)]
struct Recording {
    bytes: Vec<u8>,
    steps: u32,
}

fn nan_unless(valid: bool, x: f64) -> f64 {
    if valid {
        x
    } else {
        f64::NAN
    }
}

impl FbwController {
    /// A controller for the aircraft's FBW data at a sample period of `period_s`.
    pub fn new(
        aircraft: &crate::aircraft_file::Aircraft,
        mode: impl Into<FbwMode>,
        period_s: f64,
    ) -> Result<Self> {
        let mode = mode.into();
        let params = cascade_params(aircraft, mode)?;
        let cascade = Cascade::new(params, period_s).map_err(|e| {
            crate::error::Error::config(
                &aircraft.path,
                "fbw",
                format!("FBW parameters rejected: {e}"),
            )
        })?;
        Ok(Self {
            mode,
            cascade,
            initial: Commands::default(),
            recording: None,
        })
    }

    /// The parameters flown.
    pub fn params(&self) -> &CascadeParams {
        self.cascade.params()
    }

    /// Sets the flight-test excitation added to the moment request from the next tick on
    /// ([`InnerLoopInput::excitation_nm`](fbw::inner_loop::InnerLoopInput::excitation_nm);
    /// [`crate::loop_margins`] sweeps with it).
    pub fn set_excitation(&mut self, moment_nm: [f64; 3]) {
        self.cascade.set_excitation(moment_nm);
    }

    /// The last velocity-level output (velocity mode).
    pub fn last_velocity_output(&self) -> Option<&VelocityLevelOutput> {
        self.cascade.last_output().and_then(|o| o.velocity.as_ref())
    }

    /// The last inner-loop output.
    pub fn last_output(&self) -> Option<&InnerLoopOutput> {
        self.cascade.last_output().map(|o| &o.inner)
    }

    /// Records the flight from the next reset on: engagement, every step's sensors and
    /// pilot inputs, and the commands ([`fbw::flight_record`]).
    pub fn record(&mut self) {
        self.recording = Some(Recording::default());
    }

    /// The flight record written so far (empty unless [`Self::record`] was called).
    pub fn recording(&self) -> Vec<u8> {
        let Some(r) = &self.recording else {
            return Vec::new();
        };
        let mut bytes = r.bytes.clone();
        if bytes.len() >= flight_record::HEADER_BYTES {
            let _ = flight_record::write_header(r.steps, &mut bytes);
        }
        bytes
    }

    /// The cascade flown.
    pub fn cascade(&self) -> &Cascade {
        &self.cascade
    }
}

/// The cascade's parameters for the aircraft's FBW data in `mode` (module header): the
/// inner loops of `[fbw]`, in velocity mode with the force weights of `[fbw.velocity]`,
/// turns coordinated from the pitot's validity speed on, and the velocity level with its
/// trimmed schedule.
pub fn cascade_params(
    aircraft: &crate::aircraft_file::Aircraft,
    mode: FbwMode,
) -> Result<CascadeParams> {
    let mut data = fbw_data(aircraft)?;
    let mut velocity = None;
    if mode == FbwMode::Velocity {
        if let Some(w) = crate::transition_schedule::force_weights(aircraft) {
            data.inner.allocation.virtual_weights[3] = w[0];
            data.inner.allocation.virtual_weights[4] = w[1];
        }
        // Turns are coordinated wherever the airspeed is measured (module header).
        if let Some(v) = aircraft.file.fbw.as_ref().and_then(|f| f.velocity.as_ref()) {
            data.inner.attitude.turn_coordination_speed_mps = v.pitot_min_airspeed_mps.max(0.1);
        }
        velocity = Some(crate::transition_schedule::velocity_params(
            aircraft,
            &data.inner,
            data.inner.rate.actuator_lag_s,
        )?);
    }
    Ok(CascadeParams {
        mode: mode.cascade(),
        inner: data.inner,
        velocity,
        rate_limit_radps: data.rate_limit_radps,
        attitude_limit_rad: data.attitude_limit_rad,
        airspeed_filter_time_constant_s: data.airspeed_filter_time_constant_s,
        airspeed_observer_radps: data.airspeed_observer_radps,
    })
}

/// The state the cascade engages at: the run's initial commands, attitude, airspeed and
/// altitude.
pub fn engagement(setup: &ControllerSetup<'_>) -> CascadeEngagement {
    CascadeEngagement {
        actuators: actuator_vector(&setup.initial_commands),
        attitude_rad: [
            setup.initial_attitude.roll_rad,
            setup.initial_attitude.pitch_rad,
        ],
        airspeed_mps: setup.initial_airspeed_mps,
        altitude_m: setup.initial_altitude_m,
    }
}

/// The start of a flight record of `steps` steps: its header and the engagement.
pub fn record_head(steps: u32, engagement: &CascadeEngagement) -> Vec<u8> {
    let mut head = vec![0; flight_record::HEADER_BYTES + flight_record::engagement_bytes()];
    // Both fit by construction of `head`.
    let _ = flight_record::write_header(steps, &mut head);
    let _ = flight_record::write_engagement(engagement, &mut head[flight_record::HEADER_BYTES..]);
    head
}

/// The cascade's sensor inputs of a sensor frame (NaN for invalid samples).
pub fn cascade_sensors(sensors: &SensorFrame) -> CascadeSensors {
    let imu = &sensors.imu;
    let i = |x: f64| nan_unless(imu.valid, x);
    let e = &imu.value.euler;
    let f = &imu.value.specific_force_b_mps2;
    let w = &imu.value.omega_b_radps;
    let g = |x: f64| nan_unless(sensors.gps.valid, x);
    let v = &sensors.gps.value.v_ned_mps;
    CascadeSensors {
        omega_b_radps: [i(w[0]), i(w[1]), i(w[2])],
        euler_rad: [i(e.roll_rad), i(e.pitch_rad), i(e.yaw_rad)],
        specific_force_b_mps2: [i(f[0]), i(f[1]), i(f[2])],
        pitot_mps: nan_unless(sensors.airspeed_mps.valid, sensors.airspeed_mps.value),
        baro_altitude_m: nan_unless(sensors.baro_altitude_m.valid, sensors.baro_altitude_m.value),
        gps_v_ned_mps: [g(v[0]), g(v[1]), g(v[2])],
        alpha_rad: nan_unless(sensors.alpha_rad.valid, sensors.alpha_rad.value),
    }
}

/// The cascade's pilot inputs of the scenario's pilot and autopilot channels.
pub fn cascade_pilot(pilot: &PilotInput) -> CascadePilot {
    CascadePilot {
        stick: [pilot.roll, pilot.pitch, pilot.yaw],
        airspeed_mps: pilot.autopilot("airspeed_mps").unwrap_or(f64::NAN),
        climb_mps: pilot.autopilot("climb_mps").unwrap_or(f64::NAN),
        tilt_rad: pilot.autopilot("tilt_deg").map_or(f64::NAN, |t| t * DEG),
        failed: failed_actuators(&pilot.actuator_health),
    }
}

impl Controller for FbwController {
    fn name(&self) -> &str {
        "fbw"
    }

    fn reset(&mut self, setup: &ControllerSetup<'_>) {
        let engagement = engagement(setup);
        self.cascade.reset(&engagement);
        self.initial = setup.initial_commands;
        if let Some(r) = self.recording.as_mut() {
            r.bytes = record_head(0, &engagement);
            r.steps = 0;
        }
    }

    fn step(&mut self, _t_s: f64, sensors: &SensorFrame, pilot: &PilotInput) -> Commands {
        let (sensors, pilot) = (cascade_sensors(sensors), cascade_pilot(pilot));
        let full = self.cascade.step(&sensors, &pilot);
        if let Some(r) = self.recording.as_mut() {
            let step = flight_record::RecordedStep {
                sensors,
                pilot,
                commands: flight_record::commands(&full),
            };
            let at = r.bytes.len();
            r.bytes.resize(at + flight_record::step_bytes(), 0);
            if flight_record::write_step(&step, &mut r.bytes[at..]).is_ok() {
                r.steps += 1;
            }
        }
        plant_commands(&self.initial, &flight_record::commands(&full))
    }

    fn mode(&self) -> &str {
        match (self.mode, self.last_velocity_output()) {
            (FbwMode::Velocity, Some(v)) => match v.phase {
                FlightPhase::Hover => "velocity/hover",
                FlightPhase::Transition => "velocity/transition",
                FlightPhase::Cruise => "velocity/cruise",
            },
            (m, _) => m.name(),
        }
    }

    fn internals(&self, out: &mut Vec<(&'static str, f64)>) {
        let Some(o) = self.last_output() else {
            return;
        };
        let r = 1.0 / DEG;
        out.extend([
            ("p_ref_degps", o.rate.rate_ref_radps[0] * r),
            ("q_ref_degps", o.rate.rate_ref_radps[1] * r),
            ("r_ref_degps", o.rate.rate_ref_radps[2] * r),
            ("roll_ref_deg", o.attitude_ref_rad[0] * r),
            ("pitch_ref_deg", o.attitude_ref_rad[1] * r),
            ("moment_req_x_nm", o.request[0]),
            ("moment_req_y_nm", o.request[1]),
            ("moment_req_z_nm", o.request[2]),
            ("force_req_x_n", o.request[3]),
            ("force_req_z_n", o.request[4]),
            ("moment_ach_x_nm", o.achieved[0]),
            ("moment_ach_y_nm", o.achieved[1]),
            ("moment_ach_z_nm", o.achieved[2]),
            ("disturbance_p_degps2", o.rate.disturbance_radps2[0] * r),
            ("disturbance_q_degps2", o.rate.disturbance_radps2[1] * r),
            ("disturbance_r_degps2", o.rate.disturbance_radps2[2] * r),
            ("allocation_iterations", f64::from(o.status.iterations)),
            ("sideslip_est_deg", o.sideslip_est_rad * r),
            (
                "saturated_axes",
                o.status.saturated.iter().filter(|s| **s).count() as f64,
            ),
        ]);
        if let Some(v) = self.last_velocity_output() {
            out.extend([
                ("airspeed_est_mps", v.airspeed_mps),
                ("airspeed_ref_mps", v.airspeed_ref_mps),
                ("altitude_est_m", v.altitude_m),
                ("altitude_ref_m", v.altitude_ref_m),
                ("climb_est_mps", v.climb_mps),
                ("climb_ref_mps", v.climb_ref_mps),
                ("accel_cmd_x_mps2", v.accel_cmd_mps2[0]),
                ("accel_cmd_up_mps2", v.accel_cmd_mps2[1]),
                ("pitch_cmd_deg", v.pitch_cmd_rad * r),
                ("pitch_correction_deg", v.pitch_correction_rad * r),
                ("preferred_tilt_deg", v.preferred_tilt_rad * r),
                (
                    "airspeed_cmd_limited",
                    f64::from(u8::from(v.airspeed_cmd_limited)),
                ),
                (
                    "climb_cmd_limited",
                    f64::from(u8::from(v.climb_cmd_limited)),
                ),
            ]);
        }
    }
}
