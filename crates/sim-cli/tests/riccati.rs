//! The Riccati solvers against closed forms (scalar CARE and DARE, the double-integrator
//! LQR), residual and stability tests on random stabilizable systems, and the
//! LQR/Kalman duality.
use faer::Mat;
use sim_cli::riccati::{care, dare, dkalman, dlqr, from_rows, kalman, lqr, Matrix};

/// A small deterministic generator (xorshift64*), uniform in [-1, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn matrix(&mut self, n: usize, m: usize) -> Matrix {
        Mat::from_fn(n, m, |_, _| self.next())
    }
    /// A symmetric positive-definite matrix `M Mᵀ + ε I`.
    fn spd(&mut self, n: usize, eps: f64) -> Matrix {
        let m = self.matrix(n, n);
        &m * m.transpose() + Mat::<f64>::identity(n, n) * eps
    }
}

fn max_abs(m: &Matrix) -> f64 {
    let mut x = 0.0_f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            x = x.max(m[(i, j)].abs());
        }
    }
    x
}

/// Eigenvalues of a real square matrix as (re, im).
fn eigenvalues(m: &Matrix) -> Vec<(f64, f64)> {
    let e = m.eigenvalues().unwrap();
    e.iter().map(|z| (z.re, z.im)).collect()
}

#[test]
fn scalar_care_and_dare_match_their_closed_forms() {
    for &(a, b, q, r) in &[
        (1.0_f64, 1.0, 1.0, 1.0),
        (-2.0, 0.5, 3.0, 0.2),
        (0.3, 2.0, 0.01, 5.0),
    ] {
        // 2 a p − p² b²/r + q = 0, p > 0.
        let p = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
        let s = care(
            &from_rows(&[&[a]]),
            &from_rows(&[&[b]]),
            &from_rows(&[&[q]]),
            &from_rows(&[&[r]]),
        )
        .unwrap();
        assert!(
            (s.p[(0, 0)] - p).abs() < 1e-10 * p,
            "care {} vs {p}",
            s.p[(0, 0)]
        );
        // b² x² + (r − a² r − q b²) x − q r = 0, x > 0.
        let c1 = r - a * a * r - q * b * b;
        let x = (-c1 + (c1 * c1 + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b);
        let d = dare(
            &from_rows(&[&[a]]),
            &from_rows(&[&[b]]),
            &from_rows(&[&[q]]),
            &from_rows(&[&[r]]),
        )
        .unwrap();
        assert!(
            (d.p[(0, 0)] - x).abs() < 1e-10 * x,
            "dare {} vs {x}",
            d.p[(0, 0)]
        );
    }
}

#[test]
fn the_double_integrator_lqr_matches_its_closed_form() {
    // ẍ = u, Q = diag(q1, q2), R = r: K = [√(q1/r), √(q2/r + 2√(q1/r))].
    for &(q1, q2, r) in &[(1.0_f64, 0.0, 1.0), (0.01, 0.44, 1.0), (4.0, 1.0, 0.5)] {
        let a = from_rows(&[&[0.0, 1.0], &[0.0, 0.0]]);
        let b = from_rows(&[&[0.0], &[1.0]]);
        let (k, _) = lqr(
            &a,
            &b,
            &from_rows(&[&[q1, 0.0], &[0.0, q2]]),
            &from_rows(&[&[r]]),
        )
        .unwrap();
        let k0 = (q1 / r).sqrt();
        let k1 = (q2 / r + 2.0 * k0).sqrt();
        assert!(
            (k[(0, 0)] - k0).abs() < 1e-9 && (k[(0, 1)] - k1).abs() < 1e-9,
            "{k:?}"
        );
    }
}

#[test]
fn random_systems_give_small_residuals_and_stable_closed_loops() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for case in 0..40 {
        let n = 1 + case % 6;
        let m = 1 + case % 3;
        let a = rng.matrix(n, n) * 2.0;
        let b = rng.matrix(n, m);
        let q = rng.spd(n, 0.1);
        let r = rng.spd(m, 0.1);
        let (k, s) = lqr(&a, &b, &q, &r).unwrap();
        assert!(
            s.relative_residual < 1e-9,
            "case {case}: CARE residual {}",
            s.relative_residual
        );
        // The residuals recomputed here from P and K alone: AᵀP + PA − PBK + Q = 0 and
        // RK = BᵀP (so K = R⁻¹BᵀP), relative to the size of the terms.
        let p = &s.p;
        let at_p = a.transpose() * p;
        let scale = max_abs(&at_p).max(max_abs(&q)).max(max_abs(p));
        let care_res = &at_p + p * &a - p * &b * &k + &q;
        assert!(
            max_abs(&care_res) < 1e-9 * scale,
            "case {case}: recomputed CARE residual {}",
            max_abs(&care_res) / scale
        );
        let bt_p = b.transpose() * p;
        assert!(
            max_abs(&(&r * &k - &bt_p)) < 1e-9 * max_abs(&bt_p).max(1.0),
            "case {case}: RK ≠ BᵀP"
        );
        for (re, _) in eigenvalues(&(&a - &b * &k)) {
            assert!(re < 0.0, "case {case}: closed loop not stable ({re})");
        }
        let ad = rng.matrix(n, n) * 1.2;
        let (kd, sd) = dlqr(&ad, &b, &q, &r).unwrap();
        assert!(
            sd.relative_residual < 1e-9,
            "case {case}: DARE residual {}",
            sd.relative_residual
        );
        // Recomputed: AᵀPA − AᵀPB K + Q − P = 0 and (R + BᵀPB) K = BᵀPA.
        let pd = &sd.p;
        let at_pa = ad.transpose() * pd * &ad;
        let scale = max_abs(&at_pa).max(max_abs(&q)).max(max_abs(pd));
        let dare_res = &at_pa - ad.transpose() * pd * &b * &kd + &q - pd;
        assert!(
            max_abs(&dare_res) < 1e-9 * scale,
            "case {case}: recomputed DARE residual {}",
            max_abs(&dare_res) / scale
        );
        let bt_pa = b.transpose() * pd * &ad;
        let gain_res = (&r + b.transpose() * pd * &b) * &kd - &bt_pa;
        assert!(
            max_abs(&gain_res) < 1e-9 * max_abs(&bt_pa).max(1.0),
            "case {case}: (R + BᵀPB) K ≠ BᵀPA"
        );
        for (re, im) in eigenvalues(&(&ad - &b * &kd)) {
            assert!(
                (re * re + im * im).sqrt() < 1.0,
                "case {case}: discrete loop not stable"
            );
        }
    }
}

#[test]
fn kalman_gains_are_the_duals_of_lqr_gains() {
    let mut rng = Rng(7);
    for case in 0..10 {
        let n = 2 + case % 3;
        let a = rng.matrix(n, n);
        let c = rng.matrix(1, n);
        let w = rng.spd(n, 0.1);
        let v = from_rows(&[&[0.5]]);
        let (l, _) = kalman(&a, &c, &w, &v).unwrap();
        let (k, _) = lqr(&a.transpose().to_owned(), &c.transpose().to_owned(), &w, &v).unwrap();
        assert!(max_abs(&(&l - k.transpose())) < 1e-9, "case {case}");
        for (re, _) in eigenvalues(&(&a - &l * &c)) {
            assert!(re < 0.0, "case {case}: observer not stable");
        }
        let ad = rng.matrix(n, n);
        let (ld, sd) = dkalman(&ad, &c, &w, &v).unwrap();
        // The predictor gain from the a-priori covariance: L = A P Cᵀ (C P Cᵀ + V)⁻¹.
        let pc = &sd.p * c.transpose();
        let s = (&c * &pc)[(0, 0)] + v[(0, 0)];
        assert!(
            max_abs(&(&ld - &ad * &pc * (1.0 / s))) < 1e-9,
            "case {case}"
        );
        for (re, im) in eigenvalues(&(&ad - &ld * &c)) {
            assert!(
                (re * re + im * im).sqrt() < 1.0,
                "case {case}: discrete observer"
            );
        }
    }
}

#[test]
fn an_unstabilizable_system_is_an_error() {
    // An unstable mode the input cannot reach.
    let a = from_rows(&[&[1.0, 0.0], &[0.0, -1.0]]);
    let b = from_rows(&[&[0.0], &[1.0]]);
    let q = from_rows(&[&[1.0, 0.0], &[0.0, 1.0]]);
    let r = from_rows(&[&[1.0]]);
    let e = care(&a, &b, &q, &r).unwrap_err().to_string();
    assert!(e.contains("Riccati"), "{e}");
    assert!(dare(&from_rows(&[&[2.0, 0.0], &[0.0, 0.5]]), &b, &q, &r).is_err());
    // Mismatched shapes.
    assert!(care(&a, &from_rows(&[&[1.0]]), &q, &r).is_err());
}

#[test]
fn a_non_stabilizing_solution_is_an_error() {
    // x⁺ = 2 x + u, Q = 0: P = 0 solves the DARE (doubling from H₀ = Q = 0 stays there)
    // but leaves the closed loop at 2; the stabilizing P = 3 needs (Q, A) detectable.
    let one = from_rows(&[&[1.0]]);
    let e = dare(&from_rows(&[&[2.0]]), &one, &from_rows(&[&[0.0]]), &one)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not stabilizing"), "{e}");
    // The continuous counterpart (ẋ = x + u, Q = 0) is found: P = 2 (K = 2, A − B K = −1).
    let s = care(&one, &one, &from_rows(&[&[0.0]]), &one).unwrap();
    assert!((s.p[(0, 0)] - 2.0).abs() < 1e-9, "{:?}", s.p);
}
