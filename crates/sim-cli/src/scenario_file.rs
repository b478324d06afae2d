//! Scenario files: what a software-in-the-loop run flies (TOML, `assets/scenarios/`).
//!
//! ```toml
//! name = "eVTOL hover, frozen trim inputs"
//! aircraft = "../aircraft/evtol_8prop.toml"  # relative to this file
//! duration_s = 20.0
//! seed = 1                                   # sensor noise, dropouts, turbulence
//!
//! [earth]            # optional: model = "flat" (default) or "wgs84"; latitude_deg,
//!                    # longitude_deg, ground_altitude_m [m above the datum]
//! [initial]          # condition = "trim" (default) or "ground"
//! preset = "hover"   # trim: hover | level | climb | turn, with altitude_m, speed_mps,
//!                    # climb_mps, tilt_deg (absent = free), bank_deg or turn_rate_degps;
//! altitude_m = 100.0 # both: heading_deg
//! [plant]            # step_s = 0.001, integrator = "rk4" | "euler",
//!                    # model = "nonlinear" | "stitched" with table = "t.tss"
//!                    # (tiltsim stitch build; checked against the aircraft)
//! [controller]       # kind = "open_loop", "fbw" or "mpc", rate_hz = 100, delay = false,
//!                    # mode = "attitude", "rate" or "velocity" (fbw: crate::fbw_controller);
//!                    # mpc: models = 4, horizon = 5, cruise_speed_mps = 68.0
//!                    # (crate::mpc_controller; trims at initial.altitude_m)
//! [logging]          # rate_hz = 100, forces = true, frames = true
//! [wind]             # steady_ned_mps; [wind.shear] w20_ned_mps, category_c;
//!                    # [[wind.gust]] start_s, amplitude_ned_mps, length_m | rise_time_s,
//!                    # shape = "full_cosine" | "ramp_and_hold";
//!                    # [wind.turbulence] severity = "light" | "moderate" | "severe",
//!                    # wingspan_m (default: the aircraft's reference span)
//! [sensors]          # crate::sensors::SensorSuiteConfig (METHODS §3.6 defaults)
//!
//! [[command]]        # a schedule on one channel
//! channel = "tilt_deg.all"
//! points = [[0.0, 0.0], [10.0, 0.0], [20.0, -30.0]]   # [time_s, value]
//! interpolation = "linear"  # or "step"
//! absolute = false          # false: offsets added to the initial commands
//!
//! [[failure]]
//! time_s = 5.0
//! kind = "rotor_out"        # motor_degraded (factor), tilt_stuck, tilt_floating (rest_deg),
//! target = "rotor1"         # surface_stuck, surface_floating (rest_deg), sensor_dropout,
//!                           # sensor_stuck, sensor_restore, sensor_bias (offset)
//! [[criterion]]
//! signal = "altitude_m"     # a run signal (crate::run_signals)
//! max_deviation = 1.0       # and/or min, max, max_abs; over [from_s, to_s]
//! ```
//!
//! Command channels: `rotor_speed_revps.<rotor>`, `tilt_deg.<rotor>`,
//! `surface_deg.<surface>` (direct actuator commands, passed to the controller in
//! [`crate::controller::PilotInput::actuators`]), `pilot.<roll|pitch|yaw|throttle|tilt>`
//! (sticks) and `autopilot.<name>` (set-points, units in the name). A rotor is named by
//! its name in the aircraft file, its number (1-based, model order) or `all` (`tilt_deg.all`
//! moves the tilting rotors only); a surface likewise. Failure targets: a rotor or surface
//! as above; a sensor (`imu`, `pitot`, `barometer`, `alpha_vane`, `gps`); for
//! `sensor_bias` a channel (`rate_x` … `rate_z`, `specific_force_x` … `_z`, `roll`, `pitch`,
//! `yaw`, `airspeed`, `baro_altitude`, `alpha`, `position_north` … `_down`,
//! `velocity_north` … `_down`) with `offset` in the channel's SI unit.
//!
//! Everything is checked before a run starts: unknown keys, times out of order, a
//! controller rate that is not a whole number of plant steps, failures naming rotors that
//! do not exist, criteria on unknown signals — each error names the file, the key and the
//! reason.
use crate::aircraft_file::Aircraft;
use crate::command_schedule::{Interpolation, Schedule};
use crate::config_file::{finite, parse_toml, positive, resolve, within};
use crate::error::{Error, Result};
use crate::run_signals::signal_names;
use crate::sensors::{Channel, SensorId, SensorSuiteConfig};
use crate::trim_presets::{Preset, TiltSetting, TrimRequest};
use fdm_core::atmosphere::Us1976;
use fdm_core::earth::{EarthModel, FlatEarth, Geodetic, Wgs84};
use fdm_core::flight_condition::Environment;
use fdm_core::motor::MotorHealth;
use fdm_core::tiltrotor::MAX_ROTORS;
use fdm_core::wind::{
    DiscreteGust, DrydenParams, DrydenTurbulence, GustExtent, GustShape, TurbulenceSeverity,
    WindField, WindShear, MAX_GUSTS,
};
use fdm_core::Vector3;
use serde::Deserialize;
use std::path::{Path, PathBuf};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Longest scenario \[s\] (a day).
pub const MAX_DURATION_S: f64 = 86_400.0;

// ---------------------------------------------------------------------------------------
// The file as written
// ---------------------------------------------------------------------------------------

/// A scenario file as written (module header).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Display name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The aircraft file, relative to the scenario file.
    pub aircraft: String,
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// Seed of every random process of the run.
    #[serde(default)]
    pub seed: u64,
    /// The Earth and the ground.
    #[serde(default)]
    pub earth: EarthFile,
    /// The initial condition.
    #[serde(default)]
    pub initial: InitialFile,
    /// The plant integration.
    #[serde(default)]
    pub plant: PlantFile,
    /// The controller.
    #[serde(default)]
    pub controller: ControllerFile,
    /// The log.
    #[serde(default)]
    pub logging: LoggingFile,
    /// The wind.
    #[serde(default)]
    pub wind: WindFile,
    /// The sensors.
    #[serde(default)]
    pub sensors: SensorSuiteConfig,
    /// Command schedules.
    #[serde(default)]
    pub command: Vec<CommandFile>,
    /// Failures.
    #[serde(default)]
    pub failure: Vec<FailureFile>,
    /// Pass/fail criteria.
    #[serde(default)]
    pub criterion: Vec<CriterionFile>,
}

/// `[earth]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EarthFile {
    /// `flat` or `wgs84`.
    pub model: String,
    /// Latitude of the start point \[deg\].
    pub latitude_deg: f64,
    /// Longitude of the start point \[deg\].
    pub longitude_deg: f64,
    /// Height of the (flat) ground above the datum \[m\].
    pub ground_altitude_m: f64,
    /// Offset of the atmosphere's temperature from the standard \[K\].
    pub temperature_offset_k: f64,
}

impl Default for EarthFile {
    fn default() -> Self {
        Self {
            model: "flat".into(),
            latitude_deg: 0.0,
            longitude_deg: 0.0,
            ground_altitude_m: 0.0,
            temperature_offset_k: 0.0,
        }
    }
}

/// `[initial]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialFile {
    /// `trim` or `ground`.
    pub condition: String,
    /// Trim preset: `hover`, `level`, `climb`, `turn`.
    pub preset: String,
    /// Altitude above the datum \[m\] (trim).
    pub altitude_m: f64,
    /// True airspeed \[m/s\] (trim).
    pub speed_mps: f64,
    /// Climb rate \[m/s\] (trim).
    pub climb_mps: f64,
    /// Tilt of the tilting rotors \[deg\] (trim; absent: the preset's choice).
    pub tilt_deg: Option<f64>,
    /// Bank angle \[deg\] (turn).
    pub bank_deg: Option<f64>,
    /// Turn rate \[deg/s\] (turn).
    pub turn_rate_degps: Option<f64>,
    /// Heading \[deg\].
    pub heading_deg: f64,
}

impl Default for InitialFile {
    fn default() -> Self {
        Self {
            condition: "trim".into(),
            preset: "hover".into(),
            altitude_m: 100.0,
            speed_mps: 0.0,
            climb_mps: 0.0,
            tilt_deg: None,
            bank_deg: None,
            turn_rate_degps: None,
            heading_deg: 0.0,
        }
    }
}

/// `[plant]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantFile {
    /// Integration step \[s\].
    pub step_s: f64,
    /// `rk4` or `euler`.
    pub integrator: String,
    /// `nonlinear` (the tilt-rotor model, default) or `stitched` (the quasi-LPV plant of
    /// [`fdm_core::stitched`] over `table`).
    pub model: String,
    /// Stitched-model table (`tiltsim stitch build`), relative to the scenario file.
    pub table: Option<String>,
}

impl Default for PlantFile {
    fn default() -> Self {
        Self {
            step_s: 0.001,
            integrator: "rk4".into(),
            model: "nonlinear".into(),
            table: None,
        }
    }
}

/// A stitched-model table a scenario flies (`[plant] model = "stitched"`), checked
/// against the aircraft on load.
#[derive(Debug, Clone)]
pub struct StitchedTable {
    /// The table file.
    pub path: PathBuf,
    /// Its bytes (validated by [`fdm_core::stitch_table::Table::parse`]).
    pub bytes: Vec<u8>,
    /// The axis of the tilt (`tilt_deg`, set from the tilt command), if any.
    pub tilt_axis: Option<usize>,
}

/// `[controller]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerFile {
    /// The controller: `open_loop`, `fbw` or `mpc`.
    pub kind: String,
    /// Its rate \[Hz\].
    pub rate_hz: f64,
    /// One-tick computation delay.
    pub delay: bool,
    /// FBW only: `attitude` (default) or `rate`.
    pub mode: Option<String>,
    /// MPC only: number of LPV models (default 4).
    pub models: Option<usize>,
    /// MPC only: horizon in controller steps (default 5).
    pub horizon: Option<usize>,
    /// MPC only: cruise speed at the end of the corridor \[m/s\] (default 68).
    pub cruise_speed_mps: Option<f64>,
}

impl Default for ControllerFile {
    fn default() -> Self {
        Self {
            kind: "open_loop".into(),
            rate_hz: 100.0,
            delay: false,
            mode: None,
            models: None,
            horizon: None,
            cruise_speed_mps: None,
        }
    }
}

/// `[logging]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoggingFile {
    /// Rate of the logged signals and the trajectory \[Hz\].
    pub rate_hz: f64,
    /// Log loads by component on `/forces`.
    pub forces: bool,
    /// Log `/tf` and `/pose` for 3-D views.
    pub frames: bool,
}

impl Default for LoggingFile {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            forces: true,
            frames: true,
        }
    }
}

/// `[wind]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindFile {
    /// Steady wind, NED \[m/s\] (the direction the air moves to).
    pub steady_ned_mps: [f64; 3],
    /// Altitude shear.
    pub shear: Option<ShearFile>,
    /// Discrete gusts.
    pub gust: Vec<GustFile>,
    /// Dryden turbulence.
    pub turbulence: Option<TurbulenceFile>,
}

/// `[wind.shear]`: the MIL-F-8785C logarithmic profile through the wind at 20 ft.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShearFile {
    /// Wind at 20 ft above the ground, NED \[m/s\].
    pub w20_ned_mps: [f64; 3],
    /// Terminal flight phase (category C) roughness; otherwise the other phases'.
    #[serde(default)]
    pub category_c: bool,
}

/// `[[wind.gust]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GustFile {
    /// Start time \[s\].
    pub start_s: f64,
    /// Peak gust velocity, NED \[m/s\].
    pub amplitude_ned_mps: [f64; 3],
    /// Gradient length \[m\] (distance flown to the peak).
    pub length_m: Option<f64>,
    /// Rise time \[s\] (instead of a length).
    pub rise_time_s: Option<f64>,
    /// `full_cosine` (default) or `ramp_and_hold`.
    #[serde(default)]
    pub shape: Option<String>,
}

/// `[wind.turbulence]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurbulenceFile {
    /// `light`, `moderate` or `severe`.
    pub severity: String,
    /// Wingspan for the rotational terms \[m\] (default: the aircraft's reference span).
    pub wingspan_m: Option<f64>,
}

/// `[[command]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandFile {
    /// The channel (module header).
    pub channel: String,
    /// `[time_s, value]` points.
    pub points: Vec<[f64; 2]>,
    /// `linear` (default) or `step`.
    #[serde(default)]
    pub interpolation: Option<String>,
    /// Values replace the initial command instead of adding to it.
    #[serde(default)]
    pub absolute: bool,
}

/// `[[failure]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FailureFile {
    /// When \[s\].
    pub time_s: f64,
    /// What (module header).
    pub kind: String,
    /// Which rotor, surface, sensor or sensor channel.
    pub target: String,
    /// Maximum-speed factor of `motor_degraded` \[-\].
    pub factor: Option<f64>,
    /// Rest position of `*_floating` \[deg\].
    pub rest_deg: Option<f64>,
    /// Offset of `sensor_bias` \[SI unit of the channel\].
    pub offset: Option<f64>,
}

/// `[[criterion]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriterionFile {
    /// Label (default: built from the signal and bounds).
    pub name: Option<String>,
    /// The signal.
    pub signal: String,
    /// Lower bound.
    pub min: Option<f64>,
    /// Upper bound.
    pub max: Option<f64>,
    /// Bound on `|x|`.
    pub max_abs: Option<f64>,
    /// Bound on `|x(t) − x(from_s)|`.
    pub max_deviation: Option<f64>,
    /// Start of the window \[s\].
    #[serde(default)]
    pub from_s: f64,
    /// End of the window \[s\] (default: the end of the run).
    pub to_s: Option<f64>,
}

// ---------------------------------------------------------------------------------------
// The scenario as flown
// ---------------------------------------------------------------------------------------

/// How the run starts.
#[derive(Clone, Debug, PartialEq)]
pub enum Initial {
    /// Trimmed at a condition.
    Trim {
        /// The trim.
        request: TrimRequest,
        /// Heading \[rad\].
        heading_rad: f64,
    },
    /// At rest on the ground, rotors stopped, tilts at their hover values.
    Ground {
        /// Heading \[rad\].
        heading_rad: f64,
    },
}

/// The plant integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Classical fourth-order Runge–Kutta.
    Rk4,
    /// Forward Euler (for comparisons only).
    Euler,
}

/// What a direct actuator channel moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActuatorKind {
    /// Rotor speed \[rev/s\].
    RotorSpeed,
    /// Tilt \[deg in the file, rad in the command\].
    Tilt,
    /// Surface \[deg in the file, rad in the command\].
    Surface,
}

/// A pilot stick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stick {
    /// Roll.
    Roll,
    /// Pitch.
    Pitch,
    /// Yaw.
    Yaw,
    /// Throttle.
    Throttle,
    /// Tilt lever.
    Tilt,
}

/// Where a schedule's value goes.
#[derive(Clone, Debug, PartialEq)]
pub enum CommandTarget {
    /// Direct actuator commands of these model indices.
    Actuator {
        /// Which actuators.
        kind: ActuatorKind,
        /// Model indices.
        indices: Vec<usize>,
        /// Replace (true) or add to (false) the initial command.
        absolute: bool,
    },
    /// A stick.
    Stick(Stick),
    /// An autopilot set-point.
    Autopilot(String),
}

/// One scheduled channel.
#[derive(Clone, Debug, PartialEq)]
pub struct CommandChannel {
    /// The channel as written.
    pub channel: String,
    /// Where it goes.
    pub target: CommandTarget,
    /// Its values.
    pub schedule: Schedule,
}

/// What a failure does.
#[derive(Clone, Debug, PartialEq)]
pub enum FailureAction {
    /// A motor's health.
    Motor(usize, MotorHealth),
    /// A tilt actuator's mode.
    Tilt(usize, fdm_core::actuator::ActuatorMode),
    /// A surface actuator's mode.
    Surface(usize, fdm_core::actuator::ActuatorMode),
    /// A sensor's health.
    Sensor(SensorId, crate::sensors::SensorFault),
    /// A bias on one sensor channel.
    SensorBias(Channel, f64),
}

/// A failure at a time.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// When \[s\].
    pub time_s: f64,
    /// Readable description (`rotor_out rotor1_front_left`).
    pub text: String,
    /// What it does (one entry per actuator for `all`).
    pub actions: Vec<FailureAction>,
}

/// A pass/fail criterion on one signal over a window.
#[derive(Clone, Debug, PartialEq)]
pub struct Criterion {
    /// Label.
    pub name: String,
    /// The signal (a run trajectory column).
    pub signal: String,
    /// Lower bound.
    pub min: Option<f64>,
    /// Upper bound.
    pub max: Option<f64>,
    /// Bound on `|x|`.
    pub max_abs: Option<f64>,
    /// Bound on `|x(t) − x(from_s)|`.
    pub max_deviation: Option<f64>,
    /// Window start \[s\].
    pub from_s: f64,
    /// Window end \[s\].
    pub to_s: f64,
}

/// A checked scenario, ready to fly.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The scenario file.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
    /// The file as parsed.
    pub file: ScenarioFile,
    /// The aircraft.
    pub aircraft: Aircraft,
    /// The aircraft file's text.
    pub aircraft_text: String,
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// Seed.
    pub seed: u64,
    /// Earth, atmosphere and ground.
    pub env: Environment,
    /// Start latitude and longitude \[rad\].
    pub start_lat_lon_rad: (f64, f64),
    /// Initial condition.
    pub initial: Initial,
    /// Plant step \[s\].
    pub plant_step_s: f64,
    /// Plant integrator.
    pub integrator: Integrator,
    /// The stitched plant's table, when the scenario flies one.
    pub stitched: Option<StitchedTable>,
    /// Controller name.
    pub controller_kind: String,
    /// FBW mode (`controller.mode`).
    pub controller_mode: crate::fbw_controller::FbwMode,
    /// Plant steps per controller tick.
    pub controller_steps: u64,
    /// One-tick computation delay.
    pub controller_delay: bool,
    /// The MPC settings (`kind = "mpc"`).
    pub mpc: crate::mpc_settings::MpcSettings,
    /// Plant steps per logged sample.
    pub log_steps: u64,
    /// Log `/forces`.
    pub log_forces: bool,
    /// Log `/tf`, `/pose`.
    pub log_frames: bool,
    /// The wind field (turbulence seeded from [`Self::seed`]).
    pub wind: WindField,
    /// The sensors.
    pub sensors: SensorSuiteConfig,
    /// Command schedules.
    pub commands: Vec<CommandChannel>,
    /// Failures, in time order.
    pub failures: Vec<Failure>,
    /// Criteria.
    pub criteria: Vec<Criterion>,
}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(path, &text)
    }

    /// Checks scenario text that came from `path` (relative aircraft paths are resolved
    /// against it).
    pub fn parse(path: &Path, text: &str) -> Result<Self> {
        let file: ScenarioFile = parse_toml(path, text)?;
        let (aircraft, aircraft_text) = read_aircraft(path, &file)?;
        build(path, text, file, aircraft, aircraft_text)
    }

    /// Checks scenario text that came from `path` with the aircraft file's text given
    /// (nothing is read from disk: for runs on machines that do not hold the files).
    pub fn parse_texts(path: &Path, text: &str, aircraft_text: &str) -> Result<Self> {
        let file: ScenarioFile = parse_toml(path, text)?;
        let aircraft = Aircraft::parse(&resolve(path, &file.aircraft), aircraft_text)?;
        build(path, text, file, aircraft, aircraft_text.to_string())
    }

    /// Checks an edited scenario file and aircraft (`text` and `aircraft_text` are kept
    /// for the log's metadata only).
    pub fn from_parts(
        path: &Path,
        text: &str,
        file: ScenarioFile,
        aircraft: Aircraft,
        aircraft_text: String,
    ) -> Result<Self> {
        build(path, text, file, aircraft, aircraft_text)
    }

    /// The same scenario with another seed (sensor noise, dropouts and turbulence
    /// re-drawn).
    pub fn with_seed(&self, seed: u64) -> Self {
        self.with_seeds(seed, seed)
    }

    /// The same scenario with the sensors (noise, dropouts) seeded by `sensor_seed` and
    /// the turbulence by `wind_seed`.
    pub fn with_seeds(&self, sensor_seed: u64, wind_seed: u64) -> Self {
        let mut s = self.clone();
        s.seed = sensor_seed;
        s.wind = build_wind(&s.path, &s.file.wind, &s.aircraft, wind_seed).unwrap_or(s.wind);
        s
    }

    /// File stem, for output names.
    pub fn stem(&self) -> String {
        self.path
            .file_stem()
            .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned())
    }

    /// Number of plant steps of the run.
    pub fn steps(&self) -> u64 {
        (self.duration_s / self.plant_step_s).round() as u64
    }
}

/// The aircraft file a scenario names, read and built.
fn read_aircraft(path: &Path, f: &ScenarioFile) -> Result<(Aircraft, String)> {
    let aircraft_path = resolve(path, &f.aircraft);
    let aircraft_text = std::fs::read_to_string(&aircraft_path).map_err(|e| {
        Error::config(
            path,
            "aircraft",
            format!("cannot read {}: {e}", aircraft_path.display()),
        )
    })?;
    let aircraft = Aircraft::parse(&aircraft_path, &aircraft_text)?;
    Ok((aircraft, aircraft_text))
}

fn build(
    path: &Path,
    text: &str,
    f: ScenarioFile,
    aircraft: Aircraft,
    aircraft_text: String,
) -> Result<Scenario> {
    let cfg = |key: &str, reason: String| Error::config(path, key, reason);
    if f.name.trim().is_empty() {
        return Err(cfg("name", "must not be empty".into()));
    }
    let duration_s = within(path, "duration_s", f.duration_s, 0.0, MAX_DURATION_S)?;
    if duration_s == 0.0 {
        return Err(cfg("duration_s", "must be positive".into()));
    }

    // Earth.
    let e = &f.earth;
    let lat = within(path, "earth.latitude_deg", e.latitude_deg, -90.0, 90.0)? * DEG;
    let lon = within(path, "earth.longitude_deg", e.longitude_deg, -180.0, 360.0)? * DEG;
    let ground = within(
        path,
        "earth.ground_altitude_m",
        e.ground_altitude_m,
        -500.0,
        9000.0,
    )?;
    let dt_k = within(
        path,
        "earth.temperature_offset_k",
        e.temperature_offset_k,
        -100.0,
        100.0,
    )?;
    let earth = match e.model.as_str() {
        "flat" => EarthModel::Flat(FlatEarth {
            origin: Geodetic {
                latitude_rad: lat,
                longitude_rad: lon,
                altitude_m: 0.0,
            },
            ..FlatEarth::default()
        }),
        "wgs84" => EarthModel::Wgs84(Wgs84::default()),
        other => {
            return Err(cfg(
                "earth.model",
                format!("unknown model {other:?}: expected \"flat\" or \"wgs84\""),
            ))
        }
    };
    let env = Environment {
        earth,
        atmosphere: Us1976 {
            temperature_offset_k: dt_k,
        },
        ground_altitude_m: ground,
    };

    let initial = build_initial(path, &f.initial, ground)?;

    // Rates.
    let h = f.plant.step_s;
    within(path, "plant.step_s", h, 1e-5, 0.1)?;
    let integrator = match f.plant.integrator.as_str() {
        "rk4" => Integrator::Rk4,
        "euler" => Integrator::Euler,
        other => {
            return Err(cfg(
                "plant.integrator",
                format!("unknown integrator {other:?}: expected \"rk4\" or \"euler\""),
            ))
        }
    };
    if h > duration_s {
        return Err(cfg(
            "plant.step_s",
            format!("the step {h} s is longer than the run ({duration_s} s)"),
        ));
    }
    let stitched = stitched_table(path, &f.plant, integrator, &aircraft)?;
    let controller_steps = whole_steps(path, "controller.rate_hz", f.controller.rate_hz, h)?;
    use crate::fbw_controller::FbwMode;
    let controller_mode = match (f.controller.kind.as_str(), f.controller.mode.as_deref()) {
        ("open_loop", None) => FbwMode::Attitude,
        ("open_loop", Some(_)) => {
            return Err(cfg(
                "controller.mode",
                "only the fbw controller has modes".into(),
            ));
        }
        ("fbw", None) => FbwMode::Attitude,
        ("mpc", None) => FbwMode::Attitude,
        ("mpc", Some(_)) => {
            return Err(cfg(
                "controller.mode",
                "only the fbw controller has modes".into(),
            ));
        }
        ("fbw", Some(name)) => FbwMode::parse(name).ok_or_else(|| {
            cfg(
                "controller.mode",
                format!("unknown mode {name:?}: expected \"attitude\", \"rate\" or \"velocity\""),
            )
        })?,
        (other, _) => {
            return Err(cfg(
                "controller.kind",
                format!("unknown controller {other:?}: expected \"open_loop\", \"fbw\" or \"mpc\""),
            ));
        }
    };
    if f.controller.kind == "fbw" {
        // The aircraft's FBW data must build (errors name the aircraft file and key); the
        // velocity mode's schedule is checked here and trimmed when the controller is
        // built for the run (from the nominal aircraft in a campaign).
        if controller_mode == FbwMode::Velocity {
            crate::transition_schedule::velocity_section(&aircraft)?;
        }
        let checked = match controller_mode {
            FbwMode::Velocity => FbwMode::Attitude,
            m => m,
        };
        crate::fbw_controller::FbwController::new(&aircraft, checked, h * controller_steps as f64)?;
    }
    let mut mpc = crate::mpc_settings::MpcSettings::default();
    for (key, given) in [
        ("controller.models", f.controller.models.is_some()),
        ("controller.horizon", f.controller.horizon.is_some()),
        (
            "controller.cruise_speed_mps",
            f.controller.cruise_speed_mps.is_some(),
        ),
    ] {
        if given && f.controller.kind != "mpc" {
            return Err(cfg(key, "only the mpc controller has this setting".into()));
        }
    }
    if let Some(n) = f.controller.models {
        if !(2..=91).contains(&n) {
            return Err(cfg(
                "controller.models",
                format!("must be 2 to 91 models, got {n}"),
            ));
        }
        mpc.models = n;
    }
    if let Some(n) = f.controller.horizon {
        if !(1..=100).contains(&n) {
            return Err(cfg(
                "controller.horizon",
                format!("must be 1 to 100 steps, got {n}"),
            ));
        }
        mpc.horizon = n;
    }
    if let Some(v) = f.controller.cruise_speed_mps {
        mpc.cruise_speed_mps = positive(path, "controller.cruise_speed_mps", v)?;
    }
    mpc.altitude_m = f.initial.altitude_m;
    let log_steps = whole_steps(path, "logging.rate_hz", f.logging.rate_hz, h)?;

    // Sensors (their keys are reported under `sensors.`).
    f.sensors.validate(path).map_err(|e| match e {
        Error::Config { file, key, reason } => Error::Config {
            file,
            key: format!("sensors.{key}"),
            reason,
        },
        other => other,
    })?;

    let wind = build_wind(path, &f.wind, &aircraft, f.seed)?;

    // Commands.
    let mut commands = Vec::new();
    for (k, c) in f.command.iter().enumerate() {
        let key = format!("command[{k}]");
        let target = command_target(path, &key, &c.channel, c.absolute, &aircraft)?;
        let interpolation = match c.interpolation.as_deref() {
            None | Some("linear") => Interpolation::Linear,
            Some("step") => Interpolation::Step,
            Some(other) => {
                return Err(cfg(
                    &format!("{key}.interpolation"),
                    format!("unknown interpolation {other:?}: expected \"linear\" or \"step\""),
                ))
            }
        };
        let schedule = Schedule::new(
            c.points.iter().map(|p| (p[0], p[1])).collect(),
            interpolation,
        )
        .map_err(|e| cfg(&format!("{key}.points"), e.to_string()))?;
        if let Some(&(t, _)) = schedule.points().iter().find(|p| p.0 < 0.0) {
            return Err(cfg(
                &format!("{key}.points"),
                format!("times must not be negative, got {t}"),
            ));
        }
        if commands
            .iter()
            .any(|o: &CommandChannel| o.channel == c.channel)
        {
            return Err(cfg(
                &format!("{key}.channel"),
                format!("channel {:?} is scheduled twice", c.channel),
            ));
        }
        commands.push(CommandChannel {
            channel: c.channel.clone(),
            target,
            schedule,
        });
    }

    // Failures.
    let mut failures = Vec::new();
    for (k, fl) in f.failure.iter().enumerate() {
        let key = format!("failure[{k}]");
        within(path, &format!("{key}.time_s"), fl.time_s, 0.0, duration_s)?;
        failures.push(build_failure(path, &key, fl, &aircraft)?);
    }
    failures.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));

    // Criteria.
    let signals = signal_names(&aircraft);
    let mut criteria = Vec::new();
    for (k, c) in f.criterion.iter().enumerate() {
        let key = format!("criterion[{k}]");
        if !signals.iter().any(|s| s == &c.signal) {
            return Err(cfg(
                &format!("{key}.signal"),
                format!(
                    "unknown signal {:?}; the run's signals are: {}",
                    c.signal,
                    signals.join(", ")
                ),
            ));
        }
        for (name, v) in [
            ("min", c.min),
            ("max", c.max),
            ("max_abs", c.max_abs),
            ("max_deviation", c.max_deviation),
        ] {
            if let Some(v) = v {
                finite(path, &format!("{key}.{name}"), v)?;
            }
        }
        if c.min.is_none() && c.max.is_none() && c.max_abs.is_none() && c.max_deviation.is_none() {
            return Err(cfg(
                &key,
                "needs at least one bound: min, max, max_abs or max_deviation".into(),
            ));
        }
        if let (Some(lo), Some(hi)) = (c.min, c.max) {
            if lo > hi {
                return Err(cfg(
                    &format!("{key}.min"),
                    format!("min {lo} exceeds max {hi}"),
                ));
            }
        }
        let to_s = c.to_s.unwrap_or(duration_s);
        within(path, &format!("{key}.from_s"), c.from_s, 0.0, duration_s)?;
        within(path, &format!("{key}.to_s"), to_s, c.from_s, duration_s)?;
        let name = c.name.clone().unwrap_or_else(|| {
            let mut parts = Vec::new();
            if let Some(v) = c.min {
                parts.push(format!("≥ {v}"));
            }
            if let Some(v) = c.max {
                parts.push(format!("≤ {v}"));
            }
            if let Some(v) = c.max_abs {
                parts.push(format!("|x| ≤ {v}"));
            }
            if let Some(v) = c.max_deviation {
                parts.push(format!("deviation ≤ {v}"));
            }
            format!("{} {}", c.signal, parts.join(", "))
        });
        criteria.push(Criterion {
            name,
            signal: c.signal.clone(),
            min: c.min,
            max: c.max,
            max_abs: c.max_abs,
            max_deviation: c.max_deviation,
            from_s: c.from_s,
            to_s,
        });
    }

    Ok(Scenario {
        path: path.to_path_buf(),
        text: text.to_string(),
        aircraft,
        aircraft_text,
        duration_s,
        seed: f.seed,
        env,
        start_lat_lon_rad: (lat, lon),
        initial,
        plant_step_s: h,
        integrator,
        stitched,
        controller_kind: f.controller.kind.clone(),
        controller_mode,
        controller_steps,
        controller_delay: f.controller.delay,
        mpc,
        log_steps,
        log_forces: f.logging.forces,
        log_frames: f.logging.frames,
        wind,
        sensors: f.sensors.clone(),
        commands,
        failures,
        criteria,
        file: f,
    })
}

/// Plant steps per period of `rate_hz`, which must be a whole number.
fn whole_steps(path: &Path, key: &str, rate_hz: f64, step_s: f64) -> Result<u64> {
    positive(path, key, rate_hz)?;
    let n = 1.0 / (rate_hz * step_s);
    let k = n.round();
    if k < 1.0 || (n - k).abs() > 1e-6 * k {
        return Err(Error::config(
            path,
            key,
            format!(
                "{rate_hz} Hz is not a whole number of plant steps of {step_s} s \
                 (the plant rate {} Hz must be a multiple of it)",
                1.0 / step_s
            ),
        ));
    }
    Ok(k as u64)
}

fn build_initial(path: &Path, i: &InitialFile, ground_m: f64) -> Result<Initial> {
    let heading_rad = within(path, "initial.heading_deg", i.heading_deg, -360.0, 360.0)? * DEG;
    match i.condition.as_str() {
        "ground" => Ok(Initial::Ground { heading_rad }),
        "trim" => {
            let preset = Preset::parse(&i.preset).ok_or_else(|| {
                Error::config(
                    path,
                    "initial.preset",
                    format!(
                        "unknown preset {:?}: expected hover, level, climb or turn",
                        i.preset
                    ),
                )
            })?;
            within(path, "initial.speed_mps", i.speed_mps, 0.0, 200.0)?;
            within(path, "initial.climb_mps", i.climb_mps, -50.0, 50.0)?;
            within(path, "initial.altitude_m", i.altitude_m, -500.0, 20_000.0)?;
            if i.altitude_m < ground_m {
                return Err(Error::config(
                    path,
                    "initial.altitude_m",
                    format!(
                        "the trim altitude {} m is below the ground ({ground_m} m); \
                         use condition = \"ground\" to start on it",
                        i.altitude_m
                    ),
                ));
            }
            let tilt = match i.tilt_deg {
                Some(t) => {
                    TiltSetting::Given(within(path, "initial.tilt_deg", t, -30.0, 120.0)? * DEG)
                }
                None => TiltSetting::Default,
            };
            let mut request = TrimRequest {
                preset,
                speed_mps: i.speed_mps,
                climb_mps: i.climb_mps,
                tilt,
                altitude_m: i.altitude_m,
                ..TrimRequest::default()
            };
            if let Some(b) = i.bank_deg {
                request.bank_rad = Some(within(path, "initial.bank_deg", b, -80.0, 80.0)? * DEG);
            }
            if let Some(r) = i.turn_rate_degps {
                request.turn_rate_radps =
                    Some(within(path, "initial.turn_rate_degps", r, -90.0, 90.0)? * DEG);
            }
            Ok(Initial::Trim {
                request,
                heading_rad,
            })
        }
        other => Err(Error::config(
            path,
            "initial.condition",
            format!("unknown condition {other:?}: expected \"trim\" or \"ground\""),
        )),
    }
}

fn vec3(path: &Path, key: &str, v: &[f64; 3]) -> Result<Vector3<f64>> {
    for (i, x) in v.iter().enumerate() {
        finite(path, &format!("{key}[{i}]"), *x)?;
    }
    Ok(Vector3::from(*v))
}

fn build_wind(path: &Path, w: &WindFile, aircraft: &Aircraft, seed: u64) -> Result<WindField> {
    let mut field = WindField::steady(vec3(path, "wind.steady_ned_mps", &w.steady_ned_mps)?);
    if let Some(s) = &w.shear {
        let w20 = vec3(path, "wind.shear.w20_ned_mps", &s.w20_ned_mps)?;
        field = field.with_shear(WindShear::mil_f_8785c(w20, s.category_c));
    }
    if w.gust.len() > MAX_GUSTS {
        return Err(Error::config(
            path,
            "wind.gust",
            format!("at most {MAX_GUSTS} gusts, got {}", w.gust.len()),
        ));
    }
    for (k, g) in w.gust.iter().enumerate() {
        let key = format!("wind.gust[{k}]");
        let extent = match (g.length_m, g.rise_time_s) {
            (Some(l), None) => GustExtent::Length {
                gradient_length_m: positive(path, &format!("{key}.length_m"), l)?,
            },
            (None, Some(t)) => GustExtent::Duration {
                rise_time_s: positive(path, &format!("{key}.rise_time_s"), t)?,
            },
            _ => {
                return Err(Error::config(
                    path,
                    &key,
                    "give exactly one of length_m and rise_time_s",
                ))
            }
        };
        let shape = match g.shape.as_deref() {
            None | Some("full_cosine") => GustShape::FullCosine,
            Some("ramp_and_hold") => GustShape::RampAndHold,
            Some(other) => {
                return Err(Error::config(
                    path,
                    format!("{key}.shape"),
                    format!(
                        "unknown shape {other:?}: expected \"full_cosine\" or \"ramp_and_hold\""
                    ),
                ))
            }
        };
        let gust = DiscreteGust {
            start_time_s: within(
                path,
                &format!("{key}.start_s"),
                g.start_s,
                0.0,
                MAX_DURATION_S,
            )?,
            extent,
            amplitude_ned_mps: vec3(
                path,
                &format!("{key}.amplitude_ned_mps"),
                &g.amplitude_ned_mps,
            )?,
            shape,
        };
        // The slot count was checked above.
        let _ = field.add_gust(gust);
    }
    if let Some(t) = &w.turbulence {
        let severity = match t.severity.as_str() {
            "light" => TurbulenceSeverity::Light,
            "moderate" => TurbulenceSeverity::Moderate,
            "severe" => TurbulenceSeverity::Severe,
            other => {
                return Err(Error::config(
                    path,
                    "wind.turbulence.severity",
                    format!("unknown severity {other:?}: expected light, moderate or severe"),
                ))
            }
        };
        let span = match t.wingspan_m {
            Some(b) => positive(path, "wind.turbulence.wingspan_m", b)?,
            None => aircraft.model.aero.span_m,
        };
        field = field.with_turbulence(DrydenTurbulence::new(
            DrydenParams::mil_f_8785c(severity, span),
            seed,
        ));
    }
    Ok(field)
}

/// Model indices named by `target` among `names` (a name, a 1-based number or `all`).
fn resolve_indices(
    path: &Path,
    key: &str,
    what: &str,
    target: &str,
    names: &[&str],
    all: &[usize],
) -> Result<Vec<usize>> {
    if target == "all" {
        if all.is_empty() {
            return Err(Error::config(
                path,
                key,
                format!("the aircraft has no {what} that \"all\" could name"),
            ));
        }
        return Ok(all.to_vec());
    }
    if let Some(i) = names.iter().position(|n| *n == target) {
        return Ok(vec![i]);
    }
    if let Ok(k) = target.parse::<usize>() {
        if (1..=names.len()).contains(&k) {
            return Ok(vec![k - 1]);
        }
        return Err(Error::config(
            path,
            key,
            format!(
                "{what} {k} does not exist: the aircraft has {what}s 1 … {}",
                names.len()
            ),
        ));
    }
    Err(Error::config(
        path,
        key,
        format!(
            "unknown {what} {target:?}; the aircraft's {what}s are: {} (or a number, or all)",
            names.join(", ")
        ),
    ))
}

fn rotor_indices(
    path: &Path,
    key: &str,
    target: &str,
    a: &Aircraft,
    tilting_only: bool,
) -> Result<Vec<usize>> {
    let names = a.rotor_names();
    let all: Vec<usize> = (0..names.len().min(MAX_ROTORS))
        .filter(|&i| !tilting_only || !a.rotors[i].fixed_tilt)
        .collect();
    resolve_indices(path, key, "rotor", target, &names, &all)
}

fn surface_indices(path: &Path, key: &str, target: &str, a: &Aircraft) -> Result<Vec<usize>> {
    let names: Vec<&str> = a.surface_names.iter().map(String::as_str).collect();
    let all: Vec<usize> = (0..names.len()).collect();
    resolve_indices(path, key, "surface", target, &names, &all)
}

fn command_target(
    path: &Path,
    key: &str,
    channel: &str,
    absolute: bool,
    a: &Aircraft,
) -> Result<CommandTarget> {
    let ckey = format!("{key}.channel");
    let (group, target) = channel.split_once('.').ok_or_else(|| {
        Error::config(
            path,
            &ckey,
            format!(
                "{channel:?} is not <group>.<target>; groups: rotor_speed_revps, tilt_deg, \
                 surface_deg, pilot, autopilot"
            ),
        )
    })?;
    let actuator = |kind, indices| CommandTarget::Actuator {
        kind,
        indices,
        absolute,
    };
    Ok(match group {
        "rotor_speed_revps" => actuator(
            ActuatorKind::RotorSpeed,
            rotor_indices(path, &ckey, target, a, false)?,
        ),
        "tilt_deg" => actuator(
            ActuatorKind::Tilt,
            rotor_indices(path, &ckey, target, a, true)?,
        ),
        "surface_deg" => actuator(
            ActuatorKind::Surface,
            surface_indices(path, &ckey, target, a)?,
        ),
        "pilot" => CommandTarget::Stick(match target {
            "roll" => Stick::Roll,
            "pitch" => Stick::Pitch,
            "yaw" => Stick::Yaw,
            "throttle" => Stick::Throttle,
            "tilt" => Stick::Tilt,
            other => {
                return Err(Error::config(
                    path,
                    &ckey,
                    format!("unknown stick {other:?}: expected roll, pitch, yaw, throttle or tilt"),
                ))
            }
        }),
        "autopilot" if !target.is_empty() => CommandTarget::Autopilot(target.to_string()),
        other => {
            return Err(Error::config(
                path,
                &ckey,
                format!(
                    "unknown channel group {other:?}; groups: rotor_speed_revps, tilt_deg, \
                     surface_deg, pilot, autopilot"
                ),
            ))
        }
    })
}

fn sensor_id(path: &Path, key: &str, target: &str) -> Result<SensorId> {
    Ok(match target {
        "imu" => SensorId::Imu,
        "pitot" => SensorId::Pitot,
        "barometer" => SensorId::Barometer,
        "alpha_vane" => SensorId::AlphaVane,
        "gps" => SensorId::Gps,
        other => {
            return Err(Error::config(
                path,
                key,
                format!(
                    "unknown sensor {other:?}: expected imu, pitot, barometer, alpha_vane or gps"
                ),
            ))
        }
    })
}

/// Sensor channel names of `sensor_bias` (module header).
pub const SENSOR_CHANNELS: [(&str, Channel); 18] = [
    ("rate_x", Channel::RateX),
    ("rate_y", Channel::RateY),
    ("rate_z", Channel::RateZ),
    ("specific_force_x", Channel::SpecificForceX),
    ("specific_force_y", Channel::SpecificForceY),
    ("specific_force_z", Channel::SpecificForceZ),
    ("roll", Channel::Roll),
    ("pitch", Channel::Pitch),
    ("yaw", Channel::Yaw),
    ("airspeed", Channel::Airspeed),
    ("baro_altitude", Channel::BaroAltitude),
    ("alpha", Channel::Alpha),
    ("position_north", Channel::PositionNorth),
    ("position_east", Channel::PositionEast),
    ("position_down", Channel::PositionDown),
    ("velocity_north", Channel::VelocityNorth),
    ("velocity_east", Channel::VelocityEast),
    ("velocity_down", Channel::VelocityDown),
];

fn build_failure(path: &Path, key: &str, f: &FailureFile, a: &Aircraft) -> Result<Failure> {
    use crate::sensors::SensorFault;
    let tkey = format!("{key}.target");
    let need = |name: &str, v: Option<f64>| {
        v.ok_or_else(|| Error::config(path, key, format!("kind {:?} needs {name}", f.kind)))
    };
    let unused = |name: &str, v: Option<f64>| -> Result<()> {
        if v.is_some() {
            Err(Error::config(
                path,
                format!("{key}.{name}"),
                format!("not used by kind {:?}", f.kind),
            ))
        } else {
            Ok(())
        }
    };
    let actions: Vec<FailureAction> = match f.kind.as_str() {
        "rotor_out" => {
            unused("factor", f.factor)?;
            rotor_indices(path, &tkey, &f.target, a, false)?
                .into_iter()
                .map(|i| FailureAction::Motor(i, MotorHealth::Failed))
                .collect()
        }
        "motor_degraded" => {
            let factor = within(
                path,
                &format!("{key}.factor"),
                need("factor", f.factor)?,
                0.0,
                1.0,
            )?;
            rotor_indices(path, &tkey, &f.target, a, false)?
                .into_iter()
                .map(|i| {
                    FailureAction::Motor(
                        i,
                        MotorHealth::Degraded {
                            max_speed_factor: factor,
                        },
                    )
                })
                .collect()
        }
        "tilt_stuck" | "tilt_floating" => {
            let mode = actuator_mode(path, key, f)?;
            rotor_indices(path, &tkey, &f.target, a, true)?
                .into_iter()
                .map(|i| FailureAction::Tilt(i, mode))
                .collect()
        }
        "surface_stuck" | "surface_floating" => {
            let mode = actuator_mode(path, key, f)?;
            surface_indices(path, &tkey, &f.target, a)?
                .into_iter()
                .map(|i| FailureAction::Surface(i, mode))
                .collect()
        }
        "sensor_dropout" | "sensor_stuck" | "sensor_restore" => {
            let fault = match f.kind.as_str() {
                "sensor_dropout" => SensorFault::Dropout,
                "sensor_stuck" => SensorFault::Stuck,
                _ => SensorFault::None,
            };
            vec![FailureAction::Sensor(
                sensor_id(path, &tkey, &f.target)?,
                fault,
            )]
        }
        "sensor_bias" => {
            let offset = finite(path, &format!("{key}.offset"), need("offset", f.offset)?)?;
            let channel = SENSOR_CHANNELS
                .iter()
                .find(|(n, _)| *n == f.target)
                .map(|(_, c)| *c)
                .ok_or_else(|| {
                    let names: Vec<&str> = SENSOR_CHANNELS.iter().map(|(n, _)| *n).collect();
                    Error::config(
                        path,
                        &tkey,
                        format!(
                            "unknown sensor channel {:?}; channels: {}",
                            f.target,
                            names.join(", ")
                        ),
                    )
                })?;
            vec![FailureAction::SensorBias(channel, offset)]
        }
        other => {
            return Err(Error::config(
                path,
                format!("{key}.kind"),
                format!(
                    "unknown failure {other:?}: expected rotor_out, motor_degraded, tilt_stuck, \
                     tilt_floating, surface_stuck, surface_floating, sensor_dropout, \
                     sensor_stuck, sensor_restore or sensor_bias"
                ),
            ))
        }
    };
    Ok(Failure {
        time_s: f.time_s,
        text: format!("{} {}", f.kind, f.target),
        actions,
    })
}

fn actuator_mode(
    path: &Path,
    key: &str,
    f: &FailureFile,
) -> Result<fdm_core::actuator::ActuatorMode> {
    use fdm_core::actuator::ActuatorMode;
    if f.kind.ends_with("_floating") {
        let rest = f
            .rest_deg
            .ok_or_else(|| Error::config(path, key, format!("kind {:?} needs rest_deg", f.kind)))?;
        Ok(ActuatorMode::Floating {
            rest_position: finite(path, &format!("{key}.rest_deg"), rest)? * DEG,
        })
    } else {
        if f.rest_deg.is_some() {
            return Err(Error::config(
                path,
                format!("{key}.rest_deg"),
                format!("not used by kind {:?}", f.kind),
            ));
        }
        Ok(ActuatorMode::Stuck)
    }
}

/// The `[plant]` table of a stitched plant, loaded and checked against the aircraft
/// (states, inputs, and axes among airspeed, altitude and `tilt_deg`).
fn stitched_table(
    path: &Path,
    plant: &PlantFile,
    integrator: Integrator,
    aircraft: &Aircraft,
) -> Result<Option<StitchedTable>> {
    let cfg = |key: &str, reason: String| Error::config(path, key, reason);
    match (plant.model.as_str(), &plant.table) {
        ("nonlinear", None) => Ok(None),
        ("nonlinear", Some(_)) => Err(cfg(
            "plant.table",
            "a table is only used with model = \"stitched\"".into(),
        )),
        ("stitched", None) => Err(cfg(
            "plant.table",
            "model = \"stitched\" needs a table (tiltsim stitch build)".into(),
        )),
        ("stitched", Some(t)) => {
            if integrator != Integrator::Rk4 {
                return Err(cfg(
                    "plant.integrator",
                    "the stitched plant integrates with \"rk4\"".into(),
                ));
            }
            let tp = crate::config_file::resolve(path, t);
            let bytes =
                crate::stitch_file::load(&tp).map_err(|e| cfg("plant.table", e.to_string()))?;
            let table = fdm_core::stitch_table::Table::parse(&bytes)
                .map_err(|e| cfg("plant.table", e.to_string()))?;
            let map = crate::stitch_states::state_map(aircraft);
            let names =
                |v: &[(String, String)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
            crate::stitch_file::check_names(
                &tp,
                &table,
                &names(&map.state_names),
                &names(&map.input_names),
                None,
            )
            .map_err(|e| {
                cfg(
                    "plant.table",
                    format!("{e} (rebuild it for this aircraft with `tiltsim stitch build`)"),
                )
            })?;
            let mut tilt_axis = None;
            for a in 0..table.n_axes() {
                let Some(ax) = table.axis(a) else { continue };
                match (ax.kind, ax.name) {
                    (fdm_core::stitch_table::AxisKind::External, "tilt_deg") => tilt_axis = Some(a),
                    (fdm_core::stitch_table::AxisKind::External, n) => {
                        return Err(cfg(
                            "plant.table",
                            format!(
                                "{}: scheduling axis {n:?} is not airspeed, altitude or tilt_deg",
                                tp.display()
                            ),
                        ))
                    }
                    _ => {}
                }
            }
            Ok(Some(StitchedTable {
                path: tp,
                bytes,
                tilt_axis,
            }))
        }
        (other, _) => Err(cfg(
            "plant.model",
            format!("unknown plant model {other:?}: expected \"nonlinear\" or \"stitched\""),
        )),
    }
}
