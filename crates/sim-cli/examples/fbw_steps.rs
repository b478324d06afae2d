//! Rate and attitude steps of the eVTOL's FBW inner loops at a trimmed flight condition,
//! flown in SIL on the nonlinear model (thesis sensor noise on), with the step metrics of
//! METHODS §3.3: rise (10–90 %), overshoot, settling (5 %).
//!
//! ```text
//! cargo run --release -p sim-cli --example fbw_steps                      # hover
//! cargo run --release -p sim-cli --example fbw_steps -- level 24          # cruise, 24 m/s
//! cargo run --release -p sim-cli --example fbw_steps -- level 12 45       # tilt fixed at 45°
//! ```
//! Arguments: trim preset (`hover`, `level`, `climb`), airspeed [m/s], tilt [deg]
//! (default: the preset's choice). Each step starts at 1 s from the trim: rate mode
//! 10 °/s in roll and pitch and 12 °/s in yaw, attitude mode 10° of roll and 5° of
//! pitch; the metrics are over the 1.8 s after it. A trim that does not converge is
//! reported as such. The scenario's seed (sensor noise) is 3, or `FBW_STEPS_SEED`:
//! `FBW_STEPS_SEED=4 cargo run --release -p sim-cli --example fbw_steps -- level 25 0`.
use sim_cli::fbw_robustness::step_metrics;
use sim_cli::run_cli::controller_for;
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::{run, RunOptions};
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let preset = args.next().unwrap_or_else(|| "hover".into());
    let speed: f64 = args.next().map_or(Ok(0.0), |s| s.parse())?;
    let tilt = match args.next() {
        Some(t) => format!("tilt_deg = {}\n", t.parse::<f64>()?),
        None => String::new(),
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenarios/fbw_steps.toml");
    println!(
        "eVTOL, {preset} at {speed} m/s{}",
        if tilt.is_empty() { "" } else { ", tilt fixed" }
    );
    let seed: u64 = std::env::var("FBW_STEPS_SEED").map_or(Ok(3), |s| s.parse())?;
    // (mode, stick channel, signal, stick, amplitude of the response)
    for (mode, channel, signal, stick, amplitude) in [
        ("rate", "roll", "p_degps", 1.0 / 9.0, 10.0),
        ("rate", "pitch", "q_degps", 1.0 / 9.0, 10.0),
        ("rate", "yaw", "r_degps", 0.2, 12.0),
        ("attitude", "roll", "roll_deg", 1.0 / 3.0, 10.0),
        ("attitude", "pitch", "pitch_deg", 0.2, 5.0),
    ] {
        let text = format!(
            "name = \"steps\"\naircraft = \"../aircraft/evtol_8prop.toml\"\nduration_s = 3.0\nseed = {seed}\n\
             [initial]\ncondition = \"trim\"\npreset = \"{preset}\"\naltitude_m = 50.0\nspeed_mps = {speed}\n{tilt}\
             [controller]\nkind = \"fbw\"\nmode = \"{mode}\"\n\
             [[command]]\nchannel = \"pilot.{channel}\"\ninterpolation = \"step\"\npoints = [[0.0, 0.0], [1.0, {stick}]]\n"
        );
        let s = Scenario::parse(&path, &text)?;
        let mut controller = controller_for(&s)?;
        let o = match run(&s, controller.as_mut(), &RunOptions::default()) {
            Ok(o) => o,
            Err(e) => {
                println!("  {e}");
                break;
            }
        };
        let col = |name: &str| o.trajectory.column(name).unwrap_or(&[]);
        let m = step_metrics(col("time"), col(signal), 1.0, amplitude, 1.8);
        println!(
            "  {mode:<8} {signal:<9} step {amplitude:>4}: rise {:.3} s, overshoot {:.1} %, settling {:.2} s",
            m.rise_s,
            100.0 * m.overshoot,
            m.settling_s
        );
    }
    Ok(())
}
