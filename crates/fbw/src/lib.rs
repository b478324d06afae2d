//! Fly-by-wire for tilt-rotor aircraft.
//!
//! `#![no_std]`, heap-free and panic-free: every controller is a plain struct with an
//! `update(&mut self, inputs, dt) -> outputs` method, no clock, no I/O, no allocation.
//! The control levels (actuator allocation, rate, attitude, velocity) arrive in later
//! releases; this crate is kept building for `thumbv7em-none-eabihf` from the start.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

/// Version of the FBW parameter layout this crate understands.
pub const PARAMETER_LAYOUT_VERSION: u32 = 0;
