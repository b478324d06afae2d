//! The whole FBW of one flight computer step: sensors and pilot in, actuator commands
//! out (METHODS §3.1–§3.6). The host simulator and the firmware both fly this.
//!
//! Each step:
//! - the pitot airspeed goes through a first-order low-pass (the noise reduction of
//!   METHODS §3.6) or, with `airspeed_observer_radps` > 0, through the
//!   [`AirspeedObserver`] with the body-x acceleration of the accelerometer, pitch, pitch
//!   rate and α ([`body_x_acceleration_mps2`]; a non-finite one reads as 0): the airspeed
//!   of the inner loops in rate and attitude modes (velocity mode flies its level's
//!   observer);
//! - velocity mode: the [`VelocityLevel`] holds the airspeed and climb-rate commands
//!   (the initial airspeed and 0 when NaN) from the pitot, the GPS ground speed along the
//!   heading `v_N cos ψ + v_E sin ψ`, the barometer and the accelerometers; it commands
//!   the force request, the pitch attitude and the preferred tilt and rotor speeds. The
//!   roll stick banks: stick × roll limit, at most the bank of a coordinated turn at
//!   half the yaw-rate limit, `atan(½ r_max (V − V_c)⁺ / g)` (none below the
//!   turn-coordination speed V_c, where hover keeps its wings level);
//! - attitude mode: roll and pitch = the engagement (trim) attitude + stick × attitude
//!   limit; the force request holds the engagement propeller force with its body-z part
//!   divided by `cos Φ cos Θ / (cos Φ₀ cos Θ₀)` (at least ½) so that banking or pitching
//!   in hover keeps the vertical thrust;
//! - rate mode: body rates = stick × rate limits;
//! - in every mode the pedals command yaw rate (pedal × yaw-rate limit), a tilt command
//!   (not NaN) becomes every engine's preferred tilt outside velocity mode, and the
//!   [`InnerLoop`] allocates.
//!
//! Engagement happens on the first step after [`Cascade::reset`], from that step's
//! sensors and the initial actuator positions given there. An invalid sensor is passed in
//! as NaN; the fallbacks of the levels apply (module headers of
//! [`crate::inner_loop`] and [`crate::velocity_level`]).
use crate::airspeed_observer::{body_x_acceleration_mps2, AirspeedObserver};
use crate::attitude_level::GRAVITY_MPS2;
use crate::effectiveness::{ActuatorVector, ACTUATORS, MAX_ENGINES, TILT_OFFSET};
use crate::filters::{Filter, LowPass};
use crate::inner_loop::{InnerLoop, InnerLoopInput, InnerLoopOutput, InnerLoopParams, InnerMode};
use crate::math::{atan, cos, sincos, Real};
use crate::velocity_level::{
    VelocityLevel, VelocityLevelInput, VelocityLevelOutput, VelocityLevelParams,
};
use crate::FbwError;
use nalgebra::Vector3;

/// What the pilot commands.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CascadeMode {
    /// Body rates.
    Rate,
    /// Roll and pitch attitude, yaw rate.
    #[default]
    Attitude,
    /// Airspeed and climb rate, bank, yaw rate.
    Velocity,
}

impl CascadeMode {
    /// The inner-loop mode it flies.
    pub fn inner(self) -> InnerMode {
        match self {
            Self::Rate => InnerMode::Rate,
            Self::Attitude | Self::Velocity => InnerMode::Attitude,
        }
    }
}

/// Everything the cascade needs (validated by [`Cascade::new`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CascadeParams {
    /// What the pilot commands.
    pub mode: CascadeMode,
    /// The inner loops.
    pub inner: InnerLoopParams,
    /// The velocity level (used in velocity mode, which needs it).
    pub velocity: Option<VelocityLevelParams>,
    /// Full-stick rate commands \[rad/s\].
    pub rate_limit_radps: [Real; 3],
    /// Full-stick attitude commands \[rad\].
    pub attitude_limit_rad: [Real; 2],
    /// Time constant of the pitot low-pass \[s\].
    pub airspeed_filter_time_constant_s: Real,
    /// Bandwidth of the airspeed observer of the rate and attitude modes \[rad/s\] (0:
    /// the low-pass instead; module header).
    pub airspeed_observer_radps: Real,
}

/// The sensors of one step; NaN where a sensor has no valid sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CascadeSensors {
    /// Body rates \[rad/s\].
    pub omega_b_radps: [Real; 3],
    /// Roll, pitch, yaw \[rad\].
    pub euler_rad: [Real; 3],
    /// Specific force, body axes \[m/s²\].
    pub specific_force_b_mps2: [Real; 3],
    /// Pitot airspeed \[m/s\].
    pub pitot_mps: Real,
    /// Barometric altitude \[m\].
    pub baro_altitude_m: Real,
    /// GPS velocity, north-east-down \[m/s\].
    pub gps_v_ned_mps: [Real; 3],
    /// Angle of attack \[rad\].
    pub alpha_rad: Real,
}

/// The pilot's (or autopilot's) commands of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CascadePilot {
    /// Roll, pitch, yaw sticks (−1 … 1).
    pub stick: [Real; 3],
    /// Airspeed command \[m/s\] (velocity mode; NaN: hold the engagement airspeed).
    pub airspeed_mps: Real,
    /// Climb-rate command, up positive \[m/s\] (velocity mode; NaN: 0).
    pub climb_mps: Real,
    /// Tilt command of every engine \[rad\] (outside velocity mode; NaN: none).
    pub tilt_rad: Real,
    /// Actuators known to have failed (speeds, tilts, surfaces).
    pub failed: [bool; ACTUATORS],
}

impl Default for CascadePilot {
    fn default() -> Self {
        Self {
            stick: [0.0; 3],
            airspeed_mps: Real::NAN,
            climb_mps: Real::NAN,
            tilt_rad: Real::NAN,
            failed: [false; ACTUATORS],
        }
    }
}

/// The state the cascade engages at.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CascadeEngagement {
    /// Actuator positions (speeds, tilts, surfaces).
    pub actuators: ActuatorVector,
    /// Trim roll and pitch \[rad\].
    pub attitude_rad: [Real; 2],
    /// Airspeed \[m/s\].
    pub airspeed_mps: Real,
    /// Altitude \[m\].
    pub altitude_m: Real,
}

/// One step's outputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CascadeOutput {
    /// The inner loops' output: the actuator commands and internals.
    pub inner: InnerLoopOutput,
    /// The velocity level's output (velocity mode).
    pub velocity: Option<VelocityLevelOutput>,
}

/// The FBW cascade (module header).
#[derive(Clone, Copy, Debug)]
pub struct Cascade {
    params: CascadeParams,
    inner: InnerLoop,
    velocity: Option<VelocityLevel>,
    airspeed_filter: LowPass,
    airspeed_observer: AirspeedObserver,
    dt_s: Real,
    engagement: CascadeEngagement,
    engaged: bool,
    force_hold_n: [Real; 2],
    trim_cos: Real,
    trim_tilt_rad: [Real; MAX_ENGINES],
    excitation_nm: [Real; 3],
    last: Option<CascadeOutput>,
}

impl Cascade {
    /// The cascade at a step of `dt_s`.
    pub fn new(params: CascadeParams, dt_s: Real) -> Result<Self, FbwError> {
        let inner = InnerLoop::new(params.inner, dt_s)?;
        let airspeed_filter = LowPass::new(params.airspeed_filter_time_constant_s, dt_s)?;
        let velocity = match (params.mode, params.velocity) {
            (CascadeMode::Velocity, Some(p)) => Some(VelocityLevel::new(p, dt_s)?),
            (CascadeMode::Velocity, None) => {
                return Err(FbwError::InvalidParameter {
                    parameter: "velocity",
                    value: Real::NAN,
                    reason: "velocity mode needs the velocity level's parameters",
                })
            }
            _ => None,
        };
        for (parameter, x) in [
            ("rate_limit_radps", params.rate_limit_radps[0]),
            ("rate_limit_radps", params.rate_limit_radps[1]),
            ("rate_limit_radps", params.rate_limit_radps[2]),
            ("attitude_limit_rad", params.attitude_limit_rad[0]),
            ("attitude_limit_rad", params.attitude_limit_rad[1]),
            ("airspeed_observer_radps", params.airspeed_observer_radps),
        ] {
            crate::error::non_negative(parameter, x)?;
        }
        Ok(Self {
            params,
            inner,
            velocity,
            airspeed_filter,
            airspeed_observer: AirspeedObserver::default(),
            dt_s,
            engagement: CascadeEngagement::default(),
            engaged: false,
            force_hold_n: [0.0; 2],
            trim_cos: 1.0,
            trim_tilt_rad: [0.0; MAX_ENGINES],
            excitation_nm: [0.0; 3],
            last: None,
        })
    }

    /// The parameters flown.
    pub fn params(&self) -> &CascadeParams {
        &self.params
    }

    /// The inner loops (for their on-board model).
    pub fn inner_loop(&self) -> &InnerLoop {
        &self.inner
    }

    /// Disengages; the next step engages at `engagement`.
    pub fn reset(&mut self, engagement: &CascadeEngagement) {
        self.engagement = *engagement;
        self.engaged = false;
        self.last = None;
    }

    /// Sets the flight-test excitation added to the moment request from the next step on
    /// ([`InnerLoopInput::excitation_nm`]).
    pub fn set_excitation(&mut self, moment_nm: [Real; 3]) {
        self.excitation_nm = moment_nm;
    }

    /// The last step's output.
    pub fn last_output(&self) -> Option<&CascadeOutput> {
        self.last.as_ref()
    }

    fn engage(&mut self, omega: &Vector3<Real>, raw_airspeed: Real, alpha_rad: Real) {
        let e = self.engagement;
        // The engagement's airspeed (the trim's) rather than the first pitot sample,
        // whose noise would otherwise set the force to hold (the propellers' thrust at
        // the wrong airspeed) for the rest of the flight.
        let airspeed = if e.airspeed_mps.is_finite() {
            e.airspeed_mps
        } else if raw_airspeed.is_finite() {
            raw_airspeed
        } else {
            0.0
        };
        self.airspeed_filter.reset(airspeed);
        self.airspeed_observer.reset(airspeed);
        self.inner
            .reset(&e.actuators, omega, e.attitude_rad, airspeed, alpha_rad);
        let v = self.inner.virtual_controls(self.inner.commands());
        self.force_hold_n = [v[3], v[4]];
        self.trim_cos = cos(e.attitude_rad[0]) * cos(e.attitude_rad[1]);
        for i in 0..MAX_ENGINES {
            self.trim_tilt_rad[i] = self.inner.commands()[TILT_OFFSET + i];
        }
        if let Some(vl) = self.velocity.as_mut() {
            vl.reset(
                e.airspeed_mps,
                e.altitude_m,
                e.attitude_rad,
                self.force_hold_n,
            );
        }
        self.engaged = true;
    }

    /// One step.
    pub fn step(&mut self, sensors: &CascadeSensors, pilot: &CascadePilot) -> CascadeOutput {
        let s = sensors;
        let omega = Vector3::new(s.omega_b_radps[0], s.omega_b_radps[1], s.omega_b_radps[2]);
        let attitude = [s.euler_rad[0], s.euler_rad[1]];
        let raw_airspeed = s.pitot_mps;
        if !self.engaged {
            self.engage(&omega, raw_airspeed, s.alpha_rad);
        }
        let mut airspeed = if raw_airspeed.is_finite() {
            self.airspeed_filter.update(raw_airspeed)
        } else {
            Real::NAN
        };
        let w_v = self.params.airspeed_observer_radps;
        if w_v > 0.0 {
            let o = &mut self.airspeed_observer;
            let alpha = if crate::plausible_alpha(s.alpha_rad) {
                s.alpha_rad
            } else {
                0.0
            };
            let accel = body_x_acceleration_mps2(
                s.specific_force_b_mps2[0],
                GRAVITY_MPS2,
                s.euler_rad[1],
                s.omega_b_radps[1],
                o.airspeed_mps(),
                alpha,
            );
            o.update(self.dt_s, crate::finite_or(accel, 0.0), raw_airspeed, w_v);
            if !o.airspeed_mps().is_finite() {
                // Overflowing inputs: restart from the low-pass (or the engagement's).
                o.reset(crate::finite_or(airspeed, self.engagement.airspeed_mps));
            }
            // An invalid pitot sample stays invalid for the inner loops (they hold the
            // last valid airspeed and report it).
            if airspeed.is_finite() {
                airspeed = o.airspeed_mps();
            }
        }
        let trim = self.engagement.attitude_rad;
        let velocity_out = self.velocity.as_mut().map(|vl| {
            let (achieved, requested) = match &self.last {
                Some(o) => (
                    [o.inner.achieved[3], o.inner.achieved[4]],
                    [o.inner.request[3], o.inner.request[4]],
                ),
                None => (self.force_hold_n, self.force_hold_n),
            };
            let (sin_psi, cos_psi) = sincos(s.euler_rad[2]);
            let v = &s.gps_v_ned_mps;
            vl.step(&VelocityLevelInput {
                airspeed_cmd_mps: if pilot.airspeed_mps.is_nan() {
                    self.engagement.airspeed_mps
                } else {
                    pilot.airspeed_mps
                },
                climb_cmd_mps: if pilot.climb_mps.is_nan() {
                    0.0
                } else {
                    pilot.climb_mps
                },
                pitot_mps: raw_airspeed,
                ground_speed_mps: v[0] * cos_psi + v[1] * sin_psi,
                baro_altitude_m: s.baro_altitude_m,
                specific_force_b_mps2: Vector3::new(
                    s.specific_force_b_mps2[0],
                    s.specific_force_b_mps2[1],
                    s.specific_force_b_mps2[2],
                ),
                attitude_rad: attitude,
                achieved_force_n: achieved,
                requested_force_n: requested,
            })
        });
        let p = &self.params;
        let stick = pilot.stick;
        let command = match (p.mode, &velocity_out) {
            (CascadeMode::Velocity, Some(v)) => {
                let g = p.velocity.map_or(9.806_65, |vp| vp.gravity_mps2);
                let v_c = p.inner.attitude.turn_coordination_speed_mps;
                let r = 0.5 * p.rate_limit_radps[2];
                let bank_max =
                    atan(r * (v.airspeed_mps - v_c).max(0.0) / g).min(p.attitude_limit_rad[0]);
                Vector3::new(
                    (stick[0] * p.attitude_limit_rad[0]).clamp(-bank_max, bank_max),
                    v.pitch_cmd_rad
                        .clamp(-p.attitude_limit_rad[1], p.attitude_limit_rad[1]),
                    stick[2] * p.rate_limit_radps[2],
                )
            }
            (CascadeMode::Attitude | CascadeMode::Velocity, _) => Vector3::new(
                trim[0] + stick[0] * p.attitude_limit_rad[0],
                trim[1] + stick[1] * p.attitude_limit_rad[1],
                stick[2] * p.rate_limit_radps[2],
            ),
            (CascadeMode::Rate, _) => Vector3::new(
                stick[0] * p.rate_limit_radps[0],
                stick[1] * p.rate_limit_radps[1],
                stick[2] * p.rate_limit_radps[2],
            ),
        };
        let roll = if attitude[0].is_finite() {
            attitude[0]
        } else {
            trim[0]
        };
        let pitch = if attitude[1].is_finite() {
            attitude[1]
        } else {
            trim[1]
        };
        let c = (cos(roll) * cos(pitch)).max(0.5);
        let engines = p.inner.vehicle.engine_count.min(MAX_ENGINES);
        let mut preferred = self.trim_tilt_rad;
        if !pilot.tilt_rad.is_nan() {
            for t in preferred.iter_mut().take(engines) {
                *t = pilot.tilt_rad;
            }
        }
        let mut force_request_n = [
            self.force_hold_n[0],
            self.force_hold_n[1] * self.trim_cos / c,
        ];
        let mut preferred_speed_revps = [Real::NAN; MAX_ENGINES];
        if let Some(v) = &velocity_out {
            preferred_speed_revps = v.preferred_speed_revps;
            force_request_n = v.force_request_n;
            airspeed = v.airspeed_mps;
            for (t, e) in preferred
                .iter_mut()
                .zip(&p.inner.vehicle.engines)
                .take(engines)
            {
                if e.tilt_max_rad > e.tilt_min_rad {
                    *t = v.preferred_tilt_rad.clamp(e.tilt_min_rad, e.tilt_max_rad);
                }
            }
        }
        let inner = self.inner.step(&InnerLoopInput {
            mode: p.mode.inner(),
            command,
            omega_b_radps: omega,
            attitude_rad: attitude,
            airspeed_mps: airspeed,
            alpha_rad: s.alpha_rad,
            force_request_n,
            preferred_tilt_rad: preferred,
            preferred_speed_revps,
            failed: pilot.failed,
            excitation_nm: self.excitation_nm,
            lateral_specific_force_mps2: s.specific_force_b_mps2[1],
        });
        let out = CascadeOutput {
            inner,
            velocity: velocity_out,
        };
        self.last = Some(out);
        out
    }
}
