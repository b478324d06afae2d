//! Second-order reference model: the response a command should produce (METHODS §3.3,
//! [B 4.12]; §3.4).
//!
//! ```text
//! ẍ_r = ω_n² (sat(u) − x_r) − 2 ζ ω_n ẋ_r,      |sat(u)| ≤ u_max
//! ```
//! discretized exactly for a command held over the step (zero-order hold): with
//! `z = (x_r − u, ẋ_r)` the homogeneous system `ż = A z`, `A = [[0, 1], [−ω², −2ζω]]`,
//! so `z_{k+1} = e^{A dt} z_k`; `e^{A dt}` is computed once at construction by scaling and
//! squaring of its Taylor series. Outputs: the reference `x_r`, its rate `ẋ_r` and its
//! acceleration `ẍ_r` (the feed-forward terms of the level below).
//!
//! Rise time (10–90 %) of the step response ≈ `(1 + 1.1 ζ + 1.4 ζ²) / ω_n`; no overshoot
//! for ζ ≥ 1.
use crate::error::positive;
use crate::math::Real;
use crate::FbwError;

/// Parameters of a [`ReferenceModel`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReferenceModelParams {
    /// Natural frequency ω_n \[rad/s\].
    pub natural_frequency_radps: Real,
    /// Damping ratio ζ (> 0).
    pub damping_ratio: Real,
    /// Command limit `u_max` (> 0, in the command's unit; +∞ for none).
    pub command_limit: Real,
}

/// A second-order reference model (module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceModel {
    params: ReferenceModelParams,
    phi: [[Real; 2]; 2],
    x: Real,
    x_dot: Real,
    x_ddot: Real,
}

/// `e^{A dt}` of a 2 × 2 matrix by scaling and squaring (Taylor series to 12th order).
fn expm2(a: [[Real; 2]; 2], dt: Real) -> [[Real; 2]; 2] {
    let norm = (a[0][0].abs() + a[0][1].abs()).max(a[1][0].abs() + a[1][1].abs()) * dt;
    let mut squarings = 0u32;
    let mut scale = dt;
    let mut n = norm;
    while n > 0.5 && squarings < 60 {
        n *= 0.5;
        scale *= 0.5;
        squarings += 1;
    }
    let m = [
        [a[0][0] * scale, a[0][1] * scale],
        [a[1][0] * scale, a[1][1] * scale],
    ];
    let mul = |p: [[Real; 2]; 2], q: [[Real; 2]; 2]| {
        [
            [
                p[0][0] * q[0][0] + p[0][1] * q[1][0],
                p[0][0] * q[0][1] + p[0][1] * q[1][1],
            ],
            [
                p[1][0] * q[0][0] + p[1][1] * q[1][0],
                p[1][0] * q[0][1] + p[1][1] * q[1][1],
            ],
        ]
    };
    let mut sum = [[1.0, 0.0], [0.0, 1.0]];
    let mut term = [[1.0, 0.0], [0.0, 1.0]];
    for k in 1..=12 {
        term = mul(term, m);
        let inv = 1.0 / k as Real;
        term = [
            [term[0][0] * inv, term[0][1] * inv],
            [term[1][0] * inv, term[1][1] * inv],
        ];
        for i in 0..2 {
            for j in 0..2 {
                sum[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..squarings {
        sum = mul(sum, sum);
    }
    sum
}

impl ReferenceModel {
    /// A model at rest at 0, for steps of `dt_s`.
    pub fn new(params: ReferenceModelParams, dt_s: Real) -> Result<Self, FbwError> {
        let w = positive("natural_frequency_radps", params.natural_frequency_radps)?;
        let z = positive("damping_ratio", params.damping_ratio)?;
        positive("dt_s", dt_s)?;
        if !(params.command_limit > 0.0) {
            return Err(FbwError::InvalidParameter {
                parameter: "command_limit",
                value: params.command_limit,
                reason: "must be > 0 (+inf for none)",
            });
        }
        let a = [[0.0, 1.0], [-w * w, -2.0 * z * w]];
        Ok(Self {
            params,
            phi: expm2(a, dt_s),
            x: 0.0,
            x_dot: 0.0,
            x_ddot: 0.0,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ReferenceModelParams {
        &self.params
    }

    /// Puts the model at rest at `x` (non-finite values read as 0).
    pub fn reset(&mut self, x: Real) {
        self.x = if x.is_finite() { x } else { 0.0 };
        self.x_dot = 0.0;
        self.x_ddot = 0.0;
    }

    /// One step towards the command `u` (a non-finite command holds the last target: the
    /// model keeps moving towards where it was going).
    pub fn update(&mut self, u: Real) -> Real {
        let lim = self.params.command_limit;
        let target = if u.is_finite() {
            u.max(-lim).min(lim)
        } else {
            let w = self.params.natural_frequency_radps;
            // The target implied by the current acceleration.
            self.x + (self.x_ddot + 2.0 * self.params.damping_ratio * w * self.x_dot) / (w * w)
        };
        let e = self.x - target;
        let p = &self.phi;
        let e1 = p[0][0] * e + p[0][1] * self.x_dot;
        let v1 = p[1][0] * e + p[1][1] * self.x_dot;
        let w = self.params.natural_frequency_radps;
        self.x = target + e1;
        self.x_dot = v1;
        self.x_ddot = -w * w * e1 - 2.0 * self.params.damping_ratio * w * v1;
        self.x
    }

    /// The reference `x_r`.
    pub fn value(&self) -> Real {
        self.x
    }

    /// Its rate `ẋ_r`.
    pub fn rate(&self) -> Real {
        self.x_dot
    }

    /// Its acceleration `ẍ_r`.
    pub fn acceleration(&self) -> Real {
        self.x_ddot
    }

    /// Its jerk `x⃛_r = −ω_n² ẋ_r − 2 ζ ω_n ẍ_r` (the command held).
    pub fn jerk(&self) -> Real {
        let w = self.params.natural_frequency_radps;
        -w * w * self.x_dot - 2.0 * self.params.damping_ratio * w * self.x_ddot
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(w: Real, z: Real) -> ReferenceModel {
        ReferenceModel::new(
            ReferenceModelParams {
                natural_frequency_radps: w,
                damping_ratio: z,
                command_limit: Real::INFINITY,
            },
            0.01,
        )
        .unwrap()
    }

    #[test]
    fn matches_the_closed_form_critically_damped_step() {
        // ζ = 1: x(t) = 1 − (1 + ω t) e^{−ω t}, exact at the samples.
        // In single precision the recursion's rounding accumulates over the 200 steps
        // (values 1.2e-7 off seen; 1e-7 fails).
        let (value_bound, rate_bound): (Real, Real) = if cfg!(feature = "f32") {
            (1e-6, 1e-5)
        } else {
            (1e-12, 1e-10)
        };
        let w = 8.0;
        let mut m = model(w, 1.0);
        for k in 1..=200 {
            let x = m.update(1.0);
            let t = k as Real * 0.01;
            let exact = 1.0 - (1.0 + w * t) * (-w * t).exp();
            assert!((x - exact).abs() < value_bound, "{k}: {x} vs {exact}");
            let rate = w * w * t * (-w * t).exp();
            assert!(
                (m.rate() - rate).abs() < rate_bound,
                "{k}: {} vs {rate}",
                m.rate()
            );
        }
    }

    #[test]
    fn underdamped_overshoot_is_the_textbook_value() {
        // Peak overshoot exp(−π ζ / √(1 − ζ²)).
        let z = 0.5;
        let mut m = ReferenceModel::new(
            ReferenceModelParams {
                natural_frequency_radps: 10.0,
                damping_ratio: z,
                command_limit: Real::INFINITY,
            },
            0.001,
        )
        .unwrap();
        let peak = (0..3000).map(|_| m.update(1.0)).fold(0.0, Real::max);
        let expected = (-crate::math::consts::PI * z / (1.0 - z * z).sqrt()).exp();
        assert!((peak - 1.0 - expected).abs() < 1e-4, "{peak}");
    }

    #[test]
    fn command_limit_and_nan() {
        let mut m = ReferenceModel::new(
            ReferenceModelParams {
                natural_frequency_radps: 10.0,
                damping_ratio: 1.0,
                command_limit: 2.0,
            },
            0.01,
        )
        .unwrap();
        for _ in 0..500 {
            m.update(5.0);
        }
        let bound: Real = if cfg!(feature = "f32") { 1e-6 } else { 1e-9 };
        assert!((m.value() - 2.0).abs() < bound, "{}", m.value());
        let before = m.value();
        assert_eq!(m.update(Real::NAN), before);
        assert!(ReferenceModel::new(
            ReferenceModelParams {
                natural_frequency_radps: -1.0,
                damping_ratio: 1.0,
                command_limit: 1.0
            },
            0.01
        )
        .is_err());
    }
}
