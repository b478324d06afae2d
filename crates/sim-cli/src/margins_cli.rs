//! `tiltsim margins <scenario>…`: stability margins of the FBW loops by frequency sweep of
//! the broken loop ([`crate::loop_margins`]) at the moment requests of the three axes and
//! at rotor-speed commands, in parallel (rayon). Prints one line per break point with
//! the 30° / 6 dB requirement of METHODS §3.3, and writes `<out>/<stem>/bode.svg|png`
//! (gain and phase of `L(jω)`) and `<out>/<stem>/margins.csv` (the response itself).
//! Exit status 1 when a margin misses the requirement.
use crate::error::{Error, Result};
use crate::loop_margins::{sweep, BreakPoint, LoopResponse, Margins, SweepOptions};
use crate::output::write_atomic;
use crate::scenario_file::Scenario;
use clap::Args;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Minimum phase margin \[deg\] (METHODS §3.3).
pub const REQUIRED_PHASE_MARGIN_DEG: f64 = 30.0;
/// Minimum gain margin \[dB\] (METHODS §3.3).
pub const REQUIRED_GAIN_MARGIN_DB: f64 = 6.0;

/// Options of `tiltsim margins`.
#[derive(Debug, Args, Clone)]
pub struct MarginsArgs {
    /// Scenario files with `[controller] kind = "fbw"` (their initial condition, sensors
    /// and wind are flown; their commands should be none).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Break points: roll, pitch, yaw (moment requests) and `rotor<N>` (speed commands).
    #[arg(long, value_delimiter = ',', default_value = "roll,pitch,yaw,rotor1")]
    pub at: Vec<String>,
    /// Output directory; each scenario writes into `<out>/<stem>/`.
    #[arg(long, default_value = "out/margins")]
    pub out: PathBuf,
    /// Excitation of each harmonic at a moment break point, as an angular acceleration
    /// of the axis' inertia \[rad/s²\].
    #[arg(long, default_value_t = 0.2)]
    pub accel: f64,
    /// Periods of the multisine averaged (each 12.8 s).
    #[arg(long, default_value_t = 2)]
    pub periods: usize,
    /// Keep the sensors' noise, random walks and dropouts (default: removed).
    #[arg(long = "with-noise")]
    pub with_noise: bool,
}

/// Whether both margins meet the requirement (a lower gain margin too).
pub fn meets_requirement(m: &Margins) -> bool {
    m.phase_margin_deg >= REQUIRED_PHASE_MARGIN_DEG
        && m.gain_margin_db >= REQUIRED_GAIN_MARGIN_DB
        && m.lower_gain_margin_db >= REQUIRED_GAIN_MARGIN_DB
}

fn fmt_db(x: f64) -> String {
    if x.is_finite() {
        format!("{x:6.1}")
    } else {
        "     ∞".into()
    }
}

fn fmt_w(x: f64) -> String {
    if x.is_finite() {
        format!("{x:6.2}")
    } else {
        "     –".into()
    }
}

/// One line of the table.
pub fn margins_line(r: &LoopResponse) -> String {
    let m = r.margins();
    format!(
        "{:>7}  {} ° at {} rad/s  {} dB at {} rad/s  {} dB  {}",
        r.point.name(),
        fmt_db(m.phase_margin_deg),
        fmt_w(m.gain_crossover_radps),
        fmt_db(m.gain_margin_db),
        fmt_w(m.phase_crossover_radps),
        fmt_db(m.lower_gain_margin_db),
        if meets_requirement(&m) { "ok" } else { "BELOW" }
    )
}

/// The responses as CSV: break point, ω, |L| dB, ∠L deg, Re, Im.
pub fn response_csv(responses: &[LoopResponse]) -> String {
    let mut s = String::from("break_point,omega_radps,gain_db,phase_deg,re,im\n");
    for r in responses {
        let (g, p) = (r.gain_db(), r.phase_deg());
        for k in 0..r.l.len() {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{}",
                r.point.name(),
                r.omega_radps[k],
                g[k],
                p[k],
                r.l[k].re,
                r.l[k].im
            );
        }
    }
    s
}

/// Runs `tiltsim margins`; `Ok(false)` when a margin misses the requirement.
pub fn run_margins(args: MarginsArgs) -> Result<bool> {
    let points = args
        .at
        .iter()
        .map(|n| {
            BreakPoint::parse(n).ok_or_else(|| {
                Error::Run(format!(
                    "--at: unknown break point {n:?}: expected roll, pitch, yaw or rotor<N>"
                ))
            })
        })
        .collect::<Result<Vec<_>>>()?;
    if !(args.accel.is_finite() && args.accel > 0.0) {
        return Err(Error::Run(format!(
            "--accel must be > 0, got {}",
            args.accel
        )));
    }
    // Check every file before flying any.
    let scenarios = args
        .files
        .iter()
        .map(|f| Scenario::load(f))
        .collect::<Result<Vec<_>>>()?;
    let opts = SweepOptions {
        moment_accel_radps2: args.accel,
        periods: args.periods,
        sensor_noise: args.with_noise,
        ..SweepOptions::default()
    };
    let mut all_ok = true;
    for s in &scenarios {
        let responses = points
            .par_iter()
            .map(|p| sweep(s, *p, &opts))
            .collect::<Result<Vec<_>>>()?;
        let stem = s
            .path
            .file_stem()
            .map_or_else(|| "scenario".into(), |x| x.to_string_lossy().into_owned());
        let dir = args.out.join(&stem);
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        let title = format!("Broken-loop response: {}", s.file.name);
        crate::plot::bode::render_bode(&responses, &title)?
            .write(&dir.join("bode.svg"), &dir.join("bode.png"))?;
        write_atomic(
            &dir.join("margins.csv"),
            response_csv(&responses).as_bytes(),
        )?;
        println!(
            "{} ({}): loop broken at        phase margin          gain margin     lower GM",
            s.file.name,
            s.path.display()
        );
        for r in &responses {
            all_ok &= meets_requirement(&r.margins());
            println!("{}", margins_line(r));
        }
        println!(
            "requirement ≥ {REQUIRED_PHASE_MARGIN_DEG}° and ≥ {REQUIRED_GAIN_MARGIN_DB} dB; Bode plot and response in {}",
            dir.display()
        );
    }
    Ok(all_ok)
}
