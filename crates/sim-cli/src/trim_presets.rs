//! Trim presets: [`fdm_core::trim::Problem`]s built for a loaded [`Aircraft`] from a few
//! numbers (METHODS §2).
//!
//! # Presets
//! - [`Preset::Hover`]: zero airspeed, all six accelerations balanced; unknowns pitch,
//!   roll and the rotor speeds.
//! - [`Preset::Climb`]: with `speed_mps = 0` a vertical climb at `climb_mps` with the
//!   vertical acceleration `vertical_accel_mps2` (vertical take-off of [S 49–50]; residual
//!   `ẇ − a_z`, the prescribed acceleration in body axes, see [`fdm_core::trim`]); with
//!   `speed_mps > 0` a steady climb at that airspeed (the climb rate is part of it,
//!   `|ḣ| ≤ V`), unknowns as in level flight.
//! - [`Preset::Level`]: level flight at `speed_mps` (0 is allowed: hover with the
//!   level-flight unknowns and pitch limit, as the envelope's first column); the tilt of the tilting rotors given
//!   ([`TiltSetting::Given`]) or an unknown ([`TiltSetting::Free`], the default).
//!   Symmetric flight of the symmetric vehicle balances u̇, ẇ, q̇ ([S 45]) with pitch, the
//!   pitch surfaces (all surfaces whose pitching effect is at least half the largest one,
//!   moved together: the elevator, or both ruddervators of a V-tail) and the rotor speeds.
//! - [`Preset::Turn`]: a coordinated level turn at `speed_mps` and turn rate `ψ̇` (or the
//!   bank φ with `ψ̇ = g tan φ / V`); all six accelerations and β = 0; unknowns pitch,
//!   roll (starting at `atan(V ψ̇ / g)`), yaw, every surface and every rotor's speed.
//!
//! # Rotor speeds
//! In symmetric problems (no failure, no turn) each `[[rotors]]` entry and its mirror
//! image move together (one unknown per pair, [`mirror_groups`]); asymmetric problems
//! (a failed rotor, a turn) have one unknown per healthy rotor. Either way there are more
//! unknowns than residuals in most problems: the solver then lowers the peak speed
//! (relative to each motor's maximum) among the solutions.
//!
//! [`TrimRequest::speed_groups`] replaces the groups with the caller's (rotors in no
//! group are held, e.g. the lift rotors stopped in cruise).
//!
//! A failed rotor ([`TrimRequest::failed_rotors`], 0-based) gets
//! [`MotorHealth::Failed`], is held at [`TrimRequest::failed_speed_revps`] (0: stopped)
//! and is not an unknown. A failure makes every problem asymmetric: all six
//! accelerations (and β = 0 in forward flight) are balanced, with roll, yaw and every
//! surface as unknowns too.
//!
//! # Environment and units
//! Flat Earth with standard gravity, U.S. Standard Atmosphere 1976, still air; the ground
//! is [`GROUND_BELOW_M`] below the aircraft so the landing gear never touches. SI units
//! and radians in the request; degrees and rpm only in printed output.
use crate::aircraft_file::Aircraft;
use crate::aircraft_report::lift_coefficient_max;
use crate::error::{Error, Result};
use fdm_core::atmosphere::Us1976;
use fdm_core::earth::{EarthModel, FlatEarth, STANDARD_GRAVITY_MPS2};
use fdm_core::flight_condition::Environment;
use fdm_core::hover;
use fdm_core::motor::MotorHealth;
use fdm_core::quaternion::EulerAngles;
use fdm_core::tiltrotor::{AircraftState, MAX_ROTORS};
use fdm_core::trim::{Condition, Problem, ResidualSet, Settings, Unknown};
use fdm_core::Vector3;
use std::path::PathBuf;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Height of the aircraft above the ground in every trim \[m\] (free air).
pub const GROUND_BELOW_M: f64 = 10_000.0;
/// Default pitch limit of forward-flight presets \[rad\] (15°): an attitude limit that
/// keeps level flight on the wing rather than hanging on tilted-back propellers.
pub const DEFAULT_MAX_PITCH_RAD: f64 = 15.0 * DEG;
/// Pitch and roll limit of hover and vertical-climb presets \[rad\] (30°).
pub const HOVER_ATTITUDE_LIMIT_RAD: f64 = 30.0 * DEG;
/// Roll limit of the turn preset \[rad\] (60°).
pub const TURN_ROLL_LIMIT_RAD: f64 = 60.0 * DEG;
/// Yaw (sideslip) limit of forward-flight presets \[rad\] (30°).
pub const YAW_LIMIT_RAD: f64 = 30.0 * DEG;

/// The names of the trim residuals, in [`ResidualSet`] bit order, and what they are.
pub const RESIDUAL_NAMES: [(&str, &str); 7] = [
    ("u_dot", "u̇/g"),
    ("v_dot", "v̇/g"),
    ("w_dot", "(ẇ − a_z)/g"),
    ("p_dot", "ṗ·1 s"),
    ("q_dot", "q̇·1 s"),
    ("r_dot", "ṙ·1 s"),
    ("beta", "β − β_target [rad]"),
];

/// Which kind of steady flight to trim.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// Hover at zero airspeed.
    Hover,
    /// Vertical climb with acceleration (speed 0) or steady climb (speed > 0).
    Climb,
    /// Level flight.
    Level,
    /// Coordinated level turn.
    Turn,
}

impl Preset {
    /// The preset's command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hover => "hover",
            Self::Climb => "climb",
            Self::Level => "level",
            Self::Turn => "turn",
        }
    }

    /// The preset of a command-line name.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "hover" => Some(Self::Hover),
            "climb" => Some(Self::Climb),
            "level" => Some(Self::Level),
            "turn" => Some(Self::Turn),
            _ => None,
        }
    }
}

/// The tilt of the tilting rotors (rotors with a fixed tilt keep it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TiltSetting {
    /// The preset's choice: hover tilts for hover and vertical climb, free otherwise.
    Default,
    /// This tilt \[rad\] for every tilting rotor.
    Given(f64),
    /// One unknown moving every tilting rotor together.
    Free,
}

/// What to trim: a preset and its flight condition.
#[derive(Clone, Debug, PartialEq)]
pub struct TrimRequest {
    /// The preset.
    pub preset: Preset,
    /// True airspeed \[m/s\] (forward-flight presets; 0 for a vertical climb).
    pub speed_mps: f64,
    /// Climb rate \[m/s\], positive up.
    pub climb_mps: f64,
    /// Prescribed vertical acceleration \[m/s²\], positive up (vertical climb).
    pub vertical_accel_mps2: f64,
    /// Tilt of the tilting rotors.
    pub tilt: TiltSetting,
    /// Turn rate \[rad/s\] (turn preset; positive to the right).
    pub turn_rate_radps: Option<f64>,
    /// Bank angle \[rad\] (turn preset, when the turn rate is not given).
    pub bank_rad: Option<f64>,
    /// Altitude \[m\].
    pub altitude_m: f64,
    /// Failed rotors, 0-based model indices.
    pub failed_rotors: Vec<usize>,
    /// Speed a failed rotor is held at \[rev/s\].
    pub failed_speed_revps: f64,
    /// Pitch limit of forward-flight presets \[rad\] (`±`).
    pub max_pitch_rad: f64,
    /// Custom rotor speed groups (bit masks) replacing the preset's; healthy rotors in
    /// no group are held at [`Self::held_speed_revps`] (e.g. lift rotors stopped in
    /// cruise).
    pub speed_groups: Option<Vec<u16>>,
    /// Speed of healthy rotors outside every custom group \[rev/s\].
    pub held_speed_revps: f64,
    /// Solver settings.
    pub settings: Settings,
}

impl Default for TrimRequest {
    fn default() -> Self {
        Self {
            preset: Preset::Hover,
            speed_mps: 0.0,
            climb_mps: 0.0,
            vertical_accel_mps2: 0.0,
            tilt: TiltSetting::Default,
            turn_rate_radps: None,
            bank_rad: None,
            altitude_m: 0.0,
            failed_rotors: Vec::new(),
            failed_speed_revps: 0.0,
            max_pitch_rad: DEFAULT_MAX_PITCH_RAD,
            speed_groups: None,
            held_speed_revps: 0.0,
            settings: Settings::default(),
        }
    }
}

impl TrimRequest {
    /// Hover at `altitude_m`.
    pub fn hover(altitude_m: f64) -> Self {
        Self {
            altitude_m,
            ..Self::default()
        }
    }

    /// Level flight at `speed_mps` with the tilting rotors at `tilt`.
    pub fn level(speed_mps: f64, tilt: TiltSetting, altitude_m: f64) -> Self {
        Self {
            preset: Preset::Level,
            speed_mps,
            tilt,
            altitude_m,
            ..Self::default()
        }
    }

    /// True when the preset flies at zero airspeed or straight up (no forward flight).
    pub fn is_vertical(&self) -> bool {
        matches!(self.preset, Preset::Hover)
            || (self.preset == Preset::Climb && self.speed_mps == 0.0)
    }
}

/// The world every trim is computed in (module header).
pub fn trim_environment() -> Environment {
    Environment {
        earth: EarthModel::Flat(FlatEarth::default()),
        atmosphere: Us1976::default(),
        ground_altitude_m: -GROUND_BELOW_M,
    }
}

/// The environment for a trim at `altitude_m` (the ground kept far below it).
pub fn environment_at(altitude_m: f64) -> Environment {
    let mut env = trim_environment();
    env.ground_altitude_m = altitude_m.min(0.0) - GROUND_BELOW_M;
    env
}

/// A trim problem for an aircraft, with the labels its output needs.
#[derive(Clone, Debug)]
pub struct PresetProblem {
    /// The problem for [`Problem::solve`].
    pub problem: Problem,
    /// The environment to solve it in.
    pub env: Environment,
    /// Label of each unknown (e.g. `speed rotor1_front_left+rotor2_front_right`).
    pub labels: Vec<String>,
    /// Unit of each unknown as printed (`deg` or `rpm`).
    pub units: Vec<&'static str>,
    /// The turn rate used \[rad/s\].
    pub turn_rate_radps: f64,
}

fn bad(option: &str, reason: impl Into<String>) -> Error {
    Error::config(&PathBuf::from("<command line>"), option, reason)
}

/// Bit mask of the rotors whose tilt can move.
pub fn tilting_mask(a: &Aircraft) -> u16 {
    a.rotors
        .iter()
        .enumerate()
        .filter(|(i, r)| *i < MAX_ROTORS && !r.fixed_tilt)
        .fold(0u16, |m, (i, _)| m | (1 << i))
}

/// The rotor groups of symmetric flight: each `[[rotors]]` entry with its mirror image,
/// in model order, without the rotors in `failed`.
pub fn mirror_groups(a: &Aircraft, failed: &[usize]) -> Vec<u16> {
    let mut groups: Vec<(usize, u16)> = Vec::new();
    for (i, r) in a.rotors.iter().enumerate().take(MAX_ROTORS) {
        if failed.contains(&i) {
            continue;
        }
        match groups.iter_mut().find(|(e, _)| *e == r.entry) {
            Some((_, m)) => *m |= 1 << i,
            None => groups.push((r.entry, 1 << i)),
        }
    }
    groups.into_iter().map(|(_, m)| m).collect()
}

/// Bit mask of the pitch surfaces: those whose pitching effect is at least half the
/// largest, with the same sign.
pub fn pitch_surface_mask(a: &Aircraft) -> u16 {
    let cm: Vec<f64> = a.file.surfaces.iter().map(|s| s.pitch_per_rad).collect();
    let Some(&big) = cm.iter().max_by(|x, y| x.abs().total_cmp(&y.abs())) else {
        return 0;
    };
    if big == 0.0 {
        return 0;
    }
    cm.iter()
        .enumerate()
        .filter(|(_, c)| **c * big > 0.0 && c.abs() >= 0.5 * big.abs())
        .fold(0u16, |m, (j, _)| m | (1 << j))
}

fn names_of(mask: u16, names: &[String]) -> String {
    names
        .iter()
        .enumerate()
        .filter(|(i, _)| *i < 16 && mask & (1 << i) != 0)
        .map(|(_, n)| n.as_str())
        .collect::<Vec<_>>()
        .join("+")
}

/// The printed label and unit of an unknown.
pub fn unknown_label(a: &Aircraft, u: &Unknown) -> (String, &'static str) {
    let rotors: Vec<String> = a.rotors.iter().map(|r| r.name.clone()).collect();
    match *u {
        Unknown::Pitch => ("pitch".into(), "deg"),
        Unknown::Roll => ("roll".into(), "deg"),
        Unknown::Yaw => ("yaw".into(), "deg"),
        Unknown::RotorSpeed(m) => (format!("speed {}", names_of(m, &rotors)), "rpm"),
        Unknown::Tilt(m) => (format!("tilt {}", names_of(m, &rotors)), "deg"),
        Unknown::Surface(j) => (
            a.surface_names
                .get(j)
                .cloned()
                .unwrap_or_else(|| format!("surface {j}")),
            "deg",
        ),
        Unknown::Surfaces(m) => (names_of(m, &a.surface_names), "deg"),
    }
}

/// The value of an unknown in its printed unit.
pub fn display_value(u: &Unknown, v: f64) -> f64 {
    match u {
        Unknown::RotorSpeed(_) => v * 60.0,
        _ => v / DEG,
    }
}

/// Initial rotor speeds: the hover distribution at the hover tilts when it is feasible,
/// else every healthy rotor at the speed where its static thrust is its share of the
/// weight (in proportion to its maximum static thrust).
pub fn initial_speeds(a: &Aircraft, failed: &[usize], density_kgpm3: f64) -> [f64; MAX_ROTORS] {
    let m = &a.model;
    let n = m.rotors_used();
    let g = STANDARD_GRAVITY_MPS2;
    let mut out = [0.0; MAX_ROTORS];
    if failed.is_empty() {
        let h = hover::hover(m, &a.hover_tilts_rad(), g, density_kgpm3);
        if h.status == hover::HoverStatus::Feasible {
            out[..n].copy_from_slice(&h.speed_revps[..n]);
            return out;
        }
    }
    let mass = crate::aircraft_report::mass_at(m, &a.hover_tilts_rad()).mass_kg;
    let air = fdm_core::atmosphere::AirState {
        density_kgpm3,
        ..crate::aircraft_report::sea_level()
    };
    let t_max: Vec<f64> = (0..n)
        .map(|i| {
            if failed.contains(&i) {
                0.0
            } else {
                crate::aircraft_report::max_static_thrust_n(&m.rotors[i], &air)
            }
        })
        .collect();
    let total: f64 = t_max.iter().sum();
    for i in 0..n {
        if t_max[i] <= 0.0 || total <= 0.0 {
            continue;
        }
        let share = mass * g * t_max[i] / total;
        let u = &m.rotors[i];
        out[i] = u
            .propeller
            .speed_for_thrust_revps(share, 0.0, density_kgpm3, u.motor.max_speed_revps)
            .unwrap_or(u.motor.max_speed_revps);
    }
    out
}

fn finite_option(option: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(bad(option, format!("must be a finite number, got {v}")))
    }
}

/// Builds the trim problem of `req` for `a` (module header). Bad requests (a rotor
/// index out of range, a climb faster than the airspeed, a turn without speed, …) are
/// [`Error::Config`] errors naming the option.
pub fn build(a: &Aircraft, req: &TrimRequest) -> Result<PresetProblem> {
    let m = &a.model;
    let nr = m.rotors_used();
    let ns = m.surface_count();
    finite_option("--speed", req.speed_mps)?;
    finite_option("--climb", req.climb_mps)?;
    finite_option("--accel", req.vertical_accel_mps2)?;
    finite_option("--altitude", req.altitude_m)?;
    finite_option("--max-pitch-deg", req.max_pitch_rad)?;
    if req.speed_mps < 0.0 {
        return Err(bad(
            "--speed",
            format!("must not be negative, got {}", req.speed_mps),
        ));
    }
    if !(-1000.0..=30_000.0).contains(&req.altitude_m) {
        return Err(bad(
            "--altitude",
            format!("must be within -1000 … 30000 m, got {}", req.altitude_m),
        ));
    }
    if !(req.max_pitch_rad > 0.0 && req.max_pitch_rad <= 1.5) {
        return Err(bad(
            "--max-pitch-deg",
            format!(
                "must be within 0 … 85.9°, got {:.3}°",
                req.max_pitch_rad / DEG
            ),
        ));
    }
    for &i in &req.failed_rotors {
        if i >= nr {
            return Err(bad(
                "--fail-rotor",
                format!(
                    "rotor {} does not exist: the aircraft has rotors 1 … {nr}",
                    i + 1
                ),
            ));
        }
    }
    if req.failed_rotors.len() >= nr {
        return Err(bad(
            "--fail-rotor",
            "every rotor failed: nothing left to trim with",
        ));
    }
    if let TiltSetting::Given(t) = req.tilt {
        finite_option("--tilt-deg", t)?;
        if tilting_mask(a) == 0 {
            return Err(bad("--tilt-deg", "the aircraft has no tilting rotor"));
        }
    }
    let vertical = req.is_vertical();
    if req.preset == Preset::Hover && (req.speed_mps != 0.0 || req.climb_mps != 0.0) {
        return Err(bad(
            "--preset",
            "hover is at zero airspeed and climb rate: use --preset climb or level",
        ));
    }
    let airspeed = if vertical {
        req.climb_mps.abs()
    } else {
        req.speed_mps
    };
    if !vertical && req.climb_mps.abs() > req.speed_mps {
        return Err(bad(
            "--climb",
            format!(
                "climb rate {} m/s exceeds the airspeed {} m/s",
                req.climb_mps, req.speed_mps
            ),
        ));
    }
    if req.preset == Preset::Turn && req.speed_mps <= 0.0 {
        return Err(bad("--speed", "a turn needs an airspeed above 0"));
    }
    let g = STANDARD_GRAVITY_MPS2;
    let turn_rate = match (req.preset, req.turn_rate_radps, req.bank_rad) {
        (Preset::Turn, Some(r), _) => finite_option("--turn-rate", r)?,
        (Preset::Turn, None, Some(b)) => {
            let b = finite_option("--bank-deg", b)?;
            if b.abs() >= TURN_ROLL_LIMIT_RAD {
                return Err(bad(
                    "--bank-deg",
                    format!(
                        "must be within ±{:.0}° (exclusive), got {:.2}°",
                        TURN_ROLL_LIMIT_RAD / DEG,
                        b / DEG
                    ),
                ));
            }
            g * b.tan() / req.speed_mps
        }
        (Preset::Turn, None, None) => {
            return Err(bad("--turn-rate", "a turn needs --turn-rate or --bank-deg"))
        }
        _ => 0.0,
    };
    let bank0 = (req.speed_mps * turn_rate / g).atan();
    if req.preset == Preset::Turn && bank0.abs() >= TURN_ROLL_LIMIT_RAD {
        return Err(bad(
            "--turn-rate",
            format!(
                "needs a bank of {:.1}°, beyond the ±{:.0}° the turn preset allows",
                bank0 / DEG,
                TURN_ROLL_LIMIT_RAD / DEG
            ),
        ));
    }

    let env = environment_at(req.altitude_m);
    let air = env.atmosphere.at_geometric(req.altitude_m);
    let failed = &req.failed_rotors;
    let asymmetric = !failed.is_empty() || req.preset == Preset::Turn;

    // Base point: hover tilts, then the requested tilt on the tilting rotors.
    let mut base = AircraftState::default();
    let tilting = tilting_mask(a);
    let hover_tilts = a.hover_tilts_rad();
    base.tilt_rad = hover_tilts;
    let tilt_setting = match req.tilt {
        TiltSetting::Default if vertical => TiltSetting::Given(f64::NAN),
        TiltSetting::Default => TiltSetting::Free,
        t => t,
    };
    if let TiltSetting::Given(t) = tilt_setting {
        if t.is_finite() {
            for i in 0..nr {
                if tilting & (1 << i) != 0 {
                    let lim = &m.rotors[i].tilt;
                    if t < lim.min - 1e-9 || t > lim.max + 1e-9 {
                        return Err(bad(
                            "--tilt-deg",
                            format!(
                                "{:.2}° is outside the tilt range {:.1} … {:.1}° of {}",
                                t / DEG,
                                lim.min / DEG,
                                lim.max / DEG,
                                a.rotors[i].name
                            ),
                        ));
                    }
                    base.tilt_rad[i] = t;
                }
            }
        }
    }
    let speeds0 = initial_speeds(a, failed, air.density_kgpm3);
    base.rotor_speed_revps = speeds0;
    let mut faults = fdm_core::tiltrotor::Faults::default();
    for &i in failed {
        faults.motor[i] = MotorHealth::Failed;
        base.rotor_speed_revps[i] = req.failed_speed_revps.max(0.0);
    }

    let cond = Condition {
        airspeed_mps: airspeed,
        climb_rate_mps: req.climb_mps,
        turn_rate_radps: turn_rate,
        accel_ned_mps2: if vertical {
            Vector3::new(0.0, 0.0, -req.vertical_accel_mps2)
        } else {
            Vector3::zeros()
        },
        altitude_m: req.altitude_m,
        sideslip_rad: 0.0,
    };
    let mut p = Problem::new(cond, base, EulerAngles::default());
    p.faults = faults;
    p.settings = req.settings;

    // Initial pitch in forward flight: the angle of attack that makes the wing carry the
    // weight, where that is below the stall (else 0).
    let mass = crate::aircraft_report::mass_at(m, &base.tilt_rad).mass_kg;
    let mut pitch0 = 0.0;
    if !vertical {
        let q_s = 0.5 * air.density_kgpm3 * airspeed * airspeed * m.aero.reference_area_m2;
        let (cl_max, _) = lift_coefficient_max(&m.aero);
        let need = mass * g / q_s.max(1e-9);
        if need < cl_max && m.aero.c_l_per_rad > 0.0 {
            pitch0 = (need - m.aero.c_l0) / m.aero.c_l_per_rad;
        }
        pitch0 = pitch0.clamp(-0.5 * req.max_pitch_rad, 0.8 * req.max_pitch_rad);
    }
    let (pitch_lim, roll_lim) = if vertical {
        (HOVER_ATTITUDE_LIMIT_RAD, HOVER_ATTITUDE_LIMIT_RAD)
    } else {
        (req.max_pitch_rad, TURN_ROLL_LIMIT_RAD)
    };
    p.add(Unknown::Pitch, pitch0, -pitch_lim, pitch_lim);
    if vertical {
        p.residuals = ResidualSet::ALL;
        p.add(Unknown::Roll, 0.0, -roll_lim, roll_lim);
    } else if asymmetric {
        p.residuals = ResidualSet::ALL.with_sideslip();
        p.add(Unknown::Roll, bank0, -roll_lim, roll_lim);
        p.add(Unknown::Yaw, 0.0, -YAW_LIMIT_RAD, YAW_LIMIT_RAD);
        for j in 0..ns {
            p.add_with_limits(m, Unknown::Surface(j), 0.0);
        }
    } else {
        p.residuals = ResidualSet::LONGITUDINAL;
        let pm = pitch_surface_mask(a);
        if pm != 0 {
            p.add_with_limits(m, Unknown::Surfaces(pm), 0.0);
        }
    }
    if tilt_setting == TiltSetting::Free && tilting != 0 {
        // Start from the tilt whose thrust direction suits the speed: hover tilt at low
        // speed, cruise tilt well above the stall speed.
        let vs = crate::aircraft_report::stall_speed_mps(&m.aero, mass * g, air.density_kgpm3);
        let f = if vs.is_finite() && vs > 0.0 {
            (airspeed / (1.3 * vs)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let i0 = (0..nr).find(|i| tilting & (1 << i) != 0).unwrap_or(0);
        let t0 = hover_tilts[i0] * (1.0 - f) + a.rotors[i0].cruise_tilt_rad * f;
        p.add_with_limits(m, Unknown::Tilt(tilting), t0);
    }
    let groups: Vec<u16> = if let Some(custom) = &req.speed_groups {
        let all = (1u16 << nr) - 1;
        let mut used = 0u16;
        for (k, &gm) in custom.iter().enumerate() {
            let healthy = (0..nr)
                .filter(|i| gm & (1 << i) != 0)
                .all(|i| !failed.contains(&i));
            if gm == 0 || gm & !all != 0 || gm & used != 0 || !healthy {
                return Err(bad(
                    "speed_groups",
                    format!(
                        "group {k} (mask {gm:#b}) is empty, names a rotor the aircraft does not have, overlaps another group or holds a failed rotor"
                    ),
                ));
            }
            used |= gm;
        }
        for i in 0..nr {
            if used & (1 << i) == 0 && !failed.contains(&i) {
                p.base.rotor_speed_revps[i] = req.held_speed_revps.max(0.0);
            }
        }
        custom.clone()
    } else if asymmetric {
        (0..nr)
            .filter(|i| !failed.contains(i))
            .map(|i| 1u16 << i)
            .collect()
    } else {
        mirror_groups(a, failed)
    };
    for gmask in groups {
        let i0 = gmask.trailing_zeros() as usize;
        if !p.add_with_limits(m, Unknown::RotorSpeed(gmask), speeds0[i0]) {
            return Err(Error::Run("too many trim unknowns".into()));
        }
    }
    let mut labels = Vec::new();
    let mut units = Vec::new();
    for u in &p.unknowns[..p.unknown_count] {
        let (l, unit) = unknown_label(a, u);
        labels.push(l);
        units.push(unit);
    }
    Ok(PresetProblem {
        problem: p,
        env,
        labels,
        units,
        turn_rate_radps: turn_rate,
    })
}
