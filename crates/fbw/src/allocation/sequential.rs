//! Surfaces first, propellers take the rest (METHODS §3.2, [B §5.1.2]).
//!
//! # Equations
//! Not one combined pseudo-inverse (which drives ineffective actuators and ignores the
//! limits) but in sequence, for the moment request `M_req` \[N·m\]:
//!
//! ```text
//! δ   ← sat(δ + G_s (M_req − C_s δ − C_p p))          surfaces ([`SurfaceInversion`])
//! p   ← clamp(p + C_pᵀ (C_p C_pᵀ)⁻¹ (M_req − C_s δ − C_p p), p_min, p_max)   propellers
//! ```
//! repeated `passes` times (≥ 1) from δ = 0, p = 0: the propellers take what the
//! surfaces could not deliver after saturation, and further passes hand what the
//! clamped propellers could not deliver back to the surfaces. `C_s` is the scheduled
//! surface effectiveness at the corrected airspeed (the moment the surfaces are expected
//! to give), `G_s` the inverse gain actually used (with the fade), `C_p` the propeller
//! moment derivatives (`C_prop`, [`super::propellers`]) and `p` the increments (dδ, dn).
use super::clamp;
use super::propellers::minimum_norm_allocation;
use super::surfaces::{SurfaceCommand, SurfaceInversion};
use crate::math::Real;
use nalgebra::{SMatrix, SVector, Vector3};

/// Result of [`sequential_allocation`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SequentialAllocation<const K: usize> {
    /// Surface deflections and the moment expected from them.
    pub surfaces: SurfaceCommand,
    /// Propeller increments `p` (in the units of the columns of `C_p`), within bounds.
    pub propeller_increment: SVector<Real, K>,
    /// Moment expected from the propellers, `C_p p` \[N·m\].
    pub propeller_moment_b_nm: Vector3<Real>,
    /// `M_req − C_s δ − C_p p` \[N·m\] (non-finite request components count as 0).
    pub unachieved_b_nm: Vector3<Real>,
    /// `C_p C_pᵀ` was singular (or `C_p` not finite): the propellers took nothing.
    pub propellers_unavailable: bool,
}

/// Sequential surfaces-first allocation (module header).
#[allow(clippy::too_many_arguments)]
pub fn sequential_allocation<const K: usize>(
    surfaces: &SurfaceInversion,
    propeller_effectiveness: &SMatrix<Real, 3, K>,
    propeller_min: &SVector<Real, K>,
    propeller_max: &SVector<Real, K>,
    moment_request_b_nm: &Vector3<Real>,
    airspeed_measured_mps: Real,
    density_kgpm3: Real,
    passes: u8,
) -> SequentialAllocation<K> {
    let request = moment_request_b_nm.map(|m| if m.is_finite() { m } else { 0.0 });
    let (effectiveness, gain, weight) = surfaces.schedule(airspeed_measured_mps, density_kgpm3);
    let c_p_ok = propeller_effectiveness.iter().all(|v| v.is_finite());
    let c_p = if c_p_ok {
        *propeller_effectiveness
    } else {
        SMatrix::zeros()
    };
    let mut deflection = Vector3::<Real>::zeros();
    let mut saturated = [false; 3];
    let mut p = SVector::<Real, K>::zeros();
    let mut propellers_unavailable = !c_p_ok;
    for _ in 0..passes.max(1) {
        let remainder = request - effectiveness.component_mul(&deflection) - c_p * p;
        for k in 0..3 {
            let (d, s) = surfaces.limit(k, deflection[k] + gain[k] * remainder[k]);
            deflection[k] = d;
            saturated[k] = s;
        }
        if propellers_unavailable {
            continue;
        }
        let remainder = request - effectiveness.component_mul(&deflection) - c_p * p;
        match minimum_norm_allocation(&c_p, &remainder) {
            Ok(dp) => {
                for i in 0..K {
                    let next = p[i] + dp[i];
                    p[i] = clamp(
                        if next.is_finite() { next } else { p[i] },
                        propeller_min[i],
                        propeller_max[i],
                    );
                }
            }
            Err(_) => propellers_unavailable = true,
        }
    }
    let surface_moment = effectiveness.component_mul(&deflection);
    let propeller_moment = c_p * p;
    SequentialAllocation {
        surfaces: SurfaceCommand {
            deflection_rad: deflection,
            effectiveness_nm_per_rad: effectiveness,
            moment_b_nm: surface_moment,
            schedule_weight: weight,
            saturated,
        },
        propeller_increment: p,
        propeller_moment_b_nm: propeller_moment,
        unachieved_b_nm: request - surface_moment - propeller_moment,
        propellers_unavailable,
    }
}
