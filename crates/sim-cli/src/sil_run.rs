//! The software-in-the-loop runner: flies a [`Scenario`] with a [`Controller`].
//!
//! # The loop
//! Time is counted in plant steps `t_k = k h` (default `h` = 1 ms). At each step, in order:
//! 1. failures due at `t_k` take effect (and are logged on `/events`);
//! 2. the wind is advanced to `t_k` and held over the step;
//! 3. when a sensor is due, the model is evaluated at `(x_k, u)` and the sensors sample
//!    the truth (specific force of the CG: external force over mass);
//! 4. at controller ticks (every `T_c / h` steps) the controller maps the latest sensor
//!    frame and the pilot inputs of `t_k` to commands; these are applied from `t_k` on
//!    (zero-order hold) or, with `delay = true`, from the next tick;
//! 5. at log ticks the signals ([`crate::run_signals`]) are appended to the trajectory
//!    and written to the MCAP log (`/state`, `/tf`, `/pose`, `/forces`, `/actuators`,
//!    `/sensors`, `/pilot`, `/controller`);
//! 6. the plant advances one step (RK4: `x_{k+1} = x_k + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`, with
//!    `k₁` the evaluation of step 3 or 5 when there was one), the attitude quaternion is
//!    renormalized, and the state is checked: a non-finite value, a speed above
//!    [`MAX_SPEED_MPS`], a body rate above [`MAX_RATE_RADPS`] or a rotor speed above
//!    [`MAX_ROTOR_SPEED_FACTOR`] times its motor's maximum ends the run as diverged,
//!    naming the time and the state.
//!
//! With `[plant] model = "stitched"` step 6 advances the stitched plant
//! ([`fdm_core::stitched`], RK4 over the table's states, scheduling on airspeed, altitude
//! and the mean tilt of the tilting rotors, each tilt a table state with its servo's
//! linearized lag) instead, in still air and without failures; its state is mapped back
//! into the aircraft state (Euler angles and position in the NED frame of the start
//! point) so that sensors, logs and criteria read the nonlinear model evaluated there.
//! Scheduling parameters that left the grid are reported as warnings at the end of the
//! run.
//!
//! The run ends after `duration_s / h` steps or at a divergence; either way the log is
//! finished (a crash of the process leaves every closed chunk readable) and the criteria
//! are evaluated on the trajectory flown.
use crate::controller::{Controller, ControllerSetup, PilotInput};
use crate::criteria::{evaluate, CriterionResult};
use crate::error::{Error, Result};
use crate::log_mcap::{
    ActuatorsRecord, EventKind, ForcesRecord, LogOptions, LogSummary, PilotRecord, RunLog,
    RunMetadata, SensorsRecord, StateRecord, Wrench,
};
use crate::run_signals::{local_ned_m, SignalLayout, SignalSample};
use crate::scenario_file::{
    ActuatorKind, CommandTarget, FailureAction, Initial, Integrator, Scenario, Stick,
};
use crate::sensors::{SensorFrame, SensorSuite, TruthSample};
use crate::trajectory::Trajectory;
use crate::trim_presets::environment_at;
use fdm_core::earth::Geodetic;
use fdm_core::flight_condition::FlightCondition;
use fdm_core::quaternion::Quaternion;
use fdm_core::rigid_body::Loads;
use fdm_core::tiltrotor::{
    AircraftState, Commands, Faults, Outputs, StateVector, SPEED_OFFSET, SURFACE_OFFSET,
    TILT_OFFSET,
};
use fdm_core::Vector3;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

/// zstd level of the run logs: 1, cheaper than zstd's default level at about 1 % more
/// bytes (the 120 s benchmark scenario, log format 3, callgrind: 5.14 G instructions for
/// the whole run against 5.35 G, a 12.27 MB log against 12.15 MB). `mcap`'s level is a
/// `u32`, so zstd's faster negative levels cannot be asked for.
pub const LOG_ZSTD_LEVEL: u32 = 1;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Speed relative to the Earth above which a run has diverged \[m/s\].
pub const MAX_SPEED_MPS: f64 = 1000.0;
/// Body rate above which a run has diverged \[rad/s\].
pub const MAX_RATE_RADPS: f64 = 100.0;
/// Rotor speed, as a multiple of its motor's maximum, above which a run has diverged.
pub const MAX_ROTOR_SPEED_FACTOR: f64 = 3.0;

/// How to run.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Write the MCAP log here.
    pub log_path: Option<PathBuf>,
    /// Called with the fraction of the run done, about every 1 %.
    pub progress: Option<&'a (dyn Fn(f64) + Sync)>,
    /// Free key/values for the log's `run` metadata record.
    pub metadata: BTreeMap<String, String>,
}

/// Where and how a run diverged.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Divergence {
    /// Simulation time \[s\].
    pub time_s: f64,
    /// The offending state entry.
    pub state: String,
    /// Its value.
    pub value: f64,
    /// What was wrong.
    pub reason: String,
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "diverged at t = {:.3} s: {} = {} ({})",
            self.time_s, self.state, self.value, self.reason
        )
    }
}

/// Something that happened during a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunEvent {
    /// Simulation time \[s\].
    pub time_s: f64,
    /// `info`, `warning`, `failure` or `criterion`.
    pub kind: &'static str,
    /// What.
    pub text: String,
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The scenario's name.
    pub name: String,
    /// The scenario file.
    pub scenario_path: PathBuf,
    /// The seed flown.
    pub seed: u64,
    /// The signals at the log rate.
    pub trajectory: Trajectory,
    /// The criteria.
    pub criteria: Vec<CriterionResult>,
    /// Failures and other events.
    pub events: Vec<RunEvent>,
    /// Set when the run diverged.
    pub divergence: Option<Divergence>,
    /// The log, when one was written.
    pub log: Option<LogSummary>,
    /// Simulated time \[s\].
    pub simulated_s: f64,
    /// Wall-clock time of the loop \[s\].
    pub wall_s: f64,
    /// Plant steps taken.
    pub steps: u64,
    /// Model evaluations.
    pub evaluations: u64,
}

impl RunOutcome {
    /// True when the run completed and met every criterion.
    pub fn passed(&self) -> bool {
        self.divergence.is_none() && self.criteria.iter().all(|c| c.passed)
    }

    /// Simulated over wall-clock time.
    pub fn real_time_factor(&self) -> f64 {
        self.simulated_s / self.wall_s.max(1e-12)
    }
}

/// The state and commands a scenario starts from (trimmed, or at rest on the ground).
pub fn initial_point(s: &Scenario) -> Result<(AircraftState, Commands)> {
    let a = &s.aircraft;
    let m = &a.model;
    let (lat, lon) = s.start_lat_lon_rad;
    let (q_nb, v_b, omega_eb_b, altitude_m, mut state, commands, heading) = match &s.initial {
        Initial::Trim {
            request,
            heading_rad,
        } => {
            let o = crate::trim_report::trim(a, request)?;
            if !o.converged() {
                return Err(Error::Run(format!(
                    "{}: initial.preset: the initial trim did not converge: {}",
                    s.path.display(),
                    crate::trim_report::failure_reason(&o)
                )));
            }
            let st = o.result.state;
            let env = environment_at(request.altitude_m);
            let alt = env.earth.geodetic(&st.body.pos_e_m).altitude_m;
            (
                st.body.q_eb,
                st.body.v_b_mps,
                st.body.omega_b_radps,
                alt,
                st,
                o.result.commands,
                *heading_rad,
            )
        }
        Initial::Ground { heading_rad } => {
            // Wheels on the ground, sunk by the static deflection of the weight.
            let wheels = m.gear.wheels();
            let lowest = wheels
                .iter()
                .map(|w| w.position_b_m.z)
                .fold(f64::NEG_INFINITY, f64::max);
            let stiffness: f64 = wheels.iter().map(|w| w.stiffness_npm).sum();
            let mass_kg = m.airframe.mass_kg
                + m.rotors[..m.rotors_used()]
                    .iter()
                    .map(|r| r.body.mass_kg)
                    .sum::<f64>();
            let weight = mass_kg * crate::units::G0_MPS2;
            let sink = if stiffness > 0.0 {
                weight / stiffness
            } else {
                0.0
            };
            let height = if lowest.is_finite() {
                lowest - sink
            } else {
                0.0
            };
            let st = AircraftState {
                tilt_rad: a.hover_tilts_rad(),
                ..AircraftState::default()
            };
            let cmd = Commands {
                tilt_rad: st.tilt_rad,
                ..Commands::default()
            };
            (
                Quaternion::IDENTITY,
                Vector3::zeros(),
                Vector3::zeros(),
                s.env.ground_altitude_m + height,
                st,
                cmd,
                *heading_rad,
            )
        }
    };
    // Place the point at the start position and heading of the scenario's Earth.
    let q_nb = Quaternion::from_axis_angle(&Vector3::z(), heading).mul(&q_nb);
    let g = Geodetic {
        latitude_rad: lat,
        longitude_rad: lon,
        altitude_m,
    };
    let earth = &s.env.earth;
    state.body.pos_e_m = earth.position_e(&g);
    state.body.q_eb = earth.q_en(&g).mul(&q_nb);
    state.body.v_b_mps = v_b;
    state.body.omega_b_radps = omega_eb_b + state.body.q_eb.inverse_rotate(&earth.omega_ie_e());
    Ok((state, commands))
}

/// Name of state entry `i` (for divergence messages).
pub fn state_name(i: usize) -> String {
    const BODY: [&str; 13] = [
        "pos_e_x_m",
        "pos_e_y_m",
        "pos_e_z_m",
        "q_eb_w",
        "q_eb_x",
        "q_eb_y",
        "q_eb_z",
        "v_b_x_mps",
        "v_b_y_mps",
        "v_b_z_mps",
        "omega_b_x_radps",
        "omega_b_y_radps",
        "omega_b_z_radps",
    ];
    if i < SPEED_OFFSET {
        BODY[i].to_string()
    } else if i < TILT_OFFSET {
        format!("rotor_speed_revps_{}", i - SPEED_OFFSET + 1)
    } else if i < SURFACE_OFFSET {
        format!("tilt_rad_{}", i - TILT_OFFSET + 1)
    } else {
        format!("surface_rad_{}", i - SURFACE_OFFSET + 1)
    }
}

fn check_state(s: &Scenario, t_s: f64, x: &StateVector) -> Option<Divergence> {
    let d = |i: usize, reason: String| Divergence {
        time_s: t_s,
        state: state_name(i),
        value: x[i],
        reason,
    };
    // Every step: one pass over the slice without an early exit (the matrix iterator
    // and a search cost ten times as much), the search only when something is wrong.
    let entries = x.as_slice();
    if !entries.iter().fold(true, |ok, v| ok & v.is_finite()) {
        if let Some(i) = entries.iter().position(|v| !v.is_finite()) {
            return Some(d(i, "not finite".into()));
        }
    }
    for i in 7..10 {
        if x[i].abs() > MAX_SPEED_MPS {
            return Some(d(i, format!("speed beyond {MAX_SPEED_MPS} m/s")));
        }
    }
    for i in 10..13 {
        if x[i].abs() > MAX_RATE_RADPS {
            return Some(d(i, format!("body rate beyond {MAX_RATE_RADPS} rad/s")));
        }
    }
    let m = &s.aircraft.model;
    for i in 0..m.rotors_used() {
        let limit = MAX_ROTOR_SPEED_FACTOR * m.rotors[i].motor.max_speed_revps;
        if x[SPEED_OFFSET + i].abs() > limit {
            return Some(d(
                SPEED_OFFSET + i,
                format!("rotor speed beyond {MAX_ROTOR_SPEED_FACTOR} × the motor's maximum"),
            ));
        }
    }
    None
}

fn normalize_quaternion(x: &mut StateVector) {
    let q = Quaternion::new(x[3], x[4], x[5], x[6]).normalized();
    x.fixed_rows_mut::<4>(3).copy_from_slice(&q.to_array());
}

/// The pilot inputs of the scenario at `t_s`.
fn pilot_input(s: &Scenario, base: &Commands, t_s: f64, out: &mut PilotInput) {
    out.actuators = *base;
    out.autopilot.clear();
    let (mut roll, mut pitch, mut yaw, mut throttle, mut tilt) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for c in &s.commands {
        let v = c.schedule.value(t_s);
        match &c.target {
            CommandTarget::Actuator {
                kind,
                indices,
                absolute,
            } => {
                let (slot, base_slot, scale): (&mut [f64], &[f64], f64) = match kind {
                    ActuatorKind::RotorSpeed => (
                        &mut out.actuators.rotor_speed_revps,
                        &base.rotor_speed_revps,
                        1.0,
                    ),
                    ActuatorKind::Tilt => (&mut out.actuators.tilt_rad, &base.tilt_rad, DEG),
                    ActuatorKind::Surface => {
                        (&mut out.actuators.surface_rad, &base.surface_rad, DEG)
                    }
                };
                for &i in indices {
                    if let (Some(x), Some(b)) = (slot.get_mut(i), base_slot.get(i)) {
                        *x = if *absolute { v * scale } else { b + v * scale };
                    }
                }
            }
            CommandTarget::Stick(stick) => match stick {
                Stick::Roll => roll = v,
                Stick::Pitch => pitch = v,
                Stick::Yaw => yaw = v,
                Stick::Throttle => throttle = v,
                Stick::Tilt => tilt = v,
            },
            CommandTarget::Autopilot(name) => out.autopilot.push((name.clone(), v)),
        }
    }
    out.roll = roll;
    out.pitch = pitch;
    out.yaw = yaw;
    out.throttle = throttle;
    out.tilt = tilt;
}

fn apply_failure(faults: &mut Faults, sensors: &mut SensorSuite, action: &FailureAction) {
    match *action {
        FailureAction::Motor(i, h) => {
            if let Some(m) = faults.motor.get_mut(i) {
                *m = h;
            }
        }
        FailureAction::Tilt(i, mode) => {
            if let Some(m) = faults.tilt.get_mut(i) {
                *m = mode;
            }
        }
        FailureAction::Surface(i, mode) => {
            if let Some(m) = faults.surface.get_mut(i) {
                *m = mode;
            }
        }
        FailureAction::Sensor(id, fault) => sensors.set_fault(id, fault),
        FailureAction::SensorBias(channel, offset) => sensors.set_bias_fault(channel, offset),
    }
}

fn truth(st: &AircraftState, out: &Outputs, start_lat_lon_rad: (f64, f64)) -> TruthSample {
    let fc = &out.flight;
    let m = out.mass.mass_kg;
    TruthSample {
        omega_b_radps: st.body.omega_b_radps,
        specific_force_b_mps2: if m > 0.0 {
            out.external.force_b_n / m
        } else {
            Vector3::zeros()
        },
        q_nb: fc.q_nb,
        airspeed_mps: fc.airspeed_mps,
        altitude_m: fc.geodetic.altitude_m,
        alpha_rad: fc.alpha_rad,
        pos_ned_m: local_ned_m(&fc.geodetic, start_lat_lon_rad),
        v_ned_mps: fc.v_ned_mps,
    }
}

/// The log writer of a run, with its reusable records.
struct Logger {
    log: RunLog,
    forces: bool,
    nr: usize,
    ns: usize,
    start_lat_lon_rad: (f64, f64),
}

impl Logger {
    #[allow(clippy::too_many_arguments)]
    fn sample(
        &mut self,
        t: f64,
        st: &AircraftState,
        out: &Outputs,
        cmd: &Commands,
        sensors: &SensorFrame,
        pilot: &PilotInput,
        controller: &dyn Controller,
        internals: &mut Vec<(&'static str, f64)>,
    ) -> Result<()> {
        let (nr, ns) = (self.nr, self.ns);
        let fc = &out.flight;
        let e = fc.q_nb.to_euler();
        let w = st.body.omega_b_radps;
        let v = st.body.v_b_mps;
        let p = local_ned_m(&fc.geodetic, self.start_lat_lon_rad);
        let state = StateRecord {
            pos_ned_m: [p.x, p.y, p.z],
            v_ned_mps: [fc.v_ned_mps.x, fc.v_ned_mps.y, fc.v_ned_mps.z],
            v_b_mps: [v.x, v.y, v.z],
            q_nb: fc.q_nb.to_array(),
            roll_rad: e.roll_rad,
            pitch_rad: e.pitch_rad,
            yaw_rad: e.yaw_rad,
            omega_b_radps: [w.x, w.y, w.z],
            rotor_speed_revps: st.rotor_speed_revps[..nr].to_vec(),
            tilt_rad: st.tilt_rad[..nr].to_vec(),
            surface_rad: st.surface_rad[..ns].to_vec(),
        };
        self.log.log_state(t, &state)?;
        if self.forces {
            let aero = Loads {
                force_b_n: out.aero.force_b_n,
                moment_b_nm: out.aero.moment_b_nm,
            };
            let gear = Loads {
                force_b_n: out.gear.force_b_n,
                moment_b_nm: out.gear.moment_b_nm,
            };
            let cg = out.mass.cg_b_m;
            let gravity = Loads {
                force_b_n: out.gravity_b_n,
                moment_b_nm: cg.cross(&out.gravity_b_n),
            };
            let total = out.external + out.internal + gravity;
            let f = ForcesRecord {
                aero: Wrench::from(&aero),
                rotors: out.rotor_loads_b[..nr].iter().map(Wrench::from).collect(),
                gear: Wrench::from(&gear),
                gravity: Wrench::from(&gravity),
                internal: Wrench::from(&out.internal),
                total: Wrench::from(&total),
            };
            self.log.log_forces(t, &f)?;
        }
        let a = ActuatorsRecord {
            rotor_speed_cmd_revps: cmd.rotor_speed_revps[..nr].to_vec(),
            rotor_speed_revps: st.rotor_speed_revps[..nr].to_vec(),
            tilt_cmd_rad: cmd.tilt_rad[..nr].to_vec(),
            tilt_rad: st.tilt_rad[..nr].to_vec(),
            surface_cmd_rad: cmd.surface_rad[..ns].to_vec(),
            surface_rad: st.surface_rad[..ns].to_vec(),
        };
        self.log.log_actuators(t, &a)?;
        let imu = &sensors.imu.value;
        let gps = &sensors.gps.value;
        let valid = |ok: bool, x: f64| if ok { x } else { f64::NAN };
        let mut extra = BTreeMap::new();
        extra.insert(
            "alpha_rad".to_string(),
            valid(sensors.alpha_rad.valid, sensors.alpha_rad.value),
        );
        extra.insert(
            "roll_rad".to_string(),
            valid(sensors.imu.valid, imu.euler.roll_rad),
        );
        extra.insert(
            "pitch_rad".to_string(),
            valid(sensors.imu.valid, imu.euler.pitch_rad),
        );
        extra.insert(
            "yaw_rad".to_string(),
            valid(sensors.imu.valid, imu.euler.yaw_rad),
        );
        let s3 = |ok: bool, v: &Vector3<f64>| [valid(ok, v.x), valid(ok, v.y), valid(ok, v.z)];
        let sr = SensorsRecord {
            accel_b_mps2: s3(sensors.imu.valid, &imu.specific_force_b_mps2),
            gyro_b_radps: s3(sensors.imu.valid, &imu.omega_b_radps),
            baro_alt_m: valid(sensors.baro_altitude_m.valid, sensors.baro_altitude_m.value),
            airspeed_mps: valid(sensors.airspeed_mps.valid, sensors.airspeed_mps.value),
            gnss_pos_ned_m: s3(sensors.gps.valid, &gps.pos_ned_m),
            gnss_vel_ned_mps: s3(sensors.gps.valid, &gps.v_ned_mps),
            extra,
        };
        self.log.log_sensors(t, &sr)?;
        let pr = PilotRecord {
            roll: pilot.roll,
            pitch: pilot.pitch,
            yaw: pilot.yaw,
            throttle: pilot.throttle,
            tilt: pilot.tilt,
            mode: String::new(),
            extra: pilot.autopilot.iter().cloned().collect(),
        };
        self.log.log_pilot(t, &pr)?;
        internals.clear();
        controller.internals(internals);
        self.log.log_controller(t, controller.mode(), internals)?;
        Ok(())
    }
}

/// One step of the plant integrator from `x` with the first stage `k1` given.
fn integrate<F: FnMut(&StateVector) -> StateVector>(
    integrator: Integrator,
    x: &StateVector,
    k1: StateVector,
    h: f64,
    mut f: F,
    evaluations: &mut u64,
) -> StateVector {
    match integrator {
        Integrator::Euler => x + k1 * h,
        Integrator::Rk4 => {
            let k2 = f(&(x + k1 * (0.5 * h)));
            let k3 = f(&(x + k2 * (0.5 * h)));
            let k4 = f(&(x + k3 * h));
            *evaluations += 3;
            x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
        }
    }
}

/// Flies `s` with `controller` (module header).
pub fn run(
    s: &Scenario,
    controller: &mut dyn Controller,
    opts: &RunOptions<'_>,
) -> Result<RunOutcome> {
    let a = &s.aircraft;
    let m = &a.model;
    let env = &s.env;
    let (nr, ns) = (m.rotors_used(), m.surface_count());
    let h = s.plant_step_s;
    let n_steps = s.steps();
    let (state0, commands0) = initial_point(s)?;

    let mut sensors = SensorSuite::new(&s.sensors, s.seed)?;
    let layout = SignalLayout::new(a);
    let names: Vec<&str> = layout.names().iter().map(String::as_str).collect();
    let mut traj = Trajectory::new(&names);
    let mut row = Vec::with_capacity(names.len());

    let mut logger = match &opts.log_path {
        Some(p) => {
            let mut meta = RunMetadata {
                scenario_path: s.path.display().to_string(),
                scenario_text: s.text.clone(),
                aircraft_path: a.path.display().to_string(),
                aircraft_text: s.aircraft_text.clone(),
                extra: opts.metadata.clone(),
            };
            meta.extra.insert("seed".into(), s.seed.to_string());
            meta.extra
                .insert("controller".into(), controller.name().to_string());
            meta.extra.insert("plant_step_s".into(), h.to_string());
            let log = LogOptions::new()
                .frames(s.log_frames)
                .zstd_level(LOG_ZSTD_LEVEL)
                .create(p, &meta)?;
            Some(Logger {
                log,
                forces: s.log_forces,
                nr,
                ns,
                start_lat_lon_rad: s.start_lat_lon_rad,
            })
        }
        None => None,
    };

    let flight0 = FlightCondition::evaluate(env, &state0.body, &s.wind.steady_ned_mps);
    controller.reset(&ControllerSetup {
        aircraft: a,
        initial_commands: commands0,
        initial_attitude: flight0.q_nb.to_euler(),
        initial_airspeed_mps: flight0.airspeed_mps,
        initial_altitude_m: flight0.geodetic.altitude_m,
        period_s: h * s.controller_steps as f64,
    });

    let mut x = state0.to_vector();
    // The model's evaluations, each rotor's pose computed again only when its tilt moved.
    let mut ev = fdm_core::evaluator::Evaluator::new(m);
    // The stitched plant, when the scenario flies one.
    let st_map = crate::stitch_build::state_map(a);
    let st_frame = fdm_core::linearize::Frame::at(env, &state0);
    let st_alt0 = env.earth.geodetic(&state0.body.pos_e_m).altitude_m;
    let st_table = match &s.stitched {
        Some(t) => {
            let w = &s.wind;
            if w.steady_ned_mps.norm() > 0.0
                || w.shear.is_some()
                || w.turbulence.is_some()
                || w.gusts.iter().any(Option::is_some)
            {
                return Err(Error::config(
                    &s.path,
                    "plant.model",
                    "the stitched plant flies in still air: remove the wind",
                ));
            }
            if !s.failures.is_empty() {
                return Err(Error::config(
                    &s.path,
                    "plant.model",
                    "the stitched plant has no failure inputs: remove the failures",
                ));
            }
            Some(
                fdm_core::stitch_table::Table::parse(&t.bytes)
                    .map_err(|e| Error::config(&s.path, "plant.table", e.to_string()))?,
            )
        }
        None => None,
    };
    let mut st_work = vec![
        0.0;
        st_table
            .as_ref()
            .map_or(0, fdm_core::stitched::workspace_len)
    ];
    let mut st_plant = match st_table {
        Some(t) => Some(
            fdm_core::stitched::StitchedPlant::new(t, &mut st_work)
                .map_err(|e| Error::Run(format!("stitched plant: {e:?}")))?,
        ),
        None => None,
    };
    let mut st_x: Vec<f64> = {
        let lx = st_frame.to_lin(&state0);
        let mut v: Vec<f64> = st_map.states.iter().map(|&li| lx[li]).collect();
        v.extend([lx[9], lx[10], lx[11] - st_alt0]);
        v
    };
    let mut st_scratch = vec![0.0; 4 * st_x.len()];
    let mut st_u = vec![0.0; st_map.inputs.len()];
    // The table's tilt states (positions in its state vector) and the axis they schedule:
    // the table's `tilt_deg` is their mean (crate::stitch_states).
    let tilt_lin = 12 + fdm_core::tiltrotor::MAX_ROTORS;
    let st_tilt_states: Vec<usize> = (0..st_map.states.len())
        .filter(|&k| (tilt_lin..tilt_lin + nr).contains(&st_map.states[k]))
        .collect();
    // Rotors whose tilt is not a table state (they do not tilt): they keep their commands.
    let st_fixed_tilts: Vec<usize> = (0..nr)
        .filter(|&i| !st_map.states.contains(&(tilt_lin + i)))
        .collect();
    let st_tilt_axis = s.stitched.as_ref().and_then(|t| t.tilt_axis);
    let mean_tilt_deg = |x: &[f64]| {
        st_tilt_states.iter().map(|&k| x[k]).sum::<f64>() / st_tilt_states.len().max(1) as f64 / DEG
    };
    if let Some(p) = st_plant.as_mut() {
        if let Some(ax) = st_tilt_axis {
            p.set_external(ax, mean_tilt_deg(&st_x));
        }
        p.reset(&st_x)
            .map_err(|e| Error::Run(format!("stitched plant: {e:?}")))?;
    }
    let mut faults = Faults::default();
    let mut wind = s.wind;
    let varying_wind =
        wind.shear.is_some() || wind.turbulence.is_some() || wind.gusts.iter().any(Option::is_some);
    let mut applied = commands0;
    let mut pending = commands0;
    let mut pilot = PilotInput::default();
    pilot_input(s, &commands0, 0.0, &mut pilot);
    let mut events: Vec<RunEvent> = Vec::new();
    let mut internals = Vec::new();
    let mut controller_events: Vec<(f64, String)> = Vec::new();
    let mut next_failure = 0;
    let mut divergence = None;
    let mut evaluations = 0u64;
    let mut last_progress = 0u64;
    let progress_every = (n_steps / 100).max(1);
    let started = Instant::now();
    let mut k = 0u64;

    loop {
        let t = k as f64 * h;
        // 1. Failures.
        while let Some(f) = s.failures.get(next_failure) {
            if f.time_s > t + 1e-9 * h {
                break;
            }
            for act in &f.actions {
                apply_failure(&mut faults, &mut sensors, act);
            }
            if let Some(l) = logger.as_mut() {
                l.log.log_event(t, EventKind::Failure, &f.text)?;
            }
            events.push(RunEvent {
                time_s: t,
                kind: "failure",
                text: f.text.clone(),
            });
            next_failure += 1;
        }

        // 2. Wind at t, from the state's height and airspeed (a steady wind needs neither).
        if varying_wind || k == 0 {
            let body = AircraftState::from_vector(&x).body;
            let (altitude_m, airspeed_mps) =
                FlightCondition::altitude_and_airspeed(env, &body, &wind.wind_ned_mps());
            wind.step(
                if k == 0 { 0.0 } else { h },
                t,
                &Vector3::zeros(),
                altitude_m - env.ground_altitude_m,
                airspeed_mps,
            );
        }
        let w_ned = wind.wind_ned_mps();

        let last = k >= n_steps;
        let tick = !last && k % s.controller_steps == 0;
        let log_tick = k % s.log_steps == 0 || last;
        let sensing = sensors.any_due(t);

        // 3. Sensors.
        let mut k1 = None;
        let st = AircraftState::from_vector(&x);
        if sensing || tick || log_tick {
            let (dx, out) = ev.derivative(env, &x, &applied, &faults, &w_ned);
            evaluations += 1;
            if sensing {
                sensors.sample(t, &truth(&st, &out, s.start_lat_lon_rad));
            }
            k1 = Some((dx, out));
        }

        // 4. Controller.
        if tick {
            pilot_input(s, &commands0, t, &mut pilot);
            pilot.actuator_health = faults;
            let cmd = controller.step(t, sensors.latest(), &pilot);
            controller.take_events(&mut controller_events);
            for (te, text) in controller_events.drain(..) {
                if let Some(l) = logger.as_mut() {
                    l.log.log_event(te, EventKind::Warning, &text)?;
                }
                events.push(RunEvent {
                    time_s: te,
                    kind: "warning",
                    text,
                });
            }
            let next = if s.controller_delay {
                std::mem::replace(&mut pending, cmd)
            } else {
                cmd
            };
            if next != applied {
                applied = next;
                k1 = None;
            }
        }

        // 5. Log.
        if log_tick {
            let (dx, out) = match k1 {
                Some(v) => v,
                None => {
                    evaluations += 1;
                    ev.derivative(env, &x, &applied, &faults, &w_ned)
                }
            };
            k1 = Some((dx, out));
            layout.row(
                &SignalSample {
                    time_s: t,
                    state: &st,
                    outputs: &out,
                    commands: &applied,
                    wind_ned_mps: &w_ned,
                    ground_altitude_m: env.ground_altitude_m,
                    start_lat_lon_rad: s.start_lat_lon_rad,
                },
                &mut row,
            );
            traj.push_row(&row);
            if let Some(l) = logger.as_mut() {
                l.sample(
                    t,
                    &st,
                    &out,
                    &applied,
                    sensors.latest(),
                    &pilot,
                    controller,
                    &mut internals,
                )?;
            }
        }

        if let Some(p) = opts.progress {
            if k >= last_progress + progress_every || last {
                last_progress = k;
                p(k as f64 / n_steps.max(1) as f64);
            }
        }
        if last {
            break;
        }

        // 6. Plant step.
        let mut x1 = if let Some(p) = st_plant.as_mut() {
            let u_all = fdm_core::linearize::input_of(&applied);
            for (u, &li) in st_u.iter_mut().zip(&st_map.inputs) {
                *u = u_all[li];
            }
            if let Some(ax) = st_tilt_axis {
                p.set_external(ax, mean_tilt_deg(&st_x));
            }
            p.rk4_step(&mut st_x, &st_u, h, &mut st_scratch)
                .map_err(|e| Error::Run(format!("stitched plant: {e:?}")))?;
            evaluations += 4;
            let mut lx = st_frame.to_lin(&AircraftState::from_vector(&x));
            for (i, &li) in st_map.states.iter().enumerate() {
                lx[li] = st_x[i];
            }
            let n = st_map.states.len();
            lx[9] = st_x[n];
            lx[10] = st_x[n + 1];
            lx[11] = st_x[n + 2] + st_alt0;
            for &i in &st_fixed_tilts {
                lx[tilt_lin + i] = applied.tilt_rad[i];
            }
            st_frame.from_lin(&lx).to_vector()
        } else {
            let first = match k1 {
                Some((dx, _)) => dx,
                None => {
                    evaluations += 1;
                    ev.rate(env, &x, &applied, &faults, &w_ned)
                }
            };
            let mut f = |y: &StateVector| ev.rate(env, y, &applied, &faults, &w_ned);
            integrate(s.integrator, &x, first, h, &mut f, &mut evaluations)
        };
        normalize_quaternion(&mut x1);
        k += 1;
        if let Some(d) = check_state(s, k as f64 * h, &x1) {
            if let Some(l) = logger.as_mut() {
                l.log
                    .log_event(d.time_s, EventKind::Failure, &d.to_string())?;
            }
            events.push(RunEvent {
                time_s: d.time_s,
                kind: "failure",
                text: d.to_string(),
            });
            divergence = Some(d);
            break;
        }
        x = x1;
    }
    let wall_s = started.elapsed().as_secs_f64();
    if let Some(p) = &st_plant {
        for (a, e) in p.extrapolation().iter().enumerate() {
            if e.count > 0 {
                let name = p.table().axis(a).map_or("?", |x| x.name);
                events.push(RunEvent {
                    time_s: k as f64 * h,
                    kind: "warning",
                    text: format!(
                        "stitched plant: {name} outside the grid in {} evaluations \
                         (extrapolated linearly; lowest {}, highest {})",
                        e.count, e.below_min, e.above_max
                    ),
                });
            }
        }
    }

    let criteria: Vec<CriterionResult> = s.criteria.iter().map(|c| evaluate(c, &traj)).collect();
    let simulated_s = k as f64 * h;
    let log = match logger {
        Some(mut l) => {
            for c in &criteria {
                let text = format!(
                    "{}: {} (worst {} at {:.3} s, margin {:.4})",
                    c.name,
                    if c.passed { "PASS" } else { "FAIL" },
                    c.worst_value,
                    c.worst_time_s,
                    c.margin
                );
                l.log.log_event(simulated_s, EventKind::Criterion, &text)?;
            }
            let mut outcome = BTreeMap::new();
            let passed = divergence.is_none() && criteria.iter().all(|c| c.passed);
            outcome.insert("passed".to_string(), passed.to_string());
            outcome.insert("simulated_s".to_string(), simulated_s.to_string());
            outcome.insert("steps".to_string(), k.to_string());
            if let Some(d) = &divergence {
                outcome.insert("divergence".to_string(), d.to_string());
            }
            l.log.log_metadata("outcome", &outcome)?;
            Some(l.log.finish()?)
        }
        None => None,
    };
    Ok(RunOutcome {
        name: s.file.name.clone(),
        scenario_path: s.path.clone(),
        seed: s.seed,
        trajectory: traj,
        criteria,
        events,
        divergence,
        log,
        simulated_s,
        wall_s,
        steps: k,
        evaluations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_state_entry_that_is_not_finite_is_named_wherever_it_is() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let s = Scenario::load(&root.join("assets/scenarios/evtol_hover.toml")).unwrap();
        let (state, _) = initial_point(&s).unwrap();
        let x = state.to_vector();
        assert_eq!(check_state(&s, 1.0, &x), None);
        for i in 0..fdm_core::tiltrotor::STATE_LEN {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut y = x;
                y[i] = bad;
                let d = check_state(&s, 2.5, &y).expect("a non-finite entry is found");
                assert_eq!((d.state.as_str(), d.time_s), (state_name(i).as_str(), 2.5));
                assert_eq!(d.reason, "not finite");
                assert_eq!(d.value.to_bits(), bad.to_bits());
            }
        }
    }
}
