//! Stability margins of the FBW inner loops on the nonlinear 8-rotor eVTOL in hover, at
//! the 45° conversion point and in cruise, by frequency sweep of the loop broken at the
//! moment request of each axis and at a rotor-speed command (sim_cli::loop_margins;
//! sensors with their rates, delays and quantization, without noise): at least the
//! 30° / 6 dB minimum of METHODS §3.3 everywhere; and the 6-rotor UAM vehicle's loops in
//! hover with its own FBW data.
use sim_cli::loop_margins::{sweep, BreakPoint, SweepOptions};
use sim_cli::scenario_file::Scenario;
use std::path::Path;

const HOVER: &str = "preset = \"hover\"\naltitude_m = 50.0";
const CONVERSION: &str =
    "preset = \"level\"\naltitude_m = 100.0\nspeed_mps = 20.0\ntilt_deg = 45.0";
const CRUISE: &str = "preset = \"level\"\naltitude_m = 100.0\nspeed_mps = 25.0\ntilt_deg = 0.0";

fn scenario(initial: &str, mode: &str) -> Scenario {
    let text = format!(
        "name = \"margins\"\naircraft = \"../aircraft/evtol_8prop.toml\"\nduration_s = 1.0\nseed = 5\n\
         [initial]\ncondition = \"trim\"\n{initial}\n\
         [controller]\nkind = \"fbw\"\nmode = \"{mode}\"\n"
    );
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenarios");
    Scenario::parse(&dir.join("margins.toml"), &text).unwrap()
}

fn check(condition: &str, initial: &str, mode: &str, points: &[&str]) {
    check_scenario(condition, &scenario(initial, mode), mode, points);
}

fn check_scenario(condition: &str, s: &Scenario, mode: &str, points: &[&str]) {
    for name in points {
        let point = BreakPoint::parse(name).unwrap();
        let r = sweep(s, point, &SweepOptions::default()).unwrap();
        let m = r.margins();
        eprintln!(
            "{condition:>10} {mode:>8} {name:>6}: phase margin {:.1}° at {:.2} rad/s, gain margin {:.1} dB at {:.1} rad/s, lower {:.1} dB",
            m.phase_margin_deg, m.gain_crossover_radps, m.gain_margin_db, m.phase_crossover_radps, m.lower_gain_margin_db
        );
        assert!(
            m.gain_crossover_radps.is_finite(),
            "{condition} {mode} {name}: no crossover in the band"
        );
        assert!(
            m.phase_margin_deg >= 30.0,
            "{condition} {mode} {name}: {m:?}"
        );
        assert!(m.gain_margin_db >= 6.0, "{condition} {mode} {name}: {m:?}");
        assert!(
            m.lower_gain_margin_db >= 6.0,
            "{condition} {mode} {name}: {m:?}"
        );
    }
}

#[test]
fn hover_loops_have_the_required_margins_at_each_break_point() {
    for mode in ["attitude", "rate"] {
        check("hover", HOVER, mode, &["roll", "pitch", "yaw", "rotor1"]);
    }
}

#[test]
fn conversion_and_cruise_loops_have_the_required_margins() {
    check(
        "conversion",
        CONVERSION,
        "attitude",
        &["roll", "pitch", "yaw"],
    );
    check("cruise", CRUISE, "attitude", &["roll", "pitch", "yaw"]);
}

#[test]
fn the_uam_vehicle_hover_loops_have_the_required_margins() {
    // The UAM vehicle's own [fbw] data (assets/aircraft/uam_6rotor.toml).
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenarios");
    let s = Scenario::load(&dir.join("uam_fbw_hover_margins.toml")).unwrap();
    check_scenario("UAM hover", &s, "attitude", &["roll", "pitch", "yaw"]);
}

#[test]
fn a_sweep_of_an_open_loop_scenario_or_a_missing_rotor_is_refused() {
    let mut s = scenario(HOVER, "attitude");
    let e = sweep(&s, BreakPoint::RotorSpeed(8), &SweepOptions::default()).unwrap_err();
    assert!(e.to_string().contains("rotor9 does not exist"), "{e}");
    s.controller_kind = "open_loop".into();
    let e = sweep(&s, BreakPoint::Moment(0), &SweepOptions::default()).unwrap_err();
    assert!(e.to_string().contains("FBW controller"), "{e}");
}
