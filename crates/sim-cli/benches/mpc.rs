//! QP solve time of the LPV MPC per control step over the whole transition
//! (`cargo bench -p sim-cli --bench mpc`).
//!
//! Flies `assets/scenarios/uam_mpc_transition_4models.toml` and `_10models.toml` (or the
//! scenario files given as arguments) closed loop on the nonlinear plant, without a log,
//! and prints per step: the median, 99th percentile and maximum of the wall time of
//! condensing plus solving, and of the QP solve alone (clarabel's own `solve_time`
//! is not used: it accumulates over the solves of a reused solver). Targets: p99 below
//! the 1 ms control step, median below 0.2 ms on one core. The machine is shared:
//! quote medians, and expect the tail to carry the other jobs' noise.
use sim_cli::mpc_controller::MpcController;
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::{run, RunOptions};
use std::path::PathBuf;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i]
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files: Vec<PathBuf> = std::env::args()
        .skip(1)
        .filter(|a| a.ends_with(".toml"))
        .map(PathBuf::from)
        .collect();
    if files.is_empty() {
        files = [
            "uam_mpc_transition_4models.toml",
            "uam_mpc_transition_10models.toml",
        ]
        .iter()
        .map(|f| root.join("assets/scenarios").join(f))
        .collect();
    }
    for f in files {
        let s = match Scenario::load(&f) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        };
        let mut c = match MpcController::new(
            &s.aircraft,
            s.mpc.clone(),
            s.plant_step_s * s.controller_steps as f64,
        ) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        };
        let out = match run(&s, &mut c, &RunOptions::default()) {
            Ok(o) => o,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        };
        let st = c.stats();
        let mut step: Vec<f64> = st.step_times_s.clone();
        let mut solve: Vec<f64> = st.solve_times_s.clone();
        step.sort_by(f64::total_cmp);
        solve.sort_by(f64::total_cmp);
        let us = 1e6;
        println!(
            "{}: {} steps over {:.1} s ({} models, horizon {}), {} QP failures{}",
            f.file_name().and_then(|n| n.to_str()).unwrap_or("?"),
            step.len(),
            out.simulated_s,
            s.mpc.models,
            s.mpc.horizon,
            st.failures,
            if out.divergence.is_some() {
                " (diverged)"
            } else {
                ""
            }
        );
        println!(
            "  condense + solve per step: median {:.1} µs, p99 {:.1} µs, max {:.1} µs",
            percentile(&step, 0.5) * us,
            percentile(&step, 0.99) * us,
            step.last().copied().unwrap_or(f64::NAN) * us
        );
        println!(
            "  QP solve alone per step:   median {:.1} µs, p99 {:.1} µs, max {:.1} µs",
            percentile(&solve, 0.5) * us,
            percentile(&solve, 0.99) * us,
            solve.last().copied().unwrap_or(f64::NAN) * us
        );
        let mut it: Vec<u32> = st.iterations.clone();
        it.sort_unstable();
        println!(
            "  interior-point iterations: median {}, max {}",
            it.get(it.len() / 2).copied().unwrap_or(0),
            it.last().copied().unwrap_or(0)
        );
    }
}
