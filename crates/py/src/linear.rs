//! The linear models of `tiltsim linearize` from Python: [`linearize`] returns a
//! [`LinearModel`] (numpy A, B, C, D with names and units) whose [`Mode`]s come from the
//! same eigen-decomposition (faer).
//!
//! Only argument conversion lives here: the model is
//! `sim_cli::linear_model::LinearModel::build` (A and B from `fdm_core::linearize`, C and
//! D by the same central differences with Richardson step control), the subsets are
//! chosen by the names `tiltsim linearize --states/--inputs/--outputs` takes.
use crate::aircraft::{array, floats, Aircraft};
use crate::to_py_err;
use crate::trim::{aircraft_arg, type_name, TrimResult};
use fdm_core::flight_condition::Environment;
use fdm_core::linearize::{
    input_name, input_of, state_name, Frame, OperatingPoint, LIN_INPUT_LEN, LIN_STATE_LEN,
};
use fdm_core::tiltrotor::{AircraftState, Faults, StateVector, STATE_LEN};
use fdm_core::Vector3;
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, Complex64, IntoPyArray, PyArray1, PyArrayLike1};
use pyo3::exceptions::{PyImportError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyDict, PyList, PyMapping, PyString};
use sim_cli::linear_model::{
    input_label, state_label, LinearModel as Model, Mode as ModeData, OUTPUTS,
};
use sim_cli::trim_report::format_linear_model;

/// One mode of a linear model: a real eigenvalue or a complex pair of A.
#[pyclass(frozen, module = "tiltsim._tiltsim")]
pub(crate) struct Mode {
    inner: ModeData,
}

#[pymethods]
impl Mode {
    /// The eigenvalue σ + jω_d (the one with ω_d ≥ 0 of a pair) [1/s].
    #[getter]
    fn eigenvalue<'py>(&self, py: Python<'py>) -> Bound<'py, PyComplex> {
        PyComplex::from_doubles(py, self.inner.real, self.inner.imag)
    }

    /// Real part σ [1/s].
    #[getter]
    fn real(&self) -> f64 {
        self.inner.real
    }

    /// Imaginary part ω_d ≥ 0 [rad/s] (0 for a real root).
    #[getter]
    fn imag(&self) -> f64 {
        self.inner.imag
    }

    /// True for a complex pair.
    #[getter]
    fn oscillatory(&self) -> bool {
        self.inner.imag > 0.0
    }

    /// Natural frequency |λ| [rad/s].
    #[getter]
    fn natural_frequency_radps(&self) -> f64 {
        self.inner.natural_frequency_radps
    }

    /// Damping ratio −σ/|λ| [-] (1 for a stable real root, −1 for an unstable one).
    #[getter]
    fn damping_ratio(&self) -> f64 {
        self.inner.damping_ratio
    }

    /// Time constant −1/σ [s] (negative when unstable, inf for σ = 0).
    #[getter]
    fn time_constant_s(&self) -> f64 {
        self.inner.time_constant_s
    }

    /// Dominant states, largest first: (state name, eigenvector magnitude relative to the
    /// largest, after scaling each state by a typical amplitude).
    #[getter]
    fn dominant_states(&self) -> Vec<(String, f64)> {
        self.inner.dominant.clone()
    }

    /// True when the mode grows (σ > 0).
    #[getter]
    fn unstable(&self) -> bool {
        self.inner.unstable()
    }

    fn __repr__(&self) -> String {
        let m = &self.inner;
        let ev = if m.imag > 0.0 {
            format!("{:.4} ± {:.4}j", m.real, m.imag)
        } else {
            format!("{:.4}", m.real)
        };
        let dom: Vec<String> = m
            .dominant
            .iter()
            .map(|(n, v)| format!("{n} {v:.2}"))
            .collect();
        format!(
            "Mode({ev}, natural_frequency_radps={:.4}, damping_ratio={:.3}, \
             time_constant_s={:.3}, dominant=[{}]{})",
            m.natural_frequency_radps,
            m.damping_ratio,
            m.time_constant_s,
            dom.join(", "),
            if m.unstable() { ", unstable" } else { "" }
        )
    }
}

/// A linear model `ẋ = A x + B u`, `y = C x + D u` about an operating point, in
/// deviations from it (`x0`, `u0`).
#[pyclass(frozen, module = "tiltsim._tiltsim")]
pub(crate) struct LinearModel {
    inner: Model,
    x0: Vec<f64>,
    u0: Vec<f64>,
}

fn matrix<'py>(py: Python<'py>, rows: &[Vec<f64>], cols: usize) -> Bound<'py, PyAny> {
    Array2::from_shape_fn((rows.len(), cols), |(i, j)| rows[i][j])
        .into_pyarray(py)
        .into_any()
}

impl LinearModel {
    fn modes_data(&self) -> PyResult<Vec<ModeData>> {
        self.inner.modes().map_err(to_py_err)
    }
}

#[pymethods]
impl LinearModel {
    /// A = ∂ẋ/∂x, shape (states, states).
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        matrix(py, &self.inner.a, self.inner.states.len())
    }

    /// B = ∂ẋ/∂u, shape (states, inputs).
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        matrix(py, &self.inner.b, self.inner.inputs.len())
    }

    /// C = ∂y/∂x, shape (outputs, states) (0 rows when no outputs were asked for).
    #[getter(C)]
    fn c<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        matrix(py, &self.inner.c, self.inner.states.len())
    }

    /// D = ∂y/∂u, shape (outputs, inputs).
    #[getter(D)]
    fn d<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        matrix(py, &self.inner.d, self.inner.inputs.len())
    }

    /// State names (`u`, `v`, `w`, `p`, `q`, `r`, `phi`, `theta`, `psi`, `north`, `east`,
    /// `down`, `rotor_speed[i]`, `tilt[i]`, `surface[j]`; indices from 0).
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.inner.states.clone()
    }

    /// Input names (`rotor_speed_cmd[i]`, `tilt_cmd[i]`, `surface_cmd[j]`).
    #[getter]
    fn input_names(&self) -> Vec<String> {
        self.inner.inputs.clone()
    }

    /// Output names.
    #[getter]
    fn output_names(&self) -> Vec<String> {
        self.inner.outputs.clone()
    }

    /// State units.
    #[getter]
    fn state_units(&self) -> Vec<String> {
        self.inner.state_units.clone()
    }

    /// Input units.
    #[getter]
    fn input_units(&self) -> Vec<String> {
        self.inner.input_units.clone()
    }

    /// Output units.
    #[getter]
    fn output_units(&self) -> Vec<String> {
        self.inner.output_units.clone()
    }

    /// The operating point's value of each state (Euler angles relative to local NED,
    /// displacements 0).
    #[getter]
    fn x0<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array(py, &self.x0)
    }

    /// The operating point's value of each input.
    #[getter]
    fn u0<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array(py, &self.u0)
    }

    /// Richardson error estimate of A and B (largest entry difference between the step
    /// h and h/2 estimates).
    #[getter]
    fn jacobian_error(&self) -> f64 {
        self.inner.jacobian_error
    }

    /// The modes of A (one per real root or complex pair, by natural frequency), from
    /// the eigen-decomposition of `tiltsim linearize` (faer).
    fn modes(&self) -> PyResult<Vec<Mode>> {
        Ok(self
            .modes_data()?
            .into_iter()
            .map(|inner| Mode { inner })
            .collect())
    }

    /// Every eigenvalue of A (both members of each complex pair), complex numpy array,
    /// ordered as `modes()`.
    fn eigenvalues<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        let mut v = Vec::with_capacity(self.inner.states.len());
        for m in self.modes_data()? {
            v.push(Complex64::new(m.real, m.imag));
            if m.imag > 0.0 {
                v.push(Complex64::new(m.real, -m.imag));
            }
        }
        Ok(PyArray1::from_vec(py, v))
    }

    /// A, B (C, D) with names and units and the modes, as `tiltsim linearize` prints them.
    fn summary(&self) -> PyResult<String> {
        Ok(format_linear_model(&self.inner, &self.modes_data()?))
    }

    fn __str__(&self) -> PyResult<String> {
        self.summary()
    }

    fn __repr__(&self) -> String {
        format!(
            "LinearModel(states={}, inputs={}, outputs={}, state_names=[{}])",
            self.inner.states.len(),
            self.inner.inputs.len(),
            self.inner.outputs.len(),
            self.inner.states.join(", ")
        )
    }

    /// The model as a `control.StateSpace` (python-control), with the state, input and
    /// output names. Without outputs the outputs are the states (C = I, D = 0).
    ///
    /// Raises `ImportError` when python-control is not installed.
    fn to_statespace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let control = py.import("control").map_err(|e| {
            if e.is_instance_of::<PyImportError>(py) {
                PyImportError::new_err(format!(
                    "LinearModel.to_statespace needs python-control (`pip install control`), \
                     which is not installed ({e}); A, B, C, D are available as numpy arrays \
                     without it"
                ))
            } else {
                e
            }
        })?;
        let (n, m) = (self.inner.states.len(), self.inner.inputs.len());
        let (c, d, outputs) = if self.inner.outputs.is_empty() {
            (
                Array2::from_shape_fn((n, n), |(i, j)| if i == j { 1.0 } else { 0.0 })
                    .into_pyarray(py)
                    .into_any(),
                Array2::<f64>::zeros((n, m)).into_pyarray(py).into_any(),
                self.inner.states.clone(),
            )
        } else {
            (self.c(py), self.d(py), self.inner.outputs.clone())
        };
        let kwargs = PyDict::new(py);
        kwargs.set_item("states", PyList::new(py, &self.inner.states)?)?;
        kwargs.set_item("inputs", PyList::new(py, &self.inner.inputs)?)?;
        kwargs.set_item("outputs", PyList::new(py, &outputs)?)?;
        control
            .getattr("StateSpace")?
            .call((self.a(py), self.b(py), c, d), Some(&kwargs))
    }
}

/// The names of a `states`/`inputs`/`outputs` argument: None (empty), a comma-separated
/// str or a sequence of str; each one of `allowed`, none twice.
fn names_arg(
    arg: Option<&Bound<'_, PyAny>>,
    what: &str,
    allowed: &[String],
) -> PyResult<Vec<String>> {
    let Some(arg) = arg else {
        return Ok(Vec::new());
    };
    let names: Vec<String> = if let Ok(s) = arg.downcast::<PyString>() {
        s.to_cow()?
            .split(',')
            .map(|n| n.trim().to_string())
            .filter(|n| !n.is_empty())
            .collect()
    } else {
        let err = || {
            PyTypeError::new_err(format!(
                "{what}: expected a comma-separated str or a sequence of str, not {}",
                type_name(arg)
            ))
        };
        let mut v = Vec::new();
        for item in arg.try_iter().map_err(|_| err())? {
            v.push(item?.extract::<String>().map_err(|_| err())?);
        }
        v
    };
    for (k, n) in names.iter().enumerate() {
        if !allowed.contains(n) {
            return Err(PyValueError::new_err(format!(
                "{what}: unknown name '{n}' for this aircraft (known: {})",
                allowed.join(", ")
            )));
        }
        if names[..k].contains(n) {
            return Err(PyValueError::new_err(format!(
                "{what}: '{n}' is listed twice"
            )));
        }
    }
    Ok(names)
}

/// Linearizes `aircraft` about a trim or any state: `ẋ = A x + B u`, `y = C x + D u`
/// in deviations from the point, by the central differences with Richardson step
/// control of `tiltsim linearize`.
///
/// `point`: a `TrimResult` (its state, commands, failures and environment), a state
/// mapping as `Aircraft.derivative` takes it, or the packed state (37 numbers, ordered
/// as `STATE_NAMES`). `commands`: a commands mapping as `Aircraft.derivative` takes it
/// (default: the trim's commands, or equal to the state's actuators). `states`,
/// `inputs`, `outputs`: the subsets to keep, as a comma-separated str or a list of
/// names, in that order (defaults: the 12 rigid-body states `u, v, w, p, q, r, phi,
/// theta, psi, north, east, down`; every input of the aircraft's rotors and surfaces,
/// `rotor_speed_cmd[i], tilt_cmd[i], surface_cmd[j]`; no outputs). States also include
/// `rotor_speed[i]`, `tilt[i]`, `surface[j]` (indices from 0); outputs are `airspeed,
/// alpha, beta, altitude, climb_rate, load_factor_x, load_factor_y, load_factor_z, roll,
/// pitch, yaw, p, q, r`. Coordinates: body-axis velocity relative to the Earth, body
/// rates, Euler angles relative to local NED at the point, NED displacement from it.
/// `wind_ned_mps`, `earth` (`"flat"` or `"wgs84"`), `altitude_m`, `ground_altitude_m`:
/// the environment of a state point, as in `Aircraft.derivative` (a `TrimResult` brings
/// its own; giving them with one is a `ValueError`).
///
/// Returns a `LinearModel`. Raises `ValueError`/`TypeError` for invalid arguments,
/// naming the parameter. The GIL is released while A, B, C, D are computed.
///
/// Example (from the repository root):
///
/// >>> import tiltsim
/// >>> r = tiltsim.trim("assets/aircraft/evtol_8prop.toml", "hover")
/// >>> lm = tiltsim.linearize(r.aircraft, r, states="u,w,q,theta", outputs=["pitch"])
/// >>> lm.A.shape, lm.B.shape, lm.C.shape, lm.state_names
/// ((4, 4), (4, 20), (1, 4), ['u', 'w', 'q', 'theta'])
/// >>> [m.oscillatory for m in lm.modes() if m.unstable]   # the hover oscillation
/// [True]
#[pyfunction]
#[pyo3(signature = (aircraft, point, commands = None, *, states = None, inputs = None,
                    outputs = None, wind_ned_mps = None, earth = None, altitude_m = None,
                    ground_altitude_m = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn linearize(
    py: Python<'_>,
    aircraft: &Bound<'_, PyAny>,
    point: &Bound<'_, PyAny>,
    commands: Option<&Bound<'_, PyAny>>,
    states: Option<&Bound<'_, PyAny>>,
    inputs: Option<&Bound<'_, PyAny>>,
    outputs: Option<&Bound<'_, PyAny>>,
    wind_ned_mps: Option<&Bound<'_, PyAny>>,
    earth: Option<&str>,
    altitude_m: Option<f64>,
    ground_altitude_m: Option<f64>,
) -> PyResult<LinearModel> {
    let a = aircraft_arg(aircraft)?;
    let ac = a.get();
    let model = ac.model();
    let (env, op): (Environment, OperatingPoint) = if let Ok(t) = point.downcast::<TrimResult>() {
        let t = t.get();
        let given = [
            ("wind_ned_mps", wind_ned_mps.is_some()),
            ("earth", earth.is_some()),
            ("altitude_m", altitude_m.is_some()),
            ("ground_altitude_m", ground_altitude_m.is_some()),
        ];
        if let Some((what, _)) = given.iter().find(|g| g.1) {
            return Err(PyValueError::new_err(format!(
                "{what}: a TrimResult fixes the environment (flat Earth at its altitude, \
                 still air); leave wind_ned_mps, earth, altitude_m and ground_altitude_m unset"
            )));
        }
        let trimmed = t.model();
        let same = t.aircraft.as_ptr() == a.as_ptr()
            || (trimmed.name() == model.name()
                && std::fs::canonicalize(&trimmed.path).ok()
                    == std::fs::canonicalize(&model.path).ok());
        if !same {
            return Err(PyValueError::new_err(format!(
                "point: a trim of {:?} ({}), not of the aircraft {:?} ({})",
                trimmed.name(),
                trimmed.path.display(),
                model.name(),
                model.path.display()
            )));
        }
        let mut op = t.outcome.operating_point();
        if commands.is_some() {
            op.commands = ac.commands_from(commands, &op.state)?;
        }
        (t.outcome.problem.env, op)
    } else if point.downcast::<PyMapping>().is_ok() {
        let (env, s, cmd, wind) = ac.point_from(
            point,
            commands,
            wind_ned_mps,
            earth.unwrap_or("flat"),
            altitude_m.unwrap_or(0.0),
            ground_altitude_m,
        )?;
        (
            env,
            OperatingPoint {
                state: s,
                commands: cmd,
                faults: Faults::default(),
                wind_ned_mps: wind,
            },
        )
    } else {
        let packed: PyArrayLike1<'_, f64, AllowTypeChange> = point.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "point: expected a TrimResult, a state mapping (as Aircraft.derivative) or \
                 the packed state ({STATE_LEN} numbers, ordered as STATE_NAMES), not {}",
                type_name(point)
            ))
        })?;
        let v = floats(
            packed.as_any(),
            "point",
            STATE_LEN,
            "the packed state, ordered as STATE_NAMES",
        )?;
        let s = AircraftState::from_vector(&StateVector::from_column_slice(&v));
        let norm = s.body.q_eb.norm();
        if (norm - 1.0).abs() > 1e-6 {
            return Err(PyValueError::new_err(format!(
                "point: q_eb (entries 3 … 6) is not a unit quaternion (norm {norm})"
            )));
        }
        let wind = match wind_ned_mps {
            Some(w) => {
                let w = floats(w, "wind_ned_mps", 3, "north, east, down")?;
                Vector3::new(w[0], w[1], w[2])
            }
            None => Vector3::zeros(),
        };
        let (env, _) = Aircraft::environment(
            earth.unwrap_or("flat"),
            altitude_m.unwrap_or(0.0),
            ground_altitude_m,
        )?;
        let cmd = ac.commands_from(commands, &s)?;
        (
            env,
            OperatingPoint {
                state: s,
                commands: cmd,
                faults: Faults::default(),
                wind_ned_mps: wind,
            },
        )
    };
    let (nr, ns) = (ac.nr(), ac.ns());
    let exists = |kind: &str, k: usize| -> bool {
        k == usize::MAX
            || if kind.starts_with("surface") {
                k < ns
            } else {
                k < nr
            }
    };
    let state_index: Vec<usize> = (0..LIN_STATE_LEN)
        .filter(|&i| {
            let (kind, k, _) = state_name(i);
            exists(kind, k)
        })
        .collect();
    let input_index: Vec<usize> = (0..LIN_INPUT_LEN)
        .filter(|&i| {
            let (kind, k, _) = input_name(i);
            exists(kind, k)
        })
        .collect();
    let all_states: Vec<String> = state_index.iter().map(|&i| state_label(i).0).collect();
    let all_inputs: Vec<String> = input_index.iter().map(|&i| input_label(i).0).collect();
    let all_outputs: Vec<String> = OUTPUTS.iter().map(|o| o.0.to_string()).collect();
    let mut xs = names_arg(states, "states", &all_states)?;
    if xs.is_empty() {
        xs = all_states[..12].to_vec();
    }
    let mut us = names_arg(inputs, "inputs", &all_inputs)?;
    if us.is_empty() {
        us = all_inputs.clone();
    }
    let ys = names_arg(outputs, "outputs", &all_outputs)?;
    let lm = py
        .allow_threads(|| Model::build(&model.model, &env, &op, &xs, &us, &ys))
        .map_err(to_py_err)?;
    let x_lin = Frame::at(&env, &op.state).to_lin(&op.state);
    let u_lin = input_of(&op.commands);
    let pick = |names: &[String], all: &[String], index: &[usize], v: &[f64]| -> Vec<f64> {
        names
            .iter()
            .filter_map(|n| all.iter().position(|m| m == n))
            .map(|k| v[index[k]])
            .collect()
    };
    let x0 = pick(&xs, &all_states, &state_index, x_lin.as_slice());
    let u0 = pick(&us, &all_inputs, &input_index, u_lin.as_slice());
    Ok(LinearModel { inner: lm, x0, u0 })
}
