//! The level-flight envelope over airspeed × tilt (`tiltsim envelope`, METHODS §1.5).
//!
//! Each grid point is a level-flight trim ([`crate::trim_presets::Preset::Level`]) with
//! every tilting rotor at the point's tilt and pitch, the pitch surfaces and the rotor
//! speed groups as unknowns, solved over the grid in parallel ([`crate::trim_grid`], one
//! speed line per tilt, warm-started along the line). Per point: whether it trims, the
//! residual, pitch, pitch-surface deflection, peak rotor speed share, and the load
//! factors `η_airframe`, `η_propellers` ([`fdm_core::tiltrotor::Outputs`]).
//!
//! Per airspeed: the trimmable tilt range `δ_min(v) … δ_max(v)` (lowest and highest grid
//! tilt that trims) and the flight phase of METHODS §1.5 from the largest available
//! airframe load factor `η_airframe,max = q̄ S C_L,max / W = (v / v_stall)²`: hover below
//! 0.1, transition 0.1 … 1.44, cruise above 1.44 (C_L,max and the stall speed as in
//! [`crate::aircraft_report`], at the envelope's altitude).
//!
//! Output: `envelope.csv` (one row per grid point), `envelope_speeds.csv` (one row per
//! airspeed) and the chart `envelope.svg` / `envelope.png` ([`crate::plot::envelope`]).
use crate::aircraft_file::Aircraft;
use crate::aircraft_report::{lift_coefficient_max, mass_at};
use crate::error::{Error, Result};
use crate::output::write_atomic;
use crate::trim_grid::{level_lines, trim_grid};
use crate::trim_presets::{environment_at, pitch_surface_mask, DEFAULT_MAX_PITCH_RAD};
use crate::trim_report::TrimOutcome;
use fdm_core::earth::STANDARD_GRAVITY_MPS2;
use fdm_core::trim::Status;
use std::fmt::Write;
use std::path::{Path, PathBuf};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Airframe load factor below which the phase is hover (METHODS §1.5).
pub const HOVER_ETA: f64 = 0.1;
/// Airframe load factor above which the phase is cruise (METHODS §1.5).
pub const CRUISE_ETA: f64 = 1.44;

/// Flight phase by the largest available airframe load factor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// `η_airframe,max < 0.1`.
    Hover,
    /// `0.1 ≤ η_airframe,max ≤ 1.44`.
    Transition,
    /// `η_airframe,max > 1.44`.
    Cruise,
}

impl Phase {
    /// The phase of a largest available airframe load factor.
    pub fn of(eta_airframe_max: f64) -> Self {
        if eta_airframe_max < HOVER_ETA {
            Self::Hover
        } else if eta_airframe_max <= CRUISE_ETA {
            Self::Transition
        } else {
            Self::Cruise
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hover => "hover",
            Self::Transition => "transition",
            Self::Cruise => "cruise",
        }
    }
}

/// A grid range `start:stop:step`: `start + k·step` for every k that stays at or below
/// `stop` (`stop` included when it is on the grid).
pub fn parse_range(option: &str, text: &str) -> Result<Vec<f64>> {
    let bad = |reason: String| Error::config(&PathBuf::from("<command line>"), option, reason);
    let parts: Vec<&str> = text.split(':').collect();
    if parts.len() != 3 {
        return Err(bad(format!("expected start:stop:step, got {text:?}")));
    }
    let num = |s: &str| -> Result<f64> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(format!("{s:?} is not a finite number (in {text:?})")))
    };
    let (a, b, h) = (num(parts[0])?, num(parts[1])?, num(parts[2])?);
    if h <= 0.0 || b < a {
        return Err(bad(format!(
            "needs start ≤ stop and a positive step, got {text:?}"
        )));
    }
    // Every point up to `stop` (with a round-off allowance of 1e-9 step).
    let n = ((b - a) / h + 1e-9).floor() as usize + 1;
    if n > 10_000 {
        return Err(bad(format!("{n} points is too many (at most 10000)")));
    }
    Ok((0..n).map(|i| a + h * i as f64).collect())
}

/// What to sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvelopeSpec {
    /// Airspeeds \[m/s\].
    pub speeds_mps: Vec<f64>,
    /// Tilts of the tilting rotors \[rad\].
    pub tilts_rad: Vec<f64>,
    /// Altitude \[m\].
    pub altitude_m: f64,
    /// Pitch limit \[rad\].
    pub max_pitch_rad: f64,
}

impl Default for EnvelopeSpec {
    fn default() -> Self {
        Self {
            speeds_mps: (0..=30).map(f64::from).collect(),
            tilts_rad: (0..=18).map(|i| f64::from(5 * i) * DEG).collect(),
            altitude_m: 0.0,
            max_pitch_rad: DEFAULT_MAX_PITCH_RAD,
        }
    }
}

/// One grid point.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvelopePoint {
    /// Airspeed \[m/s\].
    pub speed_mps: f64,
    /// Tilt \[rad\].
    pub tilt_rad: f64,
    /// Solver status.
    pub status: Status,
    /// `‖S‖₂` (g units).
    pub residual: f64,
    /// Newton iterations.
    pub iterations: usize,
    /// Pitch \[rad\].
    pub pitch_rad: f64,
    /// Pitch-surface deflection \[rad\].
    pub pitch_surface_rad: f64,
    /// Rotor speeds \[rev/s\].
    pub rotor_speed_revps: Vec<f64>,
    /// Peak rotor speed share of the motor maximum \[-\].
    pub peak_speed_fraction: f64,
    /// Airframe load factor \[-\].
    pub airframe_load_factor: f64,
    /// Propeller load factor \[-\].
    pub propeller_load_factor: f64,
}

impl EnvelopePoint {
    /// True when the point trims.
    pub fn trimmed(&self) -> bool {
        self.status == Status::Converged
    }
}

/// The envelope at one airspeed.
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedSummary {
    /// Airspeed \[m/s\].
    pub speed_mps: f64,
    /// Lowest trimmable tilt \[rad\] (`None`: none trims).
    pub tilt_min_rad: Option<f64>,
    /// Highest trimmable tilt \[rad\].
    pub tilt_max_rad: Option<f64>,
    /// Number of trimmable tilts.
    pub trimmed: usize,
    /// `q̄ S C_L,max / W` \[-\].
    pub eta_airframe_max: f64,
    /// Phase.
    pub phase: Phase,
}

/// A computed envelope.
#[derive(Clone, Debug, PartialEq)]
pub struct Envelope {
    /// Aircraft name.
    pub aircraft: String,
    /// Rotor names.
    pub rotor_names: Vec<String>,
    /// The sweep.
    pub spec: EnvelopeSpec,
    /// Points, tilt-major (each tilt's speed line in order).
    pub points: Vec<EnvelopePoint>,
    /// Per airspeed.
    pub speeds: Vec<SpeedSummary>,
    /// Weight \[N\].
    pub weight_n: f64,
    /// `C_L,max` \[-\].
    pub cl_max: f64,
    /// Stall speed at the altitude \[m/s\].
    pub stall_speed_mps: f64,
    /// Airspeed where `η_airframe,max = 0.1` \[m/s\].
    pub hover_limit_mps: f64,
    /// Airspeed where `η_airframe,max = 1.44` \[m/s\].
    pub cruise_from_mps: f64,
}

fn point_of(a: &Aircraft, v: f64, t: f64, o: &TrimOutcome) -> EnvelopePoint {
    let pm = pitch_surface_mask(a);
    let j = pm.trailing_zeros() as usize;
    let n = a.model.rotors_used();
    EnvelopePoint {
        speed_mps: v,
        tilt_rad: t,
        status: o.result.status,
        residual: o.result.residual_norm,
        iterations: o.result.iterations,
        pitch_rad: o.outputs.flight.q_nb.to_euler().pitch_rad,
        pitch_surface_rad: if pm != 0 {
            o.result.state.surface_rad[j]
        } else {
            0.0
        },
        rotor_speed_revps: o.result.state.rotor_speed_revps[..n].to_vec(),
        peak_speed_fraction: o.peak_speed_fraction(a),
        airframe_load_factor: o.outputs.airframe_load_factor,
        propeller_load_factor: o.outputs.propeller_load_factor,
    }
}

/// Computes the envelope of `a` over `spec` (module header).
pub fn envelope(a: &Aircraft, spec: &EnvelopeSpec) -> Result<Envelope> {
    if spec.speeds_mps.is_empty() || spec.tilts_rad.is_empty() {
        return Err(Error::config(
            &PathBuf::from("<command line>"),
            "--speeds",
            "the grid is empty",
        ));
    }
    let lines = level_lines(
        &spec.speeds_mps,
        &spec.tilts_rad,
        &[spec.altitude_m],
        spec.max_pitch_rad,
    );
    let solved = trim_grid(a, &lines, true)?;
    let mut points = Vec::new();
    for (t, line) in spec.tilts_rad.iter().zip(&solved) {
        for (v, o) in spec.speeds_mps.iter().zip(line) {
            points.push(point_of(a, *v, *t, o));
        }
    }
    let env = environment_at(spec.altitude_m);
    let rho = env.atmosphere.at_geometric(spec.altitude_m).density_kgpm3;
    let mass = mass_at(&a.model, &a.hover_tilts_rad()).mass_kg;
    let weight = mass * STANDARD_GRAVITY_MPS2;
    let (cl_max, _) = lift_coefficient_max(&a.model.aero);
    let s = a.model.aero.reference_area_m2;
    let eta_max = |v: f64| 0.5 * rho * v * v * s * cl_max / weight;
    let speed_at = |eta: f64| (2.0 * eta * weight / (rho * s * cl_max)).sqrt();
    let nv = spec.speeds_mps.len();
    let speeds = spec
        .speeds_mps
        .iter()
        .enumerate()
        .map(|(k, &v)| {
            let ok: Vec<f64> = (0..spec.tilts_rad.len())
                .map(|ti| &points[ti * nv + k])
                .filter(|p| p.trimmed())
                .map(|p| p.tilt_rad)
                .collect();
            let e = eta_max(v);
            SpeedSummary {
                speed_mps: v,
                tilt_min_rad: ok.iter().copied().reduce(f64::min),
                tilt_max_rad: ok.iter().copied().reduce(f64::max),
                trimmed: ok.len(),
                eta_airframe_max: e,
                phase: Phase::of(e),
            }
        })
        .collect();
    Ok(Envelope {
        aircraft: a.name().to_string(),
        rotor_names: a.rotors.iter().map(|r| r.name.clone()).collect(),
        spec: spec.clone(),
        points,
        speeds,
        weight_n: weight,
        cl_max,
        stall_speed_mps: speed_at(1.0),
        hover_limit_mps: speed_at(HOVER_ETA),
        cruise_from_mps: speed_at(CRUISE_ETA),
    })
}

fn status_name(s: Status) -> &'static str {
    match s {
        Status::Converged => "converged",
        Status::SingularJacobian => "singular_jacobian",
        Status::NoProgress => "no_progress",
        Status::MaxIterations => "max_iterations",
        Status::InvalidProblem => "invalid_problem",
    }
}

impl Envelope {
    /// The points at one tilt (grid index), in speed order.
    pub fn line(&self, tilt_index: usize) -> &[EnvelopePoint] {
        let nv = self.spec.speeds_mps.len();
        &self.points[tilt_index * nv..(tilt_index + 1) * nv]
    }

    /// The trimmable speed range at one tilt index: lowest and highest trimmed speed.
    pub fn speed_range(&self, tilt_index: usize) -> Option<(f64, f64)> {
        let ok: Vec<f64> = self
            .line(tilt_index)
            .iter()
            .filter(|p| p.trimmed())
            .map(|p| p.speed_mps)
            .collect();
        Some((
            ok.iter().copied().reduce(f64::min)?,
            ok.iter().copied().reduce(f64::max)?,
        ))
    }

    /// `envelope.csv`: one row per grid point.
    pub fn points_csv(&self) -> String {
        let mut s = String::from(
            "speed_mps,tilt_deg,trimmed,status,residual,iterations,pitch_deg,pitch_surface_deg,peak_speed_fraction,airframe_load_factor,propeller_load_factor",
        );
        for n in &self.rotor_names {
            let _ = write!(s, ",speed_rpm_{n}");
        }
        s.push('\n');
        for p in &self.points {
            let _ = write!(
                s,
                "{},{},{},{},{:.3e},{},{:.4},{:.4},{:.4},{:.4},{:.4}",
                p.speed_mps,
                p.tilt_rad / DEG,
                u8::from(p.trimmed()),
                status_name(p.status),
                p.residual,
                p.iterations,
                p.pitch_rad / DEG,
                p.pitch_surface_rad / DEG,
                p.peak_speed_fraction,
                p.airframe_load_factor,
                p.propeller_load_factor
            );
            for n in &p.rotor_speed_revps {
                let _ = write!(s, ",{:.2}", n * 60.0);
            }
            s.push('\n');
        }
        s
    }

    /// `envelope_speeds.csv`: one row per airspeed.
    pub fn speeds_csv(&self) -> String {
        let mut s = String::from(
            "speed_mps,tilt_min_deg,tilt_max_deg,trimmed_tilts,eta_airframe_max,phase\n",
        );
        let f = |t: Option<f64>| t.map_or(String::new(), |t| format!("{:.2}", t / DEG));
        for v in &self.speeds {
            let _ = writeln!(
                s,
                "{},{},{},{},{:.4},{}",
                v.speed_mps,
                f(v.tilt_min_rad),
                f(v.tilt_max_rad),
                v.trimmed,
                v.eta_airframe_max,
                v.phase.name()
            );
        }
        s
    }

    /// The text summary `tiltsim envelope` prints.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let n_ok = self.points.iter().filter(|p| p.trimmed()).count();
        let worst = self
            .points
            .iter()
            .filter(|p| p.trimmed())
            .map(|p| p.residual)
            .fold(0.0, f64::max);
        let _ = writeln!(
            s,
            "Envelope: {} — level flight at {:.0} m, {} speeds × {} tilts, pitch within ±{:.0}°",
            self.aircraft,
            self.spec.altitude_m,
            self.spec.speeds_mps.len(),
            self.spec.tilts_rad.len(),
            self.spec.max_pitch_rad / DEG
        );
        let _ = writeln!(
            s,
            "  {n_ok} of {} points trim; largest residual among them {worst:.2e} (g units)",
            self.points.len()
        );
        let _ = writeln!(
            s,
            "  weight {:.1} N, C_L,max {:.4}, stall speed {:.2} m/s; phases: hover below {:.2} m/s (η_airframe,max < 0.1), cruise above {:.2} m/s (> 1.44)",
            self.weight_n, self.cl_max, self.stall_speed_mps, self.hover_limit_mps, self.cruise_from_mps
        );
        let _ = writeln!(
            s,
            "  speed_mps  tilt_min_deg  tilt_max_deg  trimmed  η_airframe,max  phase"
        );
        let f = |t: Option<f64>| t.map_or("-".to_string(), |t| format!("{:.1}", t / DEG));
        for v in &self.speeds {
            let _ = writeln!(
                s,
                "  {:9.2}  {:>12}  {:>12}  {:>7}  {:14.3}  {}",
                v.speed_mps,
                f(v.tilt_min_rad),
                f(v.tilt_max_rad),
                v.trimmed,
                v.eta_airframe_max,
                v.phase.name()
            );
        }
        if let Some(i0) = self.spec.tilts_rad.iter().position(|t| t.abs() < 1e-9) {
            match self.speed_range(i0) {
                Some((lo, hi)) => {
                    let _ = writeln!(
                        s,
                        "  tilt 0°: level flight trims from {lo:.2} to {hi:.2} m/s"
                    );
                }
                None => {
                    let _ = writeln!(s, "  tilt 0°: level flight does not trim at any grid speed");
                }
            }
        }
        s
    }

    /// Writes the CSV files and the chart into `dir` (created if needed); returns the
    /// paths written.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let chart = crate::plot::envelope::render_envelope(self)?;
        let files = [
            (dir.join("envelope.csv"), self.points_csv().into_bytes()),
            (
                dir.join("envelope_speeds.csv"),
                self.speeds_csv().into_bytes(),
            ),
            (dir.join("envelope.svg"), chart.svg.into_bytes()),
            (dir.join("envelope.png"), chart.png),
        ];
        let mut out = Vec::new();
        for (p, bytes) in files {
            write_atomic(&p, &bytes)?;
            out.push(p);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_the_stop_and_reject_bad_text() {
        assert_eq!(parse_range("--speeds", "0:30:1").unwrap().len(), 31);
        let t = parse_range("--tilts", "0:90:5").unwrap();
        assert_eq!((t.len(), t[18]), (19, 90.0));
        let r = parse_range("--x", "2:3:0.4").unwrap();
        assert_eq!(r.len(), 3);
        assert!((r[2] - 2.8).abs() < 1e-12);
        for bad in ["0:30", "0:x:1", "5:1:1", "0:1:0", "0:1:-1", "0:1e9:1e-3"] {
            assert!(parse_range("--speeds", bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn phases_follow_the_airframe_load_factor() {
        assert_eq!(Phase::of(0.05), Phase::Hover);
        assert_eq!(Phase::of(0.1), Phase::Transition);
        assert_eq!(Phase::of(1.44), Phase::Transition);
        assert_eq!(Phase::of(1.45), Phase::Cruise);
    }
}
