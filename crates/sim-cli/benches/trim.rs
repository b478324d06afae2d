//! Trim figures on the eVTOL: one level-flight trim (ms), one full linearization about the
//! hover trim (ms), and a 19 tilts × 60 speeds × 2 altitudes level-flight grid solved in
//! parallel with warm starts along each speed line (s). Each figure is also printed as
//! the median of its own timed repetitions.
//!
//! `cargo bench -p sim-cli --bench trim`
#![allow(missing_docs)] // criterion_group! generates undocumented items
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use sim_cli::aircraft_file::Aircraft;
use sim_cli::trim_grid::{level_lines, trim_grid};
use sim_cli::trim_presets::{TiltSetting, TrimRequest, DEFAULT_MAX_PITCH_RAD};
use sim_cli::trim_report::trim;
use std::path::PathBuf;
use std::time::{Duration, Instant};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn evtol() -> Aircraft {
    let p =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/aircraft/evtol_8prop.toml");
    Aircraft::load(&p).expect("eVTOL loads")
}

fn median_s(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[runs / 2]
}

fn grid_lines() -> Vec<Vec<TrimRequest>> {
    let speeds: Vec<f64> = (0..60).map(|k| 0.5 * f64::from(k)).collect();
    let tilts: Vec<f64> = (0..19).map(|k| 5.0 * f64::from(k) * DEG).collect();
    level_lines(&speeds, &tilts, &[0.0, 1000.0], DEFAULT_MAX_PITCH_RAD)
}

fn one_trim(c: &mut Criterion) {
    let a = evtol();
    let req = TrimRequest::level(24.0, TiltSetting::Given(0.0), 0.0);
    let m = median_s(21, || {
        black_box(trim(&a, &req).unwrap());
    });
    println!(
        "one trim (eVTOL level 24 m/s, tilt 0): median {:.3} ms",
        m * 1e3
    );
    c.bench_function("trim: eVTOL level 24 m/s tilt 0", |b| {
        b.iter(|| black_box(trim(&a, black_box(&req)).unwrap()))
    });
}

fn one_linearization(c: &mut Criterion) {
    let a = evtol();
    let o = trim(&a, &TrimRequest::hover(0.0)).unwrap();
    let op = o.operating_point();
    let env = o.problem.env;
    let m = median_s(21, || {
        black_box(fdm_core::linearize::linearize(&a.model, &env, &op));
    });
    println!(
        "one linearization (eVTOL hover, full model): median {:.3} ms",
        m * 1e3
    );
    c.bench_function("linearize: eVTOL hover, full model", |b| {
        b.iter(|| {
            black_box(fdm_core::linearize::linearize(
                &a.model,
                &env,
                black_box(&op),
            ))
        })
    });
}

fn grid(c: &mut Criterion) {
    let a = evtol();
    let lines = grid_lines();
    let n: usize = lines.iter().map(Vec::len).sum();
    let m = median_s(3, || {
        black_box(trim_grid(&a, &lines, true).unwrap());
    });
    let cold = median_s(3, || {
        black_box(trim_grid(&a, &lines, false).unwrap());
    });
    let ok = trim_grid(&a, &lines, true)
        .unwrap()
        .iter()
        .flatten()
        .filter(|o| o.converged())
        .count();
    println!(
        "grid 19 × 60 × 2 = {n} trims on {} threads: median {m:.2} s warm-started ({cold:.2} s cold, ratio {:.2}); {ok} converged",
        rayon::current_num_threads(),
        cold / m
    );
    let mut g = c.benchmark_group("grid");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("eVTOL level flight 19 × 60 × 2", |b| {
        b.iter(|| black_box(trim_grid(&a, &lines, true).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, one_trim, one_linearization, grid);
criterion_main!(benches);
