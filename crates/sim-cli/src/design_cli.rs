//! `tiltsim design <aircraft>`: the velocity level's gains by LQR and its observers by
//! Kalman filtering ([`crate::velocity_design`]), with the disk margins of the loops at
//! the plant input (state feedback, the loops flown through the level's observers, and
//! the model-based LQG without and with loop-transfer recovery);
//! `--write` puts them into the aircraft file's `[fbw.velocity]` section in place
//! (comments and layout kept; every other key untouched).
use crate::aircraft_file::Aircraft;
use crate::error::{Error, Result};
use crate::output::write_atomic;
use crate::velocity_design::{design, DesignWeights, DiskMargin, ObserverNoise, VelocityDesign};
use clap::Args;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Options of `tiltsim design`.
#[derive(Debug, Args, Clone)]
pub struct DesignArgs {
    /// Aircraft file with a `[fbw.velocity]` section.
    pub aircraft: PathBuf,
    /// LQR weights of the airspeed loop: ∫e, e.
    #[arg(long, value_delimiter = ',', default_values_t = DesignWeights::default().airspeed_q)]
    pub airspeed_q: Vec<f64>,
    /// LQR weights of the climb loop: ∫e_h, e_h, e_ḣ.
    #[arg(long, value_delimiter = ',', default_values_t = DesignWeights::default().climb_q)]
    pub climb_q: Vec<f64>,
    /// Lag between commanded and achieved acceleration in the margins \[s\].
    #[arg(long, default_value_t = DesignWeights::default().lag_s)]
    pub lag: f64,
    /// Recovery level q of the model-based LQG (process noise q·B·Bᵀ added) \[m²/s³\].
    #[arg(long, default_value_t = DesignWeights::default().recovery_q)]
    pub recovery_q: f64,
    /// Process noise density of the airspeed (gusts) \[m²/s³\].
    #[arg(long, default_value_t = ObserverNoise::default().airspeed_process_m2ps3)]
    pub gust_psd: f64,
    /// Write the gains into the aircraft file.
    #[arg(long)]
    pub write: bool,
}

/// The report of a design.
pub fn format_design(d: &VelocityDesign) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "velocity level (LQR on the integrator chains, R = 1):");
    let _ = writeln!(
        s,
        "  airspeed_gains = [{:.4}, {:.4}]        # k_V [1/s], k_iV [1/s²]",
        d.airspeed_gains[0], d.airspeed_gains[1]
    );
    let _ = writeln!(
        s,
        "  climb_gains = [{:.4}, {:.4}, {:.4}]    # ω [rad/s], ζ, k_ih [1/s³]",
        d.climb_gains[0], d.climb_gains[1], d.climb_gains[2]
    );
    let _ = writeln!(s, "observers (Kalman):");
    let _ = writeln!(
        s,
        "  airspeed: l = [{:.4}, {:.4}] → airspeed_observer_radps = {:.4}",
        d.airspeed_kalman[0], d.airspeed_kalman[1], d.observer_radps[0]
    );
    let _ = writeln!(
        s,
        "  climb:    l = [{:.4}, {:.4}, {:.4}] → climb_observer_radps = {:.4}",
        d.climb_kalman[0], d.climb_kalman[1], d.climb_kalman[2], d.observer_radps[1]
    );
    let _ = writeln!(
        s,
        "disk margins at the plant input (balanced), airspeed | climb:"
    );
    let _ = writeln!(
        s,
        "  state feedback (LQR)     {} | {}",
        margin(&d.margins[0]),
        margin(&d.margins[1])
    );
    let _ = writeln!(
        s,
        "  flown (observers above)  {} | {}",
        margin(&d.flown_margins[0]),
        margin(&d.flown_margins[1])
    );
    let _ = writeln!(
        s,
        "  model-based LQG (pitot | barometer only), recovery q·B·Bᵀ [m²/s³]:"
    );
    let listed = d.recovery.iter().any(|r| r.q_m2ps3 == d.recovered.q_m2ps3);
    let extra = (!listed).then_some(&d.recovered);
    for r in d.recovery.iter().chain(extra) {
        let chosen = if r.q_m2ps3 == d.recovered.q_m2ps3 {
            "  chosen"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "    q = {:<8} {} | {}   l = {:.3} | [{:.3}, {:.3}]{chosen}",
            format!("{}", r.q_m2ps3),
            margin(&r.margins[0]),
            margin(&r.margins[1]),
            r.airspeed_l,
            r.climb_l[0],
            r.climb_l[1]
        );
    }
    s
}

fn margin(m: &DiskMargin) -> String {
    format!(
        "α {:.3} ±{:>4.1} dB ±{:>4.1}° @{:>5.2} rad/s",
        m.alpha, m.gain_margin_db, m.phase_margin_deg, m.frequency_radps
    )
}

fn set_array(table: &mut toml_edit::Table, key: &str, values: &[f64]) {
    let mut a = toml_edit::Array::new();
    for v in values {
        a.push((v * 1e4).round() / 1e4);
    }
    table[key] = toml_edit::value(a);
}

/// Writes the design into `path`'s `[fbw.velocity]` (module header).
pub fn write_into(path: &Path, d: &VelocityDesign) -> Result<()> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .map_err(|e| Error::config(path, "", format!("not TOML: {e}")))?;
    let velocity = doc
        .get_mut("fbw")
        .and_then(|f| f.as_table_mut())
        .and_then(|f| f.get_mut("velocity"))
        .and_then(|v| v.as_table_mut())
        .ok_or_else(|| {
            Error::config(
                path,
                "fbw.velocity",
                "no [fbw.velocity] section to write into",
            )
        })?;
    set_array(velocity, "airspeed_gains", &d.airspeed_gains);
    set_array(velocity, "climb_gains", &d.climb_gains);
    velocity["airspeed_observer_radps"] =
        toml_edit::value((d.observer_radps[0] * 1e4).round() / 1e4);
    velocity["climb_observer_radps"] = toml_edit::value((d.observer_radps[1] * 1e4).round() / 1e4);
    write_atomic(path, doc.to_string().as_bytes())
}

/// Runs `tiltsim design` (module header); true when the margins of the loops flown reach
/// 30° / 6 dB.
pub fn run_design(args: DesignArgs) -> Result<bool> {
    let aircraft = Aircraft::load(&args.aircraft)?;
    // The section must exist and build (its schedule is not needed by the design).
    if aircraft
        .file
        .fbw
        .as_ref()
        .and_then(|f| f.velocity.as_ref())
        .is_none()
    {
        return Err(Error::config(
            &args.aircraft,
            "fbw.velocity",
            "the design needs a [fbw.velocity] section",
        ));
    }
    if args.airspeed_q.len() != 2 || args.climb_q.len() != 3 {
        return Err(Error::Run(
            "design: --airspeed-q takes 2 weights, --climb-q 3 (comma-separated)".into(),
        ));
    }
    let weights = DesignWeights {
        airspeed_q: [args.airspeed_q[0], args.airspeed_q[1]],
        climb_q: [args.climb_q[0], args.climb_q[1], args.climb_q[2]],
        lag_s: args.lag,
        recovery_q: args.recovery_q,
    };
    if weights
        .airspeed_q
        .iter()
        .chain(weights.climb_q.iter())
        .any(|q| !(q.is_finite() && *q > 0.0))
        || !(args.lag.is_finite() && args.lag >= 0.0)
        || !(args.recovery_q.is_finite() && args.recovery_q >= 0.0)
    {
        return Err(Error::Run(
            "design: the weights must be finite and > 0, the lag and the recovery level \
             finite and ≥ 0"
                .into(),
        ));
    }
    let noise = ObserverNoise {
        airspeed_process_m2ps3: args.gust_psd,
        ..ObserverNoise::default()
    };
    let d = design(&weights, &noise)?;
    print!("{}", format_design(&d));
    if args.write {
        write_into(&args.aircraft, &d)?;
        println!("written into {} [fbw.velocity]", args.aircraft.display());
    }
    Ok(d.flown_margins
        .iter()
        .all(|m| m.phase_margin_deg >= 30.0 && m.gain_margin_db >= 6.0))
}
