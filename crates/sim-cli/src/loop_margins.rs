//! Stability margins of the FBW loops by frequency sweep of the broken loop, flown in SIL
//! on the nonlinear model (METHODS §3.3; requirement ≥ 30° and 6 dB).
//!
//! The loop is broken at an actuator input of the cascade — the moment request of one
//! axis (L, M or N) going into the allocator, or one rotor-speed command — and a
//! multisine `e` is added there while the loop stays closed: `u = u_c + e`. With the loop
//! closed, the broken-loop frequency response from `u` back to the controller's own
//! `u_c` at each excited frequency is (negative-feedback convention)
//!
//! ```text
//! L(jω) = −U_c(jω) / U(jω)
//! ```
//!
//! with `U_c`, `U` the discrete Fourier coefficients of `u_c` and `u` at the controller's
//! ticks over whole periods of the excitation after a settling time. The sensors keep
//! their rates, delays, biases and quantization but lose their random errors unless asked
//! (noise is uncorrelated with the excitation and only blurs the estimate). The multisine has
//! equal-amplitude harmonics of `ω₀ = 2π / T` with Schroeder phases
//! `φ_j = −π j (j − 1) / n` (a low crest factor); `T` is a whole number of controller
//! ticks, so the transform is exact for the excited lines.
//!
//! Margins: the phase margin `180° − |∠L|` (∠L wrapped to ±180°: the angle between `L`
//! and the critical point −1; the closed loop is stable, as flown) where `|L|` crosses 1
//! (gain crossover) and the
//! gain margin `−20 log₁₀ |L|` where the unwrapped phase crosses −180° with `|L| < 1`
//! (phase crossover; crossings with `|L| > 1` give the gain-reduction margin), each
//! interpolated linearly in `log ω` between neighbouring excited frequencies; the
//! smallest over all crossings is reported.
use crate::controller::{Controller, ControllerSetup, PilotInput};
use crate::error::{Error, Result};
use crate::fbw_controller::FbwController;
use crate::scenario_file::Scenario;
use crate::sensors::SensorFrame;
use crate::sil_run::{run, RunOptions};
use fdm_core::tiltrotor::Commands;
use std::f64::consts::PI;

/// Where the loop is broken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BreakPoint {
    /// The moment request of one body axis (0 roll, 1 pitch, 2 yaw) into the allocator.
    Moment(usize),
    /// The speed command of one rotor (0-based, model order).
    RotorSpeed(usize),
}

impl BreakPoint {
    /// Parses `roll`, `pitch`, `yaw` or `rotor<N>` (1-based).
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "roll" => Some(Self::Moment(0)),
            "pitch" => Some(Self::Moment(1)),
            "yaw" => Some(Self::Moment(2)),
            _ => name
                .strip_prefix("rotor")
                .and_then(|n| n.parse::<usize>().ok())
                .filter(|n| *n >= 1)
                .map(|n| Self::RotorSpeed(n - 1)),
        }
    }

    /// Name as parsed by [`Self::parse`].
    pub fn name(&self) -> String {
        match self {
            Self::Moment(0) => "roll".into(),
            Self::Moment(1) => "pitch".into(),
            Self::Moment(_) => "yaw".into(),
            Self::RotorSpeed(i) => format!("rotor{}", i + 1),
        }
    }
}

/// How to sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepOptions {
    /// Period of the multisine in controller ticks (its base frequency `2π / (n T_c)`).
    pub period_ticks: usize,
    /// Harmonics of the base frequency excited (ascending).
    pub harmonics: Vec<usize>,
    /// Periods averaged.
    pub periods: usize,
    /// Settling time before the averaged periods \[s\].
    pub settle_s: f64,
    /// Amplitude of each harmonic at a moment break point, as an angular acceleration of
    /// the axis' inertia \[rad/s²\].
    pub moment_accel_radps2: f64,
    /// Amplitude of each harmonic at a rotor-speed break point \[rev/s\].
    pub speed_revps: f64,
    /// Keep the sensors' random errors (noise, random walks, dropouts). Off by default:
    /// the margins are those of the loop's dynamics (rates, delays, filters, the
    /// nonlinear plant about its trim), and noise only blurs the estimate — in cruise,
    /// where the α-vane and pitot noise reach the pitch moment through the stiffness
    /// cancellation, badly.
    pub sensor_noise: bool,
}

impl Default for SweepOptions {
    /// 12.8 s period at 100 Hz (ω₀ ≈ 0.49 rad/s), 26 harmonics log-spaced up to ≈ 100
    /// rad/s, two periods after 2 s.
    fn default() -> Self {
        Self {
            period_ticks: 1280,
            harmonics: vec![
                1, 2, 3, 4, 5, 6, 8, 10, 12, 14, 16, 19, 22, 26, 30, 35, 40, 47, 55, 64, 75, 88,
                103, 120, 150, 200,
            ],
            periods: 2,
            settle_s: 2.0,
            moment_accel_radps2: 0.2,
            speed_revps: 0.5,
            sensor_noise: false,
        }
    }
}

/// A complex number (re, im).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    fn div(self, d: Complex) -> Complex {
        let n = d.re * d.re + d.im * d.im;
        Complex {
            re: (self.re * d.re + self.im * d.im) / n,
            im: (self.im * d.re - self.re * d.im) / n,
        }
    }

    /// |z|.
    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }

    /// arg z \[rad\] in (−π, π].
    pub fn arg(self) -> f64 {
        self.im.atan2(self.re)
    }
}

/// The broken-loop response at the excited frequencies.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopResponse {
    /// The break point.
    pub point: BreakPoint,
    /// Frequencies \[rad/s\].
    pub omega_radps: Vec<f64>,
    /// `L(jω)` at each.
    pub l: Vec<Complex>,
}

impl LoopResponse {
    /// Gain \[dB\] at each frequency.
    pub fn gain_db(&self) -> Vec<f64> {
        self.l.iter().map(|z| 20.0 * z.abs().log10()).collect()
    }

    /// Phase \[deg\] at each frequency, unwrapped from the lowest frequency on.
    pub fn phase_deg(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.l.len());
        let mut last = 0.0_f64;
        for (k, z) in self.l.iter().enumerate() {
            let mut p = z.arg().to_degrees();
            if k > 0 {
                while p - last > 180.0 {
                    p -= 360.0;
                }
                while p - last < -180.0 {
                    p += 360.0;
                }
            }
            out.push(p);
            last = p;
        }
        out
    }

    /// The margins (module header).
    pub fn margins(&self) -> Margins {
        let w: Vec<f64> = self.omega_radps.iter().map(|w| w.ln()).collect();
        let g = self.gain_db();
        let p = self.phase_deg();
        let mut m = Margins {
            phase_margin_deg: f64::INFINITY,
            gain_crossover_radps: f64::NAN,
            gain_margin_db: f64::INFINITY,
            phase_crossover_radps: f64::NAN,
            lower_gain_margin_db: f64::INFINITY,
        };
        for k in 1..w.len() {
            // Gain crossover: |L| through 0 dB.
            if (g[k - 1] >= 0.0) != (g[k] >= 0.0) {
                let f = g[k - 1] / (g[k - 1] - g[k]);
                let phase = p[k - 1] + f * (p[k] - p[k - 1]);
                // Angular distance from the critical point −1.
                let wrapped = (phase + 180.0).rem_euclid(360.0) - 180.0;
                let pm = 180.0 - wrapped.abs();
                if pm < m.phase_margin_deg {
                    m.phase_margin_deg = pm;
                    m.gain_crossover_radps = (w[k - 1] + f * (w[k] - w[k - 1])).exp();
                }
            }
            // Phase crossover: the unwrapped phase through −180° + n·360°.
            let (a, b) = (p[k - 1], p[k]);
            let lo = a.min(b);
            let hi = a.max(b);
            let mut c = ((lo + 180.0) / 360.0).ceil() * 360.0 - 180.0;
            while c <= hi && hi > lo {
                let f = (c - a) / (b - a);
                let gain = g[k - 1] + f * (g[k] - g[k - 1]);
                if gain > 0.0 {
                    m.lower_gain_margin_db = m.lower_gain_margin_db.min(gain);
                } else if -gain < m.gain_margin_db {
                    m.gain_margin_db = -gain;
                    m.phase_crossover_radps = (w[k - 1] + f * (w[k] - w[k - 1])).exp();
                }
                c += 360.0;
            }
        }
        m
    }
}

/// Gain and phase margins of one broken loop.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Margins {
    /// Phase margin \[deg\] (+∞ when `|L|` never crosses 1 in the swept band).
    pub phase_margin_deg: f64,
    /// Where \[rad/s\] (NaN without a crossing).
    pub gain_crossover_radps: f64,
    /// Gain margin \[dB\] (+∞ when the phase never crosses −180° in the band).
    pub gain_margin_db: f64,
    /// Where \[rad/s\] (NaN without a crossing).
    pub phase_crossover_radps: f64,
    /// Gain-reduction margin \[dB\] at phase crossovers with `|L| > 1` (a conditionally
    /// stable loop, e.g. below the crossover of an attitude loop with integral action);
    /// +∞ when there are none.
    pub lower_gain_margin_db: f64,
}

/// The multisine of the module header.
#[derive(Clone, Debug, PartialEq)]
pub struct Multisine {
    omega_radps: Vec<f64>,
    phase_rad: Vec<f64>,
    amplitude: f64,
}

impl Multisine {
    /// Harmonics `harmonics` of `2π / period_s`, each of `amplitude`.
    pub fn new(period_s: f64, harmonics: &[usize], amplitude: f64) -> Self {
        let n = harmonics.len() as f64;
        let omega_radps = harmonics
            .iter()
            .map(|k| 2.0 * PI * *k as f64 / period_s)
            .collect();
        let phase_rad = (1..=harmonics.len())
            .map(|j| -PI * (j * (j - 1)) as f64 / n)
            .collect();
        Self {
            omega_radps,
            phase_rad,
            amplitude,
        }
    }

    /// The excited frequencies \[rad/s\].
    pub fn omega_radps(&self) -> &[f64] {
        &self.omega_radps
    }

    /// The value at `t_s`.
    pub fn value(&self, t_s: f64) -> f64 {
        self.omega_radps
            .iter()
            .zip(&self.phase_rad)
            .map(|(w, p)| (w * t_s + p).cos())
            .sum::<f64>()
            * self.amplitude
    }
}

/// The Fourier coefficient of `x` (sampled at `t`) at `omega`.
fn fourier(t: &[f64], x: &[f64], omega: f64) -> Complex {
    let (mut re, mut im) = (0.0, 0.0);
    for (tk, xk) in t.iter().zip(x) {
        re += xk * (omega * tk).cos();
        im -= xk * (omega * tk).sin();
    }
    Complex { re, im }
}

/// `L(jω) = −U_c/U` at each frequency from the samples of `u_c` and `u = u_c + e`.
pub fn broken_loop_response(
    point: BreakPoint,
    t_s: &[f64],
    u_c: &[f64],
    u: &[f64],
    omega_radps: &[f64],
) -> LoopResponse {
    let l = omega_radps
        .iter()
        .map(|&w| {
            let c = fourier(t_s, u_c, w);
            let total = fourier(t_s, u, w);
            let r = c.div(total);
            Complex {
                re: -r.re,
                im: -r.im,
            }
        })
        .collect();
    LoopResponse {
        point,
        omega_radps: omega_radps.to_vec(),
        l,
    }
}

/// The FBW controller with the excitation added at the break point; records `u_c`, `u`.
struct Excited<'a> {
    fbw: FbwController,
    point: BreakPoint,
    signal: &'a Multisine,
    record_from_s: f64,
    t_s: Vec<f64>,
    u_c: Vec<f64>,
    u: Vec<f64>,
}

impl Controller for Excited<'_> {
    fn name(&self) -> &str {
        "fbw (excited)"
    }

    fn reset(&mut self, setup: &ControllerSetup<'_>) {
        self.fbw.reset(setup);
        self.t_s.clear();
        self.u_c.clear();
        self.u.clear();
    }

    fn step(&mut self, t_s: f64, sensors: &SensorFrame, pilot: &PilotInput) -> Commands {
        let e = self.signal.value(t_s);
        let mut cmd = match self.point {
            BreakPoint::Moment(axis) => {
                let mut m = [0.0; 3];
                m[axis] = e;
                self.fbw.set_excitation(m);
                self.fbw.step(t_s, sensors, pilot)
            }
            BreakPoint::RotorSpeed(_) => self.fbw.step(t_s, sensors, pilot),
        };
        let (uc, u) = match self.point {
            BreakPoint::Moment(axis) => {
                let total = self.fbw.last_output().map_or(f64::NAN, |o| o.request[axis]);
                (total - e, total)
            }
            BreakPoint::RotorSpeed(i) => {
                let uc = cmd.rotor_speed_revps[i];
                cmd.rotor_speed_revps[i] = uc + e;
                (uc, uc + e)
            }
        };
        if t_s >= self.record_from_s - 1e-9 {
            self.t_s.push(t_s);
            self.u_c.push(uc);
            self.u.push(u);
        }
        cmd
    }

    fn mode(&self) -> &str {
        self.fbw.mode()
    }
}

/// Flies `scenario` (its initial condition, sensors and wind; its duration replaced by
/// the sweep's; the sensors' random errors removed unless [`SweepOptions::sensor_noise`])
/// with its FBW controller broken at `point`, and returns `L(jω)`.
pub fn sweep(scenario: &Scenario, point: BreakPoint, opts: &SweepOptions) -> Result<LoopResponse> {
    let bad = |key: &str, reason: String| Error::config(&scenario.path, key, reason);
    if scenario.controller_kind != "fbw" {
        return Err(bad(
            "controller.kind",
            format!(
                "loop margins need the FBW controller, not {:?}",
                scenario.controller_kind
            ),
        ));
    }
    let rotors = scenario.aircraft.model.rotors_used();
    match point {
        BreakPoint::Moment(a) if a > 2 => {
            return Err(bad(
                "break point",
                format!("moment axis {a} is not 0, 1 or 2"),
            ))
        }
        BreakPoint::RotorSpeed(i) if i >= rotors => {
            return Err(bad(
                "break point",
                format!(
                    "rotor{} does not exist: the aircraft has {rotors} rotors",
                    i + 1
                ),
            ))
        }
        _ => {}
    }
    if opts.period_ticks < 4 || opts.periods == 0 || opts.harmonics.is_empty() {
        return Err(bad(
            "sweep",
            "a period of ≥ 4 ticks, ≥ 1 period and ≥ 1 harmonic are needed".into(),
        ));
    }
    let period_s_ctl = scenario.plant_step_s * scenario.controller_steps as f64;
    if let Some(k) = opts.harmonics.iter().find(|k| 2 * **k >= opts.period_ticks) {
        return Err(bad(
            "sweep",
            format!("harmonic {k} is at or above the controller's Nyquist frequency"),
        ));
    }
    let fbw = FbwController::new(&scenario.aircraft, scenario.controller_mode, period_s_ctl)?;
    let period_s = opts.period_ticks as f64 * period_s_ctl;
    let amplitude = match point {
        // The moment per unit angular acceleration of the axis (its inertia).
        BreakPoint::Moment(axis) => {
            fbw.params().inner.rate.inertia_kgm2[(axis, axis)] * opts.moment_accel_radps2
        }
        BreakPoint::RotorSpeed(_) => opts.speed_revps,
    };
    let signal = Multisine::new(period_s, &opts.harmonics, amplitude);
    // The recorded window starts on a controller tick after the settling time.
    let record_from_s = (opts.settle_s / period_s_ctl).ceil() * period_s_ctl;
    let mut s = scenario.clone();
    if !opts.sensor_noise {
        s.sensors = s.sensors.without_random_errors();
    }
    s.duration_s = record_from_s + opts.periods as f64 * period_s + 0.5 * period_s_ctl;
    let mut c = Excited {
        fbw,
        point,
        signal: &signal,
        record_from_s,
        t_s: Vec::new(),
        u_c: Vec::new(),
        u: Vec::new(),
    };
    let outcome = run(&s, &mut c, &RunOptions::default())?;
    if let Some(d) = outcome.divergence {
        return Err(bad(
            "sweep",
            format!(
                "the excited run diverged at {:.2} s ({}): lower the amplitude",
                d.time_s, d.state
            ),
        ));
    }
    let n = opts.periods * opts.period_ticks;
    let take = |v: &[f64]| v[..n.min(v.len())].to_vec();
    let (t, uc, u) = (take(&c.t_s), take(&c.u_c), take(&c.u));
    if t.len() < n || uc.iter().chain(&u).any(|x| !x.is_finite()) {
        return Err(bad(
            "sweep",
            "the excited run gave too few or non-finite samples".into(),
        ));
    }
    Ok(broken_loop_response(
        point,
        &t,
        &uc,
        &u,
        signal.omega_radps(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A discrete loop with a closed-form response: an integrator behind a delay of d
    /// ticks, `L(z) = K T z^{−d} / (1 − z^{−1})`, closed and driven by the multisine.
    #[test]
    fn the_estimate_recovers_an_integrator_with_delay() {
        let (dt, kgain, d) = (0.01, 5.0, 3usize);
        let period_ticks = 1280;
        let harmonics = [1usize, 3, 10, 30, 60, 100, 150, 250];
        let sig = Multisine::new(period_ticks as f64 * dt, &harmonics, 1.0);
        let n = 4 * period_ticks;
        let (mut t, mut uc, mut u) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut acc = 0.0;
        for k in 0..n {
            t[k] = k as f64 * dt;
            if k >= d {
                acc += kgain * dt * u[k - d];
            }
            uc[k] = -acc;
            u[k] = uc[k] + sig.value(t[k]);
        }
        let from = 2 * period_ticks;
        let r = broken_loop_response(
            BreakPoint::Moment(0),
            &t[from..],
            &uc[from..],
            &u[from..],
            sig.omega_radps(),
        );
        for (w, l) in r.omega_radps.iter().zip(&r.l) {
            // L(e^{jωT}) = K T e^{−jωTd} / (1 − e^{−jωT}).
            let th = w * dt;
            let num = Complex {
                re: kgain * dt * (-(th * d as f64)).cos(),
                im: kgain * dt * (-(th * d as f64)).sin(),
            };
            let den = Complex {
                re: 1.0 - (-th).cos(),
                im: -(-th).sin(),
            };
            let exact = num.div(den);
            let err = ((l.re - exact.re).powi(2) + (l.im - exact.im).powi(2)).sqrt() / exact.abs();
            assert!(err < 1e-6, "ω {w}: {l:?} vs {exact:?}");
        }
        let m = r.margins();
        // |L| ≈ K/ω crosses 1 near 5 rad/s, where the phase is −90° − ω T (d − ½).
        assert!((m.gain_crossover_radps - 5.0).abs() < 0.5, "{m:?}");
        let pm_exact = 90.0 - (5.0 * dt * (d as f64 - 0.5)).to_degrees();
        assert!(
            (m.phase_margin_deg - pm_exact).abs() < 3.0,
            "{m:?} vs {pm_exact}"
        );
        // Phase crossover where ω T (d − ½) = π/2: ω = π/(2 · 0.025) ≈ 62.8 rad/s; the
        // gain there ≈ K T / (2 sin(ωT/2)).
        let wpc = PI / (2.0 * dt * (d as f64 - 0.5));
        let gm_exact = -20.0 * (kgain * dt / (2.0 * (wpc * dt / 2.0).sin())).log10();
        assert!(
            (m.phase_crossover_radps - wpc).abs() < 0.1 * wpc,
            "{m:?} vs {wpc}"
        );
        assert!(
            (m.gain_margin_db - gm_exact).abs() < 1.0,
            "{m:?} vs {gm_exact}"
        );
    }

    #[test]
    fn break_points_parse_and_name() {
        for n in ["roll", "pitch", "yaw", "rotor3"] {
            assert_eq!(BreakPoint::parse(n).unwrap().name(), n);
        }
        assert!(BreakPoint::parse("rotor0").is_none());
        assert!(BreakPoint::parse("flap").is_none());
    }
}
