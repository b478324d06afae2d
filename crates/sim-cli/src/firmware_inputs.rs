//! The inputs of a processor-in-the-loop check (`tiltsim firmware-inputs`): a scenario
//! flown in SIL with the FBW, its first seconds recorded, and the FBW's parameters.
//!
//! - `params.tspb`: the [`fbw::parameter_block`] of the scenario's aircraft in its FBW mode
//!   at its controller period, the block a flight computer loads at start-up;
//! - `flight.tsfr`: the [`fbw::flight_record`] of the flight: the engagement and every
//!   controller step's sensors, pilot inputs and the SIL FBW's commands.
//!
//! A flight computer that replays the record through the block's cascade must give the
//! recorded commands (exactly in the simulator's double precision; within the rounding
//! of single precision on an f32 build: `scripts/run-firmware-pil`).
use crate::error::{Error, Result};
use crate::fbw_controller::{cascade_params, FbwController};
use crate::scenario_file::Scenario;
use crate::sil_run::{run, RunOptions};
use clap::Args;
use fbw::parameter_block::{self, FlightParameters};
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
    Ok(true)
}
