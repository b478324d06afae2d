//! First-order actuators with position and rate limits (tilt mechanisms, control surfaces).
//!
//! Equations (METHODS §4.4, transfer function `1/(τ s + 1)` with limits):
//!
//! - command limit: `c = clamp(x_cmd, min, max)`;
//! - dynamics: `ẋ = clamp((c − x)/τ, −r, +r)` with `τ` the time constant \[s\] and `r` the
//!   rate limit [units/s];
//! - ideal actuator (`τ = 0`): the limit `τ → 0`, `ẋ = ±r` toward `c` and `ẋ = 0` on it.
//!
//! Exact discrete step over `dt` for a command held constant (zero-order hold), with the
//! error `e = c − x` and the rate-limit boundary `e_r = r τ`:
//!
//! - `|e₀| ≤ e_r` (linear region): `e(dt) = e₀ exp(−dt/τ)`;
//! - `|e₀| > e_r` (rate limited): `x` ramps at `r·sign(e₀)` for
//!   `t₁ = (|e₀| − e_r)/r`; if `dt ≤ t₁` then `x(dt) = x₀ + r·sign(e₀)·dt`, otherwise the
//!   remaining `dt − t₁` follows the exponential from `|e| = e_r`;
//! - `τ = 0`: `x(dt) = x₀ + clamp(e₀, −r dt, +r dt)`.
//!
//! The step never overshoots the command: the error keeps its sign and shrinks.
//!
//! Failure modes ([`ActuatorMode`]): `Stuck` holds the position (`ẋ = 0`); `Floating`
//! disconnects the command and lets the output relax toward a rest position (e.g. the
//! aerodynamic float angle of a surface) through the same first-order, rate-limited
//! dynamics.
//!
//! Robustness: a non-finite command or position gives `ẋ = 0` and holds the position;
//! a non-finite or non-positive `dt` leaves the position unchanged. No operation panics,
//! even with parameters that fail [`ActuatorParams::validate`].
//!
//! Units: the actuated quantity's own (e.g. rad and rad/s for a tilt angle); the field
//! names carry `_s` and `_per_s` only.
use crate::bounds::within;
use libm::exp;

/// Parameters of a first-order, position- and rate-limited actuator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorParams {
    /// Time constant τ \[s\]; `0` is an ideal actuator limited only by its rate.
    pub time_constant_s: f64,
    /// Lower position limit [unit of the actuated quantity, e.g. rad].
    pub min: f64,
    /// Upper position limit [unit of the actuated quantity, e.g. rad].
    pub max: f64,
    /// Rate limit `r > 0` [unit of the actuated quantity per second, e.g. rad/s].
    pub rate_limit_per_s: f64,
}

/// Why a set of [`ActuatorParams`] is invalid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ActuatorParamError {
    /// A parameter is NaN or infinite.
    NonFinite,
    /// The time constant is negative.
    NegativeTimeConstant,
    /// The lower position limit is not strictly below the upper one.
    MinNotBelowMax,
    /// The rate limit is zero or negative.
    NonPositiveRateLimit,
}

/// Health of an actuator, selecting its dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ActuatorMode {
    /// Follows the (limited) command.
    #[default]
    Nominal,
    /// Jammed: holds its current position whatever the command (`ẋ = 0`).
    Stuck,
    /// Drive disconnected: ignores the command and relaxes toward `rest_position`
    /// (clamped to the position limits) with the actuator's own time constant and rate
    /// limit [unit of the actuated quantity].
    Floating {
        /// Position the output drifts to [unit of the actuated quantity, e.g. rad].
        rest_position: f64,
    },
}

/// An actuator: its parameters and its health. The position itself is state owned by the
/// caller (so it can be part of the aircraft's integrated state vector).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuator {
    /// Dynamics and limits.
    pub params: ActuatorParams,
    /// Health.
    pub mode: ActuatorMode,
}

/// `x` limited to `[lo, hi]` without ever panicking (unlike `f64::clamp` with `lo > hi`):
/// `x.max(lo).min(hi)` for bounds that are not NaN (a NaN `x` gives `lo`), one `maxsd` and
/// one `minsd` ([`crate::bounds::within`]). A NaN bound (parameters that fail
/// [`ActuatorParams::validate`]) may give NaN, which the callers map to a held position.
#[inline]
fn limit(x: f64, lo: f64, hi: f64) -> f64 {
    within(x, lo, hi)
}

impl ActuatorParams {
    /// Parameters from a time constant \[s\], position limits [unit] and a rate limit
    /// [unit/s]; not validated (see [`ActuatorParams::validate`]).
    pub const fn new(time_constant_s: f64, min: f64, max: f64, rate_limit_per_s: f64) -> Self {
        Self {
            time_constant_s,
            min,
            max,
            rate_limit_per_s,
        }
    }

    /// Checks `τ ≥ 0`, `min < max`, rate limit `> 0`, everything finite.
    pub fn validate(&self) -> Result<(), ActuatorParamError> {
        if !(self.time_constant_s.is_finite()
            && self.min.is_finite()
            && self.max.is_finite()
            && self.rate_limit_per_s.is_finite())
        {
            return Err(ActuatorParamError::NonFinite);
        }
        if self.time_constant_s < 0.0 {
            return Err(ActuatorParamError::NegativeTimeConstant);
        }
        if self.min >= self.max {
            return Err(ActuatorParamError::MinNotBelowMax);
        }
        if self.rate_limit_per_s <= 0.0 {
            return Err(ActuatorParamError::NonPositiveRateLimit);
        }
        Ok(())
    }

    /// The command limited to `[min, max]` [unit].
    pub fn clamp_command(&self, command: f64) -> f64 {
        limit(command, self.min, self.max)
    }

    /// Rate `ẋ = clamp((clamp(x_cmd) − x)/τ, −r, r)` [unit/s] at position `position` [unit]
    /// for command `command` [unit]. For `τ = 0` this is `±r` toward the command and `0`
    /// on it (discontinuous: with a fixed-step integrator prefer [`Self::step`], or give τ
    /// a value of the order of the step). Non-finite inputs give `0`.
    pub fn derivative(&self, position: f64, command: f64) -> f64 {
        if !(position.is_finite() && command.is_finite()) {
            return 0.0;
        }
        let r = self.rate_limit_per_s.abs();
        let e = self.clamp_command(command) - position;
        let tau = self.time_constant_s;
        if tau > 0.0 {
            let rate = limit(e / tau, -r, r);
            if rate.is_finite() {
                rate
            } else {
                0.0
            }
        } else if e > 0.0 && r.is_finite() {
            r
        } else if e < 0.0 && r.is_finite() {
            -r
        } else {
            0.0
        }
    }

    /// Position [unit] after `dt_s` \[s\] from `position` [unit] with `command` [unit] held:
    /// the exact solution of [`Self::derivative`] (exponential in the linear region, ramp
    /// at the rate limit otherwise). Never overshoots the limited command. Non-finite
    /// inputs or `dt_s ≤ 0` return `position` unchanged.
    pub fn step(&self, position: f64, command: f64, dt_s: f64) -> f64 {
        if !(position.is_finite() && command.is_finite() && dt_s.is_finite()) || dt_s <= 0.0 {
            return position;
        }
        let target = self.clamp_command(command);
        let r = self.rate_limit_per_s.abs();
        let tau = self.time_constant_s;
        let e0 = target - position;
        if !e0.is_finite() || e0 == 0.0 {
            return position;
        }
        if tau == f64::INFINITY {
            return position;
        }
        let mag0 = e0.abs();
        let sign = if e0 > 0.0 { 1.0 } else { -1.0 };
        let ramp = |t_s: f64| {
            // Ramp at the rate limit, stopping on the command.
            let travel = r * t_s;
            if travel >= mag0 {
                target
            } else {
                position + sign * travel
            }
        };
        let next = if tau > 0.0 {
            let e_rate = r * tau;
            if mag0 <= e_rate {
                target - sign * mag0 * exp(-dt_s / tau)
            } else {
                let t_ramp = (mag0 - e_rate) / r;
                if dt_s <= t_ramp {
                    ramp(dt_s)
                } else {
                    target - sign * e_rate * exp(-(dt_s - t_ramp) / tau)
                }
            }
        } else {
            // Ideal actuator (τ = 0).
            ramp(dt_s)
        };
        // Never beyond the command, never backwards: keep between position and target.
        let (lo, hi) = if sign > 0.0 {
            (position, target)
        } else {
            (target, position)
        };
        let next = limit(next, lo, hi);
        if next.is_finite() {
            next
        } else {
            position
        }
    }
}

impl Actuator {
    /// A healthy actuator with these parameters.
    pub const fn new(params: ActuatorParams) -> Self {
        Self {
            params,
            mode: ActuatorMode::Nominal,
        }
    }

    /// The command the dynamics follow in the current mode [unit]: `command` when nominal,
    /// the rest position when floating, the position itself when stuck.
    fn effective_command(&self, position: f64, command: f64) -> f64 {
        match self.mode {
            ActuatorMode::Nominal => command,
            ActuatorMode::Stuck => position,
            ActuatorMode::Floating { rest_position } => rest_position,
        }
    }

    /// Rate ẋ [unit/s] at `position` [unit] for `command` [unit] in the current mode
    /// (for integrating the actuator with the rest of the aircraft state). Stuck: `0`.
    pub fn derivative(&self, position: f64, command: f64) -> f64 {
        match self.mode {
            ActuatorMode::Stuck => 0.0,
            _ => self
                .params
                .derivative(position, self.effective_command(position, command)),
        }
    }

    /// Exact position [unit] after `dt_s` \[s\] in the current mode with `command` [unit]
    /// held. Stuck: `position` unchanged.
    pub fn step(&self, position: f64, command: f64, dt_s: f64) -> f64 {
        match self.mode {
            ActuatorMode::Stuck => position,
            _ => self
                .params
                .step(position, self.effective_command(position, command), dt_s),
        }
    }
}

/// The XV-15 actuator table (METHODS §4.4), converted to rad, rad/s.
pub mod xv15 {
    use super::ActuatorParams;

    const DEG: f64 = core::f64::consts::PI / 180.0;

    /// Collective θ₀: τ = 0.040 s, [−5, 33.5]°, 40°/s.
    pub const COLLECTIVE: ActuatorParams =
        ActuatorParams::new(0.040, -5.0 * DEG, 33.5 * DEG, 40.0 * DEG);
    /// Cyclics θ1s, θ1c: τ = 0.040 s, ±10°, 40°/s.
    pub const CYCLIC: ActuatorParams =
        ActuatorParams::new(0.040, -10.0 * DEG, 10.0 * DEG, 40.0 * DEG);
    /// Flap: τ = 0.500 s, [0, 75]°, 4°/s.
    pub const FLAP: ActuatorParams = ActuatorParams::new(0.500, 0.0, 75.0 * DEG, 4.0 * DEG);
    /// Flaperon: τ = 0.500 s, [0, 47]°, 4°/s.
    pub const FLAPERON: ActuatorParams = ActuatorParams::new(0.500, 0.0, 47.0 * DEG, 4.0 * DEG);
    /// Elevator: τ = 0.077 s, ±20°, 80°/s.
    pub const ELEVATOR: ActuatorParams =
        ActuatorParams::new(0.077, -20.0 * DEG, 20.0 * DEG, 80.0 * DEG);
    /// Aileron: τ = 0.077 s, ±18.8°, 80°/s.
    pub const AILERON: ActuatorParams =
        ActuatorParams::new(0.077, -18.8 * DEG, 18.8 * DEG, 80.0 * DEG);
    /// Rudder: τ = 0.077 s, ±20°, 80°/s.
    pub const RUDDER: ActuatorParams =
        ActuatorParams::new(0.077, -20.0 * DEG, 20.0 * DEG, 80.0 * DEG);
    /// Nacelle tilt: τ = 0.106 s, [0, 90]°, 8°/s.
    pub const NACELLE: ActuatorParams = ActuatorParams::new(0.106, 0.0, 90.0 * DEG, 8.0 * DEG);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Classic RK4 of the actuator derivative with the command held.
    fn rk4(act: &Actuator, x0: f64, cmd: f64, t_end: f64, h: f64) -> f64 {
        let n = (t_end / h).round() as usize;
        let mut x = x0;
        for _ in 0..n {
            let k1 = act.derivative(x, cmd);
            let k2 = act.derivative(x + 0.5 * h * k1, cmd);
            let k3 = act.derivative(x + 0.5 * h * k2, cmd);
            let k4 = act.derivative(x + h * k3, cmd);
            x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        x
    }

    /// Deterministic pseudo-random numbers in [0, 1).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    const LINEAR: ActuatorParams = ActuatorParams::new(0.1, -10.0, 10.0, 1.0e6);

    #[test]
    fn step_response_is_one_minus_exponential() {
        let act = Actuator::new(LINEAR);
        for &t in &[0.01, 0.05, 0.1, 0.3, 1.0] {
            let expected = 1.0 - libm::exp(-t / 0.1);
            let integrated = rk4(&act, 0.0, 1.0, t, 1.0e-4);
            assert!((integrated - expected).abs() < 1e-12, "rk4 t={t}");
            let one_step = act.step(0.0, 1.0, t);
            assert!((one_step - expected).abs() < 1e-14, "step t={t}");
            // Many small discrete steps compose to the same answer.
            let mut x = 0.0;
            for _ in 0..100 {
                x = act.step(x, 1.0, t / 100.0);
            }
            assert!((x - expected).abs() < 1e-13, "steps t={t}");
        }
    }

    #[test]
    fn rate_limited_response_ramps_then_decays() {
        // τ = 0.1 s, r = 1 /s: the boundary error is r τ = 0.1. From 0 to 1: ramp for
        // t₁ = 0.9 s, then 0.1·exp(−(t − 0.9)/τ) remaining.
        let p = ActuatorParams::new(0.1, -10.0, 10.0, 1.0);
        let act = Actuator::new(p);
        let analytic = |t: f64| {
            if t <= 0.9 {
                t
            } else {
                1.0 - 0.1 * libm::exp(-(t - 0.9) / 0.1)
            }
        };
        for &t in &[0.2, 0.9, 1.0, 1.5] {
            assert!((act.step(0.0, 1.0, t) - analytic(t)).abs() < 1e-14, "t={t}");
            // The kink at the rate-limit boundary costs RK4 some accuracy.
            assert!((rk4(&act, 0.0, 1.0, t, 1.0e-4) - analytic(t)).abs() < 1e-6);
        }
        // Rate never exceeds the limit, both directions, and in small discrete steps.
        let mut x = 0.0;
        for k in 0..2000 {
            let cmd = if (k / 500) % 2 == 0 { 5.0 } else { -5.0 };
            assert!(act.derivative(x, cmd).abs() <= 1.0);
            let next = act.step(x, cmd, 0.003);
            assert!((next - x).abs() <= 0.003 * (1.0 + 1e-12));
            x = next;
        }
    }

    #[test]
    fn discrete_step_is_a_semigroup() {
        let p = ActuatorParams::new(0.2, -3.0, 3.0, 2.0);
        let mut rng = Lcg(7);
        for _ in 0..500 {
            let x0 = -3.0 + 6.0 * rng.next();
            let cmd = -4.0 + 8.0 * rng.next();
            let a = 0.5 * rng.next();
            let b = 0.5 * rng.next();
            let whole = p.step(x0, cmd, a + b);
            let split = p.step(p.step(x0, cmd, a), cmd, b);
            assert!(
                (whole - split).abs() < 1e-12,
                "x0={x0} cmd={cmd} a={a} b={b}"
            );
        }
    }

    #[test]
    fn position_limits_are_honoured() {
        let p = ActuatorParams::new(0.05, -0.2, 0.5, 3.0);
        let act = Actuator::new(p);
        assert_eq!(p.clamp_command(9.0), 0.5);
        assert_eq!(p.clamp_command(-9.0), -0.2);
        let mut x = 0.0;
        for _ in 0..1000 {
            x = act.step(x, 100.0, 0.01);
            assert!(x <= 0.5);
        }
        assert!((x - 0.5).abs() < 1e-12);
        // The derivative at the limit with a command beyond it is zero.
        assert_eq!(act.derivative(0.5, 100.0), 0.0);
        let mut x = 0.0;
        for _ in 0..1000 {
            x = act.step(x, -100.0, 0.01);
            assert!(x >= -0.2);
        }
        assert!((x + 0.2).abs() < 1e-12);
        // Integrated derivative settles at the limit too.
        let y = rk4(&act, 0.0, 100.0, 2.0, 1e-3);
        assert!((y - 0.5).abs() < 1e-9 && y <= 0.5 + 1e-12);
    }

    #[test]
    fn never_overshoots_the_command() {
        let mut rng = Lcg(42);
        for _ in 0..2000 {
            let tau = if rng.next() < 0.2 {
                0.0
            } else {
                0.3 * rng.next()
            };
            let p = ActuatorParams::new(tau, -1.0, 1.0, 0.01 + 5.0 * rng.next());
            let x0 = -1.0 + 2.0 * rng.next();
            let cmd = -1.5 + 3.0 * rng.next();
            let target = p.clamp_command(cmd);
            let dt = 2.0 * rng.next();
            let x1 = p.step(x0, cmd, dt);
            let (lo, hi) = if x0 <= target {
                (x0, target)
            } else {
                (target, x0)
            };
            assert!(x1 >= lo && x1 <= hi, "x0={x0} cmd={cmd} x1={x1}");
        }
    }

    #[test]
    fn ideal_actuator_is_rate_limited_only() {
        let p = ActuatorParams::new(0.0, -1.0, 1.0, 2.0);
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(p.step(0.0, 1.0, 0.1), 0.2);
        assert_eq!(p.step(0.0, 1.0, 10.0), 1.0);
        assert_eq!(p.step(0.0, -0.1, 10.0), -0.1);
        assert_eq!(p.derivative(0.0, 0.5), 2.0);
        assert_eq!(p.derivative(0.0, -0.5), -2.0);
        assert_eq!(p.derivative(0.5, 0.5), 0.0);
    }

    #[test]
    fn stuck_holds_and_floating_drifts_to_rest() {
        let mut act = Actuator::new(xv15::ELEVATOR);
        act.mode = ActuatorMode::Stuck;
        assert_eq!(act.derivative(0.1, -0.3), 0.0);
        assert_eq!(act.step(0.1, -0.3, 5.0), 0.1);
        act.mode = ActuatorMode::Floating {
            rest_position: 0.05,
        };
        let x = act.step(-0.3, 0.3, 100.0);
        assert!((x - 0.05).abs() < 1e-12);
        assert!(act.derivative(0.0, -0.3) > 0.0);
        // A rest position beyond the stops is held at the stop.
        act.mode = ActuatorMode::Floating { rest_position: 3.0 };
        assert_eq!(act.step(0.0, 0.0, 100.0), xv15::ELEVATOR.max);
    }

    #[test]
    fn validation_reports_each_error() {
        let ok = ActuatorParams::new(0.1, -1.0, 1.0, 1.0);
        assert_eq!(ok.validate(), Ok(()));
        let bad = |f: fn(&mut ActuatorParams)| {
            let mut p = ok;
            f(&mut p);
            p.validate()
        };
        use ActuatorParamError::*;
        assert_eq!(bad(|p| p.time_constant_s = -0.1), Err(NegativeTimeConstant));
        assert_eq!(bad(|p| p.min = 1.0), Err(MinNotBelowMax));
        assert_eq!(bad(|p| p.min = 2.0), Err(MinNotBelowMax));
        assert_eq!(bad(|p| p.rate_limit_per_s = 0.0), Err(NonPositiveRateLimit));
        assert_eq!(bad(|p| p.max = f64::NAN), Err(NonFinite));
        assert_eq!(bad(|p| p.time_constant_s = f64::INFINITY), Err(NonFinite));
        for p in [
            xv15::COLLECTIVE,
            xv15::CYCLIC,
            xv15::FLAP,
            xv15::FLAPERON,
            xv15::ELEVATOR,
            xv15::AILERON,
            xv15::RUDDER,
            xv15::NACELLE,
        ] {
            assert_eq!(p.validate(), Ok(()));
        }
        assert!((xv15::NACELLE.max - core::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn robust_to_bad_inputs_and_bad_params() {
        let p = ActuatorParams::new(0.1, -1.0, 1.0, 1.0);
        assert_eq!(p.step(0.3, f64::NAN, 0.1), 0.3);
        assert_eq!(p.step(0.3, 1.0, f64::NAN), 0.3);
        assert_eq!(p.step(0.3, 1.0, -1.0), 0.3);
        assert_eq!(p.derivative(0.3, f64::INFINITY), 0.0);
        // Invalid parameters: no panic, finite results.
        let mut rng = Lcg(3);
        let vals = [-1.0, 0.0, 1.0, 1e300, -1e300, f64::NAN, f64::INFINITY];
        for _ in 0..3000 {
            let mut pick = || vals[(rng.next() * vals.len() as f64) as usize];
            let q = ActuatorParams::new(pick(), pick(), pick(), pick());
            let x = pick();
            let c = pick();
            let d = q.derivative(x, c);
            let s = q.step(x, c, 0.01);
            if x.is_finite() {
                assert!(s.is_finite());
            }
            assert!(!d.is_nan());
        }
    }
}
