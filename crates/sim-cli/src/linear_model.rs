//! Named linear models `ẋ = A x + B u`, `y = C x + D u` for chosen subsets of the
//! aircraft's states, inputs and outputs, and their modes (eigenvalues with faer).
//!
//! A and B come from [`fdm_core::linearize`]; C and D are central differences (with the
//! same Richardson step control) of the output quantities listed in [`OUTPUTS`].
//!
//! Modes: for each eigenvalue `λ = σ ± jω_d` of A: natural frequency `ω_n = |λ|`,
//! damping ratio `ζ = −σ / |λ|`, time constant `τ = −1/σ` for real roots (negative for
//! unstable ones), and the dominant states — the largest entries of the eigenvector after
//! scaling each state by a typical amplitude (1 m/s, 0.1 rad/s, 0.1 rad, 1 m, …) so
//! quantities of different units compare.
use crate::error::{Error, Result};
use fdm_core::flight_condition::Environment;
use fdm_core::linearize::{
    commands_of, input_name, input_of, linearize, state_name, Frame, LinInput, LinState,
    Linearization, OperatingPoint, LIN_INPUT_LEN, LIN_STATE_LEN,
};
use fdm_core::tiltrotor::TiltRotor;

/// Output quantities available for C and D, with their units.
pub const OUTPUTS: &[(&str, &str)] = &[
    ("airspeed", "m/s"),
    ("alpha", "rad"),
    ("beta", "rad"),
    ("altitude", "m"),
    ("climb_rate", "m/s"),
    ("load_factor_x", "-"),
    ("load_factor_y", "-"),
    ("load_factor_z", "-"),
    ("roll", "rad"),
    ("pitch", "rad"),
    ("yaw", "rad"),
    ("p", "rad/s"),
    ("q", "rad/s"),
    ("r", "rad/s"),
];

/// The name of linear state coordinate `i` (`u`, …, `rotor_speed[3]`, `tilt[0]`, …).
pub fn state_label(i: usize) -> (String, &'static str) {
    let (n, k, unit) = state_name(i);
    if k == usize::MAX {
        (n.to_string(), unit)
    } else {
        (format!("{n}[{k}]"), unit)
    }
}

/// The name of input coordinate `i`.
pub fn input_label(i: usize) -> (String, &'static str) {
    let (n, k, unit) = input_name(i);
    (format!("{n}[{k}]"), unit)
}

/// A dense row-major matrix.
pub type Rows = Vec<Vec<f64>>;

/// A named linear model.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// State names.
    pub states: Vec<String>,
    /// State units.
    pub state_units: Vec<String>,
    /// Input names.
    pub inputs: Vec<String>,
    /// Input units.
    pub input_units: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
    /// Output units.
    pub output_units: Vec<String>,
    /// A (states × states).
    pub a: Rows,
    /// B (states × inputs).
    pub b: Rows,
    /// C (outputs × states).
    pub c: Rows,
    /// D (outputs × inputs).
    pub d: Rows,
    /// The Richardson error estimate of A and B (largest entry difference).
    pub jacobian_error: f64,
}

/// One mode of a linear model.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Real part σ [1/s].
    pub real: f64,
    /// Imaginary part ω_d [rad/s] (the positive one of a pair).
    pub imag: f64,
    /// Natural frequency |λ| [rad/s].
    pub natural_frequency_radps: f64,
    /// Damping ratio −σ/|λ| [-] (1 for a stable real root, −1 for an unstable one).
    pub damping_ratio: f64,
    /// Time constant −1/σ \[s\] (infinite for σ = 0; negative when unstable).
    pub time_constant_s: f64,
    /// Dominant states, largest first, with their scaled eigenvector magnitudes.
    pub dominant: Vec<(String, f64)>,
}

impl Mode {
    /// True when the mode grows.
    pub fn unstable(&self) -> bool {
        self.real > 0.0
    }
}

fn resolve(
    names: &[String],
    label: &dyn Fn(usize) -> (String, &'static str),
    n: usize,
    what: &str,
) -> Result<Vec<usize>> {
    names
        .iter()
        .map(|name| {
            (0..n)
                .find(|&i| label(i).0 == *name)
                .ok_or_else(|| Error::Run(format!("unknown {what} {name:?}")))
        })
        .collect()
}

/// The output vector at a linear state and input.
fn outputs(
    ac: &TiltRotor,
    env: &Environment,
    frame: &Frame,
    op: &OperatingPoint,
    x: &LinState,
    u: &LinInput,
    which: &[usize],
) -> Vec<f64> {
    let s = frame.from_lin(x);
    let c = commands_of(u, &op.commands);
    let (_, out) = ac.derivative(env, &s.to_vector(), &c, &op.faults, &op.wind_ned_mps);
    let fc = &out.flight;
    let e = fc.q_nb.to_euler();
    let all = [
        fc.airspeed_mps,
        fc.alpha_rad,
        fc.beta_rad,
        fc.geodetic.altitude_m,
        -fc.v_ned_mps.z,
        out.load_factor_b.x,
        out.load_factor_b.y,
        out.load_factor_b.z,
        e.roll_rad,
        e.pitch_rad,
        e.yaw_rad,
        s.body.omega_b_radps.x,
        s.body.omega_b_radps.y,
        s.body.omega_b_radps.z,
    ];
    which.iter().map(|&i| all[i]).collect()
}

/// Central difference with Richardson extrapolation of a vector function along one
/// coordinate with step `h`.
fn richardson(f: &dyn Fn(f64) -> Vec<f64>, h: f64) -> Vec<f64> {
    let d = |h: f64| -> Vec<f64> {
        let (p, m) = (f(h), f(-h));
        p.iter().zip(&m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
    };
    let (d1, d2) = (d(h), d(0.5 * h));
    d1.iter()
        .zip(&d2)
        .map(|(a, b)| (4.0 * b - a) / 3.0)
        .collect()
}

impl LinearModel {
    /// Linearizes `ac` about `op` and keeps the named states, inputs and outputs (empty
    /// lists keep: the 12 rigid-body states, every input of the vehicle's rotors and
    /// surfaces, no outputs).
    pub fn build(
        ac: &TiltRotor,
        env: &Environment,
        op: &OperatingPoint,
        states: &[String],
        inputs: &[String],
        outputs_wanted: &[String],
    ) -> Result<Self> {
        let lin: Linearization = linearize(ac, env, op);
        let nr = ac.rotors_used();
        let ns = ac.surface_count();
        let default_inputs: Vec<usize> = (0..LIN_INPUT_LEN)
            .filter(|&i| {
                let (_, k, _) = input_name(i);
                match input_name(i).0 {
                    "surface_cmd" => k < ns,
                    _ => k < nr,
                }
            })
            .collect();
        let xs = if states.is_empty() {
            (0..12).collect()
        } else {
            resolve(states, &state_label, LIN_STATE_LEN, "state")?
        };
        let us = if inputs.is_empty() {
            default_inputs
        } else {
            resolve(inputs, &input_label, LIN_INPUT_LEN, "input")?
        };
        let ys: Vec<usize> = outputs_wanted
            .iter()
            .map(|n| {
                OUTPUTS.iter().position(|(o, _)| o == n).ok_or_else(|| {
                    Error::Run(format!(
                        "unknown output {n:?}; known: {}",
                        OUTPUTS.iter().map(|o| o.0).collect::<Vec<_>>().join(", ")
                    ))
                })
            })
            .collect::<Result<_>>()?;
        let a = xs
            .iter()
            .map(|&r| xs.iter().map(|&c| lin.a[(r, c)]).collect())
            .collect();
        let b = xs
            .iter()
            .map(|&r| us.iter().map(|&c| lin.b[(r, c)]).collect())
            .collect();
        // C and D by differences of the outputs.
        let frame = Frame::at(env, &op.state);
        let x0 = frame.to_lin(&op.state);
        let u0 = input_of(&op.commands);
        let mut c = vec![vec![0.0; xs.len()]; ys.len()];
        let mut d = vec![vec![0.0; us.len()]; ys.len()];
        if !ys.is_empty() {
            for (j, &xi) in xs.iter().enumerate() {
                let col = richardson(
                    &|h| {
                        let mut x = x0;
                        x[xi] += h;
                        outputs(ac, env, &frame, op, &x, &u0, &ys)
                    },
                    1e-4,
                );
                for (r, v) in col.iter().enumerate() {
                    c[r][j] = *v;
                }
            }
            for (j, &ui) in us.iter().enumerate() {
                let col = richardson(
                    &|h| {
                        let mut u = u0;
                        u[ui] += h;
                        outputs(ac, env, &frame, op, &x0, &u, &ys)
                    },
                    1e-4,
                );
                for (r, v) in col.iter().enumerate() {
                    d[r][j] = *v;
                }
            }
        }
        Ok(Self {
            states: xs.iter().map(|&i| state_label(i).0).collect(),
            state_units: xs.iter().map(|&i| state_label(i).1.to_string()).collect(),
            inputs: us.iter().map(|&i| input_label(i).0).collect(),
            input_units: us.iter().map(|&i| input_label(i).1.to_string()).collect(),
            outputs: ys.iter().map(|&i| OUTPUTS[i].0.to_string()).collect(),
            output_units: ys.iter().map(|&i| OUTPUTS[i].1.to_string()).collect(),
            a,
            b,
            c,
            d,
            jacobian_error: lin.a_error.max(lin.b_error),
        })
    }

    /// Eigenvalues of A (faer), one entry per real root or complex pair, sorted by
    /// natural frequency.
    pub fn modes(&self) -> Result<Vec<Mode>> {
        let n = self.a.len();
        if n == 0 {
            return Ok(Vec::new());
        }
        let m = faer::Mat::<f64>::from_fn(n, n, |i, j| self.a[i][j]);
        let eig = m
            .eigen()
            .map_err(|e| Error::Run(format!("eigen-decomposition failed: {e:?}")))?;
        let s = eig.S();
        let u = eig.U();
        let typical: Vec<f64> = self
            .states
            .iter()
            .map(|name| match name.as_str() {
                "u" | "v" | "w" => 1.0,
                "p" | "q" | "r" => 0.1,
                "phi" | "theta" | "psi" => 0.1,
                "north" | "east" | "down" => 1.0,
                n if n.starts_with("rotor_speed") => 10.0,
                _ => 0.1,
            })
            .collect();
        let mut modes = Vec::new();
        for k in 0..n {
            let lam = s.column_vector()[k];
            let (re, im) = (lam.re, lam.im);
            if im < -1e-12 {
                continue; // the conjugate of a pair already listed
            }
            let mag = (re * re + im * im).sqrt();
            let mut dom: Vec<(String, f64)> = (0..n)
                .map(|i| {
                    let z = u[(i, k)];
                    ((z.re * z.re + z.im * z.im).sqrt() / typical[i], i)
                })
                .map(|(v, i)| (self.states[i].clone(), v))
                .collect();
            let top = dom.iter().map(|d| d.1).fold(0.0, f64::max).max(1e-300);
            dom.iter_mut().for_each(|d| d.1 /= top);
            dom.sort_by(|a, b| b.1.total_cmp(&a.1));
            dom.retain(|d| d.1 >= 0.3);
            dom.truncate(3);
            modes.push(Mode {
                real: re,
                imag: im.abs(),
                natural_frequency_radps: mag,
                damping_ratio: if mag > 0.0 { -re / mag } else { 0.0 },
                time_constant_s: if re != 0.0 { -1.0 / re } else { f64::INFINITY },
                dominant: dom,
            });
        }
        modes.sort_by(|a, b| {
            a.natural_frequency_radps
                .total_cmp(&b.natural_frequency_radps)
        });
        Ok(modes)
    }

    /// A text table of the modes.
    pub fn modes_table(modes: &[Mode]) -> String {
        use std::fmt::Write as _;
        let mut s = format!(
            "{:>24} {:>10} {:>10} {:>10}  dominant states\n",
            "eigenvalue", "ω_n rad/s", "ζ", "τ s"
        );
        for m in modes {
            let ev = if m.imag > 0.0 {
                format!("{:.4} ± {:.4}j", m.real, m.imag)
            } else {
                format!("{:.4}", m.real)
            };
            let tau = if m.imag > 0.0 || !m.time_constant_s.is_finite() {
                "-".to_string()
            } else {
                format!("{:.3}", m.time_constant_s)
            };
            let dom: Vec<String> = m
                .dominant
                .iter()
                .map(|(n, v)| format!("{n} {v:.2}"))
                .collect();
            let _ = writeln!(
                s,
                "{:>24} {:>10.4} {:>10.3} {:>10}  {}{}",
                ev,
                m.natural_frequency_radps,
                m.damping_ratio,
                tau,
                dom.join(", "),
                if m.unstable() { "  (unstable)" } else { "" }
            );
        }
        s
    }
}
