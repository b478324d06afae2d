//! `tiltsim run`: fly scenario files, one after another or as a Monte Carlo campaign in
//! parallel, and print one summary table.
//!
//! - `tiltsim run a.toml b.toml …` flies each file and writes, per scenario, the log, the
//!   figure, the trajectory and the JSON summary to `<out>/<stem>/` ([`crate::run_report`]).
//! - `--monte-carlo N --seed S` flies each file N times with the seeds S, S+1, … (sensor
//!   noise, dropouts and turbulence re-drawn) on all cores (rayon), writing
//!   `<out>/<stem>/monte_carlo.csv` (one row per run: seed, verdict, criteria margins) and
//!   no per-run logs unless `--log-each`.
//!
//! Every file is checked before anything flies. A progress bar shows on a terminal
//! (stderr) for runs and campaigns longer than about a second; `--quiet` prints only the
//! summary. Exit status: 0 when every run passed, 1 when a run failed a criterion or
//! diverged, 2 for bad input.
use crate::controller::{Controller, OpenLoop};
use crate::error::{Error, Result};
use crate::output::write_atomic;
use crate::run_report::{format_outcome, summary_table, verdict, write_outputs};
use crate::scenario_file::Scenario;
use crate::sil_run::{run, RunOptions, RunOutcome};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// Options of `tiltsim run`.
#[derive(Debug, Args, Clone)]
pub struct RunArgs {
    /// Scenario files (TOML, see assets/scenarios).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Output directory; each scenario writes into `<out>/<stem>/`.
    #[arg(long, default_value = "out/runs")]
    pub out: PathBuf,
    /// Fly each scenario N times with successive seeds, in parallel.
    #[arg(long = "monte-carlo", value_name = "N")]
    pub monte_carlo: Option<u64>,
    /// First seed of a Monte Carlo campaign (default: the scenario's own).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Write a log, figure and summary for every Monte Carlo run.
    #[arg(long = "log-each")]
    pub log_each: bool,
    /// No MCAP log.
    #[arg(long = "no-log")]
    pub no_log: bool,
    /// No figure.
    #[arg(long = "no-plot")]
    pub no_plot: bool,
    /// Print only the summary table.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The controller a scenario names.
pub fn controller_for(s: &Scenario) -> Result<Box<dyn Controller + Send>> {
    match s.controller_kind.as_str() {
        "open_loop" => Ok(Box::new(OpenLoop)),
        "fbw" => Ok(Box::new(crate::fbw_controller::FbwController::new(
            &s.aircraft,
            s.controller_mode,
            s.plant_step_s * s.controller_steps as f64,
        )?)),
        "mpc" => Ok(Box::new(crate::mpc_controller::MpcController::new(
            &s.aircraft,
            s.mpc.clone(),
            s.plant_step_s * s.controller_steps as f64,
        )?)),
        other => Err(Error::config(
            &s.path,
            "controller.kind",
            format!("unknown controller {other:?}"),
        )),
    }
}

fn progress_bar(len: u64, quiet: bool, what: &str) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    // Shown only once the work has taken a second.
    pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    pb
}

/// Shows `pb` on stderr once `elapsed` passes a second.
fn reveal_after_a_second(pb: &ProgressBar) {
    if pb.is_hidden() && pb.elapsed() > Duration::from_secs(1) {
        pb.set_draw_target(indicatif::ProgressDrawTarget::stderr());
    }
}

/// Flies one scenario with its outputs in `dir`.
pub fn fly(
    s: &Scenario,
    dir: Option<&Path>,
    log: bool,
    plot: bool,
    progress: Option<&(dyn Fn(f64) + Sync)>,
) -> Result<RunOutcome> {
    let mut controller = controller_for(s)?;
    fly_with(s, controller.as_mut(), dir, log, plot, progress)
}

/// [`fly`] with a given controller (a campaign's, built from the nominal aircraft).
pub fn fly_with(
    s: &Scenario,
    controller: &mut dyn Controller,
    dir: Option<&Path>,
    log: bool,
    plot: bool,
    progress: Option<&(dyn Fn(f64) + Sync)>,
) -> Result<RunOutcome> {
    let stem = s.stem();
    let log_path = match (dir, log) {
        (Some(d), true) => {
            std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
            Some(d.join(format!("{stem}.mcap")))
        }
        _ => None,
    };
    let mut opts = RunOptions {
        log_path,
        progress,
        ..RunOptions::default()
    };
    opts.metadata.insert(
        "command_line".into(),
        std::env::args().collect::<Vec<_>>().join(" "),
    );
    let o = run(s, controller, &opts)?;
    if let Some(d) = dir {
        write_outputs(d, &stem, s, &o, plot)?;
    }
    Ok(o)
}

/// Runs `tiltsim run`; `Ok(true)` when every run passed.
pub fn run_command(args: RunArgs) -> Result<bool> {
    // Check every file first: bad input flies nothing.
    let scenarios = args
        .files
        .iter()
        .map(|f| Scenario::load(f))
        .collect::<Result<Vec<_>>>()?;
    if args.monte_carlo == Some(0) {
        return Err(Error::config(
            Path::new("<command line>"),
            "--monte-carlo",
            "must be at least 1",
        ));
    }
    let mut outcomes = Vec::new();
    for s in &scenarios {
        let dir = args.out.join(s.stem());
        match args.monte_carlo {
            None => {
                let pb = progress_bar(1000, args.quiet, &s.file.name);
                let tick = |f: f64| {
                    pb.set_position((f * 1000.0) as u64);
                    reveal_after_a_second(&pb);
                };
                let o = fly(s, Some(&dir), !args.no_log, !args.no_plot, Some(&tick))?;
                pb.finish_and_clear();
                if !args.quiet {
                    print!("{}", format_outcome(&o));
                    println!("  outputs in {}", dir.display());
                }
                outcomes.push(o);
            }
            Some(n) => {
                let first = args.seed.unwrap_or(s.seed);
                let runs = monte_carlo(s, first, n, &dir, &args)?;
                if !args.quiet {
                    let failed = runs.iter().filter(|o| !o.passed()).count();
                    println!(
                        "{}: {n} runs (seeds {first} … {}), {failed} failed; table in {}",
                        s.file.name,
                        first + n - 1,
                        dir.join("monte_carlo.csv").display()
                    );
                }
                outcomes.extend(runs);
            }
        }
    }
    println!("{}", summary_table(&outcomes));
    Ok(outcomes.iter().all(RunOutcome::passed))
}

/// Flies `n` copies of `s` with seeds `first …` in parallel; writes `monte_carlo.csv`.
pub fn monte_carlo(
    s: &Scenario,
    first: u64,
    n: u64,
    dir: &Path,
    args: &RunArgs,
) -> Result<Vec<RunOutcome>> {
    let pb = progress_bar(n, args.quiet, &format!("{} × {n}", s.file.name));
    let done = AtomicU64::new(0);
    let outcomes = (0..n)
        .into_par_iter()
        .map(|i| {
            let seed = first.wrapping_add(i);
            let si = s.with_seed(seed);
            let run_dir = dir.join(format!("seed_{seed}"));
            let out_dir = args.log_each.then_some(run_dir.as_path());
            let o = fly(&si, out_dir, !args.no_log, !args.no_plot, None);
            pb.set_position(done.fetch_add(1, Ordering::Relaxed) + 1);
            reveal_after_a_second(&pb);
            o
        })
        .collect::<Result<Vec<_>>>()?;
    pb.finish_and_clear();
    write_atomic(
        &dir.join("monte_carlo.csv"),
        campaign_csv(s, &outcomes).as_bytes(),
    )?;
    Ok(outcomes)
}

/// One row per run: seed, verdict, simulated time and each criterion's margin.
pub fn campaign_csv(s: &Scenario, outcomes: &[RunOutcome]) -> String {
    let mut t = String::from("seed,result,simulated_s");
    for c in &s.criteria {
        let _ = write!(t, ",margin:{}", c.name.replace(',', ";"));
    }
    t.push('\n');
    for o in outcomes {
        let _ = write!(t, "{},{},{}", o.seed, verdict(o), o.simulated_s);
        for c in &o.criteria {
            let _ = write!(t, ",{}", c.margin);
        }
        t.push('\n');
    }
    t
}
