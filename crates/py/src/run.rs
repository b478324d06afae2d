//! Software-in-the-loop runs and their logs from Python: [`run`] flies a scenario
//! (`sim_cli::sil_run::run`, the loop of `tiltsim run`) and returns a [`RunResult`];
//! [`read_log`] reads an MCAP run log back (`sim_cli::read_mcap::read_log`) as a [`Log`].
//!
//! Only conversions live here:
//! - a scenario given as a Python mapping becomes TOML text ([`scenario_toml`]: tables,
//!   arrays of tables, numbers, strings, booleans, path-likes) that is checked by
//!   `Scenario::parse` exactly like a file; its name in messages is [`DICT_PATH`], so a
//!   relative `aircraft` path resolves against the current directory;
//! - the outcome's trajectory becomes float64 numpy arrays, its criteria, events,
//!   divergence and JSON summary (`sim_cli::run_report::summary_json`) Python lists and
//!   dicts;
//! - a log's channels become float64 numpy arrays (time plus every numeric field as the
//!   Rust reader flattens it), its metadata and read status dicts.
//!
//! Both functions release the GIL while the Rust code works, so runs and reads can go in
//! parallel from Python threads. A run that diverges is an outcome, not an error: the
//! result has `passed == False` and `divergence` set.
use crate::{to_py_err, ConfigError};
use numpy::PyArray1;
use pyo3::exceptions::{PyImportError, PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyMapping, PyString, PyTuple};
use serde_json::Value;
use sim_cli::read_mcap::{ChannelData, LogData};
use sim_cli::run_cli::controller_for;
use sim_cli::run_report::{format_outcome, summary_json, verdict, write_outputs};
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::{run as run_scenario, RunOptions, RunOutcome};
use sim_cli::trajectory::Trajectory;
use std::path::{Path, PathBuf};

/// The name a scenario given as a mapping goes by in messages and logs. Its parent is the
/// empty path, so relative paths in the mapping resolve against the current directory.
pub(crate) const DICT_PATH: &str = "<dict>";

/// File stem of the outputs of a scenario given as a mapping.
const DICT_STEM: &str = "scenario";

/// Deepest nesting of a scenario mapping (a scenario needs four levels).
const MAX_DEPTH: usize = 32;

// ---------------------------------------------------------------------------------------
// Scenario mappings as TOML
// ---------------------------------------------------------------------------------------

fn dict_error(key: &str, reason: impl Into<String>) -> PyErr {
    ConfigError::new_err(
        sim_cli::Error::config(Path::new(DICT_PATH), key, reason.into()).to_string(),
    )
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    crate::trim::type_name(v)
}

/// A TOML value from a Python value; `key` is its dotted path for errors.
fn toml_value(v: &Bound<'_, PyAny>, key: &str, depth: usize) -> PyResult<toml::Value> {
    if depth > MAX_DEPTH {
        return Err(dict_error(
            key,
            format!("nested more than {MAX_DEPTH} levels deep"),
        ));
    }
    if v.is_none() {
        return Err(dict_error(
            key,
            "None has no TOML form: leave the key out to get its default",
        ));
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract::<bool>()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract::<String>()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            dict_error(
                key,
                "integer out of the TOML range (a signed 64-bit integer)",
            )
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract::<f64>()?));
    }
    if let Ok(m) = v.downcast::<PyMapping>() {
        return toml_table(m, key, depth + 1).map(toml::Value::Table);
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, x) in v.try_iter()?.enumerate() {
            items.push(toml_value(&x?, &format!("{key}[{i}]"), depth + 1)?);
        }
        return Ok(toml::Value::Array(items));
    }
    // os.PathLike (e.g. pathlib.Path for `aircraft`).
    if v.hasattr("__fspath__")? {
        let p: PathBuf = v.extract()?;
        return p
            .to_str()
            .map(|s| toml::Value::String(s.to_string()))
            .ok_or_else(|| dict_error(key, "the path is not valid UTF-8"));
    }
    // numpy arrays and scalars (np.int64, np.bool_, …): their Python equivalents.
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) && !plain.hasattr("tolist")? {
            return toml_value(&plain, key, depth + 1);
        }
    }
    Err(dict_error(
        key,
        format!(
            "a {} has no TOML form (use a dict, list, str, int, float or bool)",
            type_name(v)
        ),
    ))
}

fn toml_table(m: &Bound<'_, PyMapping>, key: &str, depth: usize) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for item in m.items()?.iter() {
        let (k, x): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract()?;
        let name: String = k.extract().map_err(|_| {
            dict_error(
                key,
                format!(
                    "keys must be strings, got the {} {}",
                    type_name(&k),
                    k.repr().map(|r| r.to_string()).unwrap_or_default()
                ),
            )
        })?;
        let path = if key.is_empty() {
            name.clone()
        } else {
            format!("{key}.{name}")
        };
        let value = toml_value(&x, &path, depth)?;
        t.insert(name, value);
    }
    Ok(t)
}

/// The TOML text of a scenario mapping (module header); errors are `ConfigError`s naming
/// the key.
pub(crate) fn scenario_toml(m: &Bound<'_, PyMapping>) -> PyResult<String> {
    let table = toml_table(m, "", 0)?;
    toml::to_string(&table).map_err(|e| dict_error("", format!("cannot write as TOML: {e}")))
}

/// The scenario argument: a path to load, or a mapping to convert and check.
fn load_scenario(py: Python<'_>, scenario: &Bound<'_, PyAny>) -> PyResult<(Scenario, String)> {
    if let Ok(m) = scenario.downcast::<PyMapping>() {
        let text = scenario_toml(m)?;
        let s = py
            .allow_threads(|| Scenario::parse(Path::new(DICT_PATH), &text))
            .map_err(to_py_err)?;
        return Ok((s, DICT_STEM.to_string()));
    }
    if scenario.is_instance_of::<PyString>() || scenario.hasattr("__fspath__")? {
        let path: PathBuf = scenario.extract()?;
        let s = py
            .allow_threads(|| Scenario::load(&path))
            .map_err(to_py_err)?;
        let stem = s.stem();
        return Ok((s, stem));
    }
    Err(PyTypeError::new_err(format!(
        "scenario must be a path (str or os.PathLike) to a scenario TOML file or a dict with \
         the same structure, not {}",
        type_name(scenario)
    )))
}

// ---------------------------------------------------------------------------------------
// Python values from Rust values
// ---------------------------------------------------------------------------------------

/// A JSON value as the Python value `json.loads` would give.
fn json_to_py(py: Python<'_>, v: &Value) -> PyResult<PyObject> {
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any().unbind()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any().unbind()
            } else {
                n.as_f64()
                    .unwrap_or(f64::NAN)
                    .into_pyobject(py)?
                    .into_any()
                    .unbind()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any().unbind()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// The columns of a table as an ordered dict of float64 arrays.
fn columns_dict<'py>(py: Python<'py>, t: &Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, values) in t.columns() {
        d.set_item(name, PyArray1::from_slice(py, values))?;
    }
    Ok(d)
}

// ---------------------------------------------------------------------------------------
// tiltsim.run
// ---------------------------------------------------------------------------------------

/// The outcome of one software-in-the-loop run: the signals at the log rate as numpy
/// arrays, the criteria, events, divergence and the summary of `tiltsim run`.
///
/// `result["altitude_m"]` is one signal (float64, one entry per sample; `KeyError` naming
/// the signals for an unknown one), `signals` all of them by name, `to_numpy()` one
/// (samples, signals) array with the columns of `names`, `to_pandas()` a DataFrame
/// indexed by `time`. `criteria` holds one dict per criterion (`name`, `signal`,
/// `passed`, `margin` — the smallest distance to a bound, negative when violated —,
/// `worst_value` and `worst_time_s` — the signal at its worst sample —, `bounds`),
/// `events` one dict per failure or divergence (`time_s`, `kind`, `text`), `divergence`
/// None or a dict (`time_s`, `state`, `value`, `reason`, `message`). `summary()` (and
/// `str()`) is the report `tiltsim run` prints, `summary_json` its JSON summary, and
/// `log_path` the MCAP log written (None without `log=`).
#[pyclass(frozen, module = "tiltsim._tiltsim")]
pub(crate) struct RunResult {
    /// The scenario's name.
    #[pyo3(get)]
    name: String,
    /// The scenario file (`<dict>` for a scenario given as a dict).
    #[pyo3(get)]
    scenario_path: String,
    /// The scenario as TOML text (the file as read, or the dict converted).
    #[pyo3(get)]
    scenario_text: String,
    /// The seed flown.
    #[pyo3(get)]
    seed: u64,
    /// Signal names in column order, `time` first.
    #[pyo3(get)]
    names: Vec<String>,
    /// Simulation time of each sample [s].
    #[pyo3(get)]
    time: Py<PyAny>,
    /// Every signal (`time` included): name → float64 array, in column order.
    #[pyo3(get)]
    signals: Py<PyDict>,
    /// True when the run completed and met every criterion.
    #[pyo3(get)]
    passed: bool,
    /// `PASS`, `FAIL` or `DIVERGED`.
    #[pyo3(get)]
    verdict: &'static str,
    /// One dict per criterion.
    #[pyo3(get)]
    criteria: Py<PyList>,
    /// One dict per event (failures, divergence).
    #[pyo3(get)]
    events: Py<PyList>,
    /// None, or where and how the run diverged.
    #[pyo3(get)]
    divergence: Py<PyAny>,
    /// The JSON summary of `tiltsim run` (the `<stem>.json` file written with `out`) as a
    /// dict.
    #[pyo3(get)]
    summary_json: Py<PyAny>,
    /// Simulated time [s].
    #[pyo3(get)]
    simulated_s: f64,
    /// Wall-clock time of the loop [s].
    #[pyo3(get)]
    wall_s: f64,
    /// Simulated over wall-clock time.
    #[pyo3(get)]
    real_time_factor: f64,
    /// Plant steps taken.
    #[pyo3(get)]
    steps: u64,
    /// Model evaluations.
    #[pyo3(get)]
    evaluations: u64,
    /// None, or the log written: path, messages per topic, totals.
    #[pyo3(get)]
    log: Py<PyAny>,
    /// None, or the files written to `out`: csv, json, svg, png (paths as str).
    #[pyo3(get)]
    files: Py<PyAny>,
    /// Number of samples.
    samples: usize,
    /// The outcome as `tiltsim run` prints it.
    report: String,
}

impl RunResult {
    fn from_outcome(
        py: Python<'_>,
        s: &Scenario,
        o: &RunOutcome,
        files: Option<sim_cli::run_report::RunFiles>,
    ) -> PyResult<Self> {
        let signals = columns_dict(py, &o.trajectory)?;
        let time = match signals.get_item("time")? {
            Some(t) => t.unbind(),
            None => PyArray1::<f64>::zeros(py, 0, false).into_any().unbind(),
        };
        let criteria = PyList::empty(py);
        for c in &o.criteria {
            let d = PyDict::new(py);
            d.set_item("name", &c.name)?;
            d.set_item("signal", &c.signal)?;
            d.set_item("passed", c.passed)?;
            d.set_item("margin", c.margin)?;
            d.set_item("worst_value", c.worst_value)?;
            d.set_item("worst_time_s", c.worst_time_s)?;
            d.set_item("bounds", &c.bounds)?;
            criteria.append(d)?;
        }
        let events = PyList::empty(py);
        for e in &o.events {
            let d = PyDict::new(py);
            d.set_item("time_s", e.time_s)?;
            d.set_item("kind", e.kind)?;
            d.set_item("text", &e.text)?;
            events.append(d)?;
        }
        let divergence = match &o.divergence {
            None => py.None(),
            Some(dv) => {
                let d = PyDict::new(py);
                d.set_item("time_s", dv.time_s)?;
                d.set_item("state", &dv.state)?;
                d.set_item("value", dv.value)?;
                d.set_item("reason", &dv.reason)?;
                d.set_item("message", dv.to_string())?;
                d.into_any().unbind()
            }
        };
        let log = match &o.log {
            None => py.None(),
            Some(l) => {
                let d = PyDict::new(py);
                d.set_item("path", l.path.display().to_string())?;
                d.set_item("messages", l.messages.clone())?;
                d.set_item("total_messages", l.total_messages)?;
                d.set_item("chunks", l.chunks)?;
                d.set_item("bytes", l.bytes)?;
                d.into_any().unbind()
            }
        };
        let files = match files {
            None => py.None(),
            Some(f) => {
                let d = PyDict::new(py);
                for (k, p) in [
                    ("csv", &f.csv),
                    ("json", &f.json),
                    ("svg", &f.svg),
                    ("png", &f.png),
                ] {
                    if p.exists() {
                        d.set_item(k, p.display().to_string())?;
                    }
                }
                d.into_any().unbind()
            }
        };
        Ok(Self {
            name: o.name.clone(),
            scenario_path: o.scenario_path.display().to_string(),
            scenario_text: s.text.clone(),
            seed: o.seed,
            names: o.trajectory.names().to_vec(),
            time,
            signals: signals.unbind(),
            passed: o.passed(),
            verdict: verdict(o),
            criteria: criteria.unbind(),
            events: events.unbind(),
            divergence,
            summary_json: json_to_py(py, &summary_json(o))?,
            simulated_s: o.simulated_s,
            wall_s: o.wall_s,
            real_time_factor: o.real_time_factor(),
            steps: o.steps,
            evaluations: o.evaluations,
            log,
            files,
            samples: o.trajectory.len(),
            report: format_outcome(o),
        })
    }

    fn unknown_signal(&self, name: &str) -> PyErr {
        PyKeyError::new_err(format!(
            "unknown signal {name:?}; the run's signals are: {}",
            self.names.join(", ")
        ))
    }
}

#[pymethods]
impl RunResult {
    /// The signal `name` as a float64 array (`result["altitude_m"]`); `KeyError` listing
    /// the signals for an unknown name.
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.signals
            .bind(py)
            .get_item(name)?
            .ok_or_else(|| self.unknown_signal(name))
    }

    fn __contains__(&self, py: Python<'_>, name: &str) -> PyResult<bool> {
        self.signals.bind(py).contains(name)
    }

    fn __len__(&self) -> usize {
        self.samples
    }

    /// The path of the MCAP log written (`log=` of `run`), or None.
    #[getter]
    fn log_path(&self, py: Python<'_>) -> PyResult<Option<String>> {
        let log = self.log.bind(py);
        if log.is_none() {
            return Ok(None);
        }
        log.get_item("path")?.extract().map(Some)
    }

    /// The signals as one float64 array of shape (samples, signals), columns in the order
    /// of `names` (`time` first).
    fn to_numpy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let signals = self.signals.bind(py);
        let mut columns = Vec::with_capacity(self.names.len());
        for name in &self.names {
            columns.push(
                signals
                    .get_item(name)?
                    .ok_or_else(|| self.unknown_signal(name))?,
            );
        }
        let np = py.import("numpy")?;
        if columns.is_empty() {
            return np.call_method1("zeros", ((self.samples, 0),));
        }
        np.call_method1("column_stack", (PyList::new(py, columns)?,))
    }

    /// The outcome as `tiltsim run` prints it: verdict, events, the criteria table, the log.
    fn summary(&self) -> String {
        self.report.clone()
    }

    fn __str__(&self) -> String {
        self.report.clone()
    }

    /// The signals as a `pandas.DataFrame` indexed by `time` (one column per other
    /// signal). Raises `ImportError` when pandas is not installed.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py.import("pandas").map_err(|e| {
            if e.is_instance_of::<PyImportError>(py) {
                PyImportError::new_err(format!(
                    "RunResult.to_pandas() needs pandas, which cannot be imported ({e}); \
                     install it with `pip install pandas`, or use RunResult.signals (a \
                     dict of numpy arrays)"
                ))
            } else {
                e
            }
        })?;
        let signals = self.signals.bind(py);
        let data = PyDict::new(py);
        for name in self.names.iter().filter(|n| *n != "time") {
            if let Some(v) = signals.get_item(name)? {
                data.set_item(name, v)?;
            }
        }
        let kw = PyDict::new(py);
        kw.set_item("name", "time")?;
        let index = pd
            .getattr("Index")?
            .call((self.time.bind(py),), Some(&kw))?;
        let kw = PyDict::new(py);
        kw.set_item("index", index)?;
        pd.getattr("DataFrame")?.call((data,), Some(&kw))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let criteria = self.criteria.bind(py);
        let mut met = 0;
        for c in criteria.iter() {
            if c.get_item("passed")?.is_truthy()? {
                met += 1;
            }
        }
        Ok(format!(
            "RunResult(name={}, seed={}, verdict={}, criteria={}/{} met, samples={}, \
             signals={}, simulated_s={:.3}, real_time_factor={:.1})",
            PyString::new(py, &self.name).repr()?,
            self.seed,
            self.verdict,
            met,
            criteria.len(),
            self.samples,
            self.names.len(),
            self.simulated_s,
            self.real_time_factor
        ))
    }
}

/// The seed argument: None or an integer in [0, 2⁶⁴).
fn seed_arg(seed: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u64>> {
    let Some(v) = seed.filter(|v| !v.is_none()) else {
        return Ok(None);
    };
    if v.is_instance_of::<PyBool>() || !v.hasattr("__index__")? {
        return Err(PyTypeError::new_err(format!(
            "seed must be an int or None, not {}",
            type_name(v)
        )));
    }
    v.extract::<u64>().map(Some).map_err(|_| {
        PyValueError::new_err(format!(
            "seed must lie within [0, 2**64 - 1], got {}",
            v.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })
}

/// Flies a scenario with the software-in-the-loop runner of `tiltsim run`.
///
/// The controller is the one the scenario names (`controller.kind`; the runner has the
/// open-loop pass-through `open_loop`, the default), called at `controller.rate_hz`;
/// the signals are sampled at `logging.rate_hz` (default 100 Hz).
///
/// `scenario` is the path (str or os.PathLike) of a scenario TOML file, or a dict with
/// the same structure (tables as dicts, arrays of tables such as `criterion` as lists of
/// dicts); relative paths in a dict (its `aircraft`) resolve against the current
/// directory, and messages name it `<dict>`. `seed` replaces the scenario's seed (sensor
/// noise, dropouts, turbulence). `log` is the path of an MCAP log to write (None: no
/// log); `out` a directory (created if needed) for the trajectory CSV, the JSON summary
/// and the figure (SVG and PNG), named after the file's stem (`scenario` for a dict).
/// The GIL is released while the scenario is checked and flown.
///
/// Returns a `RunResult`. A run that diverges does not raise: it returns with
/// `passed == False`, `verdict == "DIVERGED"` and `divergence` set (the log is
/// finished). Raises `ConfigError` for a bad scenario (the message names the file, the
/// key and the reason, e.g. `<dict>: criterion[0].signal: unknown signal ...`),
/// `FileError` for a file that cannot be read or written, `RunError` when the initial
/// trim does not converge, `TypeError`/`ValueError` for bad arguments.
///
/// Example (from the repository root):
///
/// >>> import os, tempfile, tiltsim
/// >>> log = os.path.join(tempfile.mkdtemp(), "uam.mcap")
/// >>> r = tiltsim.run("assets/scenarios/uam_rotor_failure.toml", seed=3, log=log)
/// >>> r.verdict, r.seed, [(e["time_s"], e["kind"], e["text"]) for e in r.events]
/// ('PASS', 3, [(1.0, 'failure', 'rotor_out rotor1_front_left')])
/// >>> len(r.time), float(r.time[1] - r.time[0]), bool(r["roll_deg"][-1] < 0)  # rolls left
/// (201, 0.01, True)
/// >>> [(c["signal"], c["passed"]) for c in r.criteria][:2]
/// [('roll_deg', True), ('roll_deg', True)]
/// >>> r.log_path == log, r.log["messages"]["/state"]
/// (True, 201)
/// >>> try:
/// ...     tiltsim.run({"name": "x", "aircraft": "assets/aircraft/uam_6rotor.toml",
/// ...                  "duration_s": -1.0})
/// ... except tiltsim.ConfigError as e:
/// ...     print(e)
/// <dict>: duration_s: must lie within [0, 86400], got -1
#[pyfunction]
#[pyo3(signature = (scenario, *, seed = None, log = None, out = None))]
pub(crate) fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    seed: Option<&Bound<'_, PyAny>>,
    log: Option<PathBuf>,
    out: Option<PathBuf>,
) -> PyResult<RunResult> {
    let seed = seed_arg(seed)?;
    let (mut s, stem) = load_scenario(py, scenario)?;
    if let Some(seed) = seed {
        s = s.with_seed(seed);
    }
    let mut controller = controller_for(&s).map_err(to_py_err)?;
    let (o, files) = py
        .allow_threads(|| -> sim_cli::Result<_> {
            let mut opts = RunOptions {
                log_path: log,
                ..RunOptions::default()
            };
            opts.metadata
                .insert("caller".into(), "tiltsim.run (Python)".into());
            let o = run_scenario(&s, controller.as_mut(), &opts)?;
            let files = match &out {
                Some(dir) => {
                    std::fs::create_dir_all(dir).map_err(|e| sim_cli::Error::io(dir, e))?;
                    Some(write_outputs(dir, &stem, &s, &o, true)?)
                }
                None => None,
            };
            Ok((o, files))
        })
        .map_err(to_py_err)?;
    RunResult::from_outcome(py, &s, &o, files)
}

// ---------------------------------------------------------------------------------------
// tiltsim.read_log
// ---------------------------------------------------------------------------------------

/// An MCAP run log read back: channels as numpy arrays, metadata, and how reading ended.
#[pyclass(frozen, module = "tiltsim._tiltsim")]
pub(crate) struct Log {
    /// The file read.
    #[pyo3(get)]
    path: String,
    data: LogData,
}

impl Log {
    fn channel_data(&self, topic: &str) -> PyResult<&ChannelData> {
        self.data.channel(topic).ok_or_else(|| {
            PyKeyError::new_err(format!(
                "{}: no channel {topic:?}; the log's topics are: {}",
                self.path,
                self.data
                    .channels
                    .keys()
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
    }
}

#[pymethods]
impl Log {
    /// Every channel's topic (declared channels, with or without messages), sorted.
    #[getter]
    fn topics(&self) -> Vec<String> {
        self.data.channels.keys().cloned().collect()
    }

    /// Metadata records: name → {key: value}.
    #[getter]
    fn metadata<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, record) in &self.data.metadata {
            d.set_item(name, record.clone())?;
        }
        Ok(d)
    }

    /// How reading ended: `complete`, `truncated` (None or why reading stopped),
    /// `bytes`, `complete_bytes`, `data_end`, `summary_present`, `chunks`, `messages`,
    /// `expected_messages` (None or topic → count from the summary).
    #[getter]
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.data.status;
        let d = PyDict::new(py);
        d.set_item("complete", s.truncated.is_none() && s.summary_present)?;
        d.set_item("truncated", s.truncated.clone())?;
        d.set_item("bytes", s.bytes)?;
        d.set_item("complete_bytes", s.complete_bytes)?;
        d.set_item("data_end", s.data_end)?;
        d.set_item("summary_present", s.summary_present)?;
        d.set_item("chunks", s.chunks)?;
        d.set_item("messages", s.messages)?;
        d.set_item("expected_messages", s.expected_messages.clone())?;
        Ok(d)
    }

    /// The numeric columns of channel `topic`: `time` (log time [s]) first, then every
    /// numeric field by flattened name (`pos_ned_m[0]`, `aero.force_b_n[2]`, …) in name
    /// order, float64 arrays with one entry per message (NaN where a message lacks the
    /// field or held null). `KeyError` for an unknown topic.
    fn channel<'py>(&self, py: Python<'py>, topic: &str) -> PyResult<Bound<'py, PyDict>> {
        let c = self.channel_data(topic)?;
        let d = PyDict::new(py);
        d.set_item("time", PyArray1::from_slice(py, &c.time))?;
        for (name, values) in &c.fields {
            d.set_item(name, PyArray1::from_slice(py, values))?;
        }
        Ok(d)
    }

    /// The text columns of channel `topic` (e.g. `kind`, `text` of `/events`): name →
    /// list of str, one entry per message.
    fn text<'py>(&self, py: Python<'py>, topic: &str) -> PyResult<Bound<'py, PyDict>> {
        let c = self.channel_data(topic)?;
        let d = PyDict::new(py);
        for (name, values) in &c.text {
            d.set_item(name, values.clone())?;
        }
        Ok(d)
    }

    /// What channel `topic` is: `topic`, `schema_name`, `schema_encoding`,
    /// `message_encoding`, `messages` (count read), `undecoded` (messages that were not
    /// JSON objects), `fields` and `text_fields` (names).
    fn channel_info<'py>(&self, py: Python<'py>, topic: &str) -> PyResult<Bound<'py, PyDict>> {
        let c = self.channel_data(topic)?;
        let d = PyDict::new(py);
        d.set_item("topic", &c.topic)?;
        d.set_item("schema_name", &c.schema_name)?;
        d.set_item("schema_encoding", &c.schema_encoding)?;
        d.set_item("message_encoding", &c.message_encoding)?;
        d.set_item("messages", c.len())?;
        d.set_item("undecoded", c.undecoded)?;
        d.set_item("fields", c.fields.keys().cloned().collect::<Vec<_>>())?;
        d.set_item("text_fields", c.text.keys().cloned().collect::<Vec<_>>())?;
        Ok(d)
    }

    /// Channel `topic` as one table (`ChannelData::to_trajectory` of the Rust reader):
    /// `time` first, then the numeric fields in name order, as float64 arrays.
    #[pyo3(signature = (topic = "/state"))]
    fn trajectory<'py>(&self, py: Python<'py>, topic: &str) -> PyResult<Bound<'py, PyDict>> {
        let c = self.channel_data(topic)?;
        columns_dict(py, &c.to_trajectory())
    }

    fn __contains__(&self, topic: &str) -> bool {
        self.data.channels.contains_key(topic)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let s = &self.data.status;
        let state = if s.truncated.is_some() {
            "truncated"
        } else if s.summary_present {
            "complete"
        } else {
            "no summary"
        };
        Ok(format!(
            "Log(path={}, {state}, topics={}, messages={}, chunks={})",
            PyString::new(py, &self.path).repr()?,
            self.data.channels.len(),
            s.messages,
            s.chunks
        ))
    }
}

/// Reads an MCAP run log written by `tiltsim run` or `tiltsim.run(..., log=...)`.
///
/// `path` is a str or os.PathLike. A log whose writer was killed (no summary, a chunk
/// cut short) still gives every message of its complete chunks: `status["truncated"]`
/// then says where reading stopped, and `status["complete"]` is False. Raises
/// `FileError` for a file that cannot be read or is not MCAP. The GIL is released while
/// the file is read.
///
/// Example (from the repository root):
///
/// >>> import os, tempfile, numpy as np, tiltsim
/// >>> path = os.path.join(tempfile.mkdtemp(), "hover.mcap")
/// >>> r = tiltsim.run("assets/scenarios/uam_hover.toml", log=path)
/// >>> log = tiltsim.read_log(path)
/// >>> log.status["complete"], "/state" in log, log.channel_info("/state")["schema_name"]
/// (True, True, 'tiltsim.State')
/// >>> state = log.channel("/state")                    # time, then every numeric field
/// >>> len(state["time"]) == len(r.time), bool(np.all(state["pos_ned_m[2]"] == r["down_m"]))
/// (True, True)
/// >>> log.text("/events")["kind"][:1], log.metadata["run"]["controller"]
/// (['criterion'], 'open_loop')
#[pyfunction]
pub(crate) fn read_log(py: Python<'_>, path: PathBuf) -> PyResult<Log> {
    let data = py
        .allow_threads(|| sim_cli::read_mcap::read_log(&path))
        .map_err(to_py_err)?;
    Ok(Log {
        path: path.display().to_string(),
        data,
    })
}
