//! A small, symmetric quad tilt-rotor for the physics and trim tests.
#![allow(dead_code)]
use fdm_core::actuator::ActuatorParams;
use fdm_core::aerodynamics::{AeroParams, ControlSurface, ControlSurfaces};
use fdm_core::atmosphere::Us1976;
use fdm_core::earth::{EarthModel, FlatEarth};
use fdm_core::flight_condition::Environment;
use fdm_core::landing_gear::LandingGear;
use fdm_core::motor::Motor;
use fdm_core::propeller::{LinearCoefficients, Propeller, SpinDirection, ThrustModel};
use fdm_core::rigid_body::MassProperties;
use fdm_core::rotor_coupling::RotorBody;
use fdm_core::tiltrotor::{
    AircraftState, Commands, RotorUnit, TiltRotor, MAX_ROTORS, MAX_SURFACES,
};
use fdm_core::{Matrix3, Vector3};
use std::f64::consts::FRAC_PI_2;

pub const G: f64 = 9.80665;
pub const C_T0: f64 = 0.01;
pub const C_Q0: f64 = 2e-4;
pub const AIRFRAME_KG: f64 = 10.0;
pub const ROTOR_KG: f64 = 0.3;

pub fn env() -> Environment {
    Environment {
        earth: EarthModel::Flat(FlatEarth::default()),
        atmosphere: Us1976::default(),
        ground_altitude_m: -1000.0,
    }
}

pub fn aero(with_coefficients: bool) -> AeroParams {
    let k = if with_coefficients { 1.0 } else { 0.0 };
    let surfaces = ControlSurfaces::from_slice(&[
        ControlSurface::moments(0.2, 0.0, -0.01), // aileron left, trailing edge down
        ControlSurface::moments(-0.2, 0.0, 0.01), // aileron right, trailing edge down
        ControlSurface::moments(0.0, -1.0, 0.0),  // elevator, trailing edge down
        ControlSurface::moments(0.0, 0.0, -0.1),  // rudder, trailing edge left
    ])
    .unwrap();
    AeroParams {
        reference_area_m2: 0.5,
        span_m: 2.0,
        chord_m: 0.25,
        reference_point_b_m: Vector3::zeros(),
        c_d0: 0.03 * k,
        c_d: 0.05 * k,
        c_l_per_rad: 5.0 * k,
        c_l0: 0.0,
        c_s_per_rad: -0.3 * k,
        c_r_per_rad: -0.05 * k,
        c_p: -0.1 * k,
        c_p0: 0.0,
        c_y_per_rad: 0.05 * k,
        c_d90: 1.2 * k,
        c_d_beta90: 1.0 * k,
        c_p90: -0.3 * k,
        alpha_stall_rad: 15f64.to_radians(),
        stall_sharpness_per_rad: 40.0,
        c_lp: -0.4 * k,
        c_lr: 0.0,
        c_mq: -8.0 * k,
        c_np: 0.0,
        c_nr: -0.1 * k,
        surfaces: if with_coefficients {
            surfaces
        } else {
            ControlSurfaces::new()
        },
    }
}

/// Rotor order: 0 front right, 1 front left, 2 rear right, 3 rear left (mirror pairs
/// 0↔1, 2↔3); spins CW, CCW, CCW, CW so reaction torques cancel in hover.
pub fn quad(with_aero: bool) -> TiltRotor {
    let unit = |x: f64, y: f64, spin| RotorUnit {
        body: RotorBody {
            mass_kg: ROTOR_KG,
            inertia_r_kgm2: Matrix3::from_diagonal(&Vector3::new(0.004, 0.002, 0.002)),
            pivot_b_m: Vector3::new(x, y, -0.05),
            pylon_r_m: Vector3::new(0.08, 0.0, 0.0),
            tilt_axis_b: Vector3::y(),
            c_br0: Matrix3::identity(),
        },
        propeller: Propeller {
            diameter_m: 0.4,
            model: ThrustModel::Linear(LinearCoefficients {
                c_t0_n_per_revps2: C_T0,
                c_tv_n_per_mps_revps2: -C_T0 / 60.0,
                c_q0_nm_per_revps2: C_Q0,
                c_qv_nm_per_mps_revps2: -C_Q0 / 60.0,
                reference_density_kgpm3: None,
            }),
            spin,
            thrust_offset_gain: 0.5,
            h_force_coefficient: 0.01,
        },
        motor: Motor::new(0.05, 0.0, 150.0),
        tilt: ActuatorParams::new(0.1, 0.0, FRAC_PI_2 + 0.1, 1.0),
    };
    let mut rotors = [unit(0.0, 0.0, SpinDirection::Clockwise); MAX_ROTORS];
    rotors[0] = unit(0.5, 0.5, SpinDirection::Clockwise);
    rotors[1] = unit(0.5, -0.5, SpinDirection::CounterClockwise);
    rotors[2] = unit(-0.5, 0.5, SpinDirection::CounterClockwise);
    rotors[3] = unit(-0.5, -0.5, SpinDirection::Clockwise);
    TiltRotor {
        airframe: MassProperties {
            mass_kg: AIRFRAME_KG,
            cg_b_m: Vector3::zeros(),
            inertia_cg_b_kgm2: Matrix3::from_diagonal(&Vector3::new(0.5, 0.6, 1.0)),
        },
        aero: aero(with_aero),
        rotors,
        rotor_count: 4,
        surface_actuators: [ActuatorParams::new(0.02, -0.4, 0.4, 5.0); MAX_SURFACES],
        gear: LandingGear::new(),
    }
}

/// Mirror partner of each rotor and surface index.
pub const ROTOR_MIRROR: [usize; 4] = [1, 0, 3, 2];

/// The speed at which each of the four rotors carries a quarter of the weight, with the
/// pylons at 90° (the hubs then sit above the pivots, symmetric about the CG in x, y).
pub fn hover_speed_revps() -> f64 {
    let w = (AIRFRAME_KG + 4.0 * ROTOR_KG) * G;
    (w / 4.0 / C_T0).sqrt()
}

pub fn hover_state_and_commands() -> (AircraftState, Commands) {
    let n = hover_speed_revps();
    let mut s = AircraftState::default();
    let mut c = Commands::default();
    for i in 0..4 {
        s.rotor_speed_revps[i] = n;
        s.tilt_rad[i] = FRAC_PI_2;
        c.rotor_speed_revps[i] = n;
        c.tilt_rad[i] = FRAC_PI_2;
    }
    (s, c)
}
