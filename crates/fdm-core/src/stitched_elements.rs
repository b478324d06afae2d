//! Optional elements around a stitched plant (METHODS §4.4): first-order actuators on its
//! inputs and a rotor-speed governor.
//!
//! - [`FirstOrderActuator`]: `δ̇ = clamp((clamp(δ_c, min, max) − δ)/τ, ±ṙ_max)`, the
//!   `1/(τ s + 1)` actuator with position and rate limits (τ = 0: the rate limit alone).
//!   Its position is the plant input; integrate it with the plant's state.
//! - [`RotorGovernor`]: PI from the rotor-speed error to collective,
//!   `Δθ₀ = K_p(β) e + K_i(β) ∫e dt`, `e = Ω_ref − Ω`, gains interpolated linearly in the
//!   nacelle angle β over a [`GovernorSchedule`] (clamped at its ends), and
//!   `Ω_ref` from [`GovernorSchedule::omega_ref_radps`]: one value up to a switch airspeed,
//!   another above. All numbers are data (the XV-15's are in METHODS §4.4).

/// A first-order actuator with position and rate limits (module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstOrderActuator {
    /// Time constant \[s\] (0: rate limit only).
    pub time_constant_s: f64,
    /// Lowest position.
    pub min: f64,
    /// Highest position.
    pub max: f64,
    /// Largest rate [unit/s].
    pub rate_limit_per_s: f64,
}

impl FirstOrderActuator {
    /// `δ̇` at position `position` with command `command` (module header); 0 for a NaN
    /// command or position (hold).
    pub fn rate(&self, position: f64, command: f64) -> f64 {
        if command.is_nan() || position.is_nan() {
            return 0.0;
        }
        let (lo, hi) = if self.min <= self.max {
            (self.min, self.max)
        } else {
            (self.max, self.min)
        };
        let target = command.max(lo).min(hi);
        let limit = self.rate_limit_per_s.abs();
        let r = if self.time_constant_s > 0.0 {
            (target - position) / self.time_constant_s
        } else if target > position {
            limit
        } else if target < position {
            -limit
        } else {
            0.0
        };
        if r.is_finite() {
            r.max(-limit).min(limit)
        } else {
            0.0
        }
    }
}

/// Governor gains over nacelle angle and the speed reference (module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GovernorSchedule<'a> {
    /// Nacelle angles \[deg\], increasing.
    pub nacelle_deg: &'a [f64],
    /// Proportional gain at each angle [collective unit per rad/s].
    pub kp: &'a [f64],
    /// Integral gain at each angle [collective unit per rad].
    pub ki: &'a [f64],
    /// Speed reference at and below `switch_airspeed_mps` [rad/s].
    pub omega_low_speed_radps: f64,
    /// Speed reference above it [rad/s].
    pub omega_high_speed_radps: f64,
    /// Airspeed of the switch [m/s].
    pub switch_airspeed_mps: f64,
}

impl GovernorSchedule<'_> {
    /// `(K_p, K_i)` at nacelle angle `beta_deg`, linear between the points, clamped at
    /// the ends; `(0, 0)` for an empty or inconsistent schedule.
    pub fn gains(&self, beta_deg: f64) -> (f64, f64) {
        let n = self.nacelle_deg.len();
        if n == 0 || self.kp.len() != n || self.ki.len() != n {
            return (0.0, 0.0);
        }
        let x = &self.nacelle_deg;
        if n == 1 || beta_deg <= x[0] {
            return (self.kp[0], self.ki[0]);
        }
        if beta_deg >= x[n - 1] {
            return (self.kp[n - 1], self.ki[n - 1]);
        }
        let mut i = 0;
        while i + 2 < n && x[i + 1] <= beta_deg {
            i += 1;
        }
        let t = (beta_deg - x[i]) / (x[i + 1] - x[i]);
        let t = if t.is_finite() { t } else { 0.0 };
        (
            self.kp[i] + t * (self.kp[i + 1] - self.kp[i]),
            self.ki[i] + t * (self.ki[i + 1] - self.ki[i]),
        )
    }

    /// `Ω_ref` at `airspeed_mps` [rad/s].
    pub fn omega_ref_radps(&self, airspeed_mps: f64) -> f64 {
        if airspeed_mps <= self.switch_airspeed_mps {
            self.omega_low_speed_radps
        } else {
            self.omega_high_speed_radps
        }
    }
}

/// The governor's integrator state (module header).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RotorGovernor {
    /// `∫e dt` \[rad\].
    pub integral_rad: f64,
}

impl RotorGovernor {
    /// Advances the integrator by `dt_s` with the error at the rotor speed `omega_radps`
    /// and returns the collective increment `K_p e + K_i ∫e`.
    pub fn update(
        &mut self,
        schedule: &GovernorSchedule<'_>,
        beta_deg: f64,
        airspeed_mps: f64,
        omega_radps: f64,
        dt_s: f64,
    ) -> f64 {
        let e = schedule.omega_ref_radps(airspeed_mps) - omega_radps;
        if e.is_finite() && dt_s.is_finite() && dt_s > 0.0 {
            self.integral_rad += e * dt_s;
        }
        let (kp, ki) = schedule.gains(beta_deg);
        let out = kp * e + ki * self.integral_rad;
        if out.is_finite() {
            out
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use libm::exp;

    #[test]
    fn first_order_step_follows_one_minus_exp_and_the_rate_limit_caps_it() {
        // Elevator of METHODS §4.4: τ = 0.077 s, ±20°, 80°/s; a 5° step stays below the
        // rate limit (5/0.077 = 65°/s), so δ(t) = 5 (1 − e^{−t/τ}).
        let a = FirstOrderActuator {
            time_constant_s: 0.077,
            min: -20.0,
            max: 20.0,
            rate_limit_per_s: 80.0,
        };
        let (mut d, h) = (0.0f64, 1e-4);
        for k in 1..=3000 {
            // RK4 on δ̇ = rate(δ, 5).
            let k1 = a.rate(d, 5.0);
            let k2 = a.rate(d + 0.5 * h * k1, 5.0);
            let k3 = a.rate(d + 0.5 * h * k2, 5.0);
            let k4 = a.rate(d + h * k3, 5.0);
            d += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            let t = k as f64 * h;
            assert!((d - 5.0 * (1.0 - exp(-t / 0.077))).abs() < 1e-9, "t = {t}");
        }
        // A 15° step starts rate-limited; a command beyond the limit goes to the limit.
        assert_eq!(a.rate(0.0, 15.0), 80.0);
        assert_eq!(a.rate(0.0, -40.0), -80.0);
        assert!((a.rate(19.0, 40.0) - 1.0 / 0.077).abs() < 1e-12);
        assert_eq!(a.rate(0.0, f64::NAN), 0.0);
    }

    #[test]
    fn governor_gains_follow_the_xv15_schedule_and_the_pi_law() {
        // METHODS §4.4: (K_p, K_i) at β = 0, 30, 60, 75, 90°; Ω_ref 62.93 rad/s up to
        // 160 kt, 50.35 rad/s above.
        let s = GovernorSchedule {
            nacelle_deg: &[0.0, 30.0, 60.0, 75.0, 90.0],
            kp: &[0.0, 0.0174, 0.0349, 0.0436, 0.0524],
            ki: &[0.1; 5],
            omega_low_speed_radps: 62.93,
            omega_high_speed_radps: 50.35,
            switch_airspeed_mps: 160.0 * 0.514_444,
        };
        assert_eq!(s.gains(90.0), (0.0524, 0.1));
        assert_eq!(s.gains(100.0), (0.0524, 0.1));
        assert!((s.gains(45.0).0 - 0.5 * (0.0174 + 0.0349)).abs() < 1e-15);
        assert_eq!(s.omega_ref_radps(80.0), 62.93);
        assert_eq!(s.omega_ref_radps(90.0), 50.35);
        // Constant error 1 rad/s for 2 s at β = 90°: K_p + K_i · 2.
        let mut g = RotorGovernor::default();
        let mut out = 0.0;
        for _ in 0..2000 {
            out = g.update(&s, 90.0, 0.0, 61.93, 1e-3);
        }
        assert!((out - (0.0524 + 0.1 * 2.0)).abs() < 1e-9, "{out}");
    }
}
