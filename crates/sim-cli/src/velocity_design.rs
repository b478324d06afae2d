//! Design of the velocity level's gains (METHODS §3.5): LQR on the integrator chains the
//! exact linearization leaves, Kalman gains for the observers from the sensor noise, and
//! the disk margins of each loop broken at the plant input.
//!
//! - Airspeed: states `(∫(V − V_ref), V − V_ref)`, input the acceleration, `ẋ = [[0, 1],
//!   [0, 0]] x + [0; 1] a`; LQR with `Q = diag(q)`, `R = 1` gives `[k_iV, k_V]`.
//! - Climb: states `(∫(h − h_ref), h − h_ref, ḣ − ḣ_ref)`, the triple chain; LQR gives
//!   `[k_ih, ω², 2 ζ ω]`, written as `climb_gains = [ω, ζ, k_ih]`.
//! - Observers: continuous Kalman filters on `(V, b)` (`V̇ = a_meas − b`, pitot `y = V`)
//!   and `(h, ḣ, b)` (barometer `y = h`), with the measurement noise density `σ² / f`
//!   of the sensor's variance σ² at its rate f and process noise densities on the
//!   acceleration (the airspeed's: gusts, which the accelerometers do not see) and on the
//!   bias. The level's observers have fixed shapes (`ζ = 1/√2` and `(s + ω)³`): the
//!   design reports the Kalman gains and the equivalent `ω` (`√l₂` and `∛l₃`).
//! - Disk margins (balanced, σ = 0): `L(s) = Σ K_i / s^{n−i} · 1/(τ s + 1)` with τ the
//!   inversion filter plus the actuator lag; `α = 2 / max_ω |(1 − L)/(1 + L)|`, gain
//!   margin `(1 + α/2)/(1 − α/2)`, phase margin `2 atan(α/2)` (e.g. an integrator: ∞, 90°).
use crate::error::Result;
use crate::riccati::{kalman, lqr, Matrix};
use faer::Mat;

/// LQR weights and the loop lag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignWeights {
    /// Airspeed: weights of ∫e and e.
    pub airspeed_q: [f64; 2],
    /// Climb: weights of ∫e_h, e_h and e_ḣ.
    pub climb_q: [f64; 3],
    /// Lag between the commanded and the achieved acceleration \[s\].
    pub lag_s: f64,
}

impl Default for DesignWeights {
    fn default() -> Self {
        Self {
            airspeed_q: [0.01, 0.44],
            climb_q: [0.01, 1.6, 1.8],
            lag_s: 0.15,
        }
    }
}

/// Noise densities of the observer design.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverNoise {
    /// Pitot variance \[m²/s²\] and rate \[Hz\].
    pub pitot: [f64; 2],
    /// Barometer variance \[m²\] and rate \[Hz\].
    pub barometer: [f64; 2],
    /// Process noise on the airspeed (gusts) \[m²/s³\].
    pub airspeed_process_m2ps3: f64,
    /// Process noise on the vertical acceleration \[m²/s³\].
    pub climb_process_m2ps3: f64,
    /// Accelerometer bias random walk \[m²/s⁵\].
    pub bias_walk_m2ps5: f64,
}

impl Default for ObserverNoise {
    fn default() -> Self {
        Self {
            pitot: [33.2612, 100.0],
            barometer: [1.2015, 50.0],
            airspeed_process_m2ps3: 0.0045,
            climb_process_m2ps3: 0.02,
            bias_walk_m2ps5: 1.0e-4,
        }
    }
}

/// A balanced disk margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskMargin {
    /// α of the disk.
    pub alpha: f64,
    /// Gain margin \[dB\] (symmetric in dB up and down).
    pub gain_margin_db: f64,
    /// Phase margin \[deg\].
    pub phase_margin_deg: f64,
    /// Frequency of the worst point \[rad/s\].
    pub frequency_radps: f64,
}

/// The designed velocity level.
#[derive(Clone, Debug)]
pub struct VelocityDesign {
    /// `[k_V, k_iV]`.
    pub airspeed_gains: [f64; 2],
    /// `[ω, ζ, k_ih]`.
    pub climb_gains: [f64; 3],
    /// Disk margins of the airspeed and climb loops.
    pub margins: [DiskMargin; 2],
    /// Kalman gains of the airspeed observer `[l₁, l₂]`.
    pub airspeed_kalman: [f64; 2],
    /// Kalman gains of the climb observer `[l₁, l₂, l₃]`.
    pub climb_kalman: [f64; 3],
    /// Equivalent observer bandwidths \[rad/s\]: airspeed `√l₂`, climb `∛l₃`.
    pub observer_radps: [f64; 2],
}

fn chain(n: usize) -> (Matrix, Matrix) {
    let a = Mat::from_fn(n, n, |i, j| if j == i + 1 { 1.0 } else { 0.0 });
    let b = Mat::from_fn(n, 1, |i, _| if i == n - 1 { 1.0 } else { 0.0 });
    (a, b)
}

fn diag(v: &[f64]) -> Matrix {
    Mat::from_fn(v.len(), v.len(), |i, j| if i == j { v[i] } else { 0.0 })
}

/// The disk margin of `L(s) = Σ k_i / s^{n−i} / (τ s + 1)` (module header), over
/// 10⁻³ … 10³ rad/s.
pub fn chain_disk_margin(k: &[f64], lag_s: f64) -> DiskMargin {
    let n = k.len();
    let mut worst = (0.0_f64, 0.0_f64);
    let steps = 4000;
    for s in 0..=steps {
        let w = 10f64.powf(-3.0 + 6.0 * s as f64 / steps as f64);
        // Σ k_i (jω)^{−(n−i)}
        let (mut re, mut im) = (0.0, 0.0);
        for (i, ki) in k.iter().enumerate() {
            let p = (n - i) as i32;
            let mag = ki / w.powi(p);
            let ang = -(p as f64) * std::f64::consts::FRAC_PI_2;
            re += mag * ang.cos();
            im += mag * ang.sin();
        }
        // ÷ (1 + jωτ)
        let (dr, di) = (1.0, w * lag_s);
        let d2 = dr * dr + di * di;
        let (lr, li) = ((re * dr + im * di) / d2, (im * dr - re * di) / d2);
        let num = ((1.0 - lr).powi(2) + li * li).sqrt();
        let den = ((1.0 + lr).powi(2) + li * li).sqrt();
        let x = num / den;
        if x > worst.0 {
            worst = (x, w);
        }
    }
    let alpha = 2.0 / worst.0;
    let h = alpha / 2.0;
    DiskMargin {
        alpha,
        gain_margin_db: if h < 1.0 {
            20.0 * ((1.0 + h) / (1.0 - h)).log10()
        } else {
            f64::INFINITY
        },
        phase_margin_deg: 2.0 * h.atan().to_degrees(),
        frequency_radps: worst.1,
    }
}

/// Designs the velocity level (module header).
pub fn design(w: &DesignWeights, noise: &ObserverNoise) -> Result<VelocityDesign> {
    let one = diag(&[1.0]);
    let (a2, b2) = chain(2);
    let (k2, _) = lqr(&a2, &b2, &diag(&w.airspeed_q), &one)?;
    let (a3, b3) = chain(3);
    let (k3, _) = lqr(&a3, &b3, &diag(&w.climb_q), &one)?;
    let kv = [k2[(0, 0)], k2[(0, 1)]];
    let kh = [k3[(0, 0)], k3[(0, 1)], k3[(0, 2)]];
    let omega = kh[1].sqrt();
    let zeta = kh[2] / (2.0 * omega);

    // Observers.
    let av = crate::riccati::from_rows(&[&[0.0, -1.0], &[0.0, 0.0]]);
    let cv = crate::riccati::from_rows(&[&[1.0, 0.0]]);
    let (lv, _) = kalman(
        &av,
        &cv,
        &diag(&[noise.airspeed_process_m2ps3, noise.bias_walk_m2ps5]),
        &diag(&[noise.pitot[0] / noise.pitot[1]]),
    )?;
    let ah = crate::riccati::from_rows(&[&[0.0, 1.0, 0.0], &[0.0, 0.0, -1.0], &[0.0, 0.0, 0.0]]);
    let ch = crate::riccati::from_rows(&[&[1.0, 0.0, 0.0]]);
    let (lh, _) = kalman(
        &ah,
        &ch,
        &diag(&[1e-9, noise.climb_process_m2ps3, noise.bias_walk_m2ps5]),
        &diag(&[noise.barometer[0] / noise.barometer[1]]),
    )?;
    let airspeed_kalman = [lv[(0, 0)], -lv[(1, 0)]];
    let climb_kalman = [lh[(0, 0)], lh[(1, 0)], -lh[(2, 0)]];
    Ok(VelocityDesign {
        airspeed_gains: [kv[1], kv[0]],
        climb_gains: [omega, zeta, kh[0]],
        margins: [
            chain_disk_margin(&kv, w.lag_s),
            chain_disk_margin(&kh, w.lag_s),
        ],
        observer_radps: [
            airspeed_kalman[1].max(0.0).sqrt(),
            climb_kalman[2].max(0.0).cbrt(),
        ],
        airspeed_kalman,
        climb_kalman,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_integrator_has_the_disk_margins_of_an_integrator() {
        let m = chain_disk_margin(&[2.0], 0.0);
        assert!((m.phase_margin_deg - 90.0).abs() < 1e-6 && m.gain_margin_db.is_infinite());
    }

    #[test]
    fn the_disk_margin_of_a_lagged_integrator_matches_a_direct_evaluation() {
        // L = k / (s (τ s + 1)) evaluated directly on the same grid (the chain sum with
        // the lag divided out, written as one complex fraction).
        let (k, tau) = (2.0_f64, 0.3_f64);
        let mut worst = 0.0_f64;
        for s in 0..=4000 {
            let w = 10f64.powf(-3.0 + 6.0 * s as f64 / 4000.0);
            // L = k / (jω (1 + jωτ)) = k / (−ω²τ + jω)
            let (dr, di) = (-w * w * tau, w);
            let (lr, li) = (k * dr / (dr * dr + di * di), -k * di / (dr * dr + di * di));
            let x = ((1.0 - lr).hypot(li)) / ((1.0 + lr).hypot(li));
            worst = worst.max(x);
        }
        let m = chain_disk_margin(&[k], tau);
        assert!((m.alpha - 2.0 / worst).abs() < 1e-9);
        assert!(m.phase_margin_deg < 90.0 && m.phase_margin_deg > 30.0);
    }

    #[test]
    fn the_default_weights_give_the_shipped_airspeed_gains() {
        // Double-integrator closed form with q = (0.01, 0.44): k_iV = 0.1, k_V = 0.8.
        let d = design(&DesignWeights::default(), &ObserverNoise::default()).unwrap();
        assert!(
            (d.airspeed_gains[0] - 0.8).abs() < 1e-9 && (d.airspeed_gains[1] - 0.1).abs() < 1e-9
        );
    }
}
