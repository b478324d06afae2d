//! Fixed-pitch propeller: thrust, shaft torque and in-plane loads at the hub
//! (METHODS §1.3; [B §3.4, 3.8–3.21], [S 33]).
//!
//! # Rotor frame `r`
//! Right-handed, origin at the hub. `x_r` is the thrust axis: positive thrust pushes the
//! airframe along `+x_r`. `y_r`, `z_r` span the disc plane. With the tilt angle δ = 0 the
//! rotor frame coincides with the body frame (thrust forward, `y_r` right, `z_r` down);
//! the assembly rotates it by δ about body `y` (δ = 90° puts `x_r` along body `-z`).
//!
//! # Inflow
//! [`RotorInflow`] holds `v_air_r`, the velocity of the air relative to the hub in the
//! rotor frame (wind minus hub velocity). A hub advancing along `+x_r` through still air
//! at V sees `v_air_r = (-V, 0, 0)`. Hence
//! - axial inflow (advance speed) `v_axial = -v_air_r.x` [m/s], positive in forward flight
//!   or climb, negative in reverse flow (air arriving from behind the disc);
//! - edgewise flow `v_edge_r = (0, v_air_r.y, v_air_r.z)` [m/s], `v_edge = |v_edge_r|`.
//!
//! # Spin direction and reaction torque
//! [`SpinDirection::Clockwise`] means clockwise as seen from behind the disc looking along
//! `+x_r` (the direction of thrust): the rotor's angular velocity is `+2π n x_r`.
//! Counter-clockwise means `-2π n x_r`. In hover (`x_r` up) "from behind" is from below,
//! so a clockwise rotor turns counter-clockwise seen from above. With `s = +1` (CW) or `-1` (CCW) the aerodynamic
//! torque on the blades, `-s Q x_r`, is what reaches the airframe through the motor in
//! steady rotation; `Q > 0` when the propeller absorbs power, `Q < 0` when windmilling.
//!
//! # Thrust and torque models ([`ThrustModel`]), n in rev/s, D in m, ρ in kg/m³
//! - `Linear` [B 3.8–3.9, 3.16–3.19]: `F_T = σ (c_T0 + c_T v_axial) n²`,
//!   `Q = σ (c_Q0 + c_Q v_axial) n²`, with ρ and D folded into the constants and
//!   `σ = ρ/ρ_ref` when a reference density is given, else `σ = 1`.
//! - `Coefficient` [B 3.10–3.15]: `J = v_axial / (n D)`, `F_T = c_T(J) ρ n² D⁴`,
//!   `Q = c_Q(J) ρ n² D⁵`, `c_Q = c_P / (2π)`, `P = c_P ρ n³ D⁵`; c_T, c_P interpolated
//!   linearly in a fixed-capacity table and held constant outside it. No Mach or pitch
//!   dependence (the tip Mach number is reported so a caller can flag it).
//! - `Constant` [S 33]: `R = D/2`, `A = π R²`, `Ω = 2π n`,
//!   `F_T = C_T ρ A (Ω R)²`, `Q = C_Q ρ A (Ω R)² R`, independent of inflow.
//!   [S 33] as digested in METHODS writes the torque as `C_Q ρ R⁵ Ω²`, which is
//!   `ρ A (ΩR)² R / π`: it lacks the π of the disc area. This module implements the
//!   standard helicopter normalisation (same ρ A (ΩR)² for thrust and torque, so that
//!   `C_P = C_Q`); to reproduce [S 33] literally pass `C_Q / π`. Note that the \[S\] values
//!   C_T = 1.0e-2, C_Q = 6.3e-4 give a hover figure of merit
//!   `C_T^{3/2} / (√2 C_Q) ≈ 1.12 > 1` in this normalisation (≈ 3.5 in the literal one):
//!   below the momentum-theory minimum power either way, so treat that torque as optimistic.
//!
//! # Derived quantities
//! Shaft power `P = 2π n Q` \[W\]; tip speed `v_tip = π n D`, tip Mach `v_tip / a`
//! [B 3.10]; efficiency `η = F_T v_axial / P` (= `J c_T / c_P` [B 3.15]), 0 when `P ≤ 0`;
//! edgewise advance ratio `μ = v_edge / v_tip`.
//!
//! # Edgewise flow [B 3.20–3.21]
//! The advancing blade (moving into the edgewise flow) makes more thrust than the
//! retreating one, so the thrust point moves towards the advancing side by
//! `Δ = min(k μ, 1) · D/2` (k = [`Propeller::thrust_offset_gain`], k = 0 disables it),
//! i.e. negligible for μ ≪ 1/k and capped at the worst case D/2 of [B 3.21]. The advancing
//! side is `r_adv = s (x_r × ê)` with `ê = v_edge_r / v_edge`, so the offset is
//! `d = Δ r_adv` and the thrust adds the hub moment `d × (F_T x_r)`. A blade-element
//! estimate (constant chord and angle of attack, section lift ∝ local speed²) gives
//! `Δ = μ R / (1 + 1.5 μ²)`, i.e. k ≈ 1 for small μ. An optional H-force
//! (c_H = [`Propeller::h_force_coefficient`], 0 disables) acts in the disc plane along
//! the edgewise air velocity, opposing the hub's edgewise motion:
//! `H = c_H ρ n² D⁴ μ = c_H ρ n D³ v_edge / π`, as a vector `c_H ρ n D³ v_edge_r / π`.
//!
//! # Robustness
//! Rotor speed is assumed non-negative: `n < 0` and NaN are treated as `n = 0` (a
//! fixed-pitch propeller is not modelled in reverse rotation), and `n` is clamped to
//! [`MAX_SPEED_REVPS`]. At `n = 0` every load is the `n → 0` limit, zero (J, μ are then
//! undefined and reported as 0). Density is clamped to `[0, MAX_DENSITY_KGPM3]` and each
//! inflow component to `±MAX_INFLOW_MPS` (NaN → 0). With parameters that pass
//! [`Propeller::validate`], every output is finite for every input; nothing panics.
use core::f64::consts::{FRAC_1_PI, PI};
use core::fmt;

use crate::bounds::within;
use libm::{hypot, sqrt};
use nalgebra::Vector3;

/// `1 / (2π)`.
const FRAC_1_2PI: f64 = 0.5 * FRAC_1_PI;

/// Maximum number of points in a [`CoefficientTable`].
pub const TABLE_CAPACITY: usize = 16;
/// Rotor speeds above this are clamped to it [rev/s] (far beyond any propeller).
pub const MAX_SPEED_REVPS: f64 = 1.0e5;
/// Each inflow component is clamped to ±this [m/s].
pub const MAX_INFLOW_MPS: f64 = 1.0e4;
/// Air density is clamped to `[0, MAX_DENSITY_KGPM3]` [kg/m³].
pub const MAX_DENSITY_KGPM3: f64 = 1.0e4;

/// Number of bisection steps in [`Propeller::speed_for_thrust_revps`] for tabulated
/// coefficients (enough to reach f64 resolution on any bracket).
const BISECTION_STEPS: usize = 200;

/// Invalid propeller parameters, reported by [`Propeller::validate`] and
/// [`CoefficientTable::new`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PropellerError {
    /// The diameter is not a positive finite number.
    NonPositiveDiameter,
    /// A model coefficient is NaN or infinite.
    NonFiniteCoefficient,
    /// The linear model's reference density is not a positive finite number.
    NonPositiveReferenceDensity,
    /// The thrust-offset gain or the H-force coefficient is negative or not finite.
    InvalidEdgewiseParameter,
    /// A coefficient table has no points.
    EmptyTable,
    /// A coefficient table has more than [`TABLE_CAPACITY`] points.
    TableTooLong,
    /// The advance ratios of a coefficient table are not strictly increasing.
    TableNotIncreasing,
}

impl fmt::Display for PropellerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Self::NonPositiveDiameter => "propeller diameter must be positive and finite",
            Self::NonFiniteCoefficient => "propeller coefficient is not finite",
            Self::NonPositiveReferenceDensity => "reference density must be positive and finite",
            Self::InvalidEdgewiseParameter => {
                "thrust-offset gain and H-force coefficient must be finite and non-negative"
            }
            Self::EmptyTable => "coefficient table has no points",
            Self::TableTooLong => "coefficient table has more than 16 points",
            Self::TableNotIncreasing => "advance ratios must be strictly increasing",
        };
        f.write_str(s)
    }
}

/// Sense of rotation, seen from behind the disc looking along the thrust axis `+x_r`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpinDirection {
    /// Clockwise seen looking along `+x_r`: angular velocity `+2π n x_r`; the reaction
    /// torque on the airframe is `-Q x_r`.
    Clockwise,
    /// Counter-clockwise seen looking along `+x_r`: angular velocity `-2π n x_r`; the
    /// reaction torque on the airframe is `+Q x_r`.
    CounterClockwise,
}

impl SpinDirection {
    /// `s`: +1 for clockwise, -1 for counter-clockwise (component of the unit spin vector
    /// along `x_r`) [-].
    pub fn sign(self) -> f64 {
        match self {
            Self::Clockwise => 1.0,
            Self::CounterClockwise => -1.0,
        }
    }

    /// Angular velocity of the rotor relative to its nacelle, rotor frame [rad/s]:
    /// `s 2π n x_r` (with `n < 0` or NaN taken as 0, `n` in rev/s).
    pub fn angular_velocity_r_radps(self, n_revps: f64) -> Vector3<f64> {
        let n = clamp_or_zero(n_revps, 0.0, MAX_SPEED_REVPS);
        Vector3::new(self.sign() * 2.0 * PI * n, 0.0, 0.0)
    }
}

/// Air velocity relative to the hub, rotor frame (see the module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorInflow {
    /// Velocity of the air relative to the hub, rotor frame [m/s] (wind minus hub
    /// velocity); a hub advancing along `+x_r` at V in still air has `(-V, 0, 0)`.
    pub v_air_r_mps: Vector3<f64>,
}

impl RotorInflow {
    /// From the air velocity relative to the hub, rotor frame [m/s].
    pub fn from_air_velocity(v_air_r_mps: Vector3<f64>) -> Self {
        Self { v_air_r_mps }
    }

    /// From the hub velocity relative to the air mass, rotor frame [m/s] — e.g. the
    /// rotated `v + ω × L_e,i - v_wind` of [B 3.26–3.27]. `v_air_r = -v_hub_r`.
    pub fn from_hub_velocity(v_hub_r_mps: Vector3<f64>) -> Self {
        Self {
            v_air_r_mps: -v_hub_r_mps,
        }
    }

    /// Axial inflow (advance speed) `v_axial = -v_air_r.x` [m/s]; positive when the air
    /// arrives from ahead of the disc (forward flight, climb).
    pub fn axial_mps(&self) -> f64 {
        -self.v_air_r_mps.x
    }

    /// Edgewise (in-plane) air velocity `(0, v_air_r.y, v_air_r.z)`, rotor frame [m/s].
    pub fn edgewise_r_mps(&self) -> Vector3<f64> {
        Vector3::new(0.0, self.v_air_r_mps.y, self.v_air_r_mps.z)
    }

    /// Edgewise speed `|v_edge_r|` [m/s].
    pub fn edgewise_mps(&self) -> f64 {
        hypot(self.v_air_r_mps.y, self.v_air_r_mps.z)
    }
}

/// Constants of the linear model [B 3.16–3.19]; n in rev/s, ρ and D folded in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearCoefficients {
    /// Static thrust constant c_T0 in `F_T = (c_T0 + c_T v) n²` [N/(rev/s)² = N·s²].
    pub c_t0_n_per_revps2: f64,
    /// Thrust slope c_T with axial inflow [N/((m/s)·(rev/s)²) = N·s³/m]; negative for a
    /// propeller whose thrust falls with airspeed.
    pub c_tv_n_per_mps_revps2: f64,
    /// Static torque constant c_Q0 in `Q = (c_Q0 + c_Q v) n²` [N·m/(rev/s)² = N·m·s²].
    pub c_q0_nm_per_revps2: f64,
    /// Torque slope c_Q with axial inflow [N·m/((m/s)·(rev/s)²) = N·s³].
    pub c_qv_nm_per_mps_revps2: f64,
    /// Density at which the constants were measured [kg/m³]; `Some(ρ_ref)` scales thrust
    /// and torque by `ρ/ρ_ref`, `None` ignores density.
    pub reference_density_kgpm3: Option<f64>,
}

impl LinearCoefficients {
    /// Density factor σ: `ρ/ρ_ref` with a valid reference, else 1 [-].
    fn density_factor(&self, density_kgpm3: f64) -> f64 {
        match self.reference_density_kgpm3 {
            Some(r) if r > 0.0 && r.is_finite() => {
                finite_or_zero(clamp_or_zero(density_kgpm3, 0.0, MAX_DENSITY_KGPM3) / r)
            }
            _ => 1.0,
        }
    }

    /// Rotor speed giving `thrust_n` \[N\] at axial inflow `v_axial_mps` [m/s] and density
    /// `density_kgpm3` [kg/m³] [B 4.6]: `n = √(F / (σ (c_T0 + c_T v)))` [rev/s].
    /// `Some(0.0)` for zero thrust; `None` when the thrust is negative or not finite, or
    /// the propeller cannot make positive thrust at this inflow (`σ (c_T0 + c_T v) ≤ 0`).
    pub fn speed_for_thrust_revps(
        &self,
        thrust_n: f64,
        v_axial_mps: f64,
        density_kgpm3: f64,
    ) -> Option<f64> {
        let v = clamp_or_zero(v_axial_mps, -MAX_INFLOW_MPS, MAX_INFLOW_MPS);
        let c = self.density_factor(density_kgpm3)
            * (self.c_t0_n_per_revps2 + self.c_tv_n_per_mps_revps2 * v);
        sqrt_ratio(thrust_n, c)
    }
}

/// Rotor speed for a static thrust [B 3.8 inverted]: `n = √(F / c_T0)` [rev/s], thrust
/// `thrust_n` \[N\], `c_t0_n_per_revps2` [N/(rev/s)²]. `Some(0.0)` for zero thrust; `None`
/// for negative or non-finite thrust or a non-positive / non-finite c_T0.
pub fn hover_speed_revps(thrust_n: f64, c_t0_n_per_revps2: f64) -> Option<f64> {
    sqrt_ratio(thrust_n, c_t0_n_per_revps2)
}

/// One point of a propeller map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoefficientPoint {
    /// Advance ratio `J = v_axial / (n D)` [-].
    pub advance_ratio: f64,
    /// Thrust coefficient `c_T = F_T / (ρ n² D⁴)` [-], n in rev/s.
    pub c_t: f64,
    /// Power coefficient `c_P = P / (ρ n³ D⁵)` [-], n in rev/s; `c_Q = c_P / (2π)`.
    pub c_p: f64,
}

/// c_T(J), c_P(J) at up to [`TABLE_CAPACITY`] strictly increasing advance ratios, no heap.
///
/// Linear interpolation between points; outside `[J_first, J_last]` the end values are
/// held (bounded loads for any J; give points for negative J if reverse flow matters, and
/// past the zero-thrust J if windmilling matters). A NaN J reads the first point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoefficientTable {
    j: [f64; TABLE_CAPACITY],
    c_t: [f64; TABLE_CAPACITY],
    c_p: [f64; TABLE_CAPACITY],
    /// `1 / (j[k+1] − j[k])` for each interval (set by [`Self::new`]), so that a lookup
    /// multiplies instead of dividing.
    inv_gap: [f64; TABLE_CAPACITY],
    len: usize,
}

impl CoefficientTable {
    /// The table's points, in order (what [`Self::new`] was given).
    pub fn points(&self) -> impl Iterator<Item = CoefficientPoint> + '_ {
        (0..self.len.min(TABLE_CAPACITY)).map(|k| CoefficientPoint {
            advance_ratio: self.j[k],
            c_t: self.c_t[k],
            c_p: self.c_p[k],
        })
    }

    /// A table from 1 to [`TABLE_CAPACITY`] points with finite values and strictly
    /// increasing advance ratios.
    pub fn new(points: &[CoefficientPoint]) -> Result<Self, PropellerError> {
        if points.is_empty() {
            return Err(PropellerError::EmptyTable);
        }
        if points.len() > TABLE_CAPACITY {
            return Err(PropellerError::TableTooLong);
        }
        let mut t = Self {
            j: [0.0; TABLE_CAPACITY],
            c_t: [0.0; TABLE_CAPACITY],
            c_p: [0.0; TABLE_CAPACITY],
            inv_gap: [0.0; TABLE_CAPACITY],
            len: 0,
        };
        let mut prev = f64::NEG_INFINITY;
        for (k, p) in points.iter().enumerate() {
            if !(p.advance_ratio.is_finite() && p.c_t.is_finite() && p.c_p.is_finite()) {
                return Err(PropellerError::NonFiniteCoefficient);
            }
            if p.advance_ratio <= prev {
                return Err(PropellerError::TableNotIncreasing);
            }
            prev = p.advance_ratio;
            if let (Some(j), Some(ct), Some(cp)) =
                (t.j.get_mut(k), t.c_t.get_mut(k), t.c_p.get_mut(k))
            {
                *j = p.advance_ratio;
                *ct = p.c_t;
                *cp = p.c_p;
            }
        }
        t.len = points.len();
        for k in 1..t.len {
            if let (Some(&ja), Some(&jb), Some(g)) =
                (t.j.get(k - 1), t.j.get(k), t.inv_gap.get_mut(k - 1))
            {
                *g = 1.0 / (jb - ja);
            }
        }
        Ok(t)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when the table has no points (never, for a table built by [`Self::new`]).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Point `index`, or `None` past the end.
    pub fn point(&self, index: usize) -> Option<CoefficientPoint> {
        if index >= self.len {
            return None;
        }
        Some(CoefficientPoint {
            advance_ratio: *self.j.get(index)?,
            c_t: *self.c_t.get(index)?,
            c_p: *self.c_p.get(index)?,
        })
    }

    /// `(c_T, c_P)` at advance ratio `advance_ratio` [-]: linear interpolation, end values
    /// held outside the table.
    pub fn lookup(&self, advance_ratio: f64) -> (f64, f64) {
        self.lookup_near(advance_ratio, &mut 0)
    }

    /// [`Self::lookup`] (the same bits) that first tries the interval `*interval` — the
    /// one a previous lookup found, kept by the caller — and leaves the interval it used
    /// there. The points are strictly increasing ([`Self::new`]), so interval `k` is the
    /// scan's answer exactly when `x > j[k]` (or `k = 0`) and `x ≤ j[k+1]` (or `k` is the
    /// last): J changes little between evaluations, and two predicted comparisons
    /// replace the scan's walk from the first point.
    #[inline(always)]
    pub fn lookup_near(&self, advance_ratio: f64, interval: &mut usize) -> (f64, f64) {
        // Indices below are < n ≤ TABLE_CAPACITY, so the fixed-size arrays are indexed
        // without bounds checks (and without a panic path).
        let n = self.len.min(TABLE_CAPACITY);
        if n < 2 {
            *interval = 0;
            return if n == 0 {
                (0.0, 0.0)
            } else {
                (self.c_t[0], self.c_p[0])
            };
        }
        let last = (n - 1).min(TABLE_CAPACITY - 1);
        let x = within(advance_ratio, self.j[0], self.j[last]); // NaN → j[0]

        // Interval [k, k + 1] holding x, k ≤ n − 2: the remembered one if it holds x,
        // else by a scan from the first, whose branches are predicted from one
        // evaluation to the next (J changes little), which makes it faster than a
        // bisection or a branch-free count (README).
        let h = *interval;
        // n ≥ 2 here; h ≤ n − 2 before h + 1 is formed.
        let k = if h < n - 1
            && (h == 0 || x > self.j[h.min(TABLE_CAPACITY - 1)])
            && (h == n - 2 || x <= self.j[(h + 1).min(TABLE_CAPACITY - 1)])
        {
            h
        } else {
            let mut k = 0;
            while k + 2 < n && x > self.j[(k + 1).min(TABLE_CAPACITY - 1)] {
                k += 1;
            }
            k
        };
        let k = k.min(TABLE_CAPACITY - 2);
        *interval = k;
        let (ja, jb) = (self.j[k], self.j[k + 1]);
        if jb <= ja {
            return (self.c_t[0], self.c_p[0]);
        }
        // (x − ja)/(jb − ja) with the stored reciprocal; ja ≤ x ≤ jb, so w is in [0, 1] up
        // to rounding (NaN from an overflowing reciprocal of a subnormal gap → 0).
        let w = within((x - ja) * self.inv_gap[k], 0.0, 1.0);
        let lerp = |s: &[f64; TABLE_CAPACITY]| s[k] + w * (s[k + 1] - s[k]);
        (lerp(&self.c_t), lerp(&self.c_p))
    }
}

/// Constant rotor coefficients, helicopter normalisation [S 33] (see the module header
/// for the π difference from [S 33]'s torque as written).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantCoefficients {
    /// `C_T` in `F_T = C_T ρ A (Ω R)²` [-] (Ω in rad/s, R, A = πR² in m, m²).
    pub c_t: f64,
    /// `C_Q` in `Q = C_Q ρ A (Ω R)² R` [-]; equals the power coefficient C_P.
    pub c_q: f64,
}

/// How thrust and torque depend on speed, inflow and density (see the module header).
///
/// The table variant is large (≈ 400 B) and cannot be boxed in a heap-free crate.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ThrustModel {
    /// [B 3.16–3.19]: constants with ρ and D folded in, linear in axial inflow.
    Linear(LinearCoefficients),
    /// [B 3.10–3.15]: tabulated c_T(J), c_P(J).
    Coefficient(CoefficientTable),
    /// [S 33]: constant C_T, C_Q on disc area and tip speed, no inflow dependence.
    Constant(ConstantCoefficients),
}

/// A fixed-pitch propeller: geometry, thrust model, spin sense, edgewise effects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Propeller {
    /// Diameter D \[m\]; used for J, tip Mach, the edgewise terms and the coefficient models.
    pub diameter_m: f64,
    /// Thrust and torque model.
    pub model: ThrustModel,
    /// Sense of rotation (sign of the reaction torque).
    pub spin: SpinDirection,
    /// k in the thrust-point offset `min(k μ, 1) D/2` [-]; 0 disables it, ≈ 1 from a
    /// blade-element estimate, large values reach the worst case D/2 of [B 3.21] early.
    pub thrust_offset_gain: f64,
    /// c_H in the H-force `c_H ρ n² D⁴ μ` [-]; 0 disables it.
    pub h_force_coefficient: f64,
}

/// Loads of one propeller at its hub, rotor frame, and derived operating figures.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RotorLoads {
    /// Force on the airframe at the hub, rotor frame \[N\]: `F_T x_r` plus the H-force.
    pub force_r_n: Vector3<f64>,
    /// Moment on the airframe about the hub, rotor frame [N·m]: reaction torque
    /// `-s Q x_r` plus the thrust-offset moment `d × F_T x_r`.
    pub moment_r_nm: Vector3<f64>,
    /// Thrust F_T along `+x_r` \[N\] (negative in braking/windmill states).
    pub thrust_n: f64,
    /// Aerodynamic shaft torque Q [N·m]; positive when the propeller absorbs power.
    pub torque_nm: f64,
    /// Shaft power `P = 2π n Q` \[W\]; negative when windmilling.
    pub shaft_power_w: f64,
    /// Magnitude of the H-force \[N\] (along the edgewise air velocity).
    pub h_force_n: f64,
    /// Thrust point relative to the hub, rotor frame \[m\] (in the disc plane).
    pub thrust_offset_r_m: Vector3<f64>,
    /// Advance ratio `J = v_axial / (n D)` [-]; 0 when undefined (n = 0).
    pub advance_ratio: f64,
    /// Edgewise advance ratio `μ = v_edge / v_tip` [-]; 0 when undefined (n = 0).
    pub edgewise_advance_ratio: f64,
    /// Tip Mach number `π n D / a` [-]; 0 when the speed of sound is not positive.
    pub tip_mach: f64,
    /// Propulsive efficiency `η = F_T v_axial / P` [-]; 0 when `P ≤ 0`.
    pub efficiency: f64,
}

impl Propeller {
    /// Checks the parameters: positive diameter, finite coefficients, positive reference
    /// density, non-negative edgewise parameters. Tables are checked when built.
    pub fn validate(&self) -> Result<(), PropellerError> {
        if !(self.diameter_m > 0.0 && self.diameter_m.is_finite()) {
            return Err(PropellerError::NonPositiveDiameter);
        }
        match &self.model {
            ThrustModel::Linear(c) => {
                let all = [
                    c.c_t0_n_per_revps2,
                    c.c_tv_n_per_mps_revps2,
                    c.c_q0_nm_per_revps2,
                    c.c_qv_nm_per_mps_revps2,
                ];
                if !all.iter().all(|x| x.is_finite()) {
                    return Err(PropellerError::NonFiniteCoefficient);
                }
                if let Some(r) = c.reference_density_kgpm3 {
                    if !(r > 0.0 && r.is_finite()) {
                        return Err(PropellerError::NonPositiveReferenceDensity);
                    }
                }
            }
            ThrustModel::Coefficient(t) => {
                if t.is_empty() {
                    return Err(PropellerError::EmptyTable);
                }
            }
            ThrustModel::Constant(c) => {
                if !(c.c_t.is_finite() && c.c_q.is_finite()) {
                    return Err(PropellerError::NonFiniteCoefficient);
                }
            }
        }
        let ok = |x: f64| x >= 0.0 && x.is_finite();
        if !(ok(self.thrust_offset_gain) && ok(self.h_force_coefficient)) {
            return Err(PropellerError::InvalidEdgewiseParameter);
        }
        Ok(())
    }

    /// Diameter used in the equations: the parameter if positive and finite, else 0 \[m\].
    #[inline(always)]
    fn diameter(&self) -> f64 {
        // Positive and finite: 0 < D ≤ f64::MAX (false for NaN).
        if self.diameter_m > 0.0 && self.diameter_m <= f64::MAX {
            self.diameter_m
        } else {
            0.0
        }
    }

    /// `(F_T \[N\], Q [N·m])` at sanitised speed `n` [rev/s], axial inflow `v` [m/s],
    /// density `rho` [kg/m³], diameter `d` \[m\].
    #[inline(always)]
    fn thrust_torque(&self, n: f64, v: f64, rho: f64, d: f64) -> (f64, f64) {
        self.thrust_torque_near(n, v, rho, d, &mut 0)
    }

    /// [`Self::thrust_torque`] with the coefficient table's interval remembered in
    /// `interval` ([`CoefficientTable::lookup_near`]); the same bits.
    #[inline(always)]
    fn thrust_torque_near(
        &self,
        n: f64,
        v: f64,
        rho: f64,
        d: f64,
        interval: &mut usize,
    ) -> (f64, f64) {
        let n2 = n * n;
        match &self.model {
            ThrustModel::Linear(c) => {
                let s = c.density_factor(rho) * n2;
                (
                    s * (c.c_t0_n_per_revps2 + c.c_tv_n_per_mps_revps2 * v),
                    s * (c.c_q0_nm_per_revps2 + c.c_qv_nm_per_mps_revps2 * v),
                )
            }
            ThrustModel::Coefficient(t) => {
                let nd = n * d;
                if nd.is_nan() || nd <= 0.0 {
                    return (0.0, 0.0); // n → 0 limit: n² D⁴ → 0, coefficients bounded
                }
                let (ct, cp) = t.lookup_near(finite_or_zero(v / nd), interval);
                let q = rho * n2 * d * d * d * d;
                (ct * q, cp * FRAC_1_2PI * q * d)
            }
            ThrustModel::Constant(c) => {
                let r = 0.5 * d;
                let area = PI * r * r;
                let u = 2.0 * PI * n * r; // tip speed Ω R
                let q = rho * area * u * u;
                (c.c_t * q, c.c_q * q * r)
            }
        }
    }

    /// Loads at the hub in the rotor frame for inflow `inflow` (air relative to the hub),
    /// rotor speed `n_revps` [rev/s], air density `density_kgpm3` [kg/m³] and speed of
    /// sound `speed_of_sound_mps` [m/s] (only for the tip Mach number). Equations and input
    /// handling in the module header; finite for every input.
    #[inline(always)]
    pub fn loads(
        &self,
        inflow: &RotorInflow,
        n_revps: f64,
        density_kgpm3: f64,
        speed_of_sound_mps: f64,
    ) -> RotorLoads {
        self.loads_in_range(
            inflow,
            speed_in_range(n_revps),
            density_in_range(density_kgpm3),
            speed_of_sound_mps,
            &mut 0,
        )
    }

    /// [`Self::loads`] for a speed `n` already in `[0, MAX_SPEED_REVPS]` (by
    /// [`speed_in_range`]) and a density `rho` already in `[0, MAX_DENSITY_KGPM3]` (by
    /// [`density_in_range`]), so that a caller evaluating several propellers in the same
    /// air limits the density once; a coefficient table starts its search at
    /// `*interval` and leaves its interval there ([`CoefficientTable::lookup_near`]).
    #[inline(always)]
    pub(crate) fn loads_in_range(
        &self,
        inflow: &RotorInflow,
        n: f64,
        rho: f64,
        speed_of_sound_mps: f64,
        interval: &mut usize,
    ) -> RotorLoads {
        let lim = |x: f64| clamp_or_zero(x, -MAX_INFLOW_MPS, MAX_INFLOW_MPS);
        let v_air = Vector3::new(
            lim(inflow.v_air_r_mps.x),
            lim(inflow.v_air_r_mps.y),
            lim(inflow.v_air_r_mps.z),
        );
        let d = self.diameter();
        let v_axial = -v_air.x;
        let v_edge_r = Vector3::new(0.0, v_air.y, v_air.z);
        // Components are clamped to ±MAX_INFLOW_MPS, so the plain root cannot overflow.
        // The root is taken where it is used (µ, the capped offset, the H-force magnitude):
        // the derivative alone needs it only above the offset's cap.
        let v_edge2 = v_air.y * v_air.y + v_air.z * v_air.z;
        let v_edge = || sqrt(v_edge2);

        let (thrust, torque) = self.thrust_torque_near(n, v_axial, rho, d, interval);
        let thrust = finite_or_zero(thrust);
        let torque = finite_or_zero(torque);
        let power = finite_or_zero(2.0 * PI * n * torque);

        let nd = n * d;
        let j = if nd > 0.0 {
            finite_or_zero(v_axial / nd)
        } else {
            0.0
        };
        let v_tip = PI * nd;
        let mu = if v_tip > 0.0 {
            finite_or_zero(v_edge() / v_tip)
        } else {
            0.0
        };
        let tip_mach = if speed_of_sound_mps > 0.0 {
            finite_or_zero(v_tip / speed_of_sound_mps)
        } else {
            0.0
        };
        let efficiency = if power > 0.0 {
            finite_or_zero(thrust * v_axial / power)
        } else {
            0.0
        };

        // Thrust-point offset towards the advancing side.
        let k = within(self.thrust_offset_gain, 0.0, f64::MAX); // NaN → 0
        let s = self.spin.sign();
        let offset = if v_tip >= 1.0 && k * k * v_edge2 < v_tip * v_tip {
            // Below the cap (k v_edge < v_tip, compared squared):
            // Δ ê = (k v_edge / v_tip)(v_edge_r / v_edge) D/2 = v_edge_r (k / v_tip) D/2, with
            // neither the root nor a second division (k / v_tip ≤ k as v_tip ≥ 1, and
            // |v_edge_r| k / v_tip < 1).
            let g = k / v_tip * (0.5 * d);
            // r_adv = s (x_r × ê) = s (0, -ê_z, ê_y)
            Vector3::new(0.0, -s * (v_air.z * g), s * (v_air.y * g))
        } else {
            let v_edge = v_edge();
            let kv = k * v_edge;
            let frac = if kv >= v_tip {
                if kv > 0.0 {
                    1.0
                } else {
                    0.0
                }
            } else {
                kv / v_tip // v_tip > kv ≥ 0, so finite and in [0, 1)
            };
            if frac > 0.0 && v_edge > 0.0 {
                // ê = v_edge_r / v_edge (through the reciprocal unless v_edge is subnormal,
                // where it would overflow); |ê_y|, |ê_z| ≤ 1.
                let (e_y, e_z) = if v_edge >= f64::MIN_POSITIVE {
                    let inv = 1.0 / v_edge;
                    (v_air.y * inv, v_air.z * inv)
                } else {
                    (v_air.y / v_edge, v_air.z / v_edge)
                };
                Vector3::new(0.0, -s * e_z, s * e_y) * (frac * 0.5 * d)
            } else {
                Vector3::zeros()
            }
        };
        // d × (F_T x_r) = F_T (0, d_z, -d_y)
        let offset_moment = Vector3::new(0.0, thrust * offset.z, -thrust * offset.y);

        // H-force along the edgewise air velocity.
        let c_h = within(self.h_force_coefficient, 0.0, f64::MAX); // NaN → 0
        let h_scale = finite_or_zero(c_h * rho * n * d * d * d * FRAC_1_PI);
        let h_vec = v_edge_r * h_scale;
        let h_force = finite_or_zero(h_scale * v_edge());

        let reaction = -s * torque;
        RotorLoads {
            force_r_n: Vector3::new(thrust, 0.0, 0.0) + h_vec,
            moment_r_nm: Vector3::new(reaction, 0.0, 0.0) + offset_moment,
            thrust_n: thrust,
            torque_nm: torque,
            shaft_power_w: power,
            h_force_n: h_force,
            thrust_offset_r_m: offset,
            advance_ratio: j,
            edgewise_advance_ratio: mu,
            tip_mach,
            efficiency,
        }
    }

    /// Rotor speed in `[0, max_speed_revps]` [rev/s] at which the thrust equals `thrust_n`
    /// \[N\], at axial inflow `v_axial_mps` [m/s] and density `density_kgpm3` [kg/m³].
    /// Closed form for the linear [B 4.6] and constant models; bisection (with the thrust
    /// continuous in n) for tabulated coefficients, returning a speed within f64
    /// resolution of a crossing. `Some(0.0)` for zero thrust; `None` if the thrust is
    /// negative or not finite, or not reachable at `max_speed_revps`.
    pub fn speed_for_thrust_revps(
        &self,
        thrust_n: f64,
        v_axial_mps: f64,
        density_kgpm3: f64,
        max_speed_revps: f64,
    ) -> Option<f64> {
        if !(thrust_n >= 0.0 && thrust_n.is_finite()) {
            return None;
        }
        let n_max = clamp_or_zero(max_speed_revps, 0.0, MAX_SPEED_REVPS);
        let v = clamp_or_zero(v_axial_mps, -MAX_INFLOW_MPS, MAX_INFLOW_MPS);
        let rho = clamp_or_zero(density_kgpm3, 0.0, MAX_DENSITY_KGPM3);
        let d = self.diameter();
        let within = |n: f64| if n <= n_max { Some(n) } else { None };
        match &self.model {
            ThrustModel::Linear(c) => within(c.speed_for_thrust_revps(thrust_n, v, rho)?),
            ThrustModel::Constant(_) => {
                // F_T = c n² with c = F_T(n = 1)
                let (c, _) = self.thrust_torque(1.0, v, rho, d);
                within(sqrt_ratio(thrust_n, c)?)
            }
            ThrustModel::Coefficient(_) => {
                if thrust_n == 0.0 {
                    return Some(0.0);
                }
                let f = |n: f64| self.thrust_torque(n, v, rho, d).0;
                if f(n_max) < thrust_n {
                    return None;
                }
                // Invariant: f(lo) < F ≤ f(hi), with f(0) = 0 < F.
                let (mut lo, mut hi) = (0.0, n_max);
                for _ in 0..BISECTION_STEPS {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    if f(mid) >= thrust_n {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                Some(hi)
            }
        }
    }
}

/// Rotor speed limited to `[0, MAX_SPEED_REVPS]` [rev/s], NaN → 0.
#[inline(always)]
pub(crate) fn speed_in_range(n_revps: f64) -> f64 {
    within(n_revps, 0.0, MAX_SPEED_REVPS) // NaN → the lower bound, 0
}

/// Air density limited to `[0, MAX_DENSITY_KGPM3]` [kg/m³], NaN → 0.
#[inline(always)]
pub(crate) fn density_in_range(density_kgpm3: f64) -> f64 {
    within(density_kgpm3, 0.0, MAX_DENSITY_KGPM3) // NaN → the lower bound, 0
}

/// `x` limited to `[lo, hi]` (bounds not NaN, `lo ≤ hi`), NaN → 0 (never panics, unlike
/// `f64::clamp`).
#[inline(always)]
fn clamp_or_zero(x: f64, lo: f64, hi: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else {
        within(x, lo, hi)
    }
}

/// `x` if finite, else 0.
#[inline(always)]
fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// `√(f / c)` for finite `f ≥ 0`, finite `c > 0`; `None` otherwise or if not finite.
fn sqrt_ratio(f: f64, c: f64) -> Option<f64> {
    if !(f >= 0.0 && f.is_finite() && c > 0.0 && c.is_finite()) {
        return None;
    }
    let n = sqrt(f / c);
    if n.is_finite() {
        Some(n)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RHO: f64 = 1.225;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// 16-in class linear propeller: 40 N and 1 N·m at 100 rev/s, zero thrust at 28 m/s.
    fn linear(spin: SpinDirection) -> Propeller {
        Propeller {
            diameter_m: 0.4064,
            model: ThrustModel::Linear(LinearCoefficients {
                c_t0_n_per_revps2: 4.0e-3,
                c_tv_n_per_mps_revps2: -4.0e-3 / 28.0,
                c_q0_nm_per_revps2: 1.0e-4,
                c_qv_nm_per_mps_revps2: -1.0e-6,
                reference_density_kgpm3: None,
            }),
            spin,
            thrust_offset_gain: 0.0,
            h_force_coefficient: 0.0,
        }
    }

    fn table(points: &[(f64, f64, f64)]) -> CoefficientTable {
        let mut buf = [CoefficientPoint {
            advance_ratio: 0.0,
            c_t: 0.0,
            c_p: 0.0,
        }; TABLE_CAPACITY];
        for (b, &(j, c_t, c_p)) in buf.iter_mut().zip(points) {
            *b = CoefficientPoint {
                advance_ratio: j,
                c_t,
                c_p,
            };
        }
        CoefficientTable::new(&buf[..points.len()]).unwrap()
    }

    /// Small hand-checkable map, D = 0.4 m.
    fn small_map() -> Propeller {
        Propeller {
            diameter_m: 0.4,
            model: ThrustModel::Coefficient(table(&[
                (0.0, 0.12, 0.05),
                (0.5, 0.08, 0.045),
                (1.0, 0.0, 0.02),
            ])),
            spin: SpinDirection::Clockwise,
            thrust_offset_gain: 0.0,
            h_force_coefficient: 0.0,
        }
    }

    fn axial(v_axial_mps: f64) -> RotorInflow {
        RotorInflow::from_hub_velocity(Vector3::new(v_axial_mps, 0.0, 0.0))
    }

    /// The interpolation written out with a linear search for the interval and a
    /// division for the weight, as a reference for `lookup`'s scan and stored reciprocal.
    fn lookup_by_search(points: &[(f64, f64, f64)], x: f64) -> (f64, f64) {
        let (first, last) = (points[0], points[points.len() - 1]);
        if x.is_nan() || x <= first.0 {
            return (first.1, first.2);
        }
        if x >= last.0 {
            return (last.1, last.2);
        }
        let k = (0..points.len() - 1)
            .find(|&k| x <= points[k + 1].0)
            .unwrap();
        let (a, b) = (points[k], points[k + 1]);
        let w = (x - a.0) / (b.0 - a.0);
        (a.1 + w * (b.1 - a.1), a.2 + w * (b.2 - a.2))
    }

    /// Every table length; at its breakpoints, at J drawn between and beyond them and at
    /// non-finite J: `lookup` against a searched interpolation, and `lookup_near` from
    /// every remembered interval, valid or not, with the bits of `lookup` and the
    /// interval of a search from the first point left behind; then a sweep of J up and
    /// down the table, each lookup starting where the last one ended (as a rotor's does
    /// from one evaluation to the next).
    #[test]
    fn lookup_matches_a_searched_interpolation_and_any_remembered_interval_its_bits() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let bits = |(a, b): (f64, f64)| (a.to_bits(), b.to_bits());
        for n in 1..=TABLE_CAPACITY {
            let mut points = [(0.0, 0.0, 0.0); TABLE_CAPACITY];
            let mut j = -0.3;
            for p in points.iter_mut().take(n) {
                j += 0.01 + uniform();
                *p = (j, 0.2 * uniform() - 0.05, 0.1 * uniform());
            }
            let points = &points[..n];
            let t = table(points);
            let (lo, hi) = (points[0].0 - 0.5, points[n - 1].0 + 0.5);
            let breakpoints = points.iter().map(|p| p.0);
            let between = (0..200).map(|_| lo + (hi - lo) * uniform());
            let special = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1e300, 1e300];
            for x in breakpoints.chain(between).chain(special) {
                let (c_t, c_p) = t.lookup(x);
                let (c_t_ref, c_p_ref) = lookup_by_search(points, x);
                // Reciprocal times difference against a quotient: a few ulps apart.
                assert!(
                    close(c_t, c_t_ref, 1e-14) && close(c_p, c_p_ref, 1e-14),
                    "{n} points, J = {x}: ({c_t}, {c_p}) against ({c_t_ref}, {c_p_ref})"
                );
                let mut fresh = 0;
                let want = bits(t.lookup_near(x, &mut fresh));
                assert_eq!(want, bits((c_t, c_p)));
                for h in (0..TABLE_CAPACITY + 3).chain([usize::MAX - 1, usize::MAX]) {
                    let mut k = h;
                    let got = bits(t.lookup_near(x, &mut k));
                    assert_eq!(got, want, "{n} points, J = {x}, from {h}");
                    assert_eq!(k, fresh, "{n} points, J = {x}, from {h}");
                }
            }
            // Below the table the first point is held exactly (weight 0); above it the
            // last is reached through the last interval's weight (1 to an ulp).
            assert_eq!(t.lookup(lo), (points[0].1, points[0].2));
            let mut k = 0;
            for step in 0..400 {
                let phase = step as f64 / 400.0 * 2.0 * PI;
                let x = lo + (hi - lo) * 0.5 * (1.0 - libm::cos(phase));
                let got = bits(t.lookup_near(x, &mut k));
                assert_eq!(got, bits(t.lookup(x)), "{n} points, J = {x}");
            }
        }
    }

    #[test]
    fn hover_thrust_is_ct0_n_squared_along_plus_x() {
        let p = linear(SpinDirection::Clockwise);
        p.validate().unwrap();
        let l = p.loads(&axial(0.0), 100.0, RHO, 340.0);
        // 4e-3 N s² · (100 rev/s)² = 40 N; 1e-4 · 1e4 = 1 N·m; P = 2π·100·1 W.
        assert!(close(l.thrust_n, 40.0, 1e-12));
        assert!(close(l.torque_nm, 1.0, 1e-12));
        assert!(close(l.shaft_power_w, 200.0 * PI, 1e-9));
        assert_eq!(l.force_r_n, Vector3::new(l.thrust_n, 0.0, 0.0));
        assert!(close(l.moment_r_nm.x, -1.0, 1e-12));
        assert_eq!(l.advance_ratio, 0.0);
        assert_eq!(l.efficiency, 0.0);
        // Tip speed π·100·0.4064 = 127.68 m/s → M = 0.3755 at 340 m/s.
        assert!(close(l.tip_mach, 127.675_2 / 340.0, 1e-5));
    }

    #[test]
    fn linear_thrust_falls_linearly_and_crosses_zero_at_minus_ct0_over_ct() {
        let p = linear(SpinDirection::Clockwise);
        let n = 90.0;
        let f = |v: f64| p.loads(&axial(v), n, RHO, 340.0).thrust_n;
        let f0 = f(0.0);
        // Equal inflow increments give equal thrust decrements.
        let d1 = f(5.0) - f0;
        let d2 = f(10.0) - f(5.0);
        let d3 = f0 - f(-5.0);
        assert!(d1 < 0.0 && close(d1, d2, 1e-9) && close(d1, d3, 1e-9));
        // Zero at v = -c_T0 / c_T = 28 m/s whatever the speed; negative beyond.
        assert!(close(f(28.0), 0.0, 1e-12));
        assert!(close(
            p.loads(&axial(28.0), 30.0, RHO, 340.0).thrust_n,
            0.0,
            1e-12
        ));
        assert!(f(27.0) > 0.0 && f(29.0) < 0.0);
        // Reverse flow (air from behind) raises thrust above static.
        assert!(f(-10.0) > f0);
    }

    #[test]
    fn inflow_convention_hub_moving_forward_is_positive_axial_inflow() {
        let v = 12.0;
        let from_hub = RotorInflow::from_hub_velocity(Vector3::new(v, 1.0, -2.0));
        let from_air = RotorInflow::from_air_velocity(Vector3::new(-v, -1.0, 2.0));
        assert_eq!(from_hub, from_air);
        assert_eq!(from_hub.axial_mps(), v);
        assert_eq!(from_hub.edgewise_r_mps(), Vector3::new(0.0, -1.0, 2.0));
        assert!(close(from_hub.edgewise_mps(), 5f64.sqrt(), 1e-15));
        // Advancing at v reduces the linear propeller's thrust (c_T < 0).
        let p = linear(SpinDirection::Clockwise);
        let moving = p.loads(&from_hub, 100.0, RHO, 340.0).thrust_n;
        assert!(moving < p.loads(&axial(0.0), 100.0, RHO, 340.0).thrust_n);
        let j = p.loads(&from_hub, 100.0, RHO, 340.0).advance_ratio;
        assert!(close(j, v / (100.0 * 0.4064), 1e-12));
    }

    #[test]
    fn linear_density_scaling() {
        let mut p = linear(SpinDirection::Clockwise);
        if let ThrustModel::Linear(c) = &mut p.model {
            c.reference_density_kgpm3 = Some(RHO);
        }
        let l = p.loads(&axial(0.0), 100.0, RHO / 2.0, 340.0);
        assert!(close(l.thrust_n, 20.0, 1e-12) && close(l.torque_nm, 0.5, 1e-12));
        assert_eq!(p.loads(&axial(0.0), 100.0, 0.0, 340.0).thrust_n, 0.0);
        // Without a reference density the constants already contain ρ.
        let q = linear(SpinDirection::Clockwise);
        assert!(close(
            q.loads(&axial(0.0), 100.0, 0.5, 340.0).thrust_n,
            40.0,
            1e-12
        ));
    }

    #[test]
    fn coefficient_model_reproduces_hand_numbers() {
        let p = small_map();
        // n = 50 rev/s, D = 0.4 m, v = 5 m/s → J = 5 / 20 = 0.25: c_T = 0.10, c_P = 0.0475.
        // ρ n² D⁴ = 1.225 · 2500 · 0.0256 = 78.4 N.
        let l = p.loads(&axial(5.0), 50.0, RHO, 340.0);
        assert!(close(l.advance_ratio, 0.25, 1e-15));
        assert!(close(l.thrust_n, 7.84, 1e-12));
        // Q = c_P/(2π) ρ n² D⁵ = 0.0475 · 31.36 / 2π; P = c_P ρ n³ D⁵ = 0.0475 · 1568.
        assert!(close(l.torque_nm, 0.237_077_203_229_687_4, 1e-12));
        assert!(close(l.shaft_power_w, 74.48, 1e-10));
        // η = J c_T / c_P = 0.025 / 0.0475.
        assert!(close(l.efficiency, 0.526_315_789_473_684_2, 1e-12));
        assert!(close(l.tip_mach, 0.184_799_567_858_223_2, 1e-12));
        // Held constant outside the table: J = 2 → c_T = 0; J = -1 → c_T = 0.12.
        assert_eq!(p.loads(&axial(40.0), 50.0, RHO, 340.0).thrust_n, 0.0);
        let back = p.loads(&axial(-20.0), 50.0, RHO, 340.0);
        assert!(close(back.thrust_n, 0.12 * 78.4, 1e-12));
        assert!(close(back.advance_ratio, -1.0, 1e-15));
        assert!(back.efficiency < 0.0); // thrust against the motion
    }

    #[test]
    fn coefficient_model_is_continuous_at_table_points() {
        let p = small_map();
        let n = 50.0;
        for (j_node, ct) in [(0.5, 0.08), (1.0, 0.0), (0.0, 0.12)] {
            let v = j_node * n * 0.4;
            let at = p.loads(&axial(v), n, RHO, 340.0).thrust_n;
            assert!(close(at, ct * 78.4, 1e-12), "node J = {j_node}");
            for dv in [1e-9, -1e-9] {
                let near = p.loads(&axial(v + dv), n, RHO, 340.0).thrust_n;
                // Largest slope: |dc_T/dJ| = 0.16 per unit J, dJ = dv / 20.
                assert!(close(near, at, 0.16 * 78.4 * 1e-9 / 20.0 * 1.01 + 1e-15));
            }
        }
    }

    #[test]
    fn zero_thrust_at_j_0_5716_for_the_16_inch_map() {
        // [B §6]: the 16-in propeller makes thrust only up to J ≈ 0.5716. A map with
        // c_T linear in J through zero there, tabulated at 0.2 steps.
        let j0 = 0.5716;
        let ct = |j: f64| 0.09 * (1.0 - j / j0);
        let pts: [(f64, f64, f64); 5] =
            core::array::from_fn(|i| (0.2 * i as f64, ct(0.2 * i as f64), 0.04));
        let p = Propeller {
            diameter_m: 0.4064,
            model: ThrustModel::Coefficient(table(&pts)),
            spin: SpinDirection::CounterClockwise,
            thrust_offset_gain: 0.0,
            h_force_coefficient: 0.0,
        };
        let n = 120.0;
        let v0 = j0 * n * 0.4064; // 27.88 m/s: "no thrust above about 28 m/s"
        assert!(close(v0, 27.875, 0.01));
        let f_static = p.loads(&axial(0.0), n, RHO, 340.0).thrust_n;
        assert!(close(
            f_static,
            0.09 * RHO * n * n * 0.4064f64.powi(4),
            1e-9
        ));
        let at = p.loads(&axial(v0), n, RHO, 340.0);
        assert!(close(at.advance_ratio, j0, 1e-12));
        assert!(at.thrust_n.abs() < 1e-9 * f_static);
        assert!(p.loads(&axial(0.99 * v0), n, RHO, 340.0).thrust_n > 0.0);
        assert!(p.loads(&axial(1.01 * v0), n, RHO, 340.0).thrust_n < 0.0);
    }

    #[test]
    fn power_never_below_momentum_theory_ideal() {
        // A plausible map (peak η ≈ 0.75). Actuator disc: P_ideal = T (V + v_i),
        // v_i = -V/2 + √(V²/4 + T / (2 ρ A)), A = π D² / 4.
        let d = 0.5;
        let p = Propeller {
            diameter_m: d,
            model: ThrustModel::Coefficient(table(&[
                (0.0, 0.11, 0.050),
                (0.2, 0.10, 0.050),
                (0.4, 0.085, 0.047),
                (0.6, 0.06, 0.045),
                (0.8, 0.03, 0.032),
            ])),
            spin: SpinDirection::Clockwise,
            thrust_offset_gain: 0.0,
            h_force_coefficient: 0.0,
        };
        let area = PI * d * d / 4.0;
        let n = 80.0;
        let mut checked = 0;
        for i in 0..=40 {
            let v = 0.8 * n * d * i as f64 / 40.0;
            let l = p.loads(&axial(v), n, RHO, 340.0);
            assert!(l.thrust_n > 0.0);
            let vi = -v / 2.0 + (v * v / 4.0 + l.thrust_n / (2.0 * RHO * area)).sqrt();
            let ideal = l.thrust_n * (v + vi);
            assert!(
                l.shaft_power_w >= ideal,
                "V = {v}: {} < {ideal}",
                l.shaft_power_w
            );
            assert!((0.0..1.0).contains(&l.efficiency));
            checked += 1;
        }
        assert_eq!(checked, 41);
        // Hover figure of merit of the linear propeller: T^1.5 / √(2ρA) / P ∈ (0, 1).
        let q = linear(SpinDirection::Clockwise);
        let l = q.loads(&axial(0.0), 100.0, RHO, 340.0);
        let a16 = PI * 0.4064 * 0.4064 / 4.0;
        let fm = l.thrust_n.powf(1.5) / (2.0 * RHO * a16).sqrt() / l.shaft_power_w;
        assert!(fm > 0.5 && fm < 1.0, "FM = {fm}");
    }

    #[test]
    fn constant_coefficient_model_matches_s33_with_disc_area() {
        // [S] vehicle coefficients; radius is not published, take R = 1.5 m.
        let (c_t, c_q, r) = (1.0e-2, 6.3e-4, 1.5);
        let p = Propeller {
            diameter_m: 2.0 * r,
            model: ThrustModel::Constant(ConstantCoefficients { c_t, c_q }),
            spin: SpinDirection::CounterClockwise,
            thrust_offset_gain: 0.0,
            h_force_coefficient: 0.0,
        };
        p.validate().unwrap();
        let n = 10.0;
        let omega = 2.0 * PI * n; // 62.83 rad/s, tip speed 94.25 m/s
        let area = PI * r * r;
        let l = p.loads(&axial(30.0), n, RHO, 340.0);
        let thrust = c_t * RHO * area * (omega * r) * (omega * r);
        assert!(close(thrust, 769.14, 0.01)); // hand value
        assert!(close(l.thrust_n, thrust, 1e-9));
        let torque = c_q * RHO * area * (omega * r) * (omega * r) * r;
        assert!(close(l.torque_nm, torque, 1e-9));
        // [S 33] as written, C_Q ρ R⁵ Ω², is smaller by exactly π.
        let s33 = c_q * RHO * r.powi(5) * omega * omega;
        assert!(close(l.torque_nm / s33, PI, 1e-12));
        // CCW: reaction torque +Q along x_r.
        assert!(close(l.moment_r_nm.x, torque, 1e-9));
        // The documented caveat: with these coefficients the hover figure of merit
        // C_T^1.5 / (√2 C_Q) exceeds 1 (power below the momentum-theory minimum).
        let h = p.loads(&axial(0.0), n, RHO, 340.0);
        let fm = h.thrust_n.powf(1.5) / (2.0 * RHO * area).sqrt() / h.shaft_power_w;
        assert!(close(fm, c_t.powf(1.5) / (2f64.sqrt() * c_q), 1e-9));
        assert!(fm > 1.0);
        // Round trip of the speed helper.
        let back = p.speed_for_thrust_revps(thrust, 0.0, RHO, 50.0).unwrap();
        assert!(close(back, n, 1e-12));
    }

    #[test]
    fn spin_direction_signs() {
        let cw = linear(SpinDirection::Clockwise);
        let ccw = linear(SpinDirection::CounterClockwise);
        let inflow = axial(5.0);
        let a = cw.loads(&inflow, 80.0, RHO, 340.0);
        let b = ccw.loads(&inflow, 80.0, RHO, 340.0);
        assert!(a.torque_nm > 0.0);
        assert!(close(a.moment_r_nm.x, -a.torque_nm, 1e-15));
        assert!(close(b.moment_r_nm.x, a.torque_nm, 1e-15));
        assert_eq!(a.force_r_n, b.force_r_n);
        assert!(a.force_r_n.x > 0.0 && a.force_r_n.y == 0.0 && a.force_r_n.z == 0.0);
        // CW seen looking along +x_r = right-handed rotation about +x_r.
        let w = SpinDirection::Clockwise.angular_velocity_r_radps(80.0);
        assert!(close(w.x, 160.0 * PI, 1e-12) && w.y == 0.0 && w.z == 0.0);
        let w = SpinDirection::CounterClockwise.angular_velocity_r_radps(80.0);
        assert!(close(w.x, -160.0 * PI, 1e-12));
        // The reaction opposes the motor's drive: its moment is antiparallel to ω.
        for p in [cw, ccw] {
            let l = p.loads(&inflow, 80.0, RHO, 340.0);
            assert!(l.moment_r_nm.dot(&p.spin.angular_velocity_r_radps(80.0)) < 0.0);
        }
        // Windmilling (Q < 0 at high inflow): the reaction reverses, no power absorbed.
        let wm = cw.loads(&axial(150.0), 80.0, RHO, 340.0);
        assert!(wm.torque_nm < 0.0 && wm.moment_r_nm.x > 0.0);
        assert!(wm.shaft_power_w < 0.0 && wm.efficiency == 0.0);
    }

    #[test]
    fn thrust_point_moves_to_the_advancing_blade() {
        let (n, d, v_edge) = (50.0, 0.4, 10.0);
        let v_tip = PI * n * d; // 62.83 m/s, μ = 0.159
        for spin in [SpinDirection::Clockwise, SpinDirection::CounterClockwise] {
            let mut p = small_map();
            p.spin = spin;
            p.thrust_offset_gain = 1.0;
            let omega = spin.angular_velocity_r_radps(n);
            for k in 0..8 {
                let th = k as f64 * PI / 4.0 + 0.1;
                let air = Vector3::new(-3.0, v_edge * th.cos(), v_edge * th.sin());
                let l = p.loads(&RotorInflow::from_air_velocity(air), n, RHO, 340.0);
                // Brute force: blade azimuth where the blade tip sees the fastest air.
                let mut best = (0.0, Vector3::zeros());
                for deg in 0..3600 {
                    let psi = deg as f64 * PI / 1800.0;
                    let r = Vector3::new(0.0, psi.cos(), psi.sin()) * (d / 2.0);
                    let rel = (air - omega.cross(&r)).norm();
                    if rel > best.0 {
                        best = (rel, r.normalize());
                    }
                }
                let dir = l.thrust_offset_r_m.normalize();
                assert!(
                    dir.dot(&best.1) > (0.2f64).to_radians().cos(),
                    "{spin:?} {k}"
                );
                // Magnitude k μ D/2, and the moment is offset × thrust.
                let mu = v_edge / v_tip;
                assert!(close(l.edgewise_advance_ratio, mu, 1e-12));
                assert!(close(l.thrust_offset_r_m.norm(), mu * d / 2.0, 1e-12));
                assert_eq!(l.thrust_offset_r_m.x, 0.0);
                let arm = l
                    .thrust_offset_r_m
                    .cross(&Vector3::new(l.thrust_n, 0.0, 0.0));
                let m = l.moment_r_nm - Vector3::new(-spin.sign() * l.torque_nm, 0.0, 0.0);
                assert!((m - arm).norm() < 1e-12);
            }
        }
        // Capped at D/2 (worst case of [B 3.21]) once k μ ≥ 1.
        let mut p = small_map();
        p.thrust_offset_gain = 1.0;
        let fast = RotorInflow::from_air_velocity(Vector3::new(0.0, 2.0 * v_tip, 0.0));
        let l = p.loads(&fast, n, RHO, 340.0);
        assert!(close(l.thrust_offset_r_m.norm(), d / 2.0, 1e-12));
        // Zero gain disables it; no edgewise flow, no offset.
        p.thrust_offset_gain = 0.0;
        let l = p.loads(&fast, n, RHO, 340.0);
        assert_eq!(l.thrust_offset_r_m, Vector3::zeros());
        assert_eq!(l.moment_r_nm.y, 0.0);
        assert_eq!(l.moment_r_nm.z, 0.0);
    }

    #[test]
    fn h_force_follows_the_edgewise_air() {
        let mut p = small_map();
        p.h_force_coefficient = 0.01;
        // Hub moving towards -y at 10 m/s: the air comes along +y.
        let inflow = RotorInflow::from_hub_velocity(Vector3::new(0.0, -10.0, 0.0));
        let l = p.loads(&inflow, 50.0, RHO, 340.0);
        // c_H ρ n² D⁴ μ = 0.01 · 78.4 · 10 / (π · 50 · 0.4).
        assert!(close(l.h_force_n, 0.124_777_475_384_046, 1e-12));
        assert!(close(l.force_r_n.y, l.h_force_n, 1e-15));
        assert_eq!(l.force_r_n.z, 0.0);
        // Opposes the hub's edgewise motion.
        assert!(l.force_r_n.dot(&Vector3::new(0.0, -10.0, 0.0)) < 0.0);
        p.h_force_coefficient = 0.0;
        assert_eq!(p.loads(&inflow, 50.0, RHO, 340.0).h_force_n, 0.0);
    }

    #[test]
    fn no_nan_anywhere() {
        let mut props = [linear(SpinDirection::Clockwise), small_map(), small_map()];
        props[2].model = ThrustModel::Constant(ConstantCoefficients {
            c_t: 1.0e-2,
            c_q: 6.3e-4,
        });
        if let ThrustModel::Linear(c) = &mut props[0].model {
            c.reference_density_kgpm3 = Some(RHO);
        }
        for p in &mut props {
            p.thrust_offset_gain = 2.0;
            p.h_force_coefficient = 0.02;
        }
        let speeds = [
            0.0,
            5e-324,
            1e-300,
            1e-9,
            1e-3,
            100.0,
            1e5,
            1e12,
            f64::MAX,
            f64::INFINITY,
            -50.0,
            -1e-300,
            -f64::INFINITY,
            f64::NAN,
        ];
        let comps = [-100.0, -30.0, -1.0, -1e-300, 0.0, 1e-300, 1.0, 30.0, 100.0];
        let extra = [1e6, -1e300, f64::INFINITY, f64::NAN];
        let rhos = [
            0.0,
            1e-300,
            1.225,
            10.0,
            -1.0,
            1e300,
            f64::INFINITY,
            f64::NAN,
        ];
        let sounds = [340.0, 0.0, -1.0, 1e-320, f64::NAN];
        let mut count = 0usize;
        for p in &props {
            p.validate().unwrap();
            for &n in &speeds {
                for &x in comps.iter().chain(&extra) {
                    for &e in comps.iter().chain(&extra).step_by(2) {
                        for (&rho, &a) in rhos.iter().zip(sounds.iter().cycle()) {
                            let v = Vector3::new(x, e, -0.5 * e);
                            let l = p.loads(&RotorInflow::from_air_velocity(v), n, rho, a);
                            let all = [
                                l.thrust_n,
                                l.torque_nm,
                                l.shaft_power_w,
                                l.h_force_n,
                                l.advance_ratio,
                                l.edgewise_advance_ratio,
                                l.tip_mach,
                                l.efficiency,
                            ];
                            let vecs = [l.force_r_n, l.moment_r_nm, l.thrust_offset_r_m];
                            assert!(
                                all.iter().all(|v| v.is_finite())
                                    && vecs.iter().all(|v| v.iter().all(|c| c.is_finite())),
                                "{:?} n={n} v={v:?} rho={rho} a={a}: {l:?}",
                                p.model
                            );
                            if n.is_nan() || n <= 0.0 {
                                // n ≤ 0 and NaN: the n → 0 limit.
                                assert_eq!(l.force_r_n, Vector3::zeros());
                                assert_eq!(l.moment_r_nm, Vector3::zeros());
                            }
                            count += 1;
                        }
                    }
                }
            }
        }
        assert!(count > 10_000);
    }

    #[test]
    fn speed_helpers() {
        assert_eq!(hover_speed_revps(40.0, 4.0e-3), Some(100.0));
        assert_eq!(hover_speed_revps(0.0, 4.0e-3), Some(0.0));
        for (f, c) in [
            (-1.0, 4e-3),
            (1.0, 0.0),
            (1.0, -1.0),
            (f64::NAN, 1.0),
            (1.0, f64::NAN),
            (f64::INFINITY, 1.0),
            (1.0, f64::INFINITY),
        ] {
            assert_eq!(hover_speed_revps(f, c), None, "F = {f}, c = {c}");
        }
        let p = linear(SpinDirection::Clockwise);
        let ThrustModel::Linear(c) = p.model else {
            unreachable!()
        };
        // [B 4.6] at 14 m/s: c_T0 + c_T V = 2e-3 → n = √(20 / 2e-3) = 100 rev/s.
        let n = c.speed_for_thrust_revps(20.0, 14.0, RHO).unwrap();
        assert!(close(n, 100.0, 1e-12));
        assert!(close(
            p.loads(&axial(14.0), n, RHO, 340.0).thrust_n,
            20.0,
            1e-9
        ));
        assert_eq!(c.speed_for_thrust_revps(20.0, 28.0, RHO), None);
        assert_eq!(c.speed_for_thrust_revps(20.0, 40.0, RHO), None);
        assert_eq!(p.speed_for_thrust_revps(20.0, 14.0, RHO, 99.0), None);
        // Tabulated map: bisection lands on the requested thrust.
        let m = small_map();
        for (f, v) in [(5.0, 5.0), (0.5, 12.0), (9.0, -3.0)] {
            let n = m.speed_for_thrust_revps(f, v, RHO, 200.0).unwrap();
            let got = m.loads(&axial(v), n, RHO, 340.0).thrust_n;
            assert!(close(got, f, 1e-9), "F = {f}, v = {v}: {got} at {n}");
        }
        assert_eq!(m.speed_for_thrust_revps(0.0, 5.0, RHO, 200.0), Some(0.0));
        assert_eq!(m.speed_for_thrust_revps(1e6, 5.0, RHO, 200.0), None);
        assert_eq!(m.speed_for_thrust_revps(-1.0, 5.0, RHO, 200.0), None);
        assert_eq!(m.speed_for_thrust_revps(5.0, 5.0, 0.0, 200.0), None);
        assert_eq!(
            m.speed_for_thrust_revps(5.0, f64::NAN, f64::NAN, f64::NAN),
            None
        );
    }

    #[test]
    fn table_validation() {
        let pt = |j| CoefficientPoint {
            advance_ratio: j,
            c_t: 0.1,
            c_p: 0.05,
        };
        assert_eq!(CoefficientTable::new(&[]), Err(PropellerError::EmptyTable));
        let many = [pt(0.0); TABLE_CAPACITY + 1];
        assert_eq!(
            CoefficientTable::new(&many),
            Err(PropellerError::TableTooLong)
        );
        assert_eq!(
            CoefficientTable::new(&[pt(0.0), pt(0.0)]),
            Err(PropellerError::TableNotIncreasing)
        );
        assert_eq!(
            CoefficientTable::new(&[pt(0.5), pt(0.2)]),
            Err(PropellerError::TableNotIncreasing)
        );
        assert_eq!(
            CoefficientTable::new(&[pt(f64::NAN)]),
            Err(PropellerError::NonFiniteCoefficient)
        );
        let full: [CoefficientPoint; TABLE_CAPACITY] = core::array::from_fn(|i| pt(i as f64));
        let t = CoefficientTable::new(&full).unwrap();
        assert_eq!(t.len(), TABLE_CAPACITY);
        assert!(!t.is_empty());
        assert_eq!(t.point(3), Some(pt(3.0)));
        assert_eq!(t.point(TABLE_CAPACITY), None);
        // A single point is a constant map.
        let one = CoefficientTable::new(&[pt(0.3)]).unwrap();
        assert_eq!(one.lookup(-5.0), (0.1, 0.05));
        assert_eq!(one.lookup(f64::NAN), (0.1, 0.05));
        let mut p = small_map();
        p.diameter_m = 0.0;
        assert_eq!(p.validate(), Err(PropellerError::NonPositiveDiameter));
        let mut p = small_map();
        p.thrust_offset_gain = -1.0;
        assert_eq!(p.validate(), Err(PropellerError::InvalidEdgewiseParameter));
        let mut p = linear(SpinDirection::Clockwise);
        if let ThrustModel::Linear(c) = &mut p.model {
            c.reference_density_kgpm3 = Some(0.0);
        }
        assert_eq!(
            p.validate(),
            Err(PropellerError::NonPositiveReferenceDensity)
        );
    }
}
