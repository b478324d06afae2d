//! `tiltsim campaign <scenario> --runs N --seed S`: a Monte Carlo robustness campaign
//! ([`crate::campaign`]) on all cores of this machine, with a progress bar, writing
//! `<out>/<stem>/campaign.csv` (one row per run) and `campaign.json` (settings, summary,
//! records), and printing the summary. Exit status: 0 when every run passed, 1 when a run
//! crashed, went non-finite or failed a criterion, 2 for bad input.
//!
//! `--replay K` flies only run `K` (the table's `run` column) again, with the same draw,
//! and writes what `tiltsim run` writes (MCAP log, figure, summary) to
//! `<out>/<stem>/run_K/`; it prints the draw and the outcome, and exits 0 when the run
//! passed, 1 when it did not.
use crate::campaign::CampaignSettings;
use crate::campaign::{
    campaign_csv, campaign_json, format_summary, summarize, Campaign, PARAMETERS,
};
use crate::error::Result;
use crate::output::write_atomic;
use crate::run_report::format_outcome;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::PathBuf;
use std::time::Instant;

/// Options of `tiltsim campaign`.
#[derive(Debug, Args, Clone)]
pub struct CampaignArgs {
    /// The scenario file (TOML, see assets/scenarios).
    pub scenario: PathBuf,
    /// Number of runs.
    #[arg(long, default_value_t = 100)]
    pub runs: u64,
    /// Campaign seed (run k draws from stream (seed, k)).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Relative spread of the aircraft parameters: factors uniform in [1 − p, 1 + p].
    #[arg(long, default_value_t = 0.10)]
    pub spread: f64,
    /// Fraction of the runs that lose a random rotor.
    #[arg(long = "rotor-failure-fraction", default_value_t = 0.25)]
    pub rotor_failure_fraction: f64,
    /// Failure-time window \[s\], as FROM,TO (default: the middle half of the run).
    #[arg(
        long = "failure-window",
        value_delimiter = ',',
        num_args = 2,
        value_name = "FROM,TO"
    )]
    pub failure_window_s: Option<Vec<f64>>,
    /// Add Dryden turbulence (light, moderate, severe) when the scenario has none.
    #[arg(long)]
    pub turbulence: Option<String>,
    /// Simulated time of each run \[s\] (default: the scenario's).
    #[arg(long = "duration")]
    pub duration_s: Option<f64>,
    /// Output directory; the tables go to `<out>/<stem>/`.
    #[arg(long, default_value = "out/campaigns")]
    pub out: PathBuf,
    /// Fly only run K again (0-based, the table's `run` column) with a log, figure and
    /// summary in `<out>/<stem>/run_K/`.
    #[arg(long, value_name = "K")]
    pub replay: Option<u64>,
    /// No MCAP log (with --replay).
    #[arg(long)]
    pub no_log: bool,
    /// No figure (with --replay).
    #[arg(long)]
    pub no_plot: bool,
    /// Print only the summary.
    #[arg(short, long)]
    pub quiet: bool,
}

impl CampaignArgs {
    /// The sampling these options ask for.
    pub fn settings(&self) -> CampaignSettings {
        CampaignSettings {
            runs: self.runs,
            seed: self.seed,
            parameter_spread: self.spread,
            rotor_failure_fraction: self.rotor_failure_fraction,
            failure_window_s: self
                .failure_window_s
                .as_ref()
                .map(|w| [w[0], w[w.len().min(2) - 1]]),
            turbulence: self.turbulence.clone(),
            duration_s: self.duration_s,
        }
    }
}

/// Runs `tiltsim campaign`; `Ok(true)` when every run passed.
pub fn campaign_command(args: CampaignArgs) -> Result<bool> {
    let campaign = Campaign::load(&args.scenario, args.settings())?;
    if let Some(k) = args.replay {
        return replay_command(&campaign, k, &args);
    }
    let n = campaign.settings.runs;
    let pb = if args.quiet {
        ProgressBar::hidden()
    } else {
        let pb = ProgressBar::with_draw_target(Some(n), ProgressDrawTarget::stderr());
        pb.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} runs {elapsed} (eta {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        pb.set_message(campaign.nominal.file.name.clone());
        pb
    };
    let started = Instant::now();
    let tick = |done: u64| pb.set_position(done);
    let records = campaign.run_all(Some(&tick))?;
    pb.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();
    let criteria = campaign.criteria_names();
    let summary = summarize(&criteria, &records);
    let dir = args.out.join(campaign.nominal.stem());
    std::fs::create_dir_all(&dir).map_err(|e| crate::error::Error::io(&dir, e))?;
    write_atomic(
        &dir.join("campaign.csv"),
        campaign_csv(&criteria, &records).as_bytes(),
    )?;
    write_atomic(
        &dir.join("campaign.json"),
        campaign_json(&campaign, &records, &summary).as_bytes(),
    )?;
    print!("{}", format_summary(&campaign.nominal.file.name, &summary));
    println!(
        "  {n} runs in {wall_s:.1} s on {} threads; tables in {}",
        rayon::current_num_threads(),
        dir.display()
    );
    Ok(records.iter().all(|r| r.passed()))
}

/// `--replay K`: run `k` flown again with its outputs; `Ok(true)` when it passed.
fn replay_command(campaign: &Campaign, k: u64, args: &CampaignArgs) -> Result<bool> {
    let dir = args
        .out
        .join(campaign.nominal.stem())
        .join(format!("run_{k}"));
    let pb = if args.quiet {
        ProgressBar::hidden()
    } else {
        let pb = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr());
        pb.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        pb.set_message(format!("{} run {k}", campaign.nominal.file.name));
        pb
    };
    let tick = |f: f64| pb.set_position((f * 1000.0) as u64);
    let (record, outcome) = campaign.replay(k, &dir, !args.no_log, !args.no_plot, Some(&tick))?;
    pb.finish_and_clear();
    let s = &record.sample;
    println!(
        "{} run {k} of campaign seed {}: sensor seed {}, wind seed {}",
        campaign.nominal.file.name, campaign.settings.seed, s.sensor_seed, s.wind_seed
    );
    for (name, f) in PARAMETERS.iter().zip(s.factors) {
        println!("  {name:<32} × {f:.4}");
    }
    match s.failed_rotor {
        Some(r) => println!("  rotor {r} out at {:.2} s (drawn)", s.failure_time_s),
        None => println!("  no rotor failure drawn"),
    }
    if !args.quiet {
        print!("{}", format_outcome(&outcome));
    }
    println!(
        "  {}; outputs in {}",
        if record.passed() {
            "passed"
        } else if record.crashed {
            "CRASHED"
        } else {
            "FAILED"
        },
        dir.display()
    );
    Ok(record.passed())
}
