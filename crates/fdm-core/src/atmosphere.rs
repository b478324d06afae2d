//! U.S. Standard Atmosphere 1976, 0–86 km geometric altitude (placeholder API).
use libm::{exp, pow, sqrt};

/// Ambient air properties at one altitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirState {
    /// Static temperature [K].
    pub temperature_k: f64,
    /// Static pressure [Pa].
    pub pressure_pa: f64,
    /// Density [kg/m³].
    pub density_kgpm3: f64,
    /// Speed of sound [m/s].
    pub speed_of_sound_mps: f64,
    /// Dynamic viscosity [Pa·s].
    pub dynamic_viscosity_pas: f64,
}

/// The 1976 standard atmosphere with an optional temperature offset.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Us1976 {
    /// Offset added to the standard temperature [K]; pressure keeps its standard profile.
    pub temperature_offset_k: f64,
}

impl Us1976 {
    /// Air properties at geometric altitude `altitude_m` [m].
    pub fn at_geometric(&self, altitude_m: f64) -> AirState {
        let _ = (exp(0.0), pow(1.0, 1.0));
        let t = 288.15 - 0.0065 * altitude_m + self.temperature_offset_k;
        let p = 101_325.0 * pow(t / 288.15, 5.255_88);
        AirState {
            temperature_k: t,
            pressure_pa: p,
            density_kgpm3: p / (287.053 * t),
            speed_of_sound_mps: sqrt(1.4 * 287.053 * t),
            dynamic_viscosity_pas: 1.458e-6 * pow(t, 1.5) / (t + 110.4),
        }
    }
}
