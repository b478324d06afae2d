//! Trims over a grid, in parallel on all cores (rayon).
//!
//! A grid is a list of *lines*: sequences of requests of the same preset whose flight
//! condition changes a little from one to the next (typically a speed line: rising
//! airspeed at one tilt and altitude). Lines are independent and run in parallel; inside a
//! line the trims run in order, each warm-started from the previous converged one when
//! asked (and re-solved from the preset's own start if the warm start fails). Every
//! line's result depends only on the line, so the output — in grid order, line by line —
//! is the same whatever the number of threads.
use crate::aircraft_file::Aircraft;
use crate::error::Result;
use crate::trim_presets::{TiltSetting, TrimRequest};
use crate::trim_report::{trim_from, TrimOutcome};
use rayon::prelude::*;

/// Solves the trims of `lines` (see the module header); results in the same order.
pub fn trim_grid(
    a: &Aircraft,
    lines: &[Vec<TrimRequest>],
    warm_start: bool,
) -> Result<Vec<Vec<TrimOutcome>>> {
    lines
        .par_iter()
        .map(|line| trim_line(a, line, warm_start))
        .collect()
}

/// Solves one line in order (see the module header).
pub fn trim_line(a: &Aircraft, line: &[TrimRequest], warm_start: bool) -> Result<Vec<TrimOutcome>> {
    let mut out: Vec<TrimOutcome> = Vec::with_capacity(line.len());
    for req in line {
        let prev = out
            .last()
            .filter(|o| warm_start && o.converged())
            .map(|o| o.result.values[..o.problem.problem.unknown_count].to_vec());
        let o = match prev {
            Some(init) => {
                let warm = trim_from(a, req, Some(&init))?;
                if warm.converged() {
                    warm
                } else {
                    let cold = trim_from(a, req, None)?;
                    if cold.converged() || cold.result.residual_norm < warm.result.residual_norm {
                        cold
                    } else {
                        warm
                    }
                }
            }
            None => trim_from(a, req, None)?,
        };
        out.push(o);
    }
    Ok(out)
}

/// Level-flight speed lines: for each altitude and each tilt (given, for every tilting
/// rotor), the speeds in order. Grid order: altitude, then tilt, then speed.
pub fn level_lines(
    speeds_mps: &[f64],
    tilts_rad: &[f64],
    altitudes_m: &[f64],
    max_pitch_rad: f64,
) -> Vec<Vec<TrimRequest>> {
    let mut lines = Vec::with_capacity(tilts_rad.len() * altitudes_m.len());
    for &h in altitudes_m {
        for &t in tilts_rad {
            lines.push(
                speeds_mps
                    .iter()
                    .map(|&v| TrimRequest {
                        max_pitch_rad,
                        ..TrimRequest::level(v, TiltSetting::Given(t), h)
                    })
                    .collect(),
            );
        }
    }
    lines
}
