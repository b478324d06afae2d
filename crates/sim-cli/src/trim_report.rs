//! Running trims and printing them (`tiltsim trim`, `tiltsim linearize`).
//!
//! [`trim`] builds a preset problem ([`crate::trim_presets`]), solves it and evaluates the
//! model once more at the result, so that thrusts, angles of attack and load factors can
//! be printed. [`format_trim`] prints the trimmed state and inputs: per rotor the speed in
//! rpm and rev/s (and the share of the motor's maximum), tilt in degrees, thrust; surfaces
//! in degrees; pitch, roll, yaw, α, β; the residual, iterations and active bounds. A
//! failed trim prints the same for the best point found, headed by the reason
//! ([`failure_reason`]) and the diagnostics of [`diagnose`]: which unknowns affect no
//! residual and which residuals no unknown affects (from the Jacobian at the best point).
//!
//! [`format_linear_model`] prints A, B, C, D with the state, input and output names and
//! units; [`linear_model_json`] is the same as JSON.
use crate::aircraft_file::Aircraft;
use crate::error::{Error, Result};
use crate::linear_model::{LinearModel, Mode};
use crate::trim_presets::{build, display_value, PresetProblem, TrimRequest, RESIDUAL_NAMES};
use fdm_core::linearize::OperatingPoint;
use fdm_core::tiltrotor::Outputs;
use fdm_core::trim::{Status, TrimResult, Unknown};
use fdm_core::Vector3;
use std::fmt::Write;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// A Jacobian column (or row) whose entries are all below this is "no effect".
pub const NO_EFFECT: f64 = 1e-9;

/// A solved (or failed) trim and the model outputs at its point.
#[derive(Clone, Debug)]
pub struct TrimOutcome {
    /// What was asked.
    pub request: TrimRequest,
    /// The problem solved.
    pub problem: PresetProblem,
    /// The solver's result (the best point found when it failed).
    pub result: TrimResult,
    /// Model outputs at the result's state and commands.
    pub outputs: Outputs,
}

impl TrimOutcome {
    /// True when the solver converged.
    pub fn converged(&self) -> bool {
        self.result.status == Status::Converged
    }

    /// The operating point of the result, for linearization.
    pub fn operating_point(&self) -> OperatingPoint {
        OperatingPoint {
            state: self.result.state,
            commands: self.result.commands,
            faults: self.problem.problem.faults,
            wind_ned_mps: Vector3::zeros(),
        }
    }

    /// Peak rotor speed as a share of each motor's maximum \[-\].
    pub fn peak_speed_fraction(&self, a: &Aircraft) -> f64 {
        (0..a.model.rotors_used())
            .map(|i| {
                self.result.state.rotor_speed_revps[i] / a.model.rotors[i].motor.max_speed_revps
            })
            .fold(0.0, f64::max)
    }
}

/// Solves the trim of `req` for `a`.
pub fn trim(a: &Aircraft, req: &TrimRequest) -> Result<TrimOutcome> {
    trim_from(a, req, None)
}

/// Solves the trim of `req` for `a`, starting the unknowns at `initial` when given (a
/// warm start from a neighbouring trim of the same preset; values are clamped to the
/// bounds, and ignored when their count does not match).
pub fn trim_from(a: &Aircraft, req: &TrimRequest, initial: Option<&[f64]>) -> Result<TrimOutcome> {
    let mut problem = build(a, req)?;
    let p = &mut problem.problem;
    if let Some(init) = initial {
        if init.len() == p.unknown_count && init.iter().all(|v| v.is_finite()) {
            for (k, v) in init.iter().enumerate() {
                p.initial[k] = v.clamp(p.lower[k], p.upper[k]);
            }
        }
    }
    let result = problem.problem.solve(&a.model, &problem.env);
    let (_, outputs) = a.model.derivative(
        &problem.env,
        &result.state.to_vector(),
        &result.commands,
        &problem.problem.faults,
        &Vector3::zeros(),
    );
    Ok(TrimOutcome {
        request: req.clone(),
        problem,
        result,
        outputs,
    })
}

/// Names of the residuals the problem balances, in order.
pub fn residual_names(o: &TrimOutcome) -> Vec<&'static str> {
    let mask = o.problem.problem.residuals.mask;
    (0..7)
        .filter(|i| mask & (1 << i) != 0)
        .map(|i| RESIDUAL_NAMES[i].0)
        .collect()
}

/// Which unknowns ended on a bound, as `label (lower|upper bound v unit)`.
pub fn active_bounds(o: &TrimOutcome) -> Vec<String> {
    let p = &o.problem.problem;
    (0..p.unknown_count)
        .filter(|&k| o.result.active[k])
        .map(|k| {
            let v = o.result.values[k];
            let which = if (v - p.lower[k]).abs() <= (p.upper[k] - v).abs() {
                "lower"
            } else {
                "upper"
            };
            format!(
                "{} at its {which} bound {:.3} {}",
                o.problem.labels[k],
                display_value(&p.unknowns[k], v),
                o.problem.units[k]
            )
        })
        .collect()
}

/// Why a trim failed, in a few words plus detail (empty when it converged).
pub fn failure_reason(o: &TrimOutcome) -> String {
    let bounds = active_bounds(o);
    match o.result.status {
        Status::Converged => String::new(),
        Status::SingularJacobian => {
            "singular Jacobian: the unknowns do not affect the residuals".into()
        }
        Status::NoProgress if !bounds.is_empty() => format!(
            "bound hit: no step reduced the residual with {}",
            bounds.join(", ")
        ),
        Status::NoProgress => {
            "no progress: no step reduced the residual (the condition may be out of reach)".into()
        }
        Status::MaxIterations => format!(
            "no convergence within {} iterations",
            o.problem.problem.settings.max_iterations
        ),
        Status::InvalidProblem => {
            "invalid problem (no unknowns, bad bounds or non-finite values)".into()
        }
    }
}

/// Diagnostics from the Jacobian at the result: unknowns that affect no residual, and
/// residuals that no unknown affects while they are not balanced.
pub fn diagnose(a: &Aircraft, o: &TrimOutcome) -> Vec<String> {
    let p = &o.problem.problem;
    let k = p.unknown_count;
    let m = p.residual_count();
    let j = p.jacobian_at(&a.model, &o.problem.env, &o.result.values[..k]);
    let names = residual_names(o);
    let mut out = Vec::new();
    for c in 0..k {
        let col = (0..m).map(|r| j[(r, c)].abs()).fold(0.0, f64::max);
        if col <= NO_EFFECT {
            out.push(format!(
                "unknown {:?} does not affect any residual",
                o.problem.labels[c]
            ));
        }
    }
    for (r, name) in names.iter().enumerate().take(m) {
        let row = (0..k).map(|c| j[(r, c)].abs()).fold(0.0, f64::max);
        if row <= NO_EFFECT && o.result.residual[r].abs() > p.settings.tolerance {
            out.push(format!(
                "residual {name} = {:.3e} is not affected by any unknown",
                o.result.residual[r]
            ));
        }
    }
    out
}

fn status_word(s: Status) -> &'static str {
    match s {
        Status::Converged => "converged",
        Status::SingularJacobian => "FAILED (singular Jacobian)",
        Status::NoProgress => "FAILED (no progress)",
        Status::MaxIterations => "FAILED (iteration limit)",
        Status::InvalidProblem => "FAILED (invalid problem)",
    }
}

/// The trim as printed by `tiltsim trim` (see the module header).
pub fn format_trim(a: &Aircraft, o: &TrimOutcome) -> String {
    let mut s = String::new();
    let r = &o.result;
    let req = &o.request;
    let p = &o.problem.problem;
    let fc = &o.outputs.flight;
    let e = fc.q_nb.to_euler();
    let _ = writeln!(s, "Trim: {} ({})", a.name(), a.path.display());
    let _ = writeln!(
        s,
        "  preset {}: airspeed {:.2} m/s, climb {:.2} m/s, vertical accel {:.2} m/s², turn rate {:.3} deg/s, altitude {:.1} m",
        req.preset.name(),
        p.condition.airspeed_mps,
        p.condition.climb_rate_mps,
        -p.condition.accel_ned_mps2.z + 0.0,
        o.problem.turn_rate_radps / DEG,
        p.condition.altitude_m
    );
    if !req.failed_rotors.is_empty() {
        let names: Vec<String> = req
            .failed_rotors
            .iter()
            .map(|&i| format!("{} ({})", i + 1, a.rotors[i].name))
            .collect();
        let _ = writeln!(
            s,
            "  failed rotors held at {:.1} rpm: {}",
            req.failed_speed_revps * 60.0,
            names.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "Status: {} after {} iterations ({} model evaluations); residual ‖S‖₂ = {:.3e} (accelerations over g; angular accelerations in rad/s² × 1 s)",
        status_word(r.status),
        r.iterations,
        r.evaluations,
        r.residual_norm
    );
    if !o.converged() {
        let _ = writeln!(s, "  reason: {}", failure_reason(o));
        for d in diagnose(a, o) {
            let _ = writeln!(s, "  diagnostic: {d}");
        }
        let _ = writeln!(s, "  (the values below are the best point found)");
    }
    let _ = writeln!(
        s,
        "\nAttitude: pitch {:+.4}°, roll {:+.4}°, yaw {:+.4}°; α {:+.4}°, β {:+.4}°; airspeed {:.3} m/s",
        e.pitch_rad / DEG,
        e.roll_rad / DEG,
        e.yaw_rad / DEG,
        fc.alpha_rad / DEG,
        fc.beta_rad / DEG,
        fc.airspeed_mps
    );
    let _ = writeln!(
        s,
        "Load factors: airframe η = {:.4}, propellers η = {:.4} (lift along local up over weight)",
        o.outputs.airframe_load_factor, o.outputs.propeller_load_factor
    );
    let _ = writeln!(
        s,
        "\nRotors\n   #  name                     speed_rpm  speed_revps  of_max   tilt_deg   thrust_N  state"
    );
    let mut total = 0.0;
    for (i, info) in a.rotors.iter().enumerate().take(a.model.rotors_used()) {
        let n = r.state.rotor_speed_revps[i];
        let t = o.outputs.rotor[i].thrust_n;
        total += t;
        let unknown = (0..p.unknown_count).any(|k| match p.unknowns[k] {
            Unknown::RotorSpeed(mk) => mk & (1 << i) != 0,
            _ => false,
        });
        let state = if req.failed_rotors.contains(&i) {
            "failed"
        } else if unknown {
            "trimmed"
        } else {
            "held"
        };
        let _ = writeln!(
            s,
            "  {:>2}  {:<24} {:9.2}  {:11.4}  {:5.1} %  {:8.3}  {:9.2}  {}",
            i + 1,
            info.name,
            n * 60.0,
            n,
            100.0 * n / a.model.rotors[i].motor.max_speed_revps,
            r.state.tilt_rad[i] / DEG,
            t,
            state
        );
    }
    let weight = o.outputs.mass.mass_kg * fc.gravitation_b_mps2.norm();
    let _ = writeln!(
        s,
        "  total thrust {:.2} N; weight {:.2} N (mass {:.3} kg)",
        total, weight, o.outputs.mass.mass_kg
    );
    if a.model.surface_count() > 0 {
        let _ = writeln!(s, "\nSurfaces");
        for (j, name) in a.surface_names.iter().enumerate() {
            let _ = writeln!(s, "  {:<24} {:+9.4}°", name, r.state.surface_rad[j] / DEG);
        }
    }
    let _ = writeln!(
        s,
        "\nUnknowns                                            value          bounds"
    );
    for k in 0..p.unknown_count {
        let u = &p.unknowns[k];
        let _ = writeln!(
            s,
            "  {:<44} {:12.4} {:<4} [{:.2}, {:.2}]{}",
            o.problem.labels[k],
            display_value(u, r.values[k]),
            o.problem.units[k],
            display_value(u, p.lower[k]),
            display_value(u, p.upper[k]),
            if r.active[k] { "  (on bound)" } else { "" }
        );
    }
    let names = residual_names(o);
    let res: Vec<String> = names
        .iter()
        .zip(&r.residual[..r.residual_count])
        .map(|(n, v)| format!("{n} {v:+.2e}"))
        .collect();
    let _ = writeln!(s, "\nResiduals: {}", res.join(", "));
    let bounds = active_bounds(o);
    let _ = writeln!(
        s,
        "Active bounds: {}",
        if bounds.is_empty() {
            "none".to_string()
        } else {
            bounds.join("; ")
        }
    );
    s
}

/// Turns a failed trim into the error the binary reports (exit code 1).
pub fn require_converged(a: &Aircraft, o: &TrimOutcome) -> Result<()> {
    if o.converged() {
        return Ok(());
    }
    let mut msg = format!("trim failed: {}", failure_reason(o));
    for d in diagnose(a, o) {
        msg.push_str("; ");
        msg.push_str(&d);
    }
    msg.push_str(&format!("; best residual {:.3e}", o.result.residual_norm));
    Err(Error::Run(msg))
}

fn matrix_text(s: &mut String, title: &str, rows: &[String], cols: &[String], m: &[Vec<f64>]) {
    let _ = writeln!(s, "\n{title}");
    if rows.is_empty() || cols.is_empty() {
        let _ = writeln!(s, "  (empty)");
        return;
    }
    let w = rows
        .iter()
        .map(|r| r.chars().count())
        .max()
        .unwrap_or(0)
        .max(6);
    let widths: Vec<usize> = cols.iter().map(|c| c.chars().count().max(12)).collect();
    let _ = write!(s, "  {:<w$}", "");
    for (c, cw) in cols.iter().zip(&widths) {
        let _ = write!(s, " {c:>cw$}");
    }
    let _ = writeln!(s);
    for (r, row) in rows.iter().zip(m) {
        let _ = write!(s, "  {r:<w$}");
        for (v, cw) in row.iter().zip(&widths) {
            let _ = write!(s, " {v:>cw$.5e}");
        }
        let _ = writeln!(s);
    }
}

/// A, B (and C, D when outputs were asked for) with names and units, then the modes.
pub fn format_linear_model(lm: &LinearModel, modes: &[Mode]) -> String {
    let with_unit = |n: &[String], u: &[String]| -> Vec<String> {
        n.iter().zip(u).map(|(n, u)| format!("{n} [{u}]")).collect()
    };
    let xs = with_unit(&lm.states, &lm.state_units);
    let us = with_unit(&lm.inputs, &lm.input_units);
    let ys = with_unit(&lm.outputs, &lm.output_units);
    let dots: Vec<String> = lm
        .states
        .iter()
        .zip(&lm.state_units)
        .map(|(n, u)| format!("d{n}/dt [{u}/s]"))
        .collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Linear model: {} states, {} inputs, {} outputs (Richardson error estimate {:.2e})",
        lm.states.len(),
        lm.inputs.len(),
        lm.outputs.len(),
        lm.jacobian_error
    );
    let _ = writeln!(s, "states:  {}", xs.join(", "));
    let _ = writeln!(s, "inputs:  {}", us.join(", "));
    if !ys.is_empty() {
        let _ = writeln!(s, "outputs: {}", ys.join(", "));
    }
    matrix_text(
        &mut s,
        "A = ∂ẋ/∂x (rows ẋ, columns x)",
        &dots,
        &lm.states,
        &lm.a,
    );
    matrix_text(
        &mut s,
        "B = ∂ẋ/∂u (rows ẋ, columns u)",
        &dots,
        &lm.inputs,
        &lm.b,
    );
    if !ys.is_empty() {
        matrix_text(&mut s, "C = ∂y/∂x", &ys, &lm.states, &lm.c);
        matrix_text(&mut s, "D = ∂y/∂u", &ys, &lm.inputs, &lm.d);
    }
    let _ = writeln!(s, "\nModes (eigenvalues of A)");
    s.push_str(&LinearModel::modes_table(modes));
    s
}

/// The linear model and its modes as JSON.
pub fn linear_model_json(
    lm: &LinearModel,
    modes: &[Mode],
    trim: &TrimOutcome,
) -> serde_json::Value {
    let names = |n: &[String], u: &[String]| -> Vec<serde_json::Value> {
        n.iter()
            .zip(u)
            .map(|(n, u)| serde_json::json!({"name": n, "unit": u}))
            .collect()
    };
    let modes: Vec<serde_json::Value> = modes
        .iter()
        .map(|m| {
            serde_json::json!({
                "real": m.real,
                "imag": m.imag,
                "natural_frequency_radps": m.natural_frequency_radps,
                "damping_ratio": m.damping_ratio,
                "time_constant_s": if m.time_constant_s.is_finite() { serde_json::json!(m.time_constant_s) } else { serde_json::Value::Null },
                "unstable": m.unstable(),
                "dominant": m.dominant.iter().map(|(n, v)| serde_json::json!([n, v])).collect::<Vec<_>>(),
            })
        })
        .collect();
    let st = &trim.result.state;
    serde_json::json!({
        "trim": {
            "preset": trim.request.preset.name(),
            "airspeed_mps": trim.problem.problem.condition.airspeed_mps,
            "altitude_m": trim.problem.problem.condition.altitude_m,
            "residual_norm": trim.result.residual_norm,
            "rotor_speed_revps": st.rotor_speed_revps,
            "tilt_rad": st.tilt_rad,
            "surface_rad": st.surface_rad,
        },
        "states": names(&lm.states, &lm.state_units),
        "inputs": names(&lm.inputs, &lm.input_units),
        "outputs": names(&lm.outputs, &lm.output_units),
        "a": lm.a,
        "b": lm.b,
        "c": lm.c,
        "d": lm.d,
        "jacobian_error": lm.jacobian_error,
        "modes": modes,
    })
}
