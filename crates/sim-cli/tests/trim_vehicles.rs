//! Vehicle-level trim, linearization and envelope evidence (METHODS §1.5, §2) on the two
//! shipped aircraft, compared with statics worked independently of the solver (thrust =
//! weight, the lever rule, thrust = drag), the published figures of [S §5] and [B §6],
//! and the aircraft report's independent stall and maximum-level-speed estimates.
//! Each test prints its table (`cargo test -- --nocapture` shows them).
use fdm_core::aerodynamics::{self, AirData};
use fdm_core::linearize::{input_of, input_scale, rate, state_scale, Frame, LIN_STATE_LEN};
use fdm_core::propeller::ThrustModel;
use fdm_core::trim::{Status, Unknown};
use fdm_core::Vector3;
use sim_cli::aircraft_file::Aircraft;
use sim_cli::aircraft_report::{self, LevelSpeed};
use sim_cli::envelope::{envelope, EnvelopeSpec};
use sim_cli::linear_model::LinearModel;
use sim_cli::trim_grid::{level_lines, trim_grid};
use sim_cli::trim_presets::{build, TiltSetting, TrimRequest};
use sim_cli::trim_report::{diagnose, failure_reason, trim, TrimOutcome};
use std::path::PathBuf;
use std::process::Command;

const DEG: f64 = std::f64::consts::PI / 180.0;
const G: f64 = 9.806_65;

fn asset(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/aircraft")
        .join(name)
}

fn load(name: &str) -> Aircraft {
    Aircraft::load(&asset(name)).expect("shipped aircraft loads")
}

fn thrust(o: &TrimOutcome, i: usize) -> f64 {
    o.outputs.rotor[i].thrust_n
}

/// Speed [rev/s] at which a constant-coefficient rotor ([S 33]) makes `t` N:
/// `T = C_T ρ π R² (2π n R)²`.
fn constant_model_speed(a: &Aircraft, i: usize, t: f64, rho: f64) -> f64 {
    let p = &a.model.rotors[i].propeller;
    let ThrustModel::Constant(c) = p.model else {
        panic!("rotor {i} is not constant-coefficient")
    };
    let r = 0.5 * p.diameter_m;
    (t / (c.c_t * rho * std::f64::consts::PI * r * r)).sqrt() / (2.0 * std::f64::consts::PI * r)
}

#[test]
fn uam_rotor_failure_in_vertical_take_off_stops_the_diagonal_partner() {
    // [S §5.1]: rotor 1 fails in vertical take-off; the trim sets rotor 6 (its diagonal
    // partner) to zero, the other four run ≈ 23 % faster with ≈ 50 % more thrust each.
    let a = load("uam_6rotor.toml");
    let healthy = trim(&a, &TrimRequest::hover(0.0)).unwrap();
    let mut req = TrimRequest::hover(0.0);
    req.failed_rotors = vec![0];
    let failed = trim(&a, &req).unwrap();
    assert_eq!(healthy.result.status, Status::Converged);
    assert_eq!(
        failed.result.status,
        Status::Converged,
        "{}",
        failure_reason(&failed)
    );
    assert!(healthy.result.residual_norm < 1e-8 && failed.result.residual_norm < 1e-8);
    // The failed problem's unknowns: pitch, roll and the five healthy rotors one by one.
    let p = &failed.problem.problem;
    let speeds: Vec<u16> = p.unknowns[..p.unknown_count]
        .iter()
        .filter_map(|u| match u {
            Unknown::RotorSpeed(m) => Some(*m),
            _ => None,
        })
        .collect();
    assert_eq!(speeds, vec![0b10, 0b100, 0b1000, 0b1_0000, 0b10_0000]);

    // Statics: six equal rotors carry W/6 each at the speed of C_T.
    let w = healthy.outputs.mass.mass_kg * G;
    let rho = healthy.outputs.flight.air.density_kgpm3;
    let n_h = constant_model_speed(&a, 0, w / 6.0, rho);
    let n_f = constant_model_speed(&a, 1, w / 4.0, rho);
    println!("UAM vertical take-off, rotor 1 failed (weight {w:.1} N, ρ {rho:.4} kg/m³)");
    println!(" rotor  healthy_rpm  healthy_N  failed_rpm   failed_N  speed_ratio  thrust_ratio");
    for i in 0..6 {
        let (nh, nf) = (
            healthy.result.state.rotor_speed_revps[i],
            failed.result.state.rotor_speed_revps[i],
        );
        println!(
            "  {:>4}  {:11.2}  {:9.1}  {:10.2}  {:9.1}  {:11.4}  {:12.4}",
            i + 1,
            nh * 60.0,
            thrust(&healthy, i),
            nf * 60.0,
            thrust(&failed, i),
            nf / nh,
            thrust(&failed, i) / thrust(&healthy, i)
        );
        assert!(
            (nh - n_h).abs() < 1e-6 * n_h,
            "healthy rotor {i}: {nh} vs statics {n_h}"
        );
    }
    let total = |o: &TrimOutcome| (0..6).map(|i| thrust(o, i)).sum::<f64>();
    println!(
        "  total thrust: healthy {:.2} N, failed {:.2} N; statics: one-out speed {:.2} rpm ({:.2} % faster)",
        total(&healthy),
        total(&failed),
        n_f * 60.0,
        100.0 * (n_f / n_h - 1.0)
    );
    let s = &failed.result.state.rotor_speed_revps;
    assert_eq!(s[0], 0.0, "the failed rotor is held stopped");
    assert!(s[5] < 0.01 * n_h, "rotor 6 is (near) zero: {} rev/s", s[5]);
    assert!(thrust(&failed, 5) < 1e-6 * w);
    for (i, &si) in s.iter().enumerate().take(5).skip(1) {
        let ratio = si / n_h;
        assert!((1.22..=1.24).contains(&ratio), "rotor {}: {ratio}", i + 1);
        let t = thrust(&failed, i) / thrust(&healthy, i);
        assert!(
            (1.45..=1.55).contains(&t),
            "rotor {} thrust ratio {t}",
            i + 1
        );
        assert!(
            (s[i] - n_f).abs() < 1e-4 * n_f,
            "rotor {}: {} vs W/4 statics {n_f}",
            i + 1,
            s[i]
        );
    }
    assert!((total(&failed) - total(&healthy)).abs() < 1e-6 * w);
    assert!((total(&healthy) - w).abs() < 1e-6 * w);
}

#[test]
fn uam_transition_trims_converge_as_the_middle_rotors_tilt_down() {
    // [S §5.2]: only the middle pair tilts, 90° → 60° → 30° → 0°, forward speed rising to
    // the 68 m/s level cruise at 304.8 m; front and rear rotors slow as wing lift builds.
    // Unknowns: pitch, both ruddervators together, the front, middle and rear pair
    // speeds; in cruise (0°) the lift rotors are stopped and the middle pair alone
    // balances the drag.
    let a = load("uam_6rotor.toml");
    let h = 304.8;
    let schedule = [
        (90.0, 0.0),
        (90.0, 10.0),
        (60.0, 20.0),
        (60.0, 30.0),
        (30.0, 40.0),
        (30.0, 50.0),
        (0.0, 68.0),
    ];
    println!("UAM transition at {h} m (middle rotors tilting; front/rear fixed at 90°)");
    println!(
        " tilt_deg  V_mps  status     residual  pitch_deg  rudvtr_deg  front_rpm  middle_rpm  rear_rpm  η_airframe"
    );
    let mut lift_speeds = Vec::new();
    let mut etas = Vec::new();
    let mut last = None;
    for (tilt, v) in schedule {
        let mut req = TrimRequest::level(v, TiltSetting::Given(tilt * DEG), h);
        if tilt == 0.0 {
            req.speed_groups = Some(vec![0b00_1100]);
            req.held_speed_revps = 0.0;
        }
        let o = trim(&a, &req).unwrap();
        let s = &o.result.state;
        println!(
            "  {:7.1}  {:5.1}  {:9}  {:9.2e}  {:9.3}  {:10.3}  {:9.2}  {:10.2}  {:8.2}  {:10.4}",
            tilt,
            v,
            format!("{:?}", o.result.status),
            o.result.residual_norm,
            o.outputs.flight.q_nb.to_euler().pitch_rad / DEG,
            s.surface_rad[2] / DEG,
            s.rotor_speed_revps[0] * 60.0,
            s.rotor_speed_revps[2] * 60.0,
            s.rotor_speed_revps[4] * 60.0,
            o.outputs.airframe_load_factor
        );
        assert_eq!(
            o.result.status,
            Status::Converged,
            "{tilt}° {v} m/s: {}",
            failure_reason(&o)
        );
        assert!(o.result.residual_norm < 1e-8);
        // Ruddervators move together; left-right symmetry holds.
        assert_eq!(s.surface_rad[2], s.surface_rad[3]);
        assert!((s.rotor_speed_revps[0] - s.rotor_speed_revps[1]).abs() < 1e-9);
        lift_speeds.push(s.rotor_speed_revps[0].max(s.rotor_speed_revps[4]));
        etas.push(o.outputs.airframe_load_factor);
        last = Some(o);
    }
    for k in 1..lift_speeds.len() {
        assert!(
            lift_speeds[k] <= lift_speeds[k - 1] + 1e-6,
            "front/rear rotors slow down along the transition: {lift_speeds:?}"
        );
        assert!(etas[k] >= etas[k - 1] - 1e-3, "wing lift builds: {etas:?}");
    }
    // Hover end: six equal rotors carry W/6 (statics).
    // Cruise end: thrust = drag and lift + thrust·sin θ = weight (statics of the trimmed
    // point, airframe loads from the aerodynamic model alone).
    let o = last.unwrap();
    let fc = &o.outputs.flight;
    let theta = fc.q_nb.to_euler().pitch_rad;
    let ns = a.model.surface_count();
    let aero = aerodynamics::loads(
        &a.model.aero,
        &AirData::new(fc.v_air_b_mps, fc.air.density_kgpm3),
        &Vector3::zeros(),
        &o.result.state.surface_rad[..ns],
    );
    let t_mid = thrust(&o, 2) + thrust(&o, 3);
    let w = o.outputs.mass.mass_kg * G;
    println!(
        "  cruise: middle-pair thrust {:.1} N, airframe drag {:.1} N, lift {:.1} N, weight {:.1} N",
        t_mid, aero.drag_n, aero.lift_n, w
    );
    assert!((t_mid * theta.cos() - aero.drag_n).abs() < 0.01 * aero.drag_n);
    assert!((aero.lift_n + t_mid * theta.sin() - w).abs() < 0.01 * w);
}

#[test]
fn evtol_envelope_shows_the_stall_speed_and_the_propeller_limit() {
    let a = load("evtol_8prop.toml");
    let spec = EnvelopeSpec::default();
    let t0 = std::time::Instant::now();
    let env = envelope(&a, &spec).unwrap();
    println!("{} (computed in {:.2?})", env.summary(), t0.elapsed());
    // Independent references: the aircraft report's stall speed (C_L,max of the lift
    // curve) and maximum level speed (full-speed thrust = drag, rotor lift neglected).
    let rep = aircraft_report::analyse(&a);
    let vs = rep.stall_speed_mps;
    let v_max = match rep.level_speed {
        LevelSpeed::Found(p) => p.speed_mps,
        other => panic!("the eVTOL has a maximum level speed: {other:?}"),
    };
    println!("  report: stall {vs:.2} m/s, max level speed {v_max:.2} m/s");
    assert!(
        (vs - 19.0).abs() < 0.2 && (v_max - 27.3).abs() < 0.5,
        "{vs} {v_max}"
    );
    // Every converged point is balanced to 1e-8 of the weight.
    for p in env.points.iter().filter(|p| p.trimmed()) {
        assert!(p.residual < 1e-8, "{p:?}");
    }
    // The trimmable region has no holes: at each tilt the trimmed speeds are contiguous,
    // and at each speed the trimmed tilts are (a failed solve inside would show as one).
    let nv = spec.speeds_mps.len();
    let contiguous = |ok: &[bool]| {
        let first = ok.iter().position(|b| *b);
        let last = ok.iter().rposition(|b| *b);
        match (first, last) {
            (Some(f), Some(l)) => ok[f..=l].iter().all(|b| *b),
            _ => true,
        }
    };
    for ti in 0..spec.tilts_rad.len() {
        let ok: Vec<bool> = env.line(ti).iter().map(|p| p.trimmed()).collect();
        assert!(
            contiguous(&ok),
            "tilt {:.0}°: {ok:?}",
            spec.tilts_rad[ti] / DEG
        );
    }
    for k in 0..nv {
        let ok: Vec<bool> = (0..spec.tilts_rad.len())
            .map(|ti| env.points[ti * nv + k].trimmed())
            .collect();
        assert!(contiguous(&ok), "speed {} m/s: {ok:?}", spec.speeds_mps[k]);
    }
    // Hover trims at the hover tilt; the phase boundaries of METHODS §1.5.
    assert!(env.line(spec.tilts_rad.len() - 1)[0].trimmed());
    assert!((env.hover_limit_mps - vs * 0.1f64.sqrt()).abs() < 1e-6);
    assert!((env.cruise_from_mps - 1.2 * vs).abs() < 1e-6);

    // Tilt 0 (cruise): the edges on a fine grid, against the stall and the
    // propeller-limited maximum level speed.
    let fine: Vec<f64> = (0..=120).map(|k| 17.0 + 0.1 * f64::from(k)).collect();
    let lines = level_lines(&fine, &[0.0], &[0.0], spec.max_pitch_rad);
    let line = &trim_grid(&a, &lines, true).unwrap()[0];
    let ok: Vec<f64> = fine
        .iter()
        .zip(line)
        .filter(|(_, o)| o.converged())
        .map(|(v, _)| *v)
        .collect();
    let (lo, hi) = (ok[0], ok[ok.len() - 1]);
    println!("  tilt 0°: level flight trims from {lo:.1} to {hi:.1} m/s (0.1 m/s grid)");
    assert!(
        (lo - vs).abs() <= 0.5,
        "starts at the stall speed {vs}: {lo}"
    );
    assert!(
        (hi - v_max).abs() <= 0.5,
        "ends at the maximum level speed {v_max}: {hi}"
    );
    // Past the end every rotor is at its maximum speed (the propeller limit).
    let beyond = &line[fine.iter().position(|v| *v > hi + 0.05).unwrap()];
    assert!(!beyond.converged());
    let at_max = (0..8).all(|i| {
        beyond.result.state.rotor_speed_revps[i] >= 0.999 * a.model.rotors[i].motor.max_speed_revps
    });
    assert!(at_max, "{:?}", beyond.result.state.rotor_speed_revps);
}

#[test]
fn evtol_hover_without_augmentation_has_unstable_modes() {
    let a = load("evtol_8prop.toml");
    let o = trim(&a, &TrimRequest::hover(0.0)).unwrap();
    assert_eq!(o.result.status, Status::Converged);
    let op = o.operating_point();
    let env = o.problem.env;
    let names = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let mut any_unstable_pair = false;
    for (title, states) in [
        ("longitudinal", names(&["u", "w", "q", "theta"])),
        ("lateral", names(&["v", "p", "r", "phi"])),
    ] {
        let lm = LinearModel::build(&a.model, &env, &op, &states, &[], &[]).unwrap();
        let modes = lm.modes().unwrap();
        println!(
            "eVTOL hover, {title} modes:\n{}",
            LinearModel::modes_table(&modes)
        );
        any_unstable_pair |= modes.iter().any(|m| m.unstable() && m.imag > 1e-3);
        // Closed forms at hover: ∂u̇/∂θ = −g, ∂v̇/∂φ = g.
        if title == "longitudinal" {
            assert!((lm.a[0][3] + G).abs() < 1e-6 * G, "{}", lm.a[0][3]);
        } else {
            assert!((lm.a[0][3] - G).abs() < 1e-6 * G, "{}", lm.a[0][3]);
        }
    }
    assert!(
        any_unstable_pair,
        "an unaugmented hover has an unstable oscillation"
    );

    // Richardson against plain central differences on the full model.
    let full = LinearModel::build(&a.model, &env, &op, &[], &[], &[]).unwrap();
    let lin = fdm_core::linearize::linearize(&a.model, &env, &op);
    let frame = Frame::at(&env, &op.state);
    let x0 = frame.to_lin(&op.state);
    let u0 = input_of(&op.commands);
    let mut worst = 0.0f64;
    let mut worst10 = 0.0f64;
    let mut biggest = 0.0f64;
    for i in 0..LIN_STATE_LEN {
        for (factor, w) in [(1.0, &mut worst), (10.0, &mut worst10)] {
            let h = 1e-4 * factor * state_scale(&a.model, i);
            let (mut xp, mut xm) = (x0, x0);
            xp[i] += h;
            xm[i] -= h;
            let col = (rate(&a.model, &env, &frame, &op, &xp, &u0)
                - rate(&a.model, &env, &frame, &op, &xm, &u0))
                / (2.0 * h);
            for r in 0..LIN_STATE_LEN {
                *w = w.max((col[r] - lin.a[(r, i)]).abs());
                biggest = biggest.max(lin.a[(r, i)].abs());
            }
        }
    }
    let _ = input_scale(&a.model, 0);
    println!(
        "  full model: max |A| {biggest:.3e}; Richardson error estimate {:.3e}; |plain(h) − Richardson| {worst:.3e}, |plain(10h) − Richardson| {worst10:.3e}; {} states kept by default",
        lin.a_error,
        full.states.len()
    );
    assert!(
        lin.a_error < 1e-6 * biggest,
        "error estimate small relative to the entries"
    );
    // Plain differences approach the extrapolated value as h² (10h is ≈ 100× further),
    // and the plain step-h error is the one the estimate measures (4/3 of it).
    assert!(
        worst <= 4.0 / 3.0 * lin.a_error + 1e-9 * biggest,
        "{worst} vs {}",
        lin.a_error
    );
    assert!(worst10 > 10.0 * worst, "{worst10} vs {worst}");
}

#[test]
fn infeasible_requests_fail_with_a_status_and_diagnostics() {
    let a = load("evtol_8prop.toml");
    let check_finite = |o: &TrimOutcome| {
        assert!(o.result.residual_norm.is_finite());
        assert!(o.result.values.iter().all(|v| v.is_finite()));
        assert!(o
            .result
            .state
            .rotor_speed_revps
            .iter()
            .all(|v| v.is_finite()));
    };
    // Faster than the propellers can pull (the 16 in props stop making thrust at 27.9 m/s).
    let fast = trim(&a, &TrimRequest::level(35.0, TiltSetting::Given(0.0), 0.0)).unwrap();
    check_finite(&fast);
    assert_ne!(fast.result.status, Status::Converged);
    assert!(fast.result.residual_norm > 1e-3);
    println!(
        "35 m/s at tilt 0: {:?}: {}",
        fast.result.status,
        failure_reason(&fast)
    );
    assert!(failure_reason(&fast).contains("bound hit"));

    // A vertical climb accelerating beyond the thrust margin: T/W from the report.
    let tw = aircraft_report::analyse(&a).thrust_to_weight;
    let req = TrimRequest {
        preset: sim_cli::trim_presets::Preset::Climb,
        vertical_accel_mps2: (tw - 1.0) * G + 2.0,
        ..TrimRequest::default()
    };
    let climb = trim(&a, &req).unwrap();
    check_finite(&climb);
    assert_ne!(climb.result.status, Status::Converged);
    println!(
        "climb at {:.2} m/s² (T/W {tw:.3}): {:?}: {}",
        req.vertical_accel_mps2,
        climb.result.status,
        failure_reason(&climb)
    );
    for i in 0..8 {
        let n = climb.result.state.rotor_speed_revps[i];
        assert!(
            n >= 0.999 * a.model.rotors[i].motor.max_speed_revps,
            "rotor {i} at {n}"
        );
    }
    // Just inside the margin it trims.
    let ok = trim(
        &a,
        &TrimRequest {
            vertical_accel_mps2: (tw - 1.0) * G - 0.5,
            ..req.clone()
        },
    )
    .unwrap();
    assert_eq!(
        ok.result.status,
        Status::Converged,
        "{}",
        failure_reason(&ok)
    );

    // Unknowns that do not affect the residuals: the surfaces at zero airspeed, from an
    // unbalanced base point.
    let mut pp = build(&a, &TrimRequest::hover(0.0)).unwrap();
    let p = &mut pp.problem;
    for i in 0..8 {
        p.base.rotor_speed_revps[i] *= 0.8;
    }
    p.unknown_count = 0;
    p.add_with_limits(&a.model, Unknown::Surface(2), 0.0);
    p.add_with_limits(&a.model, Unknown::Surfaces(0b11), 0.0);
    pp.labels = vec!["elevator".into(), "ailerons".into()];
    pp.units = vec!["deg", "deg"];
    let result = pp.problem.solve(&a.model, &pp.env);
    let (_, outputs) = a.model.derivative(
        &pp.env,
        &result.state.to_vector(),
        &result.commands,
        &pp.problem.faults,
        &Vector3::zeros(),
    );
    let o = TrimOutcome {
        request: TrimRequest::hover(0.0),
        problem: pp,
        result,
        outputs,
    };
    check_finite(&o);
    assert_eq!(o.result.status, Status::SingularJacobian);
    let d = diagnose(&a, &o);
    println!("surfaces in hover: {}; {d:?}", failure_reason(&o));
    assert!(d.iter().any(|s| s.contains("\"elevator\" does not affect")));
    assert!(d.iter().any(|s| s.contains("\"ailerons\" does not affect")));
    assert!(d
        .iter()
        .any(|s| s.contains("w_dot") && s.contains("not affected")));
}

fn tiltsim(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tiltsim"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn cli_exit_codes_name_the_reason() {
    let ev = asset("evtol_8prop.toml");
    let ev = ev.to_str().unwrap();
    let uam = asset("uam_6rotor.toml");
    let uam = uam.to_str().unwrap();
    let (code, out, _) = tiltsim(&["trim", uam, "--fail-rotor", "1"]);
    assert_eq!(code, 0);
    assert!(out.contains("Status: converged") && out.contains("failed"));
    // Failed trims: exit 1, reason on stderr, best point on stdout.
    for args in [
        vec![
            "trim",
            ev,
            "--preset",
            "level",
            "--speed",
            "35",
            "--tilt-deg",
            "0",
        ],
        vec!["trim", ev, "--preset", "climb", "--accel", "9"],
        vec![
            "linearize",
            ev,
            "--preset",
            "level",
            "--speed",
            "35",
            "--tilt-deg",
            "0",
        ],
    ] {
        let (code, out, err) = tiltsim(&args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains("trim failed: bound hit"), "{err}");
        assert!(out.contains("best point found"), "{out}");
        assert!(!out.contains("NaN"));
    }
    // Bad input: exit 2 naming the option or file.
    for (args, what) in [
        (
            vec![
                "trim",
                ev,
                "--preset",
                "level",
                "--speed",
                "20",
                "--tilt-deg",
                "120",
            ],
            "--tilt-deg",
        ),
        (vec!["trim", ev, "--fail-rotor", "9"], "--fail-rotor"),
        (
            vec![
                "trim", ev, "--preset", "level", "--speed", "10", "--climb", "12",
            ],
            "--climb",
        ),
        (
            vec!["trim", "no/such/aircraft.toml"],
            "no/such/aircraft.toml",
        ),
        (vec!["linearize", ev, "--states", "u,zz"], "zz"),
        (vec!["envelope", ev, "--speeds", "0:x:1"], "--speeds"),
    ] {
        let (code, _, err) = tiltsim(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(what), "{args:?}: {err}");
    }
    // Linearize prints named matrices and the modes; --json writes them.
    let dir = std::env::temp_dir().join(format!("tiltsim-lin-{}", std::process::id()));
    let json = dir.join("hover.json");
    std::fs::create_dir_all(&dir).unwrap();
    let (code, out, err) = tiltsim(&[
        "linearize",
        ev,
        "--states",
        "u,w,q,theta",
        "--outputs",
        "airspeed,pitch",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("A = ∂ẋ/∂x") && out.contains("D = ∂y/∂u") && out.contains("ω_n"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["a"].as_array().unwrap().len(), 4);
    assert_eq!(v["states"][3]["name"], "theta");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn grid_results_do_not_depend_on_the_thread_count() {
    let a = load("evtol_8prop.toml");
    let speeds: Vec<f64> = (0..8).map(|k| 4.0 * f64::from(k)).collect();
    let tilts: Vec<f64> = [0.0, 30.0, 60.0, 90.0].iter().map(|t| t * DEG).collect();
    let lines = level_lines(&speeds, &tilts, &[0.0, 1000.0], 15.0 * DEG);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| trim_grid(&a, &lines, true).unwrap())
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.len(), 8);
    for (l1, l2) in one.iter().zip(&two) {
        for (o1, o2) in l1.iter().zip(l2) {
            assert_eq!(o1.result, o2.result);
        }
    }
    // Grid order: altitude, tilt, speed.
    assert_eq!(one[5][3].request.altitude_m, 1000.0);
    assert_eq!(one[5][3].request.tilt, TiltSetting::Given(30.0 * DEG));
    assert_eq!(one[5][3].request.speed_mps, 12.0);
}

#[test]
fn preset_groups_follow_the_vehicle_layout() {
    use sim_cli::trim_presets::{mirror_groups, pitch_surface_mask, tilting_mask};
    let uam = load("uam_6rotor.toml");
    let ev = load("evtol_8prop.toml");
    assert_eq!(mirror_groups(&uam, &[]), vec![0b11, 0b1100, 0b11_0000]);
    assert_eq!(mirror_groups(&uam, &[0]), vec![0b10, 0b1100, 0b11_0000]);
    assert_eq!(tilting_mask(&uam), 0b1100);
    assert_eq!(tilting_mask(&ev), 0xff);
    // Both ruddervators pitch the UAM; the eVTOL's elevator alone (not its ailerons).
    assert_eq!(pitch_surface_mask(&uam), 0b1100);
    assert_eq!(pitch_surface_mask(&ev), 0b100);
    // The level preset of the eVTOL: pitch, elevator, four mirror-pair speeds.
    let p = build(&ev, &TrimRequest::level(20.0, TiltSetting::Given(0.0), 0.0)).unwrap();
    assert_eq!(
        p.labels,
        vec![
            "pitch",
            "elevator",
            "speed front_inner_left+front_inner_right",
            "speed front_outer_left+front_outer_right",
            "speed rear_inner_left+rear_inner_right",
            "speed rear_outer_left+rear_outer_right"
        ]
    );
}
