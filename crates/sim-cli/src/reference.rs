//! Comparing a trajectory with reference trajectories flown by other tools.
//!
//! Every reference is linearly interpolated onto our output times (only inside its own
//! time span). At each time `t` the references give a median `m(t)` and a spread
//! `s(t) = max − min`; angle columns (degrees) are compared modulo 360°. For a column:
//!
//! - our error `E = max_t |ours(t) − m(t)|`,
//! - the tools' spread `S = max_t s(t)`,
//! - the tolerance `T = max(S, floor)` where `floor` is a stated per-quantity tolerance
//!   (for columns on which the tools agree to the last printed digit, or that one tool
//!   alone provides),
//!
//! and the column passes when `E ≤ T`.
use crate::trajectory::Trajectory;

/// The verdict on one column.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnComparison {
    /// Column name.
    pub column: String,
    /// Number of reference tools that have the column.
    pub tools: usize,
    /// Our largest deviation from the tools' median.
    pub max_error: f64,
    /// Time of the largest deviation \[s\].
    pub max_error_time_s: f64,
    /// The largest spread between the tools.
    pub tool_spread: f64,
    /// The tolerance applied: `max(tool_spread, floor)`.
    pub tolerance: f64,
    /// Whether `max_error <= tolerance`.
    pub pass: bool,
}

/// The verdict on a whole case.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Per-column verdicts, in our column order.
    pub columns: Vec<ColumnComparison>,
}

impl Comparison {
    /// True when every compared column passes.
    pub fn pass(&self) -> bool {
        self.columns.iter().all(|c| c.pass)
    }
}

/// The stated tolerance floor of a column, in the column's own units.
pub fn tolerance_floor(column: &str) -> f64 {
    let c = column;
    if c.contains("Position_ft") || c == "altitudeMsl_ft" {
        1e-3
    } else if c.contains("Velocity_ft_s") {
        1e-5
    } else if c == "longitude_deg" || c == "latitude_deg" {
        1e-9
    } else if c.starts_with("eulerAngle_deg") || c.starts_with("bodyAngularRate") {
        1e-6
    } else if c == "altitudeRateWrtMsl_ft_min" {
        1e-3
    } else if c == "localGravity_ft_s2" || c == "speedOfSound_ft_s" {
        1e-6
    } else if c == "airDensity_slug_ft3" {
        1e-10
    } else if c == "ambientPressure_lbf_ft2" || c == "dynamicPressure_lbf_ft2" {
        1e-4
    } else if c == "ambientTemperature_dgR" {
        1e-5
    } else if c.starts_with("aero_body") {
        1e-6
    } else if c == "mach" {
        1e-8
    } else if c == "trueAirspeed_nmi_h" {
        1e-5
    } else {
        1e-9
    }
}

fn is_angle(column: &str) -> bool {
    column.starts_with("eulerAngle_deg") || column == "longitude_deg"
}

fn wrap180(d: f64) -> f64 {
    let r = (d + 180.0).rem_euclid(360.0) - 180.0;
    if r.is_nan() {
        d
    } else {
        r
    }
}

/// Linear interpolation of `(ts, ys)` at `t`; `None` outside the span or on NaN.
fn interpolate(ts: &[f64], ys: &[f64], t: f64) -> Option<f64> {
    let n = ts.len();
    if n == 0 || t < ts[0] - 1e-9 || t > ts[n - 1] + 1e-9 {
        return None;
    }
    let i = ts.partition_point(|&x| x < t);
    let y = if i == 0 {
        ys[0]
    } else if i >= n {
        ys[n - 1]
    } else if (ts[i] - t).abs() < 1e-9 {
        ys[i]
    } else {
        let (t0, t1) = (ts[i - 1], ts[i]);
        let w = (t - t0) / (t1 - t0);
        ys[i - 1] + w * (ys[i] - ys[i - 1])
    };
    y.is_finite().then_some(y)
}

/// Compares `ours` with the reference trajectories on every column they share.
pub fn compare(ours: &Trajectory, references: &[Trajectory]) -> Comparison {
    let Some(t_ours) = ours.column("time") else {
        return Comparison { columns: vec![] };
    };
    let mut columns = Vec::new();
    for (name, y_ours) in ours.columns() {
        if name == "time" {
            continue;
        }
        let refs: Vec<(&[f64], &[f64])> = references
            .iter()
            .filter_map(|r| Some((r.column("time")?, r.column(name)?)))
            .collect();
        if refs.is_empty() {
            continue;
        }
        let angle = is_angle(name);
        let (mut max_err, mut at, mut spread) = (0.0f64, 0.0, 0.0f64);
        let mut vals = Vec::with_capacity(refs.len());
        for (k, &t) in t_ours.iter().enumerate() {
            vals.clear();
            vals.extend(refs.iter().filter_map(|(ts, ys)| interpolate(ts, ys, t)));
            if vals.is_empty() {
                continue;
            }
            // Unwrap angles around the first tool before sorting.
            if angle {
                let v0 = vals[0];
                for v in vals.iter_mut() {
                    *v = v0 + wrap180(*v - v0);
                }
            }
            vals.sort_by(f64::total_cmp);
            let n = vals.len();
            let median = if n % 2 == 1 {
                vals[n / 2]
            } else {
                0.5 * (vals[n / 2 - 1] + vals[n / 2])
            };
            spread = spread.max(vals[n - 1] - vals[0]);
            let d = y_ours[k] - median;
            let err = if angle { wrap180(d).abs() } else { d.abs() };
            let err = if err.is_nan() { f64::INFINITY } else { err };
            if err > max_err {
                max_err = err;
                at = t;
            }
        }
        let tolerance = spread.max(tolerance_floor(name));
        columns.push(ColumnComparison {
            column: name.to_string(),
            tools: refs.len(),
            max_error: max_err,
            max_error_time_s: at,
            tool_spread: spread,
            tolerance,
            pass: max_err <= tolerance,
        });
    }
    Comparison { columns }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj(t: &[f64], y: &[f64]) -> Trajectory {
        let mut tr = Trajectory::new(&["time", "altitudeMsl_ft"]);
        for (a, b) in t.iter().zip(y) {
            tr.push_row(&[*a, *b]);
        }
        tr
    }

    #[test]
    fn error_outside_the_spread_fails_and_inside_passes() {
        let r1 = traj(&[0.0, 1.0], &[0.0, 10.0]);
        let r2 = traj(&[0.0, 0.5, 1.0], &[0.0, 5.2, 10.2]);
        let good = traj(&[0.0, 0.5, 1.0], &[0.0, 5.05, 10.1]);
        let bad = traj(&[0.0, 0.5, 1.0], &[0.0, 5.0, 10.6]);
        let c = compare(&good, &[r1.clone(), r2.clone()]);
        assert!(c.pass(), "{c:?}");
        assert!((c.columns[0].tool_spread - 0.2).abs() < 1e-12);
        let c = compare(&bad, &[r1, r2]);
        assert!(!c.pass());
        assert!((c.columns[0].max_error - 0.5).abs() < 1e-12);
        assert_eq!(c.columns[0].max_error_time_s, 1.0);
    }

    #[test]
    fn angles_compare_across_the_wrap() {
        let mut a = Trajectory::new(&["time", "eulerAngle_deg_Yaw"]);
        a.push_row(&[0.0, 179.9999999]);
        let mut b = Trajectory::new(&["time", "eulerAngle_deg_Yaw"]);
        b.push_row(&[0.0, -179.9999999]);
        let c = compare(&a, &[b]);
        assert!(c.columns[0].max_error < 1e-6, "{c:?}");
    }

    #[test]
    fn nan_in_ours_is_a_failure() {
        let r = traj(&[0.0, 1.0], &[0.0, 10.0]);
        let ours = traj(&[0.0, 1.0], &[0.0, f64::NAN]);
        assert!(!compare(&ours, &[r]).pass());
    }
}
