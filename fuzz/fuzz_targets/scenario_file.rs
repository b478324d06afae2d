//! Scenario-file loading on arbitrary text, with the eVTOL aircraft file as its aircraft:
//! `Scenario::parse_texts` returns the scenario or an error naming the file and key,
//! never panics; an accepted scenario has a positive whole number of plant steps.
#![no_main]
use libfuzzer_sys::fuzz_target;
use sim_cli::scenario_file::Scenario;
use std::path::Path;

const AIRCRAFT: &str = include_str!("../../assets/aircraft/evtol_8prop.toml");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz/scenarios/scenario.toml");
    match Scenario::parse_texts(path, text, AIRCRAFT) {
        Ok(s) => {
            assert!(s.duration_s > 0.0 && s.plant_step_s > 0.0);
            assert!(s.steps() >= 1);
            assert!(s.controller_steps >= 1 && s.log_steps >= 1);
        }
        Err(e) => {
            let m = e.to_string();
            assert!(m.starts_with("fuzz/"), "error does not name the file: {m}");
        }
    }
});
