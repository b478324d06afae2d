//! Calls the eVTOL derivative in a loop, for profiling (`valgrind --tool=callgrind`).
use fdm_core::atmosphere::Us1976;
use fdm_core::earth::{EarthModel, FlatEarth};
use fdm_core::flight_condition::Environment;
use fdm_core::hover::hover;
use fdm_core::tiltrotor::{AircraftState, Commands, Faults};
use fdm_core::Vector3;
use sim_cli::aircraft_file::Aircraft;
use std::path::Path;

fn main() {
    let a = Aircraft::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/aircraft/evtol_8prop.toml"),
    )
    .unwrap();
    let tilts = a.hover_tilts_rad();
    let h = hover(&a.model, &tilts, 9.80665, 1.225);
    let mut s = AircraftState::default();
    let mut c = Commands::default();
    for i in 0..a.model.rotors_used() {
        s.rotor_speed_revps[i] = h.speed_revps[i];
        c.rotor_speed_revps[i] = h.speed_revps[i];
        s.tilt_rad[i] = tilts[i];
        c.tilt_rad[i] = tilts[i];
    }
    s.body.v_b_mps = Vector3::new(3.0, 0.5, -0.2);
    let env = Environment {
        earth: EarthModel::Flat(FlatEarth::default()),
        atmosphere: Us1976::default(),
        ground_altitude_m: -1000.0,
    };
    let x = s.to_vector();
    let mut acc = 0.0;
    for _ in 0..20_000 {
        acc += a.model.rate(
            &env,
            std::hint::black_box(&x),
            &c,
            &Faults::default(),
            &Vector3::new(2.0, -1.0, 0.3),
        )[9];
    }
    println!("{acc}");
}
