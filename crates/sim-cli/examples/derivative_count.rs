//! Evaluates one vehicle's derivative `TiltRotor::rate` N times at the state of
//! `cargo bench -p sim-cli --bench aircraft`, for counting instructions per evaluation
//! under callgrind (the count does not depend on the machine's load):
//!
//! ```text
//! cargo build --release -p sim-cli --example derivative_count
//! valgrind --tool=callgrind target/release/examples/derivative_count evtol_8prop.toml 1000
//! valgrind --tool=callgrind target/release/examples/derivative_count evtol_8prop.toml 2000
//! ```
//! The difference of the two totals over 1000 is the count per derivative. Run natively
//! it also prints the mean wall-clock time per derivative.
use fdm_core::atmosphere::Us1976;
use fdm_core::earth::{EarthModel, FlatEarth};
use fdm_core::flight_condition::Environment;
use fdm_core::tiltrotor::Faults;
use fdm_core::Vector3;
use sim_cli::aircraft_file::Aircraft;
use std::hint::black_box;
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "evtol_8prop.toml".into());
    let count: usize = args.next().map_or(Ok(1000), |s| s.parse())?;
    let a = Aircraft::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/aircraft")
            .join(&name),
    )?;
    // The benchmark's state (hover speeds and tilts, some airspeed) and wind.
    let (s, c) = a.benchmark_point();
    let x = s.to_vector();
    let env = Environment {
        earth: EarthModel::Flat(FlatEarth::default()),
        atmosphere: Us1976::default(),
        ground_altitude_m: -1000.0,
    };
    let faults = Faults::default();
    let wind = Vector3::new(2.0, -1.0, 0.3);
    let mut sum = 0.0;
    let t0 = std::time::Instant::now();
    for _ in 0..count {
        sum += black_box(a.model.rate(&env, black_box(&x), &c, &faults, &wind))[0];
    }
    let ns = t0.elapsed().as_secs_f64() * 1e9 / count as f64;
    println!("{name}: {count} derivatives, {ns:.0} ns each (checksum {sum:e})");
    Ok(())
}
