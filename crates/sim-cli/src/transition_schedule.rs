//! The `[fbw.velocity]` section of an aircraft file and the velocity level's transition
//! schedule built from it by trimming (METHODS §2, §3.5).
//!
//! Each schedule point is a level-flight trim ([`crate::trim_presets::Preset::Level`]) at
//! `schedule_airspeed_mps[k]` with the tilting rotors at `schedule_tilt_deg[k]` (the
//! conversion corridor of `tiltsim envelope`). Kept per point: the trim pitch, the body-z
//! force of the propellers and surfaces by the FBW's on-board model at the trim commands,
//! the rotor speeds, and the airframe share of the lift `η_airframe / (η_airframe + η_propellers)`. A point
//! that does not trim is an error naming the file, the key and the reason.
//!
//! ```toml
//! [fbw.velocity]
//! schedule_airspeed_mps = [0.0, 8.0, 12.0, 14.0, 16.0, 18.0, 20.0, 22.0, 26.0]
//! schedule_tilt_deg     = [90.0, 90.0, 85.0, 75.0, 70.0, 55.0, 25.0, 0.0, 0.0]
//! airspeed_observer_radps = 0.3       # pitot + accelerometer crossover
//! pitot_min_airspeed_mps = 5.0       # GPS ground speed below (hover)
//! climb_observer_radps = 1.0          # barometer + accelerometer, (s + ω)³
//! airspeed_ref_time_constant_s = 2.0  # airspeed reference
//! airspeed_accel_limit_mps2 = 1.0
//! airspeed_decel_limit_mps2 = 0.5
//! airspeed_ref_lead_mps = 2.0         # the reference waits for the aircraft
//! airspeed_jerk_limit_mps3 = 0.5
//! airspeed_gains = [0.8, 0.1]         # k_V [1/s], k_iV [1/s²]
//! climb_limits_mps = [-3.0, 6.0]      # climb commands beyond are limited (reported)
//! climb_accel_limit_mps2 = 1.0
//! climb_gains = [1.2, 0.9, 0.1]       # ω [rad/s], ζ, k_ih [1/s³]
//! inversion_filter_s = 0.1            # incremental-inversion low-pass
//! pitch_gain_radps = 0.1              # lift moved to the wing by pitch
//! pitch_brake_gain_radps = 0.5       # nose up where the tilt cannot brake
//! backward_force_ratio = 0.05        # X_req ≥ −0.05 |Z|: braking beyond goes to pitch
//! force_weights = [0.1, 0.3]          # allocation weights of X, Z in this mode
//! pitch_washout_s = 3.0
//! pitch_correction_limit_deg = 4.0   # nose-up limit (and the least of the two below)
//! integrator_limit_mps2 = 2.0
//! pitch_correction_down_limit_deg = 0.0   # nose-down limit (0: pitch_correction_limit_deg)
//! pitch_brake_limit_deg = 0.0             # nose-up limit while braking (0: the same)
//! alpha_limit_deg = 0.0                   # estimated α past which the correction falls (0: off)
//! cruise_force_z_band = 0.0               # propellers' fast body-z share in cruise (× m g)
//! cruise_force_z_band_time_constant_s = 0.0   # centre of that band (0: no band)
//! ```
//! The defaults of the last five leave those limits off; the eVTOL's file sets them
//! (`fbw::velocity_level`'s header states the laws).
use crate::aircraft_file::Aircraft;
use crate::error::{Error, Result};
use crate::trim_presets::{TiltSetting, TrimRequest};
use fbw::effectiveness::MAX_ENGINES;
use fbw::inner_loop::{InnerLoop, InnerLoopParams};
use fbw::velocity_level::{
    SchedulePoint, TransitionSchedule, VelocityLevelParams, MAX_SCHEDULE_POINTS,
};
use fdm_core::tiltrotor::MAX_ROTORS;
use fdm_core::Vector3;
use serde::Deserialize;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The `[fbw.velocity]` section (module header).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VelocityFile {
    /// Schedule airspeeds \[m/s\], strictly increasing.
    pub schedule_airspeed_mps: Vec<f64>,
    /// Tilt of the tilting rotors at each airspeed \[deg\].
    pub schedule_tilt_deg: Vec<f64>,
    /// Airspeed observer bandwidth \[rad/s\].
    #[serde(default = "d_airspeed_observer")]
    pub airspeed_observer_radps: f64,
    /// Below this airspeed the GPS ground speed replaces the pitot \[m/s\].
    #[serde(default = "d_pitot_min")]
    pub pitot_min_airspeed_mps: f64,
    /// Climb observer bandwidth \[rad/s\].
    #[serde(default = "d_climb_observer")]
    pub climb_observer_radps: f64,
    /// Airspeed reference time constant \[s\].
    #[serde(default = "d_ref_tau")]
    pub airspeed_ref_time_constant_s: f64,
    /// Airspeed reference acceleration limit \[m/s²\].
    #[serde(default = "d_one")]
    pub airspeed_accel_limit_mps2: f64,
    /// Airspeed reference deceleration limit \[m/s²\].
    #[serde(default = "d_decel")]
    pub airspeed_decel_limit_mps2: f64,
    /// Airspeed reference lead limit \[m/s\].
    #[serde(default = "d_lead")]
    pub airspeed_ref_lead_mps: f64,
    /// Airspeed reference jerk limit \[m/s³\].
    #[serde(default = "d_jerk")]
    pub airspeed_jerk_limit_mps3: f64,
    /// `k_V` \[1/s\], `k_iV` \[1/s²\].
    #[serde(default = "d_airspeed_gains")]
    pub airspeed_gains: [f64; 2],
    /// Climb-rate commands accepted, lowest and highest \[m/s\].
    #[serde(default = "d_climb_limits")]
    pub climb_limits_mps: [f64; 2],
    /// Climb-rate reference acceleration limit \[m/s²\].
    #[serde(default = "d_one")]
    pub climb_accel_limit_mps2: f64,
    /// ω \[rad/s\], ζ, `k_ih` \[1/s³\] of the altitude law.
    #[serde(default = "d_climb_gains")]
    pub climb_gains: [f64; 3],
    /// Incremental-inversion low-pass \[s\].
    #[serde(default = "d_inversion")]
    pub inversion_filter_s: f64,
    /// Pitch correction gain \[rad/s\].
    #[serde(default = "d_pitch_gain")]
    pub pitch_gain_radps: f64,
    /// Pitch-up per unmet braking force \[rad/s\].
    #[serde(default = "d_brake_gain")]
    pub pitch_brake_gain_radps: f64,
    /// Backward propeller force per unit of body-z propeller force the request may ask.
    #[serde(default = "d_backward_force_ratio")]
    pub backward_force_ratio: f64,
    /// Allocation weights of the force axes X, Z in the velocity mode \[1/N\] (replace
    /// `fbw.virtual_weights[3..5]`: the moments keep priority over an unmet force).
    #[serde(default = "d_force_weights")]
    pub force_weights: [f64; 2],
    /// Pitch correction wash-out in hover \[s\].
    #[serde(default = "d_washout")]
    pub pitch_washout_s: f64,
    /// Nose-up limit of the pitch correction \[deg\] (and the least of its nose-down and
    /// braking limits).
    #[serde(default = "d_pitch_limit")]
    pub pitch_correction_limit_deg: f64,
    /// Integrator limit \[m/s²\].
    #[serde(default = "d_int_limit")]
    pub integrator_limit_mps2: f64,
    /// Half-width of the propellers' body-z band in wing-borne flight, as a share of the
    /// weight.
    #[serde(default)]
    pub cruise_force_z_band: f64,
    /// Time constant of the centre of that band \[s\] (0: no band).
    #[serde(default)]
    pub cruise_force_z_band_time_constant_s: f64,
    /// Upper limit of the pitch correction while the airspeed reference decelerates
    /// \[deg\] (0: `pitch_correction_limit_deg`).
    #[serde(default)]
    pub pitch_brake_limit_deg: f64,
    /// Angle of attack (estimated from the attitude and the flight path) above which the
    /// pitch correction is pulled down \[deg\] (0: off).
    #[serde(default)]
    pub alpha_limit_deg: f64,
    /// Nose-down limit of the pitch correction \[deg\] (0: `pitch_correction_limit_deg`).
    #[serde(default)]
    pub pitch_correction_down_limit_deg: f64,
}

fn d_airspeed_observer() -> f64 {
    0.3
}
fn d_pitot_min() -> f64 {
    5.0
}
fn d_climb_observer() -> f64 {
    1.0
}
fn d_ref_tau() -> f64 {
    2.0
}
fn d_one() -> f64 {
    1.0
}
fn d_decel() -> f64 {
    0.5
}
fn d_lead() -> f64 {
    2.0
}
fn d_jerk() -> f64 {
    0.5
}
fn d_airspeed_gains() -> [f64; 2] {
    [0.8, 0.1]
}
fn d_climb_limits() -> [f64; 2] {
    [-3.0, 6.0]
}
fn d_climb_gains() -> [f64; 3] {
    [1.2, 0.9, 0.1]
}
fn d_inversion() -> f64 {
    0.1
}
fn d_pitch_gain() -> f64 {
    0.1
}
fn d_brake_gain() -> f64 {
    0.5
}
fn d_backward_force_ratio() -> f64 {
    0.05
}
fn d_force_weights() -> [f64; 2] {
    [0.1, 0.3]
}
fn d_washout() -> f64 {
    3.0
}
fn d_pitch_limit() -> f64 {
    4.0
}
fn d_int_limit() -> f64 {
    2.0
}

/// The velocity mode's allocation weights of X and Z (`force_weights`), when the
/// aircraft has a `[fbw.velocity]` section.
pub fn force_weights(aircraft: &Aircraft) -> Option<[f64; 2]> {
    aircraft
        .file
        .fbw
        .as_ref()
        .and_then(|f| f.velocity.as_ref())
        .map(|v| v.force_weights)
}

/// The aircraft's `[fbw.velocity]` section, checked without trimming it (present, the
/// schedule's arrays of one length with finite values and increasing airspeeds): what a
/// scenario file checks when it names the velocity mode.
pub fn velocity_section(aircraft: &Aircraft) -> Result<&VelocityFile> {
    let path = aircraft.path.as_path();
    let key = |k: &str| format!("fbw.velocity.{k}");
    let Some(f) = aircraft.file.fbw.as_ref().and_then(|f| f.velocity.as_ref()) else {
        return Err(Error::config(
            path,
            "fbw.velocity",
            "the velocity mode needs the section [fbw.velocity] (schedule_airspeed_mps, schedule_tilt_deg)",
        ));
    };
    let n = f.schedule_airspeed_mps.len();
    if n == 0 || n > MAX_SCHEDULE_POINTS || f.schedule_tilt_deg.len() != n {
        return Err(Error::config(
            path,
            key("schedule_tilt_deg"),
            format!(
                "schedule_airspeed_mps and schedule_tilt_deg need the same number of points, 1 … {MAX_SCHEDULE_POINTS} (got {n} and {})",
                f.schedule_tilt_deg.len()
            ),
        ));
    }
    for k in 0..n {
        let v = f.schedule_airspeed_mps[k];
        let tilt = f.schedule_tilt_deg[k];
        if !(v.is_finite() && v >= 0.0) || (k > 0 && v <= f.schedule_airspeed_mps[k - 1]) {
            return Err(Error::config(
                path,
                key(&format!("schedule_airspeed_mps[{k}]")),
                format!("airspeeds must be finite, ≥ 0 and strictly increasing, got {v}"),
            ));
        }
        if !tilt.is_finite() {
            return Err(Error::config(
                path,
                key(&format!("schedule_tilt_deg[{k}]")),
                format!("must be finite, got {tilt}"),
            ));
        }
    }
    Ok(f)
}

/// The velocity-level parameters of `aircraft` (module header): its `[fbw.velocity]`
/// section with the schedule trimmed. `inner` is the FBW's inner-loop data (its on-board
/// model gives the schedule's forces); `actuator_lag_s` the inner loop's.
pub fn velocity_params(
    aircraft: &Aircraft,
    inner: &InnerLoopParams,
    actuator_lag_s: f64,
) -> Result<VelocityLevelParams> {
    let path = aircraft.path.as_path();
    let key = |k: &str| format!("fbw.velocity.{k}");
    let f = velocity_section(aircraft)?;
    let n = f.schedule_airspeed_mps.len();
    let mut probe = InnerLoop::new(*inner, 0.01)
        .map_err(|e| Error::config(path, "fbw", format!("FBW parameters rejected: {e}")))?;
    let mut points = Vec::with_capacity(n);
    for k in 0..n {
        let v = f.schedule_airspeed_mps[k];
        let tilt = f.schedule_tilt_deg[k];
        let req = TrimRequest::level(v, TiltSetting::Given(tilt * DEG), 0.0);
        let problem = crate::trim_presets::build(aircraft, &req)?;
        let result = problem.problem.solve(&aircraft.model, &problem.env);
        if result.status != fdm_core::trim::Status::Converged {
            return Err(Error::config(
                path,
                key(&format!("schedule_tilt_deg[{k}]")),
                format!(
                    "level flight at {v} m/s with tilt {tilt}° does not trim ({:?}, residual {:.2e}; `tiltsim trim --preset level --speed {v} --tilt-deg {tilt}` shows why)",
                    result.status, result.residual_norm
                ),
            ));
        }
        let (_, outputs) = aircraft.model.derivative(
            &problem.env,
            &result.state.to_vector(),
            &result.commands,
            &problem.problem.faults,
            &Vector3::zeros(),
        );
        let o = (result, outputs);
        let u = crate::fbw_controller::actuator_vector(&o.0.commands);
        probe.reset(&u, &Vector3::zeros(), [0.0, 0.0], v, 0.0);
        let forces = probe.virtual_controls(&u);
        let lift = o.1.airframe_load_factor + o.1.propeller_load_factor;
        let share = if lift.abs() > 1e-9 {
            (o.1.airframe_load_factor / lift).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mut speed_revps = [0.0; MAX_ENGINES];
        for (i, sp) in speed_revps.iter_mut().enumerate().take(MAX_ROTORS) {
            *sp = o.0.commands.rotor_speed_revps[i];
        }
        points.push(SchedulePoint {
            airspeed_mps: v,
            tilt_rad: tilt * DEG,
            pitch_rad: o.0.state.body.q_eb.to_euler().pitch_rad,
            force_z_n: forces[4],
            airframe_share: share,
            speed_revps,
        });
    }
    let schedule = TransitionSchedule::new(&points)
        .map_err(|e| Error::config(path, key("schedule_airspeed_mps"), e.to_string()))?;
    let mass_kg = crate::aircraft_report::mass_at(
        &aircraft.model,
        &aircraft.hover_tilts_rad()[..aircraft.model.rotor_count],
    )
    .mass_kg;
    Ok(VelocityLevelParams {
        mass_kg,
        gravity_mps2: fdm_core::atmosphere::STANDARD_GRAVITY_MPS2,
        airspeed_observer_radps: f.airspeed_observer_radps,
        pitot_min_airspeed_mps: f.pitot_min_airspeed_mps,
        climb_observer_radps: f.climb_observer_radps,
        airspeed_ref_time_constant_s: f.airspeed_ref_time_constant_s,
        airspeed_accel_limit_mps2: f.airspeed_accel_limit_mps2,
        airspeed_decel_limit_mps2: f.airspeed_decel_limit_mps2,
        airspeed_ref_lead_mps: f.airspeed_ref_lead_mps,
        airspeed_jerk_limit_mps3: f.airspeed_jerk_limit_mps3,
        airspeed_gains: f.airspeed_gains,
        climb_limits_mps: f.climb_limits_mps,
        climb_accel_limit_mps2: f.climb_accel_limit_mps2,
        climb_gains: f.climb_gains,
        inversion_filter_s: f.inversion_filter_s,
        actuator_lag_s,
        pitch_gain_radps: f.pitch_gain_radps,
        pitch_brake_gain_radps: f.pitch_brake_gain_radps,
        backward_force_ratio: f.backward_force_ratio,
        pitch_washout_s: f.pitch_washout_s,
        pitch_correction_limit_rad: f.pitch_correction_limit_deg * DEG,
        integrator_limit_mps2: f.integrator_limit_mps2,
        cruise_force_z_band: f.cruise_force_z_band,
        cruise_force_z_band_time_constant_s: f.cruise_force_z_band_time_constant_s,
        pitch_brake_limit_rad: f.pitch_brake_limit_deg * DEG,
        alpha_limit_rad: f.alpha_limit_deg * DEG,
        pitch_correction_down_limit_rad: f.pitch_correction_down_limit_deg * DEG,
        schedule,
    })
}
