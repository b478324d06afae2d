//! Cost of one full FBW inner-loop step on the 8-rotor eVTOL in hover (attitude level,
//! rate level, effectiveness model and the WLS allocation over 8 speeds, 8 tilts and 4
//! surfaces), with small varying sensor inputs so the allocator works every step: the
//! median over 7 batches of 20 000 steps, in ns per step.
//!
//! `cargo bench -p sim-cli --bench fbw_step`
use fbw::effectiveness::{ActuatorVector, ACTUATORS, MAX_ENGINES, SURFACE_OFFSET, TILT_OFFSET};
use fbw::inner_loop::{InnerLoop, InnerLoopInput, InnerMode};
use fdm_core::Vector3;
use sim_cli::fbw_config::fbw_data;
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::initial_point;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench");
    let (batches, steps) = if quick { (1, 200) } else { (7, 20_000) };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let s = Scenario::load(&root.join("assets/scenarios/evtol_fbw_hover_attitude.toml"))
        .expect("the hover scenario loads");
    let (_, commands) = initial_point(&s).expect("hover trims");
    let data = fbw_data(&s.aircraft).expect("FBW data");
    let mut inner = InnerLoop::new(data.inner, 0.01).expect("FBW parameters");
    let mut u = ActuatorVector::zeros();
    for i in 0..MAX_ENGINES {
        u[i] = commands.rotor_speed_revps[i];
        u[TILT_OFFSET + i] = commands.tilt_rad[i];
    }
    for j in 0..ACTUATORS - SURFACE_OFFSET {
        u[SURFACE_OFFSET + j] = commands.surface_rad[j];
    }
    inner.reset(&u, &Vector3::zeros(), [0.0; 2], 0.0, 0.0);
    let force = inner.virtual_controls(&u);
    let mut per_step_ns = Vec::new();
    let mut k = 0u64;
    for _ in 0..batches {
        let start = Instant::now();
        for _ in 0..steps {
            k += 1;
            let phase = k as f64 * 0.01;
            let input = InnerLoopInput {
                mode: InnerMode::Attitude,
                command: Vector3::new(0.1 * (0.7 * phase).sin(), 0.05 * (0.3 * phase).cos(), 0.0),
                omega_b_radps: Vector3::new(0.02 * phase.sin(), 0.01 * phase.cos(), 0.005),
                attitude_rad: [0.05 * (0.7 * phase).sin(), 0.02],
                airspeed_mps: 1.0,
                alpha_rad: f64::NAN,
                force_request_n: [force[3], force[4]],
                preferred_tilt_rad: [f64::NAN; MAX_ENGINES],
                preferred_speed_revps: [f64::NAN; MAX_ENGINES],
                failed: [false; ACTUATORS],
                excitation_nm: [0.0; 3],
                lateral_specific_force_mps2: 0.0,
            };
            black_box(inner.step(black_box(&input)));
        }
        per_step_ns.push(start.elapsed().as_secs_f64() * 1e9 / steps as f64);
    }
    per_step_ns.sort_by(f64::total_cmp);
    println!(
        "fbw inner-loop step, 8-rotor eVTOL in hover (8 speeds + 8 tilts + 4 surfaces): median {:.0} ns ({batches} batches of {steps} steps)",
        per_step_ns[per_step_ns.len() / 2]
    );
}
