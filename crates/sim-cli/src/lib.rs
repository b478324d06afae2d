//! The tiltsim host library: vehicle and case files, runs, reference comparisons and
//! output files. The `tiltsim` binary and the Python package are thin layers over it.
//!
//! Data flows one way: files are read and validated ([`config_file`], [`vehicle_file`],
//! [`checkcase`]) into `fdm-core` values, the run produces a [`trajectory::Trajectory`],
//! and outputs are written atomically ([`output`]); [`plot`] draws it as SVG and PNG figures.
//! Runs are logged to MCAP ([`log_mcap`]) and read back as columns ([`read_mcap`]).
//!
//! Software-in-the-loop runs: a [`scenario_file`] describes the flight, [`sil_run`] flies
//! it with a [`controller`] at the flight computer's rate, [`run_report`] prints and draws
//! the outcome, [`run_cli`] is `tiltsim run`. Monte Carlo robustness campaigns (sampled
//! aircraft parameters, seeds and rotor failures, one table of outcomes) are [`campaign`],
//! on the command line [`campaign_cli`] (`tiltsim campaign`).
//!
//! Transition control: [`lpv_model`] (trimmed, linearized, discretized models along the
//! transition, interpolated in the tilt), [`mpc`] (the condensed QP, clarabel),
//! [`mpc_controller`] (`[controller] kind = "mpc"`), with [`discrete`] (zero-order hold,
//! Riccati).
//!
//! Cargo feature `full` (default): everything above. Without it (`default-features =
//! false`) the library is the file readers and checkers only — aircraft, vehicle,
//! scenario, sensor and check-case files, stitched-model tables, the FBW data and
//! controller they configure — without the runs, trims, linear models, logs, figures,
//! campaigns and the `tiltsim` command, and without their dependencies (faer, plotters,
//! mcap, rayon, clap, indicatif, serde_json, anyhow): the fuzz targets of `fuzz/` link
//! only that.
#![deny(missing_docs)]

pub mod aircraft_file;
pub mod aircraft_report;
#[cfg(feature = "full")]
pub mod campaign;
#[cfg(feature = "full")]
pub mod campaign_cli;
pub mod checkcase;
#[cfg(feature = "full")]
pub mod checkcase_report;
pub mod command_schedule;
pub mod config_file;
pub mod controller;
pub mod criteria;
#[cfg(feature = "full")]
pub mod design_cli;
#[cfg(feature = "full")]
pub mod discrete;
#[cfg(feature = "full")]
pub mod envelope;
pub mod error;
pub mod fbw_config;
pub mod fbw_controller;
#[cfg(feature = "full")]
pub mod fbw_robustness;
#[cfg(feature = "full")]
pub mod firmware_inputs;
#[cfg(feature = "full")]
pub mod input_loop;
#[cfg(feature = "full")]
pub mod linear_model;
#[cfg(feature = "full")]
pub mod log_mcap;
#[cfg(feature = "full")]
pub mod loop_margins;
#[cfg(feature = "full")]
pub mod lpv_model;
#[cfg(feature = "full")]
pub mod margins_cli;
#[cfg(feature = "full")]
pub mod mpc;
#[cfg(feature = "full")]
pub mod mpc_controller;
pub mod mpc_settings;
pub mod output;
#[cfg(feature = "full")]
pub mod pil;
#[cfg(feature = "full")]
pub mod plot;
#[cfg(feature = "full")]
pub mod protobuf_wire;
#[cfg(feature = "full")]
pub mod read_mcap;
pub mod reference;
#[cfg(feature = "full")]
pub mod riccati;
#[cfg(feature = "full")]
pub mod robustness_cli;
#[cfg(feature = "full")]
pub mod run_cli;
#[cfg(feature = "full")]
pub mod run_report;
pub mod run_signals;
pub mod scenario_file;
pub mod sensors;
#[cfg(feature = "full")]
pub mod sil_run;
#[cfg(feature = "full")]
pub mod stitch_build;
#[cfg(feature = "full")]
pub mod stitch_cli;
pub mod stitch_file;
pub mod stitch_kinematics;
pub mod stitch_states;
pub mod stitch_synth;
pub mod trajectory;
pub mod transition_schedule;
#[cfg(feature = "full")]
pub mod trim_cli;
#[cfg(feature = "full")]
pub mod trim_grid;
pub mod trim_presets;
#[cfg(feature = "full")]
pub mod trim_report;
pub mod units;
pub mod vehicle_file;
#[cfg(feature = "full")]
pub mod velocity_design;

pub use error::{Error, Result};
