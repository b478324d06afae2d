//! The FBW inner loop of the eVTOL (its FBW data from the aircraft file) stepped on
//! arbitrary sensor and pilot inputs — any f64 bit pattern (NaN, ±∞, subnormals, huge),
//! either mode, any set of failed actuators, any sequence — must return finite commands
//! within every engine's speed and tilt limits and every surface's limits, and never
//! panic.
#![no_main]
use fbw::effectiveness::{ActuatorVector, ACTUATORS, MAX_ENGINES};
use fbw::inner_loop::{InnerLoop, InnerLoopInput, InnerMode};
use fdm_core::Vector3;
use libfuzzer_sys::arbitrary::{self, Arbitrary};
use libfuzzer_sys::fuzz_target;
use sim_cli::aircraft_file::Aircraft;
use std::path::Path;
use std::sync::OnceLock;

const AIRCRAFT: &str = include_str!("../../assets/aircraft/evtol_8prop.toml");

#[derive(Debug, Arbitrary)]
struct Step {
    rate_mode: bool,
    command: [f64; 3],
    omega_b_radps: [f64; 3],
    attitude_rad: [f64; 2],
    airspeed_mps: f64,
    alpha_rad: f64,
    force_request_n: [f64; 2],
    preferred_tilt_rad: [f64; MAX_ENGINES],
    preferred_speed_revps: [f64; MAX_ENGINES],
    failed: [bool; ACTUATORS],
    excitation_nm: [f64; 3],
    lateral_specific_force_mps2: f64,
}

#[derive(Debug, Arbitrary)]
struct Case {
    reset_actuators: [f64; ACTUATORS],
    reset_omega: [f64; 3],
    reset_attitude: [f64; 2],
    reset_airspeed: f64,
    reset_alpha: f64,
    steps: Vec<Step>,
}

fn params() -> &'static fbw::inner_loop::InnerLoopParams {
    static P: OnceLock<fbw::inner_loop::InnerLoopParams> = OnceLock::new();
    P.get_or_init(|| {
        let a = Aircraft::parse(Path::new("assets/aircraft/evtol_8prop.toml"), AIRCRAFT)
            .expect("the eVTOL aircraft file loads");
        sim_cli::fbw_config::fbw_data(&a)
            .expect("the eVTOL FBW data builds")
            .inner
    })
}

fuzz_target!(|case: Case| {
    let p = *params();
    let Ok(mut lp) = InnerLoop::new(p, 0.01) else {
        panic!("the eVTOL inner loop builds at 100 Hz");
    };
    lp.reset(
        &ActuatorVector::from_column_slice(&case.reset_actuators),
        &Vector3::from(case.reset_omega),
        case.reset_attitude,
        case.reset_airspeed,
        case.reset_alpha,
    );
    for s in case.steps.iter().take(64) {
        let input = InnerLoopInput {
            mode: if s.rate_mode {
                InnerMode::Rate
            } else {
                InnerMode::Attitude
            },
            command: Vector3::from(s.command),
            omega_b_radps: Vector3::from(s.omega_b_radps),
            attitude_rad: s.attitude_rad,
            airspeed_mps: s.airspeed_mps,
            alpha_rad: s.alpha_rad,
            force_request_n: s.force_request_n,
            preferred_tilt_rad: s.preferred_tilt_rad,
            preferred_speed_revps: s.preferred_speed_revps,
            failed: s.failed,
            excitation_nm: s.excitation_nm,
            lateral_specific_force_mps2: s.lateral_specific_force_mps2,
        };
        let out = lp.step(&input);
        let v = &p.vehicle;
        for (i, e) in v.engines.iter().enumerate().take(v.engine_count) {
            let n = out.speed_cmd_revps[i];
            let d = out.tilt_cmd_rad[i];
            assert!(
                n.is_finite() && n >= e.speed_min_revps && n <= e.speed_max_revps,
                "engine {i}: speed {n}"
            );
            assert!(
                d.is_finite() && d >= e.tilt_min_rad && d <= e.tilt_max_rad,
                "engine {i}: tilt {d}"
            );
        }
        for (j, sf) in v.surfaces.iter().enumerate().take(v.surface_count) {
            let x = out.surface_cmd_rad[j];
            assert!(
                x.is_finite() && x >= sf.min_rad && x <= sf.max_rad,
                "surface {j}: {x}"
            );
        }
    }
});
