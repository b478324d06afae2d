//! Fly-by-wire for tilt-rotor aircraft.
//!
//! `#![no_std]`, heap-free and panic-free: every block is a plain struct with its
//! parameters validated at construction and an update method that takes the step's
//! inputs (and `dt` where it matters) and returns outputs; no clock, no I/O, no
//! allocation. A NaN or infinite input never comes out as a NaN or out-of-limit output.
//! Units SI (m, s, rad, N, N·m); body axes x forward, y right, z down.
//!
//! # Blocks
//! - [`filters`] (METHODS §3.3, §3.6): first-order [`LowPass`](filters::LowPass) and
//!   [`Washout`](filters::Washout), the pre-warped Tustin [`Notch`](filters::Notch) of
//!   [B 6.8], the delayed-sample [`DelayBandStop`](filters::DelayBandStop) of [B 6.9], the
//!   [`MovingAverage`](filters::MovingAverage) and a general [`Biquad`](filters::Biquad),
//!   all behind the [`Filter`](filters::Filter) trait.
//! - [`allocation`] (METHODS §3.1–3.2 and beyond): the constrained weighted-least-squares
//!   allocator [`WlsAllocator`](allocation::WlsAllocator) (an active-set method, damped
//!   semismooth Newton on the dual; warm start from the last step's dual,
//!   position and rate limits, failed actuators, unachieved request reported), the
//!   diagonal surface inversion with the pitot-noise correction and minimum-airspeed fade
//!   ([`SurfaceInversion`](allocation::SurfaceInversion)), the propeller pseudo-inverse
//!   over `C_prop` with the quadratic correction and the `n_min` fade, and the sequential
//!   surfaces-first scheme.
//! - [`effectiveness`] (METHODS §3.1–3.2): the on-board model of the propeller and
//!   surface forces and moments and their derivatives in every rotor speed, tilt (any
//!   tilt axis) and surface, the `B` of the allocation; the propellers in the inflow from
//!   the angle of attack, with the edgewise H-force and thrust-point offset.
//! - [`reference_model`], [`rate_level`], [`attitude_level`] (METHODS §3.3–3.4): the
//!   second-order reference models (exact discretization), the rate level (dynamic
//!   inversion of the rotational dynamics, PI, actuator-lag feed-forward), roll and pitch
//!   hold with turn coordination and a command filter that makes the attitude reference
//!   third order.
//! - [`airspeed_observer`] (METHODS §3.6): the pitot airspeed fused with an
//!   accelerometer-derived acceleration (the cascade's rate and attitude modes, the
//!   velocity level).
//! - [`inner_loop`]: the three levels in one step — attitude or rate command to actuator
//!   commands through the WLS allocator over all actuators, with anti-windup, failed
//!   actuators and the sensor fallbacks reported in its status.
//! - [`velocity_level`] (METHODS §3.5): airspeed and climb-rate hold from hover to cruise
//!   (pitot/barometer + accelerometer observers, incremental inversion of the force
//!   request through the allocator, lift moved to the wing by pitch over a trimmed
//!   transition schedule).
//! - [`cascade`]: the whole FBW of one flight-computer step, sensors and pilot in,
//!   actuator commands out (what the simulator and the firmware both fly).
//! - [`parameter_block`]: the cascade's parameters as a checked block (magic, version,
//!   length, CRC-32) for a flight computer's flash; [`flight_record`]: a flight's inputs
//!   and commands step by step, for back-to-back replay.
//! - [`math`]: the scalar type [`Real`], `f64`, or `f32` with the feature `f32` (the
//!   flight build for single-precision FPUs), and its elementary functions.
//!
//! # Example
//! A 6.5 Hz structural mode on a roll-rate signal at 100 Hz is removed by the notch,
//! while a 0.5 Hz manoeuvre passes:
//!
//! ```
//! use fbw::filters::{Filter, Notch};
//! use core::f64::consts::PI;
//!
//! let dt_s = 0.01;
//! let peak_after_settling = |frequency_hz: f64| {
//!     let mut notch = Notch::new(6.5, dt_s).unwrap();
//!     let mut peak = 0.0_f64;
//!     for k in 0..2000 {
//!         let y = notch.update((2.0 * PI * frequency_hz * k as f64 * dt_s).sin());
//!         if k >= 1000 {
//!             peak = peak.max(y.abs());
//!         }
//!     }
//!     peak
//! };
//! assert!(peak_after_settling(6.5) < 1e-6); // the mode: nulled
//! assert!(peak_after_settling(0.5) > 0.98); // the manoeuvre: passed (−0.1 dB)
//!
//! let mut notch = Notch::new(6.5, dt_s).unwrap();
//! notch.reset(0.2);
//! assert_eq!(notch.update(f64::NAN), notch.output()); // a NaN sample holds the output
//! assert!(notch.health().holding);
//! ```
//!
//! Allocating a roll/pitch/yaw moment request over four actuators with limits:
//!
//! ```
//! use fbw::allocation::{ActuatorLimits, AllocationStatus, WlsAllocator, WlsSettings};
//! use nalgebra::{SMatrix, SVector};
//!
//! // Moment per unit command [N·m], rows roll, pitch, yaw.
//! let b = SMatrix::<f64, 3, 4>::new(
//!     -1.0, 1.0, -1.0, 1.0, //
//!     1.0, 1.0, -1.0, -1.0, //
//!     0.2, -0.2, -0.2, 0.2,
//! );
//! let mut allocator = WlsAllocator::new(WlsSettings::uniform(1.0e-4)).unwrap();
//! let limits = ActuatorLimits::<4>::symmetric(1.0, 50.0); // |u| ≤ 1, |u̇| ≤ 50 /s
//! let request = SVector::<f64, 3>::new(0.5, -0.2, 0.1);
//! let out = allocator.allocate(&b, &request, &limits, 0.01);
//! assert_eq!(out.status, AllocationStatus::Converged);
//! assert!((out.achieved - request).norm() < 1e-3);
//! assert!(out.command.iter().all(|u| u.abs() <= 0.5)); // 50 /s over 10 ms from 0
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
// The firmware build's hardware square root (`math::sqrt`); needs a nightly or
// RUSTC_BOOTSTRAP compiler, as the firmware's `-Zbuild-std` build has.
#![cfg_attr(feature = "core-float-math", feature(core_float_math))]
#![deny(missing_docs)]
// `!(x > 0.0)` is the NaN-rejecting check of parameters; index loops mirror the algebra.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod airspeed_observer;
pub mod allocation;
pub mod attitude_level;
pub mod cascade;
pub mod effectiveness;
mod error;
pub mod filters;
pub mod flight_record;
pub mod inner_loop;
pub mod math;
pub mod parameter_block;
pub mod rate_level;
pub mod reference_model;
pub mod velocity_level;
mod wire;

pub use error::FbwError;
pub use math::Real;

/// Whether an angle-of-attack reading is one the levels use: finite and under 1 rad in
/// magnitude (beyond it the vane reads a stall or a fault, not a flight condition).
pub(crate) fn plausible_alpha(alpha_rad: Real) -> bool {
    alpha_rad.is_finite() && alpha_rad.abs() < 1.0
}

/// `x` when finite, else `fallback` (the blocks' hold of a last valid value).
pub(crate) fn finite_or(x: Real, fallback: Real) -> Real {
    if x.is_finite() {
        x
    } else {
        fallback
    }
}

/// Version of the layout of the [`parameter_block`] this crate reads and writes.
pub const PARAMETER_LAYOUT_VERSION: u32 = 5;
