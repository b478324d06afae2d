//! Pass/fail criteria of a run, evaluated on its trajectory.
//!
//! A criterion bounds one signal over the samples with `from_s ≤ t ≤ to_s`: `x ≥ min`,
//! `x ≤ max`, `|x| ≤ max_abs`, and `|x(t) − x₀| ≤ max_deviation` with `x₀` the first
//! sample of the window. The result reports the worst sample (the one with the least
//! margin) and that margin; a window without samples, or with a non-finite sample, fails.
use crate::scenario_file::Criterion;
use crate::trajectory::Trajectory;
use serde::Serialize;

/// The outcome of one criterion.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CriterionResult {
    /// The criterion's label.
    pub name: String,
    /// Its signal.
    pub signal: String,
    /// Whether every sample of the window met every bound.
    pub passed: bool,
    /// Smallest margin to a bound over the window (negative: violated), in the signal's
    /// unit.
    pub margin: f64,
    /// The signal's value at the worst sample.
    pub worst_value: f64,
    /// Time of the worst sample \[s\].
    pub worst_time_s: f64,
    /// The bounds, as text.
    pub bounds: String,
}

/// Evaluates `c` on `traj` (module header).
pub fn evaluate(c: &Criterion, traj: &Trajectory) -> CriterionResult {
    let mut bounds = Vec::new();
    if let Some(v) = c.min {
        bounds.push(format!("≥ {v}"));
    }
    if let Some(v) = c.max {
        bounds.push(format!("≤ {v}"));
    }
    if let Some(v) = c.max_abs {
        bounds.push(format!("|x| ≤ {v}"));
    }
    if let Some(v) = c.max_deviation {
        bounds.push(format!("|x − x({})| ≤ {v}", c.from_s));
    }
    let mut result = CriterionResult {
        name: c.name.clone(),
        signal: c.signal.clone(),
        passed: false,
        margin: f64::NEG_INFINITY,
        worst_value: f64::NAN,
        worst_time_s: f64::NAN,
        bounds: bounds.join(", "),
    };
    let (Some(time), Some(x)) = (traj.column("time"), traj.column(&c.signal)) else {
        return result;
    };
    let tol = 1e-9;
    let mut x0 = None;
    let mut worst = f64::INFINITY;
    for (&t, &v) in time.iter().zip(x) {
        if t < c.from_s - tol || t > c.to_s + tol {
            continue;
        }
        let x0 = *x0.get_or_insert(v);
        let mut m = f64::INFINITY;
        if let Some(lo) = c.min {
            m = m.min(v - lo);
        }
        if let Some(hi) = c.max {
            m = m.min(hi - v);
        }
        if let Some(a) = c.max_abs {
            m = m.min(a - v.abs());
        }
        if let Some(d) = c.max_deviation {
            m = m.min(d - (v - x0).abs());
        }
        if m.is_nan() {
            m = f64::NEG_INFINITY;
        }
        if m < worst {
            worst = m;
            result.worst_value = v;
            result.worst_time_s = t;
        }
    }
    if worst.is_finite() || worst == f64::NEG_INFINITY {
        result.margin = worst;
    }
    result.passed = worst.is_finite() && worst >= 0.0;
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj() -> Trajectory {
        let mut t = Trajectory::new(&["time", "x"]);
        for k in 0..=10 {
            let tk = k as f64;
            t.push_row(&[tk, 100.0 + if k == 6 { 3.0 } else { 0.5 * (k % 2) as f64 }]);
        }
        t
    }

    fn criterion() -> Criterion {
        Criterion {
            name: "x".into(),
            signal: "x".into(),
            min: None,
            max: None,
            max_abs: None,
            max_deviation: None,
            from_s: 0.0,
            to_s: 10.0,
        }
    }

    #[test]
    fn deviation_reports_the_worst_sample() {
        let c = Criterion {
            max_deviation: Some(2.0),
            ..criterion()
        };
        let r = evaluate(&c, &traj());
        assert!(!r.passed);
        assert_eq!(r.worst_time_s, 6.0);
        assert!((r.margin + 1.0).abs() < 1e-12);
        // Outside the window the jump does not count.
        let c = Criterion { from_s: 7.0, ..c };
        let r = evaluate(&c, &traj());
        assert!(r.passed, "{r:?}");
        assert!((r.margin - 1.5).abs() < 1e-12);
    }

    #[test]
    fn min_max_and_abs_bounds() {
        let c = Criterion {
            min: Some(99.0),
            max: Some(104.0),
            ..criterion()
        };
        let r = evaluate(&c, &traj());
        assert!(r.passed);
        assert!((r.margin - 1.0).abs() < 1e-12);
        let c = Criterion {
            max_abs: Some(102.0),
            ..criterion()
        };
        assert!(!evaluate(&c, &traj()).passed);
    }

    #[test]
    fn empty_window_and_nan_fail() {
        let c = Criterion {
            max: Some(1e9),
            from_s: 20.0,
            to_s: 30.0,
            ..criterion()
        };
        assert!(!evaluate(&c, &traj()).passed);
        let mut t = Trajectory::new(&["time", "x"]);
        t.push_row(&[0.0, f64::NAN]);
        let c = Criterion {
            max: Some(1.0),
            ..criterion()
        };
        assert!(!evaluate(&c, &t).passed);
    }
}
