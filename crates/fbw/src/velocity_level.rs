//! Velocity level (METHODS §3.5): airspeed hold and climb-rate hold from hover to
//! wing-borne cruise, one law everywhere, on top of the inner loops.
//!
//! # Observers (the thesis sensors: pitot, barometer, accelerometers)
//! The kinematic acceleration in the heading-level frame (x along the heading, z down)
//! comes from the specific force: `a_h = R_θΦ f_b + (0, 0, g)` with `R_θΦ = R_y(θ) R_x(Φ)`.
//! - airspeed: `V̂̇ = a_h,x − b̂_x + l₁ (V_pitot − V̂)`, `b̂̇_x = −l₂ (V_pitot − V̂)`,
//!   `l₁ = 2 ζ ω_V`, `l₂ = ω_V²` (ζ = 1/√2): the accelerometer carries the fast part, the
//!   noisy pitot the slow part and the accelerometer bias; below
//!   `pitot_min_airspeed_mps` (and when the pitot fails) the GPS ground speed along the
//!   heading replaces the pitot, which measures a magnitude and cannot tell a backward
//!   drift in hover;
//! - climb: the barometer measures altitude, so the model is the triple integrator
//!   (h, ḣ, a-bias) [B 6.13]: `ĥ̇ = v̂ + l₁ e`, `v̂̇ = a_up − b̂ + l₂ e`, `b̂̇ = −l₃ e`,
//!   `e = h_baro − ĥ`, error polynomial `s³ + l₁ s² + l₂ s + l₃ = (s + ω_h)³`.
//!
//! # Laws
//! References: the airspeed command through a first-order model with acceleration,
//! deceleration and jerk limits (`V_ref`, `a_ref`), kept within a lead of `V̂`; the climb-rate command through an
//! acceleration limit, integrated into an altitude reference `h_ref` (the pilot's climb
//! rate becomes a position reference, METHODS §3.5). The linear controllers see two
//! integrator chains and command accelerations:
//!
//! ```text
//! a_x,cmd  = a_ref + k_V (V_ref − V̂) + k_iV ∫(V_ref − V̂)
//! a_up,cmd = ḣ_ref' + ω² (h_ref − ĥ) + 2ζω (ḣ_ref − v̂) + k_ih ∫(h_ref − ĥ)
//! ```
//!
//! # Exact linearization through the allocator
//! The accelerations become the body force request of the propellers and surfaces by
//! incremental inversion: the accelerometers measure the aerodynamic plus propeller force,
//! `m f_b = F_aero + F_prop`, so with the propeller force the on-board model finds at the
//! last commands (through the actuator lag), both through the same low-pass,
//!
//! `F_req,b = F̄_prop,b + m R_θΦᵀ (a_cmd − ā_h)`  (x and z components),
//!
//! which the allocator meets with tilt and rotor speed together (the local linearization
//! of each engine's force in tilt and speed is its `B`). The plant seen by the linear laws
//! is then two integrators behind the filter lag, at every airspeed: no gain schedule,
//! and the model's aerodynamic errors are measured rather than modelled. Rotor speeds stay
//! above `n_min` by the allocator's limits.
//!
//! # Wing and propellers share the lift
//! The [`TransitionSchedule`] (level-flight trims over airspeed) gives the trim pitch
//! `Θ_s(V)`, the propellers' body-z force `Z_s(V)` and the airframe's share of the lift
//! `σ(V)` (0 in hover, 1 in cruise). The pitch command is `Θ_s(V̂) + ΔΘ` with
//! `ΔΘ̇ = −k_Θ σ (Z_req − Z_s)/(m g) − (1 − σ) ΔΘ / τ_Θ`: where the wing can lift, a
//! propeller force beyond the trim share is moved onto the wing by pitching (the α loop
//! of METHODS §3.5 without an α sensor); in hover the correction washes out. A braking
//! force the allocator cannot meet (`X_req < X_achieved`) raises the nose at
//! `k_ΘX (X_achieved − X_req)/(m g)`: the thrust then brakes. The request itself is
//! kept above the backward force the propellers can give, `X_req ≥ −r |Z̄|`: an
//! unreachable braking request drives the allocation to its limits (speeds switching
//! between their bounds step after step); the part below the floor counts as unmet. The
//! preferred tilt and rotor speeds of the allocator are the schedule's at `V̂` (without
//! them the speeds and tilts wander in the allocation's null space, towards rotors at
//! their limits).
//!
//! The correction's nose-up limit `ΔΘ_max` rises to `ΔΘ_brake` while the airspeed
//! reference decelerates (`a_target < −a_decel/2`: braking while climbing needs the
//! nose higher than the lift share does) and comes back to `ΔΘ_max` with the washout's
//! time constant, never rising meanwhile; its nose-down limit `ΔΘ_down` may be wider
//! (a steady updraft `w` asks for `w/V` of nose-down attitude to hold the altitude).
//! Past `α_max` (when set) the correction comes down at `(α̂ − α_max)/τ_α`
//! ([`ALPHA_PULL_DOWN_S`]) whatever drives it, `α̂ = (Θ − ḣ̂/V̂)/cos Φ` from the attitude
//! and the flight path (small angles, a coordinated turn, still air: a vertical gust is
//! not in it).
//!
//! # The propellers' body-z band in wing-borne flight
//! The inversion measures a vertical gust as an acceleration and asks the propellers to
//! cancel it; in cruise they can only do so by tilting up, differentially, against the
//! moments. With `cruise_force_z_band_time_constant_s` τ_z > 0 the allocator is asked for
//! `Z̃ + clamp(Z_req − Z̃, ±m g (c + 1 − σ))`, `Z̃` the request low-passed at τ_z: the
//! propellers follow the request's slow part (a turn, a climb) and, in cruise, at most
//! `c m g` of its fast part; the pitch correction, which sees the whole request, moves the
//! rest onto the wing. In hover (σ = 0) the band is wider than the weight.
//!
//! # Flight phase
//! By the schedule's airframe share at `V̂`: hover below [`HOVER_SHARE`], cruise above
//! [`CRUISE_SHARE`], transition between.
//!
//! # Commands outside the envelope
//! The airspeed command is limited to the schedule's airspeed range and the climb-rate
//! command to `climb_limits_mps`; either limit is reported in the output
//! (`airspeed_cmd_limited`, `climb_cmd_limited`) and nothing beyond it reaches the
//! references or the integrators.
//!
//! # Anti-windup and fallbacks
//! The integrators of an axis freeze while the allocator leaves that force axis unmet by
//! more than [`FORCE_SATURATION_FRACTION`] of the weight; the pitch correction is clamped.
//! A non-finite pitot or barometer sample is skipped (the observer runs on the
//! accelerometers); non-finite accelerations or attitude hold the last valid ones; a state
//! driven non-finite by overflowing inputs restarts the level from the measurements.
//! Whatever the inputs, every output is finite.
use crate::airspeed_observer::AirspeedObserver;
use crate::effectiveness::MAX_ENGINES;
use crate::error::{non_negative, positive};
use crate::finite_or;
use crate::math::Real;
use crate::FbwError;
use nalgebra::{Matrix3, Vector3};

/// Most points of a [`TransitionSchedule`].
pub const MAX_SCHEDULE_POINTS: usize = 24;
/// Airframe share of lift below which the phase is hover.
pub const HOVER_SHARE: Real = 0.1;
/// Airframe share of lift above which the phase is cruise.
pub const CRUISE_SHARE: Real = 0.9;
/// Time constant of the pitch correction's pull-down past the angle-of-attack limit
/// (the correction falls at `(α̂ − α_max) / τ`) \[s\].
pub const ALPHA_PULL_DOWN_S: Real = 0.5;
/// Unmet force (share of the weight) above which a force axis counts as saturated.
pub const FORCE_SATURATION_FRACTION: Real = 0.02;

/// One level-flight trim of the schedule.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SchedulePoint {
    /// Airspeed \[m/s\].
    pub airspeed_mps: Real,
    /// Tilt of the tilting engines \[rad\].
    pub tilt_rad: Real,
    /// Pitch attitude \[rad\].
    pub pitch_rad: Real,
    /// Body-z force of the propellers and surfaces by the on-board model \[N\].
    pub force_z_n: Real,
    /// Airframe share of the lift (0 … 1).
    pub airframe_share: Real,
    /// Rotor speeds of the trim \[rev/s\] (the allocator's preferred speeds).
    pub speed_revps: [Real; MAX_ENGINES],
}

/// Level-flight trims over airspeed, interpolated linearly (clamped at the ends).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TransitionSchedule {
    points: [SchedulePoint; MAX_SCHEDULE_POINTS],
    len: usize,
}

impl TransitionSchedule {
    /// A schedule from 1 … [`MAX_SCHEDULE_POINTS`] points with finite values and strictly
    /// increasing airspeeds.
    pub fn new(points: &[SchedulePoint]) -> Result<Self, FbwError> {
        if points.is_empty() || points.len() > MAX_SCHEDULE_POINTS {
            return Err(FbwError::InvalidParameter {
                parameter: "schedule points",
                value: points.len() as Real,
                reason: "must be 1 … MAX_SCHEDULE_POINTS",
            });
        }
        let mut s = Self {
            points: [SchedulePoint::default(); MAX_SCHEDULE_POINTS],
            len: points.len(),
        };
        for (k, p) in points.iter().enumerate() {
            let all = [
                p.airspeed_mps,
                p.tilt_rad,
                p.pitch_rad,
                p.force_z_n,
                p.airframe_share,
            ];
            if all
                .iter()
                .chain(p.speed_revps.iter())
                .any(|x| !x.is_finite())
            {
                return Err(FbwError::InvalidParameter {
                    parameter: "schedule point",
                    value: p.airspeed_mps,
                    reason: "every value must be finite",
                });
            }
            let previous = k.checked_sub(1).and_then(|j| points.get(j));
            if previous.is_some_and(|q| !(p.airspeed_mps > q.airspeed_mps)) {
                return Err(FbwError::InvalidParameter {
                    parameter: "schedule airspeed_mps",
                    value: p.airspeed_mps,
                    reason: "airspeeds must increase strictly",
                });
            }
            s.points[k] = SchedulePoint {
                airframe_share: p.airframe_share.clamp(0.0, 1.0),
                ..*p
            };
        }
        Ok(s)
    }

    /// The points.
    pub fn points(&self) -> &[SchedulePoint] {
        &self.points[..self.len.min(MAX_SCHEDULE_POINTS)]
    }

    /// The schedule at `airspeed_mps` (a non-finite airspeed gives the first point; the
    /// empty schedule of `Default`, which [`VelocityLevel::new`] refuses, all zeros).
    pub fn at(&self, airspeed_mps: Real) -> SchedulePoint {
        let p = self.points();
        let v = airspeed_mps;
        let Some(&first) = p.first() else {
            return SchedulePoint::default();
        };
        if !v.is_finite() || v <= first.airspeed_mps {
            return first;
        }
        for pair in p.windows(2) {
            let [a, b] = pair else { continue };
            if v <= b.airspeed_mps {
                let w = (v - a.airspeed_mps) / (b.airspeed_mps - a.airspeed_mps);
                let mix = |x: Real, y: Real| x + w * (y - x);
                let mut speed_revps = [0.0; MAX_ENGINES];
                for i in 0..MAX_ENGINES {
                    speed_revps[i] = mix(a.speed_revps[i], b.speed_revps[i]);
                }
                return SchedulePoint {
                    airspeed_mps: v,
                    tilt_rad: mix(a.tilt_rad, b.tilt_rad),
                    pitch_rad: mix(a.pitch_rad, b.pitch_rad),
                    force_z_n: mix(a.force_z_n, b.force_z_n),
                    airframe_share: mix(a.airframe_share, b.airframe_share),
                    speed_revps,
                };
            }
        }
        p.last().copied().unwrap_or(first)
    }
}

/// Gains and limits of the velocity level.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VelocityLevelParams {
    /// Mass \[kg\].
    pub mass_kg: Real,
    /// Gravity \[m/s²\].
    pub gravity_mps2: Real,
    /// Airspeed observer bandwidth ω_V \[rad/s\].
    pub airspeed_observer_radps: Real,
    /// Airspeed below which the observer takes the GPS ground speed along the heading
    /// instead of the pitot (which measures a magnitude, not a direction) \[m/s\].
    pub pitot_min_airspeed_mps: Real,
    /// Climb observer bandwidth ω_h \[rad/s\].
    pub climb_observer_radps: Real,
    /// Airspeed reference: time constant \[s\], acceleration limit \[m/s²\], jerk limit
    /// \[m/s³\].
    pub airspeed_ref_time_constant_s: Real,
    /// Acceleration limit of the airspeed reference \[m/s²\].
    pub airspeed_accel_limit_mps2: Real,
    /// Deceleration limit of the airspeed reference \[m/s²\].
    pub airspeed_decel_limit_mps2: Real,
    /// Largest lead of the airspeed reference over the estimate \[m/s\]: a reference the
    /// aircraft cannot follow waits for it (no run-away, no wind-up).
    pub airspeed_ref_lead_mps: Real,
    /// Jerk limit of the airspeed reference \[m/s³\].
    pub airspeed_jerk_limit_mps3: Real,
    /// `k_V` \[1/s\] and `k_iV` \[1/s²\].
    pub airspeed_gains: [Real; 2],
    /// Climb-rate commands accepted, lowest (descent, negative) and highest \[m/s\]:
    /// beyond them a command is limited and the limit reported.
    pub climb_limits_mps: [Real; 2],
    /// Vertical acceleration limit of the climb-rate reference \[m/s²\].
    pub climb_accel_limit_mps2: Real,
    /// ω \[rad/s\], ζ and `k_ih` \[1/s³\] of the altitude law.
    pub climb_gains: [Real; 3],
    /// Time constant of the incremental-inversion low-pass \[s\].
    pub inversion_filter_s: Real,
    /// Actuator lag the propeller-force estimate is delayed by \[s\].
    pub actuator_lag_s: Real,
    /// `k_Θ` \[rad/s\] of the pitch correction.
    pub pitch_gain_radps: Real,
    /// `k_ΘX` \[rad/s\]: pitch-up per unmet braking force (share of the weight): the nose
    /// comes up to decelerate where the tilt alone cannot.
    pub pitch_brake_gain_radps: Real,
    /// Backward propeller force the request may ask for, per unit of the filtered
    /// propeller force along body z (`X_req ≥ −r |Z̄|`; a tilt past the vertical gives
    /// at most `tan(δ_max − 90°)`); the braking beyond it goes to the pitch-up brake.
    pub backward_force_ratio: Real,
    /// Wash-out time constant τ_Θ of the pitch correction in hover \[s\].
    pub pitch_washout_s: Real,
    /// Nose-up limit of the pitch correction `ΔΘ` \[rad\] (and the least of its
    /// nose-down and braking limits).
    pub pitch_correction_limit_rad: Real,
    /// Limit of the integrators' contribution to each acceleration \[m/s²\].
    pub integrator_limit_mps2: Real,
    /// Nose-down limit of the pitch correction \[rad\] (below `pitch_correction_limit_rad`:
    /// that limit).
    pub pitch_correction_down_limit_rad: Real,
    /// Nose-up limit of the pitch correction while the airspeed reference decelerates
    /// \[rad\] (below `pitch_correction_limit_rad`: that limit).
    pub pitch_brake_limit_rad: Real,
    /// Angle of attack above which the pitch correction is pulled down \[rad\] (0: off;
    /// module header).
    pub alpha_limit_rad: Real,
    /// Half-width of the propellers' body-z band in wing-borne flight, as a share `c` of
    /// the weight (module header).
    pub cruise_force_z_band: Real,
    /// Time constant of the band's centre \[s\] (0: no band).
    pub cruise_force_z_band_time_constant_s: Real,
    /// The level-flight trims.
    pub schedule: TransitionSchedule,
}

/// Flight phase (module header).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FlightPhase {
    /// Propeller-borne.
    #[default]
    Hover,
    /// Lift shared.
    Transition,
    /// Wing-borne.
    Cruise,
}

/// Measurements and commands of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityLevelInput {
    /// Airspeed command \[m/s\].
    pub airspeed_cmd_mps: Real,
    /// Climb-rate command (up positive) \[m/s\].
    pub climb_cmd_mps: Real,
    /// Pitot airspeed \[m/s\] (NaN: no sample).
    pub pitot_mps: Real,
    /// GPS ground speed along the heading \[m/s\] (NaN: no fix).
    pub ground_speed_mps: Real,
    /// Barometric altitude \[m\] (NaN: no sample).
    pub baro_altitude_m: Real,
    /// Specific force, body axes \[m/s²\].
    pub specific_force_b_mps2: Vector3<Real>,
    /// Roll and pitch \[rad\].
    pub attitude_rad: [Real; 2],
    /// Body x and z force of the propellers and surfaces at the last commands, by the
    /// on-board model \[N\].
    pub achieved_force_n: [Real; 2],
    /// The force request of the last step \[N\] (for the anti-windup).
    pub requested_force_n: [Real; 2],
}

/// Outputs of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityLevelOutput {
    /// Body x and z force request of the propellers and surfaces \[N\].
    pub force_request_n: [Real; 2],
    /// Pitch attitude command \[rad\].
    pub pitch_cmd_rad: Real,
    /// Preferred tilt of the tilting engines \[rad\].
    pub preferred_tilt_rad: Real,
    /// Preferred rotor speeds (the schedule's trim speeds) \[rev/s\].
    pub preferred_speed_revps: [Real; MAX_ENGINES],
    /// Estimated airspeed \[m/s\].
    pub airspeed_mps: Real,
    /// Estimated altitude \[m\] and climb rate \[m/s\].
    pub altitude_m: Real,
    /// Estimated climb rate (up positive) \[m/s\].
    pub climb_mps: Real,
    /// References: airspeed \[m/s\], altitude \[m\], climb rate \[m/s\].
    pub airspeed_ref_mps: Real,
    /// Altitude reference \[m\].
    pub altitude_ref_m: Real,
    /// Climb-rate reference \[m/s\].
    pub climb_ref_mps: Real,
    /// Commanded accelerations along the heading and up \[m/s²\].
    pub accel_cmd_mps2: [Real; 2],
    /// Pitch correction ΔΘ \[rad\].
    pub pitch_correction_rad: Real,
    /// Flight phase.
    pub phase: FlightPhase,
    /// The airspeed command was limited to the schedule's airspeed range (the envelope
    /// the schedule covers) this step.
    pub airspeed_cmd_limited: bool,
    /// The climb-rate command was limited to `climb_limits_mps` this step.
    pub climb_cmd_limited: bool,
}

/// The velocity level (module header).
#[derive(Clone, Copy, Debug)]
pub struct VelocityLevel {
    p: VelocityLevelParams,
    dt_s: Real,
    /// Per-step gains `1 − e^(−dt/τ)` of the inversion filter, the actuator lag, the
    /// body-z band's centre and the pitch correction's return to its nose-up limit (1 for
    /// τ = 0).
    inversion_filter_gain: Real,
    actuator_lag_gain: Real,
    force_z_centre_gain: Real,
    pitch_return_gain: Real,
    // Observers.
    airspeed: AirspeedObserver,
    h_hat_m: Real,
    vz_hat_mps: Real,
    bz_hat_mps2: Real,
    // References.
    v_ref_mps: Real,
    a_ref_mps2: Real,
    h_ref_m: Real,
    vz_ref_mps: Real,
    // Laws.
    int_v_mps2: Real,
    int_h_mps2: Real,
    pitch_corr_rad: Real,
    // Inversion.
    accel_h_f: [Real; 2],
    force_lag_n: [Real; 2],
    force_z_centre_n: Real,
    force_f_n: [Real; 2],
    attitude_rad: [Real; 2],
    specific_force_b: Vector3<Real>,
}

/// `R_θΦ = R_y(θ) R_x(Φ)`: body axes to the heading-level frame.
fn body_to_level(roll_rad: Real, pitch_rad: Real) -> Matrix3<Real> {
    let (sf, cf) = crate::math::sincos(roll_rad);
    let (st, ct) = crate::math::sincos(pitch_rad);
    Matrix3::new(
        ct,
        st * sf,
        st * cf, //
        0.0,
        cf,
        -sf, //
        -st,
        ct * sf,
        ct * cf,
    )
}

impl VelocityLevel {
    /// A velocity level stepping every `dt_s` (validates the parameters).
    pub fn new(params: VelocityLevelParams, dt_s: Real) -> Result<Self, FbwError> {
        positive("dt_s", dt_s)?;
        let p = &params;
        if p.schedule.points().is_empty() {
            return Err(FbwError::InvalidParameter {
                parameter: "schedule points",
                value: 0.0,
                reason: "must be 1 … MAX_SCHEDULE_POINTS",
            });
        }
        for (name, v) in [
            ("mass_kg", p.mass_kg),
            ("gravity_mps2", p.gravity_mps2),
            ("airspeed_observer_radps", p.airspeed_observer_radps),
            ("climb_observer_radps", p.climb_observer_radps),
            (
                "airspeed_ref_time_constant_s",
                p.airspeed_ref_time_constant_s,
            ),
            ("airspeed_accel_limit_mps2", p.airspeed_accel_limit_mps2),
            ("airspeed_decel_limit_mps2", p.airspeed_decel_limit_mps2),
            ("airspeed_ref_lead_mps", p.airspeed_ref_lead_mps),
            ("airspeed_jerk_limit_mps3", p.airspeed_jerk_limit_mps3),
            ("climb_accel_limit_mps2", p.climb_accel_limit_mps2),
            ("pitch_washout_s", p.pitch_washout_s),
        ] {
            positive(name, v)?;
        }
        let [kv, kiv] = p.airspeed_gains;
        let [w, zeta, kih] = p.climb_gains;
        for (name, v) in [
            ("pitot_min_airspeed_mps", p.pitot_min_airspeed_mps),
            ("airspeed_gains", kv),
            ("airspeed_gains", kiv),
            ("climb_gains", w),
            ("climb_gains", zeta),
            ("climb_gains", kih),
            ("inversion_filter_s", p.inversion_filter_s),
            ("actuator_lag_s", p.actuator_lag_s),
            ("pitch_gain_radps", p.pitch_gain_radps),
            ("pitch_brake_gain_radps", p.pitch_brake_gain_radps),
            ("backward_force_ratio", p.backward_force_ratio),
            ("pitch_correction_limit_rad", p.pitch_correction_limit_rad),
            ("integrator_limit_mps2", p.integrator_limit_mps2),
            (
                "pitch_correction_down_limit_rad",
                p.pitch_correction_down_limit_rad,
            ),
            ("pitch_brake_limit_rad", p.pitch_brake_limit_rad),
            ("alpha_limit_rad", p.alpha_limit_rad),
            ("cruise_force_z_band", p.cruise_force_z_band),
            (
                "cruise_force_z_band_time_constant_s",
                p.cruise_force_z_band_time_constant_s,
            ),
        ] {
            non_negative(name, v)?;
        }
        let [c_lo, c_hi] = p.climb_limits_mps;
        if !(c_lo.is_finite() && c_hi.is_finite() && c_lo <= 0.0 && c_hi >= 0.0) {
            return Err(FbwError::InvalidParameter {
                parameter: "climb_limits_mps",
                value: c_lo,
                reason: "must be finite, the lowest ≤ 0 ≤ the highest",
            });
        }
        let step_gain = |tau: Real| {
            if tau > 0.0 {
                1.0 - crate::math::exp(-dt_s / tau)
            } else {
                1.0
            }
        };
        let mut s = Self {
            p: params,
            dt_s,
            inversion_filter_gain: step_gain(params.inversion_filter_s),
            actuator_lag_gain: step_gain(params.actuator_lag_s),
            force_z_centre_gain: step_gain(params.cruise_force_z_band_time_constant_s),
            pitch_return_gain: step_gain(params.pitch_washout_s),
            airspeed: AirspeedObserver::default(),
            h_hat_m: 0.0,
            vz_hat_mps: 0.0,
            bz_hat_mps2: 0.0,
            v_ref_mps: 0.0,
            a_ref_mps2: 0.0,
            h_ref_m: 0.0,
            vz_ref_mps: 0.0,
            int_v_mps2: 0.0,
            int_h_mps2: 0.0,
            pitch_corr_rad: 0.0,
            accel_h_f: [0.0; 2],
            force_lag_n: [0.0; 2],
            force_z_centre_n: 0.0,
            force_f_n: [0.0; 2],
            attitude_rad: [0.0; 2],
            specific_force_b: Vector3::new(0.0, 0.0, -params.gravity_mps2),
        };
        s.reset(0.0, 0.0, [0.0; 2], [0.0; 2]);
        Ok(s)
    }

    /// The parameters.
    pub fn params(&self) -> &VelocityLevelParams {
        &self.p
    }

    /// Engages in steady flight at `airspeed_mps` and `altitude_m` with the attitude and
    /// the propeller force of the engagement commands: references at the estimates,
    /// integrators cleared, the pitch correction set so that the pitch command is the
    /// engagement pitch (bumpless).
    pub fn reset(
        &mut self,
        airspeed_mps: Real,
        altitude_m: Real,
        attitude_rad: [Real; 2],
        force_n: [Real; 2],
    ) {
        let v = finite_or(airspeed_mps, 0.0).max(0.0);
        let h = finite_or(altitude_m, 0.0);
        self.attitude_rad = [
            finite_or(attitude_rad[0], 0.0),
            finite_or(attitude_rad[1], 0.0),
        ];
        self.airspeed.reset(v);
        self.h_hat_m = h;
        self.vz_hat_mps = 0.0;
        self.bz_hat_mps2 = 0.0;
        self.v_ref_mps = v;
        self.a_ref_mps2 = 0.0;
        self.h_ref_m = h;
        self.vz_ref_mps = 0.0;
        self.int_v_mps2 = 0.0;
        self.int_h_mps2 = 0.0;
        let lim = self.p.pitch_correction_limit_rad;
        self.pitch_corr_rad =
            (self.attitude_rad[1] - self.p.schedule.at(v).pitch_rad).clamp(-lim, lim);
        self.accel_h_f = [0.0; 2];
        let f = [finite_or(force_n[0], 0.0), finite_or(force_n[1], 0.0)];
        self.force_lag_n = f;
        self.force_z_centre_n = f[1];
        self.force_f_n = f;
        self.specific_force_b = body_to_level(self.attitude_rad[0], self.attitude_rad[1])
            .transpose()
            * Vector3::new(0.0, 0.0, -self.p.gravity_mps2);
    }

    /// One step (module header).
    pub fn step(&mut self, input: &VelocityLevelInput) -> VelocityLevelOutput {
        let p = &self.p;
        let dt = self.dt_s;
        let g = p.gravity_mps2;
        let m = p.mass_kg;
        for k in 0..2 {
            if input.attitude_rad[k].is_finite() {
                self.attitude_rad[k] = input.attitude_rad[k];
            }
        }
        if input.specific_force_b_mps2.iter().all(|x| x.is_finite()) {
            self.specific_force_b = input.specific_force_b_mps2;
        }
        let r = body_to_level(self.attitude_rad[0], self.attitude_rad[1]);
        let a_h = r * self.specific_force_b + Vector3::new(0.0, 0.0, g);
        let (a_x, a_up) = (a_h[0], -a_h[2]);

        // Observers: predict over the step with the accelerometers, then correct with
        // this tick's pitot (or GPS) and barometer samples.
        self.airspeed.predict(dt, a_x);
        self.h_hat_m += dt * self.vz_hat_mps + 0.5 * dt * dt * (a_up - self.bz_hat_mps2);
        self.vz_hat_mps += dt * (a_up - self.bz_hat_mps2);
        let wv = p.airspeed_observer_radps;
        let slow = self.airspeed.airspeed_mps() < p.pitot_min_airspeed_mps;
        let measured =
            if (slow || !input.pitot_mps.is_finite()) && input.ground_speed_mps.is_finite() {
                input.ground_speed_mps
            } else {
                input.pitot_mps
            };
        self.airspeed.correct(dt, measured, wv);
        let wh = p.climb_observer_radps;
        if input.baro_altitude_m.is_finite() {
            let e_h = input.baro_altitude_m - self.h_hat_m;
            self.h_hat_m += dt * 3.0 * wh * e_h;
            self.vz_hat_mps += dt * 3.0 * wh * wh * e_h;
            self.bz_hat_mps2 -= dt * wh * wh * wh * e_h;
        }
        let v_hat = self.airspeed.airspeed_mps();

        // References.
        let pts = p.schedule.points();
        let (v_lo, v_hi) = match (pts.first(), pts.last()) {
            (Some(first), Some(last)) => (first.airspeed_mps.max(0.0), last.airspeed_mps),
            _ => (0.0, 0.0),
        };
        let v_raw = finite_or(input.airspeed_cmd_mps, self.v_ref_mps);
        let v_cmd = v_raw.clamp(v_lo, v_hi.max(v_lo));
        let airspeed_cmd_limited = v_cmd != v_raw;
        let a_target = ((v_cmd - self.v_ref_mps) / p.airspeed_ref_time_constant_s)
            .clamp(-p.airspeed_decel_limit_mps2, p.airspeed_accel_limit_mps2);
        let jerk = p.airspeed_jerk_limit_mps3 * dt;
        self.a_ref_mps2 += (a_target - self.a_ref_mps2).clamp(-jerk, jerk);
        let lead = p.airspeed_ref_lead_mps;
        self.v_ref_mps = (self.v_ref_mps + dt * self.a_ref_mps2)
            .clamp(v_hat - lead, v_hat + lead)
            .max(0.0);
        let vz_raw = finite_or(input.climb_cmd_mps, self.vz_ref_mps);
        let vz_cmd = vz_raw.clamp(p.climb_limits_mps[0], p.climb_limits_mps[1]);
        let climb_cmd_limited = vz_cmd != vz_raw;
        let dvz = (vz_cmd - self.vz_ref_mps).clamp(
            -p.climb_accel_limit_mps2 * dt,
            p.climb_accel_limit_mps2 * dt,
        );
        self.vz_ref_mps += dvz;
        let az_ref = dvz / dt;
        self.h_ref_m += dt * self.vz_ref_mps;

        // Anti-windup: the force axes the allocator left unmet.
        let unmet = |k: usize| {
            (input.requested_force_n[k] - input.achieved_force_n[k]).abs()
                > FORCE_SATURATION_FRACTION * m * g
        };
        let (sat_x, sat_z) = (unmet(0), unmet(1));

        // Linear laws.
        let [kv, kiv] = p.airspeed_gains;
        let ev = self.v_ref_mps - v_hat;
        let lim = p.integrator_limit_mps2;
        if !sat_x {
            self.int_v_mps2 = (self.int_v_mps2 + dt * kiv * ev).clamp(-lim, lim);
        }
        let ax_cmd = self.a_ref_mps2 + kv * ev + self.int_v_mps2;
        let [w, zeta, kih] = p.climb_gains;
        let eh = self.h_ref_m - self.h_hat_m;
        if !sat_z {
            self.int_h_mps2 = (self.int_h_mps2 + dt * kih * eh).clamp(-lim, lim);
        }
        let aup_cmd = az_ref
            + w * w * eh
            + 2.0 * zeta * w * (self.vz_ref_mps - self.vz_hat_mps)
            + self.int_h_mps2;

        // Incremental inversion.
        let (k_f, k_act) = (self.inversion_filter_gain, self.actuator_lag_gain);
        for k in 0..2 {
            let f = finite_or(input.achieved_force_n[k], self.force_lag_n[k]);
            self.force_lag_n[k] += k_act * (f - self.force_lag_n[k]);
            self.force_f_n[k] += k_f * (self.force_lag_n[k] - self.force_f_n[k]);
        }
        self.accel_h_f[0] += k_f * (a_x - self.accel_h_f[0]);
        self.accel_h_f[1] += k_f * (a_up - self.accel_h_f[1]);
        let da_h = Vector3::new(
            ax_cmd - self.accel_h_f[0],
            0.0,
            -(aup_cmd - self.accel_h_f[1]),
        );
        let df_b = r.transpose() * da_h * m;
        let force_x_raw = self.force_f_n[0] + df_b[0];
        // A braking force beyond what the propellers can push backwards is not asked of
        // the allocator (it would drive every actuator to a limit); the pitch-up brake
        // takes it.
        let force_x_floor = -p.backward_force_ratio * self.force_f_n[1].abs();
        let force = [force_x_raw.max(force_x_floor), self.force_f_n[1] + df_b[2]];

        // Lift sharing through pitch.
        let s = p.schedule.at(v_hat);
        let share = s.airframe_share;
        let force_z = if p.cruise_force_z_band_time_constant_s > 0.0 {
            self.force_z_centre_n += self.force_z_centre_gain
                * (finite_or(force[1], self.force_z_centre_n) - self.force_z_centre_n);
            let band = m * g * (p.cruise_force_z_band + 1.0 - share);
            self.force_z_centre_n + (force[1] - self.force_z_centre_n).clamp(-band, band)
        } else {
            force[1]
        };
        let force_alloc = [force[0], force_z];
        let climl = p.pitch_correction_limit_rad;
        let brake_unmet =
            (force_x_raw.min(input.requested_force_n[0]) - input.achieved_force_n[0]).min(0.0);
        let brake_unmet = finite_or(brake_unmet, 0.0);
        let corr_before = self.pitch_corr_rad;
        self.pitch_corr_rad += dt
            * (-p.pitch_gain_radps * share * (force[1] - s.force_z_n) / (m * g)
                - p.pitch_brake_gain_radps * brake_unmet / (m * g)
                - (1.0 - share) * self.pitch_corr_rad / p.pitch_washout_s);
        let brake_limit = p.pitch_brake_limit_rad.max(climl);
        let up = if a_target < -0.5 * p.airspeed_decel_limit_mps2 {
            brake_limit
        } else {
            climl
        };
        if self.pitch_corr_rad > up {
            // Above the nose-up limit when a brake ends: back to it, never further up.
            let back = up + (corr_before - up).max(0.0) * (1.0 - self.pitch_return_gain);
            self.pitch_corr_rad = self.pitch_corr_rad.min(back);
        }
        // Angle of attack from the attitude and the flight path (small angles, a
        // coordinated turn, still air): past the limit the correction comes down.
        if p.alpha_limit_rad > 0.0 && v_hat > p.pitot_min_airspeed_mps {
            // `r[(1, 1)]` is cos Φ of the step's attitude.
            let alpha = (self.attitude_rad[1] - self.vz_hat_mps / v_hat) / r[(1, 1)].max(0.5);
            let excess = alpha - p.alpha_limit_rad;
            if excess > 0.0 {
                let cap = corr_before - dt * excess / ALPHA_PULL_DOWN_S;
                self.pitch_corr_rad = self.pitch_corr_rad.min(cap);
            }
        }
        let down = p.pitch_correction_down_limit_rad.max(climl);
        self.pitch_corr_rad = self.pitch_corr_rad.clamp(-down, brake_limit);

        // A state driven non-finite (overflowing inputs) restarts from the measurements.
        let state = [
            self.airspeed.airspeed_mps(),
            self.airspeed.bias_mps2(),
            self.h_hat_m,
            self.vz_hat_mps,
            self.bz_hat_mps2,
            self.v_ref_mps,
            self.a_ref_mps2,
            self.h_ref_m,
            self.vz_ref_mps,
            self.int_v_mps2,
            self.int_h_mps2,
            self.pitch_corr_rad,
            self.accel_h_f[0],
            self.accel_h_f[1],
            self.force_f_n[0],
            self.force_f_n[1],
            self.force_lag_n[0],
            self.force_lag_n[1],
            self.force_z_centre_n,
        ];
        if state.iter().any(|x| !x.is_finite()) || !(force[0].is_finite() && force[1].is_finite()) {
            let v = finite_or(input.pitot_mps, 0.0);
            let h = finite_or(input.baro_altitude_m, 0.0);
            let f = input.achieved_force_n;
            self.reset(v, h, self.attitude_rad, f);
            let s0 = self.p.schedule.at(self.airspeed.airspeed_mps());
            return VelocityLevelOutput {
                force_request_n: self.force_f_n,
                pitch_cmd_rad: s0.pitch_rad + self.pitch_corr_rad,
                preferred_tilt_rad: s0.tilt_rad,
                preferred_speed_revps: s0.speed_revps,
                airspeed_mps: self.airspeed.airspeed_mps(),
                altitude_m: self.h_hat_m,
                climb_mps: 0.0,
                airspeed_ref_mps: self.v_ref_mps,
                altitude_ref_m: self.h_ref_m,
                climb_ref_mps: 0.0,
                accel_cmd_mps2: [0.0; 2],
                pitch_correction_rad: self.pitch_corr_rad,
                phase: FlightPhase::Hover,
                airspeed_cmd_limited,
                climb_cmd_limited,
            };
        }
        let phase = if share < HOVER_SHARE {
            FlightPhase::Hover
        } else if share > CRUISE_SHARE {
            FlightPhase::Cruise
        } else {
            FlightPhase::Transition
        };
        VelocityLevelOutput {
            force_request_n: force_alloc,
            pitch_cmd_rad: s.pitch_rad + self.pitch_corr_rad,
            preferred_tilt_rad: s.tilt_rad,
            preferred_speed_revps: s.speed_revps,
            airspeed_mps: v_hat,
            altitude_m: self.h_hat_m,
            climb_mps: self.vz_hat_mps,
            airspeed_ref_mps: self.v_ref_mps,
            altitude_ref_m: self.h_ref_m,
            climb_ref_mps: self.vz_ref_mps,
            accel_cmd_mps2: [ax_cmd, aup_cmd],
            pitch_correction_rad: self.pitch_corr_rad,
            phase,
            airspeed_cmd_limited,
            climb_cmd_limited,
        }
    }
}
