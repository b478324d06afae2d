//! Real-time factor of the SIL runner on the 120 s benchmark scenario
//! (`assets/scenarios/evtol_cruise_turbulence.toml`: the 8-rotor eVTOL, RK4 at 1 kHz, the
//! open-loop controller at 100 Hz, every sensor, Dryden turbulence) — with the MCAP log at
//! 100 Hz (the figure), without the log, and the bare plant (RK4 of the model
//! alone, the same steps) — medians of five runs each, measured in the same process.
//!
//! `cargo bench -p sim-cli --bench sil_run`
use fdm_core::evaluator::Evaluator;
use fdm_core::integrator::rk4_step;
use fdm_core::tiltrotor::{Faults, StateVector};
use fdm_core::Vector3;
use sim_cli::controller::OpenLoop;
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::{initial_point, run, RunOptions};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    // `cargo test --benches` runs bench binaries with `--bench` absent: stay quick there.
    let runs = if std::env::args().any(|a| a == "--bench") {
        5
    } else {
        1
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let s = Scenario::load(&root.join("assets/scenarios/evtol_cruise_turbulence.toml"))
        .expect("the benchmark scenario loads");
    let dir = std::env::temp_dir().join(format!("tiltsim-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let log = dir.join("bench.mcap");

    let mut logged = Vec::new();
    let mut unlogged = Vec::new();
    let mut bare = Vec::new();
    for _ in 0..runs {
        let opts = RunOptions {
            log_path: Some(log.clone()),
            ..RunOptions::default()
        };
        let o = run(&s, &mut OpenLoop, &opts).expect("the run completes");
        assert!(o.divergence.is_none());
        logged.push(o.wall_s);
        let o = run(&s, &mut OpenLoop, &RunOptions::default()).expect("the run completes");
        unlogged.push(o.wall_s);

        let (st, cmd) = initial_point(&s).expect("trim");
        let m = &s.aircraft.model;
        let faults = Faults::default();
        let mut ev = Evaluator::new(m);
        let mut f = |_t: f64, x: &StateVector| ev.rate(&s.env, x, &cmd, &faults, &Vector3::zeros());
        let h = s.plant_step_s;
        let t0 = Instant::now();
        let mut x = st.to_vector();
        for k in 0..s.steps() {
            x = rk4_step(&mut f, k as f64 * h, &x, h);
        }
        black_box(x);
        bare.push(t0.elapsed().as_secs_f64());
    }
    let _ = std::fs::remove_dir_all(&dir);
    let d = s.duration_s;
    let (a, b, c) = (median(logged), median(unlogged), median(bare));
    println!(
        "SIL runner, {} ({d} s simulated), median of {runs}:",
        s.file.name
    );
    println!(
        "  with MCAP log at 100 Hz : {a:.3} s wall, real-time factor {:.0}",
        d / a
    );
    println!(
        "  without log             : {b:.3} s wall, real-time factor {:.0}",
        d / b
    );
    println!(
        "  bare plant (RK4 only)   : {c:.3} s wall, real-time factor {:.0}",
        d / c
    );
    println!(
        "  runner overhead over the bare plant: sensors+wind+controller {:.0} %, logging {:.0} %",
        100.0 * (b - c) / c,
        100.0 * (a - b) / c
    );
}
