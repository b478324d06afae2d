//! The filter blocks against analytic facts: DC gains, step responses, steady sine
//! responses measured by simulation, noise variance, NaN handling.
//!
//! The filters run in the crate's [`Real`]; the analytic values are formed in `f64` (from
//! the sample period the filters were given) and the outputs compared as `f64`.
#![allow(clippy::useless_conversion)] // `f64::from(Real)` converts in the f32 build
mod common;

use common::{db, real, sine_response, Rng, HUGE};
use fbw::filters::{Biquad, DelayBandStop, Filter, LowPass, MovingAverage, Notch, Washout};
use fbw::Real;
use proptest::prelude::*;
use std::f64::consts::PI;

const DT_S: Real = 0.01; // the 100 Hz loop of [B §6.5]
/// [`DT_S`] as the analytic values take it (a cast: `f64::from` is not `const`).
#[allow(clippy::unnecessary_cast)] // the identity in the f64 build
const DT: f64 = DT_S as f64;
// 2000 samples = 20 s hold a whole number of periods of 0.5, 1, 6.5, 9 Hz … at 100 Hz.
const SETTLE: usize = 3000;
const MEASURE: usize = 2000;

// Bounds of the checks against analytic values where the f32 build needs looser ones.
#[cfg(not(feature = "f32"))]
mod bound {
    pub const STEP_RESPONSE: f64 = 1e-12;
    pub const SINE_GAIN: f64 = 1e-9;
    pub const SINE_PHASE: f64 = 1e-9;
    pub const STEADY_OUTPUT: f64 = 1e-12;
    pub const DC_GAIN: f64 = 1e-14;
    pub const WEIGHT_SUM: f64 = 1e-15;
}
#[cfg(feature = "f32")]
mod bound {
    // Single-precision rounding (ε = 1.2e-7) throughout; the worst error seen in brackets.
    /// A first-order state stops where `k (x − y)` rounds away, `|x − y| ≈ ½ ulp / k`
    /// (1.5e-6 for the washout's τ = 0.5 s; 8.9e-7 for the low-pass of τ = 0.3 s).
    pub const STEP_RESPONSE: f64 = 3e-6;
    /// The measured gain of a sine through the filter (4.0e-8).
    pub const SINE_GAIN: f64 = 2e-7;
    /// The measured phase of a sine through the filter, rad (2.4e-8).
    pub const SINE_PHASE: f64 = 1e-7;
    /// A steady output of 2 to 4 (9.5e-7: 2 ulp of 4).
    pub const STEADY_OUTPUT: f64 = 2e-6;
    /// The notch's DC gain from its coefficients (2.4e-7: 2 ulp of 1).
    pub const DC_GAIN: f64 = 1e-6;
    /// The band-stop's two weights, each rounded once (1.5e-8).
    pub const WEIGHT_SUM: f64 = 1e-7;
}
use bound::*;

#[test]
fn low_pass_step_response_is_the_sampled_exponential() {
    let tau_s: Real = 0.3;
    let mut f = LowPass::new(tau_s, DT_S).unwrap();
    for k in 0..2000 {
        let y = f64::from(f.update(1.0));
        let t_s = (k + 1) as f64 * DT;
        let exact = 1.0 - (-t_s / f64::from(tau_s)).exp();
        assert!((y - exact).abs() < STEP_RESPONSE, "k = {k}: {y} vs {exact}");
    }
    // DC gain 1.
    let y = f64::from(f.output());
    assert!((y - 1.0).abs() < STEP_RESPONSE, "{y}");
}

#[test]
fn low_pass_time_constant_from_the_step_response() {
    for tau_s in [0.05, 0.2, 0.45 / 9f64.ln(), 1.0] {
        let mut f = LowPass::new(tau_s as Real, DT_S).unwrap();
        // Time at which the step response reaches 1 − 1/e, counting the sample at which the
        // step is applied as t = T (the output responds at once).
        let mut k = 0;
        while f64::from(f.update(1.0)) < 1.0 - (-1.0f64).exp() {
            k += 1;
        }
        let t63_s = (k + 1) as f64 * DT;
        // (the threshold falls exactly on a sample for τ = 100 T: allow the rounding)
        assert!(
            t63_s >= tau_s - 1e-12 && t63_s <= tau_s + DT + 1e-12,
            "τ = {tau_s}: {t63_s}"
        );
    }
}

#[test]
fn low_pass_rise_time_constructor() {
    // The 0.45 s rise-time low-pass of [B §6.6]: 10 % → 90 % in 0.45 s (within a sample).
    let mut f = LowPass::from_rise_time_s(0.45, DT_S).unwrap();
    let (mut t10, mut t90) = (None, None);
    for k in 0..1000 {
        let y = f.update(1.0);
        if t10.is_none() && y >= 0.1 {
            t10 = Some(k);
        }
        if t90.is_none() && y >= 0.9 {
            t90 = Some(k);
        }
    }
    let rise_s = (t90.unwrap() - t10.unwrap()) as f64 * DT;
    assert!((rise_s - 0.45).abs() <= DT, "{rise_s}");
}

#[test]
fn low_pass_frequency_response() {
    let tau_s: Real = 0.1;
    let mut f = LowPass::new(tau_s, DT_S).unwrap();
    let tau_s = f64::from(tau_s);
    let a = (-DT / tau_s).exp();
    for freq_hz in [0.5, 1.0, 2.5, 5.0, 10.0] {
        let (gain, phase) = sine_response(&mut f, freq_hz, DT, SETTLE, MEASURE);
        // H(z) = (1 − a) / (1 − a z⁻¹) on the unit circle.
        let w = 2.0 * PI * freq_hz * DT;
        let (re, im) = (1.0 - a * w.cos(), a * w.sin());
        let expected = (1.0 - a) / (re * re + im * im).sqrt();
        assert!(
            (gain - expected).abs() < SINE_GAIN,
            "{freq_hz} Hz: {gain} vs {expected}"
        );
        let phase_error = (phase + im.atan2(re)).abs();
        assert!(
            phase_error < SINE_PHASE,
            "{freq_hz} Hz: phase off by {phase_error}"
        );
        // Close to the continuous filter well below the sample rate.
        if freq_hz <= 1.0 {
            let continuous = 1.0 / (1.0 + (2.0 * PI * freq_hz * tau_s).powi(2)).sqrt();
            assert!((gain - continuous).abs() < 0.01 * continuous);
        }
    }
}

#[test]
fn washout_removes_steady_inputs_and_passes_steps() {
    let tau_s: Real = 0.5;
    let mut f = Washout::new(tau_s, DT_S).unwrap();
    let tau_s = f64::from(tau_s);
    let a = (-DT / tau_s).exp();
    for k in 0..2000 {
        let y = f64::from(f.update(1.0));
        let exact = a.powi(k + 1);
        assert!((y - exact).abs() < STEP_RESPONSE, "k = {k}: {y} vs {exact}");
    }
    let y = f64::from(f.output());
    assert!(y.abs() < STEP_RESPONSE, "{y}"); // DC gain 0
                                             // A steady turn rate is washed out from its first sample after a reset to it.
    f.reset(0.3);
    for _ in 0..10 {
        let y = f64::from(f.update(0.3));
        assert!(y.abs() < 1e-15, "{y}");
    }
    // Fast signals pass: gain at 10 Hz within 1 % of the continuous τs/(τs+1).
    let (gain, _) = sine_response(&mut f, 10.0, DT, SETTLE, MEASURE);
    let x = 2.0 * PI * 10.0 * tau_s;
    assert!((gain - x / (1.0 + x * x).sqrt()).abs() < 0.01, "{gain}");
}

#[test]
fn notch_attenuates_the_structural_modes_at_100_hz() {
    for centre_hz in [6.5, 9.0] {
        let mut f = Notch::new(centre_hz as Real, DT_S).unwrap();
        let (at_centre, _) = sine_response(&mut f, centre_hz, DT, SETTLE, MEASURE);
        let (at_1hz, _) = sine_response(&mut f, 1.0, DT, SETTLE, MEASURE);
        println!(
            "notch {centre_hz} Hz: {:.1} dB at centre, {:.3} dB at 1 Hz",
            db(at_centre),
            db(at_1hz)
        );
        assert!(db(at_centre) <= -40.0, "{} dB", db(at_centre));
        assert!(db(at_1hz) >= -1.0, "{} dB", db(at_1hz));
        // DC gain 1.
        f.reset(0.0);
        for _ in 0..1000 {
            f.update(2.0);
        }
        let (y, dc_gain) = (f64::from(f.output()), f64::from(f.section().dc_gain()));
        assert!((y - 2.0).abs() < STEADY_OUTPUT, "{y}");
        assert!((dc_gain - 1.0).abs() < DC_GAIN, "{dc_gain}");
    }
}

#[test]
fn notch_matches_the_continuous_notch_at_the_warped_frequency() {
    // Tustin maps discrete ω onto continuous K tan(ωT/2), K = ω₀ / tan(ω₀T/2).
    let (centre_hz, zeta): (Real, Real) = (6.5, 0.7);
    let mut f = Notch::with_damping(centre_hz, zeta, DT_S).unwrap();
    let (centre_hz, zeta) = (f64::from(centre_hz), f64::from(zeta));
    let w0 = 2.0 * PI * centre_hz;
    let k = w0 / (w0 * DT / 2.0).tan();
    for freq_hz in [0.5, 1.0, 3.0, 5.0, 6.0, 7.0, 8.0, 12.5, 20.0, 40.0] {
        let wa = k * (2.0 * PI * freq_hz * DT / 2.0).tan();
        let num = w0 * w0 - wa * wa;
        let expected = num.abs() / (num * num + (2.0 * zeta * w0 * wa).powi(2)).sqrt();
        let (gain, _) = sine_response(&mut f, freq_hz, DT, SETTLE, MEASURE);
        assert!(
            (gain - expected).abs() < 1e-6,
            "{freq_hz} Hz: {gain} vs {expected}"
        );
    }
}

#[test]
fn notch_without_prewarping_is_too_weak() {
    // The plain bilinear map (K = 2/T) puts the null below the mode; at the mode it
    // attenuates less than 40 dB — the weakness pre-warping removes.
    for centre_hz in [6.5, 9.0] {
        let w0 = 2.0 * PI * centre_hz;
        let k = 2.0 / DT;
        let (k2, w2) = (k * k, w0 * w0);
        let mut naive = Biquad::from_coefficients(
            [k2 + w2, 2.0 * (w2 - k2), k2 + w2].map(|c| c as Real),
            [
                k2 + 2.0 * w0 * k + w2,
                2.0 * (w2 - k2),
                k2 - 2.0 * w0 * k + w2,
            ]
            .map(|c| c as Real),
        )
        .unwrap();
        let (gain, _) = sine_response(&mut naive, centre_hz, DT, SETTLE, MEASURE);
        println!(
            "naive Tustin notch {centre_hz} Hz: {:.1} dB at centre",
            db(gain)
        );
        assert!(db(gain) > -40.0);
    }
}

#[test]
fn band_stop_nulls_the_modes_and_never_amplifies() {
    for centre_hz in [6.5, 9.0] {
        let mut f = DelayBandStop::<16>::new(centre_hz as Real, DT_S).unwrap();
        let (alpha, beta) = f.weights();
        let (alpha, beta) = (f64::from(alpha), f64::from(beta));
        assert!(
            alpha >= 0.0 && beta >= 0.0 && (alpha + beta - 0.5).abs() < WEIGHT_SUM,
            "weights {alpha}, {beta}"
        );
        let (at_centre, _) = sine_response(&mut f, centre_hz, DT, SETTLE, MEASURE);
        let (at_1hz, phase_1hz) = sine_response(&mut f, 1.0, DT, SETTLE, MEASURE);
        println!(
            "band-stop {centre_hz} Hz (n = {}): {:.1} dB at centre, {:.3} dB at 1 Hz, delay {} samples",
            f.span_samples(),
            db(at_centre),
            db(at_1hz),
            f.delay_samples()
        );
        assert!(db(at_centre) <= -40.0);
        assert!(db(at_1hz) >= -1.0);
        // Linear phase: the delay is (n + 1)/2 samples.
        let expected_phase = -2.0 * PI * 1.0 * DT * f64::from(f.delay_samples());
        let phase_error = (phase_1hz - expected_phase).abs();
        assert!(phase_error < SINE_PHASE, "phase off by {phase_error}");
        // |A(ω)| ≤ 1 everywhere: a sweep up to Nyquist.
        for i in 1..50 {
            let freq_hz = i as f64; // 1 … 49 Hz, whole periods in 2000 samples
            let (gain, _) = sine_response(&mut f, freq_hz, DT, 100, MEASURE);
            assert!(gain <= 1.0 + 1e-9, "{freq_hz} Hz: {gain}");
        }
        // DC gain 1.
        for _ in 0..20 {
            f.update(3.0);
        }
        let y = f64::from(f.output());
        assert!((y - 3.0).abs() < STEADY_OUTPUT, "{y}");
    }
    // The delay line must hold the half period.
    assert!(DelayBandStop::<4>::new(6.5, DT_S).is_err());
    assert!(DelayBandStop::<16>::new(40.0, DT_S).is_err());
}

#[test]
fn moving_average_of_71_divides_white_noise_variance_by_71() {
    let mut f = MovingAverage::<71>::new();
    let mut rng = Rng::new(71);
    let sigma = 33.2612f64.sqrt(); // pitot noise of [B §6.6]
    let (mut sum_in, mut sum_out) = (0.0, 0.0);
    let n = 1_000_000;
    for k in 0..n + 71 {
        let x = (sigma * rng.normal()) as Real;
        let (x, y) = (f64::from(x), f64::from(f.update(x)));
        if k >= 71 {
            sum_in += x * x;
            sum_out += y * y;
        }
    }
    let ratio = sum_in / sum_out;
    let out_variance = sum_out / n as f64;
    println!(
        "moving average 71: variance ratio {ratio:.2}, output variance {out_variance:.3} m²/s²"
    );
    assert!((ratio - 71.0).abs() < 0.04 * 71.0, "{ratio}");
    // [B §6.6]: about 0.48 m²/s² after filtering.
    assert!((out_variance - 0.48).abs() < 0.03);
}

#[test]
fn moving_average_window_and_dc() {
    let mut f = MovingAverage::<5>::new();
    let ys: Vec<Real> = (1..=7).map(|k| f.update(k as Real)).collect();
    assert_eq!(ys, vec![0.2, 0.6, 1.2, 2.0, 3.0, 4.0, 5.0]);
    // Long runs do not drift (re-summing every window).
    let mut g = MovingAverage::<71>::new();
    for k in 0..100_000 {
        g.update(1e6 + (k % 3) as Real * 1e-3);
    }
    g.reset(0.0);
    for _ in 0..71 {
        g.update(1.0);
    }
    assert_eq!(g.output(), 1.0);
}

/// Runs `filter` over `inputs`; a second copy sees only the finite samples. Outputs must
/// agree sample for sample (a bad sample holds the previous output), and the bad ones are
/// counted.
fn check_bad_samples_are_skipped<F: Filter + Clone>(mut filter: F) {
    let mut reference = filter.clone();
    let mut rng = Rng::new(5);
    let mut expected = reference.output();
    let mut bad = 0;
    for k in 0..500 {
        let x = match k % 37 {
            3 => Real::NAN,
            11 => Real::INFINITY,
            29 => Real::NEG_INFINITY,
            _ => rng.uniform(-2.0, 2.0) as Real,
        };
        let y = filter.update(x);
        if x.is_finite() {
            expected = reference.update(x);
            assert!(!filter.health().holding);
        } else {
            bad += 1;
            assert!(filter.health().holding);
        }
        assert_eq!(y, expected, "sample {k}");
    }
    assert_eq!(filter.health().rejected, bad);
    filter.reset(Real::NAN); // ignored
    assert!(filter.output().is_finite());
    filter.reset(1.5);
    assert_eq!(filter.health().rejected, 0);
}

#[test]
fn non_finite_samples_hold_the_output() {
    check_bad_samples_are_skipped(LowPass::new(0.2, DT_S).unwrap());
    check_bad_samples_are_skipped(Washout::new(0.2, DT_S).unwrap());
    check_bad_samples_are_skipped(Notch::new(6.5, DT_S).unwrap());
    check_bad_samples_are_skipped(DelayBandStop::<16>::new(9.0, DT_S).unwrap());
    check_bad_samples_are_skipped(MovingAverage::<71>::new());
}

#[test]
fn reset_gives_the_steady_state_of_a_constant_input() {
    fn steady<F: Filter>(mut f: F, x0: Real, expected: f64) {
        f.reset(x0);
        let y = f64::from(f.output());
        assert!((y - expected).abs() < STEADY_OUTPUT, "{y} vs {expected}");
        for _ in 0..100 {
            let y = f64::from(f.update(x0));
            assert!((y - expected).abs() < STEADY_OUTPUT, "{y} vs {expected}");
        }
    }
    steady(LowPass::new(0.2, DT_S).unwrap(), 4.0, 4.0);
    steady(Washout::new(0.2, DT_S).unwrap(), 4.0, 0.0);
    steady(Notch::new(9.0, DT_S).unwrap(), 4.0, 4.0);
    steady(DelayBandStop::<16>::new(6.5, DT_S).unwrap(), 4.0, 4.0);
    steady(MovingAverage::<71>::new(), 4.0, 4.0);
}

#[test]
fn invalid_parameters_are_refused() {
    assert!(LowPass::new(-0.1, DT_S).is_err());
    assert!(LowPass::new(Real::NAN, DT_S).is_err());
    assert!(LowPass::new(0.1, 0.0).is_err());
    assert!(Washout::new(0.1, Real::INFINITY).is_err());
    assert!(Notch::new(50.0, DT_S).is_err()); // at Nyquist
    assert!(Notch::new(0.0, DT_S).is_err());
    assert!(Notch::with_damping(6.5, 0.0, DT_S).is_err());
    assert!(Biquad::from_coefficients([1.0, 0.0, 0.0], [1.0, 0.0, 1.0]).is_err()); // poles on |z| = 1
    assert!(Biquad::from_coefficients([1.0, 0.0, 0.0], [0.0, 0.0, 0.0]).is_err());
    let e = Notch::new(60.0, DT_S).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("centre_hz: must lie below the Nyquist"),
        "{e}"
    );
}

fn any_sample() -> impl Strategy<Value = Real> {
    prop_oneof![
        4 => real(-1e3, 1e3),
        1 => Just(Real::NAN),
        1 => Just(Real::INFINITY),
        1 => Just(Real::NEG_INFINITY),
        1 => prop_oneof![Just(Real::MAX), Just(-Real::MAX), Just(HUGE), Just(-HUGE)],
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn outputs_stay_finite_on_any_input(samples in prop::collection::vec(any_sample(), 1..300)) {
        let mut lp = LowPass::new(0.1, DT_S).unwrap();
        let mut wo = Washout::new(0.1, DT_S).unwrap();
        let mut no = Notch::new(6.5, DT_S).unwrap();
        let mut bs = DelayBandStop::<16>::new(6.5, DT_S).unwrap();
        let mut ma = MovingAverage::<71>::new();
        for &x in &samples {
            prop_assert!(lp.update(x).is_finite());
            prop_assert!(wo.update(x).is_finite());
            prop_assert!(no.update(x).is_finite());
            prop_assert!(bs.update(x).is_finite());
            prop_assert!(ma.update(x).is_finite());
        }
    }
}
