//! Moving average over a fixed window (METHODS §3.6: about 71 samples on the pitot
//! airspeed cut its noise variance from 33.26 to about 0.48 m²/s²).
//!
//! # Equations
//! ```text
//! y[k] = (1/W) Σ_{i=0}^{W−1} x[k−i]
//! ```
//! kept as a running sum (add the new sample, subtract the one leaving the window),
//! re-summed from the window every W samples so that rounding cannot accumulate. For
//! white noise of variance σ² the output variance is σ²/W. DC gain 1, nulls at the
//! multiples of `1/(W T)`, delay (W − 1)/2 samples.
use super::{Filter, SampleHealth};
use crate::math::Real;

/// Mean of the last `W` accepted samples (`W ≥ 1`, checked at compile time).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MovingAverage<const W: usize> {
    window: [Real; W],
    oldest: usize,
    sum: Real,
    since_resum: usize,
    output: Real,
    health: SampleHealth,
}

impl<const W: usize> Default for MovingAverage<W> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const W: usize> MovingAverage<W> {
    const WINDOW_OK: () = assert!(W >= 1, "MovingAverage needs a window of at least 1");

    /// Moving average at rest (window full of zeros).
    pub fn new() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::WINDOW_OK;
        Self {
            window: [0.0; W],
            oldest: 0,
            sum: 0.0,
            since_resum: 0,
            output: 0.0,
            health: SampleHealth::default(),
        }
    }

    /// Window length W \[samples\].
    pub const fn window_len(&self) -> usize {
        W
    }
}

impl<const W: usize> Filter for MovingAverage<W> {
    fn update(&mut self, input: Real) -> Real {
        let slot = self.oldest % W;
        let sum = self.sum - self.window[slot] + input;
        if !(input.is_finite() && sum.is_finite()) {
            self.health.reject();
            return self.output;
        }
        self.window[slot] = input;
        self.oldest = (slot + 1) % W;
        self.since_resum += 1;
        self.sum = sum;
        if self.since_resum >= W {
            self.since_resum = 0;
            // Exact re-sum; kept only if it does not overflow (it can, in another order,
            // where the running sum did not).
            let resum: Real = self.window.iter().sum();
            if resum.is_finite() {
                self.sum = resum;
            }
        }
        self.output = self.sum / W as Real;
        self.health.accept();
        self.output
    }

    fn reset(&mut self, input: Real) {
        if input.is_finite() && (input * W as Real).is_finite() {
            self.window = [input; W];
            self.sum = input * W as Real;
            self.output = input;
            self.since_resum = 0;
        }
        self.health = SampleHealth::default();
    }

    fn output(&self) -> Real {
        self.output
    }

    fn health(&self) -> SampleHealth {
        self.health
    }
}
