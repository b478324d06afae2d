//! The flight condition: everything derived from the state and the environment that the
//! force models and the outputs need, computed once per evaluation.
//!
//! - geodetic position from the Earth model, `q_nb = q_en* ⊗ q_eb` (attitude relative to
//!   the local NED frame, whose Euler angles are the output attitude);
//! - Earth-relative velocity in NED `v_n = C_nb v_b`; air-relative velocity in body axes
//!   `v_air_b = v_b - C_bn w_n` for the wind `w_n` (NED, an input of every evaluation so
//!   it may vary with position and time);
//! - `V = |v_air_b|`, `α = atan2(w, u)`, `β = asin(v / V)` (0 at V = 0, see
//!   [`AirData`]),
//!   `q̄ = ½ ρ V²`, Mach `V / a` from the 1976 atmosphere at the geodetic altitude;
//! - body rate relative to the Earth (and the air mass) `ω_eb = ω - C_be ω_ie`;
//! - gravitation in body axes.
use crate::aerodynamics::AirData;
use crate::atmosphere::{AirState, Us1976};
use crate::earth::{EarthModel, Geodetic};
use crate::quaternion::Quaternion;
use crate::rigid_body::RigidBodyState;
use nalgebra::Vector3;

/// The world a vehicle flies in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Environment {
    /// The Earth model.
    pub earth: EarthModel,
    /// The atmosphere.
    pub atmosphere: Us1976,
    /// Height of the (flat) ground above the ellipsoid, or above the flat Earth's origin,
    /// where landing gear meets it \[m\].
    pub ground_altitude_m: f64,
}

/// Quantities derived from the state (see the module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlightCondition {
    /// Geodetic position of the reference point.
    pub geodetic: Geodetic,
    /// Attitude relative to local NED.
    pub q_nb: Quaternion,
    /// Earth-relative velocity, NED [m/s].
    pub v_ned_mps: Vector3<f64>,
    /// Air-relative velocity, body axes [m/s].
    pub v_air_b_mps: Vector3<f64>,
    /// True airspeed [m/s].
    pub airspeed_mps: f64,
    /// Angle of attack \[rad\].
    pub alpha_rad: f64,
    /// Sideslip angle \[rad\].
    pub beta_rad: f64,
    /// Dynamic pressure \[Pa\].
    pub dynamic_pressure_pa: f64,
    /// Mach number [-].
    pub mach: f64,
    /// Ambient air.
    pub air: AirState,
    /// Body rate relative to the Earth, body axes [rad/s].
    pub omega_eb_b_radps: Vector3<f64>,
    /// Earth rate relative to inertial space, body axes [rad/s].
    pub omega_ie_b_radps: Vector3<f64>,
    /// Gravitational acceleration at the reference point, body axes [m/s²].
    pub gravitation_b_mps2: Vector3<f64>,
    /// Gravitational acceleration, local NED axes [m/s²].
    pub gravitation_ned_mps2: Vector3<f64>,
}

impl FlightCondition {
    /// The air data of this condition (no recomputation).
    pub fn air_data(&self) -> AirData {
        AirData {
            v_air_b_mps: self.v_air_b_mps,
            airspeed_mps: self.airspeed_mps,
            alpha_rad: self.alpha_rad,
            beta_rad: self.beta_rad,
            density_kgpm3: self.air.density_kgpm3,
            dynamic_pressure_pa: self.dynamic_pressure_pa,
        }
    }

    /// The geodetic altitude \[m\] and true airspeed [m/s] of [`Self::evaluate`] (the same
    /// functions, so the same bits), without the rest of the condition: what a wind model
    /// needs once per plant step.
    pub fn altitude_and_airspeed(
        env: &Environment,
        state: &RigidBodyState,
        wind_ned_mps: &Vector3<f64>,
    ) -> (f64, f64) {
        let (geodetic, _, v_air_b) = position_and_air_velocity(env, state, wind_ned_mps);
        (geodetic.altitude_m, AirData::airspeed_of(&v_air_b))
    }

    /// Evaluates the flight condition of `state` in `env` with the wind `wind_ned_mps`.
    pub fn evaluate(
        env: &Environment,
        state: &RigidBodyState,
        wind_ned_mps: &Vector3<f64>,
    ) -> Self {
        let (geodetic, q_nb, v_air_b) = position_and_air_velocity(env, state, wind_ned_mps);
        let v_ned = q_nb.rotate(&state.v_b_mps);
        let air = env.atmosphere.at_geometric(geodetic.altitude_m);
        let ad = AirData::new(v_air_b, air.density_kgpm3);
        let airspeed = ad.airspeed_mps;
        let g_e = env.earth.gravitation_e(&state.pos_e_m);
        let g_b = state.q_eb.inverse_rotate(&g_e);
        let omega_ie_e = env.earth.omega_ie_e();
        // A non-rotating Earth (the flat one) has nothing to rotate.
        let omega_ie_b = if omega_ie_e == Vector3::zeros() {
            omega_ie_e
        } else {
            state.q_eb.inverse_rotate(&omega_ie_e)
        };
        Self {
            geodetic,
            q_nb,
            v_ned_mps: v_ned,
            v_air_b_mps: v_air_b,
            airspeed_mps: airspeed,
            alpha_rad: ad.alpha_rad,
            beta_rad: ad.beta_rad,
            dynamic_pressure_pa: ad.dynamic_pressure_pa,
            mach: if air.speed_of_sound_mps > 0.0 {
                airspeed / air.speed_of_sound_mps
            } else {
                0.0
            },
            air,
            omega_eb_b_radps: state.omega_b_radps - omega_ie_b,
            omega_ie_b_radps: omega_ie_b,
            gravitation_b_mps2: g_b,
            gravitation_ned_mps2: q_nb.rotate(&g_b),
        }
    }
}

/// The geodetic position, the attitude relative to local NED `q_nb = q_en* ⊗ q_eb` and
/// the air-relative velocity in body axes `v_b - C_bn w_n`.
fn position_and_air_velocity(
    env: &Environment,
    state: &RigidBodyState,
    wind_ned_mps: &Vector3<f64>,
) -> (Geodetic, Quaternion, Vector3<f64>) {
    let geodetic = env.earth.geodetic(&state.pos_e_m);
    let q_nb = env.earth.q_en(&geodetic).conjugate().mul(&state.q_eb);
    let v_air_b = state.v_b_mps - q_nb.inverse_rotate(wind_ned_mps);
    (geodetic, q_nb, v_air_b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::earth::{FlatEarth, Wgs84};
    use crate::quaternion::EulerAngles;
    use crate::random::stream;

    #[test]
    fn altitude_and_airspeed_are_the_bits_of_the_full_evaluation() {
        let mut rng = stream(11, 0);
        let mut u = |a: f64, b: f64| a + (b - a) * rng.uniform();
        for earth in [
            EarthModel::Flat(FlatEarth::default()),
            EarthModel::Wgs84(Wgs84::default()),
        ] {
            let env = Environment {
                earth,
                atmosphere: Us1976::default(),
                ground_altitude_m: 0.0,
            };
            for _ in 0..200 {
                let g = Geodetic {
                    latitude_rad: u(-1.5, 1.5),
                    longitude_rad: u(-3.0, 3.0),
                    altitude_m: u(-100.0, 5000.0),
                };
                let e = EulerAngles {
                    roll_rad: u(-3.0, 3.0),
                    pitch_rad: u(-1.5, 1.5),
                    yaw_rad: u(-3.0, 3.0),
                };
                let pos_e_m = env.earth.position_e(&g);
                let q_en = env.earth.q_en(&env.earth.geodetic(&pos_e_m));
                let state = RigidBodyState {
                    pos_e_m,
                    q_eb: q_en.mul(&Quaternion::from_euler(&e)),
                    v_b_mps: Vector3::new(u(-60.0, 60.0), u(-20.0, 20.0), u(-20.0, 20.0)),
                    omega_b_radps: Vector3::new(u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0)),
                };
                let wind = Vector3::new(u(-15.0, 15.0), u(-15.0, 15.0), u(-5.0, 5.0));
                let fc = FlightCondition::evaluate(&env, &state, &wind);
                let (h, v) = FlightCondition::altitude_and_airspeed(&env, &state, &wind);
                assert_eq!(h.to_bits(), fc.geodetic.altitude_m.to_bits());
                assert_eq!(v.to_bits(), fc.airspeed_mps.to_bits());
            }
        }
    }
}
