//! The LPV MPC closed on the nonlinear plant (METHODS §5).
//!
//! - The transition of the 6-rotor UAM vehicle, hover → 68 m/s at 304.8 m, 2°/s over
//!   45 s, then 25 s of settling, with 4 and with 10 models: speed-tracking RMSE and
//!   pitch RMSE below the published figures of the switched LPV MPC of [S] (3.66 / 7.90
//!   with 4 models, 1.57 / 4.69 with 10), altitude within 1 m of 304.8 m, and no speed
//!   overshoot after the hand-over at 45 s (at most 0.2 m/s, 0.3 % of 68 m/s, above the
//!   cruise speed).
//! - References, computed here and not taken from the controller: the speed schedule of
//!   the scenarios (0 → 68 m/s linearly in 45 s, then 68 m/s), and the pitch of the
//!   level-flight trim on the corridor at the flown tilt, trimmed here at 10° steps
//!   ([`sim_cli::trim_report::trim_from`]) and interpolated linearly. RMSE over the whole
//!   run at the 50 Hz log rate; speed in m/s, pitch in degrees.
//! - The fallback: engaged at a trim outside its surface bound, the QP is infeasible;
//!   the run goes on, the failure is reported with its time and clarabel's status, and so
//!   is the return to solved QPs.
use sim_cli::aircraft_file::Aircraft;
use sim_cli::mpc_controller::MpcController;
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::{run, RunOptions, RunOutcome};
use sim_cli::trim_presets::{TiltSetting, TrimRequest};
use sim_cli::trim_report::trim_from;
use std::path::PathBuf;

fn scenario(name: &str) -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scenarios")
        .join(name);
    Scenario::load(&p).expect("scenario")
}

fn fly(s: &Scenario) -> (RunOutcome, MpcController) {
    let mut c = MpcController::new(
        &s.aircraft,
        s.mpc.clone(),
        s.plant_step_s * s.controller_steps as f64,
    )
    .expect("MPC");
    let out = run(s, &mut c, &RunOptions::default()).expect("run");
    (out, c)
}

/// Trimmed pitch \[deg\] on the corridor V = 68 (90 − δ)/90 at δ = 0, 10, …, 90°.
fn corridor_pitch_deg(a: &Aircraft) -> Vec<(f64, f64)> {
    (0..=9)
        .map(|k| {
            let tilt_deg = 10.0 * k as f64;
            let v = 68.0 * (90.0 - tilt_deg) / 90.0;
            let req = TrimRequest::level(v, TiltSetting::Given(tilt_deg.to_radians()), 304.8);
            let o = trim_from(a, &req, None).expect("trim");
            assert!(
                o.converged(),
                "corridor trim at {tilt_deg}° did not converge"
            );
            (
                tilt_deg,
                o.outputs.flight.q_nb.to_euler().pitch_rad.to_degrees(),
            )
        })
        .collect()
}

fn interpolate(table: &[(f64, f64)], x: f64) -> f64 {
    let x = x.clamp(table[0].0, table[table.len() - 1].0);
    let i = table
        .windows(2)
        .position(|w| x <= w[1].0)
        .unwrap_or(table.len() - 2);
    let (a, b) = (table[i], table[i + 1]);
    a.1 + (x - a.0) / (b.0 - a.0) * (b.1 - a.1)
}

struct Figures {
    speed_rmse_mps: f64,
    pitch_rmse_deg: f64,
    max_altitude_error_m: f64,
    max_speed_after_handover_mps: f64,
}

fn figures(out: &RunOutcome, pitch_table: &[(f64, f64)]) -> Figures {
    let t = &out.trajectory;
    let col = |n: &str| t.column(n).unwrap_or_else(|| panic!("no column {n}"));
    let (time, v, pitch, h, tilt) = (
        col("time"),
        col("airspeed_mps"),
        col("pitch_deg"),
        col("altitude_m"),
        col("tilt_deg_3"),
    );
    let (mut se, mut sp) = (0.0, 0.0);
    let mut f = Figures {
        speed_rmse_mps: 0.0,
        pitch_rmse_deg: 0.0,
        max_altitude_error_m: 0.0,
        max_speed_after_handover_mps: 0.0,
    };
    for i in 0..time.len() {
        let v_ref = (68.0 * time[i] / 45.0).min(68.0);
        se += (v[i] - v_ref).powi(2);
        sp += (pitch[i] - interpolate(pitch_table, tilt[i])).powi(2);
        f.max_altitude_error_m = f.max_altitude_error_m.max((h[i] - 304.8).abs());
        if time[i] >= 45.0 {
            f.max_speed_after_handover_mps = f.max_speed_after_handover_mps.max(v[i]);
        }
    }
    let n = time.len() as f64;
    f.speed_rmse_mps = (se / n).sqrt();
    f.pitch_rmse_deg = (sp / n).sqrt();
    f
}

fn check_transition(file: &str, speed_bound: f64, pitch_bound: f64) {
    let s = scenario(file);
    let pitch_table = corridor_pitch_deg(&s.aircraft);
    let (out, c) = fly(&s);
    assert!(out.divergence.is_none(), "{:?}", out.divergence);
    assert!((out.simulated_s - 70.0).abs() < 1e-6);
    assert_eq!(c.stats().failures, 0, "QP failures: {:?}", out.events);
    let f = figures(&out, &pitch_table);
    println!(
        "{file}: speed RMSE {:.3} m/s, pitch RMSE {:.3}°, max |ΔH| {:.3} m, max speed after 45 s {:.3} m/s",
        f.speed_rmse_mps, f.pitch_rmse_deg, f.max_altitude_error_m, f.max_speed_after_handover_mps
    );
    assert!(
        f.speed_rmse_mps < speed_bound,
        "speed RMSE {}",
        f.speed_rmse_mps
    );
    assert!(
        f.pitch_rmse_deg < pitch_bound,
        "pitch RMSE {}",
        f.pitch_rmse_deg
    );
    assert!(
        f.max_altitude_error_m <= 1.0,
        "altitude error {}",
        f.max_altitude_error_m
    );
    assert!(
        f.max_speed_after_handover_mps <= 68.2,
        "speed overshoot: {} m/s",
        f.max_speed_after_handover_mps
    );
    // The airspeed reaches the cruise speed: the transition ends in cruise.
    let v = out.trajectory.column("airspeed_mps").unwrap();
    assert!(
        (v[v.len() - 1] - 68.0).abs() < 0.2,
        "final speed {}",
        v[v.len() - 1]
    );
    assert!(out.passed(), "scenario criteria: {:?}", out.criteria);
}

#[test]
fn transition_with_4_models_beats_the_published_4_model_figures() {
    check_transition("uam_mpc_transition_4models.toml", 3.66, 7.90);
}

#[test]
fn transition_with_10_models_beats_the_published_10_model_figures() {
    check_transition("uam_mpc_transition_10models.toml", 1.57, 4.69);
}

#[test]
fn infeasible_qp_falls_back_and_is_reported() {
    let s = scenario("uam_mpc_engage_outside_bounds.toml");
    let (out, c) = fly(&s);
    // The run is not stopped and stays near its trim.
    assert!(out.divergence.is_none());
    assert!((out.simulated_s - 1.0).abs() < 1e-9);
    assert!(out.passed(), "{:?}", out.criteria);
    let st = c.stats();
    assert!(st.failures >= 1, "no QP failed");
    assert!(
        st.failures < 50,
        "{} failures: the fallback never recovered",
        st.failures
    );
    let warnings: Vec<_> = out.events.iter().filter(|e| e.kind == "warning").collect();
    let first = warnings
        .iter()
        .find(|e| e.text.contains("QP not solved"))
        .expect("a QP failure event");
    assert_eq!(first.time_s, 0.0);
    assert!(first.text.contains("at t = 0.000 s"), "{}", first.text);
    assert!(first.text.contains("Infeasible"), "{}", first.text);
    let back = warnings
        .iter()
        .find(|e| e.text.contains("solved again"))
        .expect("a recovery event");
    assert!(back.time_s > 0.0 && back.time_s < 0.05, "{}", back.text);
    assert!(
        back.text
            .contains(&format!("after {} fallback steps", st.fallback_steps)),
        "{}",
        back.text
    );
    // While on the fallback the ruddervator command moved toward the bound at the rate
    // bound, and ended within it.
    let d = out.trajectory.column("surface_cmd_deg_3").unwrap();
    assert!(d.iter().skip(5).all(|x| x.abs() <= 5.73), "{:?}", &d[..10]);
}

#[test]
fn bad_mpc_settings_name_the_file_and_key() {
    let dir = std::env::temp_dir().join(format!("tiltsim-mpc-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let aircraft =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/aircraft/uam_6rotor.toml");
    let base = format!(
        "name = \"bad\"\naircraft = {:?}\nduration_s = 1.0\n[initial]\npreset = \"hover\"\naltitude_m = 304.8\n",
        aircraft.display().to_string()
    );
    for (extra, key, reason) in [
        (
            "[controller]\nkind = \"mpc\"\nmodels = 1\n",
            "controller.models",
            "2 to 91",
        ),
        (
            "[controller]\nkind = \"mpc\"\nhorizon = 0\n",
            "controller.horizon",
            "1 to 100",
        ),
        (
            "[controller]\nkind = \"fbw\"\nmodels = 4\n",
            "controller.models",
            "only the mpc",
        ),
        (
            "[controller]\nkind = \"mpc\"\ncruise_speed_mps = -3.0\n",
            "controller.cruise_speed_mps",
            "must be a finite positive number, got -3",
        ),
    ] {
        let p = dir.join("bad.toml");
        std::fs::write(&p, format!("{base}{extra}")).unwrap();
        let e = Scenario::load(&p).unwrap_err().to_string();
        assert!(
            e.contains("bad.toml") && e.contains(key) && e.contains(reason),
            "{extra}: {e}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
