//! The FBW's on-board effectiveness model (`fbw::effectiveness`, built from the aircraft
//! file by `sim_cli::fbw_config`) against the plant it is meant to describe: each column
//! `∂(L, M, N, X, Z)/∂u` at a trimmed flight condition of the 8-rotor eVTOL against central
//! differences of the nonlinear model's airframe and propeller loads in the same actuator
//! state (rotor speed, tilt, surface deflection), with the airspeed and angle of attack
//! the model sees.
//!
//! Asserted at every condition: every rotor-speed and tilt column (the on-board propeller
//! with the inflow from the angle of attack and the edgewise H-force and thrust-offset
//! moment of the plant's, `fbw::effectiveness`) and the surfaces' moment columns (the
//! on-board model leaves out their drag). Before the on-board propeller had the angle of
//! attack and the edgewise loads, its tilt columns were 18 % off at the conversion point
//! and up to 105 % (wrong signs) in cruise, its rotor-speed columns 11 % at conversion.
//!
//! `cargo test --release -p sim-cli --test fbw_effectiveness -- --nocapture`
use fbw::effectiveness::{
    ActuatorVector, Effectiveness, OperatingPoint, VirtualControls, SURFACE_OFFSET, TILT_OFFSET,
};
use fdm_core::tiltrotor::{Faults, StateVector, SPEED_OFFSET};
use fdm_core::Vector3;
use sim_cli::fbw_config::fbw_data;
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::initial_point;
use std::path::Path;

/// State offsets of the tilts and surfaces (after the rotor speeds).
const STATE_TILT: usize = fdm_core::tiltrotor::TILT_OFFSET;
const STATE_SURFACE: usize = fdm_core::tiltrotor::SURFACE_OFFSET;

/// Relative column errors `‖b_onboard − b_plant‖ / ‖b_plant‖` at one condition, by kind.
struct Errors {
    speeds: Vec<f64>,
    tilts: Vec<f64>,
    surfaces: Vec<f64>,
}

fn relative(a: &VirtualControls, b: &VirtualControls) -> f64 {
    (a - b).norm() / b.norm().max(1e-12)
}

fn errors(condition: &str, initial: &str) -> Errors {
    let text = format!(
        "name = \"effectiveness\"\naircraft = \"../aircraft/evtol_8prop.toml\"\nduration_s = 1.0\n\
         [initial]\ncondition = \"trim\"\n{initial}\n[controller]\nkind = \"fbw\"\nmode = \"rate\"\n"
    );
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenarios");
    let s = Scenario::parse(&dir.join("effectiveness.toml"), &text).unwrap();
    let (state, cmd) = initial_point(&s).unwrap();
    let model = &s.aircraft.model;
    let faults = Faults::default();
    let rotors = s.aircraft.rotors.len();
    let surfaces = s.aircraft.surface_names.len();
    let loads = |x: &StateVector| {
        let (_, o) = model.derivative(&s.env, x, &cmd, &faults, &Vector3::zeros());
        let mut m = o.aero.moment_b_nm;
        let mut f = o.aero.force_b_n;
        for r in &o.rotor_loads_b[..rotors] {
            m += r.moment_b_nm;
            f += r.force_b_n;
        }
        VirtualControls::new(m[0], m[1], m[2], f[0], f[2])
    };
    let x0 = state.to_vector();
    let (_, o) = model.derivative(&s.env, &x0, &cmd, &faults, &Vector3::zeros());
    let airspeed = o.flight.air_data().airspeed_mps;
    let alpha = o.flight.air_data().alpha_rad;

    let data = fbw_data(&s.aircraft).unwrap();
    let mut u = ActuatorVector::zeros();
    for i in 0..rotors {
        u[i] = state.rotor_speed_revps[i];
        u[TILT_OFFSET + i] = state.tilt_rad[i];
    }
    for j in 0..surfaces {
        u[SURFACE_OFFSET + j] = state.surface_rad[j];
    }
    let op = OperatingPoint {
        actuators: u,
        airspeed_mps: airspeed,
        alpha_rad: alpha,
        surface_dynamic_pressure_pa: 0.5 * data.inner.vehicle.density_kgpm3 * airspeed * airspeed,
    };
    let mut b = Effectiveness::zeros();
    data.inner.vehicle.evaluate(&op, &mut b);

    let column = |state_index: usize, h: f64| {
        let (mut xp, mut xm) = (x0, x0);
        xp[state_index] += h;
        xm[state_index] -= h;
        (loads(&xp) - loads(&xm)) / (2.0 * h)
    };
    let show = |name: String, plant: &VirtualControls, onboard: &VirtualControls| {
        let f = |v: &VirtualControls| {
            v.iter()
                .map(|x| format!("{x:9.3}"))
                .collect::<Vec<_>>()
                .join("")
        };
        eprintln!(
            "{condition:>10} {name:<8} plant {} | on-board {} | error {:5.1} %",
            f(plant),
            f(onboard),
            100.0 * relative(onboard, plant)
        );
    };
    let mut e = Errors {
        speeds: Vec::new(),
        tilts: Vec::new(),
        surfaces: Vec::new(),
    };
    for i in 0..rotors {
        let plant = column(SPEED_OFFSET + i, 0.5);
        let onboard: VirtualControls = b.column(i).into();
        show(format!("n{}", i + 1), &plant, &onboard);
        e.speeds.push(relative(&onboard, &plant));
    }
    for i in 0..rotors {
        let plant = column(STATE_TILT + i, 0.01);
        let onboard: VirtualControls = b.column(TILT_OFFSET + i).into();
        show(format!("tilt{}", i + 1), &plant, &onboard);
        e.tilts.push(relative(&onboard, &plant));
    }
    for j in 0..surfaces {
        let mut plant = column(STATE_SURFACE + j, 0.01);
        let mut onboard: VirtualControls = b.column(SURFACE_OFFSET + j).into();
        if plant.norm() == 0.0 {
            // Surfaces are faded out in hover: both models give nothing.
            assert!(
                onboard.norm() < 1e-9,
                "{condition}: surface {j} {onboard:?}"
            );
            continue;
        }
        // Moments only: the on-board model has no surface drag.
        for k in 3..5 {
            plant[k] = 0.0;
            onboard[k] = 0.0;
        }
        show(format!("surf{}", j + 1), &plant, &onboard);
        e.surfaces.push(relative(&onboard, &plant));
    }
    e
}

/// The largest error (a NaN error fails: `f64::max` would drop it).
fn worst(v: &[f64]) -> f64 {
    assert!(v.iter().all(|e| e.is_finite()), "non-finite error in {v:?}");
    v.iter().copied().fold(0.0, f64::max)
}

#[test]
fn the_on_board_effectiveness_matches_the_plant_where_it_is_meant_to() {
    let hover = errors("hover", "preset = \"hover\"\naltitude_m = 50.0");
    let conversion = errors(
        "conversion",
        "preset = \"level\"\naltitude_m = 100.0\nspeed_mps = 20.0\ntilt_deg = 45.0",
    );
    let cruise = errors(
        "cruise",
        "preset = \"level\"\naltitude_m = 100.0\nspeed_mps = 25.0\ntilt_deg = 0.0",
    );
    for (name, e) in [
        ("hover", &hover),
        ("conversion", &conversion),
        ("cruise", &cruise),
    ] {
        eprintln!(
            "{name:>10}: worst column error, rotor speeds {:.1} %, tilts {:.1} %, surfaces {:.1} %",
            100.0 * worst(&e.speeds),
            100.0 * worst(&e.tilts),
            100.0 * worst(&e.surfaces)
        );
    }
    // Hover: the propellers in their own wash only.
    assert!(worst(&hover.speeds) < 0.015, "{:?}", hover.speeds);
    assert!(worst(&hover.tilts) < 0.015, "{:?}", hover.tilts);
    assert!(hover.surfaces.is_empty());
    // Wing-borne: the inflow from the angle of attack and the edgewise loads (tilts and
    // speeds), flap theory on the same coefficients (surfaces).
    for e in [&conversion, &cruise] {
        assert!(worst(&e.speeds) < 0.02, "{:?}", e.speeds);
        assert!(worst(&e.tilts) < 0.025, "{:?}", e.tilts);
        assert_eq!(e.surfaces.len(), 4);
        assert!(worst(&e.surfaces) < 0.02, "{:?}", e.surfaces);
    }
}
