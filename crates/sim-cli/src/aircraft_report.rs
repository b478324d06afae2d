//! Derived properties of an aircraft file (`tiltsim aircraft <file>`), all computed
//! through the model functions of `fdm-core`, at sea level in the U.S. Standard
//! Atmosphere 1976 with standard gravity g₀ = 9.80665 m/s².
//!
//! - Mass properties: whole-vehicle mass, CG and inertia about the CG at the hover and at
//!   the cruise tilts ([`fdm_core::rotor_coupling::couple`]).
//! - Hover: the minimum-norm thrust distribution and the rotor speeds at zero airspeed
//!   ([`fdm_core::hover::hover`]), with the shaft power `2π n Q` of each rotor.
//! - Thrust-to-weight ratio: `Σ T_i(n_max, J = 0) / W`.
//! - Stall speed `V_s = √(2 W / (ρ S C_L,max))` with `C_L,max` the first maximum of the
//!   airframe lift coefficient of [`fdm_core::aerodynamics::loads`] for α rising from 0
//!   (surfaces neutral, β = 0).
//! - Maximum level speed: the lowest airspeed above `V_s` where the full-speed thrust of
//!   the cruise rotors along the flight path equals the airframe drag. At airspeed V the
//!   angle of attack α solves `L(α) = W` (rotor lift neglected), the body velocity is
//!   `V (cos α, 0, sin α)` and each rotor with a cruise tilt below 45° runs at its maximum
//!   speed in the inflow its hub sees at its cruise tilt; rotors with a larger cruise tilt
//!   (lift rotors) are taken as stopped, without drag. If a cruise propeller's thrust has
//!   already vanished at a lower speed than the balance, the estimate is reported as
//!   beyond the propeller limit (the balance would need windmilling propellers).
use crate::aircraft_file::Aircraft;
use fdm_core::aerodynamics::{self, AeroParams, AirData};
use fdm_core::atmosphere::{AirState, Us1976};
use fdm_core::hover::{self, HoverSolution, HoverStatus};
use fdm_core::propeller::RotorInflow;
use fdm_core::rigid_body::MassProperties;
use fdm_core::rotor_coupling::{couple, RotorBody, RotorMotion};
use fdm_core::tiltrotor::{RotorUnit, TiltRotor, MAX_ROTORS};
use fdm_core::Vector3;
use std::fmt::Write;

/// Standard gravity \[m/s²\].
pub const G0_MPS2: f64 = 9.806_65;
/// Rotors with a cruise tilt at or above this make no cruise thrust (taken as stopped)
/// \[rad\].
pub const CRUISE_ROTOR_MAX_TILT_RAD: f64 = std::f64::consts::FRAC_PI_4;
/// Upper end of the level-speed search \[m/s\].
pub const LEVEL_SPEED_SEARCH_LIMIT_MPS: f64 = 300.0;
/// Step of the level-speed scan \[m/s\] (then refined by bisection).
const SCAN_STEP_MPS: f64 = 0.25;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Sea-level standard air.
pub fn sea_level() -> AirState {
    Us1976::default().at_geometric(0.0)
}

/// Whole-vehicle mass properties with the rotors at `tilt_rad` \[rad\].
pub fn mass_at(model: &TiltRotor, tilt_rad: &[f64]) -> MassProperties {
    let n = model.rotors_used();
    let bodies: Vec<RotorBody> = model.rotors[..n].iter().map(|u| u.body).collect();
    let motions: Vec<RotorMotion> = (0..n)
        .map(|i| RotorMotion {
            tilt_rad: tilt_rad.get(i).copied().unwrap_or(0.0),
            ..Default::default()
        })
        .collect();
    let poses: Vec<_> = bodies
        .iter()
        .zip(&motions)
        .map(|(b, m)| b.pose(m))
        .collect();
    couple(
        &model.airframe,
        &bodies,
        &motions,
        &poses,
        &Vector3::zeros(),
    )
    .mass
}

/// `(C_L,max, α at C_L,max [rad])`: the first maximum of the airframe lift coefficient for
/// α rising from 0 (surfaces neutral, β = 0).
pub fn lift_coefficient_max(aero: &AeroParams) -> (f64, f64) {
    let cl = |a: f64| lift_coefficient(aero, a);
    let step = 0.01 * DEG;
    let mut a = 0.0;
    let mut best = cl(0.0);
    while a < 89.0 * DEG {
        let next = cl(a + step);
        if next < best {
            break;
        }
        best = next;
        a += step;
    }
    // Golden-section refinement on [a − step, a + step].
    let (mut lo, mut hi) = (a - step, a + step);
    let r = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (x1, x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
        if cl(x1) > cl(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    let am = 0.5 * (lo + hi);
    (cl(am).max(best), am)
}

/// Airframe lift coefficient at angle of attack `alpha_rad`, β = 0, surfaces neutral.
pub fn lift_coefficient(aero: &AeroParams, alpha_rad: f64) -> f64 {
    let v = Vector3::new(alpha_rad.cos(), 0.0, alpha_rad.sin()) * 10.0;
    aerodynamics::loads(aero, &AirData::new(v, 1.225), &Vector3::zeros(), &[]).lift_coeff
}

/// Stall speed \[m/s\] for weight `weight_n` \[N\] at density `density_kgpm3` \[kg/m³\].
pub fn stall_speed_mps(aero: &AeroParams, weight_n: f64, density_kgpm3: f64) -> f64 {
    let (cl_max, _) = lift_coefficient_max(aero);
    (2.0 * weight_n / (density_kgpm3 * aero.reference_area_m2 * cl_max)).sqrt()
}

/// Static thrust of a unit at its maximum speed \[N\].
pub fn max_static_thrust_n(unit: &RotorUnit, air: &AirState) -> f64 {
    unit.propeller
        .loads(
            &RotorInflow::from_air_velocity(Vector3::zeros()),
            unit.motor.max_speed_revps,
            air.density_kgpm3,
            air.speed_of_sound_mps,
        )
        .thrust_n
}

/// Thrust \[N\] of a unit along the flight path at tilt `tilt_rad`, rotor speed
/// `speed_revps`, for the body velocity `v_b_mps` relative to the air (no rotation).
pub fn path_thrust_n(
    unit: &RotorUnit,
    tilt_rad: f64,
    speed_revps: f64,
    v_b_mps: &Vector3<f64>,
    air: &AirState,
) -> f64 {
    let pose = unit.body.pose(&RotorMotion {
        tilt_rad,
        ..Default::default()
    });
    let v_hub_r = pose.c_br.transpose() * v_b_mps;
    let l = unit.propeller.loads(
        &RotorInflow::from_hub_velocity(v_hub_r),
        speed_revps,
        air.density_kgpm3,
        air.speed_of_sound_mps,
    );
    let f_b = pose.c_br * l.force_r_n;
    let v = v_b_mps.norm();
    if v > 0.0 {
        f_b.dot(v_b_mps) / v
    } else {
        f_b.x
    }
}

/// Angle of attack \[rad\] at which the airframe lift equals `weight_n` at airspeed
/// `speed_mps` (β = 0, surfaces neutral), on the attached branch below `C_L,max`
/// (`cl_max` from [`lift_coefficient_max`]); `None` below the stall speed.
pub fn level_alpha_rad(
    aero: &AeroParams,
    cl_max: (f64, f64),
    weight_n: f64,
    speed_mps: f64,
    air: &AirState,
) -> Option<f64> {
    let q_s = 0.5 * air.density_kgpm3 * speed_mps * speed_mps * aero.reference_area_m2;
    if q_s <= 0.0 {
        return None;
    }
    let (cl_max, a_max) = cl_max;
    let need = weight_n / q_s;
    if need > cl_max {
        return None;
    }
    let (mut lo, mut hi) = (-aero.alpha_stall_rad.abs().max(10.0 * DEG), a_max);
    if lift_coefficient(aero, lo) > need {
        return None;
    }
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if lift_coefficient(aero, mid) < need {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Level flight at one airspeed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelPoint {
    /// Airspeed \[m/s\].
    pub speed_mps: f64,
    /// Angle of attack \[rad\].
    pub alpha_rad: f64,
    /// Airframe drag \[N\].
    pub drag_n: f64,
    /// Full-speed thrust of the cruise rotors along the path \[N\].
    pub thrust_n: f64,
}

/// Level flight of `a` at `speed_mps` (see the module header; `cl_max` from
/// [`lift_coefficient_max`]); `None` below stall.
pub fn level_point(
    a: &Aircraft,
    cl_max: (f64, f64),
    weight_n: f64,
    speed_mps: f64,
    air: &AirState,
) -> Option<LevelPoint> {
    let aero = &a.model.aero;
    let alpha = level_alpha_rad(aero, cl_max, weight_n, speed_mps, air)?;
    let v_b = Vector3::new(alpha.cos(), 0.0, alpha.sin()) * speed_mps;
    let drag = aerodynamics::loads(
        aero,
        &AirData::new(v_b, air.density_kgpm3),
        &Vector3::zeros(),
        &[],
    )
    .drag_n;
    let thrust = cruise_rotors(a)
        .map(|i| {
            let u = &a.model.rotors[i];
            path_thrust_n(
                u,
                a.rotors[i].cruise_tilt_rad,
                u.motor.max_speed_revps,
                &v_b,
                air,
            )
        })
        .sum();
    Some(LevelPoint {
        speed_mps,
        alpha_rad: alpha,
        drag_n: drag,
        thrust_n: thrust,
    })
}

/// Indices of the rotors that make cruise thrust (cruise tilt below 45°).
pub fn cruise_rotors(a: &Aircraft) -> impl Iterator<Item = usize> + '_ {
    (0..a.model.rotors_used())
        .filter(|&i| a.rotors[i].cruise_tilt_rad.abs() < CRUISE_ROTOR_MAX_TILT_RAD)
}

/// Outcome of the maximum-level-speed estimate.
#[derive(Clone, Debug, PartialEq)]
pub enum LevelSpeed {
    /// Thrust equals drag here, with every cruise propeller still making thrust.
    Found(LevelPoint),
    /// A cruise propeller stops making thrust before thrust equals drag.
    BeyondPropellerLimit {
        /// Lowest airspeed at which a cruise propeller's full-speed thrust vanishes \[m/s\].
        limit_mps: f64,
        /// Names of the rotors whose thrust vanishes there.
        rotors: Vec<String>,
        /// Where thrust would equal drag with those propellers windmilling, if found.
        balance: Option<LevelPoint>,
    },
    /// Thrust exceeds drag up to the search limit.
    AboveSearchLimit(f64),
    /// Thrust is below drag already at the stall speed.
    BelowStall(LevelPoint),
    /// No rotor makes cruise thrust, or the stall speed is not defined.
    NotApplicable,
}

/// The maximum level speed of `a` (module header).
pub fn max_level_speed(a: &Aircraft, weight_n: f64, air: &AirState) -> LevelSpeed {
    let rotors: Vec<usize> = cruise_rotors(a).collect();
    let vs = stall_speed_mps(&a.model.aero, weight_n, air.density_kgpm3);
    if rotors.is_empty() || !vs.is_finite() {
        return LevelSpeed::NotApplicable;
    }
    let cl = lift_coefficient_max(&a.model.aero);
    let v0 = vs * (1.0 + 1e-9);
    let Some(p0) = level_point(a, cl, weight_n, v0, air) else {
        return LevelSpeed::NotApplicable;
    };
    if p0.thrust_n <= p0.drag_n {
        return LevelSpeed::BelowStall(p0);
    }
    // Each cruise rotor's own thrust along the path, to find where it vanishes.
    let rotor_thrust = |i: usize, v: f64| -> Option<f64> {
        let alpha = level_alpha_rad(&a.model.aero, cl, weight_n, v, air)?;
        let v_b = Vector3::new(alpha.cos(), 0.0, alpha.sin()) * v;
        let u = &a.model.rotors[i];
        Some(path_thrust_n(
            u,
            a.rotors[i].cruise_tilt_rad,
            u.motor.max_speed_revps,
            &v_b,
            air,
        ))
    };
    let mut limit: Option<(f64, Vec<String>)> = None;
    let mut balance: Option<LevelPoint> = None;
    let mut v_prev = v0;
    let mut v = v0;
    while v < LEVEL_SPEED_SEARCH_LIMIT_MPS && balance.is_none() {
        v = (v + SCAN_STEP_MPS).min(LEVEL_SPEED_SEARCH_LIMIT_MPS);
        if limit.is_none() {
            let stopped: Vec<usize> = rotors
                .iter()
                .copied()
                .filter(|&i| rotor_thrust(i, v).is_some_and(|t| t <= 0.0))
                .collect();
            if !stopped.is_empty() {
                // Refine the first zero crossing of those rotors.
                let f = |s: f64| {
                    stopped
                        .iter()
                        .map(|&i| rotor_thrust(i, s).unwrap_or(0.0))
                        .fold(f64::INFINITY, f64::min)
                };
                let v_zero = bisect(|s| f(s) > 0.0, v_prev, v);
                let names = stopped.iter().map(|&i| a.rotors[i].name.clone()).collect();
                limit = Some((v_zero, names));
            }
        }
        if let Some(p) = level_point(a, cl, weight_n, v, air) {
            if p.thrust_n <= p.drag_n {
                let vb = bisect(
                    |s| level_point(a, cl, weight_n, s, air).is_some_and(|q| q.thrust_n > q.drag_n),
                    v_prev,
                    v,
                );
                balance = level_point(a, cl, weight_n, vb, air);
            }
        }
        v_prev = v;
    }
    match (balance, limit) {
        (Some(b), Some((l, names))) if l < b.speed_mps => LevelSpeed::BeyondPropellerLimit {
            limit_mps: l,
            rotors: names,
            balance: Some(b),
        },
        (Some(b), _) => LevelSpeed::Found(b),
        (None, Some((l, names))) => LevelSpeed::BeyondPropellerLimit {
            limit_mps: l,
            rotors: names,
            balance: None,
        },
        (None, None) => LevelSpeed::AboveSearchLimit(LEVEL_SPEED_SEARCH_LIMIT_MPS),
    }
}

/// The boundary between `ok(lo) = true` and `ok(hi) = false`, by bisection.
fn bisect(ok: impl Fn(f64) -> bool, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Everything `tiltsim aircraft` prints.
#[derive(Clone, Debug)]
pub struct AircraftReport {
    /// Sea-level air used throughout.
    pub air: AirState,
    /// Mass properties at the hover tilts.
    pub mass_hover: MassProperties,
    /// Mass properties at the cruise tilts.
    pub mass_cruise: MassProperties,
    /// Weight \[N\].
    pub weight_n: f64,
    /// The hover solution.
    pub hover: HoverSolution,
    /// Hover shaft power per rotor \[W\].
    pub hover_power_w: [f64; MAX_ROTORS],
    /// Maximum static thrust per rotor \[N\].
    pub max_static_thrust_n: [f64; MAX_ROTORS],
    /// Thrust-to-weight ratio \[-\].
    pub thrust_to_weight: f64,
    /// `(C_L,max, α)` [-, rad].
    pub cl_max: (f64, f64),
    /// Stall speed \[m/s\].
    pub stall_speed_mps: f64,
    /// Maximum level speed.
    pub level_speed: LevelSpeed,
}

/// Computes the report of a loaded aircraft.
pub fn analyse(a: &Aircraft) -> AircraftReport {
    let air = sea_level();
    let m = &a.model;
    let n = m.rotors_used();
    let mass_hover = mass_at(m, &a.hover_tilts_rad());
    let mass_cruise = mass_at(m, &a.cruise_tilts_rad());
    let weight_n = mass_hover.mass_kg * G0_MPS2;
    let hover = hover::hover(m, &a.hover_tilts_rad(), G0_MPS2, air.density_kgpm3);
    let mut hover_power_w = [0.0; MAX_ROTORS];
    let mut max_static = [0.0; MAX_ROTORS];
    for i in 0..n {
        let u = &m.rotors[i];
        if hover.speed_reachable[i] {
            hover_power_w[i] = u
                .propeller
                .loads(
                    &RotorInflow::from_air_velocity(Vector3::zeros()),
                    hover.speed_revps[i],
                    air.density_kgpm3,
                    air.speed_of_sound_mps,
                )
                .shaft_power_w;
        }
        max_static[i] = max_static_thrust_n(u, &air);
    }
    let thrust_to_weight = max_static[..n].iter().sum::<f64>() / weight_n;
    let cl_max = lift_coefficient_max(&m.aero);
    let stall = stall_speed_mps(&m.aero, weight_n, air.density_kgpm3);
    let level_speed = max_level_speed(a, weight_n, &air);
    AircraftReport {
        air,
        mass_hover,
        mass_cruise,
        weight_n,
        hover,
        hover_power_w,
        max_static_thrust_n: max_static,
        thrust_to_weight,
        cl_max,
        stall_speed_mps: stall,
        level_speed,
    }
}

/// `x`, with values that print as zero at 4 decimals made exactly +0 (no "-0.0000").
fn clean(x: f64) -> f64 {
    if x.abs() < 5e-5 {
        0.0
    } else {
        x
    }
}

fn inertia_line(m: &MassProperties) -> String {
    let i = &m.inertia_cg_b_kgm2;
    format!(
        "Ixx {:.4}  Iyy {:.4}  Izz {:.4}  Ixy {:.4}  Ixz {:.4}  Iyz {:.4} kg·m²",
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        clean(-i[(0, 1)]),
        clean(-i[(0, 2)]),
        clean(-i[(1, 2)])
    )
}

fn cg_line(m: &MassProperties) -> String {
    let c = m.cg_b_m;
    format!(
        "x {:+.4}  y {:+.4}  z {:+.4} m",
        clean(c.x),
        clean(c.y),
        clean(c.z)
    )
}

/// The report as printed by `tiltsim aircraft`.
pub fn format_report(a: &Aircraft, r: &AircraftReport) -> String {
    let m = &a.model;
    let n = m.rotors_used();
    let mut s = String::new();
    let _ = writeln!(s, "Aircraft: {} ({})", a.name(), a.path.display());
    if !a.file.description.is_empty() {
        let _ = writeln!(s, "  {}", a.file.description);
    }
    let _ = writeln!(
        s,
        "  {} rotors, {} control surfaces ({}), {} wheels",
        n,
        a.surface_names.len(),
        a.surface_names.join(", "),
        a.wheel_names.len()
    );
    let _ = writeln!(
        s,
        "  sea level ISA: ρ = {:.4} kg/m³, a = {:.1} m/s, g = {G0_MPS2} m/s²",
        r.air.density_kgpm3, r.air.speed_of_sound_mps
    );
    let rotor_mass: f64 = m.rotors[..n].iter().map(|u| u.body.mass_kg).sum();
    let _ = writeln!(s, "\nMass");
    let _ = writeln!(
        s,
        "  total mass         {:.3} kg (airframe {:.3} kg, rotor assemblies {:.3} kg); weight {:.1} N",
        r.mass_hover.mass_kg, m.airframe.mass_kg, rotor_mass, r.weight_n
    );
    let _ = writeln!(s, "  CG, hover tilt     {}", cg_line(&r.mass_hover));
    let _ = writeln!(s, "  CG, cruise tilt    {}", cg_line(&r.mass_cruise));
    let _ = writeln!(
        s,
        "  inertia about CG, hover tilt   {}",
        inertia_line(&r.mass_hover)
    );
    let _ = writeln!(
        s,
        "  inertia about CG, cruise tilt  {}",
        inertia_line(&r.mass_cruise)
    );

    let h = &r.hover;
    let status = match h.status {
        HoverStatus::Feasible => "feasible".to_string(),
        HoverStatus::SpeedLimit { rotor } => format!(
            "thrust of rotor {} ({}) needs more than its maximum speed",
            rotor + 1,
            a.rotors[rotor].name
        ),
        HoverStatus::NegativeThrust { rotor } => format!(
            "infeasible: rotor {} ({}) would need negative thrust",
            rotor + 1,
            a.rotors[rotor].name
        ),
        HoverStatus::Singular => {
            "infeasible: the rotor layout cannot balance weight, roll, pitch and yaw (singular)"
                .into()
        }
        HoverStatus::NoStaticThrust { rotor } => {
            format!("infeasible: rotor {} makes no static thrust", rotor + 1)
        }
        HoverStatus::InvalidInput => "invalid input".into(),
    };
    let rank = if h.status.balanced() && h.rank < 4 {
        format!(" (rank {} of 4: a redundant equation)", h.rank)
    } else {
        String::new()
    };
    let _ = writeln!(
        s,
        "\nHover at zero airspeed (minimum-norm thrusts, zero roll/pitch/yaw moment): {status}{rank}"
    );
    let _ = writeln!(
        s,
        "   #  rotor                  tilt_deg   hub x, y, z [m]           thrust_N   speed_rpm  speed_revps  of_max  power_W"
    );
    let poses: Vec<_> = (0..n)
        .map(|i| {
            m.rotors[i].body.pose(&RotorMotion {
                tilt_rad: a.rotors[i].hover_tilt_rad,
                ..Default::default()
            })
        })
        .collect();
    for (i, pose) in poses.iter().enumerate() {
        let p = pose.hub_b_m;
        let nmax = m.rotors[i].motor.max_speed_revps;
        let (rpm, revps, frac) = if h.speed_reachable[i] {
            (
                format!("{:10.1}", h.speed_revps[i] * 60.0),
                format!("{:11.3}", h.speed_revps[i]),
                format!("{:5.1} %", 100.0 * h.speed_revps[i] / nmax),
            )
        } else {
            (
                format!("{:>10}", "-"),
                format!("{:>11}", "-"),
                format!("{:>7}", "-"),
            )
        };
        let _ = writeln!(
            s,
            "  {:>2}  {:<22} {:8.1}   {:+7.3} {:+7.3} {:+7.3}   {:9.2}  {}  {}  {}  {:7.0}",
            i + 1,
            a.rotors[i].name,
            a.rotors[i].hover_tilt_rad / DEG,
            p.x,
            p.y,
            p.z,
            h.thrust_n[i],
            rpm,
            revps,
            frac,
            r.hover_power_w[i]
        );
    }
    let total: f64 = h.thrust_n[..n].iter().sum();
    let _ = writeln!(
        s,
        "  total thrust {:.2} N for weight {:.2} N; total power {:.0} W; residual moment {:.2e} N·m",
        total,
        h.weight_n,
        r.hover_power_w[..n].iter().sum::<f64>(),
        h.residual_moment_b_nm.norm()
    );

    let t_max: f64 = r.max_static_thrust_n[..n].iter().sum();
    let _ = writeln!(
        s,
        "\nThrust-to-weight ratio: {:.3} (max static thrust {:.1} N over weight {:.1} N)",
        r.thrust_to_weight, t_max, r.weight_n
    );
    let _ = writeln!(
        s,
        "Stall speed: {:.2} m/s ({:.1} km/h; C_L,max {:.4} at α {:.2}°, wing area {:.4} m²)",
        r.stall_speed_mps,
        r.stall_speed_mps * 3.6,
        r.cl_max.0,
        r.cl_max.1 / DEG,
        m.aero.reference_area_m2
    );
    let cruise: Vec<String> = cruise_rotors(a).map(|i| a.rotors[i].name.clone()).collect();
    let line = match &r.level_speed {
        LevelSpeed::Found(p) => format!(
            "{:.2} m/s ({:.1} km/h): full-speed thrust {:.1} N = drag at α {:.2}°",
            p.speed_mps,
            p.speed_mps * 3.6,
            p.thrust_n,
            p.alpha_rad / DEG
        ),
        LevelSpeed::BeyondPropellerLimit {
            limit_mps,
            rotors,
            balance,
        } => format!(
            "beyond the propeller limit: {} stop producing thrust at {:.2} m/s{}",
            rotors.join(", "),
            limit_mps,
            match balance {
                Some(b) => format!(
                    " (thrust = drag only at {:.2} m/s, with those propellers windmilling)",
                    b.speed_mps
                ),
                None => String::new(),
            }
        ),
        LevelSpeed::AboveSearchLimit(v) => format!("above {v:.0} m/s (search limit)"),
        LevelSpeed::BelowStall(p) => format!(
            "none: full-speed thrust {:.1} N is below the drag {:.1} N at the stall speed",
            p.thrust_n, p.drag_n
        ),
        LevelSpeed::NotApplicable => "not applicable (no cruise rotors or no stall speed)".into(),
    };
    let _ = writeln!(s, "Max level speed: {line}");
    let constant = cruise_rotors(a).any(|i| {
        matches!(
            m.rotors[i].propeller.model,
            fdm_core::propeller::ThrustModel::Constant(_)
        )
    });
    if constant {
        let _ = writeln!(
            s,
            "  (constant-coefficient thrust does not fall with inflow and the drag model has \
             no compressibility: an upper bound)"
        );
    }
    let _ = writeln!(
        s,
        "  (cruise thrust from {}; rotors with cruise tilt ≥ 45° taken as stopped)",
        if cruise.is_empty() {
            "no rotor".to_string()
        } else {
            cruise.join(", ")
        }
    );
    s
}
