//! Actuator level: turning a request for virtual controls (moments, forces) into
//! actuator commands (METHODS §3.1–3.2).
//!
//! - [`wls`]: the constrained weighted-least-squares allocator over all actuators at
//!   once (rotor speeds, tilts, surfaces), with position and rate limits, a preferred
//!   position, failed actuators and the unachieved part of the request reported.
//! - [`surfaces`]: the diagonal inversion of the surface moments [B 4.1–4.5] with the
//!   pitot-noise correction and the minimum-airspeed fade.
//! - [`propellers`]: the local linearization `C_prop` of the engines' moments in tilt
//!   and speed [B 5.3–5.5], its minimum-norm inverse [B 5.6], the quadratic correction
//!   [B 5.9] and the low-speed fade [B 5.10].
//! - [`sequential`]: surfaces first, propellers take the remainder [B §5.1.2].
use crate::math::Real;
pub mod propellers;
pub mod sequential;
pub mod surfaces;
pub mod wls;

mod linalg;

pub use propellers::{
    fade_below_minimum_speed, minimum_norm_allocation, minimum_speed_for_error,
    quadratic_correction, EngineLinearization, EnginePoint, PropellerJacobian,
};
pub use sequential::{sequential_allocation, SequentialAllocation};
pub use surfaces::{
    minimum_surface_airspeed_mps, pitot_gain_error_statistics, SurfaceCommand, SurfaceInversion,
};
pub use wls::{
    ActuatorLimits, ActuatorRole, Allocation, AllocationStatus, WlsAllocator, WlsSettings,
    DEFAULT_MAX_ITERATIONS,
};

/// `x` limited to `[lo, hi]` without panicking: NaN bounds are ignored (`f64::max`/`min`
/// return the other operand), and with `lo > hi` the result is `hi`.
#[inline]
pub(crate) fn clamp(x: Real, lo: Real, hi: Real) -> Real {
    x.max(lo).min(hi)
}
