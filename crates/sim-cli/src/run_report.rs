//! What a SIL run leaves behind: the printed summary, the JSON summary for scripts, the
//! trajectory as CSV and the figure with the criteria's bounds drawn.
//!
//! Files of a run, in its output directory: `<stem>.mcap` (the log, written during the
//! run), `<stem>.svg` and `<stem>.png` (altitude, airspeed, attitude, tilts, rotor speeds,
//! surfaces, and a panel for every criterion's signal not among them; bounds as dashed red
//! lines), `<stem>.csv` (the signals of [`crate::run_signals`] at the log rate) and
//! `<stem>.json` ([`summary_json`]).
use crate::error::Result;
use crate::output::write_atomic;
use crate::plot::{
    plot_run, rotor_speed_column, surface_column, tilt_column, FigureSpec, Panel, Series,
    AIRSPEED_COLUMN, ALTITUDE_COLUMN, PITCH_COLUMN, ROLL_COLUMN, YAW_COLUMN,
};
use crate::scenario_file::Scenario;
use crate::sil_run::RunOutcome;
use serde_json::{json, Value};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Verdict word of a run.
pub fn verdict(o: &RunOutcome) -> &'static str {
    if o.divergence.is_some() {
        "DIVERGED"
    } else if o.passed() {
        "PASS"
    } else {
        "FAIL"
    }
}

/// The criteria and events of one run, as a table.
pub fn format_outcome(o: &RunOutcome) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} (seed {}): {} — {:.2} s simulated in {:.3} s ({:.0}× real time, {} model evaluations)",
        o.name,
        o.seed,
        verdict(o),
        o.simulated_s,
        o.wall_s,
        o.real_time_factor(),
        o.evaluations
    );
    if let Some(d) = &o.divergence {
        let _ = writeln!(s, "  {d}");
    }
    for e in &o.events {
        let _ = writeln!(s, "  {:>9.3} s  {:<9} {}", e.time_s, e.kind, e.text);
    }
    if !o.criteria.is_empty() {
        let _ = writeln!(
            s,
            "  {:<44} {:<30} {:>12} {:>10} {:>10}  result",
            "criterion", "bounds", "worst", "at [s]", "margin"
        );
        for c in &o.criteria {
            let _ = writeln!(
                s,
                "  {:<44} {:<30} {:>12.4} {:>10.3} {:>10.4}  {}",
                c.name,
                c.bounds,
                c.worst_value,
                c.worst_time_s,
                c.margin,
                if c.passed { "PASS" } else { "FAIL" }
            );
        }
    }
    if let Some(l) = &o.log {
        let _ = writeln!(
            s,
            "  log {} ({} messages in {} chunks)",
            l.path.display(),
            l.total_messages,
            l.chunks
        );
    }
    s
}

/// One line per run: name, seed, verdict, criteria met, times.
pub fn summary_table(outcomes: &[RunOutcome]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<40} {:>8} {:<9} {:>9} {:>10} {:>9} {:>9}",
        "scenario", "seed", "result", "criteria", "sim [s]", "wall [s]", "× real"
    );
    for o in outcomes {
        let met = o.criteria.iter().filter(|c| c.passed).count();
        let _ = writeln!(
            s,
            "{:<40} {:>8} {:<9} {:>4}/{:<4} {:>10.2} {:>9.3} {:>9.0}",
            truncate(&o.name, 40),
            o.seed,
            verdict(o),
            met,
            o.criteria.len(),
            o.simulated_s,
            o.wall_s,
            o.real_time_factor()
        );
    }
    let passed = outcomes.iter().filter(|o| o.passed()).count();
    let _ = writeln!(s, "{passed} of {} runs passed", outcomes.len());
    s
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(n - 1).collect();
        t.push('…');
        t
    }
}

/// The run's outcome as JSON: verdict, times, criteria, events, divergence, log.
pub fn summary_json(o: &RunOutcome) -> Value {
    json!({
        "name": o.name,
        "scenario": o.scenario_path.display().to_string(),
        "seed": o.seed,
        "result": verdict(o),
        "passed": o.passed(),
        "simulated_s": o.simulated_s,
        "wall_s": o.wall_s,
        "real_time_factor": o.real_time_factor(),
        "steps": o.steps,
        "evaluations": o.evaluations,
        "divergence": o.divergence,
        "criteria": o.criteria,
        "events": o.events,
        "log": o.log.as_ref().map(|l| json!({
            "path": l.path.display().to_string(),
            "messages": l.messages,
            "total_messages": l.total_messages,
            "chunks": l.chunks,
        })),
    })
}

/// The figure of a run of `s`: the flight overview with the aircraft's rotor and surface
/// names, and the criteria's bounds (module header).
pub fn run_figure(s: &Scenario, o: &RunOutcome) -> FigureSpec {
    let a = &s.aircraft;
    let mut panels = vec![
        Panel::new("Altitude", "altitude", "m")
            .with_series(Series::new(ALTITUDE_COLUMN, "altitude")),
        Panel::new("Airspeed", "airspeed", "m/s")
            .with_series(Series::new(AIRSPEED_COLUMN, "true airspeed")),
        Panel::new("Attitude", "angle", "deg")
            .with_series(Series::new(ROLL_COLUMN, "roll"))
            .with_series(Series::new(PITCH_COLUMN, "pitch"))
            .with_series(Series::new(YAW_COLUMN, "yaw")),
    ];
    let nr = a.model.rotors_used();
    if nr > 0 {
        let mut tilt = Panel::new("Tilt angles", "tilt", "deg");
        let mut speed = Panel::new("Rotor speeds", "speed", "rev/s");
        for (i, r) in a.rotors.iter().enumerate().take(nr) {
            tilt = tilt.with_series(Series::new(tilt_column(i + 1), r.name.clone()));
            speed = speed.with_series(Series::new(rotor_speed_column(i + 1), r.name.clone()));
        }
        panels.push(tilt);
        panels.push(speed);
    }
    let ns = a.model.surface_count();
    if ns > 0 {
        let mut surf = Panel::new("Control surfaces", "deflection", "deg");
        for (j, n) in a.surface_names.iter().enumerate().take(ns) {
            surf = surf.with_series(Series::new(surface_column(j + 1), n.clone()));
        }
        panels.push(surf);
    }
    for (c, r) in s.criteria.iter().zip(&o.criteria) {
        let k = match panels
            .iter()
            .position(|p| p.series.iter().any(|x| x.column == c.signal))
        {
            Some(k) => k,
            None => {
                panels.push(
                    Panel::new(c.signal.clone(), c.signal.clone(), "")
                        .with_series(Series::new(c.signal.clone(), c.signal.clone())),
                );
                panels.len() - 1
            }
        };
        let p = &mut panels[k];
        let tag = if r.passed { "" } else { " (failed)" };
        if let Some(v) = c.min {
            p.bounds.push(bound(v, format!("{} min{tag}", c.signal)));
        }
        if let Some(v) = c.max {
            p.bounds.push(bound(v, format!("{} max{tag}", c.signal)));
        }
        if let Some(v) = c.max_abs {
            p.bounds.push(bound(v, format!("|{}| max{tag}", c.signal)));
            p.bounds.push(bound(-v, format!("|{}| max{tag}", c.signal)));
        }
        if let Some(d) = c.max_deviation {
            if let Some(x0) = first_in_window(o, &c.signal, c.from_s) {
                p.bounds
                    .push(bound(x0 + d, format!("{} ± {d}{tag}", c.signal)));
                p.bounds
                    .push(bound(x0 - d, format!("{} ± {d}{tag}", c.signal)));
            }
        }
    }
    FigureSpec::new(panels)
}

fn bound(value: f64, label: String) -> crate::plot::Bound {
    crate::plot::Bound { value, label }
}

fn first_in_window(o: &RunOutcome, signal: &str, from_s: f64) -> Option<f64> {
    let t = o.trajectory.column("time")?;
    let x = o.trajectory.column(signal)?;
    t.iter()
        .zip(x)
        .find(|(t, _)| **t >= from_s - 1e-9)
        .map(|(_, x)| *x)
}

/// The files written by [`write_outputs`].
#[derive(Clone, Debug, PartialEq)]
pub struct RunFiles {
    /// The trajectory.
    pub csv: PathBuf,
    /// The JSON summary.
    pub json: PathBuf,
    /// The figure.
    pub svg: PathBuf,
    /// The figure.
    pub png: PathBuf,
}

/// Writes the trajectory, the JSON summary and (when `plot`) the figure of a run into
/// `dir` as `<stem>.*` (module header). A run too short to plot (one sample) writes no
/// figure.
pub fn write_outputs(
    dir: &Path,
    stem: &str,
    s: &Scenario,
    o: &RunOutcome,
    plot: bool,
) -> Result<RunFiles> {
    let files = RunFiles {
        csv: dir.join(format!("{stem}.csv")),
        json: dir.join(format!("{stem}.json")),
        svg: dir.join(format!("{stem}.svg")),
        png: dir.join(format!("{stem}.png")),
    };
    o.trajectory.write_csv(&files.csv)?;
    let text = serde_json::to_string_pretty(&summary_json(o)).unwrap_or_default();
    write_atomic(&files.json, text.as_bytes())?;
    if plot && o.trajectory.len() > 1 {
        let spec = run_figure(s, o);
        let title = format!("{} — {}", o.name, verdict(o));
        plot_run(&o.trajectory, &spec, &title, &files.svg, &files.png)?;
    }
    Ok(files)
}
