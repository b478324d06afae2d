//! Aircraft-model figures: the cost of one derivative evaluation of each shipped vehicle
//! (ns), and the real-time factor of a 60 s open-loop hover with RK4 at 1 kHz.
//!
//! `cargo bench -p sim-cli --bench aircraft`
#![allow(missing_docs)] // criterion_group! generates undocumented items
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use fdm_core::atmosphere::Us1976;
use fdm_core::earth::{EarthModel, FlatEarth};
use fdm_core::flight_condition::Environment;
use fdm_core::integrator::rk4_step;
use fdm_core::tiltrotor::{Faults, StateVector};
use fdm_core::Vector3;
use sim_cli::aircraft_file::Aircraft;
use std::path::Path;
use std::time::{Duration, Instant};

const VEHICLES: [&str; 2] = ["evtol_8prop.toml", "uam_6rotor.toml"];

fn env() -> Environment {
    Environment {
        earth: EarthModel::Flat(FlatEarth::default()),
        atmosphere: Us1976::default(),
        ground_altitude_m: -1000.0,
    }
}

fn load(name: &str) -> Aircraft {
    Aircraft::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/aircraft")
            .join(name),
    )
    .expect("aircraft loads")
}

fn hover_run(a: &Aircraft, seconds: f64) -> StateVector {
    let (s, c) = a.benchmark_point();
    let env = env();
    let faults = Faults::default();
    let mut f = |_t: f64, x: &StateVector| a.model.rate(&env, x, &c, &faults, &Vector3::zeros());
    let h = 1e-3;
    let mut x = s.to_vector();
    for k in 0..(seconds / h).round() as usize {
        x = rk4_step(&mut f, k as f64 * h, &x, h);
    }
    x
}

fn derivative(c: &mut Criterion) {
    for name in VEHICLES {
        let a = load(name);
        let (s, cmd) = a.benchmark_point();
        let x = s.to_vector();
        let env = env();
        let faults = Faults::default();
        let wind = Vector3::new(2.0, -1.0, 0.3);
        c.bench_function(&format!("derivative: {name}"), |b| {
            b.iter(|| black_box(a.model.rate(&env, black_box(&x), &cmd, &faults, &wind)))
        });
    }
}

fn hover_real_time_factor(c: &mut Criterion) {
    let mut g = c.benchmark_group("60 s hover, RK4 1 kHz");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    for name in VEHICLES {
        let a = load(name);
        // The real-time factor from the median of five timed runs, printed for the README.
        let mut times: Vec<f64> = (0..5)
            .map(|_| {
                let t0 = Instant::now();
                black_box(hover_run(&a, 60.0));
                t0.elapsed().as_secs_f64()
            })
            .collect();
        times.sort_by(f64::total_cmp);
        println!(
            "{name}: 60 s hover in {:.3} s (median of 5): real-time factor {:.0}",
            times[2],
            60.0 / times[2]
        );
        g.bench_function(name, |b| b.iter(|| black_box(hover_run(&a, 60.0))));
    }
    g.finish();
}

criterion_group!(benches, derivative, hover_real_time_factor);
criterion_main!(benches);
