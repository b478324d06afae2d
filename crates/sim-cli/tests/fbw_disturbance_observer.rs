//! The rate level's disturbance observer on the nonlinear 8-rotor eVTOL in hover (thesis
//! sensor noise on): with `rate_disturbance_bandwidth_radps = [3, 3, 3]` and the rate
//! integrators lowered to `[20, 20, 8]` (the observer takes over part of their work), the
//! roll rate no longer sags out of the 5 % band as the bank builds side-slip, so all three
//! rate steps meet METHODS §3.3 (rise < 0.25 s, overshoot < 5 %, settling ≤ 1 s), and the
//! loops broken at each moment axis keep the 30° / 6 dB minimum.
use sim_cli::fbw_robustness::step_metrics;
use sim_cli::loop_margins::{sweep, BreakPoint, SweepOptions};
use sim_cli::run_cli::controller_for;
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::{run, RunOptions};
use std::path::{Path, PathBuf};

const OBSERVER: &str = "\n[fbw]\nrate_disturbance_bandwidth_radps = [3.0, 3.0, 3.0]\n\
                        rate_ki_per_s2 = [20.0, 20.0, 8.0]\n";

/// The eVTOL file with the observer's `[fbw]` keys, in a directory of its own.
fn aircraft(tag: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("assets/aircraft/evtol_8prop.toml")).unwrap();
    let dir = std::env::temp_dir().join(format!("tiltsim-dob-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("evtol_8prop_observer.toml");
    std::fs::write(&path, text + OBSERVER).unwrap();
    path
}

fn scenario(aircraft: &Path, mode: &str, command: &str, duration_s: f64) -> Scenario {
    let text = format!(
        "name = \"observer\"\naircraft = \"{}\"\nduration_s = {duration_s}\nseed = 3\n\
         [initial]\ncondition = \"trim\"\npreset = \"hover\"\naltitude_m = 50.0\n\
         [controller]\nkind = \"fbw\"\nmode = \"{mode}\"\n{command}",
        aircraft.display()
    );
    Scenario::parse(&aircraft.with_file_name("observer.toml"), &text).unwrap()
}

#[test]
fn with_the_observer_hover_rate_steps_meet_the_requirements_on_all_three_axes() {
    let a = aircraft("steps");
    for (channel, signal, stick, amplitude) in [
        ("roll", "p_degps", 1.0 / 9.0, 10.0),
        ("pitch", "q_degps", 1.0 / 9.0, 10.0),
        ("yaw", "r_degps", 0.2, 12.0),
    ] {
        let step = format!(
            "[[command]]\nchannel = \"pilot.{channel}\"\ninterpolation = \"step\"\n\
             points = [[0.0, 0.0], [1.0, {stick}]]\n"
        );
        let s = scenario(&a, "rate", &step, 2.5);
        let mut c = controller_for(&s).unwrap();
        let o = run(&s, c.as_mut(), &RunOptions::default()).unwrap();
        let t = o.trajectory.column("time").unwrap();
        let y = o.trajectory.column(signal).unwrap();
        let m = step_metrics(t, y, 1.0, amplitude, 1.5);
        eprintln!(
            "{signal}: rise {:.3} s, overshoot {:.1} %, settling (5 %) {:.2} s",
            m.rise_s,
            100.0 * m.overshoot,
            m.settling_s
        );
        assert!(m.rise_s < 0.25, "{signal} rise {}", m.rise_s);
        assert!(m.overshoot < 0.05, "{signal} overshoot {}", m.overshoot);
        assert!(m.settling_s <= 1.0, "{signal} settling {}", m.settling_s);
    }
}

#[test]
fn with_the_observer_the_hover_loops_keep_the_required_margins() {
    let a = aircraft("margins");
    let s = scenario(&a, "attitude", "", 1.0);
    for name in ["roll", "pitch", "yaw"] {
        let r = sweep(
            &s,
            BreakPoint::parse(name).unwrap(),
            &SweepOptions::default(),
        )
        .unwrap();
        let m = r.margins();
        eprintln!(
            "hover attitude {name}: phase margin {:.1}° at {:.2} rad/s, gain margin {:.1} dB, lower {:.1} dB",
            m.phase_margin_deg, m.gain_crossover_radps, m.gain_margin_db, m.lower_gain_margin_db
        );
        assert!(m.gain_crossover_radps.is_finite(), "{name}: no crossover");
        assert!(m.phase_margin_deg >= 30.0, "{name}: {m:?}");
        assert!(m.gain_margin_db >= 6.0, "{name}: {m:?}");
        assert!(m.lower_gain_margin_db >= 6.0, "{name}: {m:?}");
    }
}
