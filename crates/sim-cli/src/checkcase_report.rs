//! Running check-cases end to end: load and validate everything first, fly, compare with
//! the reference tools, then write the trajectory and the comparison (atomically, so a
//! bad input leaves no output at all).
use crate::checkcase::CheckCase;
use crate::error::Result;
use crate::output::write_atomic;
use crate::reference::{compare, Comparison};
use crate::trajectory::Trajectory;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The outcome of one check-case.
#[derive(Debug, Clone)]
pub struct CaseReport {
    /// Case name.
    pub name: String,
    /// Case description.
    pub description: String,
    /// Our trajectory.
    pub trajectory: Trajectory,
    /// The comparison with the reference tools (empty without references).
    pub comparison: Comparison,
    /// Wall time of the flight alone \[s\].
    pub run_seconds: f64,
    /// Files written.
    pub written: Vec<PathBuf>,
}

/// Loads, flies and compares one case; writes `<out>/<name>.csv`,
/// `<out>/<name>_comparison.csv` and a plot of ours against the reference tools
/// (`<out>/<name>.svg`, `.png`) when `out_dir` is given.
pub fn run_case(path: &Path, out_dir: Option<&Path>) -> Result<CaseReport> {
    let case = CheckCase::load(path)?;
    let references = case
        .reference
        .iter()
        .map(|p| Trajectory::read_csv(p))
        .collect::<Result<Vec<_>>>()?;
    let start = Instant::now();
    let trajectory = case.run()?;
    let run_seconds = start.elapsed().as_secs_f64();
    let comparison = compare(&trajectory, &references);
    let mut written = Vec::new();
    if let Some(dir) = out_dir {
        let traj_path = dir.join(format!("{}.csv", case.name));
        trajectory.write_csv(&traj_path)?;
        written.push(traj_path);
        let cmp_path = dir.join(format!("{}_comparison.csv", case.name));
        write_atomic(&cmp_path, comparison_csv(&comparison).as_bytes())?;
        written.push(cmp_path);
        if !case.reference.is_empty() {
            let svg = dir.join(format!("{}.svg", case.name));
            let png = dir.join(format!("{}.png", case.name));
            crate::plot::plot_checkcase(&case, &trajectory, &svg, &png)?;
            written.push(svg);
            written.push(png);
        }
    }
    Ok(CaseReport {
        name: case.name,
        description: case.description,
        trajectory,
        comparison,
        run_seconds,
        written,
    })
}

/// The comparison as CSV.
pub fn comparison_csv(c: &Comparison) -> String {
    let mut s =
        String::from("column,tools,max_error,max_error_time_s,tool_spread,tolerance,pass\n");
    for r in &c.columns {
        let _ = writeln!(
            s,
            "{},{},{:e},{},{:e},{:e},{}",
            r.column, r.tools, r.max_error, r.max_error_time_s, r.tool_spread, r.tolerance, r.pass
        );
    }
    s
}

/// A human-readable table of one case's comparison.
pub fn comparison_table(report: &CaseReport) -> String {
    let mut s = String::new();
    let c = &report.comparison;
    let passed = c.columns.iter().filter(|r| r.pass).count();
    let _ = writeln!(
        s,
        "{} — {}\n  {} of {} columns within the reference tools' spread; flown in {:.3} s",
        report.name,
        report.description,
        passed,
        c.columns.len(),
        report.run_seconds
    );
    let _ = writeln!(
        s,
        "  {:<34} {:>5} {:>13} {:>13} {:>13}  verdict",
        "column", "tools", "our max err", "tool spread", "tolerance"
    );
    for r in &c.columns {
        let _ = writeln!(
            s,
            "  {:<34} {:>5} {:>13.4e} {:>13.4e} {:>13.4e}  {}",
            r.column,
            r.tools,
            r.max_error,
            r.tool_spread,
            r.tolerance,
            if r.pass { "ok" } else { "FAIL" }
        );
    }
    s
}

/// The default case files: every `*.toml` in the shipped `assets/checkcases`, sorted.
pub fn default_cases() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/checkcases");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}
