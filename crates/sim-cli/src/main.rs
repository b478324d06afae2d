//! The `tiltsim` command. With no arguments it runs the built-in default job: the eVTOL
//! flies hover → cruise → hover under the FBW velocity mode
//! (`assets/scenarios/evtol_transition.toml`), writing its MCAP log, figure, CSV and
//! summary to `out/runs/evtol_transition/`. `tiltsim checkcase` flies the NESC 6-DOF
//! check-cases of `assets/checkcases` against the reference tools. `tiltsim aircraft <file>`
//! checks an aircraft definition and prints its derived properties; `tiltsim trim`,
//! `linearize` and `envelope` trim it, linearize it and map its level-flight envelope;
//! `tiltsim run <scenario>…` flies scenarios in the loop; `tiltsim campaign <scenario>`
//! flies a Monte Carlo robustness campaign of one; `tiltsim margins` and `robustness`
//! measure the FBW loops' stability margins and their robustness over sampled aircraft;
//! `tiltsim stitch` builds and inspects stitched-model tables.
use clap::{Parser, Subcommand};
use sim_cli::checkcase_report::{comparison_table, default_cases, run_case};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "tiltsim",
    version,
    about = "Tilt-rotor flight dynamics and fly-by-wire"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Fly 6-DOF check-cases and compare them with their reference trajectories.
    Checkcase {
        /// Case files (default: all of assets/checkcases).
        files: Vec<PathBuf>,
        /// Output directory for trajectories and comparisons.
        #[arg(long, default_value = "out/checkcases")]
        out: PathBuf,
        /// Print only the one-line verdict per case.
        #[arg(long)]
        quiet: bool,
    },
    /// Check an aircraft file and print its derived properties (mass, CG, inertia, hover
    /// thrusts and speeds, thrust-to-weight ratio, stall and maximum level speed).
    Aircraft {
        /// Aircraft definition files (TOML, see assets/aircraft).
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    // Trim, linearization and the flight envelope (sim_cli::trim_cli).
    #[command(flatten)]
    Trim(sim_cli::trim_cli::TrimCommand),
    /// Fly scenario files in the loop with the flight code: log (MCAP), figure, summary;
    /// or a Monte Carlo campaign over seeds (--monte-carlo N).
    Run(sim_cli::run_cli::RunArgs),
    /// Stability margins of the FBW loops: frequency sweeps of the loop broken at the
    /// moment requests and rotor-speed commands, flown in the loop; Bode plot and table.
    Margins(sim_cli::margins_cli::MarginsArgs),
    /// Monte Carlo robustness of the FBW: rate steps on sampled aircraft (inertia ±10 %,
    /// CG ±40 mm, actuator lags ±30 %, propeller coefficients ±10 %).
    Robustness(sim_cli::robustness_cli::RobustnessArgs),
    /// Stitched-model tables: synthesize, build from an aircraft, inspect.
    #[command(subcommand)]
    Stitch(sim_cli::stitch_cli::StitchCommand),
    /// A Monte Carlo robustness campaign of one scenario: aircraft parameters (±10 %),
    /// sensor and turbulence seeds and rotor failures sampled per run; a CSV/JSON table.
    Campaign(sim_cli::campaign_cli::CampaignArgs),
    /// Design the FBW velocity level of an aircraft: LQR gains, Kalman observers, disk
    /// margins; --write puts them into its [fbw.velocity] section.
    Design(sim_cli::design_cli::DesignArgs),
    /// Inputs of the processor-in-the-loop check: the FBW parameter block of a scenario's
    /// aircraft and the record of its first seconds flown in SIL (sensors, pilot,
    /// commands per step), for a flight computer to replay.
    FirmwareInputs(sim_cli::firmware_inputs::FirmwareInputsArgs),
    /// Processor in the loop: fly a scenario's first seconds with the FBW on the
    /// Cortex-M4F firmware under QEMU (the plant on the host, lockstep through two named
    /// pipes), and in SIL; criteria of both flights, command differences, the firmware's
    /// figures.
    Pil(sim_cli::pil::PilArgs),
}

fn aircraft(files: Vec<PathBuf>) -> Result<bool, sim_cli::Error> {
    // Check every file before printing anything.
    let loaded = files
        .iter()
        .map(|f| sim_cli::aircraft_file::Aircraft::load(f))
        .collect::<Result<Vec<_>, _>>()?;
    for (k, a) in loaded.iter().enumerate() {
        if k > 0 {
            println!();
        }
        let r = sim_cli::aircraft_report::analyse(a);
        print!("{}", sim_cli::aircraft_report::format_report(a, &r));
    }
    Ok(true)
}

fn checkcases(files: Vec<PathBuf>, out: PathBuf, quiet: bool) -> Result<bool, sim_cli::Error> {
    let files = if files.is_empty() {
        default_cases()
    } else {
        files
    };
    if files.is_empty() {
        return Err(sim_cli::Error::Run("no check-case files found".into()));
    }
    // Validate every file before flying any, so bad input writes nothing.
    for f in &files {
        sim_cli::checkcase::CheckCase::load(f)?;
    }
    let mut all_pass = true;
    let mut summary = Vec::new();
    for f in &files {
        let r = run_case(f, Some(&out))?;
        let pass = r.comparison.pass();
        all_pass &= pass;
        if !quiet {
            println!("{}", comparison_table(&r));
        }
        let n = r.comparison.columns.len();
        let ok = r.comparison.columns.iter().filter(|c| c.pass).count();
        summary.push(format!(
            "  {:<10} {:>3}/{:<3} columns within the tools' spread  {:>8.3} s  {}",
            r.name,
            ok,
            n,
            r.run_seconds,
            if pass { "PASS" } else { "FAIL" }
        ));
    }
    println!("NESC check-cases (trajectories in {}):", out.display());
    for s in summary {
        println!("{s}");
    }
    Ok(all_pass)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => sim_cli::run_cli::run_command(sim_cli::run_cli::RunArgs {
            files: vec![std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../assets/scenarios/evtol_transition.toml")],
            out: PathBuf::from("out/runs"),
            monte_carlo: None,
            seed: None,
            log_each: false,
            no_log: false,
            no_plot: false,
            quiet: false,
        }),
        Some(Command::Checkcase { files, out, quiet }) => checkcases(files, out, quiet),
        Some(Command::Aircraft { files }) => aircraft(files),
        Some(Command::Trim(cmd)) => sim_cli::trim_cli::run(cmd),
        Some(Command::Run(args)) => sim_cli::run_cli::run_command(args),
        Some(Command::Margins(args)) => sim_cli::margins_cli::run_margins(args),
        Some(Command::Robustness(args)) => sim_cli::robustness_cli::run_robustness(args),
        Some(Command::Stitch(cmd)) => sim_cli::stitch_cli::run(cmd),
        Some(Command::Campaign(args)) => sim_cli::campaign_cli::campaign_command(args),
        Some(Command::Design(args)) => sim_cli::design_cli::run_design(args),
        Some(Command::FirmwareInputs(args)) => {
            sim_cli::firmware_inputs::firmware_inputs_command(args)
        }
        Some(Command::Pil(args)) => sim_cli::pil::pil_command(args),
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("tiltsim: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
