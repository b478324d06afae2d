//! The FBW inner loops on the linearized hover model: the eVTOL's stitched plant built
//! from its own hover trims and linearizations (0, 4 and 8 m/s at 90° tilt,
//! sim_cli::stitch_build), flown in SIL like the nonlinear model in fbw_sil.rs, thesis
//! sensor noise on: roll-, pitch- and yaw-rate steps against METHODS §3.3 (rise < 0.25 s,
//! overshoot < 5 %, settling ≤ 1 s), attitude steps rising in about 0.4 s.
//!
//! The yaw step is the one that needs the tilts as states of the table
//! (sim_cli::stitch_states): the allocator yaws the hover mostly by differential tilt,
//! which a table scheduled on the tilt alone did not answer — the rotor speeds then
//! carried the yaw far from their trim and the step overshot by 7.9 %.
use sim_cli::aircraft_file::Aircraft;
use sim_cli::fbw_robustness::step_metrics;
use sim_cli::run_cli::controller_for;
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::{run, RunOptions};
use sim_cli::stitch_build::{build, BuildSpec};
use std::path::{Path, PathBuf};

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets")
}

/// The hover table, written once per test binary into a scratch directory.
fn hover_table() -> PathBuf {
    static TABLE: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    TABLE
        .get_or_init(|| {
            let a = Aircraft::load(&assets().join("aircraft/evtol_8prop.toml")).unwrap();
            let (data, _) = build(
                &a,
                &BuildSpec {
                    speeds_mps: vec![0.0, 4.0, 8.0],
                    tilts_deg: vec![90.0],
                    altitudes_m: vec![0.0],
                },
            )
            .unwrap();
            let dir =
                std::env::temp_dir().join(format!("tiltsim-fbw-linear-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            let path = dir.join("evtol_hover.tss");
            data.write(&path).unwrap();
            path
        })
        .clone()
}

fn fly_step(mode: &str, channel: &str, stick: f64) -> (Vec<f64>, sim_cli::sil_run::RunOutcome) {
    let text = format!(
        "name = \"linear step\"\naircraft = \"../aircraft/evtol_8prop.toml\"\nduration_s = 3.0\nseed = 3\n\
         [initial]\ncondition = \"trim\"\npreset = \"hover\"\naltitude_m = 50.0\n\
         [plant]\nmodel = \"stitched\"\ntable = \"{}\"\n\
         [controller]\nkind = \"fbw\"\nmode = \"{mode}\"\n\
         [[command]]\nchannel = \"pilot.{channel}\"\ninterpolation = \"step\"\npoints = [[0.0, 0.0], [1.0, {stick}]]\n",
        hover_table().display()
    );
    let s = Scenario::parse(&assets().join("scenarios/linear_step.toml"), &text).unwrap();
    let mut c = controller_for(&s).unwrap();
    let o = run(&s, c.as_mut(), &RunOptions::default()).unwrap();
    assert!(o.divergence.is_none(), "{:?}", o.divergence);
    (o.trajectory.column("time").unwrap().to_vec(), o)
}

#[test]
fn rate_steps_on_the_linearized_hover_model_meet_the_rate_requirements() {
    for (channel, signal, stick, amplitude) in [
        ("roll", "p_degps", 1.0 / 9.0, 10.0),
        ("pitch", "q_degps", 1.0 / 9.0, 10.0),
        ("yaw", "r_degps", 0.2, 12.0),
    ] {
        let (t, o) = fly_step("rate", channel, stick);
        let m = step_metrics(
            &t,
            o.trajectory.column(signal).unwrap(),
            1.0,
            amplitude,
            1.5,
        );
        eprintln!(
            "linear hover {signal}: rise {:.3} s, overshoot {:.1} %, settling (5 %) {:.2} s",
            m.rise_s,
            100.0 * m.overshoot,
            m.settling_s
        );
        assert!(m.rise_s < 0.25, "{signal} {m:?}");
        assert!(m.overshoot < 0.05, "{signal} {m:?}");
        assert!(m.settling_s <= 1.0, "{signal} {m:?}");
    }
}

#[test]
fn attitude_steps_on_the_linearized_hover_model_rise_in_about_0_4_s() {
    for (channel, signal, stick) in [("roll", "roll_deg", 1.0 / 3.0), ("pitch", "pitch_deg", 0.4)] {
        let (t, o) = fly_step("attitude", channel, stick);
        let m = step_metrics(&t, o.trajectory.column(signal).unwrap(), 1.0, 10.0, 2.0);
        eprintln!(
            "linear hover {signal}: rise {:.3} s, overshoot {:.1} %, settling (5 %) {:.2} s",
            m.rise_s,
            100.0 * m.overshoot,
            m.settling_s
        );
        assert!((0.3..0.5).contains(&m.rise_s), "{signal} {m:?}");
        assert!(m.overshoot < 0.05, "{signal} {m:?}");
        assert!(m.settling_s < 1.0, "{signal} {m:?}");
    }
}
