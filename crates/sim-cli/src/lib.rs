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
#![deny(missing_docs)]

pub mod aircraft_file;
pub mod aircraft_report;
pub mod campaign;
pub mod campaign_cli;
pub mod checkcase;
pub mod checkcase_report;
pub mod command_schedule;
pub mod config_file;
pub mod controller;
pub mod criteria;
pub mod discrete;
pub mod envelope;
pub mod error;
pub mod fbw_config;
pub mod fbw_controller;
pub mod fbw_robustness;
pub mod linear_model;
pub mod log_mcap;
pub mod loop_margins;
pub mod lpv_model;
pub mod margins_cli;
pub mod mpc;
pub mod mpc_controller;
pub mod output;
pub mod plot;
pub mod read_mcap;
pub mod reference;
pub mod robustness_cli;
pub mod run_cli;
pub mod run_report;
pub mod run_signals;
pub mod scenario_file;
pub mod sensors;
pub mod sil_run;
pub mod stitch_build;
pub mod stitch_cli;
pub mod stitch_file;
pub mod stitch_kinematics;
pub mod stitch_synth;
pub mod trajectory;
pub mod trim_cli;
pub mod trim_grid;
pub mod trim_presets;
pub mod trim_report;
pub mod units;
pub mod vehicle_file;

pub use error::{Error, Result};
