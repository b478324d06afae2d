//! The `tiltsim trim`, `tiltsim linearize` and `tiltsim envelope` subcommands: argument
//! parsing (clap) and the runs, so that the binary only dispatches.
//!
//! Exit status (through the binary): 0 on success, 1 when a trim fails (the reason on
//! stderr, the best point on stdout), 2 for bad input (aircraft file, option values).
use crate::aircraft_file::Aircraft;
use crate::envelope::{envelope, parse_range, EnvelopeSpec};
use crate::error::{Error, Result};
use crate::linear_model::LinearModel;
use crate::output::write_atomic;
use crate::trim_presets::{Preset, TiltSetting, TrimRequest, DEFAULT_MAX_PITCH_RAD};
use crate::trim_report::{
    diagnose, failure_reason, format_linear_model, format_trim, linear_model_json, trim,
};
use clap::{Args, Subcommand};
use std::path::PathBuf;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The trim subcommands.
#[derive(Debug, Subcommand)]
pub enum TrimCommand {
    /// Trim an aircraft at a flight condition and print the trimmed state and inputs.
    Trim(Box<TrimArgs>),
    /// Trim, then linearize: A, B (C, D) with names and units, and the modes.
    Linearize(Box<LinearizeArgs>),
    /// Level-flight envelope over airspeed × tilt: CSV data and an SVG/PNG chart.
    Envelope(Box<EnvelopeArgs>),
}

/// The flight condition options shared by `trim` and `linearize`.
#[derive(Debug, Args, Clone)]
pub struct TrimOptions {
    /// Aircraft definition file (TOML, see assets/aircraft).
    pub aircraft: PathBuf,
    /// Preset: hover, climb (vertical with --speed 0, else steady), level, turn.
    #[arg(long, default_value = "hover", value_parser = ["hover", "climb", "level", "turn"])]
    pub preset: String,
    /// True airspeed [m/s].
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub speed: f64,
    /// Climb rate [m/s], positive up.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub climb: f64,
    /// Vertical acceleration of a vertical climb [m/s²], positive up.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub accel: f64,
    /// Tilt of the tilting rotors \[deg\], or "free" (an unknown).
    #[arg(long = "tilt-deg")]
    pub tilt_deg: Option<String>,
    /// Turn rate [deg/s] (turn preset).
    #[arg(long = "turn-rate", allow_negative_numbers = true)]
    pub turn_rate: Option<f64>,
    /// Bank angle \[deg\] (turn preset, instead of --turn-rate).
    #[arg(long = "bank-deg", allow_negative_numbers = true)]
    pub bank_deg: Option<f64>,
    /// Altitude \[m\].
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub altitude: f64,
    /// Failed rotor, numbered from 1 as in `tiltsim aircraft` (repeatable); held stopped.
    #[arg(long = "fail-rotor", num_args = 1..)]
    pub fail_rotor: Vec<usize>,
    /// Pitch limit of forward-flight presets \[deg\].
    #[arg(long = "max-pitch-deg", default_value_t = DEFAULT_MAX_PITCH_RAD / DEG)]
    pub max_pitch_deg: f64,
}

/// `tiltsim trim` arguments.
#[derive(Debug, Args)]
pub struct TrimArgs {
    /// Flight condition.
    #[command(flatten)]
    pub options: TrimOptions,
}

/// `tiltsim linearize` arguments.
#[derive(Debug, Args)]
pub struct LinearizeArgs {
    /// Flight condition.
    #[command(flatten)]
    pub options: TrimOptions,
    /// States to keep, comma separated (default: the 12 rigid-body states), e.g.
    /// u,w,q,theta or rotor_speed\[0\].
    #[arg(long, value_delimiter = ',')]
    pub states: Vec<String>,
    /// Inputs to keep (default: every rotor speed, tilt and surface command), e.g.
    /// rotor_speed_cmd\[0\],surface_cmd\[2\].
    #[arg(long, value_delimiter = ',')]
    pub inputs: Vec<String>,
    /// Outputs for C and D (airspeed, alpha, beta, altitude, climb_rate, load_factor_x,
    /// load_factor_y, load_factor_z, roll, pitch, yaw, p, q, r).
    #[arg(long, value_delimiter = ',')]
    pub outputs: Vec<String>,
    /// Also write the model and its modes as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// `tiltsim envelope` arguments.
#[derive(Debug, Args)]
pub struct EnvelopeArgs {
    /// Aircraft definition file.
    pub aircraft: PathBuf,
    /// Airspeeds start:stop:step [m/s].
    #[arg(long, default_value = "0:30:1")]
    pub speeds: String,
    /// Tilts start:stop:step \[deg\].
    #[arg(long, default_value = "0:90:5")]
    pub tilts: String,
    /// Altitude \[m\].
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub altitude: f64,
    /// Pitch limit \[deg\].
    #[arg(long = "max-pitch-deg", default_value_t = DEFAULT_MAX_PITCH_RAD / DEG)]
    pub max_pitch_deg: f64,
    /// Output directory for envelope.csv, envelope_speeds.csv, envelope.svg, envelope.png.
    #[arg(long, default_value = "out/envelope")]
    pub out: PathBuf,
}

fn bad(option: &str, reason: impl Into<String>) -> Error {
    Error::config(&PathBuf::from("<command line>"), option, reason)
}

impl TrimOptions {
    /// The trim request these options describe (errors name the option).
    pub fn request(&self) -> Result<TrimRequest> {
        let preset = Preset::parse(&self.preset)
            .ok_or_else(|| bad("--preset", format!("unknown preset {:?}", self.preset)))?;
        let tilt = match self.tilt_deg.as_deref() {
            None => TiltSetting::Default,
            Some("free") => TiltSetting::Free,
            Some(t) => TiltSetting::Given(
                t.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        bad(
                            "--tilt-deg",
                            format!("expected degrees or \"free\", got {t:?}"),
                        )
                    })?
                    * DEG,
            ),
        };
        let failed = self
            .fail_rotor
            .iter()
            .map(|&n| {
                if n == 0 {
                    Err(bad("--fail-rotor", "rotors are numbered from 1"))
                } else {
                    Ok(n - 1)
                }
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(TrimRequest {
            preset,
            speed_mps: self.speed,
            climb_mps: self.climb,
            vertical_accel_mps2: self.accel,
            tilt,
            turn_rate_radps: self.turn_rate.map(|r| r * DEG),
            bank_rad: self.bank_deg.map(|b| b * DEG),
            altitude_m: self.altitude,
            failed_rotors: failed,
            max_pitch_rad: self.max_pitch_deg * DEG,
            ..TrimRequest::default()
        })
    }
}

/// Loads an aircraft file; a file that cannot be read is bad input (exit 2) here.
fn load_aircraft(path: &std::path::Path) -> Result<Aircraft> {
    Aircraft::load(path).map_err(|e| match e {
        Error::Io { path, source } => Error::config(
            &path,
            "",
            format!("cannot read the aircraft file: {source}"),
        ),
        e => e,
    })
}

fn report_failure(a: &Aircraft, o: &crate::trim_report::TrimOutcome) {
    eprintln!("tiltsim: trim failed: {}", failure_reason(o));
    for d in diagnose(a, o) {
        eprintln!("tiltsim:   {d}");
    }
}

/// Runs a trim subcommand; `Ok(false)` when a trim failed (exit 1).
pub fn run(cmd: TrimCommand) -> Result<bool> {
    match cmd {
        TrimCommand::Trim(args) => {
            let req = args.options.request()?;
            let a = load_aircraft(&args.options.aircraft)?;
            let o = trim(&a, &req)?;
            print!("{}", format_trim(&a, &o));
            if !o.converged() {
                report_failure(&a, &o);
            }
            Ok(o.converged())
        }
        TrimCommand::Linearize(args) => {
            let req = args.options.request()?;
            let a = load_aircraft(&args.options.aircraft)?;
            let o = trim(&a, &req)?;
            if !o.converged() {
                print!("{}", format_trim(&a, &o));
                report_failure(&a, &o);
                return Ok(false);
            }
            let lm = LinearModel::build(
                &a.model,
                &o.problem.env,
                &o.operating_point(),
                &args.states,
                &args.inputs,
                &args.outputs,
            )
            .map_err(|e| match e {
                Error::Run(reason) => bad("--states/--inputs/--outputs", reason),
                e => e,
            })?;
            let modes = lm.modes()?;
            print!("{}", format_trim(&a, &o));
            println!();
            print!("{}", format_linear_model(&lm, &modes));
            if let Some(path) = &args.json {
                let v = linear_model_json(&lm, &modes, &o);
                let text = serde_json::to_string_pretty(&v)
                    .map_err(|e| Error::Run(format!("JSON: {e}")))?;
                write_atomic(path, text.as_bytes())?;
                println!("\nwrote {}", path.display());
            }
            Ok(true)
        }
        TrimCommand::Envelope(args) => {
            let speeds = parse_range("--speeds", &args.speeds)?;
            let tilts: Vec<f64> = parse_range("--tilts", &args.tilts)?
                .into_iter()
                .map(|t| t * DEG)
                .collect();
            if speeds.iter().any(|v| *v < 0.0) {
                return Err(bad("--speeds", "airspeeds must not be negative"));
            }
            if !(args.max_pitch_deg > 0.0 && args.max_pitch_deg < 86.0) {
                return Err(bad("--max-pitch-deg", "must be within 0 … 86°"));
            }
            let a = load_aircraft(&args.aircraft)?;
            let spec = EnvelopeSpec {
                speeds_mps: speeds,
                tilts_rad: tilts,
                altitude_m: args.altitude,
                max_pitch_rad: args.max_pitch_deg * DEG,
            };
            let env = envelope(&a, &spec)?;
            print!("{}", env.summary());
            for p in env.write(&args.out)? {
                println!("wrote {}", p.display());
            }
            Ok(true)
        }
    }
}
