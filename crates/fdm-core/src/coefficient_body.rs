//! A body with constant aerodynamic coefficients: drag and rate damping only.
//!
//! The vehicle of the NESC 6-DOF check-cases (spheres and bricks) and a simple stand-in
//! for any store or payload. With true airspeed `V`, density `ρ`, reference area `S`,
//! span `b`, chord `c` and the body rate relative to the air `(p, q, r)`:
//!
//! - drag along the air-relative velocity: `F = -½ ρ S C_D V v_air` (= `-q̄ S C_D v̂_air`);
//! - damping moments `L = q̄ S b C_lp (p b / 2V)`, `M = q̄ S c C_mq (q c / 2V)`,
//!   `N = q̄ S b C_nr (r b / 2V)`, evaluated as `½ ρ V S b (b/2) C_lp p` (and alike) so
//!   they stay finite and continuous at V = 0.
use crate::flight_condition::{Environment, FlightCondition};
use crate::rigid_body::{self, Loads, MassProperties, RigidBodyDerivative, RigidBodyState};
use nalgebra::Vector3;

/// Parameters of a constant-coefficient body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoefficientBody {
    /// Mass properties.
    pub mass: MassProperties,
    /// Reference area S \[m²\].
    pub reference_area_m2: f64,
    /// Reference span b \[m\].
    pub span_m: f64,
    /// Reference chord c \[m\].
    pub chord_m: f64,
    /// Drag coefficient C_D [-].
    pub cd: f64,
    /// Roll damping C_lp [1/rad].
    pub clp: f64,
    /// Pitch damping C_mq [1/rad].
    pub cmq: f64,
    /// Yaw damping C_nr [1/rad].
    pub cnr: f64,
}

impl CoefficientBody {
    /// Aerodynamic loads at a flight condition (moments about the reference point).
    pub fn aero_loads(&self, fc: &FlightCondition) -> Loads {
        let rho = fc.air.density_kgpm3;
        let v = fc.airspeed_mps;
        let s = self.reference_area_m2;
        let k = 0.5 * rho * v * s;
        let w = fc.omega_eb_b_radps;
        Loads {
            force_b_n: -k * self.cd * fc.v_air_b_mps,
            moment_b_nm: Vector3::new(
                k * self.span_m * 0.5 * self.span_m * self.clp * w.x,
                k * self.chord_m * 0.5 * self.chord_m * self.cmq * w.y,
                k * self.span_m * 0.5 * self.span_m * self.cnr * w.z,
            ),
        }
    }

    /// State derivative, with the flight condition and the loads behind it.
    pub fn derivative(
        &self,
        env: &Environment,
        state: &RigidBodyState,
        wind_ned_mps: &Vector3<f64>,
    ) -> (RigidBodyDerivative, FlightCondition, Loads) {
        let fc = FlightCondition::evaluate(env, state, wind_ned_mps);
        let loads = self.aero_loads(&fc);
        let g_e = state.q_eb.rotate(&fc.gravitation_b_mps2);
        let d = rigid_body::derivative(state, &self.mass, &loads, &g_e, &env.earth.omega_ie_e());
        (d, fc, loads)
    }
}
