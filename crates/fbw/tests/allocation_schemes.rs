//! The simple allocation schemes of METHODS §3.1–3.2: surface inversion with the
//! pitot-noise correction and fade, C_prop and its minimum-norm inverse, the quadratic
//! correction and n_min fade, and the sequential surfaces-first scheme.
//!
//! The schemes run in the crate's [`Real`]; the references are formed in `f64` from the
//! values the schemes were given (vectors and matrices cast to `f64`), and the outputs
//! compared as `f64`.
#![allow(clippy::useless_conversion)] // `f64::from(Real)` converts in the f32 build
mod common;

use common::Rng;
use fbw::allocation::{
    fade_below_minimum_speed, minimum_norm_allocation, minimum_speed_for_error,
    minimum_surface_airspeed_mps, pitot_gain_error_statistics, quadratic_correction,
    sequential_allocation, EnginePoint, PropellerJacobian, SurfaceInversion,
};
use fbw::math::consts::FRAC_PI_2;
use fbw::{FbwError, Real};
use nalgebra::{SMatrix, SVector, Vector3};

const PITOT_VARIANCE_M2PS2: Real = 33.2612; // [B §6.6]

// Bounds of the checks where the f32 build needs looser ones.
#[cfg(not(feature = "f32"))]
mod bound {
    use fbw::Real;
    pub const SOLVES_B_4_5: f64 = 1e-12;
    pub const SURFACE_EFFECTIVENESS: f64 = 1e-12;
    pub const SURFACE_DEFLECTION: f64 = 1e-15;
    pub const SURFACE_MOMENT: f64 = 1e-12;
    pub const THRESHOLD_AIRSPEED: f64 = 1e-15;
    pub const ENGINE_POINT: f64 = 1e-12;
    pub const DIFFERENCE_STEP: Real = 1e-6;
    pub const DIFFERENCE_MATCH: f64 = 1e-6;
    pub const MEETS_THE_REQUEST: f64 = 1e-10;
    pub const IN_THE_ROW_SPACE: f64 = 1e-9;
    pub const CORRECTED_STEP: f64 = 1e-9;
    pub const STOPPED_ROTOR: f64 = 1e-12;
    pub const OVERSHOOT_AT_N_MIN: f64 = 1e-12;
    pub const SEQUENTIAL: f64 = 1e-9;
    pub const UNACHIEVED_OF_HUGE: f64 = 1e-9;
}
#[cfg(feature = "f32")]
mod bound {
    // Single-precision rounding (ε = 1.2e-7) throughout; the worst error seen in brackets.
    use fbw::Real;
    /// v rounded to f32 in [B 4.5] (6.5e-8).
    pub const SOLVES_B_4_5: f64 = 5e-7;
    /// Relative (5.6e-8).
    pub const SURFACE_EFFECTIVENESS: f64 = 5e-7;
    /// rad, on 0.02 rad (1.0e-9).
    pub const SURFACE_DEFLECTION: f64 = 1e-8;
    /// N·m, on up to 69 N·m (7.6e-7).
    pub const SURFACE_MOMENT: f64 = 5e-6;
    /// m/s, on 6.3 m/s (1.7e-7).
    pub const THRESHOLD_AIRSPEED: f64 = 1e-6;
    /// N and N·m, on 25 N (1.1e-6).
    pub const ENGINE_POINT: f64 = 1e-5;
    /// 1e-6 is below the ulp of 60 rev/s in f32: a power of two (the steps exact in f32)
    /// large enough against the rounding of the model's values.
    pub const DIFFERENCE_STEP: Real = 1.0 / 128.0;
    /// Relative beyond 1: the model's f32 rounding over the step 2h (4.3e-5).
    pub const DIFFERENCE_MATCH: f64 = 2e-4;
    /// Relative: the Cholesky factor of C Cᵀ in f32 (the Gram matrix squares C's
    /// condition number) (1.3e-5).
    pub const MEETS_THE_REQUEST: f64 = 1e-4;
    /// The cosine of x and a null-space direction (8.1e-8).
    pub const IN_THE_ROW_SPACE: f64 = 1e-6;
    /// Relative: `dn = √(n² + M/c) − n` cancels, one ulp of n against a small dn
    /// (1.8e-5, a 0.94 N·m request at 87 rev/s).
    pub const CORRECTED_STEP: f64 = 1e-4;
    /// rev/s, on 40 rev/s (1.5e-6).
    pub const STOPPED_ROTOR: f64 = 1e-5;
    /// n_min rounded to f32 (5.7e-9).
    pub const OVERSHOOT_AT_N_MIN: f64 = 1e-7;
    /// N·m and rev/s of the sequential scheme (4.1e-6).
    pub const SEQUENTIAL: f64 = 2e-5;
    /// N·m, on a request of 1.4e4 N·m (1.8e-4; an ulp of 1e4 is 9.8e-4 in f32).
    pub const UNACHIEVED_OF_HUGE: f64 = 2e-3;
}
use bound::*;

#[test]
fn minimum_surface_airspeed_reproduces_the_thesis() {
    // [B §6.6]: with the raw pitot, n_σ = 3 and E_max = 2, surfaces are unusable below
    // 34.8 m/s.
    let v = f64::from(minimum_surface_airspeed_mps(PITOT_VARIANCE_M2PS2, 3.0, 2.0).unwrap());
    println!("minimum surface airspeed, raw pitot: {v:.2} m/s");
    assert!((v - 34.8).abs() < 0.05, "{v}");
    // It solves [B 4.5].
    let r = f64::from(PITOT_VARIANCE_M2PS2);
    let residual = (3.0 * (2.0 * r * (2.0 * v * v + r)).sqrt() / (v * v) - 1.0).abs();
    assert!(residual < SOLVES_B_4_5, "{residual}");
    // Filtered to R ≈ 0.48 (moving average of 71): a few m/s.
    let filtered = minimum_surface_airspeed_mps(0.48, 3.0, 2.0).unwrap();
    assert!(filtered < 5.0);
    assert!(minimum_surface_airspeed_mps(PITOT_VARIANCE_M2PS2, 3.0, 1.0).is_err());
    assert!(minimum_surface_airspeed_mps(-1.0, 3.0, 2.0).is_err());
}

#[test]
fn pitot_gain_error_statistics_match_monte_carlo() {
    // E = (V_m / V)², V_m = V + e, e ~ N(0, R): [B 4.4] against sampling.
    let mut rng = Rng::new(44);
    let (v, r) = (40.0, f64::from(PITOT_VARIANCE_M2PS2));
    let n = 400_000;
    let (mut sum, mut sum2, mut corrected) = (0.0, 0.0, 0.0);
    for _ in 0..n {
        let vm = v + r.sqrt() * rng.normal();
        let e = (vm / v).powi(2);
        sum += e;
        sum2 += e * e;
        corrected += vm * vm - r; // the correction: unbiased V²
    }
    let mean = sum / n as f64;
    let variance = sum2 / n as f64 - mean * mean;
    let (mean_expected, variance_expected) = pitot_gain_error_statistics(v as Real, r as Real);
    let (mean_expected, variance_expected) =
        (f64::from(mean_expected), f64::from(variance_expected));
    assert!(
        (mean - mean_expected).abs() < 2e-3,
        "{mean} vs {mean_expected}"
    );
    assert!((variance - variance_expected).abs() < 0.02 * variance_expected);
    assert!((corrected / n as f64 - v * v).abs() < 0.005 * v * v);
}

fn surfaces() -> SurfaceInversion {
    let v_min = minimum_surface_airspeed_mps(0.48, 3.0, 2.0).unwrap();
    SurfaceInversion::new(SurfaceInversion {
        wing_area_m2: 1.4285,
        span_m: 3.0,
        moment_coefficients_per_rad: Vector3::new(0.12, -0.9, 0.06),
        deflection_limits_rad: Vector3::new(0.35, 0.35, 0.35),
        pitot_noise_variance_m2ps2: 0.48,
        n_sigma: 3.0,
        min_airspeed_mps: v_min,
        fade_width_mps: 2.0,
        low_speed_inverse_gain_rad_per_nm: Vector3::zeros(),
    })
    .unwrap()
}

#[test]
fn surface_inversion_delivers_the_request_above_the_threshold() {
    let s = surfaces();
    let (vm, rho): (Real, Real) = (25.0, 1.225);
    let request = Vector3::new(5.0, -8.0, 2.0);
    let out = s.allocate(&request, vm, rho);
    assert_eq!(out.schedule_weight, 1.0);
    // C_ii = ½ ρ (V_m² − R) A b c_i, computed here.
    let f = |x: Real| f64::from(x);
    let q = 0.5 * f(rho) * (f(vm) * f(vm) - f(s.pitot_noise_variance_m2ps2));
    for k in 0..3 {
        let c = q * f(s.wing_area_m2) * f(s.span_m) * f(s.moment_coefficients_per_rad[k]);
        let effectiveness = f(out.effectiveness_nm_per_rad[k]);
        assert!(
            (effectiveness - c).abs() < SURFACE_EFFECTIVENESS * c.abs(),
            "{effectiveness} vs {c}"
        );
        let deflection = f(out.deflection_rad[k]);
        let exact = f(request[k]) / c;
        assert!(
            (deflection - exact).abs() < SURFACE_DEFLECTION,
            "{deflection} vs {exact}"
        );
        let moment = f(out.moment_b_nm[k]);
        assert!(
            (moment - f(request[k])).abs() < SURFACE_MOMENT,
            "{moment} vs {}",
            request[k]
        );
    }
    let (left, right) = out.aileron_left_right_rad();
    assert_eq!(
        (left, right),
        (-out.deflection_rad.x / 2.0, out.deflection_rad.x / 2.0)
    );
    // Saturation: the deflection stops at the limit and the expected moment says so.
    let big = s.allocate(&Vector3::new(1e4, 0.0, 0.0), vm, rho);
    assert_eq!(big.deflection_rad.x, 0.35);
    assert!(big.saturated[0] && !big.saturated[1]);
    let (moment, effectiveness) = (
        f64::from(big.moment_b_nm.x),
        f64::from(big.effectiveness_nm_per_rad.x),
    );
    assert!(
        (moment - effectiveness * 0.35).abs() < SURFACE_MOMENT,
        "{moment} vs {}",
        effectiveness * 0.35
    );
}

#[test]
fn surface_inversion_fades_out_below_the_threshold() {
    let s = surfaces();
    let threshold = s.threshold_airspeed_mps();
    let exact = f64::from(s.min_airspeed_mps) + 3.0 * 0.48f64.sqrt();
    assert!(
        (f64::from(threshold) - exact).abs() < THRESHOLD_AIRSPEED,
        "{threshold} vs {exact}"
    );
    let request = Vector3::new(0.5, -0.5, 0.2);
    let below = s.allocate(&request, threshold - 0.1, 1.225);
    assert_eq!(below.schedule_weight, 0.0);
    assert_eq!(below.deflection_rad, Vector3::zeros()); // fixed gain 0: surfaces idle
    let middle = s.allocate(&request, threshold + 1.0, 1.225);
    let weight = f64::from(middle.schedule_weight);
    assert!((weight - 0.5).abs() < 1e-12, "{weight}");
    let above = s.allocate(&request, threshold + 2.0, 1.225);
    assert_eq!(above.schedule_weight, 1.0);
    // The blend is continuous: no jump in deflection across the band.
    let mut last = s.allocate(&request, threshold - 0.5, 1.225).deflection_rad;
    let mut v = threshold - 0.5;
    while v < threshold + 3.0 {
        v += 0.001;
        let d = s.allocate(&request, v, 1.225).deflection_rad;
        assert!((d - last).norm() < 2e-3, "jump at {v}");
        last = d;
    }
    // Bad air data: fixed gain, finite output.
    for (vm, rho) in [
        (Real::NAN, 1.225),
        (30.0, Real::NAN),
        (Real::INFINITY, 1.2),
        (30.0, -1.0),
    ] {
        let out = s.allocate(&request, vm, rho);
        assert_eq!(out.schedule_weight, 0.0);
        assert!(out.deflection_rad.iter().all(|d| d.is_finite()));
    }
    let out = s.allocate(&Vector3::new(Real::NAN, 1.0, Real::INFINITY), 30.0, 1.225);
    assert_eq!((out.deflection_rad.x, out.deflection_rad.z), (0.0, 0.0));
}

fn quad_engines(tilt_rad: Real, speed_revps: Real) -> [EnginePoint; 4] {
    let arms = [(0.6, -0.5), (0.6, 0.5), (-0.6, -0.5), (-0.6, 0.5)];
    let spins = [1.0, -1.0, -1.0, 1.0];
    core::array::from_fn(|i| EnginePoint {
        arm_b_m: Vector3::new(arms[i].0, arms[i].1, -0.1),
        tilt_rad,
        speed_revps,
        thrust_coefficient: 0.012,
        thrust_coefficient_per_rad: 0.002,
        torque_coefficient: 0.0004,
        torque_coefficient_per_rad: -0.0001,
        spin_sign: spins[i],
    })
}

#[test]
fn engine_moments_and_derivatives() {
    // Hover tilt, front-left rotor: thrust up (−z) ahead of the CG pitches the nose up
    // (+y moment), left of it rolls right (+x); reaction torque of a clockwise rotor
    // (seen along −z, i.e. from below... spin about the thrust axis) is −s Q x = (0, 0, Q).
    let e = EnginePoint {
        arm_b_m: Vector3::new(1.0, -0.5, 0.0),
        tilt_rad: FRAC_PI_2,
        speed_revps: 50.0,
        thrust_coefficient: 0.01,
        thrust_coefficient_per_rad: 0.0,
        torque_coefficient: 0.001,
        torque_coefficient_per_rad: 0.0,
        spin_sign: 1.0,
    };
    let l = e.linearize();
    let (t, q) = (0.01 * 2500.0, 0.001 * 2500.0);
    let force_error = (l.force_b_n.cast::<f64>() - Vector3::new(0.0, 0.0, -t)).norm();
    assert!(force_error < ENGINE_POINT, "{force_error}");
    let moment_error = (l.moment_b_nm.cast::<f64>() - Vector3::new(0.5 * t, t, q)).norm();
    assert!(moment_error < ENGINE_POINT, "{moment_error}");
    // Derivatives against central differences of the model (k_T, k_Q varying with tilt).
    for engine in quad_engines(0.7, 60.0) {
        let l = engine.linearize();
        let at = |dt: Real, dn: Real| {
            let mut p = engine;
            p.tilt_rad += dt;
            p.speed_revps += dn;
            p.thrust_coefficient += engine.thrust_coefficient_per_rad * dt;
            p.torque_coefficient += engine.torque_coefficient_per_rad * dt;
            p.linearize()
        };
        let h = DIFFERENCE_STEP;
        // The differences formed in f64 from the model's values.
        let central = |plus: Vector3<Real>, minus: Vector3<Real>, h: Real| {
            (plus.cast::<f64>() - minus.cast::<f64>()) / (2.0 * f64::from(h))
        };
        let dm_dtilt = central(at(h, 0.0).moment_b_nm, at(-h, 0.0).moment_b_nm, h);
        let df_dtilt = central(at(h, 0.0).force_b_n, at(-h, 0.0).force_b_n, h);
        let dm_dn = central(at(0.0, h).moment_b_nm, at(0.0, -h).moment_b_nm, h);
        let df_dn = central(at(0.0, h).force_b_n, at(0.0, -h).force_b_n, h);
        for (difference, derivative) in [
            (dm_dtilt, l.moment_per_tilt),
            (df_dtilt, l.force_per_tilt),
            (dm_dn, l.moment_per_speed),
            (df_dn, l.force_per_speed),
        ] {
            let derivative = derivative.cast::<f64>();
            let error = (difference - derivative).norm();
            assert!(
                error < DIFFERENCE_MATCH * (1.0 + derivative.norm()),
                "{error} against {}",
                derivative.norm()
            );
        }
    }
}

#[test]
fn propeller_pseudo_inverse_is_the_minimum_norm_solution() {
    let jacobian = PropellerJacobian::from_engines(&quad_engines(1.2, 60.0));
    let c_real: SMatrix<Real, 3, 8> = jacobian.stacked().unwrap();
    assert!(jacobian.stacked::<7>().is_err());
    for i in 0..4 {
        assert_eq!(c_real.column(i), jacobian.moment_per_tilt.column(i));
        assert_eq!(c_real.column(4 + i), jacobian.moment_per_speed.column(i));
    }
    let m_req_real = Vector3::new(3.0, -2.0, 0.5);
    let x = minimum_norm_allocation(&c_real, &m_req_real)
        .unwrap()
        .cast::<f64>();
    let (c, m_req) = (c_real.cast::<f64>(), m_req_real.cast::<f64>());
    // Meets the request …
    let residual = (c * x - m_req).norm();
    assert!(residual < MEETS_THE_REQUEST * m_req.norm(), "{residual}");
    // … with the smallest norm: x lies in the row space of C, so adding any null-space
    // direction makes it longer. Null-space directions from random vectors, projected.
    let mut rng = Rng::new(7);
    let gram_inv = (c * c.transpose()).try_inverse().unwrap();
    for _ in 0..20 {
        let r = SVector::<f64, 8>::from_fn(|_, _| rng.normal());
        let null = r - c.transpose() * (gram_inv * (c * r));
        assert!((c * null).norm() < 1e-9);
        assert!((x + null * 0.1).norm() > x.norm());
        assert!(
            x.dot(&null).abs() < IN_THE_ROW_SPACE * x.norm() * null.norm(),
            "cosine {}",
            x.dot(&null) / (x.norm() * null.norm())
        );
    }
}

#[test]
fn singular_c_prop_is_refused() {
    // All rotors on the x axis at hover tilt: no roll authority from thrust, and with zero
    // torque coefficients and tilt derivatives the roll row of C is zero.
    let engines: [EnginePoint; 2] = core::array::from_fn(|i| EnginePoint {
        arm_b_m: Vector3::new(if i == 0 { 1.0 } else { -1.0 }, 0.0, 0.0),
        tilt_rad: FRAC_PI_2,
        speed_revps: 50.0,
        thrust_coefficient: 0.01,
        thrust_coefficient_per_rad: 0.0,
        torque_coefficient: 0.0,
        torque_coefficient_per_rad: 0.0,
        spin_sign: 1.0,
    });
    let c: SMatrix<Real, 3, 4> = PropellerJacobian::from_engines(&engines).stacked().unwrap();
    let err = minimum_norm_allocation(&c, &Vector3::new(1.0, 0.0, 0.0)).unwrap_err();
    assert!(matches!(err, FbwError::Singular { .. }), "{err:?}");
    let mut bad = c;
    bad[(0, 0)] = Real::NAN;
    assert!(matches!(
        minimum_norm_allocation(&bad, &Vector3::new(1.0, 0.0, 0.0)),
        Err(FbwError::NonFiniteInput { .. })
    ));
}

#[test]
fn quadratic_correction_makes_the_linear_step_exact() {
    let mut rng = Rng::new(59);
    for _ in 0..10_000 {
        let c = rng.uniform(0.001, 0.05) * if rng.unit() < 0.5 { -1.0 } else { 1.0 };
        let n = rng.uniform(1.0, 100.0);
        let m = rng.uniform(-0.9, 2.0) * c.abs() * n * n;
        let (c, n, m) = (c as Real, n as Real, m as Real);
        let corrected = f64::from(quadratic_correction(m, n, c));
        let (c, n, m) = (f64::from(c), f64::from(n), f64::from(m));
        // The linear allocation dn = M_corr / (2 c n) applied to M = c n².
        let dn = corrected / (2.0 * c * n);
        let achieved = c * (n + dn).powi(2) - c * n * n;
        if c * n * n + m >= 0.0 && (n * n + m / c) >= 0.0 {
            assert!(
                (achieved - m).abs() < CORRECTED_STEP * (1.0 + m.abs()),
                "{c} {n} {m}: {achieved} vs {m}"
            );
        }
        // [B 5.9] as written, for c > 0.
        if c > 0.0 && c * n * n + m >= 0.0 {
            let formula = 2.0 * n * c.sqrt() * (c * n * n + m).sqrt() - 2.0 * n * n * c;
            assert!(
                (corrected - formula).abs() < CORRECTED_STEP * (1.0 + formula.abs()),
                "{c} {n} {m}: {corrected} vs {formula}"
            );
        }
    }
    // A request below stopping the rotor stops it.
    let (c, n): (Real, Real) = (0.01, 40.0);
    let stop = f64::from(quadratic_correction(-10.0 * c * n * n, n, c));
    let (cf, nf) = (f64::from(c), f64::from(n));
    let stopped = stop / (2.0 * cf * nf) + nf;
    assert!(stopped.abs() < STOPPED_ROTOR, "{stopped}");
    assert_eq!(quadratic_correction(Real::NAN, n, c), 0.0);
    assert_eq!(quadratic_correction(1.0, 0.0, c), 0.0);
}

#[test]
fn minimum_speed_bounds_the_linear_overshoot() {
    let (m_max, c, e_max): (Real, Real, Real) = (4.0, 0.02, 1.25);
    let n_min_real = minimum_speed_for_error(m_max, c, e_max).unwrap();
    let (m_max, c, e_max, n_min) = (
        f64::from(m_max),
        f64::from(c),
        f64::from(e_max),
        f64::from(n_min_real),
    );
    // At n_min the uncorrected linear step for M_max overshoots by exactly E_max.
    let dn = m_max / (2.0 * c * n_min);
    let ratio = (c * (n_min + dn).powi(2) - c * n_min * n_min) / m_max;
    assert!((ratio - e_max).abs() < OVERSHOOT_AT_N_MIN, "{ratio}");
    // Above n_min less, below more.
    let overshoot = |n: f64| (c * (n + m_max / (2.0 * c * n)).powi(2) - c * n * n) / m_max;
    assert!(overshoot(1.1 * n_min) < e_max && overshoot(0.9 * n_min) > e_max);
    // The fade: linear from 0 at n = 0 to the full request at n_min.
    let n_min = n_min_real;
    assert_eq!(fade_below_minimum_speed(3.0, n_min, n_min), 3.0);
    assert_eq!(fade_below_minimum_speed(3.0, 2.0 * n_min, n_min), 3.0);
    let faded = f64::from(fade_below_minimum_speed(3.0, 0.25 * n_min, n_min));
    assert!((faded - 0.75).abs() < 1e-12, "{faded}");
    assert_eq!(fade_below_minimum_speed(3.0, -1.0, n_min), 0.0);
    assert_eq!(fade_below_minimum_speed(Real::NAN, 1.0, n_min), 0.0);
    assert!(minimum_speed_for_error(m_max as Real, c as Real, 1.0).is_err());
}

#[test]
fn sequential_surfaces_first_then_propellers() {
    let s = surfaces();
    let c: SMatrix<Real, 3, 8> = PropellerJacobian::from_engines(&quad_engines(0.3, 60.0))
        .stacked()
        .unwrap();
    let c64 = c.cast::<f64>();
    let (lo, hi) = (
        SVector::<Real, 8>::repeat(-0.2),
        SVector::<Real, 8>::repeat(0.2),
    );
    let (vm, rho) = (25.0, 1.225);
    // Small request: the surfaces deliver it all, the propellers stay at 0.
    let small = Vector3::new(2.0, -3.0, 1.0);
    let out = sequential_allocation(&s, &c, &lo, &hi, &small, vm, rho, 1);
    let unachieved = f64::from(out.unachieved_b_nm.norm());
    assert!(unachieved < SEQUENTIAL, "{unachieved}");
    let increment = f64::from(out.propeller_increment.norm());
    assert!(increment < SEQUENTIAL, "{increment}");
    // Larger request: the surfaces saturate, the propellers take the rest exactly.
    let surface_max = s
        .allocate(&Vector3::new(1e6, 1e6, 1e6), vm, rho)
        .moment_b_nm;
    let large = Vector3::new(surface_max.x.abs() + 4.0, -3.0, 1.0);
    let out = sequential_allocation(&s, &c, &lo, &hi, &large, vm, rho, 1);
    assert!(out.surfaces.saturated[0]);
    assert!(out.propeller_increment.iter().all(|p| p.abs() <= 0.2));
    let rest = large.cast::<f64>() - out.surfaces.moment_b_nm.cast::<f64>();
    let error = (out.propeller_moment_b_nm.cast::<f64>() - rest).norm();
    assert!(error < SEQUENTIAL, "{error}: {:?}", out.unachieved_b_nm);
    // Out of reach: everything within its limits, the unachieved part the true remainder.
    let huge = Vector3::new(1e4, -1e4, 1e3);
    for passes in [1, 3] {
        let out = sequential_allocation(&s, &c, &lo, &hi, &huge, vm, rho, passes);
        assert!(out.propeller_increment.iter().all(|p| p.abs() <= 0.2));
        assert!(out.surfaces.deflection_rad.iter().all(|d| d.abs() <= 0.35));
        let delivered = out
            .surfaces
            .effectiveness_nm_per_rad
            .cast::<f64>()
            .component_mul(&out.surfaces.deflection_rad.cast::<f64>())
            + c64 * out.propeller_increment.cast::<f64>();
        let error = (out.unachieved_b_nm.cast::<f64>() - (huge.cast::<f64>() - delivered)).norm();
        assert!(error < UNACHIEVED_OF_HUGE, "{error}");
        assert!(out.unachieved_b_nm.norm() > 0.0);
    }
    // Hover: the surfaces are faded out and the propellers take it all.
    let (wide_lo, wide_hi) = (
        SVector::<Real, 8>::repeat(-5.0),
        SVector::<Real, 8>::repeat(5.0),
    );
    let out = sequential_allocation(&s, &c, &wide_lo, &wide_hi, &small, 0.5, rho, 1);
    assert_eq!(out.surfaces.deflection_rad, Vector3::zeros());
    assert!(out.propeller_increment.iter().all(|p| p.abs() < 5.0));
    let error = (c64 * out.propeller_increment.cast::<f64>() - small.cast::<f64>()).norm();
    assert!(error < SEQUENTIAL, "{error}");
    // Garbage: finite, bounded, reported.
    let mut bad = c;
    bad[(1, 3)] = Real::NAN;
    let out = sequential_allocation(&s, &bad, &lo, &hi, &small, Real::NAN, rho, 2);
    assert!(out.propellers_unavailable);
    assert!(out.propeller_increment.iter().all(|p| *p == 0.0));
    assert!(out.unachieved_b_nm.iter().all(|m| m.is_finite()));
}
