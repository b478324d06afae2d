//! Airframe aerodynamics: air data, the coefficient model of [B §3.3] (METHODS §1.2) with
//! data-driven control surfaces, rate damping and a full-circle stall model.
//!
//! # Frames and signs
//! Body axes `b`: x forward, y right, z down. `v_air_b = (u, v, w)` is the velocity of the
//! aerodynamic reference point relative to the air (body velocity minus wind), in body
//! axes. Wind axes `w`: `x_w` along `v_air`, `z_w` in the body x–z plane, `y_w = z_w × x_w`.
//!
//! # Air data [B 3.3–3.4]
//! `V = |v_air|`, `α = atan2(w, u)`, `β = asin(v / V)` (argument clamped to [−1, 1];
//! `α = β = 0` at `V = 0`), `q̄ = ½ ρ V²`. Positive α: flow from below (nose up);
//! positive β: flow from the right.
//!
//! # Static coefficients
//! [B 3.5–3.7] for attached flow, with the project's bounded extensions (marked *):
//! - linear lift `C_L,lin = c_l0 + c_l α`; flat plate* `C_L,fp = 2 sin α cos α`;
//! - drag `C_D,α = c_d0 + σ c_d (c_l α)² + (1 − σ) c_d90 sin²α` ([B §3.3]'s polar for σ = 1,
//!   minimum drag at α = 0, plus the flat-plate drag* `c_d90 sin²α`);
//! - pitch `C_m,α = σ (c_p c_l α + c_p0) + (1 − σ) c_p90 sin α`*;
//! - stall blend* `C_L,α = σ C_L,lin + (1 − σ) C_L,fp`, with the attached-flow weight
//!   `σ(α) = (s(α) − s(π)) / (s(0) − s(π))`, `s(α) = S(M (α_s − α)) · S(M (α_s + α))`,
//!   `S(x) = 1 / (1 + e^(−x))`. `s` is the Beard–McLain blend written as a product of two
//!   logistic functions (`1 − σ_BM = s`); the normalization makes `σ(0) = 1` and
//!   `σ(±π) = 0` exactly, so every coefficient is continuous and 2π-periodic in α (if
//!   `s(0) − s(π) ≤ 10⁻⁹`, e.g. M ≤ 0, the flat plate is used: σ = 0).
//!   `σ ≈ 1` for `|α| ≪ α_s`, `σ ≈ 0` beyond stall; the 10–90 % transition is
//!   `≈ 4.4 / M` wide, and C_L peaks a little below α_s, rounded (for M = 50 /rad,
//!   α_s = 15°, c_l = 4.8 /rad: at 12.7°, 8 % below the linear value there);
//! - sideslip (bounded*, odd/even in β so the model is mirror-symmetric):
//!   the longitudinal coefficients use the dynamic pressure of the flow in the plane of
//!   symmetry, `q̄ cos²β`, and sideways flow adds drag:
//!   `C_L = cos²β C_L,α`, `C_D = cos²β C_D,α + sin²β c_dβ90`, `C_m = cos²β C_m,α`,
//!   `C_Y = c_s sin β cos β`, `C_l = c_r sin β`, `C_n = c_y sin β`.
//!   For small β these reduce to [B §3.3]'s `c_s β`, `c_r β`, `c_y β`; at `β = ±90°` nothing
//!   depends on α, so the loads stay continuous where α is undefined.
//!
//! # Control surfaces (data-driven)
//! Each surface `k` with deflection `δ_k` \[rad\] adds, with the effective deflection
//! `δ'_k = δ_k` for `δ_k ≥ 0` and `δ'_k = g_k δ_k` for `δ_k < 0`:
//! `ΔC_l = e_l,k δ'`, `ΔC_m = e_m,k δ'`, `ΔC_n = e_n,k δ'`, `ΔC_L = cos²β e_L,k δ'`,
//! `ΔC_Y = cos²β e_Y,k δ'`, `ΔC_D = e_D,k δ'²`. With the surfaces
//! (A_L, A_R, E, R) and `e_(l,m,n)` the columns of [B §3.3]'s
//! `E = [[c_ra, −c_ra, 0, 0], [c_pa, c_pa, c_pe, 0], [c_ya, −c_ya, 0, c_yr]]` this is
//! `q̄ A b · E · (ΔA_L, ΔA_R, ΔE, ΔR)` (pitch referenced to the chord, see below).
//! Recommended deflection sign: positive = trailing edge down for horizontal surfaces
//! (ailerons, elevator, flaps, V-tail ruddervators) and trailing edge left for a vertical
//! rudder. Then `c_ra > 0` (left aileron down rolls right), `c_pe < 0` (elevator down
//! pitches nose down), `c_yr < 0` (rudder left yaws nose left), `c_ya < 0` (adverse yaw).
//! The sign lives in the data; the code has no notion of surface names.
//! Aileron up/down asymmetry: `g_k ≠ 1` models a surface whose upward travel is less (or
//! more) effective. [B §3.3] compensates it so the slope is the same both ways; the mixer does
//! this by commanding `δ_cmd = δ_des / g_k` for `δ_des < 0`, which makes `δ' = δ_des`.
//!
//! # Rate damping (project extension)
//! With `p̂ = p b / 2V`, `q̂ = q c / 2V`, `r̂ = r b / 2V` and `Q = ½ ρ V A`:
//! `L_d = q̄ A b (C_lp p̂ + C_lr r̂) = Q b (b/2) (C_lp p + C_lr r)`,
//! `M_d = Q c (c/2) C_mq q`, `N_d = Q b (b/2) (C_np p + C_nr r)` — no division by V, so
//! the damping is finite and continuous (→ 0) as V → 0.
//!
//! # Loads
//! `F_w = (−D, Y, −L) = q̄ A (−C_D, C_Y, −C_L)`; into body axes by [B 3.25]
//! `F_b = C_bw F_w`, `C_bw = R_y(α) R_z(β)ᵀ` (frame rotations), whose columns are
//! `x_w = (cα cβ, sβ, sα cβ)` (= `v_air / V`), `y_w = (−cα sβ, cβ, −sα sβ)`,
//! `z_w = (−sα, 0, cα)`. Drag opposes `v_air`; lift and side force are perpendicular to it;
//! lift points up (−z body) for positive α. Moments about the aerodynamic reference point:
//! `M_ref = q̄ A (b C_l, c C_m, b C_n) + (L_d, M_d, N_d)`; transferred to the body origin:
//! `M_b = M_ref + r_ref × F_b` with `r_ref` the reference point in body axes.
//! Note: [B §3.3] references the pitching moment to the span b; here it is the chord c
//! (convert a [B §3.3] value as `c_p = c_p,B b / c`, likewise `c_p0`, `c_pa`, `c_pe`).
use libm::{asin, atan2, exp, sincos, sqrt};
use nalgebra::Vector3;

/// Maximum number of control surfaces in a [`ControlSurfaces`] list.
pub const MAX_SURFACES: usize = 8;

/// Air data at the aerodynamic reference point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirData {
    /// Air-relative velocity in body axes (body velocity minus wind) [m/s].
    pub v_air_b_mps: Vector3<f64>,
    /// True airspeed `V = |v_air|` [m/s].
    pub airspeed_mps: f64,
    /// Angle of attack `α = atan2(w, u)` \[rad\], in [−π, π]; 0 when V = 0.
    pub alpha_rad: f64,
    /// Sideslip angle `β = asin(v / V)` \[rad\], in [−π/2, π/2]; 0 when V = 0.
    pub beta_rad: f64,
    /// Air density ρ [kg/m³].
    pub density_kgpm3: f64,
    /// Dynamic pressure `q̄ = ½ ρ V²` \[Pa\].
    pub dynamic_pressure_pa: f64,
}

impl AirData {
    /// True airspeed `V = |v_air_b|` [m/s] of the air-relative velocity (body axes, m/s).
    pub fn airspeed_of(v_air_b_mps: &Vector3<f64>) -> f64 {
        let (u, v, w) = (v_air_b_mps.x, v_air_b_mps.y, v_air_b_mps.z);
        sqrt(u * u + v * v + w * w)
    }

    /// Air data from the air-relative body velocity `v_air_b_mps` [m/s] (body axes) and
    /// the air density `density_kgpm3` [kg/m³]. Safe at zero airspeed (α = β = 0).
    pub fn new(v_air_b_mps: Vector3<f64>, density_kgpm3: f64) -> Self {
        let (u, v, w) = (v_air_b_mps.x, v_air_b_mps.y, v_air_b_mps.z);
        let airspeed_mps = Self::airspeed_of(&v_air_b_mps);
        let (alpha_rad, beta_rad) = if airspeed_mps > 0.0 {
            (atan2(w, u), asin((v / airspeed_mps).clamp(-1.0, 1.0)))
        } else {
            (0.0, 0.0)
        };
        Self {
            v_air_b_mps,
            airspeed_mps,
            alpha_rad,
            beta_rad,
            density_kgpm3,
            dynamic_pressure_pa: 0.5 * density_kgpm3 * airspeed_mps * airspeed_mps,
        }
    }
}

/// Effectiveness of one control surface: coefficient increments per radian of effective
/// deflection (see the module header). Moment increments use the reference lengths of
/// [`AeroParams`]: span for roll and yaw, chord for pitch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlSurface {
    /// Rolling-moment coefficient increment `ΔC_l / δ'` [1/rad] ([B §3.3] `c_ra`, `−c_ra`).
    pub roll_per_rad: f64,
    /// Pitching-moment coefficient increment `ΔC_m / δ'` [1/rad] ([B §3.3] `c_pa`, `c_pe`).
    pub pitch_per_rad: f64,
    /// Yawing-moment coefficient increment `ΔC_n / δ'` [1/rad] ([B §3.3] `c_ya`, `c_yr`).
    pub yaw_per_rad: f64,
    /// Lift coefficient increment `ΔC_L / δ'` [1/rad] (scaled by cos²β).
    pub lift_per_rad: f64,
    /// Side-force coefficient increment `ΔC_Y / δ'` [1/rad] (wind axes, +y_w; scaled by
    /// cos²β).
    pub side_force_per_rad: f64,
    /// Drag coefficient increment `ΔC_D / δ'²` [1/rad²]; keep ≥ 0 so drag stays dissipative.
    pub drag_per_rad2: f64,
    /// Effect of negative deflections relative to positive ones, `g` \[1\]: `δ' = g δ` for
    /// `δ < 0`. 1 for a symmetric surface.
    pub negative_deflection_scale: f64,
}

impl ControlSurface {
    /// A surface with no effect.
    pub const ZERO: Self = Self {
        roll_per_rad: 0.0,
        pitch_per_rad: 0.0,
        yaw_per_rad: 0.0,
        lift_per_rad: 0.0,
        side_force_per_rad: 0.0,
        drag_per_rad2: 0.0,
        negative_deflection_scale: 1.0,
    };

    /// A symmetric surface producing only moments: coefficient increments per radian
    /// `roll_per_rad`, `pitch_per_rad`, `yaw_per_rad` [1/rad] (one column of [B §3.3]'s E).
    pub const fn moments(roll_per_rad: f64, pitch_per_rad: f64, yaw_per_rad: f64) -> Self {
        Self {
            roll_per_rad,
            pitch_per_rad,
            yaw_per_rad,
            ..Self::ZERO
        }
    }

    /// Effective deflection `δ'` \[rad\] for a deflection `deflection_rad` \[rad\].
    pub fn effective_deflection_rad(&self, deflection_rad: f64) -> f64 {
        if deflection_rad < 0.0 {
            self.negative_deflection_scale * deflection_rad
        } else {
            deflection_rad
        }
    }
}

/// Error of [`ControlSurfaces::try_push`] and [`ControlSurfaces::from_slice`]: more than
/// [`MAX_SURFACES`] surfaces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TooManySurfaces;

/// A fixed-capacity list of control surfaces (no heap). Deflections passed to [`loads`]
/// are in the same order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlSurfaces {
    /// Storage; only the first `count` entries are used.
    pub surfaces: [ControlSurface; MAX_SURFACES],
    /// Number of surfaces in use; values above [`MAX_SURFACES`] are treated as
    /// [`MAX_SURFACES`].
    pub count: usize,
}

impl Default for ControlSurfaces {
    fn default() -> Self {
        Self::new()
    }
}

impl ControlSurfaces {
    /// An empty list.
    pub const fn new() -> Self {
        Self {
            surfaces: [ControlSurface::ZERO; MAX_SURFACES],
            count: 0,
        }
    }

    /// A list holding `surfaces` in order, or an error if there are more than
    /// [`MAX_SURFACES`].
    pub fn from_slice(surfaces: &[ControlSurface]) -> Result<Self, TooManySurfaces> {
        let mut list = Self::new();
        for s in surfaces {
            list.try_push(*s)?;
        }
        Ok(list)
    }

    /// Appends `surface`, or returns an error if the list is full.
    pub fn try_push(&mut self, surface: ControlSurface) -> Result<(), TooManySurfaces> {
        let n = self.len();
        match self.surfaces.get_mut(n) {
            Some(slot) => {
                *slot = surface;
                self.count = n + 1;
                Ok(())
            }
            None => Err(TooManySurfaces),
        }
    }

    /// Number of surfaces in use.
    pub fn len(&self) -> usize {
        self.count.min(MAX_SURFACES)
    }

    /// `true` if there are no surfaces.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The surfaces in use, in order.
    pub fn as_slice(&self) -> &[ControlSurface] {
        self.surfaces.get(..self.len()).unwrap_or(&[])
    }
}

/// Parameters of the airframe aerodynamics. Symbols of [B §3.3] as `(B: …)`; all
/// coefficients are dimensionless and referenced to `reference_area_m2` (forces), span
/// (roll, yaw) and chord (pitch).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AeroParams {
    /// Reference (wing) area A \[m²\].
    pub reference_area_m2: f64,
    /// Reference span b \[m\] (rolling and yawing moments, p and r damping).
    pub span_m: f64,
    /// Reference (mean aerodynamic) chord c \[m\] (pitching moment, q damping).
    pub chord_m: f64,
    /// Aerodynamic reference point in body axes, from the body origin \[m\]; the moments of
    /// the coefficients are about this point.
    pub reference_point_b_m: Vector3<f64>,
    /// Drag coefficient at α = β = 0 (B: `c_d0`) \[1\].
    pub c_d0: f64,
    /// Induced-drag factor (B: `c_d`) \[1\]: attached-flow drag `c_d (c_l α)²`.
    pub c_d: f64,
    /// Lift-curve slope (B: `c_l`) [1/rad].
    pub c_l_per_rad: f64,
    /// Lift coefficient at α = 0 (B: `c_l0`) \[1\].
    pub c_l0: f64,
    /// Side-force slope (B: `c_s`) [1/rad] (`C_Y ≈ c_s β`; negative for a stable airframe).
    pub c_s_per_rad: f64,
    /// Rolling-moment slope, dihedral effect (B: `c_r`) [1/rad] (`C_l ≈ c_r β`; usually < 0).
    pub c_r_per_rad: f64,
    /// Pitching moment per unit linear lift (B: `c_p`) \[1\] (`C_m ≈ c_p c_l α + c_p0`;
    /// negative for static stability, ≈ −static margin in chords).
    pub c_p: f64,
    /// Pitching-moment coefficient at α = 0 (B: `c_p0`) \[1\].
    pub c_p0: f64,
    /// Yawing-moment slope, weathercock stability (B: `c_y`) [1/rad] (`C_n ≈ c_y β`; > 0 for
    /// a stable airframe).
    pub c_y_per_rad: f64,
    /// Flat-plate drag coefficient at α = ±90° \[1\] (typically 1.2–2), added to `c_d0`.
    pub c_d90: f64,
    /// Drag coefficient in purely sideways flow, β = ±90° \[1\].
    pub c_d_beta90: f64,
    /// Pitching-moment coefficient of the stalled airframe at α = 90° \[1\]
    /// (`C_m,fp = c_p90 sin α`; negative = nose-down, restoring).
    pub c_p90: f64,
    /// Stall angle α_s \[rad\] (> 0, below π/2); centre of the blend to flat-plate flow.
    pub alpha_stall_rad: f64,
    /// Blend sharpness M [1/rad] (> 0); transition width ≈ 4.4 / M rad.
    pub stall_sharpness_per_rad: f64,
    /// Roll damping C_lp [1/rad] (per unit `p b / 2V`; negative).
    pub c_lp: f64,
    /// Roll due to yaw rate C_lr [1/rad] (per unit `r b / 2V`).
    pub c_lr: f64,
    /// Pitch damping C_mq [1/rad] (per unit `q c / 2V`; negative).
    pub c_mq: f64,
    /// Yaw due to roll rate C_np [1/rad] (per unit `p b / 2V`).
    pub c_np: f64,
    /// Yaw damping C_nr [1/rad] (per unit `r b / 2V`; negative).
    pub c_nr: f64,
    /// Control surfaces, in the order of the deflection slice passed to [`loads`].
    pub surfaces: ControlSurfaces,
}

/// Aerodynamic loads and the coefficients behind them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AeroLoads {
    /// Total aerodynamic force in body axes \[N\].
    pub force_b_n: Vector3<f64>,
    /// Total aerodynamic moment about the body origin, body axes [N·m]
    /// (`moment_ref_b_nm + reference_point_b_m × force_b_n`).
    pub moment_b_nm: Vector3<f64>,
    /// Total aerodynamic moment about the aerodynamic reference point, body axes [N·m].
    pub moment_ref_b_nm: Vector3<f64>,
    /// Rate-damping part of the moment, body axes [N·m] (included in both moments).
    pub damping_moment_b_nm: Vector3<f64>,
    /// Lift L, along −z_w \[N\].
    pub lift_n: f64,
    /// Drag D, along −x_w (opposing the air-relative velocity) \[N\].
    pub drag_n: f64,
    /// Side force Y, along +y_w \[N\].
    pub side_force_n: f64,
    /// Lift coefficient C_L \[1\] (including surfaces).
    pub lift_coeff: f64,
    /// Drag coefficient C_D \[1\] (including surfaces).
    pub drag_coeff: f64,
    /// Side-force coefficient C_Y \[1\] (including surfaces).
    pub side_force_coeff: f64,
    /// Rolling-moment coefficient C_l \[1\] (static and surfaces; damping excluded).
    pub roll_coeff: f64,
    /// Pitching-moment coefficient C_m \[1\] (static and surfaces; damping excluded).
    pub pitch_coeff: f64,
    /// Yawing-moment coefficient C_n \[1\] (static and surfaces; damping excluded).
    pub yaw_coeff: f64,
    /// Attached-flow weight σ(α) \[1\]: 1 = linear model, 0 = flat plate.
    pub attached_weight: f64,
}

/// Logistic function `1 / (1 + e^(−x))`, evaluated without overflow.
///
/// Beyond |x| = 40 the sum `1 + e^(−|x|)` rounds to exactly 1 (e^(−40) ≈ 4e-18 is below
/// half an ulp of 1), so the value is exactly 1 for `x ≥ 40` and exactly `e^x` for
/// `x ≤ −40`: those branches skip the exponential or the division without changing a bit.
#[inline]
fn logistic(x: f64) -> f64 {
    if x >= 40.0 {
        1.0
    } else if x >= 0.0 {
        1.0 / (1.0 + exp(-x))
    } else if x > -40.0 {
        let e = exp(x);
        e / (1.0 + e)
    } else {
        exp(x)
    }
}

/// Attached-flow weight σ(α) \[1\] of the module header for angle of attack `alpha_rad`
/// \[rad\], stall angle `alpha_stall_rad` \[rad\] and blend sharpness `sharpness_per_rad`
/// [1/rad]: 1 at α = 0, ≈ 1 below stall, 0 at α = ±π, in [0, 1].
pub fn attached_weight(alpha_rad: f64, alpha_stall_rad: f64, sharpness_per_rad: f64) -> f64 {
    StallBlend::new(alpha_stall_rad, sharpness_per_rad).weight(alpha_rad)
}

/// The stall blend of one airframe: α_s, M and the normalization `s(π)`, `s(0)² − s(π)` of
/// σ(α) (module header), which depend on the parameters alone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StallBlend {
    alpha_stall_rad: f64,
    sharpness_per_rad: f64,
    s_pi: f64,
    denom: f64,
}

impl StallBlend {
    /// The blend of stall angle `alpha_stall_rad` \[rad\] and sharpness
    /// `sharpness_per_rad` [1/rad].
    pub fn new(alpha_stall_rad: f64, sharpness_per_rad: f64) -> Self {
        let mut b = Self {
            alpha_stall_rad,
            sharpness_per_rad,
            s_pi: 0.0,
            denom: 0.0,
        };
        b.s_pi = b.s(core::f64::consts::PI);
        // s(0): both factors are S(M α_s).
        let s_stall = logistic(sharpness_per_rad * alpha_stall_rad);
        b.denom = s_stall * s_stall - b.s_pi;
        b
    }

    /// The blend of `params`.
    pub fn of(params: &AeroParams) -> Self {
        Self::new(params.alpha_stall_rad, params.stall_sharpness_per_rad)
    }

    fn s(&self, alpha_rad: f64) -> f64 {
        let (m, a_s) = (self.sharpness_per_rad, self.alpha_stall_rad);
        logistic(m * (a_s - alpha_rad)) * logistic(m * (a_s + alpha_rad))
    }

    /// σ(α) at `alpha_rad` \[rad\] (see [`attached_weight`]).
    pub fn weight(&self, alpha_rad: f64) -> f64 {
        if self.denom > 1e-9 {
            ((self.s(alpha_rad) - self.s_pi) / self.denom).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
}

/// Aerodynamic loads of the airframe.
///
/// - `params`: airframe parameters;
/// - `air`: air data of the aerodynamic reference point (from [`AirData::new`]);
/// - `omega_air_b_radps`: body angular velocity relative to the air (p, q, r), body axes
///   [rad/s];
/// - `surface_deflections_rad`: deflections \[rad\] in the order of `params.surfaces`;
///   extra entries are ignored, missing ones are taken as 0.
///
/// Returns forces in body axes \[N\], moments about the body origin and about the reference
/// point [N·m], and the coefficients. All loads are exactly zero at zero airspeed.
pub fn loads(
    params: &AeroParams,
    air: &AirData,
    omega_air_b_radps: &Vector3<f64>,
    surface_deflections_rad: &[f64],
) -> AeroLoads {
    loads_blended(
        params,
        &StallBlend::of(params),
        air,
        omega_air_b_radps,
        surface_deflections_rad,
    )
}

/// [`loads`] with the stall blend of `params` computed beforehand (`blend` must be
/// [`StallBlend::of`]`(params)`; repeated evaluations keep it).
pub fn loads_blended(
    params: &AeroParams,
    blend: &StallBlend,
    air: &AirData,
    omega_air_b_radps: &Vector3<f64>,
    surface_deflections_rad: &[f64],
) -> AeroLoads {
    let alpha = air.alpha_rad;
    let (sa, ca) = sincos(alpha);
    let (sb, cb) = sincos(air.beta_rad);
    let (cb2, sb2) = (cb * cb, sb * sb);

    // Longitudinal coefficients in the plane of symmetry, blended into stall.
    let sigma = blend.weight(alpha);
    let cl_lin_alpha = params.c_l_per_rad * alpha;
    let cl_alpha = sigma * (params.c_l0 + cl_lin_alpha) + (1.0 - sigma) * 2.0 * sa * ca;
    let cd_alpha = params.c_d0
        + sigma * params.c_d * cl_lin_alpha * cl_lin_alpha
        + (1.0 - sigma) * params.c_d90 * sa * sa;
    let cm_alpha =
        sigma * (params.c_p * cl_lin_alpha + params.c_p0) + (1.0 - sigma) * params.c_p90 * sa;

    let mut c_lift = cb2 * cl_alpha;
    let mut c_drag = cb2 * cd_alpha + sb2 * params.c_d_beta90;
    let mut c_side = params.c_s_per_rad * sb * cb;
    let mut c_roll = params.c_r_per_rad * sb;
    let mut c_pitch = cb2 * cm_alpha;
    let mut c_yaw = params.c_y_per_rad * sb;

    for (k, surface) in params.surfaces.as_slice().iter().enumerate() {
        let d = surface
            .effective_deflection_rad(surface_deflections_rad.get(k).copied().unwrap_or(0.0));
        c_lift += cb2 * surface.lift_per_rad * d;
        c_side += cb2 * surface.side_force_per_rad * d;
        c_drag += surface.drag_per_rad2 * d * d;
        c_roll += surface.roll_per_rad * d;
        c_pitch += surface.pitch_per_rad * d;
        c_yaw += surface.yaw_per_rad * d;
    }

    let qa = air.dynamic_pressure_pa * params.reference_area_m2;
    let (lift_n, drag_n, side_force_n) = (qa * c_lift, qa * c_drag, qa * c_side);

    // Wind-to-body rotation C_bw = R_y(α) R_z(β)ᵀ, applied column by column.
    let x_w = Vector3::new(ca * cb, sb, sa * cb);
    let y_w = Vector3::new(-ca * sb, cb, -sa * sb);
    let z_w = Vector3::new(-sa, 0.0, ca);
    let force_b_n = x_w * (-drag_n) + y_w * side_force_n + z_w * (-lift_n);

    let (b, c) = (params.span_m, params.chord_m);
    let static_moment = Vector3::new(qa * b * c_roll, qa * c * c_pitch, qa * b * c_yaw);

    // Rate damping without division by V: ½ρVA · l · (l/2) · C · rate.
    let half_rho_v_a = 0.5 * air.density_kgpm3 * air.airspeed_mps * params.reference_area_m2;
    let (p, q, r) = (
        omega_air_b_radps.x,
        omega_air_b_radps.y,
        omega_air_b_radps.z,
    );
    let damping_moment_b_nm = Vector3::new(
        half_rho_v_a * b * 0.5 * b * (params.c_lp * p + params.c_lr * r),
        half_rho_v_a * c * 0.5 * c * params.c_mq * q,
        half_rho_v_a * b * 0.5 * b * (params.c_np * p + params.c_nr * r),
    );

    let moment_ref_b_nm = static_moment + damping_moment_b_nm;
    let moment_b_nm = moment_ref_b_nm + params.reference_point_b_m.cross(&force_b_n);

    AeroLoads {
        force_b_n,
        moment_b_nm,
        moment_ref_b_nm,
        damping_moment_b_nm,
        lift_n,
        drag_n,
        side_force_n,
        lift_coeff: c_lift,
        drag_coeff: c_drag,
        side_force_coeff: c_side,
        roll_coeff: c_roll,
        pitch_coeff: c_pitch,
        yaw_coeff: c_yaw,
        attached_weight: sigma,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::{FRAC_PI_2, PI};
    use libm::{cos, sin};

    const RHO: f64 = 1.225;
    const DEG: f64 = PI / 180.0;

    // Surface order of the conventional layout: (A_L, A_R, E, R), [B]'s E matrix.
    const C_RA: f64 = 0.15;
    const C_PA: f64 = -0.1;
    const C_YA: f64 = -0.02;
    const C_PE: f64 = -0.9;
    const C_YR: f64 = -0.06;
    const C_YR_SIDE: f64 = 0.1;

    /// A small fixed-wing airframe with ailerons, elevator and rudder.
    fn params() -> AeroParams {
        let rudder = ControlSurface {
            side_force_per_rad: C_YR_SIDE,
            drag_per_rad2: 0.02,
            ..ControlSurface::moments(0.0, 0.0, C_YR)
        };
        let surfaces = ControlSurfaces::from_slice(&[
            ControlSurface::moments(C_RA, C_PA, C_YA),
            ControlSurface::moments(-C_RA, C_PA, -C_YA),
            ControlSurface::moments(0.0, C_PE, 0.0),
            rudder,
        ])
        .unwrap();
        AeroParams {
            reference_area_m2: 0.8,
            span_m: 2.5,
            chord_m: 0.32,
            reference_point_b_m: Vector3::new(0.05, 0.0, 0.02),
            c_d0: 0.03,
            c_d: 0.05,
            c_l_per_rad: 4.8,
            c_l0: 0.2,
            c_s_per_rad: -0.3,
            c_r_per_rad: -0.05,
            c_p: -0.4,
            c_p0: 0.02,
            c_y_per_rad: 0.08,
            c_d90: 1.8,
            c_d_beta90: 1.0,
            c_p90: -0.5,
            alpha_stall_rad: 15.0 * DEG,
            stall_sharpness_per_rad: 50.0,
            c_lp: -0.45,
            c_lr: 0.1,
            c_mq: -10.0,
            c_np: -0.05,
            c_nr: -0.1,
            surfaces,
        }
    }

    /// Air-relative velocity of airspeed `v` with angles `alpha`, `beta` (definition of
    /// α, β: u = V cos α cos β, v = V sin β, w = V sin α cos β).
    fn vel(alpha: f64, beta: f64, v: f64) -> Vector3<f64> {
        Vector3::new(
            v * cos(alpha) * cos(beta),
            v * sin(beta),
            v * sin(alpha) * cos(beta),
        )
    }

    fn air(alpha: f64, beta: f64, v: f64) -> AirData {
        AirData::new(vel(alpha, beta, v), RHO)
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    fn vclose(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64) -> bool {
        (a - b).norm() <= tol
    }

    fn coeffs(l: &AeroLoads) -> [f64; 6] {
        [
            l.lift_coeff,
            l.drag_coeff,
            l.side_force_coeff,
            l.roll_coeff,
            l.pitch_coeff,
            l.yaw_coeff,
        ]
    }

    #[test]
    fn air_data_recovers_angles_and_dynamic_pressure() {
        for &(a, b) in &[
            (0.0, 0.0),
            (0.2, -0.1),
            (2.5, 0.7),
            (-3.0, -1.2),
            (-0.4, 1.5),
        ] {
            let ad = air(a, b, 30.0);
            assert!(close(ad.airspeed_mps, 30.0, 1e-12));
            assert!(close(ad.alpha_rad, a, 1e-12), "{a} {}", ad.alpha_rad);
            assert!(close(ad.beta_rad, b, 1e-12));
            assert!(close(ad.dynamic_pressure_pa, 0.5 * RHO * 900.0, 1e-9));
        }
        let zero = AirData::new(Vector3::zeros(), RHO);
        assert_eq!(
            (zero.alpha_rad, zero.beta_rad, zero.dynamic_pressure_pa),
            (0.0, 0.0, 0.0)
        );
        let side = AirData::new(Vector3::new(0.0, -7.0, 0.0), RHO);
        assert!(close(side.beta_rad, -FRAC_PI_2, 1e-15));
        assert_eq!(side.alpha_rad, 0.0);
    }

    #[test]
    fn drag_at_zero_angles_is_along_minus_x_with_hand_magnitude() {
        let mut p = params();
        p.c_l0 = 0.0;
        p.surfaces = ControlSurfaces::new();
        let ld = loads(&p, &air(0.0, 0.0, 20.0), &Vector3::zeros(), &[]);
        // q̄ = ½ · 1.225 · 20² = 245 Pa; D = q̄ A c_d0 = 245 · 0.8 · 0.03 = 5.88 N.
        assert!(close(ld.force_b_n.x, -5.88, 1e-12), "{}", ld.force_b_n);
        assert_eq!(ld.force_b_n.y, 0.0);
        assert!(ld.force_b_n.z.abs() < 1e-12);
        // With camber the lift is q̄ A c_l0 = 39.2 N, straight up (−z).
        p.c_l0 = 0.2;
        let ld = loads(&p, &air(0.0, 0.0, 20.0), &Vector3::zeros(), &[]);
        assert!(vclose(
            &ld.force_b_n,
            &Vector3::new(-5.88, 0.0, -39.2),
            1e-10
        ));
    }

    #[test]
    fn small_alpha_lift_is_linear_and_perpendicular_to_airflow() {
        let p = params();
        for &a_deg in &[-4.0, -1.0, 2.0, 5.0] {
            let a = a_deg * DEG;
            let ad = air(a, 0.0, 25.0);
            let ld = loads(&p, &ad, &Vector3::zeros(), &[]);
            let qa = ad.dynamic_pressure_pa * p.reference_area_m2;
            let v_hat = ad.v_air_b_mps / ad.airspeed_mps;
            // Split the force into the part along the flow and the part across it.
            let along = ld.force_b_n.dot(&v_hat);
            let across = ld.force_b_n - v_hat * along;
            let lift_expected = qa * (p.c_l_per_rad * a + p.c_l0);
            let drag_expected = qa * (p.c_d0 + p.c_d * (p.c_l_per_rad * a) * (p.c_l_per_rad * a));
            // σ(α) differs from 1 by < 1e-5 this far below stall.
            assert!(close(across.norm(), lift_expected.abs(), 1e-4 * qa));
            assert!(close(-along, drag_expected, 1e-5 * qa));
            // Lift direction: in the x–z plane, perpendicular to v, up for positive lift.
            assert!(across.y.abs() < 1e-12 * qa);
            assert!(across.dot(&ad.v_air_b_mps).abs() < 1e-9 * qa);
            assert_eq!(across.z < 0.0, lift_expected > 0.0);
            // The lift the module reports is the same.
            assert!(close(ld.lift_n, lift_expected, 1e-4 * qa));
            let lift_vec = Vector3::new(sin(a), 0.0, -cos(a)) * ld.lift_n;
            assert!(lift_vec.dot(&ad.v_air_b_mps).abs() < 1e-9 * qa);
        }
    }

    #[test]
    fn drag_always_does_negative_work() {
        let p = params();
        let defl = [0.2, -0.3, 0.1, -0.25];
        for i in -360..=360 {
            let a = f64::from(i) * 0.5 * DEG;
            for j in -18..=18 {
                let b = f64::from(j) * 5.0 * DEG;
                let ad = air(a, b, 30.0);
                let ld = loads(&p, &ad, &Vector3::zeros(), &defl);
                let v_hat = ad.v_air_b_mps / ad.airspeed_mps;
                // Drag alone: −D v̂.
                let drag_vec = -v_hat * ld.drag_n;
                assert!(ld.drag_coeff >= 0.0);
                assert!(drag_vec.dot(&ad.v_air_b_mps) <= 0.0);
                // Lift and side force do no work, so the whole force does −D V.
                let work = ld.force_b_n.dot(&ad.v_air_b_mps);
                assert!(close(work, -ld.drag_n * ad.airspeed_mps, 1e-9 * 1e4));
            }
        }
    }

    /// Loads change from deflecting surfaces, about the reference point, at α = 3°.
    fn surface_delta(p: &AeroParams, defl: &[f64]) -> (Vector3<f64>, Vector3<f64>, f64) {
        let ad = air(3.0 * DEG, 0.0, 25.0);
        let w = Vector3::zeros();
        let base = loads(p, &ad, &w, &[]);
        let d = loads(p, &ad, &w, defl);
        (
            d.force_b_n - base.force_b_n,
            d.moment_ref_b_nm - base.moment_ref_b_nm,
            ad.dynamic_pressure_pa * p.reference_area_m2,
        )
    }

    #[test]
    fn aileron_signs() {
        let p = params();
        let (b, d) = (p.span_m, 0.1);
        // Left aileron trailing edge down: roll right, adverse yaw left, nose down.
        let (df, dm, qa) = surface_delta(&p, &[d]);
        assert_eq!(df, Vector3::zeros());
        assert!(dm.x > 0.0 && dm.y < 0.0 && dm.z < 0.0);
        assert!(close(dm.x, qa * b * C_RA * d, 1e-9));
        assert!(close(dm.y, qa * p.chord_m * C_PA * d, 1e-9));
        assert!(close(dm.z, qa * b * C_YA * d, 1e-9));
        // Right aileron trailing edge down: roll left, adverse yaw right.
        let (_, dm, _) = surface_delta(&p, &[0.0, d]);
        assert!(dm.x < 0.0 && dm.z > 0.0);
        // Differential (left down, right up): pure roll right plus adverse yaw, no pitch.
        let (df, dm, qa) = surface_delta(&p, &[d, -d]);
        assert_eq!(df, Vector3::zeros());
        assert!(close(dm.x, 2.0 * qa * b * C_RA * d, 1e-9));
        assert!(dm.y.abs() < 1e-9);
        assert!(dm.z < 0.0);
    }

    #[test]
    fn elevator_and_rudder_signs() {
        let p = params();
        // Elevator trailing edge down with c_pe < 0: nose-down pitching moment only.
        let (df, dm, qa) = surface_delta(&p, &[0.0, 0.0, 0.1]);
        assert_eq!(df, Vector3::zeros());
        assert!(dm.y < 0.0);
        assert!(close(dm.y, qa * p.chord_m * C_PE * 0.1, 1e-9));
        assert_eq!((dm.x, dm.z), (0.0, 0.0));
        // Rudder trailing edge left with c_yr < 0: nose left, side force to the right.
        let (df, dm, qa) = surface_delta(&p, &[0.0, 0.0, 0.0, 0.1]);
        assert!(dm.z < 0.0);
        assert!(close(dm.z, qa * p.span_m * C_YR * 0.1, 1e-9));
        assert_eq!((dm.x, dm.y), (0.0, 0.0));
        // At β = 0 the side-force axis is body y, and the extra drag is δ² along −v.
        assert!(close(df.y, qa * C_YR_SIDE * 0.1, 1e-9));
        let v_hat = vel(3.0 * DEG, 0.0, 1.0);
        assert!(close(df.dot(&v_hat), -qa * 0.02 * 0.01, 1e-9));
    }

    #[test]
    fn ruddervator_signs() {
        // V-tail, trailing edge down positive: each surface pitches down; the right one
        // (normal force up and to the left, behind the CG) yaws right, the left one left.
        let mut p = params();
        p.surfaces = ControlSurfaces::from_slice(&[
            ControlSurface::moments(0.0, -0.45, -0.04),
            ControlSurface::moments(0.0, -0.45, 0.04),
        ])
        .unwrap();
        let (_, dm, qa) = surface_delta(&p, &[0.1, 0.1]);
        assert!(close(dm.y, -2.0 * qa * p.chord_m * 0.45 * 0.1, 1e-9));
        assert!(dm.z.abs() < 1e-12 && dm.x == 0.0);
        let (_, dm, qa) = surface_delta(&p, &[-0.1, 0.1]);
        assert!(dm.y.abs() < 1e-12);
        assert!(close(dm.z, 2.0 * qa * p.span_m * 0.04 * 0.1, 1e-9));
    }

    #[test]
    fn asymmetric_surface_and_its_compensation() {
        let mut p = params();
        p.surfaces = ControlSurfaces::from_slice(&[ControlSurface {
            negative_deflection_scale: 0.6,
            ..ControlSurface::moments(C_RA, 0.0, 0.0)
        }])
        .unwrap();
        let (_, up, qa) = surface_delta(&p, &[0.1]);
        let (_, down, _) = surface_delta(&p, &[-0.1]);
        assert!(close(up.x, qa * p.span_m * C_RA * 0.1, 1e-9));
        assert!(close(down.x, -0.6 * up.x, 1e-9));
        // Commanding δ/g for negative δ restores the same slope both ways.
        let (_, comp, _) = surface_delta(&p, &[-0.1 / 0.6]);
        assert!(close(comp.x, -up.x, 1e-9));
    }

    #[test]
    fn missing_deflections_are_zero_and_extra_ones_ignored() {
        let p = params();
        let ad = air(4.0 * DEG, 2.0 * DEG, 22.0);
        let w = Vector3::new(0.1, -0.2, 0.05);
        let short = loads(&p, &ad, &w, &[0.1]);
        let full = loads(&p, &ad, &w, &[0.1, 0.0, 0.0, 0.0]);
        let long = loads(
            &p,
            &ad,
            &w,
            &[0.1, 0.0, 0.0, 0.0, 5.0, -7.0, 9.0, 1.0, 2.0, 3.0],
        );
        assert_eq!(short, full);
        assert_eq!(long, full);
    }

    #[test]
    fn mirror_symmetry() {
        let p = params();
        let cases = [
            (Vector3::new(22.0, 3.0, 2.5), 20.0),
            (Vector3::new(12.0, -9.0, 14.0), 20.0),
            (Vector3::new(-5.0, 4.0, -3.0), 10.0),
        ];
        for (v, _) in cases {
            let omega = Vector3::new(0.3, 0.2, -0.4);
            let defl = [0.1, -0.05, 0.07, 0.12];
            let m_v = Vector3::new(v.x, -v.y, v.z);
            let m_omega = Vector3::new(-omega.x, omega.y, -omega.z);
            // Swap the ailerons; the rudder deflects the other way; elevator unchanged.
            let m_defl = [defl[1], defl[0], defl[2], -defl[3]];
            let a = loads(&p, &AirData::new(v, RHO), &omega, &defl);
            let m = loads(&p, &AirData::new(m_v, RHO), &m_omega, &m_defl);
            let tol = 1e-9 * (1.0 + a.force_b_n.norm() + a.moment_b_nm.norm());
            assert!(close(m.force_b_n.x, a.force_b_n.x, tol));
            assert!(close(m.force_b_n.y, -a.force_b_n.y, tol));
            assert!(close(m.force_b_n.z, a.force_b_n.z, tol));
            assert!(close(m.moment_b_nm.x, -a.moment_b_nm.x, tol));
            assert!(close(m.moment_b_nm.y, a.moment_b_nm.y, tol));
            assert!(close(m.moment_b_nm.z, -a.moment_b_nm.z, tol));
            assert!(a.force_b_n.y.abs() > 1e-3 && a.moment_b_nm.x.abs() > 1e-3);
        }
    }

    #[test]
    fn damping_opposes_rates_with_hand_magnitude() {
        let p = params();
        let v = 20.0;
        let ad = air(2.0 * DEG, 1.0 * DEG, v);
        let base = loads(&p, &ad, &Vector3::zeros(), &[]);
        let qa = ad.dynamic_pressure_pa * p.reference_area_m2;
        let (b, c) = (p.span_m, p.chord_m);
        for rate in [-1.5, -0.2, 0.3, 2.0] {
            let dl = loads(&p, &ad, &Vector3::new(rate, 0.0, 0.0), &[]).moment_ref_b_nm
                - base.moment_ref_b_nm;
            let dm = loads(&p, &ad, &Vector3::new(0.0, rate, 0.0), &[]).moment_ref_b_nm
                - base.moment_ref_b_nm;
            let dn = loads(&p, &ad, &Vector3::new(0.0, 0.0, rate), &[]).moment_ref_b_nm
                - base.moment_ref_b_nm;
            assert!(dl.x * rate < 0.0 && dm.y * rate < 0.0 && dn.z * rate < 0.0);
            // Non-dimensional form q̄ A l C (rate l / 2V).
            let (ph, qh) = (rate * b / (2.0 * v), rate * c / (2.0 * v));
            assert!(close(dl.x, qa * b * p.c_lp * ph, 1e-9));
            assert!(close(dl.z, qa * b * p.c_np * ph, 1e-9));
            assert!(close(dm.y, qa * c * p.c_mq * qh, 1e-9));
            assert!(close(dn.z, qa * b * p.c_nr * ph, 1e-9));
            assert!(close(dn.x, qa * b * p.c_lr * ph, 1e-9));
        }
        // Finite and vanishing as V → 0 (proportional to V).
        let omega = Vector3::new(2.0, -1.0, 3.0);
        let tiny = loads(&p, &air(0.3, 0.2, 1e-6), &omega, &[]);
        let small = loads(&p, &air(0.3, 0.2, 2e-6), &omega, &[]);
        assert!(tiny.damping_moment_b_nm.norm() < 1e-5);
        assert!(vclose(
            &(small.damping_moment_b_nm * 0.5),
            &tiny.damping_moment_b_nm,
            1e-15
        ));
    }

    #[test]
    fn zero_airspeed_gives_exactly_zero_loads() {
        let p = params();
        let ad = AirData::new(Vector3::zeros(), RHO);
        let ld = loads(
            &p,
            &ad,
            &Vector3::new(1.0, -2.0, 3.0),
            &[0.3, -0.3, 0.2, 0.4],
        );
        assert_eq!(ld.force_b_n, Vector3::zeros());
        assert_eq!(ld.moment_b_nm, Vector3::zeros());
        assert_eq!(ld.moment_ref_b_nm, Vector3::zeros());
        assert_eq!((ld.lift_n, ld.drag_n, ld.side_force_n), (0.0, 0.0, 0.0));
        assert!(coeffs(&ld).iter().all(|c| c.is_finite()));
    }

    #[test]
    fn reference_point_transfer() {
        let mut p = params();
        p.c_l0 = 0.0;
        p.c_p0 = 0.0;
        p.surfaces = ControlSurfaces::new();
        // Reference point 0.5 m above the origin; pure drag there pitches the nose up.
        p.reference_point_b_m = Vector3::new(0.0, 0.0, -0.5);
        let ld = loads(&p, &air(0.0, 0.0, 20.0), &Vector3::zeros(), &[]);
        assert!(ld.moment_ref_b_nm.norm() < 1e-12);
        assert!(vclose(
            &ld.moment_b_nm,
            &Vector3::new(0.0, 0.5 * 5.88, 0.0),
            1e-10
        ));
        // General case: M_b = M_ref + r × F.
        let p = params();
        let ld = loads(
            &p,
            &air(0.4, -0.2, 30.0),
            &Vector3::new(0.1, 0.2, 0.3),
            &[0.1],
        );
        let r = p.reference_point_b_m;
        let expected = ld.moment_ref_b_nm
            + Vector3::new(
                r.y * ld.force_b_n.z - r.z * ld.force_b_n.y,
                r.z * ld.force_b_n.x - r.x * ld.force_b_n.z,
                r.x * ld.force_b_n.y - r.y * ld.force_b_n.x,
            );
        assert!(vclose(&ld.moment_b_nm, &expected, 1e-9));
    }

    /// Largest |Δcoefficient| / Δangle over a sweep of `n` steps of `h` from `start`, for
    /// `f(angle)`.
    fn max_slope(start: f64, h: f64, n: i32, f: impl Fn(f64) -> [f64; 6]) -> f64 {
        let mut prev = f(start);
        let mut worst: f64 = 0.0;
        for i in 1..=n {
            let cur = f(start + f64::from(i) * h);
            for k in 0..6 {
                worst = worst.max((cur[k] - prev[k]).abs() / h);
            }
            prev = cur;
        }
        worst
    }

    // Lipschitz bound of the coefficients in α [1/rad]: c_l + 2 + (M/4) |C_L,lin − C_L,fp|
    // ≈ 4.8 + 2 + 12.5 · 1.9 ≈ 31 for lift; drag and pitch are smaller. In β at most ~2.
    const LIPSCHITZ: f64 = 35.0;

    #[test]
    fn full_sweep_is_finite_bounded_and_continuous() {
        let p = params();
        let defl = [0.0; 4];
        for j in -180..=180 {
            let b = f64::from(j) * 0.5 * DEG;
            for i in -360..=360 {
                let a = f64::from(i) * 0.5 * DEG;
                let ld = loads(&p, &air(a, b, 30.0), &Vector3::new(0.5, -0.5, 0.5), &defl);
                assert!(coeffs(&ld).iter().all(|c| c.is_finite()), "{a} {b}");
                assert!(ld
                    .force_b_n
                    .iter()
                    .chain(ld.moment_b_nm.iter())
                    .all(|x| x.is_finite()));
                assert!(ld.lift_coeff.abs() < 2.0, "{a} {b} {}", ld.lift_coeff);
                assert!(ld.drag_coeff.abs() < 2.5, "{a} {b} {}", ld.drag_coeff);
                assert!(ld.pitch_coeff.abs() < 1.0);
                assert!(ld.side_force_coeff.abs() < 1.0);
            }
            // Continuity in α at 0.5° steps, and 25× finer: a jump would show up as a
            // slope growing with the refinement.
            let f = |a: f64| coeffs(&loads(&p, &air(a, b, 30.0), &Vector3::zeros(), &[]));
            assert!(max_slope(-PI, 0.5 * DEG, 720, f) < LIPSCHITZ);
            if j % 30 == 0 {
                assert!(max_slope(-PI, 0.02 * DEG, 18_000, f) < LIPSCHITZ);
            }
        }
        for i in (-360..=360).step_by(20) {
            let a = f64::from(i) * 0.5 * DEG;
            let f = |b: f64| coeffs(&loads(&p, &air(a, b, 30.0), &Vector3::zeros(), &[]));
            assert!(max_slope(-FRAC_PI_2, 0.5 * DEG, 360, f) < 3.0);
            assert!(max_slope(-FRAC_PI_2, 0.02 * DEG, 9_000, f) < 3.0);
        }
    }

    #[test]
    fn continuous_across_reverse_flow_and_pure_sideways_flow() {
        let p = params();
        let w = Vector3::zeros();
        // α = ±180°: the same coefficients from either side, also for a soft blend
        // (M = 3 /rad, where an unnormalized weight would leave ~2e-4 · c_l · 2π ≈ 5e-3).
        for m in [50.0, 3.0] {
            let mut q = params();
            q.stall_sharpness_per_rad = m;
            let from = |wz: f64| {
                loads(
                    &q,
                    &AirData::new(Vector3::new(-30.0, 0.0, wz), RHO),
                    &w,
                    &[],
                )
            };
            let (up, dn) = (from(1e-9), from(-1e-9));
            for (x, y) in coeffs(&up).iter().zip(coeffs(&dn).iter()) {
                assert!(close(*x, *y, 1e-8), "{m} {x} {y}");
            }
            assert!(close(up.attached_weight, 0.0, 1e-12));
            assert_eq!(
                loads(&q, &air(0.0, 0.0, 30.0), &w, &[]).attached_weight,
                1.0
            );
        }
        // β → ±90°, where α is undefined: loads independent of the direction in x–z.
        for sign in [1.0, -1.0] {
            let reference = loads(
                &p,
                &AirData::new(Vector3::new(0.0, sign * 30.0, 0.0), RHO),
                &w,
                &[],
            );
            let qa = 0.5 * RHO * 900.0 * p.reference_area_m2;
            for k in 0..72 {
                let th = f64::from(k) * 5.0 * DEG;
                let v = Vector3::new(3e-5 * cos(th), sign * 30.0, 3e-5 * sin(th));
                let ld = loads(&p, &AirData::new(v, RHO), &w, &[]);
                assert!(vclose(&ld.force_b_n, &reference.force_b_n, 1e-5 * qa));
                assert!(vclose(&ld.moment_b_nm, &reference.moment_b_nm, 1e-5 * qa));
            }
        }
    }

    /// Angles [rad] of the largest and smallest C_L over α ∈ [−30°, 30°] (0.01° steps).
    fn lift_extrema(p: &AeroParams) -> (f64, f64, f64) {
        let cl = |a: f64| loads(p, &air(a, 0.0, 30.0), &Vector3::zeros(), &[]).lift_coeff;
        let (mut a_max, mut cl_max) = (0.0, f64::MIN);
        let (mut a_min, mut cl_min) = (0.0, f64::MAX);
        for i in -3_000..=3_000 {
            let a = f64::from(i) * 0.01 * DEG;
            let c = cl(a);
            if c > cl_max {
                (a_max, cl_max) = (a, c);
            }
            if c < cl_min {
                (a_min, cl_min) = (a, c);
            }
        }
        (a_max, cl_max, a_min)
    }

    #[test]
    fn lift_peaks_near_stall() {
        let mut p = params();
        let a_s = p.alpha_stall_rad;
        let (a_max, cl_max, _) = lift_extrema(&p);
        // The blend starts just below α_s, so the peak is slightly before it.
        assert!(a_max < a_s && a_s - a_max < 3.0 * DEG, "{}", a_max / DEG);
        // At the peak the curve is still within 10 % of the linear one (the blend rounds
        // it: 1.17 at 12.7° against 1.27 linear, for M = 50 /rad).
        let lin = p.c_l0 + p.c_l_per_rad * a_max;
        assert!(
            cl_max < lin && cl_max > 0.9 * lin,
            "{} {cl_max}",
            a_max / DEG
        );
        // A symmetric section (c_l0 = 0) also stalls near −α_s. (With positive camber the
        // negative branch has no local minimum: |C_L| at −α_s is below the flat plate's.)
        p.c_l0 = 0.0;
        let (a_max, _, a_min) = lift_extrema(&p);
        assert!(close(a_min, -a_max, 1e-9));
        assert!(a_min > -a_s && a_min + a_s < 3.0 * DEG, "{}", a_min / DEG);
        // Deep stall: flat plate, C_L(45°) ≈ 1, C_D(90°) ≈ c_d0 + c_d90.
        let at = |a: f64| loads(&p, &air(a, 0.0, 30.0), &Vector3::zeros(), &[]);
        assert!(close(at(45.0 * DEG).lift_coeff, 1.0, 1e-6));
        assert!(close(at(FRAC_PI_2).drag_coeff, p.c_d0 + p.c_d90, 1e-9));
    }

    #[test]
    fn surface_list_capacity_and_bad_inputs_do_not_panic() {
        let mut list = ControlSurfaces::new();
        for _ in 0..MAX_SURFACES {
            assert!(list.try_push(ControlSurface::ZERO).is_ok());
        }
        assert_eq!(list.try_push(ControlSurface::ZERO), Err(TooManySurfaces));
        assert_eq!(
            ControlSurfaces::from_slice(&[ControlSurface::ZERO; MAX_SURFACES + 1]),
            Err(TooManySurfaces)
        );
        let mut p = params();
        p.surfaces.count = 1000;
        assert_eq!(p.surfaces.as_slice().len(), MAX_SURFACES);
        let bad = [
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            0.0,
            -0.0,
            1e308,
            -1e-308,
        ];
        for &x in &bad {
            let v = Vector3::new(x, 1.0, -x);
            let _ = loads(&p, &AirData::new(v, x), &Vector3::new(x, x, x), &[x; 12]);
            let mut q = params();
            q.stall_sharpness_per_rad = x;
            q.alpha_stall_rad = x;
            let ld = loads(&q, &air(0.3, 0.1, 20.0), &Vector3::zeros(), &[]);
            if x.is_finite() && x.abs() < 1e3 {
                assert!(coeffs(&ld).iter().all(|c| c.is_finite()));
            }
        }
    }
}
