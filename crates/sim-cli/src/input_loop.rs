//! The loop broken at a single plant input of an output-feedback compensator, by
//! frequency sweep, and its balanced disk margin (METHODS §3.5: LQG and loop-transfer
//! recovery).
//!
//! - Frequency response of `ẋ = A x + B u`, `y = C x + D u`:
//!   `G(jω) = C (jωI − A)⁻¹ B + D`, with `(jωI − A)(X_r + j X_i) = B` solved as the real
//!   system `[[−A, −ωI], [ωI, −A]] [X_r; X_i] = [B; 0]`.
//! - The loop at the plant input with `u = −K_c(s) y` (negative feedback, the compensator
//!   strictly proper): `L(jω) = K_c(jω) G(jω)`.
//! - The observer-based (LQG) compensator of a model `(A, B, C)` with the regulator
//!   `u = −K x̂` and the observer `x̂̇ = A x̂ + B u + L (y − C x̂)`: `A_c = A − B K − L C`,
//!   `B_c = L`, `C_c = K`, so `L(s) = K (sI − A + B K + L C)⁻¹ L · G(s)`.
//! - Balanced disk margin (skew σ = 0): `α = 2 / max_ω |(1 − L)/(1 + L)|`, gain margin
//!   `(1 + α/2)/(1 − α/2)` (the same factor down), phase margin `2 atan(α/2)`; the sweep
//!   covers 10⁻³ … 10³ rad/s on a log grid. A margin is only given for a loop whose
//!   closed loop (plant and compensator) is stable.
//! - Loop-transfer recovery at the plant input (Doyle and Stein 1979): the observer is a
//!   Kalman filter designed with the process noise `W + q B Bᵀ`; for a minimum-phase
//!   model `C (sI − A)⁻¹ B`, `K_c(s) C (sI − A)⁻¹ B → K (sI − A)⁻¹ B` pointwise as
//!   `q → ∞`: the loop recovers the state-feedback loop.
use crate::error::{Error, Result};
use crate::riccati::Matrix;
use faer::linalg::solvers::Solve;
use faer::Mat;

/// Points of the frequency sweep.
pub const SWEEP_POINTS: usize = 4000;
/// Lowest and highest frequency of the sweep \[rad/s\].
pub const SWEEP_RADPS: [f64; 2] = [1e-3, 1e3];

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

impl DiskMargin {
    /// The margin of a disk of size `alpha`, worst at `frequency_radps`.
    pub fn from_alpha(alpha: f64, frequency_radps: f64) -> Self {
        let h = alpha / 2.0;
        Self {
            alpha,
            gain_margin_db: if h < 1.0 {
                20.0 * ((1.0 + h) / (1.0 - h)).log10()
            } else {
                f64::INFINITY
            },
            phase_margin_deg: 2.0 * h.atan().to_degrees(),
            frequency_radps,
        }
    }
}

/// The frequency `k` of the sweep \[rad/s\].
pub fn sweep_frequency(k: usize) -> f64 {
    let [lo, hi] = SWEEP_RADPS;
    let t = k as f64 / SWEEP_POINTS as f64;
    10f64.powf(lo.log10() + (hi.log10() - lo.log10()) * t)
}

/// The disk margin (module header) of a loop given as `ω ↦ (Re L, Im L)`.
pub fn disk_margin(mut loop_at: impl FnMut(f64) -> Result<(f64, f64)>) -> Result<DiskMargin> {
    let mut worst = (0.0_f64, SWEEP_RADPS[0]);
    for k in 0..=SWEEP_POINTS {
        let w = sweep_frequency(k);
        let (lr, li) = loop_at(w)?;
        let x = (1.0 - lr).hypot(li) / (1.0 + lr).hypot(li);
        if !x.is_finite() {
            return Err(Error::Run(format!(
                "disk margin: the loop passes through −1 at {w:.4} rad/s"
            )));
        }
        if x > worst.0 {
            worst = (x, w);
        }
    }
    Ok(DiskMargin::from_alpha(2.0 / worst.0, worst.1))
}

/// A linear system `ẋ = A x + B u`, `y = C x + D u`.
#[derive(Clone, Debug)]
pub struct StateSpace {
    /// A (n × n).
    pub a: Matrix,
    /// B (n × m).
    pub b: Matrix,
    /// C (p × n).
    pub c: Matrix,
    /// D (p × m).
    pub d: Matrix,
}

impl StateSpace {
    /// A system without feed-through (D = 0).
    pub fn new(a: Matrix, b: Matrix, c: Matrix) -> Self {
        let d = Mat::zeros(c.nrows(), b.ncols());
        Self { a, b, c, d }
    }

    /// The observer-based compensator of `model` (module header): `A − B K − L C`, `L`,
    /// `K`.
    pub fn observer_compensator(model: &StateSpace, k: &Matrix, l: &Matrix) -> Self {
        let a = &model.a - &model.b * k - l * &model.c;
        Self::new(a, l.clone(), k.clone())
    }

    /// `self` preceded by the first-order lag `1/(τ s + 1)` on its (single) input: the
    /// lag's output becomes the last state (`τ = 0`: `self` unchanged).
    pub fn with_input_lag(&self, lag_s: f64) -> Self {
        if lag_s <= 0.0 {
            return self.clone();
        }
        let n = self.a.nrows();
        let a = Mat::from_fn(n + 1, n + 1, |i, j| match (i < n, j < n) {
            (true, true) => self.a[(i, j)],
            (true, false) => self.b[(i, 0)],
            (false, true) => 0.0,
            (false, false) => -1.0 / lag_s,
        });
        let b = Mat::from_fn(n + 1, 1, |i, _| if i == n { 1.0 / lag_s } else { 0.0 });
        let c = Mat::from_fn(self.c.nrows(), n + 1, |i, j| {
            if j < n {
                self.c[(i, j)]
            } else {
                self.d[(i, 0)]
            }
        });
        Self::new(a, b, c)
    }

    /// `G(jω)` as its real and imaginary parts (module header).
    pub fn response(&self, w_radps: f64) -> Result<(Matrix, Matrix)> {
        let n = self.a.nrows();
        let m = self.b.ncols();
        let big = Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| {
            let (ib, jb) = (i < n, j < n);
            let (ii, jj) = (i % n, j % n);
            let eye = if ii == jj { w_radps } else { 0.0 };
            match (ib, jb) {
                (true, true) | (false, false) => -self.a[(ii, jj)],
                (true, false) => -eye,
                (false, true) => eye,
            }
        });
        let rhs = Mat::<f64>::from_fn(2 * n, m, |i, j| if i < n { self.b[(i, j)] } else { 0.0 });
        let x = big.partial_piv_lu().solve(&rhs);
        let xr = Mat::<f64>::from_fn(n, m, |i, j| x[(i, j)]);
        let xi = Mat::<f64>::from_fn(n, m, |i, j| x[(i + n, j)]);
        let re = &self.c * &xr + &self.d;
        let im = &self.c * &xi;
        let ok = |m: &Matrix| (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()));
        if ok(&re) && ok(&im) {
            Ok((re, im))
        } else {
            Err(Error::Run(format!(
                "frequency response: jω = {w_radps:.4}j is an eigenvalue of A"
            )))
        }
    }
}

fn shapes(plant: &StateSpace, compensator: &StateSpace) -> Result<()> {
    let p = plant.c.nrows();
    if plant.b.ncols() != 1
        || compensator.c.nrows() != 1
        || compensator.b.ncols() != p
        || (0..compensator.d.ncols()).any(|j| compensator.d[(0, j)] != 0.0)
    {
        return Err(Error::Run(
            "input loop: the plant needs one input, the compensator as many inputs as the \
             plant has outputs, one output and no feed-through"
                .into(),
        ));
    }
    Ok(())
}

/// `L(jω) = K_c(jω) G(jω)` (module header) as (Re, Im).
pub fn input_loop(
    plant: &StateSpace,
    compensator: &StateSpace,
    w_radps: f64,
) -> Result<(f64, f64)> {
    shapes(plant, compensator)?;
    let (gr, gi) = plant.response(w_radps)?;
    let (kr, ki) = compensator.response(w_radps)?;
    let re = &kr * &gr - &ki * &gi;
    let im = &kr * &gi + &ki * &gr;
    Ok((re[(0, 0)], im[(0, 0)]))
}

/// The closed loop's state matrix, plant states first:
/// `[[A_p, −B_p C_c], [B_c C_p, A_c − B_c D_p C_c]]`.
pub fn closed_loop(plant: &StateSpace, compensator: &StateSpace) -> Result<Matrix> {
    shapes(plant, compensator)?;
    let (np, nc) = (plant.a.nrows(), compensator.a.nrows());
    let bpcc = &plant.b * &compensator.c;
    let bccp = &compensator.b * &plant.c;
    let acc = &compensator.a - &compensator.b * &plant.d * &compensator.c;
    Ok(Mat::from_fn(np + nc, np + nc, |i, j| {
        match (i < np, j < np) {
            (true, true) => plant.a[(i, j)],
            (true, false) => -bpcc[(i, j - np)],
            (false, true) => bccp[(i - np, j)],
            (false, false) => acc[(i - np, j - np)],
        }
    }))
}

/// The largest real part of the closed loop's eigenvalues \[1/s\].
pub fn closed_loop_abscissa(plant: &StateSpace, compensator: &StateSpace) -> Result<f64> {
    let m = closed_loop(plant, compensator)?;
    let e = m
        .eigenvalues()
        .map_err(|e| Error::Run(format!("input loop: closed-loop eigenvalues: {e:?}")))?;
    Ok(e.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max))
}

/// The disk margin of the loop at the plant input (module header); an error when the
/// closed loop is not stable.
pub fn input_disk_margin(plant: &StateSpace, compensator: &StateSpace) -> Result<DiskMargin> {
    let abscissa = closed_loop_abscissa(plant, compensator)?;
    if abscissa.is_nan() || abscissa >= 0.0 {
        return Err(Error::Run(format!(
            "input loop: the closed loop is not stable (largest eigenvalue real part \
             {abscissa:.3e} 1/s): no margin"
        )));
    }
    disk_margin(|w| input_loop(plant, compensator, w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::riccati::from_rows;

    fn integrator() -> StateSpace {
        StateSpace::new(
            from_rows(&[&[0.0]]),
            from_rows(&[&[1.0]]),
            from_rows(&[&[1.0]]),
        )
    }

    #[test]
    fn the_response_of_a_lagged_integrator_is_its_transfer_function() {
        // 1/(s (τ s + 1)) at s = jω: 1/(−τω² + jω).
        let tau = 0.3;
        let g = integrator().with_input_lag(tau);
        for w in [0.01, 0.7, 3.0, 50.0] {
            let (re, im) = g.response(w).unwrap();
            let (dr, di) = (-tau * w * w, w);
            let d2 = dr * dr + di * di;
            assert!((re[(0, 0)] - dr / d2).abs() < 1e-12 * (1.0 / d2.sqrt()));
            assert!((im[(0, 0)] + di / d2).abs() < 1e-12 * (1.0 / d2.sqrt()));
        }
    }

    /// The first-order LQG by hand: plant 1/s, regulator k, observer l; the compensator
    /// `k l / (s + k + l)`, so `L = b / (s (s + a))`, `a = k + l`, `b = k l`, and
    /// `|(1 − L)/(1 + L)|² = 1 + 4 b x / (x² + (a² − 2b) x + b²)` (x = ω²), largest at
    /// `x = b` where it is `1 + 4 b / a²`: `α = 2 a / √(a² + 4 b)` at `ω = √(k l)`.
    fn first_order_alpha(k: f64, l: f64) -> f64 {
        let (a, b) = (k + l, k * l);
        2.0 * a / (a * a + 4.0 * b).sqrt()
    }

    fn first_order_margin(k: f64, l: f64) -> DiskMargin {
        let plant = integrator();
        let c = StateSpace::observer_compensator(&plant, &from_rows(&[&[k]]), &from_rows(&[&[l]]));
        input_disk_margin(&plant, &c).unwrap()
    }

    #[test]
    fn the_first_order_lqg_margin_matches_its_closed_form() {
        for (k, l) in [(1.0, 1.0), (0.8, 0.12), (2.0, 30.0), (0.5, 4.0)] {
            let m = first_order_margin(k, l);
            let alpha = first_order_alpha(k, l);
            assert!(
                (m.alpha - alpha).abs() < 1e-5 * alpha,
                "{k} {l}: {m:?} vs {alpha}"
            );
            let w = (k * l).sqrt();
            assert!((m.frequency_radps / w - 1.0).abs() < 0.005, "{m:?} vs {w}");
        }
        // k = l: α = √2, ±15.3 dB, ±70.5°.
        let m = first_order_margin(1.0, 1.0);
        assert!((m.phase_margin_deg - 2.0 * (0.5_f64.sqrt()).atan().to_degrees()).abs() < 1e-3);
    }

    #[test]
    fn first_order_recovery_is_monotone_only_once_the_observer_outruns_the_regulator() {
        // The closed form is smallest at l = k: raising l recovers the state-feedback
        // margin (α → 2) from there on, and loses margin below it.
        let k = 1.0;
        let ls = [0.05, 0.2, 0.5, 1.0, 2.0, 5.0, 20.0, 100.0, 1000.0];
        let a: Vec<f64> = ls.iter().map(|&l| first_order_margin(k, l).alpha).collect();
        for i in 1..ls.len() {
            if ls[i] <= k {
                assert!(a[i] < a[i - 1], "{ls:?} {a:?}");
            } else {
                assert!(a[i] > a[i - 1], "{ls:?} {a:?}");
            }
        }
        assert!((a[ls.len() - 1] - 2.0).abs() < 0.01, "{a:?}");
    }

    #[test]
    fn an_unstable_closed_loop_has_no_margin() {
        // Positive feedback around the integrator.
        let plant = integrator();
        let c =
            StateSpace::observer_compensator(&plant, &from_rows(&[&[-1.0]]), &from_rows(&[&[1.0]]));
        let e = input_disk_margin(&plant, &c).unwrap_err().to_string();
        assert!(e.contains("not stable"), "{e}");
    }

    #[test]
    fn a_disk_of_two_is_an_infinite_gain_margin_and_ninety_degrees() {
        let m = DiskMargin::from_alpha(2.0, 1.0);
        assert!(m.gain_margin_db.is_infinite() && (m.phase_margin_deg - 90.0).abs() < 1e-12);
        // α = 1: (1.5/0.5) = 3 → 9.54 dB, 2 atan(0.5) = 53.13°.
        let m = DiskMargin::from_alpha(1.0, 1.0);
        assert!((m.gain_margin_db - 20.0 * 3f64.log10()).abs() < 1e-12);
        assert!((m.phase_margin_deg - 53.130_102_354).abs() < 1e-6);
    }
}
