//! Airspeed observer: the pitot airspeed fused with an acceleration along the flight
//! path (METHODS §3.6's pitot noise, R = 33.3 m²/s² at 100 Hz, is too much for the
//! schedules and the on-board propeller model after a low-pass alone).
//!
//! ```text
//! predict:  V̂ ← V̂ + Δt (a − b̂)
//! correct:  e = V_m − V̂,   V̂ ← V̂ + Δt √2 ω e,   b̂ ← b̂ − Δt ω² e
//! ```
//! with `a` the measured acceleration the caller forms (the velocity level: the level-
//! frame forward acceleration; the cascade in rate and attitude modes: the body-x one,
//! [`body_x_acceleration_mps2`]) and `b̂` its bias. From `V_m` to `V̂` the observer is
//! the second-order low-pass `(√2 ω s + ω²) / (s² + √2 ω s + ω²)`; from `a`, a
//! high-pass: the acceleration carries the changes above ω, the pitot the rest, and a
//! constant acceleration error ends in `b̂`. A white pitot noise of variance `R` per
//! sample leaves about `1.06 R ω Δt` in `V̂` (against `R Δt / (2τ)` after a first-order
//! low-pass of time constant τ). A non-finite measurement skips the correction (the
//! observer runs on the acceleration).
use crate::math::Real;

/// The observer's state (module header).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AirspeedObserver {
    airspeed_mps: Real,
    bias_mps2: Real,
}

impl AirspeedObserver {
    /// At `airspeed_mps` with no bias.
    pub fn reset(&mut self, airspeed_mps: Real) {
        self.airspeed_mps = airspeed_mps;
        self.bias_mps2 = 0.0;
    }

    /// One step of `dt_s`: [`Self::predict`], then [`Self::correct`].
    pub fn update(
        &mut self,
        dt_s: Real,
        accel_mps2: Real,
        measured_mps: Real,
        bandwidth_radps: Real,
    ) {
        self.predict(dt_s, accel_mps2);
        self.correct(dt_s, measured_mps, bandwidth_radps);
    }

    /// The prediction over `dt_s` with the acceleration `accel_mps2`.
    pub fn predict(&mut self, dt_s: Real, accel_mps2: Real) {
        self.airspeed_mps += dt_s * (accel_mps2 - self.bias_mps2);
    }

    /// The correction with `measured_mps` (skipped when not finite) at the bandwidth
    /// `bandwidth_radps`.
    pub fn correct(&mut self, dt_s: Real, measured_mps: Real, bandwidth_radps: Real) {
        if measured_mps.is_finite() {
            let e = measured_mps - self.airspeed_mps;
            self.airspeed_mps += dt_s * crate::math::consts::SQRT_2 * bandwidth_radps * e;
            self.bias_mps2 -= dt_s * bandwidth_radps * bandwidth_radps * e;
        }
    }

    /// The estimate V̂ \[m/s\].
    pub fn airspeed_mps(&self) -> Real {
        self.airspeed_mps
    }

    /// The acceleration bias b̂ \[m/s²\].
    pub fn bias_mps2(&self) -> Real {
        self.bias_mps2
    }
}

/// The rate of the body-x air velocity `u = V cos α` as the accelerometer and gyros see
/// it in a symmetric flight (side-slip left out), divided by `cos α`:
/// `V̇ ≈ f_x − g sin Θ − q V sin α` for the specific force `f_x`, pitch Θ, pitch rate q,
/// airspeed V and angle of attack α (0 when unknown).
pub fn body_x_acceleration_mps2(
    specific_force_x_mps2: Real,
    gravity_mps2: Real,
    pitch_rad: Real,
    pitch_rate_radps: Real,
    airspeed_mps: Real,
    alpha_rad: Real,
) -> Real {
    let (sin_a, cos_a) = crate::math::sincos(alpha_rad);
    (specific_force_x_mps2
        - gravity_mps2 * crate::math::sin(pitch_rad)
        - pitch_rate_radps * airspeed_mps * sin_a)
        / cos_a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ramp_is_followed_without_lag_and_the_pitot_noise_is_reduced() {
        // True airspeed ramping at 1 m/s² from 20 m/s, exact acceleration with a 0.3 m/s²
        // bias, pitot with ±3 m/s alternating noise (its mean is the truth).
        let (dt, w) = (0.01, 0.3);
        let mut o = AirspeedObserver::default();
        o.reset(20.0);
        let mut worst: Real = 0.0;
        for k in 1..=3000 {
            let v = 20.0 + k as Real * dt;
            let noise = if k % 2 == 0 { 3.0 } else { -3.0 };
            o.update(dt, 1.0 + 0.3, v + noise, w);
            if k > 2000 {
                worst = worst.max((o.airspeed_mps() - v).abs());
            }
        }
        assert!(worst < 0.05, "{worst}");
        assert!((o.bias_mps2() - 0.3).abs() < 0.01, "{}", o.bias_mps2());
    }

    #[test]
    fn the_body_x_acceleration_is_the_airspeed_rate_in_a_pull_up() {
        // Level flight at 25 m/s, α = 0.1 rad, pitching up at 0.2 rad/s with no speed
        // change: u̇ = f_x − g sin Θ + r v − q w = 0 with w = V sin α, so f_x = q V sin α
        // + g sin Θ, and the estimate is 0.
        let (v, a, q, th) = (25.0, 0.1 as Real, 0.2, 0.1 as Real);
        let f_x = q * v * crate::math::sin(a) + 9.80665 * crate::math::sin(th);
        let rate = body_x_acceleration_mps2(f_x, 9.80665, th, q, v, a);
        // The rounding of terms of about 1 m/s² (3e-8 seen in single precision).
        let bound: Real = if cfg!(feature = "f32") { 1e-6 } else { 1e-12 };
        assert!(rate.abs() < bound, "{rate}");
    }
}
