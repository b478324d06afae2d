//! Attitude level (METHODS §3.4, [B 4.14]): roll and pitch hold by a reference model,
//! feed-forward and PI on the attitude error; yaw stays a rate command, with the
//! steady-turn rate `r = g tan Φ / V` added [B 4.13].
//!
//! ```text
//! Φ_f = Φ_cmd / (τ_c s + 1)                      command filter (τ_c = 0: Φ_f = Φ_cmd)
//! Φ_r, Φ̇_r, Φ̈_r  from a second-order reference model of Φ_f (Θ alike),
//! Φ⃛_r = ω_n² (Φ̇_f − Φ̇_r) − 2 ζ ω_n Φ̈_r,  Φ̇_f = (Φ_cmd − Φ_f) / τ_c
//! Φ̇_cmd = Φ̇_r + K_Φ (Φ_r − Φ) + K_iΦ ∫ (Φ_r − Φ) dt                  (Θ alike)
//! ψ̇_cmd from the yaw-rate reference model (+ g tan Φ / V above the coordination speed)
//! ω_ref = E(Φ, Θ) (Φ̇_cmd, Θ̇_cmd, ψ̇_cmd),   E = [[1, 0, −sin Θ],
//!                                                 [0, cos Φ, sin Φ cos Θ],
//!                                                 [0, −sin Φ, cos Φ cos Θ]]
//! ω̇_ref = E (Φ̈_r, Θ̈_r, ψ̈_r),  ω̈_ref = E (Φ⃛_r, Θ⃛_r, ψ⃛_r)   (Ė neglected)
//! ```
//! The rate level then regulates the body rates to `ω_ref` with the feed-forward
//! `ω̇_ref + τ_a ω̈_ref` ([`crate::rate_level::RateLevel::regulate`]). When the airframe
//! can follow that feed-forward (the reference smooth enough for its actuators: the
//! command filter below) the attitude follows the reference model, so its rise time and
//! the absence of overshoot are set by the model's ω_n, ζ ≥ 1 and `τ_c`; the
//! proportional and integral terms only remove the difference (aerodynamic moments, an
//! allocation error), and the feed-forward sets the response independently of them
//! (the extra feed-forward of [B 4.14]).
//!
//! The command filter makes the reference third order: a second-order model alone
//! answers a command step with a step of angular acceleration, which actuators behind a
//! lag cannot produce, so the airframe falls behind the feed-forward at the start of
//! every step; the rate level's integral of that deficit has to be returned (its
//! trim does not change), which it does by overshooting. With `τ_c` near the actuator
//! lag the reference acceleration starts from zero and its jerk (the feed-forward of
//! the lag, `τ_a ω̈_ref`) is finite. Its cost is about `τ_c` of added rise time.
//!
//! Anti-windup: the attitude integrals are clamped and frozen while the rate level
//! reports its axis saturated. A non-finite attitude on an axis drops that axis' feedback
//! (the reference model's rate is passed on alone) and is reported.
use crate::error::non_negative;
use crate::math::Real;
use crate::reference_model::{ReferenceModel, ReferenceModelParams};
use crate::FbwError;
use nalgebra::{Matrix3, Vector3};

/// Standard gravity used by the turn coordination \[m/s²\].
pub const GRAVITY_MPS2: Real = 9.80665;

/// Parameters of the attitude level.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AttitudeLevelParams {
    /// Reference models of roll, pitch (limits = attitude-command limits \[rad\]) and of
    /// the yaw rate (limit = yaw-rate limit \[rad/s\]).
    pub reference: [ReferenceModelParams; 3],
    /// Proportional gains on the roll and pitch errors \[1/s\].
    pub kp_per_s: [Real; 2],
    /// Integral gains \[1/s²\].
    pub ki_per_s2: [Real; 2],
    /// Limit of each integral term \[rad/s\].
    pub integrator_limit_radps: [Real; 2],
    /// Airspeed above which the steady-turn yaw rate is added \[m/s\] (+∞: never).
    pub turn_coordination_speed_mps: Real,
    /// Lag of the closed rate loop \[s\] (0: none): the attitude error is taken against
    /// the reference passed through this first-order lag, so that the rate loop's own
    /// delay in following the feed-forward is not fed back as an error (which would
    /// overshoot).
    pub rate_loop_lag_s: Real,
    /// Time constant of the first-order filter of the roll and pitch commands ahead of
    /// their reference models \[s\] (0: none; module header).
    pub command_filter_s: Real,
}

/// What the attitude level computed in a step: the inputs of
/// [`crate::rate_level::RateLevel::regulate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeOutput {
    /// Body-rate reference \[rad/s\].
    pub rate_ref_radps: Vector3<Real>,
    /// Its feed-forward acceleration \[rad/s²\].
    pub accel_ref_radps2: Vector3<Real>,
    /// Its feed-forward jerk \[rad/s³\].
    pub jerk_ref_radps3: Vector3<Real>,
    /// Reference roll and pitch \[rad\].
    pub attitude_ref_rad: [Real; 2],
    /// Whether roll and pitch had a valid measurement.
    pub attitude_valid: [bool; 2],
}

/// The attitude level (module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeLevel {
    params: AttitudeLevelParams,
    reference: [ReferenceModel; 3],
    integral: [Real; 2],
    lagged: [Real; 2],
    lag_gain: Real,
    filtered: [Real; 2],
    filter_gain: Real,
    dt_s: Real,
}

/// `1 − e^{−dt/τ}`: the gain of a first-order lag of time constant `τ` over a step (1
/// for `τ = 0`).
fn lag_gain(dt_s: Real, tau_s: Real) -> Real {
    if tau_s > 0.0 {
        1.0 - crate::math::exp(-dt_s / tau_s)
    } else {
        1.0
    }
}

fn euler_rate_to_body(roll_rad: Real, pitch_rad: Real) -> Matrix3<Real> {
    let (sf, cf) = crate::math::sincos(roll_rad);
    let (st, ct) = crate::math::sincos(pitch_rad);
    Matrix3::new(1.0, 0.0, -st, 0.0, cf, sf * ct, 0.0, -sf, cf * ct)
}

impl AttitudeLevel {
    /// An attitude level stepping every `dt_s`.
    pub fn new(params: AttitudeLevelParams, dt_s: Real) -> Result<Self, FbwError> {
        for i in 0..2 {
            non_negative("attitude kp_per_s", params.kp_per_s[i])?;
            non_negative("attitude ki_per_s2", params.ki_per_s2[i])?;
            non_negative(
                "attitude integrator_limit_radps",
                params.integrator_limit_radps[i],
            )?;
        }
        non_negative("rate_loop_lag_s", params.rate_loop_lag_s)?;
        non_negative("attitude command_filter_s", params.command_filter_s)?;
        if !(params.turn_coordination_speed_mps > 0.0) {
            return Err(FbwError::InvalidParameter {
                parameter: "turn_coordination_speed_mps",
                value: params.turn_coordination_speed_mps,
                reason: "must be > 0 (+inf for none)",
            });
        }
        Ok(Self {
            params,
            reference: [
                ReferenceModel::new(params.reference[0], dt_s)?,
                ReferenceModel::new(params.reference[1], dt_s)?,
                ReferenceModel::new(params.reference[2], dt_s)?,
            ],
            integral: [0.0; 2],
            lagged: [0.0; 2],
            lag_gain: lag_gain(dt_s, params.rate_loop_lag_s),
            filtered: [0.0; 2],
            filter_gain: lag_gain(dt_s, params.command_filter_s),
            dt_s,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &AttitudeLevelParams {
        &self.params
    }

    /// Clears the integrals and puts the roll and pitch models at rest at the given
    /// attitude and the yaw-rate model at `yaw_rate_radps` (bumpless engagement).
    pub fn reset(&mut self, roll_rad: Real, pitch_rad: Real, yaw_rate_radps: Real) {
        self.integral = [0.0; 2];
        self.lagged = [roll_rad, pitch_rad];
        self.filtered = [roll_rad, pitch_rad];
        self.reference[0].reset(roll_rad);
        self.reference[1].reset(pitch_rad);
        self.reference[2].reset(yaw_rate_radps);
    }

    /// One step: roll and pitch commands \[rad\], yaw-rate command \[rad/s\], the measured
    /// roll and pitch \[rad\], the airspeed \[m/s\] (for the turn coordination; NaN: none),
    /// and which rate axes the level below reports saturated.
    pub fn update(
        &mut self,
        attitude_cmd_rad: [Real; 2],
        yaw_rate_cmd_radps: Real,
        attitude_rad: [Real; 2],
        airspeed_mps: Real,
        saturated: &[bool; 3],
    ) -> AttitudeOutput {
        let p = &self.params;
        let mut euler_rate = Vector3::zeros();
        let mut euler_accel = Vector3::zeros();
        let mut euler_jerk = Vector3::zeros();
        let mut valid = [true; 2];
        let mut reference = [0.0; 2];
        for i in 0..2 {
            let m = &mut self.reference[i];
            let lim = m.params().command_limit;
            // A non-finite command holds the filter's output (the model goes on to it).
            let cmd = if attitude_cmd_rad[i].is_finite() {
                attitude_cmd_rad[i].max(-lim).min(lim)
            } else {
                self.filtered[i]
            };
            self.filtered[i] += self.filter_gain * (cmd - self.filtered[i]);
            let filtered_rate = if p.command_filter_s > 0.0 {
                (cmd - self.filtered[i]) / p.command_filter_s
            } else {
                0.0
            };
            m.update(self.filtered[i]);
            reference[i] = m.value();
            valid[i] = attitude_rad[i].is_finite();
            self.lagged[i] += self.lag_gain * (m.value() - self.lagged[i]);
            let e = if valid[i] {
                self.lagged[i] - attitude_rad[i]
            } else {
                0.0
            };
            if !saturated[i] && valid[i] {
                let lim = p.integrator_limit_radps[i];
                let next = self.integral[i] + p.ki_per_s2[i] * e * self.dt_s;
                self.integral[i] = next.max(-lim).min(lim);
            }
            euler_rate[i] = m.rate() + p.kp_per_s[i] * e + self.integral[i];
            euler_accel[i] = m.acceleration();
            let w = m.params().natural_frequency_radps;
            euler_jerk[i] = m.jerk() + w * w * filtered_rate;
        }
        let yaw = &mut self.reference[2];
        yaw.update(yaw_rate_cmd_radps);
        let roll = if valid[0] {
            attitude_rad[0]
        } else {
            reference[0]
        };
        let pitch = if valid[1] {
            attitude_rad[1]
        } else {
            reference[1]
        };
        let mut yaw_rate = yaw.value();
        if airspeed_mps.is_finite() && airspeed_mps > p.turn_coordination_speed_mps {
            let bank = roll.clamp(-1.2, 1.2);
            yaw_rate += GRAVITY_MPS2 * crate::math::tan(bank) / airspeed_mps;
        }
        euler_rate[2] = yaw_rate;
        euler_accel[2] = yaw.rate();
        euler_jerk[2] = yaw.acceleration();
        let e = euler_rate_to_body(roll, pitch);
        AttitudeOutput {
            rate_ref_radps: e * euler_rate,
            accel_ref_radps2: e * euler_accel,
            jerk_ref_radps3: e * euler_jerk,
            attitude_ref_rad: reference,
            attitude_valid: valid,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level() -> AttitudeLevel {
        let reference = ReferenceModelParams {
            natural_frequency_radps: 8.4,
            damping_ratio: 1.0,
            command_limit: 0.5,
        };
        AttitudeLevel::new(
            AttitudeLevelParams {
                reference: [reference; 3],
                kp_per_s: [4.0, 4.0],
                ki_per_s2: [1.0, 1.0],
                integrator_limit_radps: [0.3, 0.3],
                turn_coordination_speed_mps: 15.0,
                rate_loop_lag_s: 0.0,
                command_filter_s: 0.0,
            },
            0.01,
        )
        .unwrap()
    }

    #[test]
    fn an_ideal_rate_loop_makes_the_attitude_follow_the_reference_model() {
        // Integrate Φ̇ = p = rate reference exactly: the attitude equals the model's.
        let mut l = level();
        let mut roll = 0.0;
        let mut peak = 0.0 as Real;
        for _ in 0..300 {
            let out = l.update([0.2, 0.0], 0.0, [roll, 0.0], 0.0, &[false; 3]);
            roll += out.rate_ref_radps[0] * 0.01;
            peak = peak.max(roll);
            assert!((roll - out.attitude_ref_rad[0]).abs() < 0.02);
        }
        assert!((roll - 0.2).abs() < 1e-3);
        assert!(peak < 0.2 * 1.01, "overshoot {peak}");
    }

    /// Flies a 0.2 rad roll step on an airframe whose angular acceleration follows the
    /// command through the lag `tau` (integrated at 1 ms, the command held over each 10 ms
    /// step), with the rate level's law `ω̇_ref + τ ω̈_ref + K_p (ω_ref − ω) + K_i ∫(ω_ref − ω)`
    /// closed around it (K_p = 10/s, K_i = 20/s²); returns the largest attitude error
    /// against the reference and the peak attitude.
    fn roll_step(command_filter_s: Real, tau: Real) -> (Real, Real) {
        let mut p = level().params;
        p.ki_per_s2 = [0.0; 2];
        p.command_filter_s = command_filter_s;
        let mut l = AttitudeLevel::new(p, 0.01).unwrap();
        let (mut roll, mut p_rate, mut accel, mut integral) = (0.0 as Real, 0.0, 0.0, 0.0);
        let (mut worst, mut peak) = (0.0 as Real, 0.0 as Real);
        for _ in 0..300 {
            let out = l.update([0.2, 0.0], 0.0, [roll, 0.0], 0.0, &[false; 3]);
            worst = worst.max((roll - out.attitude_ref_rad[0]).abs());
            let error = out.rate_ref_radps[0] - p_rate;
            integral += 20.0 * error * 0.01;
            let u =
                out.accel_ref_radps2[0] + tau * out.jerk_ref_radps3[0] + 10.0 * error + integral;
            for _ in 0..10 {
                roll += p_rate * 0.001;
                p_rate += accel * 0.001;
                accel += (u - accel) * 0.001 / tau;
            }
            peak = peak.max(roll);
        }
        (worst, peak)
    }

    #[test]
    fn the_command_filter_makes_the_reference_one_a_lagged_airframe_can_follow() {
        // A second-order model's acceleration steps with the command, which the lag
        // cannot follow: the airframe falls behind and the rate integral, returned
        // afterwards, overshoots. With the filter at the lag the reference is third order
        // and the feed-forward (1 + τ s) ω̇_ref reproduces it on the lagged airframe.
        let tau = 0.05;
        let (unfiltered, peak_unfiltered) = roll_step(0.0, tau);
        let (filtered, peak) = roll_step(tau, tau);
        // Measured: error 0.057 rad and overshoot 10.5 % without the filter, 0.0088 rad
        // and 0.3 % with it.
        assert!(peak_unfiltered > 0.2 * 1.05, "{peak_unfiltered}");
        assert!(filtered < 0.2 * unfiltered, "{filtered} vs {unfiltered}");
        assert!(peak < 0.2 * 1.005, "overshoot {peak}");
    }

    #[test]
    fn turn_coordination_adds_the_steady_turn_rate() {
        let mut l = level();
        l.reset(0.3, 0.0, 0.0);
        let out = l.update([0.3, 0.0], 0.0, [0.3, 0.0], 30.0, &[false; 3]);
        let psi_dot = GRAVITY_MPS2 * crate::math::tan(0.3) / 30.0;
        // Body rates of a level turn: q = sin Φ ψ̇, r = cos Φ ψ̇.
        assert!((out.rate_ref_radps[1] - crate::math::sin(0.3) * psi_dot).abs() < 1e-9);
        assert!((out.rate_ref_radps[2] - crate::math::cos(0.3) * psi_dot).abs() < 1e-9);
        let slow = l.update([0.3, 0.0], 0.0, [0.3, 0.0], 5.0, &[false; 3]);
        assert!(slow.rate_ref_radps[2].abs() < 1e-9);
    }

    #[test]
    fn a_nan_attitude_drops_the_feedback_and_is_reported() {
        let mut l = level();
        let out = l.update([0.1, 0.0], 0.0, [Real::NAN, 0.0], Real::NAN, &[false; 3]);
        assert!(!out.attitude_valid[0]);
        assert!(out.rate_ref_radps.iter().all(|v| v.is_finite()));
    }
}
