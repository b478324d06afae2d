//! Stitched-model tables from the nonlinear tilt-rotor model (METHODS §4.1–4.3, §2):
//! level-flight trims over a grid of altitude × tilt × airspeed (in parallel,
//! [`crate::trim_grid`]), a linearization at each ([`fdm_core::linearize`]), and the
//! reduction of each linear model to the table's states.
//!
//! Table states: `u, v, w, p, q, r, φ, θ, ψ`, then the rotor speeds [rev/s], the tilts of
//! the tilting rotors \[rad\] and the surface positions \[rad\]; inputs: the rotor speed,
//! tilt and surface commands ([`crate::stitch_states`]). The scheduling states are not
//! table states (quasi-LPV, METHODS §4.1): the derivatives with respect to the NED
//! position (altitude) are dropped, and its effect enters through the trim tables; the
//! derivatives with respect to `u` and `w` are kept (airspeed is scheduled, not `u` or
//! `w`). The collective tilt is an external scheduling parameter (`tilt_deg`, the mean of
//! the tilts in the loop); the derivatives with respect to each tilt are kept, so a
//! differential tilt (the tilts' differences from that mean, whose trim they all share)
//! acts through the matrices — at hover the strongest yaw control.
//!
//! The rigid-body rows hold stability derivatives only: `A_full − K` with `K` the
//! Jacobian of gravity, `−ω × v` and the kinematics at the trim
//! ([`crate::stitch_kinematics`]); the Euler-angle rows are zero.
//!
//! Outside the trimmable corridor (a trim that does not converge) the point gets the
//! model of the nearest converged speed on its (altitude, tilt) line — the edge model of
//! METHODS §4.3 below or above the corridor, the nearest neighbour inside it — so the grid
//! stays rectangular; the report lists every clipped point. A line with no converged
//! trim is an error.
use crate::aircraft_file::Aircraft;
use crate::error::{Error, Result};
use crate::stitch_file::{AxisData, TableData};
use crate::stitch_kinematics::kinematic_jacobian;
pub use crate::stitch_states::{state_map, StateMap};
use crate::trim_grid::{level_lines, trim_grid};
use crate::trim_presets::{environment_at, DEFAULT_MAX_PITCH_RAD};
use crate::trim_report::TrimOutcome;
use fdm_core::linearize::{input_of, linearize, Frame, Linearization};
use fdm_core::stitch_table::AxisKind;
use rayon::prelude::*;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The grid to build on.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildSpec {
    /// Airspeeds [m/s], increasing.
    pub speeds_mps: Vec<f64>,
    /// Tilts of the tilting rotors \[deg\], increasing.
    pub tilts_deg: Vec<f64>,
    /// Altitudes \[m\], increasing.
    pub altitudes_m: Vec<f64>,
}

/// A grid point whose model was copied from a neighbour.
#[derive(Clone, Debug, PartialEq)]
pub struct ClippedPoint {
    /// Altitude \[m\].
    pub altitude_m: f64,
    /// Tilt \[deg\].
    pub tilt_deg: f64,
    /// Airspeed [m/s].
    pub speed_mps: f64,
    /// The speed whose model it holds [m/s].
    pub from_speed_mps: f64,
}

/// What the build did.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildReport {
    /// Grid points.
    pub points: usize,
    /// Points trimmed and linearized.
    pub converged: usize,
    /// Points holding a neighbour's model.
    pub clipped: Vec<ClippedPoint>,
}

/// Fills a table record from a trim and its linearization (module header).
pub fn fill_record(rec: &mut [f64], map: &StateMap, o: &TrimOutcome, lin: &Linearization, g: f64) {
    let n_x = map.states.len();
    let n_z = n_x + map.inputs.len();
    let env = environment_at(o.request.altitude_m);
    let frame = Frame::at(&env, &o.result.state);
    let x0 = frame.to_lin(&o.result.state);
    let u0 = input_of(&o.result.commands);
    for (i, &li) in map.states.iter().enumerate() {
        rec[i] = x0[li];
    }
    for (j, &lj) in map.inputs.iter().enumerate() {
        rec[n_x + j] = u0[lj];
    }
    let k = kinematic_jacobian([x0[0], x0[1], x0[2]], x0[6], x0[7], g);
    for (i, &li) in map.states.iter().enumerate() {
        if (6..9).contains(&i) {
            for j in 0..n_z {
                rec[n_z + j * n_x + i] = 0.0;
            }
            continue;
        }
        for (j, &lj) in map.states.iter().enumerate() {
            let kij = if i < 9 && j < 9 { k[i][j] } else { 0.0 };
            rec[n_z + j * n_x + i] = lin.a[(li, lj)] - kij;
        }
        for (j, &lj) in map.inputs.iter().enumerate() {
            rec[n_z + (n_x + j) * n_x + i] = lin.b[(li, lj)];
        }
    }
}

/// Builds the table of `spec` for `a` (module header).
pub fn build(a: &Aircraft, spec: &BuildSpec) -> Result<(TableData, BuildReport)> {
    let bad = |key: &str, r: &str| Error::config(&a.path, key, r);
    for (key, v) in [
        ("speeds", &spec.speeds_mps),
        ("tilts", &spec.tilts_deg),
        ("altitudes", &spec.altitudes_m),
    ] {
        if v.is_empty() || v.iter().any(|x| !x.is_finite()) || v.windows(2).any(|w| w[1] <= w[0]) {
            return Err(bad(
                key,
                "grid values must be finite and strictly increasing",
            ));
        }
    }
    let tilts_rad: Vec<f64> = spec.tilts_deg.iter().map(|t| t * DEG).collect();
    let lines = level_lines(
        &spec.speeds_mps,
        &tilts_rad,
        &spec.altitudes_m,
        DEFAULT_MAX_PITCH_RAD,
    );
    let trims = trim_grid(a, &lines, true)?;
    let lins: Vec<Vec<Option<Linearization>>> = trims
        .par_iter()
        .map(|line| {
            line.iter()
                .map(|o| {
                    o.converged().then(|| {
                        linearize(
                            &a.model,
                            &environment_at(o.request.altitude_m),
                            &o.operating_point(),
                        )
                    })
                })
                .collect()
        })
        .collect();
    let map = state_map(a);
    let mut axes = Vec::new();
    if spec.altitudes_m.len() > 1 {
        axes.push(AxisData {
            kind: AxisKind::Altitude,
            name: "altitude_m".into(),
            values: spec.altitudes_m.clone(),
        });
    }
    if spec.tilts_deg.len() > 1 {
        axes.push(AxisData {
            kind: AxisKind::External,
            name: "tilt_deg".into(),
            values: spec.tilts_deg.clone(),
        });
    }
    axes.push(AxisData {
        kind: AxisKind::Airspeed,
        name: "airspeed_mps".into(),
        values: spec.speeds_mps.clone(),
    });
    let mut t = TableData::zeroed(axes, map.state_names.clone(), map.input_names.clone());
    let g = crate::units::G0_MPS2;
    t.gravity_mps2 = g;
    let mut report = BuildReport {
        points: 0,
        converged: 0,
        clipped: Vec::new(),
    };
    let n_v = spec.speeds_mps.len();
    let mut mass_set = false;
    for (li, (line, line_lins)) in trims.iter().zip(&lins).enumerate() {
        let ok: Vec<usize> = (0..n_v).filter(|&k| line_lins[k].is_some()).collect();
        let alt = spec.altitudes_m[li / spec.tilts_deg.len()];
        let tilt = spec.tilts_deg[li % spec.tilts_deg.len()];
        if ok.is_empty() {
            return Err(bad(
                "tilts",
                &format!("no speed trims at tilt {tilt}° and altitude {alt} m: nothing to clip to"),
            ));
        }
        for k in 0..n_v {
            let src = *ok.iter().min_by_key(|&&s| s.abs_diff(k)).unwrap_or(&ok[0]);
            let (o, lin) = (&line[src], line_lins[src].as_ref());
            let Some(lin) = lin else { continue };
            if !mass_set {
                let m = &o.outputs.mass;
                let j = m.inertia_ref_b();
                t.mass_kg = m.mass_kg;
                t.inertia_kgm2 = [
                    j[(0, 0)],
                    j[(1, 1)],
                    j[(2, 2)],
                    j[(0, 1)],
                    j[(0, 2)],
                    j[(1, 2)],
                ];
                mass_set = true;
            }
            fill_record(t.record_mut(li * n_v + k), &map, o, lin, g);
            report.points += 1;
            if src == k {
                report.converged += 1;
            } else {
                report.clipped.push(ClippedPoint {
                    altitude_m: alt,
                    tilt_deg: tilt,
                    speed_mps: spec.speeds_mps[k],
                    from_speed_mps: spec.speeds_mps[src],
                });
            }
        }
    }
    Ok((t, report))
}
