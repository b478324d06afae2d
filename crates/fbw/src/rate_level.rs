//! Rate level (METHODS §3.3): body-rate command → moment request, by inversion of the
//! rigid-body rotational dynamics with a PI regulator on the rate error.
//!
//! ```text
//! α_cmd = ω̇_ref + τ_a ω̈_ref + K_p (ω_ref − ω) + K_i ∫ (ω_ref − ω) dt
//! M_req = J α_cmd + ω × (J ω)
//! ```
//! per body axis, with `ω_ref`, `ω̇_ref`, `ω̈_ref` from a second-order reference model of
//! the rate command (the CAS of [B 4.12], [`ReferenceModel`]) or supplied by the attitude
//! level; `τ_a` the actuator lag the feed-forward anticipates (the reference acceleration
//! reaches the airframe through a first-order lag `1/(τ_a s + 1)`, so `(1 + τ_a s) ω̇_ref`
//! is commanded). The rate loop seen by the regulator is `ω̇ = α/(τ_a s + 1)`: the error
//! dynamics have the characteristic polynomial `τ_a s³ + s² + K_p s + K_i`.
//!
//! # Disturbance observer
//! What the inversion does not model — aerodynamic moments that grow with side-slip or
//! α during a manoeuvre, effectiveness errors — acts on the loop as an unknown angular
//! acceleration `d` in `ω̇ = α/(τ_a s + 1) + d`. A PI regulator leaves a growing error
//! against a growing `d`. Per axis with bandwidth `ω_d > 0`, the observer estimates it
//! from the measured rate and the rate level's own past commands,
//!
//! ```text
//! r_k = (ω_k − ω_{k−1})/Δt − (â_k + â_{k−1})/2,   â_{k+1} = e^{−Δt/τ_a} â_k + (1 − e^{−Δt/τ_a}) α_k
//! d̂_k = d̂_{k−1} + (1 − e^{−ω_d Δt}) (r_k − d̂_{k−1}),   α_k = α_cmd,k − d̂_k
//! ```
//! (the backward difference is the mean acceleration over the step, so the modelled
//! acceleration `â` is averaged over the same step), and subtracts it from the command:
//! the error against a constant `d` vanishes without the integrator, against a ramp it
//! is constant and the integrator removes it. The estimate is clamped to the integrator
//! limit, frozen with the integrator on a saturated axis and while the caller reports
//! that its allocation did not converge ([`RateLevel::hold_observer`]), and cleared on an
//! axis whose rate is invalid.
//!
//! The integral is clamped to `±integrator_limit_radps2` and frozen on an axis the
//! allocator reports saturated (anti-windup). A non-finite measured rate on an axis is
//! replaced by the reference rate (the regulator's error is zero: rate feedback is lost,
//! the feed-forward stays) and reported in [`RateOutput::rate_valid`].
use crate::error::{non_negative, positive};
use crate::finite_or;
use crate::math::Real;
use crate::reference_model::{ReferenceModel, ReferenceModelParams};
use crate::FbwError;
use nalgebra::{Matrix3, Vector3};

/// Parameters of the rate level.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RateLevelParams {
    /// Inertia about the CG, body axes \[kg·m²\] (symmetric positive definite).
    pub inertia_kgm2: Matrix3<Real>,
    /// Reference model of each axis' rate command (limit = the rate-command limit \[rad/s\]).
    pub reference: [ReferenceModelParams; 3],
    /// Proportional gain per axis \[1/s\].
    pub kp_per_s: [Real; 3],
    /// Integral gain per axis \[1/s²\].
    pub ki_per_s2: [Real; 3],
    /// Limit of the integral term per axis \[rad/s²\].
    pub integrator_limit_radps2: [Real; 3],
    /// Actuator lag anticipated by the feed-forward \[s\] (0: none).
    pub actuator_lag_s: Real,
    /// Bandwidth of the disturbance observer per axis \[rad/s\] (0: none; module
    /// header).
    pub disturbance_bandwidth_radps: [Real; 3],
}

/// What the rate level computed in a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateOutput {
    /// Moment request about the CG, body axes \[N·m\].
    pub moment_request_b_nm: Vector3<Real>,
    /// Reference rate \[rad/s\].
    pub rate_ref_radps: Vector3<Real>,
    /// Commanded angular acceleration \[rad/s²\].
    pub accel_cmd_radps2: Vector3<Real>,
    /// Whether each axis had a valid measured rate.
    pub rate_valid: [bool; 3],
    /// Estimated unmodelled angular acceleration the command compensates \[rad/s²\].
    pub disturbance_radps2: Vector3<Real>,
}

/// State of the disturbance observer of one axis (module header).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
struct DisturbanceAxis {
    /// Measured rate of the last step (NaN: none yet).
    last_rate_radps: Real,
    /// Modelled acceleration delivered by the actuators, this step and the last.
    accel_model_radps2: Real,
    last_accel_model_radps2: Real,
    /// The estimate.
    estimate_radps2: Real,
}

impl DisturbanceAxis {
    fn cleared() -> Self {
        Self {
            last_rate_radps: Real::NAN,
            ..Self::default()
        }
    }

    /// One step with the measured rate (`None`: invalid) and the gain `1 − e^{−ω_d Δt}`;
    /// returns the estimate to compensate, clamped to `±limit`, not updated while
    /// `hold` (module header).
    fn observe(
        &mut self,
        rate_radps: Option<Real>,
        gain: Real,
        limit: Real,
        hold: bool,
        dt_s: Real,
    ) -> Real {
        let Some(w) = rate_radps.filter(|_| gain > 0.0) else {
            *self = Self::cleared();
            return 0.0;
        };
        if self.last_rate_radps.is_finite() && !hold {
            let measured = (w - self.last_rate_radps) / dt_s;
            let residual =
                measured - 0.5 * (self.accel_model_radps2 + self.last_accel_model_radps2);
            let next = self.estimate_radps2 + gain * (residual - self.estimate_radps2);
            self.estimate_radps2 = finite_or(next, 0.0).max(-limit).min(limit);
        }
        self.last_rate_radps = w;
        self.last_accel_model_radps2 = self.accel_model_radps2;
        self.estimate_radps2
    }
}

/// The rate level (module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateLevel {
    params: RateLevelParams,
    reference: [ReferenceModel; 3],
    integral: [Real; 3],
    disturbance: [DisturbanceAxis; 3],
    /// `e^{−Δt/τ_a}` and `1 − e^{−ω_d Δt}` per axis (module header).
    lag_decay: Real,
    observer_gain: [Real; 3],
    /// The observer's estimate is held this step (the caller's actuators did not deliver
    /// what was asked; module header).
    observer_hold: bool,
    dt_s: Real,
}

impl RateLevel {
    /// A rate level stepping every `dt_s`.
    pub fn new(params: RateLevelParams, dt_s: Real) -> Result<Self, FbwError> {
        positive("dt_s", dt_s)?;
        for i in 0..3 {
            non_negative("kp_per_s", params.kp_per_s[i])?;
            non_negative("ki_per_s2", params.ki_per_s2[i])?;
            non_negative("integrator_limit_radps2", params.integrator_limit_radps2[i])?;
            positive("inertia_kgm2 (diagonal)", params.inertia_kgm2[(i, i)])?;
            non_negative(
                "disturbance_bandwidth_radps",
                params.disturbance_bandwidth_radps[i],
            )?;
        }
        non_negative("actuator_lag_s", params.actuator_lag_s)?;
        if params.inertia_kgm2.iter().any(|v| !v.is_finite())
            || params.inertia_kgm2.cholesky().is_none()
        {
            return Err(FbwError::InvalidParameter {
                parameter: "inertia_kgm2",
                value: params.inertia_kgm2[(0, 0)],
                reason: "must be symmetric positive definite",
            });
        }
        let reference = [
            ReferenceModel::new(params.reference[0], dt_s)?,
            ReferenceModel::new(params.reference[1], dt_s)?,
            ReferenceModel::new(params.reference[2], dt_s)?,
        ];
        let lag_decay = if params.actuator_lag_s > 0.0 {
            crate::math::exp(-dt_s / params.actuator_lag_s)
        } else {
            0.0
        };
        let observer_gain = params
            .disturbance_bandwidth_radps
            .map(|w| 1.0 - crate::math::exp(-w * dt_s));
        Ok(Self {
            params,
            reference,
            integral: [0.0; 3],
            disturbance: [DisturbanceAxis::cleared(); 3],
            lag_decay,
            observer_gain,
            observer_hold: false,
            dt_s,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &RateLevelParams {
        &self.params
    }

    /// Clears the integrals and puts the reference models at rest at `rate_radps`.
    pub fn reset(&mut self, rate_radps: &Vector3<Real>) {
        self.integral = [0.0; 3];
        self.disturbance = [DisturbanceAxis::cleared(); 3];
        for i in 0..3 {
            self.reference[i].reset(rate_radps[i]);
        }
    }

    /// Rate-command mode: the reference models follow `rate_cmd_radps` (e.g. the stick ×
    /// the rate limit); then [`Self::regulate`].
    pub fn update(
        &mut self,
        rate_cmd_radps: &Vector3<Real>,
        omega_b_radps: &Vector3<Real>,
        saturated: &[bool; 3],
    ) -> RateOutput {
        let mut rate_ref = Vector3::zeros();
        let mut accel_ref = Vector3::zeros();
        let mut jerk_ref = Vector3::zeros();
        for i in 0..3 {
            let m = &mut self.reference[i];
            m.update(rate_cmd_radps[i]);
            // The model's value is the rate, its rate the angular acceleration, its
            // acceleration the angular jerk.
            rate_ref[i] = m.value();
            accel_ref[i] = m.rate();
            jerk_ref[i] = m.acceleration();
        }
        self.regulate(&rate_ref, &accel_ref, &jerk_ref, omega_b_radps, saturated)
    }

    /// Attitude-level mode: regulates to a reference rate `rate_ref_radps` with its
    /// acceleration and jerk supplied (module header). The rate reference models are
    /// kept at the supplied reference, so that a later switch to rate-command mode is
    /// bumpless.
    pub fn regulate(
        &mut self,
        rate_ref_radps: &Vector3<Real>,
        accel_ref_radps2: &Vector3<Real>,
        jerk_ref_radps3: &Vector3<Real>,
        omega_b_radps: &Vector3<Real>,
        saturated: &[bool; 3],
    ) -> RateOutput {
        let p = &self.params;
        let mut alpha = Vector3::zeros();
        let mut valid = [true; 3];
        let mut omega = Vector3::zeros();
        let mut disturbance = Vector3::zeros();
        for i in 0..3 {
            let r = finite_or(rate_ref_radps[i], 0.0);
            valid[i] = omega_b_radps[i].is_finite();
            let w = if valid[i] { omega_b_radps[i] } else { r };
            omega[i] = w;
            let e = r - w;
            if !saturated[i] {
                let lim = p.integrator_limit_radps2[i];
                let next = self.integral[i] + p.ki_per_s2[i] * e * self.dt_s;
                self.integral[i] = next.max(-lim).min(lim);
            }
            let command = finite_or(accel_ref_radps2[i], 0.0)
                + p.actuator_lag_s * finite_or(jerk_ref_radps3[i], 0.0)
                + p.kp_per_s[i] * e
                + self.integral[i];
            let axis = &mut self.disturbance[i];
            disturbance[i] = axis.observe(
                valid[i].then_some(w),
                self.observer_gain[i],
                p.integrator_limit_radps2[i],
                saturated[i] || self.observer_hold,
                self.dt_s,
            );
            alpha[i] = command - disturbance[i];
            axis.accel_model_radps2 =
                self.lag_decay * axis.accel_model_radps2 + (1.0 - self.lag_decay) * alpha[i];
        }
        let j = p.inertia_kgm2;
        let moment = j * alpha + omega.cross(&(j * omega));
        RateOutput {
            moment_request_b_nm: moment,
            rate_ref_radps: Vector3::new(
                finite_or(rate_ref_radps[0], 0.0),
                finite_or(rate_ref_radps[1], 0.0),
                finite_or(rate_ref_radps[2], 0.0),
            ),
            accel_cmd_radps2: alpha,
            rate_valid: valid,
            disturbance_radps2: disturbance,
        }
    }

    /// Holds the disturbance observers' estimates on the next steps while `hold` (the
    /// allocation did not converge: the actuators may not deliver the command the
    /// observer models).
    pub fn hold_observer(&mut self, hold: bool) {
        self.observer_hold = hold;
    }

    /// The rate-command reference models' rates \[rad/s\] (the last reference of rate
    /// mode, or the rate they track).
    pub fn reference_rate_radps(&self) -> Vector3<Real> {
        Vector3::new(
            self.reference[0].value(),
            self.reference[1].value(),
            self.reference[2].value(),
        )
    }

    /// Keeps the rate-command reference models at `rate_radps` (bumpless hand-over from
    /// the attitude level).
    pub fn track(&mut self, rate_radps: &Vector3<Real>) {
        for i in 0..3 {
            self.reference[i].reset(rate_radps[i]);
        }
    }
}
