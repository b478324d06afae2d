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
//! The integral is clamped to `±integrator_limit_radps2` and frozen on an axis the
//! allocator reports saturated (anti-windup). A non-finite measured rate on an axis is
//! replaced by the reference rate (the regulator's error is zero: rate feedback is lost,
//! the feed-forward stays) and reported in [`RateOutput::rate_valid`].
use crate::error::{non_negative, positive};
use crate::finite_or;
use crate::reference_model::{ReferenceModel, ReferenceModelParams};
use crate::FbwError;
use nalgebra::{Matrix3, Vector3};

/// Parameters of the rate level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateLevelParams {
    /// Inertia about the CG, body axes \[kg·m²\] (symmetric positive definite).
    pub inertia_kgm2: Matrix3<f64>,
    /// Reference model of each axis' rate command (limit = the rate-command limit \[rad/s\]).
    pub reference: [ReferenceModelParams; 3],
    /// Proportional gain per axis \[1/s\].
    pub kp_per_s: [f64; 3],
    /// Integral gain per axis \[1/s²\].
    pub ki_per_s2: [f64; 3],
    /// Limit of the integral term per axis \[rad/s²\].
    pub integrator_limit_radps2: [f64; 3],
    /// Actuator lag anticipated by the feed-forward \[s\] (0: none).
    pub actuator_lag_s: f64,
}

/// What the rate level computed in a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateOutput {
    /// Moment request about the CG, body axes \[N·m\].
    pub moment_request_b_nm: Vector3<f64>,
    /// Reference rate \[rad/s\].
    pub rate_ref_radps: Vector3<f64>,
    /// Commanded angular acceleration \[rad/s²\].
    pub accel_cmd_radps2: Vector3<f64>,
    /// Whether each axis had a valid measured rate.
    pub rate_valid: [bool; 3],
}

/// The rate level (module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateLevel {
    params: RateLevelParams,
    reference: [ReferenceModel; 3],
    integral: [f64; 3],
    dt_s: f64,
}

impl RateLevel {
    /// A rate level stepping every `dt_s`.
    pub fn new(params: RateLevelParams, dt_s: f64) -> Result<Self, FbwError> {
        positive("dt_s", dt_s)?;
        for i in 0..3 {
            non_negative("kp_per_s", params.kp_per_s[i])?;
            non_negative("ki_per_s2", params.ki_per_s2[i])?;
            non_negative("integrator_limit_radps2", params.integrator_limit_radps2[i])?;
            positive("inertia_kgm2 (diagonal)", params.inertia_kgm2[(i, i)])?;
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
        Ok(Self {
            params,
            reference,
            integral: [0.0; 3],
            dt_s,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &RateLevelParams {
        &self.params
    }

    /// Clears the integrals and puts the reference models at rest at `rate_radps`.
    pub fn reset(&mut self, rate_radps: &Vector3<f64>) {
        self.integral = [0.0; 3];
        for i in 0..3 {
            self.reference[i].reset(rate_radps[i]);
        }
    }

    /// Rate-command mode: the reference models follow `rate_cmd_radps` (e.g. the stick ×
    /// the rate limit); then [`Self::regulate`].
    pub fn update(
        &mut self,
        rate_cmd_radps: &Vector3<f64>,
        omega_b_radps: &Vector3<f64>,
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
        rate_ref_radps: &Vector3<f64>,
        accel_ref_radps2: &Vector3<f64>,
        jerk_ref_radps3: &Vector3<f64>,
        omega_b_radps: &Vector3<f64>,
        saturated: &[bool; 3],
    ) -> RateOutput {
        let p = &self.params;
        let mut alpha = Vector3::zeros();
        let mut valid = [true; 3];
        let mut omega = Vector3::zeros();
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
            alpha[i] = finite_or(accel_ref_radps2[i], 0.0)
                + p.actuator_lag_s * finite_or(jerk_ref_radps3[i], 0.0)
                + p.kp_per_s[i] * e
                + self.integral[i];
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
        }
    }

    /// Keeps the rate-command reference models at `rate_radps` (bumpless hand-over from
    /// the attitude level).
    pub fn track(&mut self, rate_radps: &Vector3<f64>) {
        for i in 0..3 {
            self.reference[i].reset(rate_radps[i]);
        }
    }
}
