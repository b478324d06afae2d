//! Wind: steady wind, altitude shear, discrete 1-cosine gusts and Dryden turbulence, summed
//! by [`WindField`].
//!
//! Frames and units: the wind is the velocity of the air relative to the Earth in local NED
//! axes [m/s], the input of [`crate::flight_condition::FlightCondition::evaluate`].
//! "Altitude" in this module is the height above the ground \[m\]: the shear laws and the
//! low-altitude turbulence scales of MIL-F-8785C are defined above ground level.
//! References: MIL-F-8785C (1980) §3.7 *Atmospheric disturbances*, and MIL-HDBK-1797
//! (1997) Appendix A, which restates it.
//!
//! # Steady wind and shear
//!
//! - steady: `w = w₀`, a constant NED vector;
//! - power law: `w(h) = w_ref (h/h_ref)^p` for `h > 0`, `0` for `h ≤ 0`;
//! - logarithmic law, MIL-F-8785C's `u_w = W₂₀ ln(h/z₀)/ln(20 ft/z₀)` generalized to any
//!   reference height: `w(h) = w_ref ln(h/z₀)/ln(h_ref/z₀)` for `h > z₀`, `0` for `h ≤ z₀`
//!   (so also for `h ≤ 0`), with the roughness length `z₀ = 0.15 ft` for flight phase
//!   category C (terminal: take-off, approach, landing) and `2.0 ft` for the others.
//!
//! Invalid parameters (non-positive `h_ref`, `h_ref ≤ z₀`, non-finite values) give no
//! shear wind rather than NaN.
//!
//! # Discrete gust
//!
//! The 1-cosine gust of gradient length `d_m` (the distance from the gust's start to its
//! peak) and amplitude `A` (an NED vector):
//!
//! - [`GustShape::FullCosine`]: `w = A/2 (1 − cos(π x/d_m))` for `0 ≤ x ≤ 2 d_m`, `0`
//!   before and after; the peak `A` is in the middle, `x = d_m` (the shape of the discrete
//!   gust of the certification rules, e.g. CS-25.341);
//! - [`GustShape::RampAndHold`]: MIL-F-8785C's discrete gust, the same rise over
//!   `0 ≤ x ≤ d_m` and then `A` held.
//!
//! `x` is the distance flown through the air since the start time, `x = ∫ V dt` with the
//! airspeed `V` ([`GustExtent::Length`], the standard's definition; a hovering aircraft
//! never gets through such a gust), or the time form `x/d_m = (t − t₀)/t_m` with the rise
//! time `t_m` ([`GustExtent::Duration`], independent of airspeed). The shape is continuous
//! (and has a continuous slope) everywhere.
//!
//! # Dryden turbulence
//!
//! Continuous Dryden forms (MIL-F-8785C), driven by unit white noise in the standard's
//! convention (one-sided spectrum 1 over `ω ∈ [0, ∞)`, so the output variance is
//! `∫₀^∞ |H(jω)|² dω`):
//!
//! - `H_u(s) = σ_u √(2L_u/(πV)) / (1 + (L_u/V) s)`;
//! - `H_v(s) = σ_v √(L_v/(πV)) (1 + √3 (L_v/V) s) / (1 + (L_v/V) s)²`, `H_w` alike with
//!   `σ_w`, `L_w`;
//! - `H_p(s) = σ_w √(0.8/V) (π/(4b))^(1/6) / (L_w^(1/3) (1 + (4b/(πV)) s))`;
//! - `H_q(s) = ∓ (s/V) / (1 + (4b/(πV)) s) · H_w(s)`,
//!   `H_r(s) = ± (s/V) / (1 + (3b/(πV)) s) · H_v(s)`.
//!
//! Their autocorrelations are `R_u(ξ) = σ_u² e^(−ξ/L_u)` and
//! `R_v(ξ) = σ_v² e^(−ξ/L_v) (1 − ξ/(2L_v))` (w alike) with `ξ = V τ`; the roll rate has
//! the variance `σ_p² = σ_w² (0.1 π²/b) (π/(4 b L_w²))^(1/3)`, independent of `V`.
//! Sign of the rotary gusts (the standard leaves it to the user's definition): `p_g, q_g,
//! r_g` are the angular velocity of the air mass, `q_g = −∂w_g/∂x = −ẇ_g/V`,
//! `r_g = +∂v_g/∂x = v̇_g/V` (frozen turbulence, the aircraft flying along x), so the
//! air-relative body rate is `ω − ω_g` just as the air-relative velocity is `v − w`.
//!
//! Scale lengths and intensities ([`DrydenScales::mil_f_8785c`]), `h` in feet:
//!
//! - low altitude, `h ≤ 1000 ft`: `L_w = h`, `L_u = L_v = h / (0.177 + 0.000823 h)^1.2`;
//!   `σ_w = 0.1 W₂₀`, `σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4`, with the wind speed at
//!   20 ft `W₂₀` = 15 kt (light), 30 kt (moderate), 45 kt (severe); `h` is floored at
//!   10 ft (the standard does not define turbulence on the ground, where `L_w → 0`);
//! - medium/high altitude, `h ≥ 2000 ft`: `L_u = L_v = L_w = 1750 ft`,
//!   `σ_u = σ_v = σ_w` from MIL-F-8785C Figure 7 (rms intensity against altitude for the
//!   probabilities of exceedance 10⁻² light, 10⁻³ moderate, 10⁻⁵ severe; tabulated at
//!   500 … 80 000 ft, linear in between, held beyond);
//! - in between, both `σ` and `L` are linear in `h` between their values at 1000 ft and at
//!   2000 ft.
//!
//! Discretization (fixed step `dt`, airspeed `V` held over the step): every channel is
//! written in states normalized to unit stationary variance, whose stationary
//! distribution does not depend on `V`, `σ` or `L`, so a change of airspeed or altitude
//! between steps changes the dynamics without a transient. With `θ = V dt / L`:
//!
//! - u (and p, with `θ_p = dt πV/(4b)`): `z ← e^(−θ) z + √(1 − e^(−2θ)) n`,
//!   `u = σ_u z` — the exact discrete equivalent (an AR(1) process with the same variance
//!   and the same autocorrelation `e^(−θ k)` at every lag `k dt`);
//! - v and w: the realization `1/(1 + τ s)` twice in cascade, normalized, gives
//!   `z ← e^(−θ) [[1, 0], [√2 θ, 1]] z + G n`, `v = σ_v (√(3/2) z₁ + (1 − √3)/2 z₂)`,
//!   stationary covariance `P = [[1, 1/√2], [1/√2, 1]]`. The noise covariance is exact,
//!   `Q = P − Φ P Φᵀ = [[P₁, P₂/√2], [P₂/√2, P₃]]` with the regularized incomplete gamma
//!   functions `P_k = P(k, 2θ) = 1 − e^(−2θ) Σ_{j<k} (2θ)^j/j!` (evaluated by their series
//!   for small `θ`, where the closed form cancels), and `G` its Cholesky factor; the output
//!   then has the Dryden variance and autocorrelation at every lag;
//! - q and r: `(s/V)/(1 + τ s) = (1/(Vτ)) (1 − 1/(1 + τ s))`, so `q_g = −(π/(4b)) (w_g −
//!   w̄_g)` with `w̄_g` the first-order low-pass of `w_g` (`τ_q = 4b/(πV)`), and
//!   `r_g = (π/(3b)) (v_g − v̄_g)` (`τ_r = 3b/(πV)`); the low-passes are discretized
//!   exactly for an input linear between samples (first-order hold):
//!   `ȳ ← E ȳ + (1 − E) x_k + (x_{k+1} − x_k)(1 − (1 − E)/h)`, `h = dt/τ`, `E = e^(−h)`.
//!
//! The initial state is drawn from the stationary distribution, so the statistics hold
//! from the first step. Every step draws exactly six normals (u, v, v, w, w, p) from the
//! turbulence's own [`Pcg32`] stream, whatever the parameters, so one seed gives one
//! sequence.
//!
//! Robustness: the airspeed is floored at [`DrydenParams::min_airspeed_mps`] (a
//! non-finite airspeed counts as the floor), so `V → 0` gives slowly varying — never
//! NaN — turbulence; a step of `θ > 350` (e.g. a huge `dt`) draws a fresh state from the
//! stationary distribution; `dt ≤ 0` or non-finite leaves the state unchanged. A
//! non-positive or non-finite wingspan switches the rotary gusts off.
//!
//! Turbulence axes: `u_g` along the horizontal mean wind (steady plus shear at the current
//! altitude; north when that is below [`CALM_WIND_MPS`], or the heading set in
//! [`DrydenParams::calm_heading_rad`]), `v_g` horizontal to its right, `w_g` down — the
//! standard's low-altitude axes. At medium and high altitude, where MIL-F-8785C uses body
//! axes, the intensities and scales of the three components are equal and only the
//! longitudinal/lateral spectrum shapes differ, so the wind axes are kept there too.
use crate::quaternion::Quaternion;
use crate::random::{stream, Pcg32};
use core::f64::consts::{FRAC_1_SQRT_2, PI, SQRT_2};
use libm::{atan2, cbrt, cos, exp, expm1, log, pow, sin, sqrt};
use nalgebra::Vector3;

/// One foot \[m\].
pub const FOOT_M: f64 = 0.3048;
/// One knot [m/s].
pub const KNOT_MPS: f64 = 1852.0 / 3600.0;
/// MIL-F-8785C's reference height for the wind speed W₂₀, 20 ft \[m\].
pub const W20_HEIGHT_M: f64 = 20.0 * FOOT_M;
/// Roughness length of the logarithmic shear for flight phase category C, 0.15 ft \[m\].
pub const ROUGHNESS_CATEGORY_C_M: f64 = 0.15 * FOOT_M;
/// Roughness length of the logarithmic shear for the other flight phases, 2.0 ft \[m\].
pub const ROUGHNESS_OTHER_PHASES_M: f64 = 2.0 * FOOT_M;
/// Horizontal mean wind below which the turbulence axes use the calm heading [m/s].
pub const CALM_WIND_MPS: f64 = 0.1;
/// Default airspeed floor of the Dryden filters [m/s].
pub const DEFAULT_MIN_AIRSPEED_MPS: f64 = 1.0;
/// Stream id of the turbulence's noise within a scenario seed (see [`crate::random`]).
pub const TURBULENCE_STREAM_ID: u64 = 0x7475_7262_756c_656e; // "turbulen"
/// How many discrete gusts a [`WindField`] holds.
pub const MAX_GUSTS: usize = 4;

/// Beyond this `θ = V dt / L` a step forgets its state (`e^(−θ)` < 1e-150).
const THETA_DECORRELATED: f64 = 350.0;
/// `√(3/2)`, the first output weight of the v and w channels.
const V_WEIGHT_1: f64 = 1.224_744_871_391_589;
/// `(1 − √3)/2`, the second output weight of the v and w channels.
const V_WEIGHT_2: f64 = -0.366_025_403_784_438_6;

/// `x` if finite, else `fallback`.
#[inline]
fn finite_or(x: f64, fallback: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        fallback
    }
}

/// A vector with non-finite components replaced by zero.
#[inline]
fn finite_vector(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        finite_or(v.x, 0.0),
        finite_or(v.y, 0.0),
        finite_or(v.z, 0.0),
    )
}

// ---------------------------------------------------------------------------------------
// Shear
// ---------------------------------------------------------------------------------------

/// How the wind speed varies with height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShearLaw {
    /// `(h/h_ref)^p`.
    PowerLaw {
        /// The exponent `p` [-] (about 1/7 over open terrain).
        exponent: f64,
    },
    /// `ln(h/z₀)/ln(h_ref/z₀)` (MIL-F-8785C).
    Logarithmic {
        /// The roughness length `z₀` \[m\] ([`ROUGHNESS_CATEGORY_C_M`],
        /// [`ROUGHNESS_OTHER_PHASES_M`]).
        roughness_length_m: f64,
    },
}

/// A wind whose speed varies with height and whose direction does not.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindShear {
    /// The wind at the reference height, NED [m/s] (normally horizontal).
    pub reference_wind_ned_mps: Vector3<f64>,
    /// The reference height `h_ref` \[m\].
    pub reference_altitude_m: f64,
    /// The profile.
    pub law: ShearLaw,
}

impl WindShear {
    /// MIL-F-8785C's logarithmic profile through the wind `w20_ned_mps` at 20 ft, with the
    /// roughness of flight phase category C (`true`) or of the other phases.
    pub fn mil_f_8785c(w20_ned_mps: Vector3<f64>, category_c: bool) -> Self {
        Self {
            reference_wind_ned_mps: w20_ned_mps,
            reference_altitude_m: W20_HEIGHT_M,
            law: ShearLaw::Logarithmic {
                roughness_length_m: if category_c {
                    ROUGHNESS_CATEGORY_C_M
                } else {
                    ROUGHNESS_OTHER_PHASES_M
                },
            },
        }
    }

    /// The ratio `|w(h)| / |w(h_ref)|` at height `altitude_m` \[m\] (module header); `0` at
    /// and below the ground (or `z₀`) and for invalid parameters.
    pub fn factor(&self, altitude_m: f64) -> f64 {
        let h = altitude_m;
        let h_ref = self.reference_altitude_m;
        if !(h > 0.0 && h.is_finite() && h_ref > 0.0 && h_ref.is_finite()) {
            return 0.0;
        }
        let f = match self.law {
            ShearLaw::PowerLaw { exponent } => pow(h / h_ref, exponent),
            ShearLaw::Logarithmic { roughness_length_m } => {
                let z0 = roughness_length_m;
                if !(z0 > 0.0 && h > z0 && h_ref > z0) {
                    return 0.0;
                }
                log(h / z0) / log(h_ref / z0)
            }
        };
        finite_or(f, 0.0)
    }

    /// The shear wind at height `altitude_m`, NED [m/s].
    pub fn wind_ned_mps(&self, altitude_m: f64) -> Vector3<f64> {
        finite_vector(&self.reference_wind_ned_mps) * self.factor(altitude_m)
    }
}

// ---------------------------------------------------------------------------------------
// Discrete gust
// ---------------------------------------------------------------------------------------

/// The profile of a discrete gust (module header).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum GustShape {
    /// Up to the amplitude over `d_m` and back to zero over the next `d_m`.
    #[default]
    FullCosine,
    /// Up to the amplitude over `d_m`, then held (MIL-F-8785C).
    RampAndHold,
}

/// What the gust's progress is measured in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GustExtent {
    /// Distance flown through the air: the gradient length `d_m` \[m\].
    Length {
        /// Distance from the gust's start to its peak \[m\].
        gradient_length_m: f64,
    },
    /// Time: the rise time `t_m` \[s\].
    Duration {
        /// Time from the gust's start to its peak \[s\].
        rise_time_s: f64,
    },
}

/// A discrete 1-cosine gust (module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteGust {
    /// When the gust starts \[s\].
    pub start_time_s: f64,
    /// Its gradient length or rise time.
    pub extent: GustExtent,
    /// The peak gust velocity, NED [m/s].
    pub amplitude_ned_mps: Vector3<f64>,
    /// Its profile.
    pub shape: GustShape,
}

impl DiscreteGust {
    /// The profile `½ (1 − cos(π s))` at the progress `s = x/d_m` [-]: `0` for `s ≤ 0`, `1`
    /// at `s = 1`; for `s ≥ 2` (full cosine) `0`, for `s ≥ 1` (ramp-and-hold) `1`.
    pub fn profile(shape: GustShape, progress: f64) -> f64 {
        let s = progress;
        if s.is_nan() || s <= 0.0 {
            return 0.0; // also NaN
        }
        let end = match shape {
            GustShape::FullCosine => 2.0,
            GustShape::RampAndHold => 1.0,
        };
        if s >= end {
            return match shape {
                GustShape::FullCosine => 0.0,
                GustShape::RampAndHold => 1.0,
            };
        }
        0.5 * (1.0 - cos(PI * s))
    }

    /// The progress `x/d_m` at time `time_s` \[s\] after flying `distance_m` \[m\] through the
    /// air since the start time (only the form the extent names is used); `0` before the
    /// start and for a non-positive or non-finite extent.
    pub fn progress(&self, time_s: f64, distance_m: f64) -> f64 {
        let p = match self.extent {
            GustExtent::Length { gradient_length_m } => {
                if gradient_length_m.is_nan()
                    || gradient_length_m <= 0.0
                    || time_s < self.start_time_s
                {
                    return 0.0;
                }
                distance_m / gradient_length_m
            }
            GustExtent::Duration { rise_time_s } => {
                if rise_time_s.is_nan() || rise_time_s <= 0.0 {
                    return 0.0;
                }
                (time_s - self.start_time_s) / rise_time_s
            }
        };
        finite_or(p, 0.0).max(0.0)
    }

    /// The gust velocity, NED [m/s], at time `time_s` \[s\] after `distance_m` \[m\] flown
    /// through the air since the start.
    pub fn wind_ned_mps(&self, time_s: f64, distance_m: f64) -> Vector3<f64> {
        finite_vector(&self.amplitude_ned_mps)
            * Self::profile(self.shape, self.progress(time_s, distance_m))
    }
}

// ---------------------------------------------------------------------------------------
// Dryden turbulence
// ---------------------------------------------------------------------------------------

/// Turbulence levels of MIL-F-8785C.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TurbulenceSeverity {
    /// W₂₀ = 15 kt; probability of exceedance 10⁻² at medium/high altitude.
    Light,
    /// W₂₀ = 30 kt; 10⁻³.
    Moderate,
    /// W₂₀ = 45 kt; 10⁻⁵.
    Severe,
}

impl TurbulenceSeverity {
    /// The wind speed at 20 ft that sets the low-altitude intensity [m/s].
    pub fn w20_mps(self) -> f64 {
        KNOT_MPS
            * match self {
                Self::Light => 15.0,
                Self::Moderate => 30.0,
                Self::Severe => 45.0,
            }
    }

    /// The medium/high-altitude rms intensity at `altitude_ft` [ft/s] (MIL-F-8785C
    /// Figure 7), linear between the tabulated altitudes and held beyond them.
    pub fn high_altitude_sigma_ftps(self, altitude_ft: f64) -> f64 {
        let row = match self {
            Self::Light => &HIGH_ALTITUDE_SIGMA_FTPS[0],
            Self::Moderate => &HIGH_ALTITUDE_SIGMA_FTPS[1],
            Self::Severe => &HIGH_ALTITUDE_SIGMA_FTPS[2],
        };
        interpolate(&HIGH_ALTITUDE_FT, row, altitude_ft)
    }
}

/// Altitudes of MIL-F-8785C Figure 7 [ft].
const HIGH_ALTITUDE_FT: [f64; 12] = [
    500.0, 1750.0, 3750.0, 7500.0, 15_000.0, 25_000.0, 35_000.0, 45_000.0, 55_000.0, 65_000.0,
    75_000.0, 80_000.0,
];
/// RMS turbulence intensity of MIL-F-8785C Figure 7 [ft/s], for the probabilities of
/// exceedance 10⁻² (light), 10⁻³ (moderate), 10⁻⁵ (severe).
const HIGH_ALTITUDE_SIGMA_FTPS: [[f64; 12]; 3] = [
    [6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0],
    [8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0],
    [
        15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1,
    ],
];

/// Piecewise-linear interpolation of `ys` over the increasing `xs`, held beyond the ends
/// (NaN maps to the first value).
fn interpolate<const N: usize>(xs: &[f64; N], ys: &[f64; N], x: f64) -> f64 {
    if N == 0 {
        return 0.0;
    }
    if x.is_nan() || x <= xs[0] {
        return ys[0];
    }
    for i in 1..N {
        if x <= xs[i] {
            let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
            return ys[i - 1] + t * (ys[i] - ys[i - 1]);
        }
    }
    ys[N - 1]
}

/// Intensities and scale lengths of the three linear turbulence components.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrydenScales {
    /// RMS intensities `(σ_u, σ_v, σ_w)` [m/s].
    pub sigma_mps: Vector3<f64>,
    /// Scale lengths `(L_u, L_v, L_w)` \[m\].
    pub length_m: Vector3<f64>,
}

impl DrydenScales {
    /// MIL-F-8785C scales at height `altitude_m` \[m\] above the ground (module header).
    pub fn mil_f_8785c(altitude_m: f64, severity: TurbulenceSeverity) -> Self {
        let h_ft = finite_or(altitude_m / FOOT_M, 0.0).max(10.0);
        if h_ft <= 1000.0 {
            Self::low_altitude(h_ft, severity)
        } else if h_ft >= 2000.0 {
            Self::high_altitude(h_ft, severity)
        } else {
            let lo = Self::low_altitude(1000.0, severity);
            let hi = Self::high_altitude(2000.0, severity);
            let t = (h_ft - 1000.0) / 1000.0;
            Self {
                sigma_mps: lo.sigma_mps + (hi.sigma_mps - lo.sigma_mps) * t,
                length_m: lo.length_m + (hi.length_m - lo.length_m) * t,
            }
        }
    }

    fn low_altitude(h_ft: f64, severity: TurbulenceSeverity) -> Self {
        let k = 0.177 + 0.000_823 * h_ft;
        let sigma_w = 0.1 * severity.w20_mps();
        // k^−0.4 and k^−1.2 from one logarithm (k ≥ 0.177): within a few ulps of `pow`,
        // at a third of its cost, once per plant step.
        let ln_k = log(k);
        let sigma_uv = sigma_w * exp(-0.4 * ln_k);
        let l_uv = h_ft * exp(-1.2 * ln_k) * FOOT_M;
        Self {
            sigma_mps: Vector3::new(sigma_uv, sigma_uv, sigma_w),
            length_m: Vector3::new(l_uv, l_uv, h_ft * FOOT_M),
        }
    }

    fn high_altitude(h_ft: f64, severity: TurbulenceSeverity) -> Self {
        let sigma = severity.high_altitude_sigma_ftps(h_ft) * FOOT_M;
        let l = 1750.0 * FOOT_M;
        Self {
            sigma_mps: Vector3::new(sigma, sigma, sigma),
            length_m: Vector3::new(l, l, l),
        }
    }
}

/// Where the turbulence's intensities and scale lengths come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TurbulenceIntensity {
    /// MIL-F-8785C at the current altitude.
    Mil8785c(TurbulenceSeverity),
    /// The same scales at every altitude.
    Fixed(DrydenScales),
}

impl TurbulenceIntensity {
    /// The scales at height `altitude_m` \[m\].
    pub fn scales(&self, altitude_m: f64) -> DrydenScales {
        match self {
            Self::Mil8785c(s) => DrydenScales::mil_f_8785c(altitude_m, *s),
            Self::Fixed(s) => *s,
        }
    }
}

/// Parameters of the Dryden turbulence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrydenParams {
    /// Intensities and scale lengths.
    pub intensity: TurbulenceIntensity,
    /// Wingspan `b` for the rotary gusts \[m\]; `0` switches them off.
    pub wingspan_m: f64,
    /// Airspeed floor of the filters [m/s] (invalid values: [`DEFAULT_MIN_AIRSPEED_MPS`]).
    pub min_airspeed_mps: f64,
    /// Azimuth of the `u_g` axis when the mean wind is calm \[rad\] (0 = north).
    pub calm_heading_rad: f64,
}

impl DrydenParams {
    /// MIL-F-8785C turbulence of `severity` for an aircraft of span `wingspan_m` \[m\], with
    /// the default airspeed floor and a north calm heading.
    pub fn mil_f_8785c(severity: TurbulenceSeverity, wingspan_m: f64) -> Self {
        Self {
            intensity: TurbulenceIntensity::Mil8785c(severity),
            wingspan_m,
            min_airspeed_mps: DEFAULT_MIN_AIRSPEED_MPS,
            calm_heading_rad: 0.0,
        }
    }
}

/// The regularized lower incomplete gamma function `P(k, x)` for `k = 1, 2, 3`
/// (`1 − e^(−x) Σ_{j<k} x^j/j!`), by its series `e^(−x) Σ_{j≥k} x^j/j!` for `x < 1`,
/// where the closed form cancels. `0` for `x ≤ 0` or NaN, `1` for large `x`.
fn lower_gamma_p(k: u32, x: f64) -> f64 {
    match exp_within_gamma_range(x) {
        Ok(e) => lower_gamma_p_given_exp(k, x, e),
        Err(p) => p,
    }
}

/// `[P(1, x), P(2, x), P(3, x)]` of [`lower_gamma_p`], bit for bit, with one exponential.
fn lower_gamma_p_123(x: f64) -> [f64; 3] {
    match exp_within_gamma_range(x) {
        Ok(e) => [1, 2, 3].map(|k| lower_gamma_p_given_exp(k, x, e)),
        Err(p) => [p; 3],
    }
}

/// `e^(−x)` where [`lower_gamma_p`] evaluates `P(k, x)`, else `Err` of the value it takes
/// for every `k` there: `0` for `x ≤ 0` or NaN, `1` beyond `2 θ_decorrelated`.
fn exp_within_gamma_range(x: f64) -> Result<f64, f64> {
    if x.is_nan() || x <= 0.0 {
        Err(0.0)
    } else if x > 2.0 * THETA_DECORRELATED {
        Err(1.0)
    } else {
        Ok(exp(-x))
    }
}

/// `P(k, x)` for `0 < x ≤ 2 θ_decorrelated` and `e = e^(−x)`.
fn lower_gamma_p_given_exp(k: u32, x: f64, e: f64) -> f64 {
    /// 2⁻⁵⁴: a term below `sum · QUARTER_ULP` is under half an ulp of the sum.
    const QUARTER_ULP: f64 = 1.0 / 18_014_398_509_481_984.0;
    if x < 1.0 {
        // x^k/k! · (1 + x/(k+1) + x²/((k+1)(k+2)) + …); 30 terms reach 1e-32 at x = 1.
        // The terms fall, so once one is below `sum · 2⁻⁵⁴` (under half an ulp of the
        // sum) none of the rest changes the rounded sum: stopping there gives the 30-term
        // result bit for bit (a handful of terms at the θ of a 1 kHz step).
        let mut term = 1.0;
        for j in 1..=k {
            term *= x / f64::from(j);
        }
        let mut sum = 0.0;
        let mut j = k;
        for _ in 0..30 {
            sum += term;
            j += 1;
            term *= x / f64::from(j);
            if term < sum * QUARTER_ULP {
                break;
            }
        }
        e * sum
    } else {
        let poly = match k {
            1 => 1.0,
            2 => 1.0 + x,
            _ => 1.0 + x + 0.5 * x * x,
        };
        (1.0 - e * poly).clamp(0.0, 1.0)
    }
}

/// The first-order low-pass `1/(1 + τ s)` over a step of `h = dt/τ` for an input going
/// linearly from `x0` to `x1` (module header).
fn low_pass_foh(y: f64, x0: f64, x1: f64, h: f64) -> f64 {
    if h.is_nan() || h <= 0.0 {
        return y;
    }
    if h > THETA_DECORRELATED {
        return x1;
    }
    let e = exp(-h);
    let g = -expm1(-h) / h; // (1 − E)/h, → 1 as h → 0
    e * y + (1.0 - e) * x0 + (x1 - x0) * (1.0 - g)
}

/// Dryden turbulence: parameters, filter state and noise stream (module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrydenTurbulence {
    /// The parameters (may be changed between steps).
    pub params: DrydenParams,
    rng: Pcg32,
    z_u: f64,
    z_v: [f64; 2],
    z_w: [f64; 2],
    z_p: f64,
    v_low_mps: f64,
    w_low_mps: f64,
    primed: bool,
    scales: DrydenScales,
    velocity_mps: Vector3<f64>,
    rates_radps: Vector3<f64>,
}

/// A pair with the stationary covariance `[[1, 1/√2], [1/√2, 1]]` from two standard normals.
fn stationary_pair(n1: f64, n2: f64) -> [f64; 2] {
    [n1, FRAC_1_SQRT_2 * (n1 + n2)]
}

impl DrydenTurbulence {
    /// Turbulence with its noise from stream [`TURBULENCE_STREAM_ID`] of the scenario
    /// `seed`, its state drawn from the stationary distribution. The velocities read zero
    /// until the first [`Self::step`].
    pub fn new(params: DrydenParams, seed: u64) -> Self {
        Self::with_rng(params, stream(seed, TURBULENCE_STREAM_ID))
    }

    /// Turbulence driven by the generator `rng`.
    pub fn with_rng(params: DrydenParams, mut rng: Pcg32) -> Self {
        let z_u = rng.normal();
        let z_v = stationary_pair(rng.normal(), rng.normal());
        let z_w = stationary_pair(rng.normal(), rng.normal());
        let z_p = rng.normal();
        Self {
            params,
            rng,
            z_u,
            z_v,
            z_w,
            z_p,
            v_low_mps: 0.0,
            w_low_mps: 0.0,
            primed: false,
            scales: DrydenScales {
                sigma_mps: Vector3::zeros(),
                length_m: Vector3::zeros(),
            },
            velocity_mps: Vector3::zeros(),
            rates_radps: Vector3::zeros(),
        }
    }

    /// The airspeed the filters use: `airspeed_mps` floored (module header) [m/s].
    pub fn filter_airspeed_mps(&self, airspeed_mps: f64) -> f64 {
        let floor = self.params.min_airspeed_mps;
        let floor = if floor > 0.0 && floor.is_finite() {
            floor
        } else {
            DEFAULT_MIN_AIRSPEED_MPS
        };
        finite_or(airspeed_mps, floor).max(floor)
    }

    /// Advances the turbulence by `dt_s` \[s\] at height `altitude_m` \[m\] and airspeed
    /// `airspeed_mps` [m/s] (module header). `dt_s ≤ 0` or non-finite: no change.
    pub fn step(&mut self, dt_s: f64, altitude_m: f64, airspeed_mps: f64) {
        if dt_s.is_nan() || dt_s <= 0.0 {
            return; // also NaN
        }
        let v = self.filter_airspeed_mps(airspeed_mps);
        let raw = self.params.intensity.scales(finite_or(altitude_m, 0.0));
        let sigma = Vector3::new(
            finite_or(raw.sigma_mps.x, 0.0).max(0.0),
            finite_or(raw.sigma_mps.y, 0.0).max(0.0),
            finite_or(raw.sigma_mps.z, 0.0).max(0.0),
        );
        let length = Vector3::new(
            finite_or(raw.length_m.x, 1e-3).clamp(1e-3, 1e9),
            finite_or(raw.length_m.y, 1e-3).clamp(1e-3, 1e9),
            finite_or(raw.length_m.z, 1e-3).clamp(1e-3, 1e9),
        );
        self.scales = DrydenScales {
            sigma_mps: sigma,
            length_m: length,
        };

        // Six draws every step, in a fixed order.
        let n_u = self.rng.normal();
        let n_v = [self.rng.normal(), self.rng.normal()];
        let n_w = [self.rng.normal(), self.rng.normal()];
        let n_p = self.rng.normal();

        self.z_u = first_order_step(self.z_u, v * dt_s / length.x, n_u);
        self.z_v = second_order_step(self.z_v, v * dt_s / length.y, n_v);
        self.z_w = second_order_step(self.z_w, v * dt_s / length.z, n_w);

        let u = sigma.x * self.z_u;
        let vv = sigma.y * (V_WEIGHT_1 * self.z_v[0] + V_WEIGHT_2 * self.z_v[1]);
        let w = sigma.z * (V_WEIGHT_1 * self.z_w[0] + V_WEIGHT_2 * self.z_w[1]);

        let b = self.params.wingspan_m;
        let rates = if b > 0.0 && b.is_finite() {
            // Roll: first order, τ_p = 4b/(πV).
            self.z_p = first_order_step(self.z_p, dt_s * PI * v / (4.0 * b), n_p);
            let sigma_p =
                sigma.z * sqrt(0.1 * PI * PI / b * cbrt(PI / (4.0 * b * length.z * length.z)));
            // Pitch and yaw: high-passes of w and v (first-order-hold low-passes).
            let (v_prev, w_prev) = if self.primed {
                (self.velocity_mps.y, self.velocity_mps.z)
            } else {
                self.v_low_mps = vv;
                self.w_low_mps = w;
                (vv, w)
            };
            self.w_low_mps = low_pass_foh(self.w_low_mps, w_prev, w, dt_s * PI * v / (4.0 * b));
            self.v_low_mps = low_pass_foh(self.v_low_mps, v_prev, vv, dt_s * PI * v / (3.0 * b));
            Vector3::new(
                sigma_p * self.z_p,
                -PI / (4.0 * b) * (w - self.w_low_mps),
                PI / (3.0 * b) * (vv - self.v_low_mps),
            )
        } else {
            Vector3::zeros()
        };
        self.primed = true;
        self.velocity_mps = finite_vector(&Vector3::new(u, vv, w));
        self.rates_radps = finite_vector(&rates);
    }

    /// The turbulence velocity `(u_g, v_g, w_g)` in the turbulence axes [m/s].
    pub fn velocity_mps(&self) -> Vector3<f64> {
        self.velocity_mps
    }

    /// The rotary gusts `(p_g, q_g, r_g)` in the turbulence axes [rad/s] (the air mass's
    /// angular velocity; module header).
    pub fn rates_radps(&self) -> Vector3<f64> {
        self.rates_radps
    }

    /// The scales used by the last step.
    pub fn scales(&self) -> DrydenScales {
        self.scales
    }
}

/// One step of a normalized first-order channel: `z ← e^(−θ) z + √(1 − e^(−2θ)) n`.
fn first_order_step(z: f64, theta: f64, n: f64) -> f64 {
    if theta.is_nan() || theta <= 0.0 {
        return z;
    }
    if theta > THETA_DECORRELATED {
        return n;
    }
    exp(-theta) * z + sqrt(lower_gamma_p(1, 2.0 * theta)) * n
}

/// One step of a normalized second-order (v, w) channel (module header).
fn second_order_step(z: [f64; 2], theta: f64, n: [f64; 2]) -> [f64; 2] {
    if theta.is_nan() || theta <= 0.0 {
        return z;
    }
    if theta > THETA_DECORRELATED {
        return stationary_pair(n[0], n[1]);
    }
    let e = exp(-theta);
    let x = 2.0 * theta;
    let [q11, q12, q22] = lower_gamma_p_123(x);
    let q12 = q12 * FRAC_1_SQRT_2;
    let g11 = sqrt(q11);
    let g21 = if g11 > 0.0 { q12 / g11 } else { 0.0 };
    let g22 = sqrt((q22 - g21 * g21).max(0.0));
    [
        e * z[0] + g11 * n[0],
        e * (SQRT_2 * theta * z[0] + z[1]) + g21 * n[0] + g22 * n[1],
    ]
}

// ---------------------------------------------------------------------------------------
// The combined field
// ---------------------------------------------------------------------------------------

/// Steady wind, shear, gusts and turbulence, summed (module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindField {
    /// The steady wind, NED [m/s].
    pub steady_ned_mps: Vector3<f64>,
    /// The altitude shear, added to the steady wind.
    pub shear: Option<WindShear>,
    /// Discrete gusts.
    pub gusts: [Option<DiscreteGust>; MAX_GUSTS],
    /// Continuous turbulence.
    pub turbulence: Option<DrydenTurbulence>,
    gust_distance_m: [f64; MAX_GUSTS],
    turbulence_heading_rad: f64,
    turbulence_ned_mps: Vector3<f64>,
    wind_ned_mps: Vector3<f64>,
}

impl Default for WindField {
    fn default() -> Self {
        Self::calm()
    }
}

impl WindField {
    /// No wind at all.
    pub const fn calm() -> Self {
        Self::steady(Vector3::new(0.0, 0.0, 0.0))
    }

    /// A steady wind `wind_ned_mps` [m/s] and nothing else.
    pub const fn steady(wind_ned_mps: Vector3<f64>) -> Self {
        Self {
            steady_ned_mps: wind_ned_mps,
            shear: None,
            gusts: [None; MAX_GUSTS],
            turbulence: None,
            gust_distance_m: [0.0; MAX_GUSTS],
            turbulence_heading_rad: 0.0,
            turbulence_ned_mps: Vector3::new(0.0, 0.0, 0.0),
            wind_ned_mps,
        }
    }

    /// This field with the shear `shear`.
    pub fn with_shear(mut self, shear: WindShear) -> Self {
        self.shear = Some(shear);
        self
    }

    /// This field with the turbulence `turbulence`.
    pub fn with_turbulence(mut self, turbulence: DrydenTurbulence) -> Self {
        self.turbulence = Some(turbulence);
        self
    }

    /// Puts `gust` in the first free slot and returns the slot, or gives the gust back
    /// when all [`MAX_GUSTS`] slots are taken.
    pub fn add_gust(&mut self, gust: DiscreteGust) -> Result<usize, DiscreteGust> {
        for (i, slot) in self.gusts.iter_mut().enumerate() {
            if slot.is_none() {
                *slot = Some(gust);
                self.gust_distance_m[i] = 0.0;
                return Ok(i);
            }
        }
        Err(gust)
    }

    /// The mean wind (steady plus shear) at height `altitude_m` \[m\], NED [m/s].
    pub fn mean_wind_ned_mps(&self, altitude_m: f64) -> Vector3<f64> {
        let shear = self
            .shear
            .map_or(Vector3::zeros(), |s| s.wind_ned_mps(altitude_m));
        finite_vector(&self.steady_ned_mps) + shear
    }

    /// Advances the field over the step ending at `time_s` \[s\] of length `dt_s` \[s\], at the
    /// position `pos_ned_m` \[m\], height `altitude_m` \[m\] and airspeed `airspeed_mps` [m/s],
    /// and evaluates the wind at `time_s`. The turbulence and the gusts' flown distance
    /// advance only for a positive finite `dt_s`; the mean wind and duration gusts are
    /// re-evaluated in any case (so a zero step evaluates the field without advancing it).
    /// Position enters the present components only through the height; `pos_ned_m` is
    /// taken so that spatially varying components can join without changing callers.
    pub fn step(
        &mut self,
        dt_s: f64,
        time_s: f64,
        pos_ned_m: &Vector3<f64>,
        altitude_m: f64,
        airspeed_mps: f64,
    ) {
        let _ = pos_ned_m;
        let advance = dt_s > 0.0 && dt_s.is_finite();
        let mean = self.mean_wind_ned_mps(altitude_m);

        let speed = finite_or(airspeed_mps, 0.0).max(0.0);
        let mut gusts = Vector3::zeros();
        for (slot, distance) in self.gusts.iter().zip(self.gust_distance_m.iter_mut()) {
            if let Some(g) = slot {
                if advance {
                    let inside = (time_s - g.start_time_s).clamp(0.0, dt_s);
                    *distance = finite_or(*distance + speed * finite_or(inside, 0.0), 0.0);
                }
                gusts += g.wind_ned_mps(time_s, *distance);
            }
        }

        let turbulence = match self.turbulence.as_mut() {
            Some(t) => {
                if advance {
                    t.step(dt_s, altitude_m, airspeed_mps);
                }
                let horizontal = sqrt(mean.x * mean.x + mean.y * mean.y);
                self.turbulence_heading_rad = if horizontal > CALM_WIND_MPS {
                    atan2(mean.y, mean.x)
                } else {
                    finite_or(t.params.calm_heading_rad, 0.0)
                };
                rotate_about_down(&t.velocity_mps(), self.turbulence_heading_rad)
            }
            None => Vector3::zeros(),
        };
        self.turbulence_ned_mps = turbulence;
        self.wind_ned_mps = finite_vector(&(mean + gusts + turbulence));
    }

    /// The wind of the last [`Self::step`], NED [m/s].
    pub fn wind_ned_mps(&self) -> Vector3<f64> {
        self.wind_ned_mps
    }

    /// The turbulence part of the last step's wind, NED [m/s].
    pub fn turbulence_ned_mps(&self) -> Vector3<f64> {
        self.turbulence_ned_mps
    }

    /// The rotary gusts of the last step as an NED angular velocity [rad/s] (zero without
    /// turbulence or wingspan).
    pub fn turbulence_rates_ned_radps(&self) -> Vector3<f64> {
        self.turbulence.map_or(Vector3::zeros(), |t| {
            rotate_about_down(&t.rates_radps(), self.turbulence_heading_rad)
        })
    }

    /// The rotary gusts of the last step in the body axes of attitude `q_nb` [rad/s]: the
    /// air-relative body rate is `ω_b − this`.
    pub fn turbulence_rates_b_radps(&self, q_nb: &Quaternion) -> Vector3<f64> {
        finite_vector(&q_nb.inverse_rotate(&self.turbulence_rates_ned_radps()))
    }
}

/// Turbulence axes (x at azimuth `heading_rad`, y to its right, z down) to NED.
fn rotate_about_down(v: &Vector3<f64>, heading_rad: f64) -> Vector3<f64> {
    let (s, c) = (sin(heading_rad), cos(heading_rad));
    Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;

    #[test]
    fn power_law_shear_is_the_reference_at_the_reference_height_and_a_power_elsewhere() {
        let shear = WindShear {
            reference_wind_ned_mps: Vector3::new(6.0, -8.0, 0.0),
            reference_altitude_m: 10.0,
            law: ShearLaw::PowerLaw {
                exponent: 1.0 / 7.0,
            },
        };
        assert_eq!(shear.factor(10.0), 1.0);
        assert_eq!(shear.wind_ned_mps(10.0), Vector3::new(6.0, -8.0, 0.0));
        for h in [0.01, 1.0, 3.0, 10.0, 25.0, 120.0, 2_000.0] {
            let f = shear.factor(h);
            // f⁷ = h / h_ref, checked without the pow the model uses.
            let f7 = f * f * f * f * f * f * f;
            assert!((f7 / (h / 10.0) - 1.0).abs() < 1e-12, "h {h}: f {f}");
            let w = shear.wind_ned_mps(h);
            assert!((w.norm() - 10.0 * f).abs() < 1e-12);
            assert!((w.normalize() - Vector3::new(0.6, -0.8, 0.0)).norm() < 1e-12);
        }
        let square_root = WindShear {
            law: ShearLaw::PowerLaw { exponent: 0.5 },
            ..shear
        };
        assert!((square_root.factor(40.0) - 2.0).abs() < 1e-15);
        for h in [0.0, -1.0, -1e9, f64::NAN, f64::NEG_INFINITY] {
            assert_eq!(shear.factor(h), 0.0, "h {h}");
            assert_eq!(shear.wind_ned_mps(h), Vector3::zeros());
        }
    }

    #[test]
    fn log_law_shear_follows_mil_f_8785c() {
        let w20 = Vector3::new(0.0, 7.0, 0.0);
        for (category_c, z0) in [
            (true, ROUGHNESS_CATEGORY_C_M),
            (false, ROUGHNESS_OTHER_PHASES_M),
        ] {
            let shear = WindShear::mil_f_8785c(w20, category_c);
            assert_eq!(shear.factor(W20_HEIGHT_M), 1.0);
            // ln(h/z₀) = 2 ln(h_ref/z₀) at h = h_ref²/z₀: twice the reference wind.
            let h2 = W20_HEIGHT_M * W20_HEIGHT_M / z0;
            assert!((shear.factor(h2) - 2.0).abs() < 1e-12);
            // Zero at z₀ and below (the ground included), growing above it.
            assert_eq!(shear.factor(z0), 0.0);
            assert_eq!(shear.factor(0.5 * z0), 0.0);
            assert_eq!(shear.factor(0.0), 0.0);
            assert_eq!(shear.factor(-3.0), 0.0);
            let mut last = 0.0;
            for i in 1..200 {
                let f = shear.factor(z0 + 0.5 * i as f64);
                assert!(f > last);
                last = f;
            }
        }
        // Invalid roughness gives no wind rather than NaN.
        let bad = WindShear {
            law: ShearLaw::Logarithmic {
                roughness_length_m: 100.0,
            },
            ..WindShear::mil_f_8785c(w20, true)
        };
        assert_eq!(bad.factor(300.0), 0.0);
    }

    #[test]
    fn full_cosine_gust_is_zero_before_peaks_in_the_middle_and_is_zero_after() {
        let amplitude = Vector3::new(3.0, -4.0, 1.5);
        let gust = DiscreteGust {
            start_time_s: 5.0,
            extent: GustExtent::Duration { rise_time_s: 2.0 },
            amplitude_ned_mps: amplitude,
            shape: GustShape::FullCosine,
        };
        assert_eq!(gust.wind_ned_mps(0.0, 0.0), Vector3::zeros());
        assert_eq!(gust.wind_ned_mps(5.0, 0.0), Vector3::zeros());
        assert_eq!(gust.wind_ned_mps(7.0, 0.0), amplitude);
        assert_eq!(gust.wind_ned_mps(9.0, 0.0), Vector3::zeros());
        assert_eq!(gust.wind_ned_mps(100.0, 0.0), Vector3::zeros());
        // Quarter points: A/2.
        assert!((gust.wind_ned_mps(6.0, 0.0) - amplitude * 0.5).norm() < 1e-15);
        // Continuous: the largest slope is |A| π/(2 t_m), so no jump beyond it between
        // samples 1 ms apart (across the start and the end too).
        let mut last = gust.wind_ned_mps(4.0, 0.0);
        let bound = amplitude.norm() * PI / (2.0 * 2.0) * 1e-3 * 1.000_001;
        let mut peak: f64 = 0.0;
        for i in 1..=6000 {
            let t = 4.0 + i as f64 * 1e-3;
            let w = gust.wind_ned_mps(t, 0.0);
            assert!((w - last).norm() <= bound, "jump at t = {t}");
            peak = peak.max(w.norm());
            last = w;
        }
        assert!((peak - amplitude.norm()).abs() < 1e-12);

        let hold = DiscreteGust {
            shape: GustShape::RampAndHold,
            ..gust
        };
        assert_eq!(hold.wind_ned_mps(7.0, 0.0), amplitude);
        assert_eq!(hold.wind_ned_mps(50.0, 0.0), amplitude);
        assert_eq!(hold.wind_ned_mps(4.9, 0.0), Vector3::zeros());
    }

    #[test]
    fn length_gust_progresses_with_the_distance_flown_through_the_air() {
        let amplitude = Vector3::new(0.0, 0.0, -5.0);
        let mut field = WindField::calm();
        let slot = field
            .add_gust(DiscreteGust {
                start_time_s: 1.005, // inside a step: only the part after the start counts
                extent: GustExtent::Length {
                    gradient_length_m: 40.0,
                },
                amplitude_ned_mps: amplitude,
                shape: GustShape::FullCosine,
            })
            .unwrap();
        assert_eq!(slot, 0);
        let (dt, v) = (0.01, 20.0);
        let mut peak: (f64, f64) = (0.0, 0.0);
        for k in 1..=600 {
            let t = k as f64 * dt;
            field.step(dt, t, &Vector3::zeros(), 100.0, v);
            let w = field.wind_ned_mps().z;
            if t <= 1.005 {
                assert_eq!(w, 0.0);
            }
            if w.abs() > peak.1.abs() {
                peak = (t, w);
            }
            if t > 1.005 + 4.0 + 1e-9 {
                assert_eq!(w, 0.0, "t {t}");
            }
        }
        // Peak 40 m / 20 m/s = 2 s after the start, on the sample grid at 3.00 or 3.01 s.
        assert!((peak.0 - 3.005).abs() <= 0.0051, "peak at {}", peak.0);
        assert!((peak.1 + 5.0).abs() < 1e-3, "peak {}", peak.1);
        // A hovering aircraft never gets through a length gust.
        let mut hover = WindField::calm();
        hover.gusts[0] = field.gusts[0];
        for k in 1..=600 {
            hover.step(dt, k as f64 * dt, &Vector3::zeros(), 10.0, 0.0);
            assert_eq!(hover.wind_ned_mps(), Vector3::zeros());
        }
        // Slots run out after MAX_GUSTS.
        let g = field.gusts[0].unwrap();
        for _ in 1..MAX_GUSTS {
            assert!(field.add_gust(g).is_ok());
        }
        assert!(field.add_gust(g).is_err());
    }

    #[test]
    fn mil_f_8785c_scales_match_the_standard_at_its_anchor_points() {
        let ft = FOOT_M;
        for s in [
            TurbulenceSeverity::Light,
            TurbulenceSeverity::Moderate,
            TurbulenceSeverity::Severe,
        ] {
            // At 1000 ft the low-altitude model is isotropic: σ = 0.1 W₂₀, L = 1000 ft.
            let at_1000 = DrydenScales::mil_f_8785c(1000.0 * ft, s);
            let sigma_w = 0.1 * s.w20_mps();
            assert!((at_1000.sigma_mps - Vector3::repeat(sigma_w)).norm() < 1e-12);
            assert!((at_1000.length_m - Vector3::repeat(1000.0 * ft)).norm() < 1e-9);
            // Below 10 ft the 10 ft values.
            let ground = DrydenScales::mil_f_8785c(0.0, s);
            assert_eq!(ground, DrydenScales::mil_f_8785c(10.0 * ft, s));
            assert!((ground.length_m.z - 10.0 * ft).abs() < 1e-12);
            // Continuous across 1000 ft and 2000 ft.
            for h_ft in [1000.0, 2000.0] {
                let a = DrydenScales::mil_f_8785c((h_ft - 1e-6) * ft, s);
                let b = DrydenScales::mil_f_8785c((h_ft + 1e-6) * ft, s);
                assert!((a.sigma_mps - b.sigma_mps).norm() < 1e-6);
                assert!((a.length_m - b.length_m).norm() < 1e-5);
            }
            let high = DrydenScales::mil_f_8785c(20_000.0 * ft, s);
            assert!((high.length_m - Vector3::repeat(1750.0 * ft)).norm() < 1e-9);
        }
        // 100 ft moderate: L_u = 100/(0.177 + 0.0823)^1.2 ft = 505.2 ft,
        // σ_u = 0.1·30 kt / (0.2593)^0.4 = 2.648 m/s (hand-evaluated).
        let s100 = DrydenScales::mil_f_8785c(100.0 * ft, TurbulenceSeverity::Moderate);
        assert!(
            (s100.length_m.x / ft - 505.2).abs() < 0.1,
            "{}",
            s100.length_m.x / ft
        );
        assert!(
            (s100.sigma_mps.x - 2.648).abs() < 1e-3,
            "{}",
            s100.sigma_mps.x
        );
        // Figure 7 at 2000 ft, light: 6.9 + 0.5·250/2000 = 6.9625 ft/s.
        let s2000 = DrydenScales::mil_f_8785c(2000.0 * ft, TurbulenceSeverity::Light);
        assert!((s2000.sigma_mps.y / ft - 6.9625).abs() < 1e-9);
        // Severe at 80 000 ft and beyond: 5.1 ft/s.
        let top = TurbulenceSeverity::Severe.high_altitude_sigma_ftps(1e6);
        assert_eq!(top, 5.1);
    }

    #[test]
    fn incomplete_gamma_branches_agree_where_they_meet() {
        for k in 1..=3 {
            let below = lower_gamma_p(k, 1.0 - 1e-12);
            let above = lower_gamma_p(k, 1.0);
            assert!((below - above).abs() < 1e-11, "k {k}: {below} vs {above}");
        }
        // Small-argument limits x^k/k!.
        assert!((lower_gamma_p(1, 1e-6) / 1e-6 - 1.0).abs() < 1e-6);
        assert!((lower_gamma_p(2, 1e-6) / 0.5e-12 - 1.0).abs() < 1e-6);
        assert!((lower_gamma_p(3, 1e-6) / (1e-18 / 6.0) - 1.0).abs() < 1e-6);
        assert_eq!(lower_gamma_p(3, f64::INFINITY), 1.0);
        assert_eq!(lower_gamma_p(2, f64::NAN), 0.0);
    }

    #[test]
    fn incomplete_gamma_series_stops_without_changing_a_bit() {
        // The full 30-term series, as the early stop must reproduce it exactly.
        fn thirty_terms(k: u32, x: f64) -> f64 {
            let mut term = 1.0;
            for j in 1..=k {
                term *= x / f64::from(j);
            }
            let (mut sum, mut j) = (0.0, k);
            for _ in 0..30 {
                sum += term;
                j += 1;
                term *= x / f64::from(j);
            }
            exp(-x) * sum
        }
        let mut rng = crate::random::Pcg32::new(7, 1);
        for i in 0..20_000 {
            // Log-uniform over 1e-12 … 1 and the θ of 1 kHz steps.
            let x = if i % 2 == 0 {
                libm::pow(10.0, -12.0 * rng.uniform())
            } else {
                2.0 * 25.0 * 1e-3 / (10.0 + 500.0 * rng.uniform())
            };
            let x = x.min(1.0 - 1e-16);
            for k in 1..=3 {
                assert_eq!(
                    lower_gamma_p(k, x).to_bits(),
                    thirty_terms(k, x).to_bits(),
                    "k {k}, x {x:e}"
                );
            }
        }
    }

    #[test]
    fn incomplete_gammas_with_one_exponential_equal_each_alone() {
        let mut rng = crate::random::Pcg32::new(11, 3);
        let fixed = [
            f64::NAN,
            -1.0,
            0.0,
            1e-300,
            1.0,
            700.0,
            701.0,
            f64::INFINITY,
        ];
        let drawn = (0..5_000).map(|_| libm::pow(10.0, 6.0 * rng.uniform() - 4.0));
        for x in fixed.into_iter().chain(drawn) {
            let all = lower_gamma_p_123(x);
            for k in 1..=3 {
                let one = lower_gamma_p(k, x);
                assert_eq!(
                    all[k as usize - 1].to_bits(),
                    one.to_bits(),
                    "k {k}, x {x:e}"
                );
            }
        }
    }

    /// Running statistics of a sequence: variance and autocorrelation at one lag.
    struct LagStats {
        ring: [f64; 512],
        lag: usize,
        n: usize,
        sum: f64,
        sum2: f64,
        sum_lag: f64,
    }

    impl LagStats {
        fn new(lag: usize) -> Self {
            assert!(lag < 512);
            Self {
                ring: [0.0; 512],
                lag,
                n: 0,
                sum: 0.0,
                sum2: 0.0,
                sum_lag: 0.0,
            }
        }
        fn push(&mut self, x: f64) {
            if self.n >= self.lag {
                self.sum_lag += x * self.ring[(self.n - self.lag) % 512];
            }
            self.ring[self.n % 512] = x;
            self.n += 1;
            self.sum += x;
            self.sum2 += x * x;
        }
        fn mean(&self) -> f64 {
            self.sum / self.n as f64
        }
        fn variance(&self) -> f64 {
            self.sum2 / self.n as f64 - self.mean() * self.mean()
        }
        fn autocorrelation(&self) -> f64 {
            let m = self.mean();
            let c = self.sum_lag / (self.n - self.lag) as f64 - m * m;
            c / self.variance()
        }
    }

    #[test]
    fn dryden_variance_and_autocorrelation_match_the_spectra() {
        // Moderate MIL-F-8785C turbulence at 50 m and 60 m/s, 100 Hz for 20 000 s.
        // L_u = L_v ≈ 202 m (L/V ≈ 3.4 s), L_w = 50 m (0.83 s): with N_eff ≈ T/(2 L/V)
        // the variance estimates have relative standard errors of about 1.8 % (u) and 0.9 %
        // (w), the lag-L/V autocorrelations about 0.010 (u) and 0.005 (w). The 10 % and
        // 0.04 tolerances are four standard errors or more, and the seed is fixed.
        let (dt, v, h) = (0.01, 60.0, 50.0);
        let params = DrydenParams::mil_f_8785c(TurbulenceSeverity::Moderate, 10.0);
        let mut turb = DrydenTurbulence::new(params, 12_345);
        let scales = params.intensity.scales(h);
        let lag = |l: f64| libm::round(l / (v * dt)) as usize;
        let lags = [
            lag(scales.length_m.x),
            lag(scales.length_m.y),
            lag(scales.length_m.z),
        ];
        let mut stats = [
            LagStats::new(lags[0]),
            LagStats::new(lags[1]),
            LagStats::new(lags[2]),
        ];
        let mut p_stats = LagStats::new(1);
        let mut q_stats = LagStats::new(1);
        let mut r_stats = LagStats::new(1);
        // Sign: q_g ≈ −(w_g − its recent mean), r_g ≈ +(v_g − its recent mean).
        let mut history = [[0.0f64; 2]; 32];
        let (mut q_dw, mut dw2, mut r_dv, mut dv2) = (0.0, 0.0, 0.0, 0.0);
        let steps = 2_000_000;
        for k in 0..steps {
            turb.step(dt, h, v);
            let u = turb.velocity_mps();
            for (s, x) in stats.iter_mut().zip(u.iter()) {
                s.push(*x);
            }
            let r = turb.rates_radps();
            p_stats.push(r.x);
            q_stats.push(r.y);
            r_stats.push(r.z);
            if k >= 32 {
                let old = history[k % 32];
                let (dv, dw) = (u.y - old[0], u.z - old[1]);
                q_dw += r.y * dw;
                dw2 += dw * dw;
                r_dv += r.z * dv;
                dv2 += dv * dv;
            }
            history[k % 32] = [u.y, u.z];
        }
        assert_eq!(turb.scales(), scales);
        for i in 0..3 {
            let sigma2 = scales.sigma_mps[i] * scales.sigma_mps[i];
            let ratio = stats[i].variance() / sigma2;
            // Expected autocorrelation at the realised lag ξ = k V dt.
            let x = lags[i] as f64 * v * dt / scales.length_m[i];
            let expect = if i == 0 {
                exp(-x)
            } else {
                exp(-x) * (1.0 - 0.5 * x)
            };
            let rho = stats[i].autocorrelation();
            std::println!(
                "component {i}: lag {} samples, ρ {rho:.4}, Dryden {expect:.4}",
                lags[i]
            );
            assert!(
                (ratio - 1.0).abs() < 0.10,
                "component {i}: var/σ² = {ratio}"
            );
            assert!(
                (rho - expect).abs() < 0.04,
                "component {i}: ρ(L/V) = {rho}, Dryden {expect}"
            );
        }
        // Roll gust: σ_p² = σ_w² (0.1π²/b) (π/(4 b L_w²))^(1/3).
        let (b, lw, sw) = (10.0, scales.length_m.z, scales.sigma_mps.z);
        let sigma_p2 = sw * sw * 0.1 * PI * PI / b * cbrt(PI / (4.0 * b * lw * lw));
        let ratio_p = p_stats.variance() / sigma_p2;
        assert!((ratio_p - 1.0).abs() < 0.10, "var p / σ_p² = {ratio_p}");
        // Pitch and yaw gusts: variances against ∫₀^∞ |H_q(jω)|² dω and ∫₀^∞ |H_r(jω)|² dω,
        // integrated numerically (ω = tan φ / a, Simpson's rule), and their signs.
        let var_q = rotary_variance(sw, lw, v, 4.0 * b / (PI * v));
        let var_r = rotary_variance(scales.sigma_mps.y, scales.length_m.y, v, 3.0 * b / (PI * v));
        let ratio_q = q_stats.variance() / var_q;
        let ratio_r = r_stats.variance() / var_r;
        assert!((ratio_q - 1.0).abs() < 0.10, "var q / ∫|H_q|² = {ratio_q}");
        assert!((ratio_r - 1.0).abs() < 0.10, "var r / ∫|H_r|² = {ratio_r}");
        let corr_q = q_dw / sqrt(q_stats.sum2 * dw2);
        let corr_r = r_dv / sqrt(r_stats.sum2 * dv2);
        assert!(corr_q < -0.7, "corr(q, Δw) = {corr_q}");
        assert!(corr_r > 0.7, "corr(r, Δv) = {corr_r}");
        std::println!(
            "var/σ² u {:.4} v {:.4} w {:.4}; ρ(L/V) u {:.4} v {:.4} w {:.4}; \
             p {ratio_p:.4} q {ratio_q:.4} r {ratio_r:.4}; corr q {corr_q:.3} r {corr_r:.3}",
            stats[0].variance() / (scales.sigma_mps.x * scales.sigma_mps.x),
            stats[1].variance() / (scales.sigma_mps.y * scales.sigma_mps.y),
            stats[2].variance() / (scales.sigma_mps.z * scales.sigma_mps.z),
            stats[0].autocorrelation(),
            stats[1].autocorrelation(),
            stats[2].autocorrelation(),
        );
    }

    /// `∫₀^∞ (ω/V)² / (1 + τ²ω²) · Φ(ω) dω` for the lateral/vertical Dryden spectrum
    /// `Φ(ω) = σ² L/(πV) (1 + 3(aω)²)/(1 + (aω)²)²`, `a = L/V`.
    fn rotary_variance(sigma: f64, l: f64, v: f64, tau: f64) -> f64 {
        let a = l / v;
        let f = |phi: f64| {
            let t = libm::tan(phi);
            let w = t / a;
            let c = libm::cos(phi);
            let spectrum = sigma * sigma * l / (PI * v) * (1.0 + 3.0 * t * t) * c * c * c * c;
            (w / v) * (w / v) / (1.0 + tau * tau * w * w) * spectrum / (a * c * c)
        };
        let n = 20_000;
        let hstep = 0.5 * PI / n as f64;
        let mut sum = 0.0;
        for i in 0..=n {
            let phi = (i as f64 * hstep).min(0.5 * PI - 1e-12);
            let weight = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            sum += weight * f(phi);
        }
        sum * hstep / 3.0
    }

    #[test]
    fn dryden_u_autocorrelation_is_e_to_the_minus_one_at_lag_l_over_v_with_fixed_scales() {
        // The brief's run: 2 000 s at 100 Hz; L/V = 0.5 s so the relative standard errors
        // are about 2.2 % (variance) and 0.012 (autocorrelation).
        let scales = DrydenScales {
            sigma_mps: Vector3::new(1.5, 1.2, 0.8),
            length_m: Vector3::new(25.0, 25.0, 25.0),
        };
        let params = DrydenParams {
            intensity: TurbulenceIntensity::Fixed(scales),
            wingspan_m: 0.0,
            min_airspeed_mps: 1.0,
            calm_heading_rad: 0.0,
        };
        let mut turb = DrydenTurbulence::new(params, 7);
        let mut stats = [LagStats::new(50), LagStats::new(50), LagStats::new(50)];
        for _ in 0..200_000 {
            turb.step(0.01, 0.0, 50.0);
            let u = turb.velocity_mps();
            for (s, x) in stats.iter_mut().zip(u.iter()) {
                s.push(*x);
            }
            assert_eq!(turb.rates_radps(), Vector3::zeros());
        }
        let e1 = exp(-1.0);
        for (i, (s, sigma)) in stats.iter().zip(scales.sigma_mps.iter()).enumerate() {
            let ratio = s.variance() / (sigma * sigma);
            assert!((ratio - 1.0).abs() < 0.10, "component {i}: {ratio}");
        }
        std::println!(
            "fixed scales: var/σ² {:.4} {:.4} {:.4}; ρ(L/V) {:.4} {:.4} {:.4}",
            stats[0].variance() / 2.25,
            stats[1].variance() / 1.44,
            stats[2].variance() / 0.64,
            stats[0].autocorrelation(),
            stats[1].autocorrelation(),
            stats[2].autocorrelation()
        );
        assert!((stats[0].autocorrelation() - e1).abs() < 0.05);
        assert!((stats[1].autocorrelation() - 0.5 * e1).abs() < 0.05);
        assert!((stats[2].autocorrelation() - 0.5 * e1).abs() < 0.05);
    }

    #[test]
    fn dryden_is_deterministic_per_seed() {
        let params = DrydenParams::mil_f_8785c(TurbulenceSeverity::Severe, 12.0);
        let mut a = DrydenTurbulence::new(params, 99);
        let mut b = DrydenTurbulence::new(params, 99);
        let mut c = DrydenTurbulence::new(params, 100);
        let mut differ = 0;
        for k in 0..10_000 {
            let h = 30.0 + 0.01 * k as f64;
            a.step(0.01, h, 40.0);
            b.step(0.01, h, 40.0);
            c.step(0.01, h, 40.0);
            for i in 0..3 {
                assert_eq!(a.velocity_mps()[i].to_bits(), b.velocity_mps()[i].to_bits());
                assert_eq!(a.rates_radps()[i].to_bits(), b.rates_radps()[i].to_bits());
            }
            if a.velocity_mps() != c.velocity_mps() {
                differ += 1;
            }
        }
        assert_eq!(a, b);
        assert!(differ > 9_990);
    }

    #[test]
    fn nothing_is_nan_at_zero_airspeed_zero_height_or_huge_steps() {
        let params = DrydenParams::mil_f_8785c(TurbulenceSeverity::Severe, 10.0);
        let mut field = WindField::steady(Vector3::new(3.0, 0.0, 0.0))
            .with_shear(WindShear::mil_f_8785c(Vector3::new(5.0, 5.0, 0.0), true))
            .with_turbulence(DrydenTurbulence::new(params, 1));
        field
            .add_gust(DiscreteGust {
                start_time_s: 0.0,
                extent: GustExtent::Length {
                    gradient_length_m: 30.0,
                },
                amplitude_ned_mps: Vector3::new(1.0, 2.0, 3.0),
                shape: GustShape::FullCosine,
            })
            .unwrap();
        let q = Quaternion::from_axis_angle(&Vector3::new(0.3, -0.2, 0.9).normalize(), 1.0);
        let bad = [
            0.0,
            -0.0,
            -5.0,
            1e-300,
            1e300,
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let mut t = 0.0;
        for dt in [0.01, 1e6, 1e300, f64::INFINITY, f64::NAN, -1.0, 0.0] {
            for h in bad {
                for v in bad {
                    t += 0.37;
                    field.step(dt, t, &Vector3::new(h, v, -h), h, v);
                    let w = field.wind_ned_mps();
                    assert!(w.iter().all(|x| x.is_finite()), "dt {dt} h {h} V {v}: {w}");
                    let r = field.turbulence_rates_b_radps(&q);
                    assert!(r.iter().all(|x| x.is_finite()), "dt {dt} h {h} V {v}: {r}");
                }
            }
        }
        // Hover at the ground for a long time: bounded, finite turbulence.
        let mut turb = DrydenTurbulence::new(params, 2);
        for _ in 0..100_000 {
            turb.step(0.01, 0.0, 0.0);
        }
        let u = turb.velocity_mps();
        assert!(u.iter().all(|x| x.is_finite() && x.abs() < 40.0), "{u}");
        assert!(turb.rates_radps().iter().all(|x| x.is_finite()));
        // A huge step lands on a fresh stationary draw, still within the intensity's range.
        turb.step(1e12, 100.0, 30.0);
        assert!(turb
            .velocity_mps()
            .iter()
            .all(|x| x.is_finite() && x.abs() < 40.0));
    }

    #[test]
    fn the_field_sums_its_parts_and_aligns_turbulence_with_the_mean_wind() {
        let params = DrydenParams::mil_f_8785c(TurbulenceSeverity::Light, 10.0);
        let shear = WindShear::mil_f_8785c(Vector3::new(0.0, 4.0, 0.0), false);
        let gust = DiscreteGust {
            start_time_s: 0.0,
            extent: GustExtent::Duration { rise_time_s: 1.0 },
            amplitude_ned_mps: Vector3::new(0.0, 0.0, 2.0),
            shape: GustShape::FullCosine,
        };
        let mut field = WindField::steady(Vector3::new(0.0, 1.0, 0.0))
            .with_shear(shear)
            .with_turbulence(DrydenTurbulence::new(params, 3));
        field.add_gust(gust).unwrap();
        let mut alone = DrydenTurbulence::new(params, 3);
        let (h, v, dt) = (40.0, 30.0, 0.02);
        for k in 1..=100 {
            let t = k as f64 * dt;
            field.step(dt, t, &Vector3::new(0.0, 0.0, -h), h, v);
            alone.step(dt, h, v);
            let turb = alone.velocity_mps();
            // Mean wind blows east: u_g east, v_g south, w_g down.
            let turb_ned = Vector3::new(-turb.y, turb.x, turb.z);
            let expect = Vector3::new(0.0, 1.0, 0.0)
                + shear.wind_ned_mps(h)
                + gust.wind_ned_mps(t, 0.0)
                + turb_ned;
            assert!((field.wind_ned_mps() - expect).norm() < 1e-12, "t {t}");
            assert!((field.turbulence_ned_mps() - turb_ned).norm() < 1e-12);
            let rates = alone.rates_radps();
            let rates_ned = Vector3::new(-rates.y, rates.x, rates.z);
            assert!((field.turbulence_rates_ned_radps() - rates_ned).norm() < 1e-12);
            let id = field.turbulence_rates_b_radps(&Quaternion::IDENTITY);
            assert!((id - rates_ned).norm() < 1e-12);
        }
        // A zero step evaluates without advancing.
        let before = field.turbulence;
        field.step(0.0, 2.0, &Vector3::zeros(), h, v);
        assert_eq!(field.turbulence, before);
    }
}
