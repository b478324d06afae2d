//! The `[fbw]` section of an aircraft file, and the FBW's on-board data built from the
//! aircraft definition ([`fbw::inner_loop::InnerLoopParams`]).
//!
//! The effectiveness model is derived from the same definition the plant is built from:
//! rotor geometry (pivot, pylon, tilt axis, thrust axis at zero tilt), the whole-vehicle
//! CG and inertia at the hover tilts, and each propeller's coefficients sampled from its
//! thrust model (`c_T = T / (ρ n² D⁴)`, `c_P = 2π Q / (ρ n² D⁵)` at 70 % of the maximum
//! speed over `0 ≤ J ≤ J_max`, `J_max` 15 % beyond the zero-thrust advance ratio or the
//! table's end) and fitted by least squares with a quadratic in J. The gains and limits
//! are the section's; every key has a default designed for the vehicles in
//! `assets/aircraft` (see the README's FBW section for the design and its margins).
//!
//! ```toml
//! [fbw]
//! rate_limit_degps = [90.0, 90.0, 60.0]         # full stick in rate mode (p, q, r)
//! rate_natural_frequency_radps = [20.0, 20.0, 16.0]  # rate reference models (ζ below)
//! rate_damping_ratio = 1.0
//! rate_kp_per_s = [12.0, 10.0, 8.0]             # PI on the rate error
//! rate_ki_per_s2 = [20.0, 20.0, 8.0]
//! rate_integrator_limit_degps2 = [120.0, 120.0, 120.0]
//! actuator_lag_s = 0.05                         # lag the feed-forward anticipates
//! rate_disturbance_bandwidth_radps = [3.0, 3.0, 3.0]  # disturbance observer (0: off)
//! attitude_limit_deg = [30.0, 25.0]             # full stick in attitude mode (Φ, Θ)
//! attitude_natural_frequency_radps = 8.4        # rise ≈ 3.36 / ω_n = 0.4 s, ζ = 1
//! attitude_kp_per_s = [1.5, 2.5]              # phase margins: `tiltsim margins`
//! attitude_ki_per_s2 = [0.5, 0.5]
//! attitude_integrator_limit_degps = [10.0, 10.0]
//! yaw_rate_natural_frequency_radps = 16.0       # yaw-rate model in attitude mode
//! turn_coordination_speed_mps = 15.0
//! rate_loop_lag_s = 0.08                        # closed rate-loop lag (attitude error)
//! attitude_command_filter_s = 0.0               # first-order filter of Φ_cmd, Θ_cmd [s]
//! damping_cancel_fraction = 0.8                # of c_lp, c_mq, c_nr and c_lr, c_np
//! rate_turn_coordination = 0.0                  # share of g sin Φ cos Θ / V in rate mode
//! rate_turn_coordination_bank_s = 0.0           # its bank toward the measured [s]
//!                                               # (0: the measured bank itself)
//! yaw_stiffness_per_rad = 0.0                   # c_nβ of the whole vehicle, cancelled with
//!                                               # the side-slip estimate (0: off)
//! sideslip_leak_per_s = 0.05                    # leak of the side-slip estimate
//! virtual_weights = [1.0, 1.0, 1.0, 0.3, 0.3]   # L, M, N [1/N·m], X, Z [1/N]
//! speed_weight_per_rpm = 1.0e-4
//! tilt_weight_per_deg = 0.02
//! surface_weight_per_deg = 0.02
//! gamma = 1.0e-3
//! max_iterations = 40
//! # motor_lag_s = 0.06                         # on-board rotor-speed estimate's lag [s]
//!                                               # (default: the slowest motor's time constant;
//!                                               # 0: linearize at the commands)
//! speed_rate_limit_rpmps = 1.0e9                # rotor-speed command rate limit
//! pitot_noise_variance_m2ps2 = 0.48             # after the airspeed filter
//! airspeed_filter_time_constant_s = 0.2
//! airspeed_observer_radps = 0.0                 # pitot + accelerometer observer of the
//!                                               # rate and attitude modes (0: the filter)
//! surface_min_airspeed_mps = 5.0
//! surface_fade_width_mps = 3.0
//! ```
use crate::aircraft_file::Aircraft;
use crate::error::{Error, Result};
use fbw::attitude_level::AttitudeLevelParams;
use fbw::effectiveness::{EngineModel, SurfaceModel, VehicleModel, MAX_ENGINES, MAX_SURFACES};
use fbw::inner_loop::{AllocationParams, DampingParams, InnerLoopParams, SurfaceScheduleParams};
use fbw::rate_level::RateLevelParams;
use fbw::reference_model::ReferenceModelParams;
use fdm_core::propeller::RotorInflow;
use fdm_core::{Matrix3, Vector3};
use serde::Deserialize;
use std::path::Path;

const DEG: f64 = std::f64::consts::PI / 180.0;
const RPM: f64 = 1.0 / 60.0;
/// Sea-level density the on-board model assumes \[kg/m³\].
pub const FBW_DENSITY_KGPM3: f64 = 1.225;

/// The `[fbw]` section (module header).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FbwFile {
    /// Full-stick rate commands \[deg/s\].
    pub rate_limit_degps: [f64; 3],
    /// Rate reference models' ω_n \[rad/s\].
    pub rate_natural_frequency_radps: [f64; 3],
    /// Rate reference models' ζ.
    pub rate_damping_ratio: f64,
    /// Rate PI proportional gains \[1/s\].
    pub rate_kp_per_s: [f64; 3],
    /// Rate PI integral gains \[1/s²\].
    pub rate_ki_per_s2: [f64; 3],
    /// Rate integrator limits \[deg/s²\].
    pub rate_integrator_limit_degps2: [f64; 3],
    /// Actuator lag of the feed-forward \[s\].
    pub actuator_lag_s: f64,
    /// Rate-level disturbance observer bandwidths \[rad/s\] (0: off).
    pub rate_disturbance_bandwidth_radps: [f64; 3],
    /// Full-stick attitude commands \[deg\].
    pub attitude_limit_deg: [f64; 2],
    /// Attitude reference models' ω_n \[rad/s\] (ζ = 1).
    pub attitude_natural_frequency_radps: f64,
    /// Attitude proportional gains \[1/s\].
    pub attitude_kp_per_s: [f64; 2],
    /// Attitude integral gains \[1/s²\].
    pub attitude_ki_per_s2: [f64; 2],
    /// Attitude integrator limits \[deg/s\].
    pub attitude_integrator_limit_degps: [f64; 2],
    /// Yaw-rate model ω_n in attitude mode \[rad/s\].
    pub yaw_rate_natural_frequency_radps: f64,
    /// Turn coordination above this airspeed \[m/s\].
    pub turn_coordination_speed_mps: f64,
    /// Closed rate-loop lag the attitude error allows for \[s\].
    pub rate_loop_lag_s: f64,
    /// First-order filter of the roll and pitch commands ahead of their reference
    /// models \[s\] (0: none).
    pub attitude_command_filter_s: f64,
    /// Fraction of the airframe rate damping cancelled.
    pub damping_cancel_fraction: f64,
    /// Share of the steady-turn yaw rate added in rate mode (0 … 1).
    pub rate_turn_coordination: f64,
    /// Time constant of that turn's bank toward the measured bank \[s\] (0: measured).
    pub rate_turn_coordination_bank_s: f64,
    /// `∂c_n/∂β` of the whole vehicle cancelled with the side-slip estimate \[1/rad\]
    /// (0: off).
    pub yaw_stiffness_per_rad: f64,
    /// Leak of the side-slip estimate \[1/s\].
    pub sideslip_leak_per_s: f64,
    /// Allocation weights of L, M, N, X, Z.
    pub virtual_weights: [f64; 5],
    /// Allocation weight of a speed change \[1/rpm\].
    pub speed_weight_per_rpm: f64,
    /// Allocation weight of a tilt away from the preferred \[1/deg\].
    pub tilt_weight_per_deg: f64,
    /// Allocation weight of a surface deflection \[1/deg\].
    pub surface_weight_per_deg: f64,
    /// γ of the secondary objective.
    pub gamma: f64,
    /// Active-set iteration cap.
    pub max_iterations: u16,
    /// Lag of the on-board rotor-speed estimate \[s\] (None: the slowest motor's time
    /// constant; 0: linearize at the commands).
    pub motor_lag_s: Option<f64>,
    /// Rotor-speed command rate limit \[rpm/s\].
    pub speed_rate_limit_rpmps: f64,
    /// Pitot noise variance after the filter \[m²/s²\].
    pub pitot_noise_variance_m2ps2: f64,
    /// First-order airspeed filter \[s\].
    pub airspeed_filter_time_constant_s: f64,
    /// Airspeed observer bandwidth of the rate and attitude modes \[rad/s\] (0: the
    /// filter instead).
    pub airspeed_observer_radps: f64,
    /// Surfaces unused below \[m/s\].
    pub surface_min_airspeed_mps: f64,
    /// Surfaces fade in over \[m/s\].
    pub surface_fade_width_mps: f64,
    /// The velocity level (`[fbw.velocity]`, [`crate::transition_schedule`]); needed by
    /// the velocity mode only.
    pub velocity: Option<crate::transition_schedule::VelocityFile>,
}

impl Default for FbwFile {
    fn default() -> Self {
        Self {
            rate_limit_degps: [90.0, 90.0, 60.0],
            rate_natural_frequency_radps: [20.0, 20.0, 16.0],
            rate_damping_ratio: 1.0,
            rate_kp_per_s: [12.0, 10.0, 8.0],
            rate_ki_per_s2: [20.0, 20.0, 8.0],
            rate_integrator_limit_degps2: [120.0, 120.0, 120.0],
            actuator_lag_s: 0.05,
            rate_disturbance_bandwidth_radps: [3.0; 3],
            attitude_limit_deg: [30.0, 25.0],
            attitude_natural_frequency_radps: 8.4,
            attitude_kp_per_s: [1.5, 2.5],
            attitude_ki_per_s2: [0.5, 0.5],
            attitude_integrator_limit_degps: [10.0, 10.0],
            yaw_rate_natural_frequency_radps: 16.0,
            turn_coordination_speed_mps: 15.0,
            rate_loop_lag_s: 0.08,
            attitude_command_filter_s: 0.0,
            damping_cancel_fraction: 0.8,
            rate_turn_coordination: 0.0,
            rate_turn_coordination_bank_s: 0.0,
            yaw_stiffness_per_rad: 0.0,
            sideslip_leak_per_s: 0.05,
            virtual_weights: [1.0, 1.0, 1.0, 0.3, 0.3],
            speed_weight_per_rpm: 1.0e-4,
            tilt_weight_per_deg: 0.02,
            surface_weight_per_deg: 0.02,
            gamma: 1.0e-3,
            max_iterations: 40,
            motor_lag_s: None,
            speed_rate_limit_rpmps: 1.0e9,
            pitot_noise_variance_m2ps2: 0.48,
            airspeed_filter_time_constant_s: 0.2,
            airspeed_observer_radps: 0.0,
            surface_min_airspeed_mps: 5.0,
            surface_fade_width_mps: 3.0,
            velocity: None,
        }
    }
}

/// The FBW data of an aircraft: the on-board parameters and the pilot scaling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FbwData {
    /// Inner-loop parameters.
    pub inner: InnerLoopParams,
    /// Full-stick rate commands \[rad/s\].
    pub rate_limit_radps: [f64; 3],
    /// Full-stick attitude commands \[rad\].
    pub attitude_limit_rad: [f64; 2],
    /// Airspeed filter \[s\].
    pub airspeed_filter_time_constant_s: f64,
    /// Airspeed observer bandwidth \[rad/s\] (0: the filter).
    pub airspeed_observer_radps: f64,
}

/// Least-squares quadratic through `(x, y)` points.
fn fit_quadratic(points: &[(f64, f64)]) -> [f64; 3] {
    let mut a = Matrix3::<f64>::zeros();
    let mut b = Vector3::<f64>::zeros();
    for &(x, y) in points {
        let phi = Vector3::new(1.0, x, x * x);
        a += phi * phi.transpose();
        b += phi * y;
    }
    a.lu().solve(&b).map(|c| [c[0], c[1], c[2]]).unwrap_or([
        points.first().map_or(0.0, |p| p.1),
        0.0,
        0.0,
    ])
}

/// Builds the FBW data of `aircraft` from its `[fbw]` section (defaults when absent).
pub fn fbw_data(aircraft: &Aircraft) -> Result<FbwData> {
    let file = aircraft.file.fbw.clone().unwrap_or_default();
    let path = aircraft.path.as_path();
    validate(path, &file)?;
    let model = &aircraft.model;
    let n = model.rotor_count;
    if n > MAX_ENGINES || model.surface_count() > MAX_SURFACES {
        return Err(Error::config(
            path,
            "rotors",
            "more rotors or surfaces than the FBW handles",
        ));
    }
    // Whole vehicle at the hover tilts.
    let tilts = aircraft.hover_tilts_rad();
    let whole = crate::aircraft_report::mass_at(model, &tilts[..n]);

    let rho = FBW_DENSITY_KGPM3;
    let blank_engine = EngineModel {
        pivot_b_m: Vector3::zeros(),
        pylon_b_m: Vector3::zeros(),
        tilt_axis_b: Vector3::y(),
        thrust_axis_b: Vector3::x(),
        diameter_m: 1.0,
        thrust_coefficients: [0.0; 3],
        power_coefficients: [0.0; 3],
        advance_ratio_max: 1.0,
        spin_sign: 1.0,
        speed_min_revps: 0.0,
        speed_max_revps: 1.0,
        speed_rate_revps2: f64::INFINITY,
        tilt_min_rad: 0.0,
        tilt_max_rad: 0.0,
        tilt_rate_radps: 1.0,
        thrust_offset_gain: 0.0,
        h_force_coefficient: 0.0,
    };
    let mut engines = [blank_engine; MAX_ENGINES];
    for (i, unit) in model.rotors[..n].iter().enumerate() {
        let p = &unit.propeller;
        let d = p.diameter_m;
        let n_ref = 0.7 * unit.motor.max_speed_revps;
        let coefficients = |j: f64| {
            let inflow = RotorInflow::from_hub_velocity(Vector3::new(j * n_ref * d, 0.0, 0.0));
            let l = p.loads(&inflow, n_ref, rho, 340.0);
            let q = rho * n_ref * n_ref;
            (
                l.thrust_n / (q * d.powi(4)),
                2.0 * std::f64::consts::PI * l.torque_nm / (q * d.powi(5)),
            )
        };
        // The zero-thrust advance ratio (or 1.0), searched on a grid.
        let mut j_zero = 1.0;
        for k in 1..=200 {
            let j = k as f64 * 0.01;
            if coefficients(j).0 <= 0.0 {
                j_zero = j;
                break;
            }
        }
        let j_max = 1.15 * j_zero;
        let samples: Vec<(f64, (f64, f64))> = (0..=20)
            .map(|k| {
                let j = j_max * k as f64 / 20.0;
                (j, coefficients(j))
            })
            .collect();
        let ct: Vec<(f64, f64)> = samples.iter().map(|(j, c)| (*j, c.0)).collect();
        let cp: Vec<(f64, f64)> = samples.iter().map(|(j, c)| (*j, c.1)).collect();
        let c_br0 = unit.body.c_br0;
        engines[i] = EngineModel {
            pivot_b_m: unit.body.pivot_b_m,
            pylon_b_m: c_br0 * unit.body.pylon_r_m,
            tilt_axis_b: unit.body.tilt_axis_b,
            thrust_axis_b: c_br0.column(0).into_owned(),
            diameter_m: d,
            thrust_coefficients: fit_quadratic(&ct),
            power_coefficients: fit_quadratic(&cp),
            advance_ratio_max: j_max,
            spin_sign: p.spin.sign(),
            speed_min_revps: unit.motor.min_speed_revps,
            speed_max_revps: unit.motor.max_speed_revps,
            speed_rate_revps2: file.speed_rate_limit_rpmps * RPM,
            tilt_min_rad: unit.tilt.min,
            tilt_max_rad: unit.tilt.max,
            tilt_rate_radps: unit.tilt.rate_limit_per_s,
            thrust_offset_gain: p.thrust_offset_gain,
            h_force_coefficient: p.h_force_coefficient,
        };
    }
    let blank_surface = SurfaceModel {
        moment_coefficients_per_rad: Vector3::zeros(),
        lift_per_rad: 0.0,
        min_rad: 0.0,
        max_rad: 0.0,
        rate_radps: 1.0,
    };
    let mut surfaces = [blank_surface; MAX_SURFACES];
    for (j, s) in aircraft.file.surfaces.iter().enumerate().take(MAX_SURFACES) {
        let a = &model.surface_actuators[j];
        surfaces[j] = SurfaceModel {
            moment_coefficients_per_rad: Vector3::new(
                s.roll_per_rad,
                s.pitch_per_rad,
                s.yaw_per_rad,
            ),
            lift_per_rad: s.lift_per_rad,
            min_rad: a.min,
            max_rad: a.max,
            rate_radps: a.rate_limit_per_s,
        };
    }
    let aero = &aircraft.file.aero;
    let vehicle = VehicleModel {
        engines,
        engine_count: n,
        surfaces,
        surface_count: aircraft.file.surfaces.len(),
        cg_b_m: whole.cg_b_m,
        reference_area_m2: aero.reference_area_m2,
        span_m: aero.span_m,
        chord_m: aero.chord_m,
        density_kgpm3: rho,
    };
    let rate_refs = |k: usize| ReferenceModelParams {
        natural_frequency_radps: file.rate_natural_frequency_radps[k],
        damping_ratio: file.rate_damping_ratio,
        command_limit: file.rate_limit_degps[k] * DEG,
    };
    let attitude_ref = |limit_deg: f64| ReferenceModelParams {
        natural_frequency_radps: file.attitude_natural_frequency_radps,
        damping_ratio: 1.0,
        command_limit: 1.5 * limit_deg * DEG + 0.5,
    };
    let inner = InnerLoopParams {
        vehicle,
        rate: RateLevelParams {
            inertia_kgm2: whole.inertia_cg_b_kgm2,
            reference: [rate_refs(0), rate_refs(1), rate_refs(2)],
            kp_per_s: file.rate_kp_per_s,
            ki_per_s2: file.rate_ki_per_s2,
            integrator_limit_radps2: file.rate_integrator_limit_degps2.map(|x| x * DEG),
            actuator_lag_s: file.actuator_lag_s,
            disturbance_bandwidth_radps: file.rate_disturbance_bandwidth_radps,
        },
        attitude: AttitudeLevelParams {
            reference: [
                attitude_ref(file.attitude_limit_deg[0]),
                attitude_ref(file.attitude_limit_deg[1]),
                ReferenceModelParams {
                    natural_frequency_radps: file.yaw_rate_natural_frequency_radps,
                    damping_ratio: 1.0,
                    command_limit: file.rate_limit_degps[2] * DEG,
                },
            ],
            kp_per_s: file.attitude_kp_per_s,
            ki_per_s2: file.attitude_ki_per_s2,
            integrator_limit_radps: file.attitude_integrator_limit_degps.map(|x| x * DEG),
            turn_coordination_speed_mps: file.turn_coordination_speed_mps,
            rate_loop_lag_s: file.rate_loop_lag_s,
            command_filter_s: file.attitude_command_filter_s,
        },
        allocation: AllocationParams {
            virtual_weights: file.virtual_weights,
            speed_weight_per_revps: file.speed_weight_per_rpm / RPM,
            tilt_weight_per_rad: file.tilt_weight_per_deg / DEG,
            surface_weight_per_rad: file.surface_weight_per_deg / DEG,
            gamma: file.gamma,
            max_iterations: file.max_iterations,
            motor_lag_s: file.motor_lag_s.unwrap_or_else(|| {
                model.rotors[..n]
                    .iter()
                    .map(|r| r.motor.time_constant_s)
                    .fold(0.0, f64::max)
            }),
        },
        surfaces: SurfaceScheduleParams {
            pitot_noise_variance_m2ps2: file.pitot_noise_variance_m2ps2,
            min_airspeed_mps: file.surface_min_airspeed_mps,
            fade_width_mps: file.surface_fade_width_mps,
        },
        damping: DampingParams {
            coefficients: [aero.c_lp, aero.c_mq, aero.c_nr],
            cross_coefficients: [aero.c_lr, aero.c_np],
            pitch_stiffness_per_rad: aero.c_p * aero.c_l_per_rad,
            yaw_stiffness_per_rad: file.yaw_stiffness_per_rad,
            sideslip_leak_per_s: file.sideslip_leak_per_s,
            fraction: file.damping_cancel_fraction,
        },
        rate_turn_coordination: file.rate_turn_coordination,
        rate_turn_coordination_bank_s: file.rate_turn_coordination_bank_s,
    };
    Ok(FbwData {
        inner,
        rate_limit_radps: file.rate_limit_degps.map(|x| x * DEG),
        attitude_limit_rad: file.attitude_limit_deg.map(|x| x * DEG),
        airspeed_filter_time_constant_s: file.airspeed_filter_time_constant_s,
        airspeed_observer_radps: file.airspeed_observer_radps,
    })
}

fn validate(path: &Path, f: &FbwFile) -> Result<()> {
    let key = |k: &str| format!("fbw.{k}");
    let positive = |k: &str, v: f64| -> Result<()> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(Error::config(
                path,
                key(k),
                format!("must be finite and > 0, got {v}"),
            ))
        }
    };
    let non_negative = |k: &str, v: f64| -> Result<()> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(Error::config(
                path,
                key(k),
                format!("must be finite and >= 0, got {v}"),
            ))
        }
    };
    for i in 0..3 {
        positive(&format!("rate_limit_degps[{i}]"), f.rate_limit_degps[i])?;
        positive(
            &format!("rate_natural_frequency_radps[{i}]"),
            f.rate_natural_frequency_radps[i],
        )?;
        non_negative(&format!("rate_kp_per_s[{i}]"), f.rate_kp_per_s[i])?;
        non_negative(&format!("rate_ki_per_s2[{i}]"), f.rate_ki_per_s2[i])?;
        non_negative(
            &format!("rate_integrator_limit_degps2[{i}]"),
            f.rate_integrator_limit_degps2[i],
        )?;
        non_negative(
            &format!("rate_disturbance_bandwidth_radps[{i}]"),
            f.rate_disturbance_bandwidth_radps[i],
        )?;
    }
    for i in 0..2 {
        positive(&format!("attitude_limit_deg[{i}]"), f.attitude_limit_deg[i])?;
        non_negative(&format!("attitude_kp_per_s[{i}]"), f.attitude_kp_per_s[i])?;
        non_negative(&format!("attitude_ki_per_s2[{i}]"), f.attitude_ki_per_s2[i])?;
        non_negative(
            &format!("attitude_integrator_limit_degps[{i}]"),
            f.attitude_integrator_limit_degps[i],
        )?;
    }
    for (i, w) in f.virtual_weights.iter().enumerate() {
        non_negative(&format!("virtual_weights[{i}]"), *w)?;
    }
    positive("rate_damping_ratio", f.rate_damping_ratio)?;
    non_negative("actuator_lag_s", f.actuator_lag_s)?;
    positive(
        "attitude_natural_frequency_radps",
        f.attitude_natural_frequency_radps,
    )?;
    positive(
        "yaw_rate_natural_frequency_radps",
        f.yaw_rate_natural_frequency_radps,
    )?;
    positive("turn_coordination_speed_mps", f.turn_coordination_speed_mps)?;
    non_negative("rate_loop_lag_s", f.rate_loop_lag_s)?;
    non_negative("attitude_command_filter_s", f.attitude_command_filter_s)?;
    if !f.yaw_stiffness_per_rad.is_finite() {
        return Err(Error::config(
            path,
            key("yaw_stiffness_per_rad"),
            format!("must be finite, got {}", f.yaw_stiffness_per_rad),
        ));
    }
    non_negative("sideslip_leak_per_s", f.sideslip_leak_per_s)?;
    if !(0.0..=1.0).contains(&f.rate_turn_coordination) {
        return Err(Error::config(
            path,
            key("rate_turn_coordination"),
            format!("must lie in [0, 1], got {}", f.rate_turn_coordination),
        ));
    }
    non_negative(
        "rate_turn_coordination_bank_s",
        f.rate_turn_coordination_bank_s,
    )?;
    if !(0.0..=1.0).contains(&f.damping_cancel_fraction) {
        return Err(Error::config(
            path,
            key("damping_cancel_fraction"),
            format!("must lie in [0, 1], got {}", f.damping_cancel_fraction),
        ));
    }
    positive("speed_weight_per_rpm", f.speed_weight_per_rpm)?;
    positive("tilt_weight_per_deg", f.tilt_weight_per_deg)?;
    positive("surface_weight_per_deg", f.surface_weight_per_deg)?;
    positive("gamma", f.gamma)?;
    if let Some(lag) = f.motor_lag_s {
        non_negative("motor_lag_s", lag)?;
    }
    if f.max_iterations == 0 {
        return Err(Error::config(path, key("max_iterations"), "must be >= 1"));
    }
    positive("speed_rate_limit_rpmps", f.speed_rate_limit_rpmps)?;
    non_negative("pitot_noise_variance_m2ps2", f.pitot_noise_variance_m2ps2)?;
    non_negative("airspeed_observer_radps", f.airspeed_observer_radps)?;
    positive(
        "airspeed_filter_time_constant_s",
        f.airspeed_filter_time_constant_s,
    )?;
    non_negative("surface_min_airspeed_mps", f.surface_min_airspeed_mps)?;
    positive("surface_fade_width_mps", f.surface_fade_width_mps)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quadratic_fit_is_exact_on_a_quadratic() {
        let pts: Vec<(f64, f64)> = (0..10)
            .map(|k| {
                let x = k as f64 * 0.1;
                (x, 0.1 - 0.2 * x + 0.05 * x * x)
            })
            .collect();
        let c = fit_quadratic(&pts);
        assert!(
            (c[0] - 0.1).abs() < 1e-12 && (c[1] + 0.2).abs() < 1e-12 && (c[2] - 0.05).abs() < 1e-12
        );
    }
}
