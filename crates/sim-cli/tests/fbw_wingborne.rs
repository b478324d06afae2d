//! The FBW inner loops flying the nonlinear 8-rotor eVTOL in SIL away from hover (thesis
//! sensor noise on, seed 3): at the conversion point (tilt held at 45°, trimmed at
//! 20 m/s) and in cruise (tilt 0°, 25 m/s), rate steps of 10, 10 and 12 °/s against
//! METHODS §3.3 (rise < 0.25 s, overshoot < 5 %, settling ≤ 1 s) and attitude steps of
//! 10° roll and 5° pitch against §3.4 (rise about 0.4 s, no overshoot beyond the
//! noise's 2 %). The same flights as `cargo run --release -p sim-cli --example fbw_steps
//! -- level 20 45` and `-- level 25 0`, which print them.
use sim_cli::fbw_robustness::step_metrics;
use sim_cli::run_cli::controller_for;
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::{run, RunOptions};
use std::path::Path;

const CONVERSION: &str = "speed_mps = 20.0\ntilt_deg = 45.0";
const CRUISE: &str = "speed_mps = 25.0\ntilt_deg = 0.0";

/// Rise, overshoot and settling of one step at 1 s from the level trim at `initial`.
fn step(
    initial: &str,
    mode: &str,
    channel: &str,
    signal: &str,
    stick: f64,
    amplitude: f64,
) -> (f64, f64, f64) {
    let text = format!(
        "name = \"steps\"\naircraft = \"../aircraft/evtol_8prop.toml\"\nduration_s = 3.0\nseed = 3\n\
         [initial]\ncondition = \"trim\"\npreset = \"level\"\naltitude_m = 50.0\n{initial}\n\
         [controller]\nkind = \"fbw\"\nmode = \"{mode}\"\n\
         [[command]]\nchannel = \"pilot.{channel}\"\ninterpolation = \"step\"\npoints = [[0.0, 0.0], [1.0, {stick}]]\n"
    );
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenarios");
    let s = Scenario::parse(&dir.join("fbw_steps.toml"), &text).unwrap();
    let mut c = controller_for(&s).unwrap();
    let o = run(&s, c.as_mut(), &RunOptions::default()).unwrap();
    let col = |name: &str| o.trajectory.column(name).unwrap();
    let m = step_metrics(col("time"), col(signal), 1.0, amplitude, 1.8);
    eprintln!(
        "{initial:?} {mode} {signal}: rise {:.3} s, overshoot {:.1} %, settling {:.2} s",
        m.rise_s,
        100.0 * m.overshoot,
        m.settling_s
    );
    (m.rise_s, m.overshoot, m.settling_s)
}

fn rate_steps_meet_the_requirements(initial: &str) {
    for (channel, signal, stick, amplitude) in [
        ("roll", "p_degps", 1.0 / 9.0, 10.0),
        ("pitch", "q_degps", 1.0 / 9.0, 10.0),
        ("yaw", "r_degps", 0.2, 12.0),
    ] {
        let (rise, overshoot, settling) = step(initial, "rate", channel, signal, stick, amplitude);
        assert!(rise < 0.25, "{initial:?} {signal} rise {rise}");
        assert!(
            overshoot < 0.05,
            "{initial:?} {signal} overshoot {overshoot}"
        );
        assert!(settling <= 1.0, "{initial:?} {signal} settling {settling}");
    }
}

fn attitude_steps_rise_in_about_0_4_s_without_overshoot(initial: &str) {
    for (channel, signal, stick, amplitude) in [
        ("roll", "roll_deg", 1.0 / 3.0, 10.0),
        ("pitch", "pitch_deg", 0.2, 5.0),
    ] {
        let (rise, overshoot, settling) =
            step(initial, "attitude", channel, signal, stick, amplitude);
        assert!(
            (0.35..=0.45).contains(&rise),
            "{initial:?} {signal} rise {rise}"
        );
        assert!(
            overshoot < 0.02,
            "{initial:?} {signal} overshoot {overshoot}"
        );
        assert!(settling < 1.0, "{initial:?} {signal} settling {settling}");
    }
}

#[test]
fn conversion_rate_steps_meet_the_rate_requirements_on_all_three_axes() {
    rate_steps_meet_the_requirements(CONVERSION);
}

#[test]
fn cruise_rate_steps_meet_the_rate_requirements_on_all_three_axes() {
    rate_steps_meet_the_requirements(CRUISE);
}

#[test]
fn conversion_attitude_steps_rise_in_about_0_4_s_without_overshoot() {
    attitude_steps_rise_in_about_0_4_s_without_overshoot(CONVERSION);
}

#[test]
fn cruise_attitude_steps_rise_in_about_0_4_s_without_overshoot() {
    attitude_steps_rise_in_about_0_4_s_without_overshoot(CRUISE);
}
