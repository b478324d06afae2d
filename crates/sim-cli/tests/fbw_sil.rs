//! The FBW inner loops flying the nonlinear 8-rotor eVTOL in SIL (thesis sensor noise on):
//! rate steps against METHODS §3.3 (rise < 0.25 s, overshoot < 5 %, settling ≤ 1 s),
//! attitude steps (rise ≈ 0.4 s, overshoot under 2 %), a rotor failure in hover with the
//! attitude held, and NaN sensors never producing non-finite or out-of-limit commands.
use sim_cli::fbw_robustness::{step_metrics, StepMetrics};
use sim_cli::run_cli::controller_for;
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::{run, RunOptions, RunOutcome};
use std::path::{Path, PathBuf};

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenarios")
}

const HOVER: &str = "condition = \"trim\"\npreset = \"hover\"\naltitude_m = 50.0";

/// A hover scenario with one stick step at 1 s.
fn step_scenario(mode: &str, channel: &str, stick: f64, duration_s: f64) -> Scenario {
    let text = format!(
        "name = \"step\"\naircraft = \"../aircraft/evtol_8prop.toml\"\nduration_s = {duration_s}\nseed = 3\n\
         [initial]\n{HOVER}\n[controller]\nkind = \"fbw\"\nmode = \"{mode}\"\n\
         [[command]]\nchannel = \"pilot.{channel}\"\ninterpolation = \"step\"\npoints = [[0.0, 0.0], [1.0, {stick}]]\n"
    );
    Scenario::parse(&scenarios_dir().join("fbw_step.toml"), &text).unwrap()
}

fn fly(s: &Scenario) -> RunOutcome {
    let mut c = controller_for(s).unwrap();
    run(s, c.as_mut(), &RunOptions::default()).unwrap()
}

fn col<'a>(o: &'a RunOutcome, name: &str) -> &'a [f64] {
    o.trajectory.column(name).unwrap()
}

fn metrics(o: &RunOutcome, signal: &str, t0: f64, amplitude: f64, window_s: f64) -> StepMetrics {
    step_metrics(col(o, "time"), col(o, signal), t0, amplitude, window_s)
}

#[test]
fn hover_rate_steps_meet_the_rate_requirements_on_all_three_axes() {
    // (pedal/stick channel, signal, stick, amplitude: stick × rate limit 90/90/60 °/s)
    for (channel, signal, stick, amplitude) in [
        ("roll", "p_degps", 1.0 / 9.0, 10.0),
        ("pitch", "q_degps", 1.0 / 9.0, 10.0),
        ("yaw", "r_degps", 0.2, 12.0),
    ] {
        let o = fly(&step_scenario("rate", channel, stick, 2.5));
        let m = metrics(&o, signal, 1.0, amplitude, 1.5);
        eprintln!(
            "{signal}: rise {:.3} s, overshoot {:.1} %, settling (5 %) {:.2} s",
            m.rise_s,
            100.0 * m.overshoot,
            m.settling_s
        );
        assert!(m.rise_s < 0.25, "{signal} rise {}", m.rise_s);
        assert!(m.overshoot < 0.05, "{signal} overshoot {}", m.overshoot);
        // The rate level's disturbance observer holds the roll rate inside the band as
        // the bank builds side-slip (the dihedral-like rotor moment).
        assert!(m.settling_s <= 1.0, "{signal} settling {}", m.settling_s);
    }
}

#[test]
fn hover_attitude_steps_rise_in_about_0_4_s_without_significant_overshoot() {
    for (channel, signal, stick) in [("roll", "roll_deg", 1.0 / 3.0), ("pitch", "pitch_deg", 0.4)] {
        let o = fly(&step_scenario("attitude", channel, stick, 3.0));
        let m = metrics(&o, signal, 1.0, 10.0, 2.0);
        eprintln!(
            "{signal}: rise {:.3} s, overshoot {:.1} %, settling (5 %) {:.2} s",
            m.rise_s,
            100.0 * m.overshoot,
            m.settling_s
        );
        assert!((0.3..0.5).contains(&m.rise_s), "{signal} rise {}", m.rise_s);
        // "Without overshoot" (METHODS §3.4), up to the sensor noise's wander.
        assert!(m.overshoot < 0.02, "{signal} overshoot {}", m.overshoot);
        assert!(m.settling_s < 1.0, "{signal} settling {}", m.settling_s);
    }
}

#[test]
fn a_rotor_failure_in_hover_is_absorbed_and_the_attitude_held() {
    let s = Scenario::load(&scenarios_dir().join("evtol_fbw_rotor_failure.toml")).unwrap();
    let o = fly(&s);
    assert!(o.criteria.iter().all(|c| c.passed), "{:?}", o.criteria);
    let t = col(&o, "time");
    let n1 = col(&o, "rotor_speed_revps_1");
    let last = t.len() - 1;
    assert!(n1[last] < 5.0, "rotor 1 is out: {}", n1[last]);
    for sig in ["roll_deg", "pitch_deg"] {
        let y = col(&o, sig);
        let worst = (0..t.len())
            .filter(|&k| t[k] > 2.0)
            .map(|k| y[k].abs())
            .fold(0.0, f64::max);
        eprintln!("{sig}: worst {worst:.2}° after the failure");
        assert!(worst < 1.0);
    }
}

#[test]
fn the_attitude_step_scenario_file_passes_its_criteria() {
    let s = Scenario::load(&scenarios_dir().join("evtol_fbw_hover_attitude.toml")).unwrap();
    let o = fly(&s);
    assert!(o.criteria.iter().all(|c| c.passed), "{:?}", o.criteria);
}

#[test]
fn an_imu_dropout_is_survived_with_finite_commands_within_limits() {
    let text = format!(
        "name = \"dropout\"\naircraft = \"../aircraft/evtol_8prop.toml\"\nduration_s = 4.0\nseed = 2\n\
         [initial]\n{HOVER}\n[controller]\nkind = \"fbw\"\n\
         [[failure]]\ntime_s = 1.0\nkind = \"sensor_dropout\"\ntarget = \"imu\"\n\
         [[failure]]\ntime_s = 1.5\nkind = \"sensor_restore\"\ntarget = \"imu\"\n"
    );
    let s = Scenario::parse(&scenarios_dir().join("fbw_dropout.toml"), &text).unwrap();
    let o = fly(&s);
    assert!(o.divergence.is_none());
    let a = &s.aircraft.model;
    for i in 0..a.rotor_count {
        let n = col(&o, &format!("rotor_speed_cmd_revps_{}", i + 1));
        let d = col(&o, &format!("tilt_cmd_deg_{}", i + 1));
        let (lo, hi) = (
            a.rotors[i].motor.min_speed_revps,
            a.rotors[i].motor.max_speed_revps,
        );
        assert!(n
            .iter()
            .all(|v| v.is_finite() && *v >= lo - 1e-9 && *v <= hi + 1e-9));
        let (tlo, thi) = (
            a.rotors[i].tilt.min.to_degrees(),
            a.rotors[i].tilt.max.to_degrees(),
        );
        assert!(d
            .iter()
            .all(|v| v.is_finite() && *v >= tlo - 1e-6 && *v <= thi + 1e-6));
    }
    let roll = col(&o, "roll_deg");
    assert!(
        roll.iter().all(|r| r.abs() < 5.0),
        "the attitude stays bounded through the dropout"
    );
}
