//! Foundation figures: the cost of one rigid-body + Earth + atmosphere derivative
//! evaluation (ns), and the wall time of each NESC check-case run.
//!
//! `cargo bench -p sim-cli --bench foundation`
#![allow(missing_docs)] // criterion_group! generates undocumented items
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use sim_cli::checkcase::CheckCase;
use sim_cli::checkcase_report::default_cases;
use std::time::Duration;

fn derivative(c: &mut Criterion) {
    // Case 09's sphere over the rotating WGS-84 Earth with J2 and the 1976 atmosphere,
    // mid-flight (moving, with drag), so every term of the derivative is exercised.
    let path = default_cases()
        .into_iter()
        .find(|p| p.ends_with("atmos_09.toml"))
        .expect("assets/checkcases/atmos_09.toml");
    let case = CheckCase::load(&path).expect("case loads");
    let state = case.initial;
    let wind = fdm_core::Vector3::new(1.0, -2.0, 0.1);
    c.bench_function("derivative: rigid body + WGS-84/J2 + US1976 + drag", |b| {
        b.iter(|| {
            let (d, _, _) = case.body.derivative(&case.env, black_box(&state), &wind);
            black_box(d)
        })
    });
}

fn checkcases(c: &mut Criterion) {
    let mut g = c.benchmark_group("checkcase run (30 s, RK4)");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    for path in default_cases() {
        let case = CheckCase::load(&path).expect("case loads");
        g.bench_function(case.name.clone(), |b| {
            b.iter(|| black_box(case.run().unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, derivative, checkcases);
criterion_main!(benches);
