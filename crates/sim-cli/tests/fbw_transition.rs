//! The FBW velocity mode (METHODS §3.5) flying the nonlinear 8-rotor eVTOL from hover to
//! cruise at 25 m/s and back to hover with the thesis sensor noise on: level
//! (`assets/scenarios/evtol_transition.toml`) over several noise seeds, and the
//! transition scenario files (turns, climbs, a back-transition while climbing, a rotor
//! failure, headwind with turbulence) with their own criteria, and the 6-rotor UAM
//! vehicle from hover to its 68 m/s cruise at 304.8 m (`uam_transition.toml`: altitude
//! within 1 m).
//!
//! What is checked, against the requirements and the published design's results
//! (METHODS §3.7: about 1 m lost going forward, about 5 m coming back, with overshoot and
//! oscillation): both conversions complete (cruise reached at tilt 0, hover reached at the
//! hover tilt), the airspeed overshoot stays within 0.5 m/s of the command, the altitude
//! within 0.5 m of the start both ways, and no sustained oscillation: the airspeed
//! settles in cruise and the climb rate settles in the final hover.
use sim_cli::run_cli::controller_for;
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::{run, RunOptions, RunOutcome};
use std::path::{Path, PathBuf};

fn scenario_file(name: &str) -> Scenario {
    let path: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scenarios")
        .join(name);
    Scenario::load(&path).unwrap()
}

fn scenario(seed: u64) -> Scenario {
    scenario_file("evtol_transition.toml").with_seeds(seed, seed)
}

fn fly(s: &Scenario) -> RunOutcome {
    let mut c = controller_for(s).unwrap();
    run(s, c.as_mut(), &RunOptions::default()).unwrap()
}

fn window(o: &RunOutcome, name: &str, t0: f64, t1: f64) -> Vec<f64> {
    let t = o.trajectory.column("time").unwrap();
    let x = o.trajectory.column(name).unwrap();
    t.iter()
        .zip(x)
        .filter(|(t, _)| **t >= t0 && **t <= t1)
        .map(|(_, x)| *x)
        .collect()
}

fn max_abs_dev(x: &[f64], x0: f64) -> f64 {
    x.iter().map(|v| (v - x0).abs()).fold(0.0, f64::max)
}

#[test]
fn hover_to_cruise_to_hover_holds_altitude_without_airspeed_overshoot() {
    for seed in [1, 2, 3] {
        let o = fly(&scenario(seed));
        assert!(o.divergence.is_none(), "seed {seed}: {:?}", o.divergence);
        let h0 = window(&o, "altitude_m", 0.0, 0.0)[0];
        let forward = max_abs_dev(&window(&o, "altitude_m", 0.0, 40.0), h0);
        let back = max_abs_dev(&window(&o, "altitude_m", 40.0, 100.0), h0);
        let v = window(&o, "airspeed_mps", 0.0, 100.0);
        let v_max = v.iter().cloned().fold(f64::MIN, f64::max);
        let cruise_tilt = window(&o, "tilt_deg_1", 30.0, 40.0);
        let hover_tilt = window(&o, "tilt_deg_1", 95.0, 100.0);
        let v_end = window(&o, "airspeed_mps", 95.0, 100.0);
        eprintln!(
            "seed {seed}: altitude deviation forward {forward:.3} m, back {back:.3} m; \
             peak airspeed {v_max:.2} m/s; final airspeed {:.2} m/s",
            v_end.last().unwrap()
        );
        // Converted: tilt 0 in cruise, the hover tilt at the end.
        assert!(cruise_tilt.iter().all(|d| d.abs() < 3.0), "seed {seed}");
        assert!(
            hover_tilt.iter().all(|d| (d - 90.0).abs() < 6.0),
            "seed {seed}"
        );
        assert!(v_end.iter().all(|v| *v < 1.0), "seed {seed}: still moving");
        // Airspeed overshoot over the 25 m/s command.
        assert!(v_max < 25.5, "seed {seed}: peak airspeed {v_max}");
        // Cruise airspeed settled (no sustained oscillation): 25 ± 0.75 m/s over 30–40 s
        // (the pitot noise, σ = 5.8 m/s, leaves the estimate a few tenths off).
        let cruise = window(&o, "airspeed_mps", 30.0, 40.0);
        let (lo, hi) = cruise
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
        eprintln!("seed {seed}: cruise airspeed {lo:.2} … {hi:.2} m/s");
        assert!(
            cruise.iter().all(|v| (v - 25.0).abs() < 0.75),
            "seed {seed}: cruise airspeed not settled"
        );
        // Altitude both ways.
        assert!(forward < 0.5, "seed {seed}: forward {forward}");
        assert!(back < 0.5, "seed {seed}: back {back}");
        // Final hover: the climb rate settles.
        let climb = window(&o, "climb_rate_mps", 95.0, 100.0);
        assert!(climb.iter().all(|c| c.abs() < 0.5), "seed {seed}");
    }
}

fn report(o: &RunOutcome) {
    for c in &o.criteria {
        eprintln!(
            "  {:<32} {:<24} worst {:>9.3} at {:>6.2} s  {}",
            c.signal,
            c.bounds,
            c.worst_value,
            c.worst_time_s,
            if c.passed { "PASS" } else { "FAIL" }
        );
    }
}

/// Flies a scenario file as `tiltsim run` does, writing its figure (PNG, SVG), summary
/// (JSON) and time histories (CSV) into the test's scratch directory, and checks that they
/// are there and that the summary's verdict is the run's.
fn fly_with_outputs(name: &str) -> RunOutcome {
    let s = scenario_file(name);
    let stem = s.stem();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("transition_scenarios")
        .join(&stem);
    let o = sim_cli::run_cli::fly(&s, Some(&dir), false, true, None).unwrap();
    for ext in ["png", "svg", "json", "csv"] {
        let f = dir.join(format!("{stem}.{ext}"));
        let bytes = f.metadata().map(|m| m.len()).unwrap_or(0);
        assert!(bytes > 100, "{name}: {} missing or empty", f.display());
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{stem}.json"))).unwrap())
            .unwrap();
    assert_eq!(summary["passed"], o.passed(), "{name}: summary verdict");
    assert_eq!(
        summary["criteria"].as_array().map(Vec::len),
        Some(o.criteria.len()),
        "{name}: summary criteria"
    );
    eprintln!("{name}: figure and summary in {}", dir.display());
    o
}

#[test]
fn the_transition_scenarios_meet_their_criteria() {
    // Each file flown with its own seed as `tiltsim run` flies it (figure and summary
    // written); all of its criteria must pass.
    for name in [
        "evtol_transition.toml",
        "evtol_transition_turn15.toml",
        "evtol_transition_turn30.toml",
        "evtol_transition_climb2.toml",
        "evtol_transition_climb4.toml",
        "evtol_transition_climb6.toml",
        "evtol_back_transition_climb4.toml",
        "evtol_transition_rotor_failure.toml",
        "evtol_transition_headwind_turbulence.toml",
        "uam_transition.toml",
    ] {
        let o = fly_with_outputs(name);
        eprintln!("{name}: {}", if o.passed() { "PASS" } else { "FAIL" });
        report(&o);
        assert!(o.divergence.is_none(), "{name}: {:?}", o.divergence);
        assert!(o.passed(), "{name} failed its criteria");
    }
}

#[test]
fn a_velocity_section_that_does_not_trim_or_is_missing_is_refused_naming_the_key() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenarios");
    let scenario = std::fs::read_to_string(dir.join("evtol_transition.toml")).unwrap();
    let aircraft = std::fs::read_to_string(dir.join("../aircraft/evtol_8prop.toml")).unwrap();
    // No [fbw.velocity]: the scenario does not load.
    let start = aircraft.find("[fbw.velocity]").unwrap();
    let without = &aircraft[..start];
    let e = Scenario::parse_texts(&dir.join("evtol_transition.toml"), &scenario, without)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("fbw.velocity") && e.contains("evtol_8prop.toml"),
        "{e}"
    );
    // A point the trim does not reach from its cold start (hover tilt at 26 m/s): the
    // controller is refused, naming the point.
    let bad = aircraft.replace(
        "schedule_tilt_deg     = [90.0, 90.0, 90.0, 85.0, 75.0, 70.0, 65.0, 55.0, 40.0, 25.0, 10.0, 0.0, 0.0, 0.0]",
        "schedule_tilt_deg     = [90.0, 90.0, 90.0, 85.0, 75.0, 70.0, 65.0, 55.0, 40.0, 25.0, 10.0, 0.0, 0.0, 90.0]",
    );
    assert_ne!(bad, aircraft);
    let s = Scenario::parse_texts(&dir.join("evtol_transition.toml"), &scenario, &bad).unwrap();
    let e = controller_for(&s).err().unwrap().to_string();
    assert!(e.contains("fbw.velocity.schedule_tilt_deg[13]"), "{e}");
}
