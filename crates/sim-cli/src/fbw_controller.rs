//! The FBW inner loops as a SIL controller (`[controller] kind = "fbw"`).
//!
//! Each tick: the IMU rates and attitude estimate, and the pitot airspeed through a
//! first-order filter (the noise reduction of METHODS §3.6), go to
//! [`fbw::inner_loop::InnerLoop`]; the pilot's sticks become commands:
//!
//! - attitude mode (default): roll and pitch = the initial condition's (trim) attitude +
//!   stick × attitude limit, yaw rate = pedal × yaw-rate limit;
//! - rate mode: body rates = stick × rate limits.
//!
//! The force request holds the propeller force of the engagement (trim) commands, with
//! its body-z part divided by `cos Φ cos Θ / (cos Φ₀ cos Θ₀)` so that banking or pitching
//! in hover keeps the vertical thrust (the velocity level replaces this hold). Preferred
//! tilts: the scenario's `autopilot.tilt_deg` channel when scheduled, else the tilts of
//! the engagement commands. An invalid sensor is passed on as NaN: the fallbacks of the
//! inner loop apply (module header of [`fbw::inner_loop`]).
//!
//! - velocity mode: the velocity level ([`fbw::velocity_level`]) holds the
//!   `autopilot.airspeed_mps` and `autopilot.climb_mps` channels (the initial airspeed
//!   and 0 when not scheduled) from the pitot, barometer and accelerometers; it commands
//!   the force request, the pitch attitude and the preferred tilt and rotor speeds; the
//!   roll stick banks (stick × roll limit, at most the bank of a coordinated turn at half
//!   the yaw-rate limit: none below the pitot's validity speed, where turns start being
//!   coordinated) and the pedals add yaw rate. The schedule of `[fbw.velocity]` is
//!   trimmed when the controller is built ([`crate::transition_schedule`]).
//!
//! Actuators the health monitors report failed ([`PilotInput::actuator_health`]: a
//! motor out, a stuck or floating tilt or surface) are removed from the allocation.
//!
//! Engagement happens on the first tick, from that tick's sensors and the initial
//! commands of [`ControllerSetup`].
use crate::controller::{Controller, ControllerSetup, PilotInput};
use crate::error::Result;
use crate::fbw_config::{fbw_data, FbwData};
use crate::sensors::SensorFrame;
use fbw::effectiveness::{ActuatorVector, ACTUATORS, MAX_ENGINES, SURFACE_OFFSET, TILT_OFFSET};
use fbw::filters::{Filter, LowPass};
use fbw::inner_loop::{InnerLoop, InnerLoopInput, InnerLoopOutput, InnerMode};
use fbw::velocity_level::{FlightPhase, VelocityLevel, VelocityLevelInput, VelocityLevelOutput};
use fdm_core::tiltrotor::{Commands, MAX_ROTORS, MAX_SURFACES};
use fdm_core::Vector3;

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
    data: FbwData,
    mode: FbwMode,
    period_s: f64,
    inner: InnerLoop,
    velocity: Option<VelocityLevel>,
    velocity_out: Option<VelocityLevelOutput>,
    initial_airspeed_mps: f64,
    initial_altitude_m: f64,
    airspeed_filter: LowPass,
    initial: Commands,
    engaged: bool,
    trim_attitude_rad: [f64; 2],
    force_hold_n: [f64; 2],
    trim_cos: f64,
    trim_tilt_rad: [f64; MAX_ENGINES],
    excitation_nm: [f64; 3],
    last: Option<InnerLoopOutput>,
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
        let mut data = fbw_data(aircraft)?;
        if mode == FbwMode::Velocity {
            if let Some(w) = crate::transition_schedule::force_weights(aircraft) {
                data.inner.allocation.virtual_weights[3] = w[0];
                data.inner.allocation.virtual_weights[4] = w[1];
            }
            // Turns are coordinated wherever the airspeed is measured (module header).
            if let Some(v) = aircraft.file.fbw.as_ref().and_then(|f| f.velocity.as_ref()) {
                data.inner.attitude.turn_coordination_speed_mps = v.pitot_min_airspeed_mps.max(0.1);
            }
        }
        let bad = |e: fbw::FbwError| {
            crate::error::Error::config(
                &aircraft.path,
                "fbw",
                format!("FBW parameters rejected: {e}"),
            )
        };
        let inner = InnerLoop::new(data.inner, period_s).map_err(bad)?;
        let airspeed_filter =
            LowPass::new(data.airspeed_filter_time_constant_s, period_s).map_err(bad)?;
        let velocity = match mode {
            FbwMode::Velocity => {
                let p = crate::transition_schedule::velocity_params(
                    aircraft,
                    &data.inner,
                    data.inner.rate.actuator_lag_s,
                )?;
                Some(VelocityLevel::new(p, period_s).map_err(bad)?)
            }
            _ => None,
        };
        Ok(Self {
            data,
            mode,
            period_s,
            inner,
            velocity,
            velocity_out: None,
            initial_airspeed_mps: 0.0,
            initial_altitude_m: 0.0,
            airspeed_filter,
            initial: Commands::default(),
            engaged: false,
            trim_attitude_rad: [0.0; 2],
            force_hold_n: [0.0; 2],
            trim_cos: 1.0,
            trim_tilt_rad: [0.0; MAX_ENGINES],
            excitation_nm: [0.0; 3],
            last: None,
        })
    }

    /// The FBW data flown.
    pub fn data(&self) -> &FbwData {
        &self.data
    }

    /// Sets the flight-test excitation added to the moment request from the next tick on
    /// ([`InnerLoopInput::excitation_nm`]; [`crate::loop_margins`] sweeps with it).
    pub fn set_excitation(&mut self, moment_nm: [f64; 3]) {
        self.excitation_nm = moment_nm;
    }

    /// The last velocity-level output (velocity mode).
    pub fn last_velocity_output(&self) -> Option<&VelocityLevelOutput> {
        self.velocity_out.as_ref()
    }

    /// The last inner-loop output.
    pub fn last_output(&self) -> Option<&InnerLoopOutput> {
        self.last.as_ref()
    }
}

impl Controller for FbwController {
    fn name(&self) -> &str {
        "fbw"
    }

    fn reset(&mut self, setup: &ControllerSetup<'_>) {
        self.initial = setup.initial_commands;
        self.trim_attitude_rad = [
            setup.initial_attitude.roll_rad,
            setup.initial_attitude.pitch_rad,
        ];
        self.period_s = setup.period_s;
        self.initial_airspeed_mps = setup.initial_airspeed_mps;
        self.initial_altitude_m = setup.initial_altitude_m;
        self.engaged = false;
        self.last = None;
        self.velocity_out = None;
    }

    fn step(&mut self, _t_s: f64, sensors: &SensorFrame, pilot: &PilotInput) -> Commands {
        let imu = &sensors.imu;
        let omega = Vector3::new(
            nan_unless(imu.valid, imu.value.omega_b_radps[0]),
            nan_unless(imu.valid, imu.value.omega_b_radps[1]),
            nan_unless(imu.valid, imu.value.omega_b_radps[2]),
        );
        let attitude = [
            nan_unless(imu.valid, imu.value.euler.roll_rad),
            nan_unless(imu.valid, imu.value.euler.pitch_rad),
        ];
        let raw_airspeed = nan_unless(sensors.airspeed_mps.valid, sensors.airspeed_mps.value);
        if !self.engaged {
            let u0 = actuator_vector(&self.initial);
            self.airspeed_filter.reset(if raw_airspeed.is_finite() {
                raw_airspeed
            } else {
                0.0
            });
            self.inner
                .reset(&u0, &omega, self.trim_attitude_rad, raw_airspeed);
            let v = self.inner.virtual_controls(self.inner.commands());
            self.force_hold_n = [v[3], v[4]];
            self.trim_cos = self.trim_attitude_rad[0].cos() * self.trim_attitude_rad[1].cos();
            for i in 0..MAX_ENGINES {
                self.trim_tilt_rad[i] = self.inner.commands()[TILT_OFFSET + i];
            }
            if let Some(vl) = self.velocity.as_mut() {
                vl.reset(
                    self.initial_airspeed_mps,
                    self.initial_altitude_m,
                    self.trim_attitude_rad,
                    self.force_hold_n,
                );
            }
            self.engaged = true;
        }
        let airspeed = if raw_airspeed.is_finite() {
            self.airspeed_filter.update(raw_airspeed)
        } else {
            f64::NAN
        };
        // The velocity level (velocity mode).
        self.velocity_out = None;
        if let Some(vl) = self.velocity.as_mut() {
            let f = &imu.value.specific_force_b_mps2;
            let (achieved, requested) = match &self.last {
                Some(o) => ([o.achieved[3], o.achieved[4]], [o.request[3], o.request[4]]),
                None => (self.force_hold_n, self.force_hold_n),
            };
            let out = vl.step(&VelocityLevelInput {
                airspeed_cmd_mps: pilot
                    .autopilot("airspeed_mps")
                    .unwrap_or(self.initial_airspeed_mps),
                climb_cmd_mps: pilot.autopilot("climb_mps").unwrap_or(0.0),
                pitot_mps: raw_airspeed,
                ground_speed_mps: if sensors.gps.valid && imu.valid {
                    let v = &sensors.gps.value.v_ned_mps;
                    let psi = imu.value.euler.yaw_rad;
                    v[0] * psi.cos() + v[1] * psi.sin()
                } else {
                    f64::NAN
                },
                baro_altitude_m: nan_unless(
                    sensors.baro_altitude_m.valid,
                    sensors.baro_altitude_m.value,
                ),
                specific_force_b_mps2: Vector3::new(
                    nan_unless(imu.valid, f[0]),
                    nan_unless(imu.valid, f[1]),
                    nan_unless(imu.valid, f[2]),
                ),
                attitude_rad: attitude,
                achieved_force_n: achieved,
                requested_force_n: requested,
            });
            self.velocity_out = Some(out);
        }
        let d = &self.data;
        let command = match (self.mode, &self.velocity_out) {
            (FbwMode::Velocity, Some(v)) => Vector3::new(
                {
                    // The bank of a coordinated turn at half the yaw-rate limit, none
                    // below the coordination speed (hover keeps its wings level).
                    let v_c = d.inner.attitude.turn_coordination_speed_mps;
                    let r = 0.5 * d.rate_limit_radps[2];
                    let bank_max = (r * (v.airspeed_mps - v_c).max(0.0)
                        / fdm_core::atmosphere::STANDARD_GRAVITY_MPS2)
                        .atan()
                        .min(d.attitude_limit_rad[0]);
                    (pilot.roll * d.attitude_limit_rad[0]).clamp(-bank_max, bank_max)
                },
                v.pitch_cmd_rad
                    .clamp(-d.attitude_limit_rad[1], d.attitude_limit_rad[1]),
                pilot.yaw * d.rate_limit_radps[2],
            ),
            (FbwMode::Attitude | FbwMode::Velocity, _) => Vector3::new(
                self.trim_attitude_rad[0] + pilot.roll * d.attitude_limit_rad[0],
                self.trim_attitude_rad[1] + pilot.pitch * d.attitude_limit_rad[1],
                pilot.yaw * d.rate_limit_radps[2],
            ),
            (FbwMode::Rate, _) => Vector3::new(
                pilot.roll * d.rate_limit_radps[0],
                pilot.pitch * d.rate_limit_radps[1],
                pilot.yaw * d.rate_limit_radps[2],
            ),
        };
        let (roll, pitch) = (
            if attitude[0].is_finite() {
                attitude[0]
            } else {
                self.trim_attitude_rad[0]
            },
            if attitude[1].is_finite() {
                attitude[1]
            } else {
                self.trim_attitude_rad[1]
            },
        );
        let c = (roll.cos() * pitch.cos()).max(0.5);
        let mut preferred = self.trim_tilt_rad;
        if let Some(tilt_deg) = pilot.autopilot("tilt_deg") {
            for (i, p) in preferred.iter_mut().enumerate() {
                if i < self.data.inner.vehicle.engine_count {
                    *p = tilt_deg * DEG;
                }
            }
        }
        let mut force_request_n = [
            self.force_hold_n[0],
            self.force_hold_n[1] * self.trim_cos / c,
        ];
        let mut airspeed = airspeed;
        let mut preferred_speed_revps = [f64::NAN; MAX_ENGINES];
        if let Some(v) = &self.velocity_out {
            preferred_speed_revps = v.preferred_speed_revps;
            force_request_n = v.force_request_n;
            airspeed = v.airspeed_mps;
            for (i, p) in preferred.iter_mut().enumerate() {
                let e = &self.data.inner.vehicle.engines[i];
                if i < self.data.inner.vehicle.engine_count && e.tilt_max_rad > e.tilt_min_rad {
                    *p = v.preferred_tilt_rad.clamp(e.tilt_min_rad, e.tilt_max_rad);
                }
            }
        }
        let input = InnerLoopInput {
            mode: self.mode.inner(),
            command,
            omega_b_radps: omega,
            attitude_rad: attitude,
            airspeed_mps: airspeed,
            alpha_rad: nan_unless(sensors.alpha_rad.valid, sensors.alpha_rad.value),
            force_request_n,
            preferred_tilt_rad: preferred,
            preferred_speed_revps,
            failed: failed_actuators(&pilot.actuator_health),
            excitation_nm: self.excitation_nm,
        };
        let out = self.inner.step(&input);
        let mut cmd = self.initial;
        for i in 0..MAX_ENGINES.min(MAX_ROTORS) {
            cmd.rotor_speed_revps[i] = out.speed_cmd_revps[i];
            cmd.tilt_rad[i] = out.tilt_cmd_rad[i];
        }
        for j in 0..MAX_SURFACES.min(out.surface_cmd_rad.len()) {
            cmd.surface_rad[j] = out.surface_cmd_rad[j];
        }
        self.last = Some(out);
        cmd
    }

    fn mode(&self) -> &str {
        match (self.mode, &self.velocity_out) {
            (FbwMode::Velocity, Some(v)) => match v.phase {
                FlightPhase::Hover => "velocity/hover",
                FlightPhase::Transition => "velocity/transition",
                FlightPhase::Cruise => "velocity/cruise",
            },
            (m, _) => m.name(),
        }
    }

    fn internals(&self, out: &mut Vec<(&'static str, f64)>) {
        let Some(o) = &self.last else {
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
            (
                "saturated_axes",
                o.status.saturated.iter().filter(|s| **s).count() as f64,
            ),
        ]);
        if let Some(v) = &self.velocity_out {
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
