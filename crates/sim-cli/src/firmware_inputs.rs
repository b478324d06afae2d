//! The inputs of a processor-in-the-loop check (`tiltsim firmware-inputs`): a scenario
//! flown in SIL with the FBW, its first seconds recorded, and the FBW's parameters.
//!
//! - `params.tspb`: the [`fbw::parameter_block`] of the scenario's aircraft in its FBW mode
//!   at its controller period, the block a flight computer loads at start-up;
//! - `flight.tsfr`: the [`fbw::flight_record`] of the flight: the engagement and every
//!   controller step's sensors, pilot inputs and the SIL FBW's commands;
//! - `model.tsmb`: the [`fdm_core::model_block`] of the scenario's aircraft model and
//!   environment, `model-points.bin`: [`MODEL_POINTS`] evaluation points of the model
//!   (the scenario's initial state and commands, then random departures from them:
//!   attitude, velocity, rates, rotor speeds, tilts, surfaces, commands and wind), and
//!   `model-rates.bin`: the host's state derivative `TiltRotor::rate` at each point
//!   (f64 LE), which the flight computer's evaluation of the model must reproduce
//!   (`firmware/src/model.rs`, `scripts/run-firmware-pil`).
//!
//! A flight computer that replays the record through the block's cascade must give the
//! recorded commands (exactly in the simulator's double precision; within the rounding
//! of single precision on an f32 build: `scripts/run-firmware-pil`).
use crate::error::{Error, Result};
use crate::fbw_controller::{cascade_params, FbwController};
use crate::scenario_file::Scenario;
use crate::sil_run::initial_point;
use crate::sil_run::{run, RunOptions};
use clap::Args;
use fbw::parameter_block::{self, FlightParameters};
use fdm_core::model_block;
use fdm_core::quaternion::{EulerAngles, Quaternion};
use fdm_core::tiltrotor::{AircraftState, Commands, Faults};
use fdm_core::Vector3;
use std::path::{Path, PathBuf};

/// `tiltsim firmware-inputs`.
#[derive(Debug, Args, Clone)]
pub struct FirmwareInputsArgs {
    /// Scenario flown with the FBW (`[controller] kind = "fbw"`).
    pub scenario: PathBuf,
    /// Seconds recorded from the start (at most the scenario's duration).
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// Output directory.
    #[arg(long, default_value = "out/firmware")]
    pub out: PathBuf,
}

/// The block and the record of a scenario's first `duration_s` seconds.
pub struct FirmwareInputs {
    /// The parameter block.
    pub block: Vec<u8>,
    /// The flight record.
    pub record: Vec<u8>,
    /// Controller steps recorded.
    pub steps: u32,
}

/// What a flight-computer run of `s` needs: the scenario cut to `duration_s` (at most its
/// duration) and the parameter block of its FBW at its controller period. Refuses a
/// scenario not flown by the FBW, and a duration that is not positive.
pub fn flight_setup(s: &Scenario, duration_s: f64) -> Result<(Scenario, Vec<u8>)> {
    if s.controller_kind != "fbw" {
        return Err(Error::config(
            &s.path,
            "controller.kind",
            format!(
                "{:?}: the firmware flies the FBW (\"fbw\")",
                s.controller_kind
            ),
        ));
    }
    if duration_s.is_nan() || duration_s <= 0.0 {
        return Err(Error::Run(format!(
            "--duration {duration_s}: must be > 0 s"
        )));
    }
    let params = FlightParameters {
        cascade: cascade_params(&s.aircraft, s.controller_mode)?,
        dt_s: s.plant_step_s * s.controller_steps as f64,
    };
    let mut block = vec![0; parameter_block::block_bytes()];
    parameter_block::write(&params, &mut block)
        .map_err(|e| Error::Run(format!("parameter block: {e}")))?;
    let mut short = s.clone();
    short.duration_s = duration_s.min(s.duration_s);
    Ok((short, block))
}

/// Flies `s` for `duration_s` (at most its duration) and records it (module header).
pub fn record(s: &Scenario, duration_s: f64) -> Result<FirmwareInputs> {
    let (short, block) = flight_setup(s, duration_s)?;
    let period_s = s.plant_step_s * s.controller_steps as f64;
    let mut controller = FbwController::new(&s.aircraft, s.controller_mode, period_s)?;
    controller.record();
    run(&short, &mut controller, &RunOptions::default())?;
    let record = controller.recording();
    let steps = fbw::flight_record::read_header(&record)
        .map_err(|e| Error::Run(format!("flight record: {e}")))?;
    Ok(FirmwareInputs {
        block,
        record,
        steps,
    })
}

/// Evaluation points of the model written by `tiltsim firmware-inputs`.
pub const MODEL_POINTS: u64 = 200;

/// The model block of `s` (aircraft model and environment), its evaluation points
/// (module header; point 0 is the initial state, the others draw from
/// `fdm_core::random::stream(s.seed, k)`) and the host's derivative at each, all as bytes.
pub fn model_inputs(s: &Scenario, points: u64) -> Result<(Vec<u8>, Vec<u8>, Vec<u8>)> {
    let m = &s.aircraft.model;
    let mut block = vec![0; model_block::block_bytes(m, &s.env)];
    model_block::write(m, &s.env, &mut block)
        .map_err(|e| Error::Run(format!("model block: {e}")))?;
    let (x0, cmd0) = initial_point(s)?;
    let mut point_bytes = Vec::new();
    let mut rate_bytes = Vec::new();
    for k in 0..points {
        let (x, cmd, wind) = if k == 0 {
            (x0, cmd0, Vector3::zeros())
        } else {
            model_point(&x0, &cmd0, &mut fdm_core::random::stream(s.seed, k))
        };
        let packed = x.to_vector();
        let mut b = [0; model_block::POINT_BYTES];
        model_block::write_point(&packed, &cmd, &wind, &mut b)
            .map_err(|e| Error::Run(format!("model point: {e}")))?;
        point_bytes.extend_from_slice(&b);
        let rate = m.rate(&s.env, &packed, &cmd, &Faults::default(), &wind);
        for v in rate.iter() {
            rate_bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    Ok((block, point_bytes, rate_bytes))
}

/// A random departure from the initial point: ±0.4 rad of attitude, ±8 m/s of body
/// velocity, ±1 rad/s of rates, rotor speeds ×(0.6 … 1.2), tilts and surfaces ±0.3 rad
/// (states and commands apart, so the actuators move), wind ±5 m/s.
fn model_point(
    x0: &AircraftState,
    cmd0: &Commands,
    g: &mut fdm_core::random::Pcg32,
) -> (AircraftState, Commands, Vector3<f64>) {
    let mut u = |half: f64| half * (2.0 * g.uniform() - 1.0);
    let mut x = *x0;
    let turn = Quaternion::from_euler(&EulerAngles {
        roll_rad: u(0.4),
        pitch_rad: u(0.4),
        yaw_rad: u(0.4),
    });
    x.body.q_eb = x0.body.q_eb.mul(&turn).normalized();
    let v = Vector3::new(u(8.0), u(8.0), u(8.0));
    x.body.v_b_mps += v;
    x.body.omega_b_radps += Vector3::new(u(1.0), u(1.0), u(1.0));
    let mut cmd = *cmd0;
    for i in 0..x.rotor_speed_revps.len() {
        x.rotor_speed_revps[i] *= 0.9 + u(0.3);
        cmd.rotor_speed_revps[i] *= 0.9 + u(0.3);
        x.tilt_rad[i] += u(0.3);
        cmd.tilt_rad[i] += u(0.3);
    }
    for i in 0..x.surface_rad.len() {
        x.surface_rad[i] += u(0.3);
        cmd.surface_rad[i] += u(0.3);
    }
    let wind = Vector3::new(u(5.0), u(5.0), u(5.0));
    (x, cmd, wind)
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    // Written beside and renamed: a reader never sees half a file.
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// Runs `tiltsim firmware-inputs`.
pub fn firmware_inputs_command(args: FirmwareInputsArgs) -> Result<bool> {
    let s = Scenario::load(&args.scenario)?;
    let inputs = record(&s, args.duration)?;
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(&args.out, e))?;
    let block_path = args.out.join("params.tspb");
    let record_path = args.out.join("flight.tsfr");
    write_file(&block_path, &inputs.block)?;
    write_file(&record_path, &inputs.record)?;
    println!(
        "{}: {} bytes, parameter layout v{}",
        block_path.display(),
        inputs.block.len(),
        fbw::PARAMETER_LAYOUT_VERSION
    );
    println!(
        "{}: {} controller steps ({:.2} s), {} bytes",
        record_path.display(),
        inputs.steps,
        f64::from(inputs.steps) * s.plant_step_s * s.controller_steps as f64,
        inputs.record.len()
    );
    let (model, points, rates) = model_inputs(&s, MODEL_POINTS)?;
    let model_path = args.out.join("model.tsmb");
    write_file(&model_path, &model)?;
    write_file(&args.out.join("model-points.bin"), &points)?;
    write_file(&args.out.join("model-rates.bin"), &rates)?;
    println!(
        "{}: {} bytes, model layout v{}; {MODEL_POINTS} evaluation points and the host's derivatives in model-points.bin, model-rates.bin",
        model_path.display(),
        model.len(),
        model_block::MODEL_LAYOUT_VERSION
    );
    Ok(true)
}
