//! Surface moments by diagonal inversion (METHODS §3.1, [B 4.1–4.5]).
//!
//! # Equations
//! With the ailerons deflected antisymmetrically (`ΔA_R = −ΔA_L = ΔA/2`) the surface
//! moments about the body axes are diagonal in (ΔA, ΔE, ΔR) \[rad\]:
//!
//! ```text
//! M = diag(C_ra, C_pe, C_yr)(V) · (ΔA, ΔE, ΔR),   C_ij = ½ ρ V² A b c_ij      [B 4.1]
//! (ΔA, ΔE, ΔR) = diag(1/C_ra, 1/C_pe, 1/C_yr) · M_req                          [B 4.2]
//! ```
//! (ρ \[kg/m³\], A wing area \[m²\], b span \[m\], c_ij moment coefficient per rad, sign
//! included.) The gain is singular as V → 0 and the airspeed is measured by a noisy
//! pitot: with `V_m = V + e`, `e ~ N(0, R)`, the gain error `E = (V_m/V)²` has
//!
//! ```text
//! mean (V² + R)/V²,   variance 2R(2V² + R)/V⁴                                  [B 4.4]
//! ```
//! so the schedule uses the corrected `V² ≈ V_m² − R` (floored at 0). The error stays
//! below `E_max` with `n_σ` standard deviations (1, 2, 3 for 68/95/99 %) above
//!
//! ```text
//! E_max − 1 = n_σ √(2R(2V² + R)) / V²                                           [B 4.5]
//! ⇔ V_min² = n_σ R (2 n_σ + √(4 n_σ² + 2 (E_max − 1)²)) / (E_max − 1)²
//! ```
//! ([`minimum_surface_airspeed_mps`]; R = 33.2612 m²/s², n_σ = 3, E_max = 2 give the
//! 34.8 m/s of [B §6.6]). The scheduled inverse is used once the *measured* airspeed
//! exceeds `V_thr = V_min + n_σ √R`; below it a fixed diagonal gain (often 0: surfaces
//! idle) replaces it. To avoid a jump the two are blended linearly over
//! `V_thr … V_thr + fade width` (width 0: switch at V_thr). Deflections are limited to
//! `±δ_max`; the moment the surfaces are then expected to give, `C(V_corr) δ`, is what the
//! sequential scheme passes on ([`crate::allocation::sequential`]).
use crate::error::{non_negative, positive};
use crate::math::Real;
use crate::FbwError;
use nalgebra::Vector3;

use super::clamp;

/// Mean and variance of the gain error `E = (V_m/V)²` for true airspeed `airspeed_mps`
/// > 0 and pitot noise variance `noise_variance_m2ps2` [B 4.4]; NaN for V ≤ 0.
pub fn pitot_gain_error_statistics(airspeed_mps: Real, noise_variance_m2ps2: Real) -> (Real, Real) {
    let v2 = airspeed_mps * airspeed_mps;
    let r = noise_variance_m2ps2;
    if !(airspeed_mps > 0.0 && v2.is_finite() && r >= 0.0 && r.is_finite()) {
        return (Real::NAN, Real::NAN);
    }
    ((v2 + r) / v2, 2.0 * r * (2.0 * v2 + r) / (v2 * v2))
}

/// Smallest true airspeed \[m/s\] at which the gain error stays below `e_max` (> 1)
/// with `n_sigma` (≥ 0) standard deviations of pitot noise of variance
/// `noise_variance_m2ps2` (≥ 0) [B 4.5].
pub fn minimum_surface_airspeed_mps(
    noise_variance_m2ps2: Real,
    n_sigma: Real,
    e_max: Real,
) -> Result<Real, FbwError> {
    let r = non_negative("noise_variance_m2ps2", noise_variance_m2ps2)?;
    let n = non_negative("n_sigma", n_sigma)?;
    let excess = e_max - 1.0;
    if !(excess.is_finite() && excess > 0.0) {
        return Err(FbwError::InvalidParameter {
            parameter: "e_max",
            value: e_max,
            reason: "must be finite and > 1",
        });
    }
    let v2 = n * r * (2.0 * n + crate::math::sqrt(4.0 * n * n + 2.0 * excess * excess))
        / (excess * excess);
    Ok(crate::math::sqrt(v2))
}

/// Parameters of the surface inversion (validated by [`SurfaceInversion::new`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceInversion {
    /// Wing reference area A \[m²\] (> 0).
    pub wing_area_m2: Real,
    /// Reference span b \[m\] (> 0).
    pub span_m: Real,
    /// `(c_ra, c_pe, c_yr)` \[1/rad\]: roll, pitch, yaw moment coefficient per rad of
    /// (ΔA, ΔE, ΔR), sign included; each non-zero.
    pub moment_coefficients_per_rad: Vector3<Real>,
    /// Deflection limits `(ΔA, ΔE, ΔR)_max` \[rad\] (≥ 0, symmetric).
    pub deflection_limits_rad: Vector3<Real>,
    /// Pitot noise variance R \[m²/s²\] (≥ 0) of the airspeed the inversion is given.
    pub pitot_noise_variance_m2ps2: Real,
    /// Safety factor n_σ (≥ 0) of the threshold `V_min + n_σ √R`.
    pub n_sigma: Real,
    /// Minimum usable airspeed V_min \[m/s\] (≥ 0), e.g. [`minimum_surface_airspeed_mps`].
    pub min_airspeed_mps: Real,
    /// Width of the blend from the fixed to the scheduled gain \[m/s\] (≥ 0).
    pub fade_width_mps: Real,
    /// Fixed diagonal inverse gain below the threshold \[rad/(N·m)\] (finite; 0 = idle).
    pub low_speed_inverse_gain_rad_per_nm: Vector3<Real>,
}

/// Surface command of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceCommand {
    /// `(ΔA, ΔE, ΔR)` \[rad\], within the deflection limits.
    pub deflection_rad: Vector3<Real>,
    /// Scheduled effectiveness `(C_ra, C_pe, C_yr)` at the corrected airspeed \[N·m/rad\].
    pub effectiveness_nm_per_rad: Vector3<Real>,
    /// Moment expected from the deflections, `C · δ` \[N·m\], body axes.
    pub moment_b_nm: Vector3<Real>,
    /// Weight of the scheduled inverse (0: fixed gain, 1: scheduled).
    pub schedule_weight: Real,
    /// Axes whose deflection was limited.
    pub saturated: [bool; 3],
}

impl SurfaceCommand {
    /// Aileron deflections `(ΔA_L, ΔA_R) = (−ΔA/2, ΔA/2)` \[rad\].
    pub fn aileron_left_right_rad(&self) -> (Real, Real) {
        (-0.5 * self.deflection_rad.x, 0.5 * self.deflection_rad.x)
    }
}

impl SurfaceInversion {
    /// Validates the parameters.
    pub fn new(parameters: SurfaceInversion) -> Result<Self, FbwError> {
        positive("wing_area_m2", parameters.wing_area_m2)?;
        positive("span_m", parameters.span_m)?;
        for &c in parameters.moment_coefficients_per_rad.iter() {
            if !(c.is_finite() && c != 0.0) {
                return Err(FbwError::InvalidParameter {
                    parameter: "moment_coefficients_per_rad",
                    value: c,
                    reason: "must be finite and non-zero",
                });
            }
        }
        for &d in parameters.deflection_limits_rad.iter() {
            non_negative("deflection_limits_rad", d)?;
        }
        non_negative(
            "pitot_noise_variance_m2ps2",
            parameters.pitot_noise_variance_m2ps2,
        )?;
        non_negative("n_sigma", parameters.n_sigma)?;
        non_negative("min_airspeed_mps", parameters.min_airspeed_mps)?;
        non_negative("fade_width_mps", parameters.fade_width_mps)?;
        for &g in parameters.low_speed_inverse_gain_rad_per_nm.iter() {
            if !g.is_finite() {
                return Err(FbwError::InvalidParameter {
                    parameter: "low_speed_inverse_gain_rad_per_nm",
                    value: g,
                    reason: "must be finite",
                });
            }
        }
        Ok(parameters)
    }

    /// Airspeed threshold `V_thr = V_min + n_σ √R` \[m/s\] of the measured airspeed.
    pub fn threshold_airspeed_mps(&self) -> Real {
        self.min_airspeed_mps + self.n_sigma * crate::math::sqrt(self.pitot_noise_variance_m2ps2)
    }

    /// Effectiveness at the corrected airspeed, the inverse gain used and the schedule
    /// weight, for measured airspeed `airspeed_measured_mps` and density `density_kgpm3`.
    pub fn schedule(
        &self,
        airspeed_measured_mps: Real,
        density_kgpm3: Real,
    ) -> (Vector3<Real>, Vector3<Real>, Real) {
        let vm = airspeed_measured_mps;
        let rho = density_kgpm3;
        let usable = vm.is_finite() && rho.is_finite() && rho > 0.0;
        let v2_corrected = if usable {
            (vm * vm - self.pitot_noise_variance_m2ps2).max(0.0)
        } else {
            0.0
        };
        let q_corrected = 0.5 * rho * v2_corrected;
        let mut effectiveness =
            self.moment_coefficients_per_rad * (q_corrected * self.wing_area_m2 * self.span_m);
        if !effectiveness.iter().all(|c| c.is_finite()) {
            effectiveness = Vector3::zeros();
        }
        let threshold = self.threshold_airspeed_mps();
        let mut weight = if !usable || v2_corrected <= 0.0 {
            0.0
        } else if self.fade_width_mps > 0.0 {
            clamp((vm - threshold) / self.fade_width_mps, 0.0, 1.0)
        } else if vm >= threshold {
            1.0
        } else {
            0.0
        };
        if effectiveness.iter().any(|&c| c == 0.0) {
            weight = 0.0;
        }
        let mut gain = self.low_speed_inverse_gain_rad_per_nm * (1.0 - weight);
        if weight > 0.0 {
            for k in 0..3 {
                gain[k] += weight / effectiveness[k];
            }
        }
        if !gain.iter().all(|g| g.is_finite()) {
            gain = self.low_speed_inverse_gain_rad_per_nm;
            weight = 0.0;
        }
        (effectiveness, gain, weight)
    }

    /// Deflections for the moment request `moment_request_b_nm` \[N·m\] (roll, pitch, yaw;
    /// a non-finite component asks for 0).
    pub fn allocate(
        &self,
        moment_request_b_nm: &Vector3<Real>,
        airspeed_measured_mps: Real,
        density_kgpm3: Real,
    ) -> SurfaceCommand {
        let (effectiveness, gain, weight) = self.schedule(airspeed_measured_mps, density_kgpm3);
        let mut deflection = Vector3::zeros();
        let mut saturated = [false; 3];
        for k in 0..3 {
            let m = moment_request_b_nm[k];
            let m = if m.is_finite() { m } else { 0.0 };
            let (d, s) = self.limit(k, gain[k] * m);
            deflection[k] = d;
            saturated[k] = s;
        }
        SurfaceCommand {
            deflection_rad: deflection,
            effectiveness_nm_per_rad: effectiveness,
            moment_b_nm: effectiveness.component_mul(&deflection),
            schedule_weight: weight,
            saturated,
        }
    }

    /// Deflection on axis `k` limited to `±δ_max` (0 if not finite), and whether it was
    /// limited.
    pub(crate) fn limit(&self, k: usize, deflection_rad: Real) -> (Real, bool) {
        let max = self.deflection_limits_rad[k];
        if !deflection_rad.is_finite() {
            return (0.0, true);
        }
        let d = clamp(deflection_rad, -max, max);
        (d, d != deflection_rad)
    }
}
