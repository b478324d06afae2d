//! Aircraft-file loading on arbitrary text: `Aircraft::parse` returns the aircraft or an
//! error naming the file and key, never panics; an aircraft it accepts evaluates to a
//! finite state derivative at rest (rotors stopped, hover tilts, no wind).
#![no_main]
use fdm_core::tiltrotor::{AircraftState, Commands, Faults};
use fdm_core::Vector3;
use libfuzzer_sys::fuzz_target;
use sim_cli::aircraft_file::Aircraft;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz/aircraft.toml");
    match Aircraft::parse(path, text) {
        Ok(a) => {
            let env = sim_cli::trim_presets::environment_at(100.0);
            let mut s = AircraftState {
                tilt_rad: a.hover_tilts_rad(),
                ..AircraftState::default()
            };
            s.body.pos_e_m = env.earth.position_e(&fdm_core::earth::Geodetic {
                latitude_rad: 0.0,
                longitude_rad: 0.0,
                altitude_m: 100.0,
            });
            let cmd = Commands {
                tilt_rad: s.tilt_rad,
                ..Commands::default()
            };
            let (dx, _) = a.model.derivative(
                &env,
                &s.to_vector(),
                &cmd,
                &Faults::default(),
                &Vector3::zeros(),
            );
            assert!(
                dx.iter().all(|v| v.is_finite()),
                "accepted aircraft gives a non-finite derivative at rest: {dx:?}"
            );
        }
        Err(e) => {
            let m = e.to_string();
            assert!(
                m.starts_with("fuzz/aircraft.toml"),
                "error does not name the file: {m}"
            );
        }
    }
});
