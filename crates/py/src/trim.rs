//! The trim presets of `tiltsim trim` from Python: [`trim`] returns a [`TrimResult`] or
//! raises `TrimError` carrying the best point found.
//!
//! Only argument conversion lives here: the trim is `sim_cli::trim_report::trim` (the
//! presets of `sim_cli::trim_presets`, solved by `fdm_core::trim`), the report is
//! `sim_cli::trim_report::format_trim`.
//!
//! Python names follow the trim request (`sim_cli::trim_presets::TrimRequest`) with the
//! unit in the name: angles in degrees (`tilt_deg`, `bank_deg`, `turn_rate_degps`,
//! `max_pitch_deg`), everything else SI. Rotors are numbered from 1 as in the
//! `tiltsim trim` report and `--fail-rotor` (rotor `k` is `Aircraft.rotor_names[k - 1]`),
//! or named. Invalid arguments raise `ValueError` (`TypeError` for a wrong type) whose
//! message starts with the Python parameter name; the helpers here are shared by
//! [`crate::linear`] and [`crate::envelope`].
use crate::aircraft::{array, Aircraft};
use crate::{to_py_err, TrimError};
use fdm_core::trim::{Settings, Status};
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};
use sim_cli::aircraft_file::Aircraft as AircraftModel;
use sim_cli::trim_presets::{
    display_value, Preset, TiltSetting, TrimRequest, DEFAULT_MAX_PITCH_RAD,
};
use sim_cli::trim_report::{
    active_bounds, diagnose, failure_reason, format_trim, residual_names, trim as run_trim,
    TrimOutcome,
};
use sim_cli::Error;
use std::path::PathBuf;

/// The default `max_pitch_deg` of [`trim`] and [`crate::envelope::envelope`]: `tiltsim trim`'s default,
/// written as the literal `15.0` in their signatures so that Python shows it (the
/// assertion below stops the build if the two part).
const DEFAULT_MAX_PITCH_DEG: f64 = 15.0;
const _: () =
    assert!(DEFAULT_MAX_PITCH_DEG * (std::f64::consts::PI / 180.0) == DEFAULT_MAX_PITCH_RAD);
/// Most Newton iterations a caller may ask for.
const MAX_ITERATIONS: i64 = 100_000;

/// The `tiltsim` command-line option of a trim request field and the Python parameter
/// that sets it (for error messages of the shared request validation).
const OPTION_NAMES: [(&str, &str); 12] = [
    ("--preset climb or level", "preset='climb' or 'level'"),
    ("--preset", "preset"),
    ("--speed", "speed_mps"),
    ("--climb", "climb_mps"),
    ("--accel", "vertical_accel_mps2"),
    ("--tilt-deg", "tilt_deg"),
    ("--turn-rate", "turn_rate_degps"),
    ("--bank-deg", "bank_deg"),
    ("--altitude", "altitude_m"),
    ("--fail-rotor", "failed_rotors"),
    ("--max-pitch-deg", "max_pitch_deg"),
    ("speed_groups", "speed_groups"),
];

/// The Python error of a trim-request error: `Config` errors of the command-line
/// validation become `ValueError`s named after the Python parameter (`rename` maps
/// option names to parameter names where a caller's differ, e.g. the envelope's
/// `tilts_deg`); everything else keeps its tiltsim class.
pub(crate) fn request_error(e: Error, rename: &[(&str, &str)]) -> PyErr {
    match e {
        Error::Config { file, key, reason } if file.as_os_str() == "<command line>" => {
            let python = |text: &str| -> String {
                let mut t = text.to_string();
                for (option, param) in rename.iter().chain(OPTION_NAMES.iter()) {
                    t = t.replace(option, param);
                }
                t
            };
            PyValueError::new_err(format!("{}: {}", python(&key), python(&reason)))
        }
        e => to_py_err(e),
    }
}

pub(crate) fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default()
}

/// `v` when it is finite, else a `ValueError` naming `what`.
pub(crate) fn finite(what: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{what} is {v} (must be a finite number)"
        )))
    }
}

/// The aircraft argument: a `tiltsim.Aircraft`, or a path to load (`ConfigError`,
/// `FileError` as `Aircraft(path)`).
pub(crate) fn aircraft_arg<'py>(arg: &Bound<'py, PyAny>) -> PyResult<Bound<'py, Aircraft>> {
    let py = arg.py();
    if let Ok(a) = arg.downcast::<Aircraft>() {
        return Ok(a.clone());
    }
    let path: PathBuf = arg.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "aircraft: expected a tiltsim.Aircraft or a path (str or os.PathLike), not {}",
            type_name(arg)
        ))
    })?;
    Bound::new(py, Aircraft::new(py, path)?)
}

/// The 0-based index of one rotor reference: a number from 1 or a rotor name.
fn rotor_index(a: &AircraftModel, item: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    let n = a.model.rotors_used();
    let names: Vec<&str> = a.rotors.iter().take(n).map(|r| r.name.as_str()).collect();
    if let Ok(name) = item.downcast::<PyString>() {
        let name = name.to_cow()?;
        return names.iter().position(|r| *r == name).ok_or_else(|| {
            PyValueError::new_err(format!(
                "{what}: no rotor named '{name}' (rotors: {})",
                names.join(", ")
            ))
        });
    }
    if item.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected rotor numbers (1 … {n}) or names, got a bool"
        )));
    }
    let k: i64 = item.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected rotor numbers (1 … {n}) or names, got {}",
            type_name(item)
        ))
    })?;
    if k < 1 || k > n as i64 {
        return Err(PyValueError::new_err(format!(
            "{what}: rotor {k} does not exist: rotors are numbered 1 … {n} (as in the trim \
             report; rotor k is Aircraft.rotor_names[k - 1])"
        )));
    }
    Ok(k as usize - 1)
}

/// A list of rotor references (a single number or name is a list of one); no repeats.
fn rotor_list(a: &AircraftModel, arg: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<usize>> {
    let items: Vec<Bound<'_, PyAny>> =
        if arg.is_instance_of::<PyString>() || arg.extract::<i64>().is_ok() {
            vec![arg.clone()]
        } else {
            arg.try_iter()
                .map_err(|_| {
                    PyTypeError::new_err(format!(
                        "{what}: expected a sequence of rotor numbers or names, not {}",
                        type_name(arg)
                    ))
                })?
                .collect::<PyResult<_>>()?
        };
    let mut out: Vec<usize> = Vec::with_capacity(items.len());
    for item in &items {
        let i = rotor_index(a, item, what)?;
        if out.contains(&i) {
            return Err(PyValueError::new_err(format!(
                "{what}: rotor {} ({}) is listed twice",
                i + 1,
                a.rotors[i].name
            )));
        }
        out.push(i);
    }
    Ok(out)
}

/// The tilt setting of `tilt_deg`: `None` (the preset's default), `"free"` or degrees.
fn tilt_setting(arg: Option<&Bound<'_, PyAny>>) -> PyResult<TiltSetting> {
    let Some(arg) = arg else {
        return Ok(TiltSetting::Default);
    };
    if let Ok(s) = arg.downcast::<PyString>() {
        let s = s.to_cow()?;
        return if s.trim() == "free" {
            Ok(TiltSetting::Free)
        } else {
            Err(PyValueError::new_err(format!(
                "tilt_deg: expected degrees, 'free' or None, got '{s}'"
            )))
        };
    }
    let deg: f64 = arg.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "tilt_deg: expected degrees (float), 'free' or None, not {}",
            type_name(arg)
        ))
    })?;
    Ok(TiltSetting::Given(finite("tilt_deg", deg)?.to_radians()))
}

pub(crate) fn status_name(s: Status) -> &'static str {
    match s {
        Status::Converged => "converged",
        Status::SingularJacobian => "singular_jacobian",
        Status::NoProgress => "no_progress",
        Status::MaxIterations => "max_iterations",
        Status::InvalidProblem => "invalid_problem",
    }
}

/// A trimmed (or, in `TrimError.best`, the best) point and everything known about it.
#[pyclass(frozen, module = "tiltsim._tiltsim")]
pub(crate) struct TrimResult {
    pub(crate) aircraft: Py<Aircraft>,
    pub(crate) outcome: TrimOutcome,
}

impl TrimResult {
    pub(crate) fn model(&self) -> &AircraftModel {
        self.aircraft.get().model()
    }

    fn n(&self) -> usize {
        self.model().model.rotors_used()
    }
}

#[pymethods]
impl TrimResult {
    /// The aircraft trimmed.
    #[getter]
    fn aircraft(&self, py: Python<'_>) -> Py<Aircraft> {
        self.aircraft.clone_ref(py)
    }

    /// The preset: `hover`, `climb`, `level` or `turn`.
    #[getter]
    fn preset(&self) -> &'static str {
        self.outcome.request.preset.name()
    }

    /// The solver's status: `converged`, `singular_jacobian`, `no_progress`,
    /// `max_iterations` or `invalid_problem`.
    #[getter]
    fn status(&self) -> &'static str {
        status_name(self.outcome.result.status)
    }

    /// True when the solver converged.
    #[getter]
    fn converged(&self) -> bool {
        self.outcome.converged()
    }

    /// Why the trim failed, as `tiltsim trim` prints it (empty when it converged).
    #[getter]
    fn reason(&self) -> String {
        failure_reason(&self.outcome)
    }

    /// Diagnostics from the Jacobian at the point: unknowns that affect no residual and
    /// unbalanced residuals that no unknown affects (empty for a healthy trim).
    #[getter]
    fn diagnostics(&self) -> Vec<String> {
        diagnose(self.model(), &self.outcome)
    }

    /// The flight condition: `airspeed_mps`, `climb_mps`, `vertical_accel_mps2`,
    /// `turn_rate_degps`, `altitude_m`.
    #[getter]
    fn condition<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.outcome.problem.problem.condition;
        let d = PyDict::new(py);
        d.set_item("airspeed_mps", c.airspeed_mps)?;
        d.set_item("climb_mps", c.climb_rate_mps)?;
        d.set_item("vertical_accel_mps2", -c.accel_ned_mps2.z + 0.0)?;
        d.set_item(
            "turn_rate_degps",
            self.outcome.problem.turn_rate_radps.to_degrees(),
        )?;
        d.set_item("altitude_m", c.altitude_m)?;
        Ok(d)
    }

    /// Failed rotors, numbered from 1.
    #[getter]
    fn failed_rotors(&self) -> Vec<usize> {
        self.outcome
            .request
            .failed_rotors
            .iter()
            .map(|i| i + 1)
            .collect()
    }

    /// The packed aircraft state (37 entries, ordered as `STATE_NAMES`): flat Earth with
    /// the NED origin at sea level, so `pos_e_m_z = −altitude`.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array(py, self.outcome.result.state.to_vector().as_slice())
    }

    /// The state as the `state` mapping of `Aircraft.derivative` (`pos_ned_m`, `q_nb`,
    /// `v_b_mps`, `omega_b_radps`, `rotor_speed_revps`, `tilt_rad`, `surface_rad`), for
    /// `aircraft.derivative(r.state_dict, r.commands)` with the default flat Earth and
    /// origin at sea level: the trim's world.
    #[getter]
    fn state_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.outcome.result.state;
        let q = s.body.q_eb;
        let (n, ns) = (self.n(), self.model().model.surface_count());
        let d = PyDict::new(py);
        d.set_item("pos_ned_m", array(py, s.body.pos_e_m.as_slice()))?;
        d.set_item("q_nb", array(py, &[q.w, q.x, q.y, q.z]))?;
        d.set_item("v_b_mps", array(py, s.body.v_b_mps.as_slice()))?;
        d.set_item("omega_b_radps", array(py, s.body.omega_b_radps.as_slice()))?;
        d.set_item("rotor_speed_revps", array(py, &s.rotor_speed_revps[..n]))?;
        d.set_item("tilt_rad", array(py, &s.tilt_rad[..n]))?;
        d.set_item("surface_rad", array(py, &s.surface_rad[..ns]))?;
        Ok(d)
    }

    /// The commands (equal to the actuator states: steady actuators), as the `commands`
    /// mapping of `Aircraft.derivative`: `rotor_speed_revps`, `tilt_rad` (one per rotor)
    /// and `surface_rad` (one per surface).
    #[getter]
    fn commands<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.outcome.result.commands;
        let (n, ns) = (self.n(), self.model().model.surface_count());
        let d = PyDict::new(py);
        d.set_item("rotor_speed_revps", array(py, &c.rotor_speed_revps[..n]))?;
        d.set_item("tilt_rad", array(py, &c.tilt_rad[..n]))?;
        d.set_item("surface_rad", array(py, &c.surface_rad[..ns]))?;
        Ok(d)
    }

    /// Rotor speeds [rev/s], one per rotor.
    #[getter]
    fn rotor_speed_revps<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array(py, &self.outcome.result.state.rotor_speed_revps[..self.n()])
    }

    /// Rotor tilts [deg], one per rotor.
    #[getter]
    fn tilt_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let t: Vec<f64> = self.outcome.result.state.tilt_rad[..self.n()]
            .iter()
            .map(|t| t.to_degrees())
            .collect();
        array(py, &t)
    }

    /// Surface deflections [deg], one per surface.
    #[getter]
    fn surface_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let ns = self.model().model.surface_count();
        let t: Vec<f64> = self.outcome.result.state.surface_rad[..ns]
            .iter()
            .map(|t| t.to_degrees())
            .collect();
        array(py, &t)
    }

    /// Rotor thrusts at the point [N], one per rotor.
    #[getter]
    fn thrust_n<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let t: Vec<f64> = self.outcome.outputs.rotor[..self.n()]
            .iter()
            .map(|r| r.thrust_n)
            .collect();
        array(py, &t)
    }

    /// Roll, pitch, yaw [deg] (yaw relative to the track, north).
    #[getter]
    fn euler_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let e = self.outcome.outputs.flight.q_nb.to_euler();
        array(
            py,
            &[
                e.roll_rad.to_degrees(),
                e.pitch_rad.to_degrees(),
                e.yaw_rad.to_degrees(),
            ],
        )
    }

    /// Angle of attack [deg].
    #[getter]
    fn alpha_deg(&self) -> f64 {
        self.outcome.outputs.flight.alpha_rad.to_degrees()
    }

    /// Sideslip [deg].
    #[getter]
    fn beta_deg(&self) -> f64 {
        self.outcome.outputs.flight.beta_rad.to_degrees()
    }

    /// True airspeed [m/s].
    #[getter]
    fn airspeed_mps(&self) -> f64 {
        self.outcome.outputs.flight.airspeed_mps
    }

    /// Mass at the trimmed tilts [kg].
    #[getter]
    fn mass_kg(&self) -> f64 {
        self.outcome.outputs.mass.mass_kg
    }

    /// Weight at the point [N] (mass × local gravitation).
    #[getter]
    fn weight_n(&self) -> f64 {
        self.outcome.outputs.mass.mass_kg * self.outcome.outputs.flight.gravitation_b_mps2.norm()
    }

    /// Airframe load factor η (wing lift along local up over weight) [-].
    #[getter]
    fn airframe_load_factor(&self) -> f64 {
        self.outcome.outputs.airframe_load_factor
    }

    /// Propeller load factor η (rotor force along local up over weight) [-].
    #[getter]
    fn propeller_load_factor(&self) -> f64 {
        self.outcome.outputs.propeller_load_factor
    }

    /// Label of each unknown, as `tiltsim trim` prints it (`pitch`, `speed rotor1+rotor2`,
    /// `tilt …`, surface names, …).
    #[getter]
    fn unknown_names(&self) -> Vec<String> {
        self.outcome.problem.labels.clone()
    }

    /// Unit of each entry of `unknowns` (`deg` or `rpm`).
    #[getter]
    fn units(&self) -> Vec<String> {
        self.outcome
            .problem
            .units
            .iter()
            .map(|u| u.to_string())
            .collect()
    }

    /// The unknowns at the point, in display units (`units`).
    #[getter]
    fn unknowns<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let p = &self.outcome.problem.problem;
        let v: Vec<f64> = (0..p.unknown_count)
            .map(|k| display_value(&p.unknowns[k], self.outcome.result.values[k]))
            .collect();
        array(py, &v)
    }

    /// Lower and upper bound of each unknown in display units, shape (unknowns, 2).
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let p = &self.outcome.problem.problem;
        Array2::from_shape_fn((p.unknown_count, 2), |(k, j)| {
            let b = if j == 0 { p.lower[k] } else { p.upper[k] };
            display_value(&p.unknowns[k], b)
        })
        .into_pyarray(py)
        .into_any()
    }

    /// Names of the unknowns that ended on a bound.
    #[getter]
    fn active_bounds(&self) -> Vec<String> {
        let p = &self.outcome.problem.problem;
        (0..p.unknown_count)
            .filter(|&k| self.outcome.result.active[k])
            .map(|k| self.outcome.problem.labels[k].clone())
            .collect()
    }

    /// The active bounds as `tiltsim trim` prints them (`label at its upper bound v unit`).
    #[getter]
    fn active_bound_details(&self) -> Vec<String> {
        active_bounds(&self.outcome)
    }

    /// Names of the residuals balanced: `u_dot`, `v_dot`, `w_dot` (over g), `p_dot`,
    /// `q_dot`, `r_dot` (rad/s² × 1 s), `beta` (rad).
    #[getter]
    fn residual_names(&self) -> Vec<&'static str> {
        residual_names(&self.outcome)
    }

    /// The residual vector at the point, ordered as `residual_names`.
    #[getter]
    fn residual<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let r = &self.outcome.result;
        array(py, &r.residual[..r.residual_count])
    }

    /// ‖residual‖₂: accelerations over g, i.e. force over weight.
    #[getter]
    fn residual_norm(&self) -> f64 {
        self.outcome.result.residual_norm
    }

    /// Newton iterations used.
    #[getter]
    fn iterations(&self) -> usize {
        self.outcome.result.iterations
    }

    /// Model evaluations used.
    #[getter]
    fn evaluations(&self) -> usize {
        self.outcome.result.evaluations
    }

    /// The report `tiltsim trim` prints for this point.
    fn summary(&self) -> String {
        format_trim(self.model(), &self.outcome)
    }

    fn __str__(&self) -> String {
        self.summary()
    }

    fn __repr__(&self) -> String {
        let p = &self.outcome.problem.problem;
        let unknowns: Vec<String> = (0..p.unknown_count)
            .map(|k| {
                format!(
                    "{} {:.4} {}",
                    self.outcome.problem.labels[k],
                    display_value(&p.unknowns[k], self.outcome.result.values[k]),
                    self.outcome.problem.units[k]
                )
            })
            .collect();
        format!(
            "TrimResult(aircraft={:?}, preset={:?}, status={:?}, airspeed_mps={:.3}, \
             residual_norm={:.3e}, iterations={}, unknowns=[{}])",
            self.model().name(),
            self.preset(),
            self.status(),
            p.condition.airspeed_mps,
            self.outcome.result.residual_norm,
            self.outcome.result.iterations,
            unknowns.join(", ")
        )
    }
}

/// Trims `aircraft` at a flight condition: the presets of `tiltsim trim`, with the
/// same options.
///
/// `aircraft`: a `tiltsim.Aircraft` or the path of an aircraft file. `preset`: `"hover"`
/// (zero airspeed; pitch, roll and rotor speeds), `"climb"` (with `speed_mps=0` a
/// vertical climb at `climb_mps` with `vertical_accel_mps2`, the vertical take-off;
/// else a steady climb at `speed_mps`), `"level"` or `"turn"` (coordinated, at
/// `turn_rate_degps` or `bank_deg`). `tilt_deg`: the tilt of the tilting rotors in
/// degrees, `"free"` (an unknown) or None (the preset's default: hover tilts for hover
/// and vertical climb, free in forward flight). `altitude_m`: altitude (US 1976, still
/// air, flat Earth). `failed_rotors`: rotors held at `failed_speed_revps` (stopped by
/// default), numbered from 1 as in the trim report (rotor k is
/// `Aircraft.rotor_names[k - 1]`) or named. `max_pitch_deg`: pitch limit in forward
/// flight. `speed_groups`: custom rotor speed unknowns (lists of rotors moved together;
/// healthy rotors in no group are held at `held_speed_revps`). `tolerance`,
/// `max_iterations`, `minimize_peak_speed`: solver settings (‖residual‖₂ ≤ tolerance;
/// lower the peak rotor speed among redundant solutions).
///
/// Returns a `TrimResult`. Raises `TrimError` (a `RunError`, with `.status`,
/// `.reason`, `.diagnostics` and `.best`, the `TrimResult` of the best point found)
/// when the solver does not converge; `ValueError`/`TypeError` for invalid arguments
/// (the message starts with the parameter's name); `ConfigError`/`FileError` for an
/// aircraft path that cannot be loaded. The GIL is released while the trim runs.
///
/// Example (from the repository root):
///
/// >>> import tiltsim
/// >>> r = tiltsim.trim("assets/aircraft/uam_6rotor.toml", "hover", failed_rotors=[1])
/// >>> r.status, bool(r.residual_norm < 1e-8)
/// ('converged', True)
/// >>> [round(n * 60) for n in r.rotor_speed_revps]   # rpm; rotor 6 stops too
/// [0, 785, 785, 785, 785, 0]
/// >>> try:   # level flight on the wing beyond what the eVTOL's propellers reach
/// ...     tiltsim.trim("assets/aircraft/evtol_8prop.toml", "level", speed_mps=35.0,
/// ...                  tilt_deg=0.0)
/// ... except tiltsim.TrimError as e:
/// ...     print(e.status, bool(e.best.residual_norm > 1e-3))
/// no_progress True
#[pyfunction]
#[pyo3(signature = (aircraft, preset = "hover", *, speed_mps = 0.0, climb_mps = 0.0,
                    vertical_accel_mps2 = 0.0, tilt_deg = None, turn_rate_degps = None,
                    bank_deg = None, altitude_m = 0.0, failed_rotors = None,
                    failed_speed_revps = 0.0, max_pitch_deg = 15.0,
                    speed_groups = None, held_speed_revps = 0.0, tolerance = 1e-10,
                    max_iterations = 60, minimize_peak_speed = true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn trim(
    py: Python<'_>,
    aircraft: &Bound<'_, PyAny>,
    preset: &str,
    speed_mps: f64,
    climb_mps: f64,
    vertical_accel_mps2: f64,
    tilt_deg: Option<&Bound<'_, PyAny>>,
    turn_rate_degps: Option<f64>,
    bank_deg: Option<f64>,
    altitude_m: f64,
    failed_rotors: Option<&Bound<'_, PyAny>>,
    failed_speed_revps: f64,
    max_pitch_deg: f64,
    speed_groups: Option<&Bound<'_, PyAny>>,
    held_speed_revps: f64,
    tolerance: f64,
    max_iterations: i64,
    minimize_peak_speed: bool,
) -> PyResult<TrimResult> {
    let preset = Preset::parse(preset).ok_or_else(|| {
        PyValueError::new_err(format!(
            "preset: unknown preset {preset:?} (expected 'hover', 'climb', 'level' or 'turn')"
        ))
    })?;
    for (what, v) in [
        ("speed_mps", Some(speed_mps)),
        ("climb_mps", Some(climb_mps)),
        ("vertical_accel_mps2", Some(vertical_accel_mps2)),
        ("turn_rate_degps", turn_rate_degps),
        ("bank_deg", bank_deg),
        ("altitude_m", Some(altitude_m)),
        ("failed_speed_revps", Some(failed_speed_revps)),
        ("max_pitch_deg", Some(max_pitch_deg)),
        ("held_speed_revps", Some(held_speed_revps)),
        ("tolerance", Some(tolerance)),
    ] {
        if let Some(v) = v {
            finite(what, v)?;
        }
    }
    for (what, v) in [
        ("failed_speed_revps", failed_speed_revps),
        ("held_speed_revps", held_speed_revps),
    ] {
        if v < 0.0 {
            return Err(PyValueError::new_err(format!(
                "{what}: must not be negative, got {v}"
            )));
        }
    }
    if tolerance <= 0.0 {
        return Err(PyValueError::new_err(format!(
            "tolerance: must be positive, got {tolerance}"
        )));
    }
    if !(1..=MAX_ITERATIONS).contains(&max_iterations) {
        return Err(PyValueError::new_err(format!(
            "max_iterations: must be within 1 … {MAX_ITERATIONS}, got {max_iterations}"
        )));
    }
    let tilt = tilt_setting(tilt_deg)?;
    let a = aircraft_arg(aircraft)?;
    let model = a.get().model();
    let failed = match failed_rotors {
        Some(f) => rotor_list(model, f, "failed_rotors")?,
        None => Vec::new(),
    };
    let groups = match speed_groups {
        None => None,
        Some(g) => {
            let lists: Vec<Bound<'_, PyAny>> = g
                .try_iter()
                .map_err(|_| {
                    PyTypeError::new_err(format!(
                        "speed_groups: expected a sequence of rotor lists, not {}",
                        type_name(g)
                    ))
                })?
                .collect::<PyResult<_>>()?;
            let mut masks = Vec::with_capacity(lists.len());
            for (k, list) in lists.iter().enumerate() {
                let rotors = rotor_list(model, list, &format!("speed_groups[{k}]"))?;
                if rotors.is_empty() {
                    return Err(PyValueError::new_err(format!(
                        "speed_groups[{k}]: a group needs at least one rotor"
                    )));
                }
                masks.push(rotors.iter().fold(0u16, |m, &i| m | (1 << i)));
            }
            Some(masks)
        }
    };
    let req = TrimRequest {
        preset,
        speed_mps,
        climb_mps,
        vertical_accel_mps2,
        tilt,
        turn_rate_radps: turn_rate_degps.map(f64::to_radians),
        bank_rad: bank_deg.map(f64::to_radians),
        altitude_m,
        failed_rotors: failed,
        failed_speed_revps,
        max_pitch_rad: max_pitch_deg.to_radians(),
        speed_groups: groups,
        held_speed_revps,
        settings: Settings {
            tolerance,
            max_iterations: max_iterations as usize,
            minimize_peak_speed,
            ..Settings::default()
        },
    };
    let outcome = py
        .allow_threads(|| run_trim(model, &req))
        .map_err(|e| request_error(e, &[]))?;
    let converged = outcome.converged();
    let result = TrimResult {
        aircraft: a.clone().unbind(),
        outcome,
    };
    if converged {
        return Ok(result);
    }
    Err(trim_error(py, result)?)
}

/// The `TrimError` of a failed trim, carrying its best point.
fn trim_error(py: Python<'_>, best: TrimResult) -> PyResult<PyErr> {
    let model = best.model();
    let o = &best.outcome;
    let mut message = format!("{}: trim failed: {}", model.name(), failure_reason(o));
    let diagnostics = diagnose(model, o);
    for d in &diagnostics {
        message.push_str("; ");
        message.push_str(d);
    }
    message.push_str(&format!("; best residual {:.3e}", o.result.residual_norm));
    let status = status_name(o.result.status);
    let reason = failure_reason(o);
    let err = TrimError::new_err(message);
    let value = err.value(py);
    value.setattr("status", status)?;
    value.setattr("reason", reason)?;
    value.setattr("diagnostics", diagnostics)?;
    value.setattr("best", Py::new(py, best)?)?;
    Ok(err)
}
