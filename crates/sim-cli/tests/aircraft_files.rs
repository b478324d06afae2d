//! The shipped aircraft definitions (`assets/aircraft`): they load, reproduce the published
//! figures of METHODS §3.8 and §6 through the model functions (not by re-reading numbers
//! from the files), bad aircraft files fail with exit code 2 naming the file, key and
//! reason, and `tiltsim aircraft` runs on both.
use fdm_core::hover::{hover, HoverStatus};
use fdm_core::propeller::{Propeller, RotorInflow, ThrustModel};
use fdm_core::tiltrotor::{RotorUnit, MAX_ROTORS};
use fdm_core::Vector3;
use sim_cli::aircraft_file::Aircraft;
use sim_cli::aircraft_report::{
    self, lift_coefficient_max, mass_at, sea_level, stall_speed_mps, G0_MPS2,
};
use std::path::{Path, PathBuf};
use std::process::Command;

const RHO: f64 = 1.225;

fn aircraft_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/aircraft")
}

fn evtol() -> Aircraft {
    Aircraft::load(&aircraft_dir().join("evtol_8prop.toml")).unwrap()
}

fn uam() -> Aircraft {
    Aircraft::load(&aircraft_dir().join("uam_6rotor.toml")).unwrap()
}

/// The first model rotor whose propeller has diameter `d` [m].
fn unit_with_diameter(a: &Aircraft, d: f64) -> RotorUnit {
    *a.model.rotors[..a.model.rotors_used()]
        .iter()
        .find(|u| (u.propeller.diameter_m - d).abs() < 1e-9)
        .unwrap()
}

/// Thrust [N] at rotor speed `n` [rev/s] and axial inflow `v` [m/s], sea level.
fn thrust(p: &Propeller, n: f64, v: f64) -> f64 {
    p.loads(
        &RotorInflow::from_hub_velocity(Vector3::new(v, 0.0, 0.0)),
        n,
        RHO,
        340.0,
    )
    .thrust_n
}

/// Axial speed [m/s] at which the thrust at speed `n` vanishes (bisection on [0, 100]).
fn zero_thrust_speed(p: &Propeller, n: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 100.0);
    assert!(thrust(p, n, lo) > 0.0 && thrust(p, n, hi) < 0.0);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if thrust(p, n, mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn both_files_load_with_their_labels() {
    let e = evtol();
    assert_eq!(e.model.rotor_count, 8);
    assert_eq!(
        e.rotor_names(),
        [
            "front_inner_left",
            "front_inner_right",
            "front_outer_left",
            "front_outer_right",
            "rear_inner_left",
            "rear_inner_right",
            "rear_outer_left",
            "rear_outer_right"
        ]
    );
    assert_eq!(
        e.surface_names,
        ["aileron_left", "aileron_right", "elevator", "rudder"]
    );
    assert_eq!(e.model.surface_count(), 4);
    assert_eq!(e.model.gear.count(), 3);
    // Four 22 in in front, four 16 in at the rear, all tilting.
    for (i, u) in e.model.rotors[..8].iter().enumerate() {
        let (d, front) = if i < 4 {
            (0.5588, true)
        } else {
            (0.4064, false)
        };
        assert!((u.propeller.diameter_m - d).abs() < 1e-12);
        assert_eq!(u.body.pivot_b_m.x > 0.0, front);
        assert!(!e.rotors[i].fixed_tilt);
    }

    let u = uam();
    assert_eq!(u.model.rotor_count, 6);
    assert_eq!(
        u.rotor_names(),
        [
            "rotor1_front_left",
            "rotor2_front_right",
            "rotor3_middle_left",
            "rotor4_middle_right",
            "rotor5_rear_left",
            "rotor6_rear_right"
        ]
    );
    assert_eq!(
        u.surface_names,
        [
            "aileron_left",
            "aileron_right",
            "ruddervator_left",
            "ruddervator_right"
        ]
    );
}

#[test]
fn evtol_stall_speed_is_19_mps() {
    // Weight from the assembled mass properties, C_L,max from the aerodynamic model.
    let a = evtol();
    let w = mass_at(&a.model, &a.hover_tilts_rad()).mass_kg * G0_MPS2;
    let vs = stall_speed_mps(&a.model.aero, w, RHO);
    assert!(
        (vs - 19.0).abs() <= 0.5,
        "stall speed {vs} m/s, want 19 ± 0.5"
    );
    // Level flight exists just above it and not just below.
    let cl = lift_coefficient_max(&a.model.aero);
    let air = sea_level();
    assert!(aircraft_report::level_point(&a, cl, w, vs * 1.01, &air).is_some());
    assert!(aircraft_report::level_point(&a, cl, w, vs * 0.99, &air).is_none());
}

#[test]
fn evtol_16in_thrust_vanishes_at_j_05716_and_28_mps() {
    let a = evtol();
    let p16 = unit_with_diameter(&a, 0.4064);
    let n = p16.motor.max_speed_revps;
    // Static thrust positive; thrust falls monotonically with airspeed to zero.
    let mut prev = thrust(&p16.propeller, n, 0.0);
    assert!(prev > 0.0);
    for k in 1..=55 {
        let t = thrust(&p16.propeller, n, 0.5 * k as f64);
        assert!(t < prev, "thrust must fall with inflow");
        prev = t;
    }
    let v0 = zero_thrust_speed(&p16.propeller, n);
    let j0 = v0 / (n * p16.propeller.diameter_m);
    assert!(
        (j0 - 0.5716).abs() <= 0.01,
        "zero-thrust J {j0}, want 0.5716 ± 0.01"
    );
    assert!(
        (v0 - 28.0).abs() <= 1.5,
        "zero-thrust speed {v0} m/s, want 28 ± 1.5"
    );
    // The same J at another rotor speed (J, not airspeed, sets the zero).
    let v_half = zero_thrust_speed(&p16.propeller, 0.5 * n);
    assert!((v_half / (0.5 * n * 0.4064) - j0).abs() < 1e-6);
    // Maximum thrust close to linear in airspeed (8–28 m/s wind-tunnel range).
    let (t8, t18, t28) = (
        thrust(&p16.propeller, n, 8.0),
        thrust(&p16.propeller, n, 18.0),
        thrust(&p16.propeller, n, 28.0),
    );
    let static_t = thrust(&p16.propeller, n, 0.0);
    assert!((t18 - 0.5 * (t8 + t28)).abs() < 0.02 * static_t);
}

#[test]
fn evtol_22in_scales_from_16in_as_published() {
    let a = evtol();
    let (p16, p22) = (
        unit_with_diameter(&a, 0.4064),
        unit_with_diameter(&a, 0.5588),
    );
    let (n16, n22) = (p16.motor.max_speed_revps, p22.motor.max_speed_revps);
    let (d16, d22) = (p16.propeller.diameter_m, p22.propeller.diameter_m);
    // T_22(J) ≈ 2.1738 T_16(J) at full speed, matched J.
    for k in 0..=10 {
        let j = 0.05 * k as f64;
        let ratio =
            thrust(&p22.propeller, n22, j * n22 * d22) / thrust(&p16.propeller, n16, j * n16 * d16);
        assert!(
            (ratio / 2.1738 - 1.0).abs() <= 0.02,
            "J = {j}: T22/T16 = {ratio}, want 2.1738 ± 2 %"
        );
    }
    // J_22 ≈ 0.93 J_16 at full speed and the same airspeed, from the loads themselves.
    for v in [8.0, 15.0, 22.0, 28.0] {
        let j = |u: &RotorUnit, n: f64| {
            u.propeller
                .loads(
                    &RotorInflow::from_hub_velocity(Vector3::new(v, 0.0, 0.0)),
                    n,
                    RHO,
                    340.0,
                )
                .advance_ratio
        };
        let r = j(&p22, n22) / j(&p16, n16);
        assert!(
            (r - 0.93).abs() <= 0.01,
            "v = {v}: J22/J16 = {r}, want 0.93 ± 0.01"
        );
    }
}

#[test]
fn evtol_hovers_with_equal_margin_front_and_rear() {
    let a = evtol();
    let s = hover(&a.model, &a.hover_tilts_rad(), G0_MPS2, RHO);
    assert_eq!(s.status, HoverStatus::Feasible);
    let total: f64 = s.thrust_n[..8].iter().sum();
    assert!((total - s.weight_n).abs() < 1e-6 * s.weight_n);
    assert!(s.residual_moment_b_nm.norm() < 1e-6);
    // Front rotors carry about 2.17 times the rear ones (the CG was placed for it), so all
    // motors hover at a similar fraction of their maximum speed.
    let front = s.thrust_n[..4].iter().sum::<f64>();
    let rear = s.thrust_n[4..8].iter().sum::<f64>();
    assert!(
        (front / rear - 2.17).abs() < 0.1,
        "front/rear {}",
        front / rear
    );
    for i in 0..8 {
        let frac = s.speed_revps[i] / a.model.rotors[i].motor.max_speed_revps;
        assert!(
            (0.7..0.9).contains(&frac),
            "rotor {i} at {frac} of max speed"
        );
    }
    let r = aircraft_report::analyse(&a);
    assert!(
        (r.thrust_to_weight - 1.6).abs() < 0.05,
        "T/W {}",
        r.thrust_to_weight
    );
    // [B]: still climbing 2 m/s at 26 m/s, no level flight much beyond the 16 in limit.
    let cl = lift_coefficient_max(&a.model.aero);
    let p = aircraft_report::level_point(&a, cl, s.weight_n, 26.0, &sea_level()).unwrap();
    let climb_margin = (p.thrust_n - p.drag_n) / s.weight_n * 26.0;
    assert!(
        (climb_margin - 2.0).abs() < 0.3,
        "climb at 26 m/s: {climb_margin} m/s"
    );
    match r.level_speed {
        aircraft_report::LevelSpeed::Found(p) => {
            assert!(p.speed_mps > 26.0 && p.speed_mps < 28.0, "{}", p.speed_mps)
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn uam_holds_the_published_values() {
    let a = uam();
    let m = &a.model;
    assert_eq!(m.airframe.mass_kg, 2240.73);
    let i = m.airframe.inertia_cg_b_kgm2;
    assert_eq!(
        (i[(0, 0)], i[(1, 1)], i[(2, 2)]),
        (12000.0, 9400.0, 20000.0)
    );
    for u in &m.rotors[..6] {
        assert_eq!(u.body.mass_kg, 4.55);
        let j = u.body.inertia_r_kgm2;
        assert_eq!((j[(0, 0)], j[(1, 1)], j[(2, 2)]), (7.0, 3.5, 3.5));
        match u.propeller.model {
            ThrustModel::Constant(c) => assert_eq!((c.c_t, c.c_q), (1.0e-2, 6.3e-4)),
            other => panic!("{other:?}"),
        }
    }
    // Numbering: 1 and 6 diagonal partners, 3 and 4 the middle (tilting) pair.
    let p = |k: usize| m.rotors[k - 1].body.pivot_b_m;
    assert!((p(1) + p(6)).xy().norm() < 1e-12, "1 and 6 diagonal");
    assert!((p(2) + p(5)).xy().norm() < 1e-12, "2 and 5 diagonal");
    assert!(p(1).x > p(3).x && p(3).x > p(5).x);
    for k in 1..=6 {
        assert_eq!(a.rotors[k - 1].fixed_tilt, !(k == 3 || k == 4), "rotor {k}");
        assert!((a.rotors[k - 1].hover_tilt_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // Spin (−1)^(n−1).
        let s = m.rotors[k - 1].propeller.spin.sign();
        assert_eq!(s, if k % 2 == 1 { 1.0 } else { -1.0 }, "rotor {k}");
    }
    // Wing: S = b (c_r + c_t)/2 with the published planform.
    assert!((m.aero.reference_area_m2 - 13.72 * (2.075 + 0.970) / 2.0).abs() < 1e-3);
    assert_eq!(m.aero.span_m, 13.72);
}

#[test]
fn uam_hover_figure_of_merit_exceeds_one_as_noted() {
    // FM = T^{3/2} / (P √(2 ρ A)) from the model's own loads: the published C_T, C_Q give
    // 1.12 (the note in the file and in fdm_core::propeller).
    let a = uam();
    let u = &a.model.rotors[0];
    let l = u.propeller.loads(
        &RotorInflow::from_air_velocity(Vector3::zeros()),
        10.0,
        RHO,
        340.0,
    );
    let r = 0.5 * u.propeller.diameter_m;
    let area = std::f64::consts::PI * r * r;
    let fm = l.thrust_n.powf(1.5) / (l.shaft_power_w * (2.0 * RHO * area).sqrt());
    assert!(
        (fm - 1.0e-3 / (2f64.sqrt() * 6.3e-4)).abs() < 1e-9,
        "FM {fm}"
    );
    assert!(fm > 1.1);
}

#[test]
fn uam_hover_equal_and_one_rotor_out_matches_su_5_1() {
    let a = uam();
    let tilts = a.hover_tilts_rad();
    let s = hover(&a.model, &tilts, G0_MPS2, RHO);
    assert_eq!(s.status, HoverStatus::Feasible);
    for k in 0..6 {
        assert!((s.thrust_n[k] - s.weight_n / 6.0).abs() < 1e-6 * s.weight_n);
    }
    // Rotor 1 fails and its diagonal partner 6 is stopped: the four left (2–5) run about
    // 23 % faster with 50 % more thrust each, total unchanged [S §5.1].
    let mut four = a.model;
    let keep = [1usize, 2, 3, 4];
    for (slot, &k) in keep.iter().enumerate() {
        four.rotors[slot] = a.model.rotors[k];
    }
    four.rotor_count = 4;
    // Keep the failed rotors' mass in the airframe: mass and CG must not change.
    let whole = mass_at(&a.model, &tilts);
    let mut t4 = [0.0; MAX_ROTORS];
    t4[..4].copy_from_slice(&[tilts[1], tilts[2], tilts[3], tilts[4]]);
    let four_mass = mass_at(&four, &t4);
    let removed = whole.mass_kg - four_mass.mass_kg;
    four.airframe.mass_kg += removed;
    four.airframe.cg_b_m = (whole.cg_b_m * whole.mass_kg - four_mass.cg_b_m * four_mass.mass_kg
        + a.model.airframe.cg_b_m * a.model.airframe.mass_kg)
        / four.airframe.mass_kg;
    let s4 = hover(&four, &t4, G0_MPS2, RHO);
    assert_eq!(s4.status, HoverStatus::Feasible);
    assert!((s4.weight_n - s.weight_n).abs() < 1e-9 * s.weight_n);
    for (k, &orig) in keep.iter().enumerate() {
        let thrust_gain = s4.thrust_n[k] / s.thrust_n[orig];
        let speed_gain = s4.speed_revps[k] / s.speed_revps[orig];
        assert!(
            (thrust_gain - 1.5).abs() < 1e-6,
            "thrust gain {thrust_gain}"
        );
        assert!((speed_gain - 1.23).abs() < 0.01, "speed gain {speed_gain}");
        assert!(s4.speed_reachable[k]);
    }
}

struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!("tiltsim-aircraft-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Self(d)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn run_aircraft(files: &[&Path]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_tiltsim"))
        .arg("aircraft")
        .args(files)
        .output()
        .unwrap()
}

/// Writes the eVTOL file with `edit` applied and checks that `tiltsim aircraft` fails
/// with exit code 2, naming the file, the key and the reason, and printing nothing.
fn expect_bad(tag: &str, edit: &dyn Fn(String) -> String, key: &str, reason: &str) {
    let s = Scratch::new(tag);
    let text = std::fs::read_to_string(aircraft_dir().join("evtol_8prop.toml")).unwrap();
    let edited = edit(text.clone());
    assert_ne!(edited, text, "{tag}: the edit must change the file");
    let path = s.0.join("bad_evtol.toml");
    std::fs::write(&path, edited).unwrap();
    let r = run_aircraft(&[&path]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{tag}: {stderr}");
    assert!(
        stderr.contains("bad_evtol.toml"),
        "{tag}: names the file: {stderr}"
    );
    assert!(stderr.contains(key), "{tag}: names the key {key}: {stderr}");
    assert!(
        stderr.contains(reason),
        "{tag}: gives the reason {reason:?}: {stderr}"
    );
    assert!(r.stdout.is_empty(), "{tag}: prints no report");
}

#[test]
fn bad_aircraft_files_fail_with_file_key_and_reason() {
    expect_bad(
        "negative-mass",
        &|t| t.replace("mass_kg = 35.0", "mass_kg = -35.0"),
        "airframe.mass_kg",
        "positive",
    );
    expect_bad(
        "inertia",
        &|t| t.replace("izz_kgm2 = 12.6", "izz_kgm2 = 12.6\nixz_kgm2 = 9.0"),
        "airframe.inertia",
        "positive definite",
    );
    expect_bad(
        "tilt-order",
        &|t| {
            t.replacen(
                "min_deg = -5.0\nmax_deg = 95.0",
                "min_deg = 95.0\nmax_deg = -5.0",
                1,
            )
        },
        "rotors[0].tilt.min_deg",
        "ordered",
    );
    expect_bad(
        "too-many-rotors",
        &|t| {
            let extra = t[t.find("[[rotors]]\nname = \"rear_outer_left\"").unwrap()
                ..t.find("# Tricycle gear").unwrap()]
                .replace("rear_outer_left", "extra_left");
            t.replace("# Tricycle gear", &format!("{extra}# Tricycle gear"))
        },
        "rotors",
        "at most 8",
    );
    expect_bad(
        "unknown-key",
        &|t| {
            t.replacen(
                "diameter_m = 0.4064",
                "diameter_m = 0.4064\ndiameter_in = 16.0",
                1,
            )
        },
        "rotors[2].propeller.diameter_in",
        "unknown field",
    );
    expect_bad(
        "nan-coefficient",
        &|t| t.replace("c_l0 = 0.35", "c_l0 = nan"),
        "aero.c_l0",
        "finite",
    );
    expect_bad(
        "nan-table",
        &|t| t.replacen("c_t = [0.1, 0.08251", "c_t = [nan, 0.08251", 4),
        "rotors[0].propeller.table.c_t[0]",
        "finite",
    );
    expect_bad(
        "table-order",
        &|t| {
            t.replacen(
                "advance_ratio = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.5716, 0.65, 0.8]",
                "advance_ratio = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.5716, 0.5, 0.8]",
                4,
            )
        },
        "rotors[0].propeller.table.advance_ratio[7]",
        "strictly increasing",
    );
    expect_bad(
        "diameter",
        &|t| t.replacen("diameter_m = 0.4064", "diameter_m = 0.0", 2),
        "rotors[2].propeller.diameter_m",
        "positive",
    );
}

#[test]
fn cli_reports_both_aircraft() {
    let e = aircraft_dir().join("evtol_8prop.toml");
    let u = aircraft_dir().join("uam_6rotor.toml");
    let r = run_aircraft(&[&e, &u]);
    let out = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for needle in [
        "eVTOL 8-propeller",
        "UAM 6-rotor",
        "CG, hover tilt",
        "CG, cruise tilt",
        "inertia about CG",
        "feasible",
        "rear_outer_right",
        "rotor6_rear_right",
        "Thrust-to-weight ratio",
        "Stall speed: 19.0",
        "Max level speed",
    ] {
        assert!(out.contains(needle), "missing {needle:?} in\n{out}");
    }
    // A missing file is an I/O error (exit 1), not bad input.
    let r = run_aircraft(&[Path::new("/nonexistent/aircraft.toml")]);
    assert_eq!(r.status.code(), Some(1));
}
