//! `tiltsim robustness <scenario>`: the Monte Carlo of [`crate::fbw_robustness`] — the
//! nominal FBW flying rate steps on N sampled aircraft, on all cores, with a progress
//! bar; prints the summary and writes `<out>/<stem>/samples.csv` and `summary.json`.
//! Exit status 1 when a sample is unstable.
use crate::error::{Error, Result};
use crate::fbw_robustness::{outcomes_csv, run_campaign, summarize, Spread, Summary};
use crate::output::write_atomic;
use crate::scenario_file::Scenario;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// Options of `tiltsim robustness`.
#[derive(Debug, Args, Clone)]
pub struct RobustnessArgs {
    /// Scenario with `[controller] kind = "fbw"` (its initial condition and sensors are
    /// flown; the steps are the campaign's).
    pub file: PathBuf,
    /// Number of sampled aircraft.
    #[arg(long, default_value_t = 500)]
    pub samples: u64,
    /// Campaign seed (sample k draws from stream (seed, k)).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory; writes into `<out>/<stem>/`.
    #[arg(long, default_value = "out/robustness")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

fn pct(n: usize, of: usize) -> f64 {
    100.0 * n as f64 / of.max(1) as f64
}

/// The summary as text.
pub fn format_summary(s: &Summary) -> String {
    let mut out = format!(
        "{} sampled aircraft: {} stable ({:.1} %), {} meet the rate requirements on all three axes ({:.1} %)\n",
        s.samples,
        s.stable,
        pct(s.stable, s.samples),
        s.meeting_all,
        pct(s.meeting_all, s.samples)
    );
    for (axis, name) in ["roll", "pitch", "yaw"].iter().enumerate() {
        let w = &s.worst[axis];
        out += &format!(
            "  {name:>5} rate: {:5.1} % meet; worst rise {:.3} s, overshoot {:.1} %, settling {:.2} s\n",
            pct(s.meeting_axis[axis], s.samples),
            w.rise_s,
            100.0 * w.overshoot,
            w.settling_s
        );
    }
    out
}

/// Runs `tiltsim robustness`; `Ok(false)` when a sample is unstable.
pub fn run_robustness(args: RobustnessArgs) -> Result<bool> {
    if args.samples == 0 {
        return Err(Error::Run("--samples must be at least 1".into()));
    }
    let base = Scenario::load(&args.file)?;
    let pb = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(args.samples)
    };
    pb.set_style(
        ProgressStyle::with_template(
            "sampled aircraft [{bar:40}] {pos}/{len} {elapsed} (eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let tick = || pb.inc(1);
    let outcomes = run_campaign(
        &base,
        &Spread::default(),
        args.seed,
        args.samples,
        Some(&tick),
    )?;
    pb.finish_and_clear();
    let summary = summarize(&outcomes);
    let dir = args.out.join(base.stem());
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    write_atomic(&dir.join("samples.csv"), outcomes_csv(&outcomes).as_bytes())?;
    let json = serde_json::json!({
        "scenario": base.path.display().to_string(),
        "seed": args.seed,
        "spread": Spread::default(),
        "summary": summary,
    });
    let text = serde_json::to_string_pretty(&json).map_err(|e| Error::Run(e.to_string()))?;
    write_atomic(&dir.join("summary.json"), text.as_bytes())?;
    print!("{}", format_summary(&summary));
    for o in outcomes.iter().filter(|o| !o.stable) {
        println!("  sample {} unstable: {}", o.draw.sample, o.reason);
    }
    println!("samples in {}", dir.join("samples.csv").display());
    Ok(summary.stable == summary.samples)
}
