//! The level-flight envelope of `tiltsim envelope` from Python: [`envelope`] returns a
//! dict of numpy arrays over airspeed × tilt.
//!
//! Only argument conversion lives here: the envelope is `sim_cli::envelope::envelope`
//! (level-flight trims over the grid in parallel, `sim_cli::trim_grid`).
use crate::aircraft::array;
use crate::trim::{aircraft_arg, finite, request_error, status_name, type_name};
use numpy::ndarray::{Array2, Array3};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArrayLike1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sim_cli::envelope::{envelope as run_envelope, EnvelopePoint, EnvelopeSpec, SpeedSummary};

/// Most points along one envelope axis (as `tiltsim envelope`'s ranges).
const MAX_AXIS_POINTS: usize = 10_000;

/// A 1-D array-like argument of finite numbers (at least one, at most
/// [`MAX_AXIS_POINTS`]).
fn axis(arg: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let arr: PyArrayLike1<'_, f64, AllowTypeChange> = arg.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected a 1-D array-like of numbers, not {}",
            type_name(arg)
        ))
    })?;
    let v: Vec<f64> = arr.as_array().iter().copied().collect();
    if v.is_empty() || v.len() > MAX_AXIS_POINTS {
        return Err(PyValueError::new_err(format!(
            "{what}: needs 1 … {MAX_AXIS_POINTS} values, got {}",
            v.len()
        )));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}[{i}] is {} (every value must be finite)",
            v[i]
        )));
    }
    Ok(v)
}

/// The level-flight envelope over airspeed × tilt (`tiltsim envelope`): a level-flight
/// trim at every grid point, in parallel on all cores (the GIL is released).
///
/// `speeds_mps` (default 0, 1, …, 30) and `tilts_deg` (default 0, 5, …, 90): the grid
/// axes, 1-D array-likes. Returns a dict: per grid point, arrays of shape (tilts,
/// speeds): `trimmed` (bool), `status` (list of lists of str), `residual`,
/// `iterations`, `pitch_deg`, `pitch_surface_deg`, `peak_speed_fraction`,
/// `airframe_load_factor`, `propeller_load_factor`, and `rotor_speed_revps` (tilts,
/// speeds, rotors); per airspeed: `tilt_min_deg`, `tilt_max_deg` (NaN where no tilt
/// trims), `trimmed_count`, `eta_airframe_max`, `phase` (`hover`, `transition`,
/// `cruise`); and `speeds_mps`, `tilts_deg`, `weight_n`, `cl_max`, `stall_speed_mps`,
/// `hover_limit_mps`, `cruise_from_mps`.
///
/// Example (from the repository root):
///
/// >>> import tiltsim
/// >>> e = tiltsim.envelope("assets/aircraft/evtol_8prop.toml", [10.0, 24.0], [0.0, 90.0])
/// >>> e["trimmed"].tolist()        # tilt 0 (rows) trims only above the stall speed
/// [[False, True], [True, True]]
#[pyfunction]
#[pyo3(signature = (aircraft, speeds_mps = None, tilts_deg = None, *, altitude_m = 0.0,
                    max_pitch_deg = 15.0))]
pub(crate) fn envelope<'py>(
    py: Python<'py>,
    aircraft: &Bound<'py, PyAny>,
    speeds_mps: Option<&Bound<'py, PyAny>>,
    tilts_deg: Option<&Bound<'py, PyAny>>,
    altitude_m: f64,
    max_pitch_deg: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let mut spec = EnvelopeSpec::default();
    if let Some(s) = speeds_mps {
        spec.speeds_mps = axis(s, "speeds_mps")?;
    }
    if let Some(t) = tilts_deg {
        spec.tilts_rad = axis(t, "tilts_deg")?
            .into_iter()
            .map(f64::to_radians)
            .collect();
    }
    if let Some(i) = spec.speeds_mps.iter().position(|v| *v < 0.0) {
        return Err(PyValueError::new_err(format!(
            "speeds_mps[{i}]: airspeeds must not be negative, got {}",
            spec.speeds_mps[i]
        )));
    }
    finite("altitude_m", altitude_m)?;
    finite("max_pitch_deg", max_pitch_deg)?;
    if !(max_pitch_deg > 0.0 && max_pitch_deg < 86.0) {
        return Err(PyValueError::new_err(format!(
            "max_pitch_deg: must be within 0 … 86°, got {max_pitch_deg}"
        )));
    }
    spec.altitude_m = altitude_m;
    spec.max_pitch_rad = max_pitch_deg.to_radians();
    let a = aircraft_arg(aircraft)?;
    let model = a.get().model();
    let e = py
        .allow_threads(|| run_envelope(model, &spec))
        .map_err(|e| {
            request_error(
                e,
                &[("--tilt-deg", "tilts_deg"), ("--speeds", "speeds_mps")],
            )
        })?;
    let (nt, nv, nr) = (
        e.spec.tilts_rad.len(),
        e.spec.speeds_mps.len(),
        model.model.rotors_used(),
    );
    let grid = |f: &dyn Fn(&EnvelopePoint) -> f64| -> Bound<'py, PyAny> {
        Array2::from_shape_fn((nt, nv), |(t, v)| f(&e.points[t * nv + v]))
            .into_pyarray(py)
            .into_any()
    };
    let d = PyDict::new(py);
    d.set_item("speeds_mps", array(py, &e.spec.speeds_mps))?;
    let tilts: Vec<f64> = e.spec.tilts_rad.iter().map(|t| t.to_degrees()).collect();
    d.set_item("tilts_deg", array(py, &tilts))?;
    d.set_item(
        "trimmed",
        Array2::from_shape_fn((nt, nv), |(t, v)| e.points[t * nv + v].trimmed()).into_pyarray(py),
    )?;
    let status: Vec<Vec<&str>> = (0..nt)
        .map(|t| {
            (0..nv)
                .map(|v| status_name(e.points[t * nv + v].status))
                .collect()
        })
        .collect();
    d.set_item("status", status)?;
    d.set_item("residual", grid(&|p| p.residual))?;
    d.set_item(
        "iterations",
        Array2::from_shape_fn((nt, nv), |(t, v)| e.points[t * nv + v].iterations as i64)
            .into_pyarray(py),
    )?;
    d.set_item("pitch_deg", grid(&|p| p.pitch_rad.to_degrees()))?;
    d.set_item(
        "pitch_surface_deg",
        grid(&|p| p.pitch_surface_rad.to_degrees()),
    )?;
    d.set_item("peak_speed_fraction", grid(&|p| p.peak_speed_fraction))?;
    d.set_item("airframe_load_factor", grid(&|p| p.airframe_load_factor))?;
    d.set_item("propeller_load_factor", grid(&|p| p.propeller_load_factor))?;
    d.set_item(
        "rotor_speed_revps",
        Array3::from_shape_fn((nt, nv, nr), |(t, v, i)| {
            e.points[t * nv + v]
                .rotor_speed_revps
                .get(i)
                .copied()
                .unwrap_or(f64::NAN)
        })
        .into_pyarray(py),
    )?;
    let deg_or_nan = |x: Option<f64>| x.map_or(f64::NAN, f64::to_degrees);
    let per_speed = |f: &dyn Fn(&SpeedSummary) -> f64| -> Bound<'py, PyAny> {
        let v: Vec<f64> = e.speeds.iter().map(f).collect();
        array(py, &v)
    };
    d.set_item("tilt_min_deg", per_speed(&|s| deg_or_nan(s.tilt_min_rad)))?;
    d.set_item("tilt_max_deg", per_speed(&|s| deg_or_nan(s.tilt_max_rad)))?;
    let counts: Vec<i64> = e.speeds.iter().map(|s| s.trimmed as i64).collect();
    d.set_item("trimmed_count", PyArray1::from_vec(py, counts))?;
    d.set_item("eta_airframe_max", per_speed(&|s| s.eta_airframe_max))?;
    let phases: Vec<&str> = e.speeds.iter().map(|s| s.phase.name()).collect();
    d.set_item("phase", phases)?;
    d.set_item("weight_n", e.weight_n)?;
    d.set_item("cl_max", e.cl_max)?;
    d.set_item("stall_speed_mps", e.stall_speed_mps)?;
    d.set_item("hover_limit_mps", e.hover_limit_mps)?;
    d.set_item("cruise_from_mps", e.cruise_from_mps)?;
    Ok(d)
}
