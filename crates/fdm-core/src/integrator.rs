//! Time integrators for `ẋ = f(t, x)` on fixed-size state vectors.
//!
//! - [`rk4_step`]: the classical fourth-order Runge–Kutta step,
//!   `x⁺ = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`.
//! - [`Dopri5`]: the adaptive Dormand–Prince 5(4) pair (Dormand & Prince 1980, the
//!   coefficients of Hairer, Nørsett & Wanner, *Solving ODEs I*, Table 5.2) with
//!   first-same-as-last stages, an elementary error-per-step controller
//!   `h ← h · clamp(0.9 · err^(-1/5), 0.2, 5)` and a mixed tolerance
//!   `sc_i = atol + rtol · max(|x_i|, |x⁺_i|)`. It steps exactly onto the requested end
//!   time and is the reference against which fixed-step runs are checked.
//!
//! Both are allocation-free; the adaptive one has a step budget, so it returns a status
//! instead of looping forever.
use libm::pow;
use nalgebra::SVector;

/// One classical Runge–Kutta step of size `h` from `(t, x)`.
pub fn rk4_step<const N: usize, F>(
    f: &mut F,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N>
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * h, &(x + k1 * (0.5 * h)));
    let k3 = f(t + 0.5 * h, &(x + k2 * (0.5 * h)));
    let k4 = f(t + h, &(x + k3 * h));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

/// Settings of the adaptive Dormand–Prince 5(4) integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5 {
    /// Relative tolerance per component.
    pub rtol: f64,
    /// Absolute tolerance per component.
    pub atol: f64,
    /// Largest step \[s\].
    pub h_max: f64,
    /// Smallest step before giving up \[s\].
    pub h_min: f64,
    /// Most steps (accepted or rejected) in one call to [`Dopri5::integrate`].
    pub max_steps: usize,
}

impl Default for Dopri5 {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-10,
            h_max: 0.1,
            h_min: 1e-12,
            max_steps: 1_000_000,
        }
    }
}

/// Why an adaptive integration stopped early.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegrationError {
    /// The step fell below `h_min` at the given time \[s\].
    StepTooSmall(f64),
    /// The step budget ran out at the given time \[s\].
    TooManySteps(f64),
    /// The derivative or the state became non-finite at the given time \[s\].
    NotFinite(f64),
}

/// Statistics of one adaptive integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct IntegrationStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Derivative evaluations.
    pub evaluations: usize,
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error coefficients: fifth-order weights minus the embedded fourth-order ones.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

impl Dopri5 {
    /// Integrates from `(t0, x0)` to `t1 > t0`, starting with step `h0` (or a guess if
    /// `h0 <= 0`). Returns the state at `t1` and the statistics.
    pub fn integrate<const N: usize, F>(
        &self,
        f: &mut F,
        t0: f64,
        x0: &SVector<f64, N>,
        t1: f64,
        h0: f64,
    ) -> Result<(SVector<f64, N>, IntegrationStats), IntegrationError>
    where
        F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        let mut stats = IntegrationStats::default();
        let mut t = t0;
        let mut x = *x0;
        if t1.partial_cmp(&t0) != Some(core::cmp::Ordering::Greater) {
            return Ok((x, stats));
        }
        let mut h = if h0 > 0.0 {
            h0
        } else {
            (t1 - t0).min(self.h_max) * 1e-3
        };
        let mut k1 = f(t, &x);
        stats.evaluations += 1;
        while t < t1 {
            if stats.accepted + stats.rejected >= self.max_steps {
                return Err(IntegrationError::TooManySteps(t));
            }
            h = h.min(self.h_max);
            let last = t + h >= t1 - 1e-12 * (t1 - t0);
            if last {
                h = t1 - t;
            }
            let k2 = f(t + C2 * h, &(x + k1 * (h * A21)));
            let k3 = f(t + C3 * h, &(x + (k1 * A31 + k2 * A32) * h));
            let k4 = f(t + C4 * h, &(x + (k1 * A41 + k2 * A42 + k3 * A43) * h));
            let k5 = f(
                t + C5 * h,
                &(x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
            );
            let k6 = f(
                t + h,
                &(x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h),
            );
            let x_new = x + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
            let k7 = f(t + h, &x_new);
            stats.evaluations += 6;
            let err_v = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
            let mut sum = 0.0;
            for i in 0..N {
                let sc = self.atol + self.rtol * x[i].abs().max(x_new[i].abs());
                let r = err_v[i] / sc;
                sum += r * r;
            }
            let err = libm::sqrt(sum / N.max(1) as f64);
            if !err.is_finite() {
                return Err(IntegrationError::NotFinite(t));
            }
            if err <= 1.0 {
                t = if last { t1 } else { t + h };
                x = x_new;
                k1 = k7;
                stats.accepted += 1;
            } else {
                stats.rejected += 1;
            }
            let factor = if err > 0.0 {
                (0.9 * pow(err, -0.2)).clamp(0.2, 5.0)
            } else {
                5.0
            };
            h *= factor;
            if h < self.h_min && t < t1 {
                return Err(IntegrationError::StepTooSmall(t));
            }
        }
        Ok((x, stats))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// Harmonic oscillator x'' = -x: exact solution (cos t, -sin t).
    fn oscillator(_t: f64, x: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(x[1], -x[0])
    }

    #[test]
    fn rk4_is_fourth_order() {
        let run = |h: f64| {
            let mut x = Vector2::new(1.0, 0.0);
            let n = (1.0 / h).round() as usize;
            for i in 0..n {
                x = rk4_step(&mut oscillator, i as f64 * h, &x, h);
            }
            (x - Vector2::new(1f64.cos(), -(1f64.sin()))).norm()
        };
        let (e1, e2) = (run(0.01), run(0.005));
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.1, "observed order {order}");
    }

    #[test]
    fn dopri5_meets_its_tolerance_on_a_known_solution() {
        let d = Dopri5 {
            rtol: 1e-10,
            atol: 1e-12,
            ..Default::default()
        };
        let (x, stats) = d
            .integrate(&mut oscillator, 0.0, &Vector2::new(1.0, 0.0), 10.0, 0.0)
            .unwrap();
        let err = (x - Vector2::new(10f64.cos(), -(10f64.sin()))).norm();
        assert!(err < 1e-8, "error {err}");
        assert!(stats.accepted > 10 && stats.accepted < 5_000);
    }

    #[test]
    fn dopri5_reports_a_blow_up_instead_of_looping() {
        // x' = x², x(0) = 1 blows up at t = 1.
        let d = Dopri5 {
            max_steps: 10_000,
            ..Default::default()
        };
        let mut f = |_t: f64, x: &SVector<f64, 1>| SVector::<f64, 1>::new(x[0] * x[0]);
        let r = d.integrate(&mut f, 0.0, &SVector::<f64, 1>::new(1.0), 2.0, 0.0);
        assert!(r.is_err(), "{r:?}");
    }
}
