//! `tiltsim stitch`: stitched-model tables (METHODS §4).
//!
//! - `tiltsim stitch synth --out xv15.tss [--seed S --states 91 --inputs 11 --axes 4]`:
//!   the synthetic XV-15-size set ([`crate::stitch_synth`]);
//! - `tiltsim stitch build <aircraft.toml> --out t.tss --speeds 0,5,10 --tilts 90
//!   --altitudes 0`: trims and linearizes the aircraft over the grid
//!   ([`crate::stitch_build`]);
//! - `tiltsim stitch info <t.tss>`: checks a table and prints its header.
use crate::aircraft_file::Aircraft;
use crate::error::{Error, Result};
use crate::stitch_build::{build, BuildSpec};
use crate::stitch_file::load;
use crate::stitch_synth::{synth, SynthSpec};
use clap::{Args, Subcommand};
use fdm_core::stitch_table::Table;
use std::path::PathBuf;
use std::time::Instant;

/// The `stitch` subcommands.
#[derive(Debug, Subcommand)]
pub enum StitchCommand {
    /// Generate the synthetic XV-15-size table set from a seed.
    Synth(SynthArgs),
    /// Build a table from an aircraft by trimming and linearizing over a grid.
    Build(BuildArgs),
    /// Check a table file and print its header.
    Info {
        /// Table file.
        file: PathBuf,
    },
}

/// Options of `tiltsim stitch synth`.
#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Output table file.
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of the couplings.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// States (at least 9).
    #[arg(long, default_value_t = 91)]
    pub states: usize,
    /// Inputs.
    #[arg(long, default_value_t = 11)]
    pub inputs: usize,
    /// Scheduling parameters (1 to 4).
    #[arg(long, default_value_t = 4)]
    pub axes: usize,
}

/// Options of `tiltsim stitch build`.
#[derive(Debug, Args)]
pub struct BuildArgs {
    /// Aircraft file.
    pub aircraft: PathBuf,
    /// Output table file.
    #[arg(long)]
    pub out: PathBuf,
    /// Airspeeds [m/s], comma-separated, increasing.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0,5,10,15,20,25,30,35,40"
    )]
    pub speeds: Vec<f64>,
    /// Tilts \[deg\], comma-separated, increasing.
    #[arg(long, value_delimiter = ',', default_value = "0,45,90")]
    pub tilts: Vec<f64>,
    /// Altitudes \[m\], comma-separated, increasing.
    #[arg(long, value_delimiter = ',', default_value = "0")]
    pub altitudes: Vec<f64>,
}

/// Runs a `stitch` subcommand.
pub fn run(cmd: StitchCommand) -> Result<bool> {
    match cmd {
        StitchCommand::Synth(a) => {
            if a.states < 9 || !(1..=4).contains(&a.axes) {
                return Err(Error::Run(
                    "stitch synth: --states must be at least 9 and --axes 1 to 4".into(),
                ));
            }
            let t0 = Instant::now();
            let t = synth(&SynthSpec {
                n_x: a.states,
                n_u: a.inputs,
                n_axes: a.axes,
                seed: a.seed,
            });
            t.write(&a.out)?;
            let l = t.layout();
            println!(
                "{}: {} points, {} states, {} inputs, {:.1} MB, {:.2} s",
                a.out.display(),
                l.n_points(),
                l.n_x,
                l.n_u,
                l.file_len() as f64 / 1e6,
                t0.elapsed().as_secs_f64()
            );
            Ok(true)
        }
        StitchCommand::Build(b) => {
            let ac = Aircraft::load(&b.aircraft)?;
            let t0 = Instant::now();
            let (t, report) = build(
                &ac,
                &BuildSpec {
                    speeds_mps: b.speeds,
                    tilts_deg: b.tilts,
                    altitudes_m: b.altitudes,
                },
            )?;
            t.write(&b.out)?;
            println!(
                "{}: {} points ({} trimmed, {} clipped to the corridor edge), {} states, {} inputs, {:.2} s",
                b.out.display(),
                report.points,
                report.converged,
                report.clipped.len(),
                t.states.len(),
                t.inputs.len(),
                t0.elapsed().as_secs_f64()
            );
            for c in &report.clipped {
                println!(
                    "  clipped: altitude {} m, tilt {}°, {} m/s holds the model of {} m/s",
                    c.altitude_m, c.tilt_deg, c.speed_mps, c.from_speed_mps
                );
            }
            Ok(true)
        }
        StitchCommand::Info { file } => {
            let bytes = load(&file)?;
            let t = Table::parse(&bytes).map_err(|e| Error::Run(e.to_string()))?;
            println!(
                "{}: {} states, {} inputs, {} outputs, {} points, mass {} kg",
                file.display(),
                t.n_x(),
                t.n_u(),
                t.n_y(),
                t.n_points(),
                t.mass_kg
            );
            for a in 0..t.n_axes() {
                if let Some(ax) = t.axis(a) {
                    println!(
                        "  axis {a}: {} ({:?}), {} points, {} … {}",
                        ax.name,
                        ax.kind,
                        ax.len(),
                        ax.value(0),
                        ax.value(ax.len() - 1)
                    );
                }
            }
            Ok(true)
        }
    }
}
