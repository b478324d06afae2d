//! Python bindings: the `tiltsim._tiltsim` extension module of the `tiltsim` package.
//!
//! A thin layer over `sim-cli`'s library and `fdm-core`: every number comes from the Rust
//! code the `tiltsim` command runs, and no physics lives here. The Python package
//! (`crates/py/python/tiltsim`) re-exports what this module defines.
//!
//! - [`atmosphere`]: U.S. Standard Atmosphere 1976 ([`Us1976::at_geometric`]) on a float
//!   or on any array-like of floats (same shape out). SI units: m, K, Pa, kg/m³, m/s, Pa·s.
//! - [`run_checkcase`]: one check-case flown and compared with its reference tools
//!   ([`sim_cli::checkcase_report::run_case`], nothing written), as a [`CheckcaseResult`].
//! - [`checkcase_files`]: the shipped check-case files.
//! - [`aircraft::Aircraft`]: an aircraft file loaded, its derived properties, its hover
//!   point and the model's state derivative at a given state; `STATE_NAMES` names the
//!   entries of the packed state.
//! - [`trim::trim`], [`linear::linearize`], [`envelope::envelope`]: the trim presets of
//!   `tiltsim trim` as a [`trim::TrimResult`], the linear model of `tiltsim linearize`
//!   as a [`linear::LinearModel`] with its [`linear::Mode`]s, and the level-flight
//!   envelope of `tiltsim envelope` as numpy arrays.
//! - [`riccati::care`], [`riccati::dare`], [`riccati::lqr`], [`riccati::dlqr`],
//!   [`riccati::kalman`], [`riccati::dkalman`]: the algebraic Riccati solvers of
//!   `sim_cli::riccati` (the ones `tiltsim design` uses) and their LQR and Kalman gains on
//!   numpy arrays; bad arguments and problems without a stabilizing solution are
//!   `ValueError`s naming the argument.
//! - [`run::run`], [`run::read_log`]: a scenario flown by the SIL runner of `tiltsim run`
//!   as a [`run::RunResult`] (signals as numpy arrays, criteria, events, summary), and an
//!   MCAP run log read back (also a killed run's) as a [`run::Log`].
//! - [`campaign::campaign_spec`], [`campaign::campaign_runs`], [`campaign::campaign_all`]:
//!   a Monte Carlo campaign (`sim_cli::campaign`) as a self-contained spec and its runs
//!   flown by index, the rows of the outcome table; `tiltsim.campaign` fans them out over
//!   Dask.
//! - Errors: one exception tree under [`TiltsimError`], one class per
//!   [`sim_cli::Error`] variant, with the Rust error's `Display` as the message so that
//!   Python users read exactly what the CLI prints. A trim that does not converge raises
//!   [`TrimError`], a [`RunError`] (the CLI's exit status 1) carrying the best point.
#![deny(missing_docs)]

mod aircraft;
mod campaign;
mod envelope;
mod linear;
mod riccati;
mod run;
mod trim;

use fdm_core::atmosphere::{AirState, Us1976};
use numpy::ndarray::ArrayD;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArrayLikeDyn, PyUntypedArray};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use sim_cli::checkcase_report::{default_cases, run_case, CaseReport};
use sim_cli::Error;
use std::path::PathBuf;

pyo3::create_exception!(
    tiltsim,
    TiltsimError,
    pyo3::exceptions::PyException,
    "Base class of every error raised by tiltsim."
);
pyo3::create_exception!(
    tiltsim,
    ConfigError,
    TiltsimError,
    "A case, vehicle or scenario file (or scenario dict) is malformed or holds a value out \
     of range; the message is \
     `file: key: reason`."
);
pyo3::create_exception!(
    tiltsim,
    DataError,
    TiltsimError,
    "A data file (reference trajectory, table) could not be parsed; the message is \
     `file:line: reason`."
);
pyo3::create_exception!(
    tiltsim,
    RunError,
    TiltsimError,
    "A run could not be completed (divergence, integrator failure)."
);
pyo3::create_exception!(
    tiltsim,
    TrimError,
    RunError,
    "A trim did not converge. Attributes: `status` (the solver's status: \
     `singular_jacobian`, `no_progress`, `max_iterations`, `invalid_problem`), `reason` \
     (why, as `tiltsim trim` prints it), `diagnostics` (list of str) and `best` (the \
     `TrimResult` of the best point found)."
);
pyo3::create_exception!(
    tiltsim,
    FileError,
    TiltsimError,
    "A file could not be read or written; the message is `path: operating-system error`."
);

/// The Python exception for a library error: the class follows the variant, the message is
/// the error's `Display`, the same text the `tiltsim` command prints.
fn to_py_err(e: Error) -> PyErr {
    let message = e.to_string();
    match e {
        Error::Config { .. } => ConfigError::new_err(message),
        Error::Data { .. } => DataError::new_err(message),
        Error::Io { .. } | Error::Log { .. } => FileError::new_err(message),
        Error::Run(_) => RunError::new_err(message),
    }
}

/// A key of the dictionary returned by [`atmosphere`] and the [`AirState`] field it holds.
type AirField = (&'static str, fn(&AirState) -> f64);

/// The keys of the dictionary returned by [`atmosphere`], in order.
const AIR_FIELDS: [AirField; 5] = [
    ("temperature_k", |s| s.temperature_k),
    ("pressure_pa", |s| s.pressure_pa),
    ("density_kgpm3", |s| s.density_kgpm3),
    ("speed_of_sound_mps", |s| s.speed_of_sound_mps),
    ("dynamic_viscosity_pas", |s| s.dynamic_viscosity_pas),
];

/// U.S. Standard Atmosphere 1976 at geometric altitude `altitude_m` [m].
///
/// `altitude_m` is a float, or any array-like of numbers (a numpy array of any numeric
/// dtype, a nested list, ...), converted to float64. `temperature_offset_k` [K] is added
/// to the standard temperature; pressure keeps its standard profile.
///
/// Returns a dict with `temperature_k` [K], `pressure_pa` [Pa], `density_kgpm3` [kg/m³],
/// `speed_of_sound_mps` [m/s] and `dynamic_viscosity_pas` [Pa·s]: floats for a scalar
/// input, float64 numpy arrays of the input's shape otherwise (a 0-d array gives 0-d
/// arrays). Altitudes outside −5 km … 86 km are clamped to that range and a NaN altitude
/// gives the sea-level state, as in `fdm_core::atmosphere`.
#[pyfunction]
#[pyo3(signature = (altitude_m, temperature_offset_k = 0.0))]
fn atmosphere<'py>(
    py: Python<'py>,
    altitude_m: &Bound<'py, PyAny>,
    temperature_offset_k: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let model = Us1976 {
        temperature_offset_k,
    };
    let out = PyDict::new(py);
    // A numpy array, even a 0-d one, stays an array; anything else that is a number is a
    // scalar (float, int, numpy scalars).
    if !altitude_m.is_instance_of::<PyUntypedArray>() {
        if let Ok(h) = altitude_m.extract::<f64>() {
            let state = model.at_geometric(h);
            for (name, field) in AIR_FIELDS {
                out.set_item(name, field(&state))?;
            }
            return Ok(out);
        }
    }
    let heights: PyArrayLikeDyn<'py, f64, AllowTypeChange> = altitude_m.extract()?;
    let states: ArrayD<AirState> = heights.as_array().map(|&h| model.at_geometric(h));
    for (name, field) in AIR_FIELDS {
        out.set_item(name, states.map(field).into_pyarray(py))?;
    }
    Ok(out)
}

/// The result of one check-case: our trajectory and its comparison with the reference
/// tools' trajectories.
#[pyclass(frozen, module = "tiltsim._tiltsim")]
struct CheckcaseResult {
    /// Case name.
    #[pyo3(get)]
    name: String,
    /// Case description.
    #[pyo3(get)]
    description: String,
    /// Our trajectory: column name → float64 numpy array, in the trajectory's column order
    /// (`time` first). Units are in the names (NESC check-case columns).
    #[pyo3(get)]
    columns: Py<PyDict>,
    /// One dict per compared column with the keys `column`, `tools`, `max_error`,
    /// `max_error_time_s`, `tool_spread`, `tolerance`, `pass`.
    #[pyo3(get)]
    comparison: Py<PyList>,
    /// True when every compared column is within its tolerance.
    #[pyo3(get)]
    passed: bool,
    /// Wall time of the flight alone [s].
    #[pyo3(get)]
    run_seconds: f64,
    /// Number of trajectory rows.
    rows: usize,
}

impl CheckcaseResult {
    /// Copies a report into Python objects.
    fn from_report(py: Python<'_>, report: CaseReport) -> PyResult<Self> {
        let columns = PyDict::new(py);
        for (name, values) in report.trajectory.columns() {
            columns.set_item(name, PyArray1::from_slice(py, values))?;
        }
        let comparison = PyList::empty(py);
        for c in &report.comparison.columns {
            let d = PyDict::new(py);
            d.set_item("column", &c.column)?;
            d.set_item("tools", c.tools)?;
            d.set_item("max_error", c.max_error)?;
            d.set_item("max_error_time_s", c.max_error_time_s)?;
            d.set_item("tool_spread", c.tool_spread)?;
            d.set_item("tolerance", c.tolerance)?;
            d.set_item("pass", c.pass)?;
            comparison.append(d)?;
        }
        Ok(Self {
            passed: report.comparison.pass(),
            rows: report.trajectory.len(),
            name: report.name,
            description: report.description,
            columns: columns.unbind(),
            comparison: comparison.unbind(),
            run_seconds: report.run_seconds,
        })
    }
}

#[pymethods]
impl CheckcaseResult {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "CheckcaseResult(name={}, passed={}, columns={}, rows={}, compared={})",
            PyString::new(py, &self.name).repr()?,
            if self.passed { "True" } else { "False" },
            self.columns.bind(py).len(),
            self.rows,
            self.comparison.bind(py).len()
        ))
    }
}

/// Loads, flies and compares the check-case file `path` (str or os.PathLike); writes
/// nothing. The GIL is released while the case runs.
///
/// Raises `ConfigError` for a malformed case or vehicle file, `DataError` for an
/// unreadable reference trajectory, `FileError` for a file that cannot be read and
/// `RunError` for a run that cannot be completed.
#[pyfunction]
fn run_checkcase(py: Python<'_>, path: PathBuf) -> PyResult<CheckcaseResult> {
    let report = py
        .allow_threads(|| run_case(&path, None))
        .map_err(to_py_err)?;
    CheckcaseResult::from_report(py, report)
}

/// The check-case files shipped with tiltsim (every `*.toml` of `assets/checkcases` in the
/// source tree the package was built from), sorted; empty when that tree is gone.
#[pyfunction]
fn checkcase_files() -> Vec<String> {
    default_cases()
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect()
}

/// The extension module `tiltsim._tiltsim`.
#[pymodule]
fn _tiltsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(atmosphere, m)?)?;
    m.add_function(wrap_pyfunction!(run_checkcase, m)?)?;
    m.add_function(wrap_pyfunction!(checkcase_files, m)?)?;
    m.add_class::<CheckcaseResult>()?;
    m.add_class::<aircraft::Aircraft>()?;
    m.add("STATE_NAMES", aircraft::state_names())?;
    m.add_function(wrap_pyfunction!(trim::trim, m)?)?;
    m.add_function(wrap_pyfunction!(linear::linearize, m)?)?;
    m.add_function(wrap_pyfunction!(envelope::envelope, m)?)?;
    m.add_class::<trim::TrimResult>()?;
    m.add_class::<linear::LinearModel>()?;
    m.add_class::<linear::Mode>()?;
    m.add_function(wrap_pyfunction!(riccati::care, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::dare, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::lqr, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::dlqr, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::kalman, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::dkalman, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(run::read_log, m)?)?;
    m.add_class::<run::RunResult>()?;
    m.add_class::<run::Log>()?;
    m.add_function(wrap_pyfunction!(campaign::campaign_spec, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign_runs, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign_all, m)?)?;
    m.add("TiltsimError", py.get_type::<TiltsimError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("DataError", py.get_type::<DataError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("TrimError", py.get_type::<TrimError>())?;
    m.add("FileError", py.get_type::<FileError>())?;
    Ok(())
}
