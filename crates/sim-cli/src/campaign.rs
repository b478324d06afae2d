//! Monte Carlo robustness campaigns: one scenario flown N times, each run with its own
//! draw of the uncertain inputs, and one table of outcomes.
//!
//! # What each run draws
//! Run `k` of a campaign with seed `S` draws, from its own generator
//! [`fdm_core::random::stream`]`(S, k)` and always in this order (so a run does not depend
//! on how many runs there are, nor on which machine or thread flies it):
//! 1. the sensor seed (noise, dropouts) and the wind seed (Dryden turbulence), 64 bits each;
//! 2. one factor `1 + p (2U − 1)`, `U` uniform on `[0, 1)`, per entry of [`PARAMETERS`]
//!    (`p` = [`CampaignSettings::parameter_spread`], 0.10 for ±10 %), applied to the
//!    aircraft file's values before the aircraft is built and validated;
//! 3. a rotor failure: `U < f` ([`CampaignSettings::rotor_failure_fraction`]) fails a rotor
//!    chosen uniformly among the aircraft's rotors, at a time uniform in
//!    [`CampaignSettings::failure_window_s`] (`rotor_out`, as a `[[failure]]` of the file).
//!
//! The perturbed aircraft is the plant only: the flight controller is built from the
//! nominal aircraft's data (it does not know the draw), and the run starts from the trim
//! of the perturbed aircraft. Turbulence of [`CampaignSettings::turbulence`] is added when
//! the scenario has none.
//!
//! # What each run reports ([`CampaignRecord`])
//! The draw, then: `diverged` (the SIL runner's divergence: a non-finite state, a speed,
//! body rate or rotor speed beyond its bound), `non_finite` (a non-finite state, or a
//! non-finite value of a logged state signal), `ground_contact` (the height above the
//! ground reached 0), `crashed` (diverged or ground contact), each criterion's pass/fail and
//! margin, and the worst altitude deviation `max_t |h(t) − h(0)|` over the samples flown.
//!
//! [`run_campaign`] flies the runs on all cores (rayon); [`Campaign::run_one`] flies one, and is what
//! the Python layer fans out over a Dask cluster: the records are the same wherever a run
//! is flown. [`Campaign::replay`] flies one run again with a log, figure and summary
//! (`tiltsim campaign … --replay K`), to look at a run the table flags.
use crate::aircraft_file::{Aircraft, AircraftFile};
use crate::controller::Controller;
use crate::error::{Error, Result};
use crate::run_cli::{controller_for, fly_with};
use crate::scenario_file::{FailureFile, Scenario, TurbulenceFile};
use crate::sil_run::{run, RunOptions, RunOutcome};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// The aircraft-file values a campaign scales, in draw order (each by its own factor).
/// The airframe's inertia tensor is scaled as a whole (every moment and product by one
/// factor, a change of the radii of gyration): scaling the principal moments apart can
/// break the triangle inequality of a flat airframe (`I_zz ≈ I_xx + I_yy`), which no real
/// body has and the aircraft file's validation refuses.
pub const PARAMETERS: [&str; 8] = [
    "airframe.mass_kg",
    "airframe.inertia",
    "aero.c_d0",
    "aero.c_l_per_rad",
    "aero.c_mq",
    "rotors.propeller.thrust",
    "rotors.propeller.torque",
    "rotors.motor.time_constant_s",
];

/// How a campaign samples its runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CampaignSettings {
    /// Number of runs.
    pub runs: u64,
    /// Campaign seed: run `k` draws from stream `(seed, k)`.
    pub seed: u64,
    /// Relative half-width `p` of the parameter factors `U(1 − p, 1 + p)` (0 … 0.5).
    pub parameter_spread: f64,
    /// Fraction of the runs that lose a rotor (0 … 1).
    pub rotor_failure_fraction: f64,
    /// Window of the failure time \[s\] (default: the middle half of the run).
    pub failure_window_s: Option<[f64; 2]>,
    /// Turbulence severity added when the scenario has none: `light`, `moderate`,
    /// `severe` (none: the scenario's wind as it is).
    pub turbulence: Option<String>,
    /// Simulated time of each run \[s\] (none: the scenario's).
    pub duration_s: Option<f64>,
}

impl Default for CampaignSettings {
    fn default() -> Self {
        Self {
            runs: 100,
            seed: 1,
            parameter_spread: 0.10,
            rotor_failure_fraction: 0.25,
            failure_window_s: None,
            turbulence: None,
            duration_s: None,
        }
    }
}

/// A campaign: the scenario as written (texts, so that any machine can rebuild it) and
/// how its runs are sampled.
#[derive(Clone, Debug)]
pub struct Campaign {
    /// The scenario file's path (for messages and relative paths).
    pub scenario_path: std::path::PathBuf,
    /// The nominal scenario.
    pub nominal: Scenario,
    /// The sampling.
    pub settings: CampaignSettings,
}

/// A campaign as self-contained data: the scenario and aircraft files' texts and the
/// sampling, so that a machine without the files can rebuild it ([`Campaign::from_spec`]);
/// serialized as JSON to ship to the workers of a cluster.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    /// The scenario file's path as given (relative aircraft paths resolve against it).
    pub scenario_path: String,
    /// The scenario file's text.
    pub scenario_text: String,
    /// The aircraft file's text.
    pub aircraft_text: String,
    /// The sampling.
    pub settings: CampaignSettings,
}

/// The draw of one run (module header).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSample {
    /// Run index (0-based).
    pub run: u64,
    /// Seed of the sensors.
    pub sensor_seed: u64,
    /// Seed of the turbulence.
    pub wind_seed: u64,
    /// Factor on each of [`PARAMETERS`].
    pub factors: [f64; PARAMETERS.len()],
    /// The failed rotor (1-based model number), if any.
    pub failed_rotor: Option<usize>,
    /// Its failure time \[s\] (NaN when no rotor fails).
    pub failure_time_s: f64,
}

/// The outcome of one run (module header).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CampaignRecord {
    /// What was drawn.
    pub sample: RunSample,
    /// The runner stopped the run as diverged.
    pub diverged: bool,
    /// A non-finite state or logged state signal.
    pub non_finite: bool,
    /// The height above the ground reached 0.
    pub ground_contact: bool,
    /// Diverged or ground contact.
    pub crashed: bool,
    /// Every criterion passed (and the run completed).
    pub criteria_passed: bool,
    /// Names of the failed criteria.
    pub failed_criteria: Vec<String>,
    /// Margin of each criterion, in the scenario's order.
    pub margins: Vec<f64>,
    /// `max |h(t) − h(0)|` over the samples \[m\].
    pub worst_altitude_deviation_m: f64,
    /// Simulated time \[s\].
    pub simulated_s: f64,
    /// The divergence, as text (empty when none).
    pub divergence: String,
}

impl CampaignRecord {
    /// Completed without a crash and met every criterion.
    pub fn passed(&self) -> bool {
        !self.crashed && !self.non_finite && self.criteria_passed
    }
}

fn severity_ok(path: &Path, s: &str) -> Result<()> {
    match s {
        "light" | "moderate" | "severe" => Ok(()),
        other => Err(Error::config(
            path,
            "turbulence",
            format!("unknown severity {other:?}: expected light, moderate or severe"),
        )),
    }
}

impl Campaign {
    /// A campaign of the scenario at `path`, with its settings checked.
    pub fn load(path: &Path, settings: CampaignSettings) -> Result<Self> {
        let nominal = Scenario::load(path)?;
        Self::new(nominal, settings)
    }

    /// A campaign of scenario text with its aircraft file's text (nothing read from disk).
    pub fn from_texts(
        path: &Path,
        scenario_text: &str,
        aircraft_text: &str,
        settings: CampaignSettings,
    ) -> Result<Self> {
        let nominal = Scenario::parse_texts(path, scenario_text, aircraft_text)?;
        Self::new(nominal, settings)
    }

    /// The campaign rebuilt from its [`CampaignSpec`] (nothing read from disk).
    pub fn from_spec(spec: &CampaignSpec) -> Result<Self> {
        Self::from_texts(
            Path::new(&spec.scenario_path),
            &spec.scenario_text,
            &spec.aircraft_text,
            spec.settings.clone(),
        )
    }

    /// The campaign as self-contained data.
    pub fn spec(&self) -> CampaignSpec {
        CampaignSpec {
            scenario_path: self.scenario_path.display().to_string(),
            scenario_text: self.nominal.text.clone(),
            aircraft_text: self.nominal.aircraft_text.clone(),
            settings: self.settings.clone(),
        }
    }

    /// Checks `settings` against `nominal` (errors name the setting).
    pub fn new(nominal: Scenario, settings: CampaignSettings) -> Result<Self> {
        let bad = |key: &str, reason: String| Error::config(Path::new("<campaign>"), key, reason);
        let s = &settings;
        if !(0.0..=0.5).contains(&s.parameter_spread) {
            return Err(bad(
                "parameter_spread",
                format!("must be in [0, 0.5], got {}", s.parameter_spread),
            ));
        }
        if !(0.0..=1.0).contains(&s.rotor_failure_fraction) {
            return Err(bad(
                "rotor_failure_fraction",
                format!("must be in [0, 1], got {}", s.rotor_failure_fraction),
            ));
        }
        if let Some(t) = &s.turbulence {
            severity_ok(Path::new("<campaign>"), t)?;
        }
        let duration = match s.duration_s {
            Some(d) if !(d.is_finite() && d > 0.0) => {
                return Err(bad(
                    "duration_s",
                    format!("must be positive and finite, got {d}"),
                ))
            }
            Some(d) => d,
            None => nominal.duration_s,
        };
        if let Some([a, b]) = s.failure_window_s {
            if !(a.is_finite() && b.is_finite() && 0.0 <= a && a <= b && b <= duration) {
                return Err(bad(
                    "failure_window_s",
                    format!(
                        "must be ordered times within the run [0, {duration}] s, got [{a}, {b}]"
                    ),
                ));
            }
        }
        let c = Self {
            scenario_path: nominal.path.clone(),
            nominal,
            settings,
        };
        // The unperturbed run must build (a scenario failure past a shortened duration,
        // a bad turbulence setting): fail before anything flies.
        c.scenario_for(&c.sample(0))?;
        Ok(c)
    }

    /// Simulated time of each run \[s\].
    pub fn duration_s(&self) -> f64 {
        self.settings.duration_s.unwrap_or(self.nominal.duration_s)
    }

    /// The failure-time window \[s\].
    pub fn failure_window_s(&self) -> [f64; 2] {
        let d = self.duration_s();
        self.settings
            .failure_window_s
            .unwrap_or([0.25 * d, 0.75 * d])
    }

    /// The draw of run `k` (module header).
    pub fn sample(&self, k: u64) -> RunSample {
        let mut g = fdm_core::random::stream(self.settings.seed, k);
        let sensor_seed = g.next_u64();
        let wind_seed = g.next_u64();
        let p = self.settings.parameter_spread;
        let mut factors = [1.0; PARAMETERS.len()];
        for f in &mut factors {
            *f = 1.0 + p * (2.0 * g.uniform() - 1.0);
        }
        let fails = g.uniform() < self.settings.rotor_failure_fraction;
        let rotors = self.nominal.aircraft.model.rotors_used().max(1);
        let rotor = ((g.uniform() * rotors as f64) as usize).min(rotors - 1);
        let [a, b] = self.failure_window_s();
        let time = a + (b - a) * g.uniform();
        RunSample {
            run: k,
            sensor_seed,
            wind_seed,
            factors,
            failed_rotor: fails.then_some(rotor + 1),
            failure_time_s: if fails { time } else { f64::NAN },
        }
    }

    /// The aircraft file with the draw's factors applied.
    fn perturbed_aircraft(&self, sample: &RunSample) -> Result<Aircraft> {
        let a = &self.nominal.aircraft;
        let mut f: AircraftFile = a.file.clone();
        let k = &sample.factors;
        f.airframe.mass_kg *= k[0];
        let i = &mut f.airframe.inertia;
        for m in [
            &mut i.ixx_kgm2,
            &mut i.iyy_kgm2,
            &mut i.izz_kgm2,
            &mut i.ixy_kgm2,
            &mut i.ixz_kgm2,
            &mut i.iyz_kgm2,
        ] {
            *m *= k[1];
        }
        f.aero.c_d0 *= k[2];
        f.aero.c_l_per_rad *= k[3];
        f.aero.c_mq *= k[4];
        for r in &mut f.rotors {
            r.propeller.scale_coefficients(k[5], k[6]);
            r.motor.time_constant_s *= k[7];
        }
        f.build(&a.path)
    }

    /// The scenario run `sample` flies (module header).
    pub fn scenario_for(&self, sample: &RunSample) -> Result<Scenario> {
        let n = &self.nominal;
        let mut file = n.file.clone();
        if let Some(d) = self.settings.duration_s {
            file.duration_s = d;
        }
        if file.wind.turbulence.is_none() {
            if let Some(sev) = &self.settings.turbulence {
                file.wind.turbulence = Some(TurbulenceFile {
                    severity: sev.clone(),
                    wingspan_m: None,
                });
            }
        }
        if let Some(r) = sample.failed_rotor {
            file.failure.push(FailureFile {
                time_s: sample.failure_time_s,
                kind: "rotor_out".into(),
                target: r.to_string(),
                factor: None,
                rest_deg: None,
                offset: None,
            });
        }
        let aircraft = self.perturbed_aircraft(sample)?;
        let s = Scenario::from_parts(&n.path, &n.text, file, aircraft, n.aircraft_text.clone())?;
        Ok(s.with_seeds(sample.sensor_seed, sample.wind_seed))
    }

    /// The controller of every run: built from the nominal aircraft.
    fn controller(&self) -> Result<Box<dyn Controller + Send>> {
        controller_for(&self.nominal)
    }

    /// Flies run `k` and reports it (module header).
    pub fn run_one(&self, k: u64) -> Result<CampaignRecord> {
        let sample = self.sample(k);
        let s = self.scenario_for(&sample)?;
        let mut controller = self.controller()?;
        let o = run(&s, controller.as_mut(), &RunOptions::default())?;
        Ok(Self::record(sample, &o))
    }

    /// Flies run `k` again with the outputs of `tiltsim run` in `dir` (the log if `log`,
    /// the figure if `plot`, the summary): the same draw, plant and controller as
    /// [`Self::run_one`], so the same record, which is returned with the outcome.
    pub fn replay(
        &self,
        k: u64,
        dir: &Path,
        log: bool,
        plot: bool,
        progress: Option<&(dyn Fn(f64) + Sync)>,
    ) -> Result<(CampaignRecord, RunOutcome)> {
        let sample = self.sample(k);
        let s = self.scenario_for(&sample)?;
        let mut controller = self.controller()?;
        let o = fly_with(&s, controller.as_mut(), Some(dir), log, plot, progress)?;
        Ok((Self::record(sample, &o), o))
    }

    /// The record of a run flown with the draw `sample`.
    fn record(sample: RunSample, o: &RunOutcome) -> CampaignRecord {
        let traj = &o.trajectory;
        let col = |name: &str| traj.column(name).unwrap_or(&[]);
        let alt = col("altitude_m");
        let worst_altitude_deviation_m = match alt.first() {
            Some(h0) => alt.iter().map(|h| (h - h0).abs()).fold(0.0, f64::max),
            None => f64::NAN,
        };
        let ground_contact = col("height_m").iter().any(|h| *h <= 0.0);
        const STATE_SIGNALS: [&str; 10] = [
            "altitude_m",
            "north_m",
            "east_m",
            "airspeed_mps",
            "roll_deg",
            "pitch_deg",
            "yaw_deg",
            "p_degps",
            "q_degps",
            "r_degps",
        ];
        let non_finite_divergence = o.divergence.as_ref().is_some_and(|d| !d.value.is_finite());
        let non_finite = non_finite_divergence
            || STATE_SIGNALS
                .iter()
                .any(|n| col(n).iter().any(|v| !v.is_finite()));
        let diverged = o.divergence.is_some();
        CampaignRecord {
            sample,
            diverged,
            non_finite,
            ground_contact,
            crashed: diverged || ground_contact,
            criteria_passed: o.passed(),
            failed_criteria: o
                .criteria
                .iter()
                .filter(|c| !c.passed)
                .map(|c| c.name.clone())
                .collect(),
            margins: o.criteria.iter().map(|c| c.margin).collect(),
            worst_altitude_deviation_m,
            simulated_s: o.simulated_s,
            divergence: o
                .divergence
                .as_ref()
                .map(|d| d.to_string())
                .unwrap_or_default(),
        }
    }

    /// Flies runs `0 … runs − 1` on all cores; `progress` is called with the number of
    /// runs done after each run. The records are in run order.
    pub fn run_all(&self, progress: Option<&(dyn Fn(u64) + Sync)>) -> Result<Vec<CampaignRecord>> {
        let done = std::sync::atomic::AtomicU64::new(0);
        (0..self.settings.runs)
            .into_par_iter()
            .map(|k| {
                let r = self.run_one(k);
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if let Some(p) = progress {
                    p(n);
                }
                r
            })
            .collect()
    }

    /// The criteria's names, in the records' margin order.
    pub fn criteria_names(&self) -> Vec<String> {
        self.nominal
            .criteria
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }
}

/// Flies `campaign` on all cores (see [`Campaign::run_all`]).
pub fn run_campaign(
    campaign: &Campaign,
    progress: Option<&(dyn Fn(u64) + Sync)>,
) -> Result<Vec<CampaignRecord>> {
    campaign.run_all(progress)
}

/// Totals over a campaign's records.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CampaignSummary {
    /// Runs.
    pub runs: usize,
    /// Runs with a rotor failure.
    pub rotor_failures: usize,
    /// Crashed runs (diverged or ground contact).
    pub crashes: usize,
    /// Runs with a non-finite state.
    pub non_finite: usize,
    /// Runs that failed at least one criterion.
    pub criteria_failures: usize,
    /// Per criterion: its name and the number of runs that failed it.
    pub failures_by_criterion: Vec<(String, usize)>,
    /// Largest worst altitude deviation \[m\], and its run.
    pub worst_altitude_deviation_m: f64,
    /// The run of that deviation.
    pub worst_altitude_deviation_run: u64,
    /// Median of the runs' worst altitude deviations \[m\].
    pub median_altitude_deviation_m: f64,
    /// The same over the runs with a rotor failure \[m\].
    pub worst_altitude_deviation_with_failure_m: f64,
}

/// Totals of `records` of a campaign with criteria `criteria`.
pub fn summarize(criteria: &[String], records: &[CampaignRecord]) -> CampaignSummary {
    let mut dev: Vec<f64> = records
        .iter()
        .map(|r| r.worst_altitude_deviation_m)
        .collect();
    dev.sort_by(f64::total_cmp);
    let median = if dev.is_empty() {
        f64::NAN
    } else if dev.len() % 2 == 1 {
        dev[dev.len() / 2]
    } else {
        0.5 * (dev[dev.len() / 2 - 1] + dev[dev.len() / 2])
    };
    let worst = records.iter().max_by(|a, b| {
        a.worst_altitude_deviation_m
            .total_cmp(&b.worst_altitude_deviation_m)
    });
    CampaignSummary {
        runs: records.len(),
        rotor_failures: records
            .iter()
            .filter(|r| r.sample.failed_rotor.is_some())
            .count(),
        crashes: records.iter().filter(|r| r.crashed).count(),
        non_finite: records.iter().filter(|r| r.non_finite).count(),
        criteria_failures: records.iter().filter(|r| !r.criteria_passed).count(),
        failures_by_criterion: criteria
            .iter()
            .map(|c| {
                (
                    c.clone(),
                    records
                        .iter()
                        .filter(|r| r.failed_criteria.contains(c))
                        .count(),
                )
            })
            .collect(),
        worst_altitude_deviation_m: worst.map_or(f64::NAN, |r| r.worst_altitude_deviation_m),
        worst_altitude_deviation_run: worst.map_or(0, |r| r.sample.run),
        median_altitude_deviation_m: median,
        worst_altitude_deviation_with_failure_m: records
            .iter()
            .filter(|r| r.sample.failed_rotor.is_some())
            .map(|r| r.worst_altitude_deviation_m)
            .fold(f64::NAN, f64::max),
    }
}

/// The summary as text.
pub fn format_summary(name: &str, s: &CampaignSummary) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{name}: {} runs ({} with a rotor failure): {} crashed, {} non-finite, {} failed a criterion",
        s.runs, s.rotor_failures, s.crashes, s.non_finite, s.criteria_failures
    );
    for (c, n) in &s.failures_by_criterion {
        let _ = writeln!(t, "  {c}: failed in {n} runs");
    }
    let _ = writeln!(
        t,
        "  worst altitude deviation {:.3} m (run {}), median {:.3} m, worst with a rotor failure {:.3} m",
        s.worst_altitude_deviation_m,
        s.worst_altitude_deviation_run,
        s.median_altitude_deviation_m,
        s.worst_altitude_deviation_with_failure_m
    );
    t
}

/// The column names of [`campaign_csv`].
pub fn csv_columns(criteria: &[String]) -> Vec<String> {
    let mut c: Vec<String> = ["run", "sensor_seed", "wind_seed"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    c.extend(PARAMETERS.iter().map(|p| format!("factor:{p}")));
    c.extend(
        [
            "failed_rotor",
            "failure_time_s",
            "diverged",
            "non_finite",
            "ground_contact",
            "crashed",
            "criteria_passed",
            "worst_altitude_deviation_m",
            "simulated_s",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    c.extend(criteria.iter().map(|n| format!("margin:{n}")));
    c.push("divergence".into());
    c
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// One row per run ([`csv_columns`]); floats in Rust's shortest round-trip form, so that
/// reading the table back gives the recorded values exactly; `failed_rotor` 0 for none.
pub fn campaign_csv(criteria: &[String], records: &[CampaignRecord]) -> String {
    let mut t = csv_columns(criteria)
        .iter()
        .map(|c| csv_field(c))
        .collect::<Vec<_>>()
        .join(",");
    t.push('\n');
    for r in records {
        let s = &r.sample;
        let _ = write!(t, "{},{},{}", s.run, s.sensor_seed, s.wind_seed);
        for f in &s.factors {
            let _ = write!(t, ",{f:?}");
        }
        let _ = write!(
            t,
            ",{},{:?},{},{},{},{},{},{:?},{:?}",
            s.failed_rotor.unwrap_or(0),
            s.failure_time_s,
            r.diverged,
            r.non_finite,
            r.ground_contact,
            r.crashed,
            r.criteria_passed,
            r.worst_altitude_deviation_m,
            r.simulated_s
        );
        for m in &r.margins {
            let _ = write!(t, ",{m:?}");
        }
        let _ = writeln!(t, ",{}", csv_field(&r.divergence));
    }
    t
}

/// The campaign as JSON: settings, summary and records.
pub fn campaign_json(
    campaign: &Campaign,
    records: &[CampaignRecord],
    summary: &CampaignSummary,
) -> String {
    #[derive(Serialize)]
    struct Doc<'a> {
        scenario: String,
        settings: &'a CampaignSettings,
        parameters: &'a [&'a str],
        criteria: Vec<String>,
        summary: &'a CampaignSummary,
        records: &'a [CampaignRecord],
    }
    let doc = Doc {
        scenario: campaign.scenario_path.display().to_string(),
        settings: &campaign.settings,
        parameters: &PARAMETERS,
        criteria: campaign.criteria_names(),
        summary,
        records,
    };
    // NaN is not JSON: serde_json writes null for it.
    serde_json::to_string_pretty(&doc).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}
