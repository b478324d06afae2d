//! Flight dynamics of tilt-rotor aircraft, for the flight computer and the host alike.
//!
//! `#![no_std]`, no heap, no panics on any input; math through `libm` and nalgebra's
//! fixed-size types. SI units everywhere (m, s, kg, N, rad).
//!
//! Frames (see `shared/DESIGN.md`):
//! - Earth frame `e`: ECEF for the WGS-84 model, local NED for the flat model;
//! - NED frame `n`: north-east-down at the current geodetic position;
//! - body frame `b`: x forward, y right, z down, origin at the reference point.
//!
//! Quaternions are Hamilton, scalar first; `q_eb` rotates body vectors into the Earth
//! frame (`v_e = q_eb ⊗ v_b ⊗ q_eb*`).
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

pub mod actuator;
pub mod aerodynamics;
pub mod atmosphere;
mod bounds;
pub mod coefficient_body;
pub mod earth;
pub mod evaluator;
pub mod flight_condition;
pub mod hover;
pub mod integrator;
pub mod landing_gear;
pub mod linearize;
pub mod model_block;
pub mod motor;
pub mod propeller;
pub mod quaternion;
pub mod random;
pub mod rigid_body;
pub mod rotor_coupling;
pub mod stitch_table;
pub mod stitched;
pub mod stitched_elements;
pub mod tiltrotor;
pub mod trim;
pub mod wind;

pub use nalgebra::{Matrix3, Vector3};
