//! `tiltsim campaign <scenario> --runs N --seed S`: a Monte Carlo robustness campaign
//! ([`crate::campaign`]) on all cores of this machine, with a progress bar, writing
//! `<out>/<stem>/campaign.csv` (one row per run) and `campaign.json` (settings, summary,
//! records), and printing the summary. Exit status: 0 when every run passed, 1 when a run
//! crashed, went non-finite or failed a criterion, 2 for bad input.
use crate::campaign::CampaignSettings;
use crate::campaign::{campaign_csv, campaign_json, format_summary, summarize, Campaign};
use crate::error::Result;
use crate::output::write_atomic;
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
    /// Failure-time window [s], as FROM,TO (default: the middle half of the run).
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
    /// Simulated time of each run [s] (default: the scenario's).
    #[arg(long = "duration")]
    pub duration_s: Option<f64>,
    /// Output directory; the tables go to `<out>/<stem>/`.
    #[arg(long, default_value = "out/campaigns")]
    pub out: PathBuf,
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
