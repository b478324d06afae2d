//! U.S. Standard Atmosphere 1976, −5 km to 86 km geometric altitude.
//!
//! # Equations
//!
//! Geometric altitude `h` is converted to geopotential altitude
//! `H = r0 h / (r0 + h)` with the standard's effective Earth radius `r0 = 6 356 766 m`
//! ([`geopotential_altitude_m`]).
//!
//! Below `H = 84.852 km` the molecular-scale temperature is piecewise linear in `H`
//! over seven layers `b = 0..6` with base altitudes `H_b` = 0, 11, 20, 32, 47, 51, 71 km
//! and lapse rates `L_b` = −6.5, 0, +1.0, +2.8, 0, −2.8, −2.0 K/km
//! ([`LAYER_BASE_GEOPOTENTIAL_M`], [`LAPSE_RATE_K_PER_M`]):
//!
//! `T_M = T_b + L_b (H − H_b)`, with `T_0 = 288.15 K`.
//!
//! Hydrostatic equilibrium of an ideal gas gives the pressure, with `p_0 = 101 325 Pa`:
//!
//! - gradient layer (`L_b ≠ 0`): `p = p_b [T_b / (T_b + L_b (H − H_b))]^(g0 M0 / (R* L_b))`;
//! - isothermal layer (`L_b = 0`): `p = p_b exp[−g0 M0 (H − H_b) / (R* T_b)]`.
//!
//! The base temperatures `T_b` and pressures `p_b` of each layer are not tabulated: they
//! are evaluated by these same formulas from the layer below, starting at sea level, so
//! temperature and pressure are continuous across every boundary. Above `H = 84.852 km`
//! (only the last 0.05 m of geopotential altitude below 86 km geometric) the air is
//! isothermal at `T_M = 186.946 K`, as in the standard from 86 km upwards.
//!
//! The other properties follow from `T` and `p`:
//!
//! - density, ideal gas: `ρ = p M0 / (R* T)`;
//! - speed of sound: `a = √(γ R* T / M0)`;
//! - dynamic viscosity, Sutherland's law: `μ = β T^(3/2) / (T + S)`.
//!
//! Constants: `R* = 8.31432 J/(mol·K)`, `M0 = 0.0289644 kg/mol`, `g0 = 9.80665 m/s²`,
//! `γ = 1.4`, `β = 1.458·10⁻⁶ kg/(m·s·K^½)`, `S = 110.4 K`.
//!
//! # Molecular-scale versus kinetic temperature
//!
//! The layer formulas above define the *molecular-scale* temperature `T_M`. The standard's
//! kinetic temperature is `T = T_M · M/M0`, where the mean molar mass ratio `M/M0` is 1
//! up to 80 km geometric and falls to 0.999 579 at 86 km (dissociation of O₂). This module,
//! like the `fluids` Python package (`ATMOSPHERE_1976`) it is tested against, reports
//! `T_M` as [`AirState::temperature_k`] and uses it in every formula above. Pressure,
//! density and speed of sound are then exactly those of the standard (they depend on
//! `T/M = T_M/M0` only); the reported temperature and the viscosity differ from the
//! standard's kinetic values between 80 and 86 km only, by at most 0.042 % and 0.037 %.
//!
//! # Temperature offset
//!
//! [`Us1976::temperature_offset_k`] `ΔT` is added to the standard temperature. Pressure
//! keeps its standard profile `p(H)`; density, speed of sound and viscosity use `T + ΔT`.
//!
//! # Inputs outside the model
//!
//! The model never panics and never returns NaN or infinity:
//!
//! - geometric altitudes are clamped to [`MIN_ALTITUDE_M`, `MAX_ALTITUDE_M`] (−5 km,
//!   86 km): beyond either end the state at that end is returned unchanged;
//! - a NaN altitude returns the sea-level state (altitude 0 m);
//! - a NaN temperature offset is treated as zero, and the offset temperature `T + ΔT` is
//!   clamped to [`MIN_TEMPERATURE_K`, `MAX_TEMPERATURE_K`] (1 K, 10 000 K), so that an
//!   absurd offset still gives positive, finite properties.
use libm::{exp, log1p, sqrt};

/// Universal gas constant as defined by the 1976 standard, R* [J/(mol·K)].
pub const GAS_CONSTANT_J_PER_MOL_K: f64 = 8.314_32;
/// Sea-level mean molar mass of air, M0 [kg/mol].
pub const MOLAR_MASS_KG_PER_MOL: f64 = 0.028_964_4;
/// Standard gravity at sea level, g0 [m/s²].
pub const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;
/// Effective Earth radius of the geopotential conversion, r0 \[m\].
pub const EARTH_RADIUS_M: f64 = 6_356_766.0;
/// Ratio of specific heats of air, γ [-].
pub const HEAT_CAPACITY_RATIO: f64 = 1.4;
/// Sea-level temperature, T0 \[K\].
pub const SEA_LEVEL_TEMPERATURE_K: f64 = 288.15;
/// Sea-level pressure, p0 \[Pa\].
pub const SEA_LEVEL_PRESSURE_PA: f64 = 101_325.0;
/// Sutherland's constant β of the viscosity law [kg/(m·s·K^½)].
pub const SUTHERLAND_BETA: f64 = 1.458e-6;
/// Sutherland's temperature S of the viscosity law \[K\].
pub const SUTHERLAND_TEMPERATURE_K: f64 = 110.4;
/// Lowest geometric altitude of the model \[m\]; lower altitudes are clamped to it.
pub const MIN_ALTITUDE_M: f64 = -5_000.0;
/// Highest geometric altitude of the model \[m\]; higher altitudes are clamped to it.
pub const MAX_ALTITUDE_M: f64 = 86_000.0;
/// Lower bound of the offset temperature `T + ΔT` \[K\].
pub const MIN_TEMPERATURE_K: f64 = 1.0;
/// Upper bound of the offset temperature `T + ΔT` \[K\].
pub const MAX_TEMPERATURE_K: f64 = 10_000.0;

/// Geopotential base altitudes `H_b` of the layers \[m\]: the seven layers of the standard
/// and the isothermal layer from 84.852 km geopotential upwards.
pub const LAYER_BASE_GEOPOTENTIAL_M: [f64; 8] = [
    0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0, 84_852.0,
];
/// Molecular-scale temperature gradients `L_b = dT_M/dH` of the layers [K/m], in the order
/// of [`LAYER_BASE_GEOPOTENTIAL_M`].
pub const LAPSE_RATE_K_PER_M: [f64; 8] = [-0.0065, 0.0, 0.001, 0.0028, 0.0, -0.0028, -0.002, 0.0];

/// `g0 M0 / R*` [K/m]: the hydrostatic constant of the pressure formulas.
const HYDROSTATIC_K_PER_M: f64 =
    STANDARD_GRAVITY_MPS2 * MOLAR_MASS_KG_PER_MOL / GAS_CONSTANT_J_PER_MOL_K;
/// `R* / M0` [J/(kg·K)]: the specific gas constant of air.
const SPECIFIC_GAS_CONSTANT_J_PER_KG_K: f64 = GAS_CONSTANT_J_PER_MOL_K / MOLAR_MASS_KG_PER_MOL;

/// Ambient air properties at one altitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirState {
    /// Static temperature \[K\] (the standard's molecular-scale temperature `T_M`, plus any
    /// offset; see the module documentation).
    pub temperature_k: f64,
    /// Static pressure \[Pa\].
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
    /// Offset added to the standard temperature \[K\]; pressure keeps its standard profile.
    pub temperature_offset_k: f64,
}

/// Geopotential altitude `H = r0 h / (r0 + h)` \[m\] of the geometric altitude `h` \[m\],
/// with `r0` = [`EARTH_RADIUS_M`]. Meaningful for `h > −r0`; no clamping is applied.
pub fn geopotential_altitude_m(geometric_m: f64) -> f64 {
    EARTH_RADIUS_M * geometric_m / (EARTH_RADIUS_M + geometric_m)
}

/// Geometric altitude `h = r0 H / (r0 − H)` \[m\] of the geopotential altitude `H` \[m\], the
/// inverse of [`geopotential_altitude_m`]. Meaningful for `H < r0`; no clamping is applied.
pub fn geometric_altitude_m(geopotential_m: f64) -> f64 {
    EARTH_RADIUS_M * geopotential_m / (EARTH_RADIUS_M - geopotential_m)
}

/// Temperature [K] and pressure [Pa] at `dh` [m] of geopotential altitude above the base
/// of a layer with base temperature `t_b` [K], base pressure `p_b` [Pa] and gradient
/// `lapse` [K/m].
fn layer_state(t_b: f64, p_b: f64, lapse: f64, dh: f64) -> (f64, f64) {
    if lapse == 0.0 {
        (t_b, p_b * exp(-HYDROSTATIC_K_PER_M * dh / t_b))
    } else {
        // [T_b / (T_b + L dh)]^k = exp(−k ln(1 + L dh / T_b)): the same power, within a
        // few ulps, at 24 ns for libm's `exp` and `log1p` together against 61 ns for its
        // `pow` (x86-64 host, troposphere arguments).
        let x = lapse * dh / t_b;
        (
            t_b + lapse * dh,
            p_b * exp(-(HYDROSTATIC_K_PER_M / lapse) * log1p(x)),
        )
    }
}

/// Standard molecular-scale temperature [K] and pressure [Pa] at geopotential altitude
/// `geopotential_m` [m]. Altitudes below 0 extrapolate the lowest layer (the standard
/// defines it down to −5 km); the caller keeps the altitude within the model's range.
fn standard_state(geopotential_m: f64) -> (f64, f64) {
    let mut base_m = LAYER_BASE_GEOPOTENTIAL_M[0];
    let mut lapse = LAPSE_RATE_K_PER_M[0];
    let mut t_b = SEA_LEVEL_TEMPERATURE_K;
    let mut p_b = SEA_LEVEL_PRESSURE_PA;
    for (&next_base_m, &next_lapse) in LAYER_BASE_GEOPOTENTIAL_M
        .iter()
        .zip(LAPSE_RATE_K_PER_M.iter())
        .skip(1)
    {
        if geopotential_m <= next_base_m {
            break;
        }
        (t_b, p_b) = layer_state(t_b, p_b, lapse, next_base_m - base_m);
        base_m = next_base_m;
        lapse = next_lapse;
    }
    layer_state(t_b, p_b, lapse, geopotential_m - base_m)
}

impl Us1976 {
    /// Air properties at geometric altitude `altitude_m` \[m\].
    ///
    /// Altitudes outside [`MIN_ALTITUDE_M`, `MAX_ALTITUDE_M`] are clamped to that range, a
    /// NaN altitude gives the sea-level state; a NaN offset counts as zero and the offset
    /// temperature is clamped to [`MIN_TEMPERATURE_K`, `MAX_TEMPERATURE_K`]. Every field
    /// of the result is finite and positive for every input.
    pub fn at_geometric(&self, altitude_m: f64) -> AirState {
        let h = if altitude_m.is_nan() {
            0.0
        } else {
            altitude_m.clamp(MIN_ALTITUDE_M, MAX_ALTITUDE_M)
        };
        let (t_standard, p) = standard_state(geopotential_altitude_m(h));
        let offset = if self.temperature_offset_k.is_nan() {
            0.0
        } else {
            self.temperature_offset_k
        };
        // Never NaN here: the offset is not NaN and the standard temperature is finite.
        let t = (t_standard + offset).clamp(MIN_TEMPERATURE_K, MAX_TEMPERATURE_K);
        AirState {
            temperature_k: t,
            pressure_pa: p,
            density_kgpm3: p / (SPECIFIC_GAS_CONSTANT_J_PER_KG_K * t),
            speed_of_sound_mps: sqrt(HEAT_CAPACITY_RATIO * SPECIFIC_GAS_CONSTANT_J_PER_KG_K * t),
            dynamic_viscosity_pas: SUTHERLAND_BETA * t * sqrt(t) / (t + SUTHERLAND_TEMPERATURE_K),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn sea_level() {
        let s = Us1976::default().at_geometric(0.0);
        assert_eq!(s.temperature_k, 288.15);
        assert_eq!(s.pressure_pa, 101_325.0);
        assert!(rel(s.density_kgpm3, 1.2250) < 1e-5);
        assert!(rel(s.speed_of_sound_mps, 340.294) < 1e-6);
        assert!(rel(s.dynamic_viscosity_pas, 1.7894e-5) < 1e-4);
    }

    #[test]
    fn geopotential_round_trip() {
        for h in [-5_000.0, 0.0, 11_019.0, 50_000.0, 86_000.0] {
            let back = geometric_altitude_m(geopotential_altitude_m(h));
            assert!((back - h).abs() < 1e-8, "{h} -> {back}");
        }
        assert!((geometric_altitude_m(84_852.0) - 85_999.953).abs() < 1e-3);
    }

    #[test]
    fn base_temperatures() {
        let expected = [
            288.15, 216.65, 216.65, 228.65, 270.65, 270.65, 214.65, 186.946,
        ];
        for (&hb, &tb) in LAYER_BASE_GEOPOTENTIAL_M.iter().zip(expected.iter()) {
            let (t, _) = standard_state(hb);
            assert!((t - tb).abs() < 1e-9, "H = {hb}: {t} != {tb}");
        }
    }

    #[test]
    fn continuous_at_layer_bases() {
        for &hb in &LAYER_BASE_GEOPOTENTIAL_M[1..] {
            let (t_lo, p_lo) = standard_state(hb - 1e-7);
            let (t_hi, p_hi) = standard_state(hb + 1e-7);
            assert!((t_hi - t_lo).abs() < 1e-9, "T jumps at {hb}");
            assert!(rel(p_hi, p_lo) < 1e-10, "p jumps at {hb}");
        }
    }

    #[test]
    fn clamps_out_of_range() {
        let atm = Us1976::default();
        assert_eq!(atm.at_geometric(-1e9), atm.at_geometric(MIN_ALTITUDE_M));
        assert_eq!(atm.at_geometric(1e9), atm.at_geometric(MAX_ALTITUDE_M));
        assert_eq!(atm.at_geometric(f64::NAN), atm.at_geometric(0.0));
    }
}
