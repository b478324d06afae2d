//! `tiltsim design`: the designed gains go into the aircraft file in place (comments and
//! other keys kept, the file still loads and flies the gains), and an aircraft without a
//! `[fbw.velocity]` section is refused naming the key.
use sim_cli::aircraft_file::Aircraft;
use sim_cli::design_cli::{run_design, write_into, DesignArgs};
use sim_cli::velocity_design::{design, DesignWeights, ObserverNoise};
use std::path::Path;

fn assets() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets"))
}

#[test]
fn the_design_is_written_into_the_aircraft_file_in_place() {
    let dir = std::env::temp_dir().join(format!("tiltsim-design-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("evtol_8prop.toml");
    let original = std::fs::read_to_string(assets().join("aircraft/evtol_8prop.toml")).unwrap();
    std::fs::write(&file, &original).unwrap();
    let weights = DesignWeights {
        airspeed_q: [0.04, 1.0],
        ..DesignWeights::default()
    };
    let d = design(&weights, &ObserverNoise::default()).unwrap();
    write_into(&file, &d).unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(
        text.contains("# Velocity level of the FBW"),
        "comments lost"
    );
    assert!(text.contains("schedule_tilt_deg"), "other keys lost");
    let a = Aircraft::load(&file).unwrap();
    let v = a.file.fbw.as_ref().unwrap().velocity.as_ref().unwrap();
    // Double-integrator closed form: k_iV = √0.04 = 0.2, k_V = √(1 + 2·0.2).
    assert!(
        (v.airspeed_gains[1] - 0.2).abs() < 1e-4,
        "{:?}",
        v.airspeed_gains
    );
    assert!(
        (v.airspeed_gains[0] - 1.4_f64.sqrt()).abs() < 1e-4,
        "{:?}",
        v.airspeed_gains
    );
    assert!((v.climb_gains[0] - d.climb_gains[0]).abs() < 1e-4);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_aircraft_without_a_velocity_section_is_refused() {
    let e = run_design(DesignArgs {
        aircraft: assets().join("aircraft/uam_6rotor.toml"),
        airspeed_q: vec![0.01, 0.44],
        climb_q: vec![0.01, 1.6, 1.8],
        lag: 0.15,
        gust_psd: 0.0045,
        write: false,
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("fbw.velocity") && e.contains("uam_6rotor.toml"),
        "{e}"
    );
}
