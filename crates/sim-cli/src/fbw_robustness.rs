//! Monte Carlo robustness of the FBW inner loops over sampled aircraft: the nominal FBW
//! (built from the aircraft file as written) flies rate steps on aircraft whose inertia,
//! CG, actuator lags and propeller coefficients are drawn around the file's values.
//!
//! # The draw of sample `k` (campaign seed `S`)
//! From [`fdm_core::random::stream`]`(S, k)`, always in this order, `U` uniform on `[0, 1)`:
//! 1. the sensor seed (64 bits);
//! 2. the airframe's second moments `∫x² dm, ∫y² dm, ∫z² dm` each × `1 + p_I (2U − 1)`
//!    (so every principal moment stays within `±p_I` and the triangle inequality holds);
//! 3. the airframe CG, x and z each + `d_cg (2U − 1)` \[m\] (in the plane of symmetry: a
//!    lateral offset would need an asymmetric trim the hover preset does not solve);
//! 4. per rotor: motor time constant and tilt time constant × `1 + p_τ (2U − 1)`; per
//!    surface: its actuator time constant the same;
//! 5. per rotor: thrust and torque coefficients × `1 + p_P (2U − 1)` (every thrust term
//!    by the same factor, every torque term by another).
//!
//! The perturbed aircraft file is rebuilt and validated (its mass properties derive from
//! the perturbed airframe), trimmed, and flown.
//!
//! # What each sample flies and reports
//! Three runs in rate mode from the scenario's initial condition, one per axis: a step of
//! [`STEP_DEGPS`] on that axis' rate at 1 s, back to 0 at 2.5 s, end at 4.5 s. Per axis:
//! 10–90 % rise, overshoot and 5 % settling in the 1.5 s window ([`step_metrics`]), and
//! whether they meet METHODS §3.3 (rise < 0.25 s, overshoot < 5 %, settling ≤ 1 s). A
//! sample is **stable** when no run diverged, every body rate stayed below 5 × the step,
//! and in each run's last 0.5 s every body rate is back below [`TAIL_FRACTION`] of the
//! step.
use crate::aircraft_file::AircraftFile;
use crate::error::{Error, Result};
use crate::run_cli::controller_for;
use crate::scenario_file::{CommandFile, Scenario};
use crate::sil_run::{run, RunOptions};
use crate::trajectory::Trajectory;
use rayon::prelude::*;
use std::fmt::Write as _;

/// Amplitude of each rate step \[deg/s\].
pub const STEP_DEGPS: f64 = 10.0;
/// Start of the step \[s\]; it lasts [`STEP_LENGTH_S`].
pub const STEP_START_S: f64 = 1.0;
/// Length of the step \[s\].
pub const STEP_LENGTH_S: f64 = 1.5;
/// Simulated time of each run \[s\].
pub const RUN_DURATION_S: f64 = 4.5;
/// Largest body rate in a run's last 0.5 s of a stable sample, as a fraction of the step
/// (rate mode holds no attitude: after the step the banked or pitched hover drifts, and
/// the side-slip it builds keeps the rate loop busy at about 1 °/s).
pub const TAIL_FRACTION: f64 = 0.3;
const AXES: [&str; 3] = ["roll", "pitch", "yaw"];
const SIGNALS: [&str; 3] = ["p_degps", "q_degps", "r_degps"];

/// The spreads of the draw (module header).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Spread {
    /// `p_I`: relative half-width of the inertia factors.
    pub inertia: f64,
    /// `d_cg`: half-width of the CG offsets \[m\].
    pub cg_m: f64,
    /// `p_τ`: relative half-width of the actuator time-constant factors.
    pub actuator_lag: f64,
    /// `p_P`: relative half-width of the propeller coefficient factors.
    pub propeller: f64,
}

impl Default for Spread {
    /// ±10 % inertia, ±40 mm CG, ±30 % actuator lags, ±10 % propeller coefficients.
    fn default() -> Self {
        Self {
            inertia: 0.10,
            cg_m: 0.040,
            actuator_lag: 0.30,
            propeller: 0.10,
        }
    }
}

/// One sample's draw.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Draw {
    /// Sample number.
    pub sample: u64,
    /// Sensor seed.
    pub sensor_seed: u64,
    /// Factors of the second moments ∫x², ∫y², ∫z² dm.
    pub inertia_factors: [f64; 3],
    /// CG offsets, x and z \[m\].
    pub cg_offset_m: [f64; 2],
    /// Motor time-constant factor per rotor.
    pub motor_lag_factors: Vec<f64>,
    /// Tilt time-constant factor per rotor.
    pub tilt_lag_factors: Vec<f64>,
    /// Surface actuator time-constant factor per surface.
    pub surface_lag_factors: Vec<f64>,
    /// Thrust coefficient factor per rotor.
    pub thrust_factors: Vec<f64>,
    /// Torque coefficient factor per rotor.
    pub torque_factors: Vec<f64>,
}

/// Draws sample `k` of a campaign with `seed` for an aircraft with `rotors` rotors and
/// `surfaces` surfaces (module header).
pub fn draw(spread: &Spread, seed: u64, k: u64, rotors: usize, surfaces: usize) -> Draw {
    let mut g = fdm_core::random::stream(seed, k);
    let sensor_seed = g.next_u64();
    let mut sym = |half: f64| half * (2.0 * g.uniform() - 1.0);
    let inertia_factors = [
        1.0 + sym(spread.inertia),
        1.0 + sym(spread.inertia),
        1.0 + sym(spread.inertia),
    ];
    let cg_offset_m = [sym(spread.cg_m), sym(spread.cg_m)];
    let mut motor_lag_factors = Vec::with_capacity(rotors);
    let mut tilt_lag_factors = Vec::with_capacity(rotors);
    for _ in 0..rotors {
        motor_lag_factors.push(1.0 + sym(spread.actuator_lag));
        tilt_lag_factors.push(1.0 + sym(spread.actuator_lag));
    }
    let surface_lag_factors = (0..surfaces)
        .map(|_| 1.0 + sym(spread.actuator_lag))
        .collect();
    let mut thrust_factors = Vec::with_capacity(rotors);
    let mut torque_factors = Vec::with_capacity(rotors);
    for _ in 0..rotors {
        thrust_factors.push(1.0 + sym(spread.propeller));
        torque_factors.push(1.0 + sym(spread.propeller));
    }
    Draw {
        sample: k,
        sensor_seed,
        inertia_factors,
        cg_offset_m,
        motor_lag_factors,
        tilt_lag_factors,
        surface_lag_factors,
        thrust_factors,
        torque_factors,
    }
}

/// The aircraft file with `d` applied. Rotors are the file's `[[rotor]]` entries (a
/// mirrored entry shares its factors with its mirror image).
pub fn apply(file: &AircraftFile, d: &Draw) -> AircraftFile {
    let mut f = file.clone();
    let a = &mut f.airframe;
    // The second moments ∫x² dm, ∫y² dm, ∫z² dm (each ≥ 0 for a real body) are scaled,
    // so the principal moments keep the triangle inequality and each stays within the
    // factors' range.
    let i = &mut a.inertia;
    let (ixx, iyy, izz) = (i.ixx_kgm2, i.iyy_kgm2, i.izz_kgm2);
    let sx = 0.5 * (iyy + izz - ixx) * d.inertia_factors[0];
    let sy = 0.5 * (ixx + izz - iyy) * d.inertia_factors[1];
    let sz = 0.5 * (ixx + iyy - izz) * d.inertia_factors[2];
    i.ixx_kgm2 = sy + sz;
    i.iyy_kgm2 = sx + sz;
    i.izz_kgm2 = sx + sy;
    a.cg_m[0] += d.cg_offset_m[0];
    a.cg_m[2] += d.cg_offset_m[1];
    for (i, r) in f.rotors.iter_mut().enumerate() {
        let pick = |v: &[f64]| v.get(i).copied().unwrap_or(1.0);
        r.motor.time_constant_s *= pick(&d.motor_lag_factors);
        if let Some(t) = &mut r.tilt.time_constant_s {
            *t *= pick(&d.tilt_lag_factors);
        }
        let (kt, kq) = (pick(&d.thrust_factors), pick(&d.torque_factors));
        r.propeller.scale_coefficients(kt, kq);
    }
    for (j, s) in f.surfaces.iter_mut().enumerate() {
        s.actuator.time_constant_s *= d.surface_lag_factors.get(j).copied().unwrap_or(1.0);
    }
    f
}

/// Rise (10–90 %), overshoot and 5 % settling of a step.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StepMetrics {
    /// 10–90 % rise time \[s\] (NaN when 90 % is never reached).
    pub rise_s: f64,
    /// Overshoot (fraction of the step).
    pub overshoot: f64,
    /// Last time outside ±5 % of the step, from the step \[s\].
    pub settling_s: f64,
}

impl StepMetrics {
    /// Rise < 0.25 s, overshoot < 5 %, settling ≤ 1 s (METHODS §3.3).
    pub fn meets_rate_requirements(&self) -> bool {
        self.rise_s < 0.25 && self.overshoot < 0.05 && self.settling_s <= 1.0
    }
}

/// The metrics of `y(t)` after a step of `amplitude` at `t0`, over `(t0, t0 + window_s]`,
/// relative to `y` at the last sample at or before `t0`.
pub fn step_metrics(t: &[f64], y: &[f64], t0: f64, amplitude: f64, window_s: f64) -> StepMetrics {
    let nan = StepMetrics {
        rise_s: f64::NAN,
        overshoot: f64::NAN,
        settling_s: f64::NAN,
    };
    let Some(k0) = t.iter().rposition(|&x| x <= t0) else {
        return nan;
    };
    let post: Vec<usize> = (0..t.len().min(y.len()))
        .filter(|&k| t[k] > t0 && t[k] <= t0 + window_s)
        .collect();
    if post.is_empty() || amplitude == 0.0 {
        return nan;
    }
    let d = |k: usize| (y[k] - y[k0]) / amplitude;
    let first = |level: f64| post.iter().copied().find(|&k| d(k) >= level).map(|k| t[k]);
    let rise_s = match (first(0.1), first(0.9)) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    let overshoot = post.iter().map(|&k| d(k)).fold(f64::MIN, f64::max) - 1.0;
    let settling_s = post
        .iter()
        .filter(|&&k| (d(k) - 1.0).abs() > 0.05)
        .map(|&k| t[k] - t0)
        .fold(0.0, f64::max);
    StepMetrics {
        rise_s,
        overshoot,
        settling_s,
    }
}

/// What one sample did.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SampleOutcome {
    /// The draw.
    pub draw: Draw,
    /// Stable (module header).
    pub stable: bool,
    /// Why not, when not.
    pub reason: String,
    /// Step metrics of roll, pitch and yaw rate.
    pub steps: [StepMetrics; 3],
}

impl SampleOutcome {
    /// Every axis meets the rate requirements.
    pub fn meets_rate_requirements(&self) -> bool {
        self.steps.iter().all(StepMetrics::meets_rate_requirements)
    }
}

/// The three step scenarios of a sample (roll, pitch, yaw): the base scenario's initial
/// condition, sensors and wind, rate mode, the step of the module header.
pub fn step_scenarios(base: &Scenario) -> Result<Vec<Scenario>> {
    if base.controller_kind != "fbw" {
        return Err(Error::config(
            &base.path,
            "controller.kind",
            format!(
                "the robustness campaign flies the FBW controller, not {:?}",
                base.controller_kind
            ),
        ));
    }
    let limits = crate::fbw_config::fbw_data(&base.aircraft)?.rate_limit_radps;
    (0..3)
        .map(|axis| {
            let mut file = base.file.clone();
            file.duration_s = RUN_DURATION_S;
            file.controller.mode = Some("rate".into());
            file.failure.clear();
            file.criterion.clear();
            let stick = STEP_DEGPS.to_radians() / limits[axis];
            let (a, b) = (STEP_START_S, STEP_START_S + STEP_LENGTH_S);
            file.command = vec![CommandFile {
                channel: format!("pilot.{}", AXES[axis]),
                points: vec![[0.0, 0.0], [a, stick], [b, 0.0]],
                interpolation: Some("step".into()),
                absolute: false,
            }];
            Scenario::from_parts(
                &base.path,
                &base.text,
                file,
                base.aircraft.clone(),
                base.aircraft_text.clone(),
            )
        })
        .collect()
}

/// The step metrics of `axis` in its run, and why the run is not stable (empty: it is).
fn judge(axis: usize, traj: &Trajectory, diverged: Option<String>) -> (StepMetrics, String) {
    let t = traj.column("time").unwrap_or(&[]);
    let y = traj.column(SIGNALS[axis]).unwrap_or(&[]);
    let m = step_metrics(t, y, STEP_START_S, STEP_DEGPS, STEP_LENGTH_S);
    if let Some(d) = diverged {
        return (m, format!("{} step: {d}", AXES[axis]));
    }
    for signal in SIGNALS {
        let w = traj.column(signal).unwrap_or(&[]);
        let peak = w.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let tail = t
            .iter()
            .zip(w)
            .filter(|(tk, _)| **tk > RUN_DURATION_S - 0.5)
            .fold(0.0_f64, |a, (_, v)| a.max(v.abs()));
        if peak.is_nan() || peak >= 5.0 * STEP_DEGPS {
            return (
                m,
                format!("{} step: {signal} reached {peak:.1} deg/s", AXES[axis]),
            );
        }
        if tail.is_nan() || tail >= TAIL_FRACTION * STEP_DEGPS {
            return (
                m,
                format!(
                    "{} step: {signal} still {tail:.2} deg/s at the end",
                    AXES[axis]
                ),
            );
        }
    }
    (m, String::new())
}

/// Flies sample `k` (module header) on the three `steps` scenarios.
pub fn run_sample(steps: &[Scenario], spread: &Spread, seed: u64, k: u64) -> Result<SampleOutcome> {
    let Some(first) = steps.first() else {
        return Err(Error::Run("no step scenarios".into()));
    };
    let nominal = &first.aircraft;
    let d = draw(
        spread,
        seed,
        k,
        nominal.file.rotors.len(),
        nominal.file.surfaces.len(),
    );
    let aircraft = apply(&nominal.file, &d).build(&nominal.path)?;
    let mut metrics = [StepMetrics {
        rise_s: f64::NAN,
        overshoot: f64::NAN,
        settling_s: f64::NAN,
    }; 3];
    let mut reason = String::new();
    for (axis, nominal_steps) in steps.iter().enumerate().take(3) {
        let mut s = nominal_steps.clone();
        s.aircraft = aircraft.clone();
        let s = s.with_seed(d.sensor_seed);
        // The controller knows the nominal aircraft only.
        let mut c = controller_for(nominal_steps)?;
        let o = run(&s, c.as_mut(), &RunOptions::default())?;
        let diverged = o
            .divergence
            .as_ref()
            .map(|v| format!("diverged at {:.2} s ({})", v.time_s, v.state));
        let (m, why) = judge(axis, &o.trajectory, diverged);
        metrics[axis] = m;
        if reason.is_empty() {
            reason = why;
        }
    }
    Ok(SampleOutcome {
        draw: d,
        stable: reason.is_empty(),
        reason,
        steps: metrics,
    })
}

/// Flies samples `0..n` on all cores; `progress` is called after each.
pub fn run_campaign(
    base: &Scenario,
    spread: &Spread,
    seed: u64,
    n: u64,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<Vec<SampleOutcome>> {
    let steps = step_scenarios(base)?;
    (0..n)
        .into_par_iter()
        .map(|k| {
            let r = run_sample(&steps, spread, seed, k);
            if let Some(p) = progress {
                p();
            }
            r
        })
        .collect()
}

/// Counts of a campaign.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Samples flown.
    pub samples: usize,
    /// Stable samples.
    pub stable: usize,
    /// Samples meeting the rate requirements on all three axes.
    pub meeting_all: usize,
    /// Per axis (roll, pitch, yaw): samples meeting the rate requirements.
    pub meeting_axis: [usize; 3],
    /// Per axis: the worst rise \[s\], overshoot and settling \[s\] over the samples.
    pub worst: [StepMetrics; 3],
}

/// Summarizes `outcomes`.
pub fn summarize(outcomes: &[SampleOutcome]) -> Summary {
    let mut worst = [StepMetrics {
        rise_s: 0.0,
        overshoot: f64::NEG_INFINITY,
        settling_s: 0.0,
    }; 3];
    let mut meeting_axis = [0; 3];
    for o in outcomes {
        for axis in 0..3 {
            let m = o.steps[axis];
            if m.meets_rate_requirements() {
                meeting_axis[axis] += 1;
            }
            let w = &mut worst[axis];
            // NaN (never reached 90 %) counts as the worst rise.
            w.rise_s = if m.rise_s.is_nan() || w.rise_s.is_nan() {
                f64::NAN
            } else {
                w.rise_s.max(m.rise_s)
            };
            w.overshoot = w.overshoot.max(m.overshoot);
            w.settling_s = w.settling_s.max(m.settling_s);
        }
    }
    Summary {
        samples: outcomes.len(),
        stable: outcomes.iter().filter(|o| o.stable).count(),
        meeting_all: outcomes
            .iter()
            .filter(|o| o.meets_rate_requirements())
            .count(),
        meeting_axis,
        worst,
    }
}

/// The samples as CSV (one row per sample: the draw's scalars, stability, metrics).
pub fn outcomes_csv(outcomes: &[SampleOutcome]) -> String {
    let mut s = String::from(
        "sample,sensor_seed,second_moment_x,second_moment_y,second_moment_z,cg_dx_m,cg_dz_m,\
         motor_lag_min,motor_lag_max,thrust_min,thrust_max,stable,reason",
    );
    for a in AXES {
        let _ = write!(s, ",{a}_rise_s,{a}_overshoot,{a}_settling_s,{a}_meets");
    }
    s.push('\n');
    let span = |v: &[f64]| {
        (
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    for o in outcomes {
        let d = &o.draw;
        let (ml, mh) = span(&d.motor_lag_factors);
        let (tl, th) = span(&d.thrust_factors);
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{ml},{mh},{tl},{th},{},\"{}\"",
            d.sample,
            d.sensor_seed,
            d.inertia_factors[0],
            d.inertia_factors[1],
            d.inertia_factors[2],
            d.cg_offset_m[0],
            d.cg_offset_m[1],
            o.stable,
            o.reason.replace('"', "'")
        );
        for m in &o.steps {
            let _ = write!(
                s,
                ",{},{},{},{}",
                m.rise_s,
                m.overshoot,
                m.settling_s,
                m.meets_rate_requirements()
            );
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_metrics_of_a_first_order_response_match_the_closed_form() {
        // y = 1 − e^{−t/τ}: rise 10–90 % = τ ln 9, no overshoot, 5 % settling τ ln 20.
        let tau = 0.1;
        let t: Vec<f64> = (0..3000).map(|k| k as f64 * 1e-3).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&x| {
                if x <= 1.0 {
                    0.0
                } else {
                    1.0 - (-(x - 1.0) / tau).exp()
                }
            })
            .collect();
        let m = step_metrics(&t, &y, 1.0, 1.0, 1.5);
        assert!((m.rise_s - tau * 9f64.ln()).abs() < 2e-3, "{m:?}");
        assert!(m.overshoot <= 0.0 && m.overshoot > -1e-3, "{m:?}");
        assert!((m.settling_s - tau * 20f64.ln()).abs() < 2e-3, "{m:?}");
    }

    #[test]
    fn draws_stay_inside_their_spreads_and_depend_only_on_seed_and_sample() {
        let sp = Spread::default();
        for k in 0..200 {
            let d = draw(&sp, 7, k, 8, 4);
            assert_eq!(d, draw(&sp, 7, k, 8, 4));
            assert!(d.inertia_factors.iter().all(|f| (0.9..=1.1).contains(f)));
            assert!(d.cg_offset_m.iter().all(|o| o.abs() <= 0.04));
            assert!(d.motor_lag_factors.iter().all(|f| (0.7..=1.3).contains(f)));
            assert!(d.thrust_factors.iter().all(|f| (0.9..=1.1).contains(f)));
            assert_eq!(d.surface_lag_factors.len(), 4);
        }
        assert_ne!(draw(&sp, 7, 0, 8, 4), draw(&sp, 7, 1, 8, 4));
    }
}
