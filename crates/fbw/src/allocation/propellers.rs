//! Propeller moments by local linearization in tilt and speed (METHODS §3.2,
//! [B 5.1–5.10]).
//!
//! # Equations
//! Engine i, hub at `r_i` from the CG (body axes \[m\]), tilt δ_i \[rad\] about body y
//! (0: thrust along +x, π/2: along −z), speed n_i \[rev/s\], thrust `T = k_T n²` along
//! `x(δ) = (cos δ, 0, −sin δ)`, torque `Q = k_Q n²` with reaction `−s Q x` on the airframe
//! (s = +1 spinning clockwise seen along x, as in fdm-core's propeller model); `k_T` holds
//! the inflow dependence (`c_T0 + c_T v_axial`, [B 3.16–3.19]) and may vary with the tilt
//! through `∂k_T/∂δ` (e.g. `v_axial = V cos(δ + α)`):
//!
//! ```text
//! F_i = k_T n² x,      M_i = k_T n² (r_i × x) − s k_Q n² x
//! ∂M_i/∂n = 2n (k_T r_i × x − s k_Q x)                                           [B 5.4]
//! ∂M_i/∂δ = n² (k_T' r_i × x + k_T r_i × x' − s (k_Q' x + k_Q x')),
//!           x' = (−sin δ, 0, −cos δ)                                              [B 5.3]
//! ```
//! (and the same for F). Stacked, `C_prop = [∂M/∂δ_1 … ∂M/∂δ_e, ∂M/∂n_1 … ∂M/∂n_e]`
//! (3 × 2e) [B 5.5], and the minimum-norm increments
//!
//! ```text
//! (dδ, dn) = C_propᵀ (C_prop C_propᵀ)⁻¹ M_req                                     [B 5.6]
//! ```
//! ([`minimum_norm_allocation`], any M × K with M ≤ K), refused when `C Cᵀ` is singular
//! to working precision (a Cholesky pivot below 10⁻¹⁰ of its diagonal).
//!
//! The moment of an engine is quadratic in n, `M = c n²`, so the linear increment
//! `dn = M_req / (2 c n)` overshoots (relative error `E = 1 + M_req/(4 c n²)`). The request
//! is corrected so that the linear step lands exactly:
//!
//! ```text
//! M_corr = 2n√c √(c n² + M_req) − 2n²c      (= 2 c n (√(n² + M_req/c) − n))       [B 5.9]
//! n_min  = √(M_req,max / (4 c (E_max − 1)))                                       [B 5.10]
//! ```
//! and below n_min the request is scaled linearly to 0 at n = 0
//! ([`fade_below_minimum_speed`]).
use super::linalg::cholesky_solve;
use crate::error::positive;
use crate::math::Real;
use crate::FbwError;
use nalgebra::{SMatrix, SVector, Vector3};

/// Smallest accepted Cholesky pivot of `C Cᵀ`, relative to its diagonal entry.
pub const SINGULAR_PIVOT_RATIO: Real = 1.0e-10;

/// One engine at its operating point (module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnginePoint {
    /// Hub position from the CG, body axes \[m\].
    pub arm_b_m: Vector3<Real>,
    /// Tilt δ \[rad\] (0: thrust along +x, π/2: along −z).
    pub tilt_rad: Real,
    /// Speed n \[rev/s\].
    pub speed_revps: Real,
    /// `k_T` \[N/(rev/s)²\]: thrust `T = k_T n²` at the current inflow.
    pub thrust_coefficient: Real,
    /// `∂k_T/∂δ` \[N/(rev/s)²/rad\] (0 to ignore the inflow change with tilt).
    pub thrust_coefficient_per_rad: Real,
    /// `k_Q` \[N·m/(rev/s)²\]: torque `Q = k_Q n²`.
    pub torque_coefficient: Real,
    /// `∂k_Q/∂δ` \[N·m/(rev/s)²/rad\].
    pub torque_coefficient_per_rad: Real,
    /// Spin sign s: +1 clockwise seen along the thrust axis, −1 counter-clockwise.
    pub spin_sign: Real,
}

/// Force and moment of one engine and their derivatives in tilt and speed, body axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EngineLinearization {
    /// Force \[N\].
    pub force_b_n: Vector3<Real>,
    /// Moment about the CG \[N·m\].
    pub moment_b_nm: Vector3<Real>,
    /// `∂F/∂δ` \[N/rad\].
    pub force_per_tilt: Vector3<Real>,
    /// `∂M/∂δ` \[N·m/rad\].
    pub moment_per_tilt: Vector3<Real>,
    /// `∂F/∂n` \[N/(rev/s)\].
    pub force_per_speed: Vector3<Real>,
    /// `∂M/∂n` \[N·m/(rev/s)\].
    pub moment_per_speed: Vector3<Real>,
}

impl EnginePoint {
    /// Thrust axis `x(δ) = (cos δ, 0, −sin δ)`.
    pub fn thrust_axis_b(&self) -> Vector3<Real> {
        let (s, c) = crate::math::sincos(self.tilt_rad);
        Vector3::new(c, 0.0, -s)
    }

    /// Forces, moments and derivatives at this point (module header).
    pub fn linearize(&self) -> EngineLinearization {
        let (sd, cd) = crate::math::sincos(self.tilt_rad);
        let x = Vector3::new(cd, 0.0, -sd);
        let dx = Vector3::new(-sd, 0.0, -cd);
        let n = self.speed_revps;
        let n2 = n * n;
        let (kt, ktd) = (self.thrust_coefficient, self.thrust_coefficient_per_rad);
        let (kq, kqd) = (self.torque_coefficient, self.torque_coefficient_per_rad);
        let s = self.spin_sign;
        let r = self.arm_b_m;
        let rx = r.cross(&x);
        let rdx = r.cross(&dx);
        let unit_moment = rx * kt - x * (s * kq);
        EngineLinearization {
            force_b_n: x * (kt * n2),
            moment_b_nm: unit_moment * n2,
            force_per_tilt: (x * ktd + dx * kt) * n2,
            moment_per_tilt: (rx * ktd + rdx * kt - (x * kqd + dx * kq) * s) * n2,
            force_per_speed: x * (2.0 * n * kt),
            moment_per_speed: unit_moment * (2.0 * n),
        }
    }
}

/// Moment derivatives of `E` engines: the two halves of `C_prop` [B 5.5].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PropellerJacobian<const E: usize> {
    /// Column i: `∂M/∂δ_i` \[N·m/rad\].
    pub moment_per_tilt: SMatrix<Real, 3, E>,
    /// Column i: `∂M/∂n_i` \[N·m/(rev/s)\].
    pub moment_per_speed: SMatrix<Real, 3, E>,
}

impl<const E: usize> PropellerJacobian<E> {
    /// Linearizes every engine.
    pub fn from_engines(engines: &[EnginePoint; E]) -> Self {
        let mut moment_per_tilt = SMatrix::<Real, 3, E>::zeros();
        let mut moment_per_speed = SMatrix::<Real, 3, E>::zeros();
        for (i, engine) in engines.iter().enumerate() {
            let l = engine.linearize();
            moment_per_tilt.set_column(i, &l.moment_per_tilt);
            moment_per_speed.set_column(i, &l.moment_per_speed);
        }
        Self {
            moment_per_tilt,
            moment_per_speed,
        }
    }

    /// `C_prop` (3 × K with K = 2E): tilt columns first, then speed columns.
    pub fn stacked<const K: usize>(&self) -> Result<SMatrix<Real, 3, K>, FbwError> {
        if K != 2 * E {
            return Err(FbwError::InvalidParameter {
                parameter: "K",
                value: K as Real,
                reason: "C_prop has 2 columns per engine (K = 2E)",
            });
        }
        let mut c = SMatrix::<Real, 3, K>::zeros();
        for i in 0..E {
            c.set_column(i, &self.moment_per_tilt.column(i));
            c.set_column(E + i, &self.moment_per_speed.column(i));
        }
        Ok(c)
    }
}

/// Minimum-norm solution `x = Cᵀ (C Cᵀ)⁻¹ r` of `C x = r` (C is M × K, M ≤ K) [B 5.6].
///
/// Fails with [`FbwError::NonFiniteInput`] on a non-finite entry and with
/// [`FbwError::Singular`] when the rows of C are (nearly) dependent.
pub fn minimum_norm_allocation<const M: usize, const K: usize>(
    c: &SMatrix<Real, M, K>,
    request: &SVector<Real, M>,
) -> Result<SVector<Real, K>, FbwError> {
    if !c.iter().all(|v| v.is_finite()) {
        return Err(FbwError::NonFiniteInput { input: "C" });
    }
    if !request.iter().all(|v| v.is_finite()) {
        return Err(FbwError::NonFiniteInput { input: "request" });
    }
    let mut gram = [[0.0 as Real; M]; M];
    for (i, row) in gram.iter_mut().enumerate() {
        for (j, g) in row.iter_mut().enumerate() {
            *g = c.row(i).dot(&c.row(j));
        }
    }
    let rhs: [Real; M] = (*request).into();
    match cholesky_solve(&gram, &rhs, SINGULAR_PIVOT_RATIO) {
        Ok((y, _)) => {
            let x = c.transpose() * SVector::<Real, M>::from(y);
            if x.iter().all(|v| v.is_finite()) {
                Ok(x)
            } else {
                Err(FbwError::NonFiniteInput {
                    input: "C Cᵀ solution",
                })
            }
        }
        Err(pivot_ratio) => Err(FbwError::Singular {
            matrix: "C Cᵀ",
            pivot_ratio,
        }),
    }
}

/// The corrected request [B 5.9] for a moment `M = c n²` (c ≠ 0 of either sign) at speed
/// `speed_revps` ≥ 0: the request whose linear increment `dn = M_corr/(2 c n)` gives
/// exactly `moment_request` in the quadratic model. A request that would need a negative
/// speed is limited to stopping the rotor (`M_corr = −2 c n²`). Non-finite inputs,
/// `c = 0` or `n ≤ 0` return 0 (no linear increment exists).
pub fn quadratic_correction(moment_request: Real, speed_revps: Real, coefficient: Real) -> Real {
    let (m, n, c) = (moment_request, speed_revps, coefficient);
    if !(m.is_finite() && n.is_finite() && c.is_finite()) || c == 0.0 || n <= 0.0 {
        return 0.0;
    }
    let target_n2 = (n * n + m / c).max(0.0);
    let dn = crate::math::sqrt(target_n2) - n;
    let corrected = 2.0 * c * n * dn;
    if corrected.is_finite() {
        corrected
    } else {
        0.0
    }
}

/// Speed \[rev/s\] below which the linear allocation of `M = c n²` overshoots a request
/// of up to `max_moment_request` by more than the factor `e_max` [B 5.10].
pub fn minimum_speed_for_error(
    max_moment_request: Real,
    coefficient: Real,
    e_max: Real,
) -> Result<Real, FbwError> {
    let m = positive("max_moment_request", max_moment_request.abs())?;
    let c = positive("coefficient", coefficient.abs())?;
    let excess = e_max - 1.0;
    if !(excess.is_finite() && excess > 0.0) {
        return Err(FbwError::InvalidParameter {
            parameter: "e_max",
            value: e_max,
            reason: "must be finite and > 1",
        });
    }
    Ok(crate::math::sqrt(m / (4.0 * c * excess)))
}

/// The request scaled linearly from 1 at `n_min` to 0 at n = 0 (unchanged at and above
/// n_min) [B §5.1]. Non-finite inputs return 0.
pub fn fade_below_minimum_speed(
    moment_request: Real,
    speed_revps: Real,
    n_min_revps: Real,
) -> Real {
    if !(moment_request.is_finite() && speed_revps.is_finite() && n_min_revps.is_finite()) {
        return 0.0;
    }
    if n_min_revps <= 0.0 || speed_revps >= n_min_revps {
        return moment_request;
    }
    moment_request * speed_revps.max(0.0) / n_min_revps
}
