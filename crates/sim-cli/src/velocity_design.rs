//! Design of the velocity level's gains (METHODS §3.5): LQR on the integrator chains the
//! exact linearization leaves, Kalman gains for the observers from the sensor noise, the
//! disk margins of each loop broken at the plant input, and loop-transfer recovery.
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
//! - Disk margins (balanced, σ = 0, [`crate::input_loop`]) at the plant input, the
//!   commanded acceleration, with the lag τ of the inversion filter plus the actuators
//!   between it and the achieved acceleration:
//!   - state feedback (LQR): `L(s) = Σ K_i / s^{n−i} · 1/(τ s + 1)`;
//!   - the loops flown: the level's complementary observers in the loop (pitot or
//!     barometer and the accelerometer, which measures the achieved acceleration). The
//!     estimation error obeys `ė = (A − L C) e` driven by noise and bias only, never by
//!     the command, so the loop at the plant input is the state-feedback loop for any
//!     observer gain: these margins are the LQR ones, computed here independently
//!     (state space of plant, lag and observer, [`flown_compensator`]);
//!   - model-based LQG and its recovery: observers driven by the commanded acceleration
//!     instead of the accelerometer (`x̂̇ = A x̂ + B u + L (y − C x̂)` on `V` and on
//!     `(h, ḣ)`, pitot or barometer only), Kalman gains for the process noise
//!     `(w + q) B Bᵀ` (Doyle–Stein: the noise densities above plus the recovery level q),
//!     `L(s) = K (sI − A + B K + L C)⁻¹ L · C (sI − A)⁻¹ B/(τ s + 1)`; as q grows the
//!     loop approaches the state-feedback loop. [`RECOVERY_LEVELS`] is the sequence
//!     reported, [`DesignWeights::recovery_q`] the level chosen.
use crate::error::Result;
pub use crate::input_loop::DiskMargin;
use crate::input_loop::{input_disk_margin, sweep_frequency, StateSpace, SWEEP_POINTS};
use crate::riccati::{from_rows, kalman, lqr, Matrix};
use faer::Mat;

/// Recovery levels `q` of the model-based LQG reported by the design \[m²/s³\] (process
/// noise density added on the acceleration): 0 is the Kalman filter of the noise alone.
pub const RECOVERY_LEVELS: [f64; 8] = [0.0, 0.01, 0.1, 1.0, 10.0, 100.0, 1000.0, 10000.0];

/// LQR weights and the loop lag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignWeights {
    /// Airspeed: weights of ∫e and e.
    pub airspeed_q: [f64; 2],
    /// Climb: weights of ∫e_h, e_h and e_ḣ.
    pub climb_q: [f64; 3],
    /// Lag between the commanded and the achieved acceleration \[s\].
    pub lag_s: f64,
    /// Recovery level q of the model-based LQG \[m²/s³\] (module header).
    pub recovery_q: f64,
}

impl Default for DesignWeights {
    fn default() -> Self {
        Self {
            airspeed_q: [0.01, 0.44],
            climb_q: [0.01, 1.6, 1.8],
            lag_s: 0.15,
            recovery_q: 100.0,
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

/// The model-based LQG at one recovery level (module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecoveryStep {
    /// Recovery level q \[m²/s³\].
    pub q_m2ps3: f64,
    /// Kalman gain of the model-based airspeed observer (on V̂) \[1/s\].
    pub airspeed_l: f64,
    /// Kalman gains of the model-based climb observer (on ĥ, v̂) \[1/s, 1/s²\].
    pub climb_l: [f64; 2],
    /// Disk margins of the airspeed and climb loops.
    pub margins: [DiskMargin; 2],
}

/// The designed velocity level.
#[derive(Clone, Debug)]
pub struct VelocityDesign {
    /// `[k_V, k_iV]`.
    pub airspeed_gains: [f64; 2],
    /// `[ω, ζ, k_ih]`.
    pub climb_gains: [f64; 3],
    /// Disk margins of the airspeed and climb state-feedback (LQR) loops.
    pub margins: [DiskMargin; 2],
    /// Disk margins of the loops flown: the level's observers with the designed
    /// bandwidths [`Self::observer_radps`] in the loop.
    pub flown_margins: [DiskMargin; 2],
    /// The model-based LQG at each of [`RECOVERY_LEVELS`].
    pub recovery: Vec<RecoveryStep>,
    /// The model-based LQG at the chosen recovery level.
    pub recovered: RecoveryStep,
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

/// The disk margin of `L(s) = Σ k_i / s^{n−i} / (τ s + 1)` (module header), on the
/// sweep of [`crate::input_loop`].
pub fn chain_disk_margin(k: &[f64], lag_s: f64) -> DiskMargin {
    let n = k.len();
    let mut worst = (0.0_f64, 0.0_f64);
    for s in 0..=SWEEP_POINTS {
        let w = sweep_frequency(s);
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
        let x = (1.0 - lr).hypot(li) / (1.0 + lr).hypot(li);
        if x > worst.0 {
            worst = (x, w);
        }
    }
    DiskMargin::from_alpha(2.0 / worst.0, worst.1)
}

/// The integrator chain of order `m` with its first state measured and, with
/// `accelerometer`, its input too (`y = [x₀; u]`).
fn chain_plant(m: usize, accelerometer: bool) -> StateSpace {
    let (a, b) = chain(m);
    let p = if accelerometer { 2 } else { 1 };
    let c = Mat::from_fn(p, m, |i, j| if i == 0 && j == 0 { 1.0 } else { 0.0 });
    let d = Mat::from_fn(p, 1, |i, _| if i == 1 { 1.0 } else { 0.0 });
    StateSpace { a, b, c, d }
}

/// The level's observer and law as a compensator (module header, `fbw::velocity_level`)
/// on a chain of order `m` (1 airspeed, 2 climb): inputs `(y₀, a_meas)`, states
/// `(x̂₀ … x̂_{m−1}, b̂, z = ∫x̂₀)`, `x̂̇_i = x̂_{i+1} + l_i e`, `x̂̇_{m−1} = a_meas − b̂ +
/// l_{m−1} e`, `b̂̇ = −l_m e` (`e = y₀ − x̂₀`), output `K · (z, x̂)` (`u = −K (z, x̂)`);
/// `k = [k_int, k₀ … k_{m−1}]`, `l = [l₀ … l_m]`.
pub fn flown_compensator(k: &[f64], l: &[f64]) -> StateSpace {
    let m = k.len() - 1;
    let n = m + 2;
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b = Mat::<f64>::zeros(n, 2);
    for i in 0..m {
        a[(i, 0)] -= l[i];
        b[(i, 0)] = l[i];
        if i + 1 < m {
            a[(i, i + 1)] = 1.0;
        } else {
            a[(i, m)] = -1.0;
            b[(i, 1)] = 1.0;
        }
    }
    a[(m, 0)] = l[m];
    b[(m, 0)] = -l[m];
    a[(m + 1, 0)] = 1.0;
    let c = Mat::from_fn(1, n, |_, j| match j {
        j if j < m => k[j + 1],
        j if j == m => 0.0,
        _ => k[0],
    });
    StateSpace::new(a, b, c)
}

/// The model-based LQG compensator (module header) of the chain of order `m` with the
/// regulator `k = [k_int, k₀ …]` on `(z, x)` and the observer gains `l` on `x`: the
/// observer-based compensator of the augmented chain `(z, x)`, `z` uncorrected.
pub fn model_based_compensator(k: &[f64], l: &[f64]) -> StateSpace {
    let m = k.len() - 1;
    let (a, b) = chain(m + 1);
    let c = Mat::from_fn(1, m + 1, |_, j| if j == 1 { 1.0 } else { 0.0 });
    let model = StateSpace::new(a, b, c);
    let kk = Mat::from_fn(1, m + 1, |_, j| k[j]);
    let ll = Mat::from_fn(m + 1, 1, |i, _| if i == 0 { 0.0 } else { l[i - 1] });
    StateSpace::observer_compensator(&model, &kk, &ll)
}

/// The model-based observers' Kalman gains and the LQG margins at recovery level `q`
/// (module header), for the regulators `kv = [k_iV, k_V]` and `kh = [k_ih, ω², 2ζω]`.
pub fn model_based_lqg(
    q: f64,
    kv: &[f64],
    kh: &[f64],
    lag_s: f64,
    noise: &ObserverNoise,
) -> Result<RecoveryStep> {
    let (a1, b1) = chain(1);
    let c1 = from_rows(&[&[1.0]]);
    let (lv, _) = kalman(
        &a1,
        &c1,
        &(&b1 * b1.transpose() * (noise.airspeed_process_m2ps3 + q)),
        &diag(&[noise.pitot[0] / noise.pitot[1]]),
    )?;
    let (a2, b2) = chain(2);
    let c2 = from_rows(&[&[1.0, 0.0]]);
    let (lh, _) = kalman(
        &a2,
        &c2,
        &(&b2 * b2.transpose() * (noise.climb_process_m2ps3 + q)),
        &diag(&[noise.barometer[0] / noise.barometer[1]]),
    )?;
    let airspeed_l = lv[(0, 0)];
    let climb_l = [lh[(0, 0)], lh[(1, 0)]];
    let margins = [
        input_disk_margin(
            &chain_plant(1, false).with_input_lag(lag_s),
            &model_based_compensator(kv, &[airspeed_l]),
        )?,
        input_disk_margin(
            &chain_plant(2, false).with_input_lag(lag_s),
            &model_based_compensator(kh, &climb_l),
        )?,
    ];
    Ok(RecoveryStep {
        q_m2ps3: q,
        airspeed_l,
        climb_l,
        margins,
    })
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
    let av = from_rows(&[&[0.0, -1.0], &[0.0, 0.0]]);
    let cv = from_rows(&[&[1.0, 0.0]]);
    let (lv, _) = kalman(
        &av,
        &cv,
        &diag(&[noise.airspeed_process_m2ps3, noise.bias_walk_m2ps5]),
        &diag(&[noise.pitot[0] / noise.pitot[1]]),
    )?;
    let ah = from_rows(&[&[0.0, 1.0, 0.0], &[0.0, 0.0, -1.0], &[0.0, 0.0, 0.0]]);
    let ch = from_rows(&[&[1.0, 0.0, 0.0]]);
    let (lh, _) = kalman(
        &ah,
        &ch,
        &diag(&[1e-9, noise.climb_process_m2ps3, noise.bias_walk_m2ps5]),
        &diag(&[noise.barometer[0] / noise.barometer[1]]),
    )?;
    let airspeed_kalman = [lv[(0, 0)], -lv[(1, 0)]];
    let climb_kalman = [lh[(0, 0)], lh[(1, 0)], -lh[(2, 0)]];
    let observer_radps = [
        airspeed_kalman[1].max(0.0).sqrt(),
        climb_kalman[2].max(0.0).cbrt(),
    ];

    // The loops flown: the level's observer shapes with the designed bandwidths.
    let (wv, wh) = (observer_radps[0], observer_radps[1]);
    let flown_margins = [
        input_disk_margin(
            &chain_plant(1, true).with_input_lag(w.lag_s),
            &flown_compensator(&kv, &[std::f64::consts::SQRT_2 * wv, wv * wv]),
        )?,
        input_disk_margin(
            &chain_plant(2, true).with_input_lag(w.lag_s),
            &flown_compensator(&kh, &[3.0 * wh, 3.0 * wh * wh, wh * wh * wh]),
        )?,
    ];

    // Model-based LQG and its recovery.
    let recovery = RECOVERY_LEVELS
        .iter()
        .map(|&q| model_based_lqg(q, &kv, &kh, w.lag_s, noise))
        .collect::<Result<Vec<_>>>()?;
    let recovered = model_based_lqg(w.recovery_q, &kv, &kh, w.lag_s, noise)?;

    Ok(VelocityDesign {
        airspeed_gains: [kv[1], kv[0]],
        climb_gains: [omega, zeta, kh[0]],
        margins: [
            chain_disk_margin(&kv, w.lag_s),
            chain_disk_margin(&kh, w.lag_s),
        ],
        flown_margins,
        recovery,
        recovered,
        observer_radps,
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
