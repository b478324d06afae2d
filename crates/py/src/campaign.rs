//! Monte Carlo campaigns for `tiltsim.campaign` (the Python package's `campaign` module
//! fans runs out over Dask): a campaign spec built and checked from a scenario file and
//! settings, and the runs of a spec flown by index, each a row of the outcome table
//! (`sim_cli::campaign`; the row's fields are [`columns`]).
use crate::to_py_err;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use sim_cli::campaign::{csv_columns, Campaign, CampaignRecord, CampaignSettings, CampaignSpec};
use std::path::PathBuf;

fn parse_spec(spec: &str) -> PyResult<Campaign> {
    let spec: CampaignSpec = serde_json::from_str(spec)
        .map_err(|e| PyValueError::new_err(format!("spec: not a campaign spec: {e}")))?;
    Campaign::from_spec(&spec).map_err(to_py_err)
}

/// The table's columns and their numpy dtype codes, for campaign `c`.
fn columns(c: &Campaign) -> Vec<(String, &'static str)> {
    csv_columns(&c.criteria_names())
        .into_iter()
        .map(|name| {
            let kind = match name.as_str() {
                "run" | "sensor_seed" | "wind_seed" => "u8",
                "failed_rotor" => "i8",
                "diverged" | "non_finite" | "ground_contact" | "crashed" | "criteria_passed" => "?",
                "divergence" => "U",
                _ => "f8",
            };
            (name, kind)
        })
        .collect()
}

/// One record as a tuple in the order of [`columns`].
fn row<'py>(py: Python<'py>, r: &CampaignRecord) -> PyResult<Bound<'py, PyTuple>> {
    let s = &r.sample;
    let mut v: Vec<PyObject> = vec![
        s.run.into_pyobject(py)?.into_any().unbind(),
        s.sensor_seed.into_pyobject(py)?.into_any().unbind(),
        s.wind_seed.into_pyobject(py)?.into_any().unbind(),
    ];
    for f in &s.factors {
        v.push(f.into_pyobject(py)?.into_any().unbind());
    }
    v.push(
        (s.failed_rotor.unwrap_or(0) as i64)
            .into_pyobject(py)?
            .into_any()
            .unbind(),
    );
    v.push(s.failure_time_s.into_pyobject(py)?.into_any().unbind());
    for b in [
        r.diverged,
        r.non_finite,
        r.ground_contact,
        r.crashed,
        r.criteria_passed,
    ] {
        v.push(b.into_pyobject(py)?.to_owned().into_any().unbind());
    }
    v.push(
        r.worst_altitude_deviation_m
            .into_pyobject(py)?
            .into_any()
            .unbind(),
    );
    v.push(r.simulated_s.into_pyobject(py)?.into_any().unbind());
    for m in &r.margins {
        v.push(m.into_pyobject(py)?.into_any().unbind());
    }
    v.push(r.divergence.as_str().into_pyobject(py)?.into_any().unbind());
    PyTuple::new(py, v)
}

/// Builds and checks the campaign of scenario file `scenario` with `settings_json` (the
/// fields of `sim_cli::campaign::CampaignSettings` as JSON). Returns `(spec, columns)`:
/// the spec as JSON text (the scenario and aircraft texts included, so that workers need
/// no files) and the table's `(name, dtype)` pairs. The GIL is released while the
/// scenario is read and its nominal run is built.
#[pyfunction]
pub(crate) fn campaign_spec(
    py: Python<'_>,
    scenario: PathBuf,
    settings_json: &str,
) -> PyResult<(String, Vec<(String, &'static str)>)> {
    let settings: CampaignSettings = serde_json::from_str(settings_json)
        .map_err(|e| PyValueError::new_err(format!("campaign settings: {e}")))?;
    let c = py
        .allow_threads(|| Campaign::load(&scenario, settings))
        .map_err(to_py_err)?;
    let spec = serde_json::to_string(&c.spec())
        .map_err(|e| PyValueError::new_err(format!("campaign spec: {e}")))?;
    Ok((spec, columns(&c)))
}

/// Flies runs `runs` (indices) of the campaign `spec`, one after another in this thread,
/// and returns one tuple per run in the given order. The GIL is released while flying.
#[pyfunction]
pub(crate) fn campaign_runs<'py>(
    py: Python<'py>,
    spec: &str,
    runs: Vec<u64>,
) -> PyResult<Vec<Bound<'py, PyTuple>>> {
    let c = parse_spec(spec)?;
    let records = py
        .allow_threads(|| {
            runs.iter()
                .map(|&k| c.run_one(k))
                .collect::<sim_cli::Result<Vec<_>>>()
        })
        .map_err(to_py_err)?;
    records.iter().map(|r| row(py, r)).collect()
}

/// Flies every run of the campaign `spec` on all cores of this machine (rayon, as
/// `tiltsim campaign` does) and returns one tuple per run in run order. The GIL is
/// released while flying.
#[pyfunction]
pub(crate) fn campaign_all<'py>(py: Python<'py>, spec: &str) -> PyResult<Vec<Bound<'py, PyTuple>>> {
    let c = parse_spec(spec)?;
    let records = py.allow_threads(|| c.run_all(None)).map_err(to_py_err)?;
    records.iter().map(|r| row(py, r)).collect()
}
