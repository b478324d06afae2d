//! Propeller motor with its own speed controller, first order (METHODS §1.3; [B 3.22]).
//!
//! State: rotor speed `n` [rev/s], never negative. Command `n_cmd` [rev/s].
//!
//! # Equations
//! - Target: `n_t = clamp(n_cmd, n_min, n_max · f)` with `f` the health factor
//!   (1 healthy, `max_speed_factor` ∈ [0, 1] degraded); a failed motor has `n_t = 0`
//!   regardless of the command and of `n_min`.
//! - Dynamics [B 3.22]: `ṅ = (n_t - n) / τ`, optionally limited to `|ṅ| ≤ a_max`.
//!   A failed motor spins down as `ṅ = -n / τ_f` (spin-down time constant, no limit).
//! - Exact step over `dt` for a constant command: without saturation
//!   `n(dt) = n_t + (n - n_t) e^{-dt/τ}`; with `|n_t - n| > a_max τ` the speed first ramps
//!   at `±a_max` for `t₁ = (|n_t - n| - a_max τ) / a_max`, then decays exponentially
//!   from `n_t ∓ a_max τ` for the remaining `dt - t₁`.
//!
//! The rotor spin-up reaction `I_r γ̈` is not here: the aircraft assembly applies it from
//! `ṅ` (\[S\] `M_racc`). Speeds and limits are clamped to `[0, MAX_SPEED_REVPS]`
//! ([`crate::propeller::MAX_SPEED_REVPS`]). Time constants below
//! [`MIN_TIME_CONSTANT_S`] (or NaN) are raised to it (near-instant tracking); NaN speeds
//! are read as 0 and NaN commands as `n_min`.
//! Nothing panics and outputs are finite for any input.
use core::fmt;

use libm::{copysign, exp};

use crate::bounds::{at_least, at_most, within};
use crate::propeller::MAX_SPEED_REVPS;

/// Smallest time constant used \[s\]; smaller (or NaN) values are raised to it.
pub const MIN_TIME_CONSTANT_S: f64 = 1.0e-6;

/// Invalid motor parameters, reported by [`Motor::validate`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotorError {
    /// A time constant is not a positive finite number.
    NonPositiveTimeConstant,
    /// Speed limits are not finite with `0 ≤ n_min ≤ n_max`.
    InvalidSpeedLimits,
    /// The acceleration limit is not a positive number.
    NonPositiveAcceleration,
}

impl fmt::Display for MotorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NonPositiveTimeConstant => "motor time constants must be positive and finite",
            Self::InvalidSpeedLimits => "motor speed limits must satisfy 0 <= min <= max",
            Self::NonPositiveAcceleration => "motor acceleration limit must be positive",
        })
    }
}

/// Health of a motor; later scenarios fail or degrade rotors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum MotorHealth {
    /// Full authority.
    #[default]
    Healthy,
    /// Maximum speed scaled by `max_speed_factor` ∈ [0, 1] (clamped; NaN reads as 0).
    Degraded {
        /// Factor on the maximum speed [-].
        max_speed_factor: f64,
    },
    /// No drive: the target is 0 and the rotor spins down with the spin-down time constant.
    Failed,
}

/// Parameters of a motor and its speed controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motor {
    /// Closed-loop time constant τ of the speed controller \[s\].
    pub time_constant_s: f64,
    /// Lowest commanded speed n_min (idle) [rev/s].
    pub min_speed_revps: f64,
    /// Highest commanded speed n_max of a healthy motor [rev/s].
    pub max_speed_revps: f64,
    /// Limit on |ṅ| while driven [rev/s²]; `None` for none (non-positive or NaN also
    /// read as none; [`Self::validate`] rejects them).
    pub max_acceleration_revps2: Option<f64>,
    /// Time constant τ_f of the unpowered spin-down of a failed motor \[s\].
    pub spin_down_time_constant_s: f64,
}

/// The law `ṅ = clamp((n_t - n)/τ, ±a)` resolved for one health state.
#[derive(Clone, Copy, Debug)]
struct Law {
    target: f64,
    tau: f64,
    accel: Option<f64>,
}

impl Motor {
    /// A motor with time constant `time_constant_s` \[s\] and speed range
    /// `[min_speed_revps, max_speed_revps]` [rev/s], no acceleration limit, and a
    /// spin-down time constant equal to τ.
    pub fn new(time_constant_s: f64, min_speed_revps: f64, max_speed_revps: f64) -> Self {
        Self {
            time_constant_s,
            min_speed_revps,
            max_speed_revps,
            max_acceleration_revps2: None,
            spin_down_time_constant_s: time_constant_s,
        }
    }

    /// Checks: positive finite time constants, finite `0 ≤ n_min ≤ n_max`, positive
    /// acceleration limit if any.
    pub fn validate(&self) -> Result<(), MotorError> {
        let pos = |x: f64| x > 0.0 && x.is_finite();
        if !(pos(self.time_constant_s) && pos(self.spin_down_time_constant_s)) {
            return Err(MotorError::NonPositiveTimeConstant);
        }
        let (lo, hi) = (self.min_speed_revps, self.max_speed_revps);
        if !(lo >= 0.0 && hi >= lo && hi.is_finite()) {
            return Err(MotorError::InvalidSpeedLimits);
        }
        if let Some(a) = self.max_acceleration_revps2 {
            if a.is_nan() || a <= 0.0 {
                return Err(MotorError::NonPositiveAcceleration);
            }
        }
        Ok(())
    }

    /// Speed range `(lo, hi)` [rev/s] for `health`, with `0 ≤ lo ≤ hi`.
    fn limits(&self, health: MotorHealth) -> (f64, f64) {
        // NaN factors and speeds read as 0 (`within` maps NaN to the lower bound).
        let factor = match health {
            MotorHealth::Healthy => 1.0,
            MotorHealth::Degraded { max_speed_factor } => within(max_speed_factor, 0.0, 1.0),
            MotorHealth::Failed => 0.0,
        };
        let hi = within(self.max_speed_revps, 0.0, MAX_SPEED_REVPS) * factor;
        let lo = at_most(at_least(self.min_speed_revps, 0.0), hi);
        (lo, hi)
    }

    /// Speed the controller drives towards [rev/s] for command `command_revps` [rev/s]:
    /// the command clamped to the (health-scaled) range, 0 for a failed motor.
    pub fn target_revps(&self, command_revps: f64, health: MotorHealth) -> f64 {
        if health == MotorHealth::Failed {
            return 0.0;
        }
        let (lo, hi) = self.limits(health);
        within(command_revps, lo, hi) // NaN → lo
    }

    fn law(&self, command_revps: f64, health: MotorHealth) -> Law {
        let target = self.target_revps(command_revps, health);
        if health == MotorHealth::Failed {
            return Law {
                target,
                tau: effective_tau(self.spin_down_time_constant_s),
                accel: None,
            };
        }
        Law {
            target,
            tau: effective_tau(self.time_constant_s),
            accel: self.max_acceleration_revps2.filter(|&a| a > 0.0),
        }
    }

    /// Rotor acceleration ṅ [rev/s²] at speed `speed_revps` [rev/s] for command
    /// `command_revps` [rev/s] — the right-hand side for an ODE integrator (RK4).
    pub fn derivative_revps2(
        &self,
        speed_revps: f64,
        command_revps: f64,
        health: MotorHealth,
    ) -> f64 {
        let n = sanitize_speed(speed_revps);
        let law = self.law(command_revps, health);
        let rate = (law.target - n) / law.tau;
        match law.accel {
            Some(a) => within(rate, -a, a),
            None => rate,
        }
    }

    /// Speed [rev/s] after `dt_s` \[s\] from `speed_revps` [rev/s] with the command held at
    /// `command_revps` [rev/s]: the exact solution of the first-order law (with the ramp
    /// phase when the acceleration limit is active). `dt_s ≤ 0` or NaN returns the
    /// (sanitised) current speed.
    pub fn step(
        &self,
        speed_revps: f64,
        command_revps: f64,
        health: MotorHealth,
        dt_s: f64,
    ) -> f64 {
        let n = sanitize_speed(speed_revps);
        if dt_s.is_nan() || dt_s <= 0.0 {
            return n;
        }
        let law = self.law(command_revps, health);
        let e = law.target - n;
        if let Some(a) = law.accel {
            let e_sat = a * law.tau; // error below which the limit is inactive
            let abs_e = e.abs();
            if abs_e > e_sat {
                let dir = copysign(1.0, e);
                let t1 = (abs_e - e_sat) / a;
                if dt_s <= t1 {
                    let ramp = n + dir * a * dt_s;
                    return if dir > 0.0 {
                        ramp.min(law.target)
                    } else {
                        ramp.max(law.target)
                    };
                }
                return law.target - dir * e_sat * exp(-(dt_s - t1) / law.tau);
            }
        }
        law.target - e * exp(-dt_s / law.tau)
    }
}

fn effective_tau(tau_s: f64) -> f64 {
    within(tau_s, MIN_TIME_CONSTANT_S, f64::MAX) // NaN → MIN_TIME_CONSTANT_S
}

/// Speed state: NaN → 0, limited to `[0, MAX_SPEED_REVPS]`.
fn sanitize_speed(n: f64) -> f64 {
    within(n, 0.0, MAX_SPEED_REVPS)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    fn motor() -> Motor {
        let m = Motor {
            spin_down_time_constant_s: 0.4,
            ..Motor::new(0.05, 20.0, 150.0)
        };
        m.validate().unwrap();
        m
    }

    /// Classical RK4 on the derivative, `steps` steps over `t` seconds.
    fn rk4(m: &Motor, n0: f64, cmd: f64, h: MotorHealth, t: f64, steps: usize) -> f64 {
        let dt = t / steps as f64;
        let f = |n: f64| m.derivative_revps2(n, cmd, h);
        let mut n = n0;
        for _ in 0..steps {
            let k1 = f(n);
            let k2 = f(n + 0.5 * dt * k1);
            let k3 = f(n + 0.5 * dt * k2);
            let k4 = f(n + dt * k3);
            n += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        n
    }

    #[test]
    fn exact_step_is_the_analytic_exponential() {
        let m = motor();
        let h = MotorHealth::Healthy;
        for (n0, cmd) in [(30.0, 120.0), (140.0, 60.0), (80.0, 80.0)] {
            for dt in [1e-4, 0.01, 0.05, 0.2, 3.0] {
                // n(t) = n_cmd + (n0 - n_cmd) e^{-t/τ}
                let expected = cmd + (n0 - cmd) * (-dt / 0.05f64).exp();
                assert!(close(m.step(n0, cmd, h, dt), expected, 1e-12));
            }
            // Semigroup: two half steps equal one step.
            let two = m.step(m.step(n0, cmd, h, 0.03), cmd, h, 0.03);
            assert!(close(two, m.step(n0, cmd, h, 0.06), 1e-12));
            // The derivative integrates to the same trajectory.
            let num = rk4(&m, n0, cmd, h, 0.1, 1000);
            assert!(close(num, m.step(n0, cmd, h, 0.1), 1e-9));
        }
        // After one τ, 63.2 % of the step is done.
        let n = m.step(20.0, 120.0, h, 0.05);
        assert!(close((n - 20.0) / 100.0, 1.0 - (-1f64).exp(), 1e-12));
        assert!(close((n - 20.0) / 100.0, 0.632_120_558_8, 1e-9));
    }

    #[test]
    fn command_limits_are_honoured() {
        let m = motor();
        let h = MotorHealth::Healthy;
        assert_eq!(m.target_revps(500.0, h), 150.0);
        assert_eq!(m.target_revps(-5.0, h), 20.0);
        assert_eq!(m.target_revps(f64::NAN, h), 20.0);
        assert_eq!(m.target_revps(f64::INFINITY, h), 150.0);
        assert!(close(m.step(100.0, 1e9, h, 10.0), 150.0, 1e-9));
        assert!(close(m.step(100.0, 0.0, h, 10.0), 20.0, 1e-9));
        // From any speed the trajectory never leaves [min(n0, lo), max(n0, hi)].
        let mut n = 0.0;
        for k in 0..200 {
            n = m.step(n, if k % 40 < 20 { 1e4 } else { -1e4 }, h, 0.01);
            assert!((0.0..=150.0).contains(&n));
        }
        // Degraded: the maximum scales, the minimum stays.
        let d = MotorHealth::Degraded {
            max_speed_factor: 0.6,
        };
        assert!(close(m.target_revps(500.0, d), 90.0, 1e-12));
        assert_eq!(m.target_revps(0.0, d), 20.0);
        assert!(close(m.step(150.0, 150.0, d, 10.0), 90.0, 1e-9));
        // Degraded below idle: both limits collapse to the scaled maximum.
        let dd = MotorHealth::Degraded {
            max_speed_factor: 0.1,
        };
        assert!(close(m.target_revps(0.0, dd), 15.0, 1e-12));
        let clamp_hi = MotorHealth::Degraded {
            max_speed_factor: 2.0,
        };
        assert_eq!(m.target_revps(500.0, clamp_hi), 150.0);
    }

    #[test]
    fn acceleration_limit_ramps_then_decays() {
        let m = Motor {
            max_acceleration_revps2: Some(1000.0),
            ..motor()
        };
        m.validate().unwrap();
        let h = MotorHealth::Healthy;
        // From 20 to 120: error 100 > a τ = 50, so ramp at 1000 rev/s² for
        // t₁ = (100 - 50) / 1000 = 0.05 s to 70 rev/s, then 120 - 50 e^{-(t - t₁)/τ}.
        assert!(close(m.step(20.0, 120.0, h, 0.02), 40.0, 1e-12));
        assert!(close(m.step(20.0, 120.0, h, 0.05), 70.0, 1e-12));
        let t = 0.12;
        let expected = 120.0 - 50.0 * (-(t - 0.05) / 0.05f64).exp();
        assert!(close(m.step(20.0, 120.0, h, t), expected, 1e-12));
        // Same downwards.
        assert!(close(m.step(120.0, 20.0, h, 0.02), 100.0, 1e-12));
        // Derivative is limited, continuous at the switch, and RK4 agrees with the step.
        assert_eq!(m.derivative_revps2(20.0, 120.0, h), 1000.0);
        assert_eq!(m.derivative_revps2(120.0, 20.0, h), -1000.0);
        assert!(close(m.derivative_revps2(70.0, 120.0, h), 1000.0, 1e-9));
        assert!(close(m.derivative_revps2(100.0, 120.0, h), 400.0, 1e-9));
        let num = rk4(&m, 20.0, 120.0, h, t, 12_000);
        assert!(close(num, m.step(20.0, 120.0, h, t), 1e-6));
        // Composition across the switch.
        let split = m.step(m.step(20.0, 120.0, h, 0.03), 120.0, h, t - 0.03);
        assert!(close(split, m.step(20.0, 120.0, h, t), 1e-12));
    }

    #[test]
    fn failed_motor_decays_to_zero() {
        let m = Motor {
            max_acceleration_revps2: Some(10.0),
            ..motor()
        };
        let f = MotorHealth::Failed;
        assert_eq!(m.target_revps(140.0, f), 0.0);
        // n(t) = n0 e^{-t/τ_f}, τ_f = 0.4 s, whatever the command, no rate limit, no idle.
        for t in [0.1, 0.4, 1.0, 5.0] {
            let expected = 140.0 * (-t / 0.4f64).exp();
            assert!(close(m.step(140.0, 150.0, f, t), expected, 1e-12));
        }
        assert!(close(m.derivative_revps2(140.0, 150.0, f), -350.0, 1e-12));
        let mut n = 140.0;
        for _ in 0..2000 {
            let next = m.step(n, 150.0, f, 0.01);
            assert!(next <= n && next >= 0.0);
            n = next;
        }
        // 20 s = 50 τ_f: 140 e^{-50} ≈ 2.7e-20.
        assert!(n > 0.0 && n < 1e-19);
    }

    #[test]
    fn no_nan_and_no_panic_on_bad_inputs() {
        let bad = Motor {
            time_constant_s: 0.0,
            min_speed_revps: 200.0,
            max_speed_revps: f64::NAN,
            max_acceleration_revps2: Some(f64::NAN),
            spin_down_time_constant_s: -1.0,
        };
        assert_eq!(bad.validate(), Err(MotorError::NonPositiveTimeConstant));
        let tiny_a = Motor {
            max_acceleration_revps2: Some(5e-324),
            ..motor()
        };
        let huge = Motor {
            max_speed_revps: f64::INFINITY,
            time_constant_s: f64::INFINITY,
            ..motor()
        };
        assert_eq!(huge.validate(), Err(MotorError::NonPositiveTimeConstant));
        let values = [
            0.0,
            -1.0,
            1e-300,
            100.0,
            1e300,
            f64::INFINITY,
            -f64::INFINITY,
            f64::NAN,
        ];
        let healths = [
            MotorHealth::Healthy,
            MotorHealth::Degraded {
                max_speed_factor: f64::NAN,
            },
            MotorHealth::Degraded {
                max_speed_factor: 0.5,
            },
            MotorHealth::Failed,
        ];
        for m in [motor(), bad, tiny_a, huge] {
            for &n in &values {
                for &c in &values {
                    for &h in &healths {
                        assert!(m.derivative_revps2(n, c, h).is_finite());
                        for dt in [0.0, -1.0, 1e-9, 0.01, 1e9, f64::INFINITY, f64::NAN] {
                            let s = m.step(n, c, h, dt);
                            assert!(s.is_finite() && s >= 0.0, "{m:?} {n} {c} {h:?} {dt}");
                        }
                    }
                }
            }
        }
        // NaN maximum reads as 0, so the range collapses to 0 (reached at once, τ → 1 µs).
        assert_eq!(bad.step(10.0, 100.0, MotorHealth::Healthy, 0.01), 0.0);
        // Non-positive time constant: tracks (almost) instantly.
        let fast = Motor {
            time_constant_s: 0.0,
            ..motor()
        };
        assert_eq!(fast.step(10.0, 100.0, MotorHealth::Healthy, 0.01), 100.0);
        let limits = Motor {
            min_speed_revps: 10.0,
            max_speed_revps: 5.0,
            ..motor()
        };
        assert_eq!(limits.validate(), Err(MotorError::InvalidSpeedLimits));
        let accel = Motor {
            max_acceleration_revps2: Some(0.0),
            ..motor()
        };
        assert_eq!(accel.validate(), Err(MotorError::NonPositiveAcceleration));
    }
}
