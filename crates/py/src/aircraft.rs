//! The `Aircraft` class: one aircraft file loaded by [`sim_cli::aircraft_file::Aircraft`],
//! its derived properties ([`sim_cli::aircraft_report::analyse`]), its hover point
//! ([`fdm_core::hover::hover`]) and the model's state derivative
//! ([`fdm_core::tiltrotor::TiltRotor::derivative`]).
//!
//! Only conversions live here: Python mappings of array-likes to [`AircraftState`] and
//! [`Commands`] (lengths checked against the vehicle, every value finite), and the
//! [`Outputs`] back to numpy arrays.

use crate::{to_py_err, RunError};
use fdm_core::atmosphere::Us1976;
use fdm_core::earth::{EarthModel, FlatEarth, Geodetic, Wgs84};
use fdm_core::flight_condition::Environment;
use fdm_core::hover::{hover, HoverStatus};
use fdm_core::quaternion::{EulerAngles, Quaternion};
use fdm_core::rigid_body::{self, MassProperties};
use fdm_core::tiltrotor::{
    AircraftState, Commands, Faults, Outputs, MAX_ROTORS, MAX_SURFACES, STATE_LEN,
};
use fdm_core::{Matrix3, Vector3};
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArrayLike1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyMapping};
use sim_cli::aircraft_file::Aircraft as AircraftModel;
use sim_cli::aircraft_report::{analyse, sea_level, LevelSpeed, G0_MPS2};
use std::path::PathBuf;

/// Height of the ground below the NED origin when none is given [m]: far enough that the
/// landing gear never touches it.
const GROUND_FAR_BELOW_M: f64 = 1.0e6;

/// The names of the packed state (and of `state_dot`), in order: [`STATE_LEN`] entries.
pub(crate) fn state_names() -> Vec<String> {
    let mut names: Vec<String> = Vec::with_capacity(STATE_LEN);
    for axis in ["x", "y", "z"] {
        names.push(format!("pos_e_m_{axis}"));
    }
    for c in ["w", "x", "y", "z"] {
        names.push(format!("q_eb_{c}"));
    }
    for axis in ["x", "y", "z"] {
        names.push(format!("v_b_mps_{axis}"));
    }
    for axis in ["x", "y", "z"] {
        names.push(format!("omega_b_radps_{axis}"));
    }
    debug_assert_eq!(names.len(), rigid_body::STATE_LEN);
    for i in 0..MAX_ROTORS {
        names.push(format!("rotor_speed_revps_{i}"));
    }
    for i in 0..MAX_ROTORS {
        names.push(format!("tilt_rad_{i}"));
    }
    for i in 0..MAX_SURFACES {
        names.push(format!("surface_rad_{i}"));
    }
    names
}

/// The keys accepted in the `state` mapping.
const STATE_KEYS: [&str; 8] = [
    "pos_ned_m",
    "q_nb",
    "euler_deg",
    "v_b_mps",
    "omega_b_radps",
    "rotor_speed_revps",
    "tilt_rad",
    "surface_rad",
];

/// The keys accepted in the `commands` mapping.
const COMMAND_KEYS: [&str; 3] = ["rotor_speed_revps", "tilt_rad", "surface_rad"];

/// The float64 values of `value`, a 1-D array-like of exactly `len` finite numbers;
/// errors name `what` (e.g. `state['tilt_rad']`) and the expected length.
pub(crate) fn floats(
    value: &Bound<'_, PyAny>,
    what: &str,
    len: usize,
    meaning: &str,
) -> PyResult<Vec<f64>> {
    let arr: PyArrayLike1<'_, f64, AllowTypeChange> = value.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{what}: expected a 1-D array-like of {len} numbers ({meaning})"
        ))
    })?;
    let view = arr.as_array();
    if view.len() != len {
        return Err(PyValueError::new_err(format!(
            "{what}: expected length {len} ({meaning}), got {}",
            view.len()
        )));
    }
    let v: Vec<f64> = view.iter().copied().collect();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}[{i}] is {} (every value must be finite)",
            v[i]
        )));
    }
    Ok(v)
}

fn vec3(v: &[f64]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// The `(key, value)` pairs of a mapping argument, every key one of `allowed`.
fn entries<'py>(
    arg: &Bound<'py, PyAny>,
    what: &str,
    allowed: &[&str],
) -> PyResult<Vec<(String, Bound<'py, PyAny>)>> {
    let mapping = arg.downcast::<PyMapping>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what} must be a mapping (dict) of key to array-like, not {}",
            arg.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    let mut out = Vec::new();
    for item in mapping.items()?.iter() {
        let (key, value): (Bound<'py, PyAny>, Bound<'py, PyAny>) = item.extract()?;
        let key: String = key
            .extract()
            .map_err(|_| PyTypeError::new_err(format!("{what}: keys must be str, got {key}")))?;
        if !allowed.contains(&key.as_str()) {
            return Err(PyValueError::new_err(format!(
                "{what}: unknown key '{key}' (expected one of: {})",
                allowed.join(", ")
            )));
        }
        out.push((key, value));
    }
    Ok(out)
}

/// A loaded aircraft file: the tilt-rotor model, its labels and derived properties.
#[pyclass(frozen, module = "tiltsim._tiltsim")]
pub(crate) struct Aircraft {
    inner: AircraftModel,
}

impl Aircraft {
    pub(crate) fn nr(&self) -> usize {
        self.inner.model.rotors_used()
    }

    pub(crate) fn ns(&self) -> usize {
        self.inner.model.surface_count()
    }

    fn state_from(&self, state: &Bound<'_, PyAny>) -> PyResult<(AircraftState, Vector3<f64>)> {
        let (nr, ns) = (self.nr(), self.ns());
        let mut s = AircraftState::default();
        let mut pos_ned = Vector3::zeros();
        let mut q_nb = Quaternion::IDENTITY;
        let mut have_attitude: Option<String> = None;
        for (key, value) in entries(state, "state", &STATE_KEYS)? {
            let what = format!("state['{key}']");
            match key.as_str() {
                "pos_ned_m" => pos_ned = vec3(&floats(&value, &what, 3, "north, east, down")?),
                "q_nb" | "euler_deg" => {
                    if let Some(other) = &have_attitude {
                        return Err(PyValueError::new_err(format!(
                            "state: give either 'q_nb' or 'euler_deg', not both ('{other}' \
                             and '{key}')"
                        )));
                    }
                    if key == "q_nb" {
                        let q = floats(&value, &what, 4, "w, x, y, z; scalar first")?;
                        let q = Quaternion::new(q[0], q[1], q[2], q[3]);
                        let norm = q.norm();
                        if (norm - 1.0).abs() > 1e-6 {
                            return Err(PyValueError::new_err(format!(
                                "{what}: not a unit quaternion (norm {norm})"
                            )));
                        }
                        q_nb = q.normalized();
                    } else {
                        let e = floats(&value, &what, 3, "roll, pitch, yaw in degrees")?;
                        q_nb = Quaternion::from_euler(&EulerAngles {
                            roll_rad: e[0].to_radians(),
                            pitch_rad: e[1].to_radians(),
                            yaw_rad: e[2].to_radians(),
                        });
                    }
                    have_attitude = Some(key.clone());
                }
                "v_b_mps" => s.body.v_b_mps = vec3(&floats(&value, &what, 3, "body x, y, z")?),
                "omega_b_radps" => {
                    s.body.omega_b_radps = vec3(&floats(&value, &what, 3, "body x, y, z")?)
                }
                "rotor_speed_revps" => s.rotor_speed_revps[..nr].copy_from_slice(&floats(
                    &value,
                    &what,
                    nr,
                    "one per rotor",
                )?),
                "tilt_rad" => {
                    s.tilt_rad[..nr].copy_from_slice(&floats(&value, &what, nr, "one per rotor")?)
                }
                _ => s.surface_rad[..ns].copy_from_slice(&floats(
                    &value,
                    &what,
                    ns,
                    "one per surface",
                )?),
            }
        }
        // Position and attitude are placed in the Earth frame by the caller, which knows
        // the Earth model; the body state holds the NED attitude until then.
        s.body.q_eb = q_nb;
        Ok((s, pos_ned))
    }

    /// The loaded aircraft file.
    pub(crate) fn model(&self) -> &AircraftModel {
        &self.inner
    }

    /// The environment of [`Self::derivative`]'s arguments: `earth` (`"flat"` or
    /// `"wgs84"`), the NED origin at `altitude_m`, the ground at `ground_altitude_m` (far
    /// below when `None`); also the origin's Earth model and geodetic position.
    pub(crate) fn environment(
        earth: &str,
        altitude_m: f64,
        ground_altitude_m: Option<f64>,
    ) -> PyResult<(Environment, Geodetic)> {
        for (what, x) in [
            ("altitude_m", Some(altitude_m)),
            ("ground_altitude_m", ground_altitude_m),
        ] {
            if let Some(x) = x.filter(|x| !x.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "{what} is {x} (must be finite)"
                )));
            }
        }
        let origin = Geodetic {
            altitude_m,
            ..Default::default()
        };
        let model = match earth {
            "flat" => EarthModel::Flat(FlatEarth {
                origin,
                ..Default::default()
            }),
            "wgs84" => EarthModel::Wgs84(Wgs84::default()),
            other => {
                return Err(PyValueError::new_err(format!(
                    "earth: unknown model '{other}' (expected 'flat' or 'wgs84')"
                )))
            }
        };
        let env = Environment {
            earth: model,
            atmosphere: Us1976::default(),
            ground_altitude_m: ground_altitude_m.unwrap_or(altitude_m - GROUND_FAR_BELOW_M),
        };
        Ok((env, origin))
    }

    /// The environment, state (placed in the Earth frame), commands and wind of
    /// [`Self::derivative`]'s arguments, validated (errors name the key).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn point_from(
        &self,
        state: &Bound<'_, PyAny>,
        commands: Option<&Bound<'_, PyAny>>,
        wind_ned_mps: Option<&Bound<'_, PyAny>>,
        earth: &str,
        altitude_m: f64,
        ground_altitude_m: Option<f64>,
    ) -> PyResult<(Environment, AircraftState, Commands, Vector3<f64>)> {
        let (mut s, pos_ned) = self.state_from(state)?;
        let cmd = self.commands_from(commands, &s)?;
        let wind = match wind_ned_mps {
            Some(w) => vec3(&floats(w, "wind_ned_mps", 3, "north, east, down")?),
            None => Vector3::zeros(),
        };
        let (env, origin) = Self::environment(earth, altitude_m, ground_altitude_m)?;
        let q_en = env.earth.q_en(&origin);
        let q_nb = s.body.q_eb;
        s.body.pos_e_m = match env.earth {
            EarthModel::Flat(_) => pos_ned,
            EarthModel::Wgs84(_) => env.earth.position_e(&origin) + q_en.rotate(&pos_ned),
        };
        s.body.q_eb = q_en.mul(&q_nb);
        Ok((env, s, cmd, wind))
    }

    pub(crate) fn commands_from(
        &self,
        commands: Option<&Bound<'_, PyAny>>,
        s: &AircraftState,
    ) -> PyResult<Commands> {
        let (nr, ns) = (self.nr(), self.ns());
        let mut c = Commands {
            rotor_speed_revps: s.rotor_speed_revps,
            tilt_rad: s.tilt_rad,
            surface_rad: s.surface_rad,
            ..Default::default()
        };
        let Some(commands) = commands else {
            return Ok(c);
        };
        for (key, value) in entries(commands, "commands", &COMMAND_KEYS)? {
            let what = format!("commands['{key}']");
            match key.as_str() {
                "rotor_speed_revps" => c.rotor_speed_revps[..nr].copy_from_slice(&floats(
                    &value,
                    &what,
                    nr,
                    "one per rotor",
                )?),
                "tilt_rad" => {
                    c.tilt_rad[..nr].copy_from_slice(&floats(&value, &what, nr, "one per rotor")?)
                }
                _ => c.surface_rad[..ns].copy_from_slice(&floats(
                    &value,
                    &what,
                    ns,
                    "one per surface",
                )?),
            }
        }
        Ok(c)
    }
}

fn matrix<'py>(py: Python<'py>, m: &Matrix3<f64>) -> Bound<'py, PyAny> {
    Array2::from_shape_fn((3, 3), |(i, j)| m[(i, j)])
        .into_pyarray(py)
        .into_any()
}

pub(crate) fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

fn vector<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyAny> {
    array(py, v.as_slice())
}

fn rows<'py>(py: Python<'py>, v: impl ExactSizeIterator<Item = Vector3<f64>>) -> Bound<'py, PyAny> {
    let v: Vec<Vector3<f64>> = v.collect();
    Array2::from_shape_fn((v.len(), 3), |(i, j)| v[i][j])
        .into_pyarray(py)
        .into_any()
}

fn mass_items(d: &Bound<'_, PyDict>, suffix: &str, m: &MassProperties) -> PyResult<()> {
    let py = d.py();
    d.set_item(format!("cg_{suffix}_b_m"), vector(py, &m.cg_b_m))?;
    d.set_item(
        format!("inertia_{suffix}_b_kgm2"),
        matrix(py, &m.inertia_cg_b_kgm2),
    )?;
    Ok(())
}

fn status_text(s: &HoverStatus) -> String {
    format!("{s:?}")
}

#[pymethods]
impl Aircraft {
    /// Loads the aircraft file `path` (str or os.PathLike).
    ///
    /// Raises `ConfigError` for a malformed file or a value out of range and `FileError`
    /// for a file that cannot be read.
    #[new]
    pub(crate) fn new(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let inner = py
            .allow_threads(|| AircraftModel::load(&path))
            .map_err(to_py_err)?;
        Ok(Self { inner })
    }

    /// Display name.
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// The file the aircraft was loaded from.
    #[getter]
    fn path(&self) -> String {
        self.inner.path.to_string_lossy().into_owned()
    }

    /// Rotor names, in model order (the order of every per-rotor array).
    #[getter]
    fn rotor_names(&self) -> Vec<String> {
        self.inner.rotors.iter().map(|r| r.name.clone()).collect()
    }

    /// Control-surface names, in deflection order.
    #[getter]
    fn surface_names(&self) -> Vec<String> {
        self.inner.surface_names.clone()
    }

    /// Number of rotors.
    #[getter]
    fn rotor_count(&self) -> usize {
        self.nr()
    }

    /// Number of control surfaces.
    #[getter]
    fn surface_count(&self) -> usize {
        self.ns()
    }

    /// Whole-vehicle mass with the rotors at their hover tilts [kg].
    #[getter]
    fn mass_kg(&self) -> f64 {
        sim_cli::aircraft_report::mass_at(&self.inner.model, &self.inner.hover_tilts_rad()).mass_kg
    }

    /// Hover tilt of each rotor [deg].
    #[getter]
    fn hover_tilts_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let t: Vec<f64> = self.inner.hover_tilts_rad()[..self.nr()]
            .iter()
            .map(|x| x.to_degrees())
            .collect();
        PyArray1::from_vec(py, t)
    }

    /// Cruise tilt of each rotor [deg].
    #[getter]
    fn cruise_tilts_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let t: Vec<f64> = self.inner.cruise_tilts_rad()[..self.nr()]
            .iter()
            .map(|x| x.to_degrees())
            .collect();
        PyArray1::from_vec(py, t)
    }

    /// The derived properties that `tiltsim aircraft` prints, at sea-level standard air.
    ///
    /// Returns a dict: `mass_kg`, `weight_n`, `cg_hover_b_m`, `cg_cruise_b_m` (3),
    /// `inertia_hover_b_kgm2`, `inertia_cruise_b_kgm2` (3×3 about the CG),
    /// `hover_status` (str), `hover_thrust_n`, `hover_speed_revps`, `hover_power_w`,
    /// `max_static_thrust_n` (one per rotor), `hover_speed_reachable` (list of bool),
    /// `thrust_to_weight`, `cl_max`, `alpha_cl_max_rad`, `stall_speed_mps`,
    /// `max_level_speed_mps` (float, or None when not found) and `level_speed_status`
    /// (`found`, `beyond_propeller_limit`, `above_search_limit`, `below_stall`,
    /// `not_applicable`). The GIL is released while the report is computed.
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = py.allow_threads(|| analyse(&self.inner));
        let n = self.nr();
        let d = PyDict::new(py);
        d.set_item("mass_kg", r.mass_hover.mass_kg)?;
        d.set_item("weight_n", r.weight_n)?;
        mass_items(&d, "hover", &r.mass_hover)?;
        mass_items(&d, "cruise", &r.mass_cruise)?;
        d.set_item("hover_status", status_text(&r.hover.status))?;
        d.set_item("hover_thrust_n", array(py, &r.hover.thrust_n[..n]))?;
        d.set_item("hover_speed_revps", array(py, &r.hover.speed_revps[..n]))?;
        d.set_item(
            "hover_speed_reachable",
            r.hover.speed_reachable[..n].to_vec(),
        )?;
        d.set_item("hover_power_w", array(py, &r.hover_power_w[..n]))?;
        d.set_item(
            "max_static_thrust_n",
            array(py, &r.max_static_thrust_n[..n]),
        )?;
        d.set_item("thrust_to_weight", r.thrust_to_weight)?;
        d.set_item("cl_max", r.cl_max.0)?;
        d.set_item("alpha_cl_max_rad", r.cl_max.1)?;
        d.set_item("stall_speed_mps", r.stall_speed_mps)?;
        let (speed, status) = match &r.level_speed {
            LevelSpeed::Found(p) => (Some(p.speed_mps), "found"),
            LevelSpeed::BeyondPropellerLimit { .. } => (None, "beyond_propeller_limit"),
            LevelSpeed::AboveSearchLimit(_) => (None, "above_search_limit"),
            LevelSpeed::BelowStall(_) => (None, "below_stall"),
            LevelSpeed::NotApplicable => (None, "not_applicable"),
        };
        d.set_item("max_level_speed_mps", speed)?;
        d.set_item("level_speed_status", status)?;
        Ok(d)
    }

    /// The hover point at sea level with standard gravity: rotors at their hover tilts
    /// and at the speeds of the thrust-equals-weight distribution, as a dict
    /// `{"rotor_speed_revps": ndarray, "tilt_rad": ndarray}` (usable as, or merged
    /// into, a `state` or `commands` of :meth:`derivative`).
    ///
    /// Raises `RunError` when the rotors cannot balance the aircraft or a speed is beyond
    /// its motor's maximum.
    fn hover_point<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let tilts = self.inner.hover_tilts_rad();
        let h = hover(
            &self.inner.model,
            &tilts,
            G0_MPS2,
            sea_level().density_kgpm3,
        );
        if h.status != HoverStatus::Feasible {
            return Err(RunError::new_err(format!(
                "{}: no hover point: {}",
                self.inner.name(),
                status_text(&h.status)
            )));
        }
        let n = self.nr();
        let d = PyDict::new(py);
        d.set_item("rotor_speed_revps", array(py, &h.speed_revps[..n]))?;
        d.set_item("tilt_rad", array(py, &tilts[..n]))?;
        Ok(d)
    }

    /// The state derivative and the model's outputs at one state (no integration).
    ///
    /// `state`: mapping with `pos_ned_m` (3; NED offset from the origin), `q_nb` (4,
    /// scalar first) or `euler_deg` (3: roll, pitch, yaw), `v_b_mps` (3; Earth-relative
    /// velocity, body axes), `omega_b_radps` (3; inertial body rate), `rotor_speed_revps`
    /// and `tilt_rad` (one per rotor), `surface_rad` (one per surface); missing keys are
    /// zero (identity attitude). `commands`: mapping with `rotor_speed_revps`,
    /// `tilt_rad`, `surface_rad`; missing ones equal the state (steady actuators).
    /// `wind_ned_mps`: wind at the aircraft (default calm). `earth`: `"flat"` (constant
    /// standard gravity) or `"wgs84"` (the NED origin at latitude 0, longitude 0).
    /// `altitude_m`: altitude of the NED origin; the atmosphere is US 1976.
    /// `ground_altitude_m`: ground height for the landing gear (default far below).
    ///
    /// Returns a dict of float64 numpy arrays (see the stubs for the keys); `state_dot`
    /// is ordered as `STATE_NAMES`. Raises `ValueError` for a wrong length, an unknown
    /// key or a non-finite value, naming the key.
    #[pyo3(signature = (state, commands = None, wind_ned_mps = None, earth = "flat",
                        altitude_m = 0.0, ground_altitude_m = None))]
    #[allow(clippy::too_many_arguments)]
    fn derivative<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        commands: Option<&Bound<'py, PyAny>>,
        wind_ned_mps: Option<&Bound<'py, PyAny>>,
        earth: &str,
        altitude_m: f64,
        ground_altitude_m: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (env, s, cmd, wind) = self.point_from(
            state,
            commands,
            wind_ned_mps,
            earth,
            altitude_m,
            ground_altitude_m,
        )?;
        let (dx, out): (_, Outputs) =
            self.inner
                .model
                .derivative(&env, &s.to_vector(), &cmd, &Faults::default(), &wind);
        let n = self.nr();
        let d = PyDict::new(py);
        d.set_item("state_dot", array(py, dx.as_slice()))?;
        d.set_item("v_dot_b_mps2", array(py, &dx.as_slice()[7..10]))?;
        d.set_item("omega_dot_b_radps2", array(py, &dx.as_slice()[10..13]))?;
        d.set_item("force_aero_b_n", vector(py, &out.aero.force_b_n))?;
        d.set_item("moment_aero_b_nm", vector(py, &out.aero.moment_b_nm))?;
        d.set_item(
            "force_rotor_b_n",
            rows(py, out.rotor_loads_b[..n].iter().map(|l| l.force_b_n)),
        )?;
        d.set_item(
            "moment_rotor_b_nm",
            rows(py, out.rotor_loads_b[..n].iter().map(|l| l.moment_b_nm)),
        )?;
        d.set_item("force_gear_b_n", vector(py, &out.gear.force_b_n))?;
        d.set_item("moment_gear_b_nm", vector(py, &out.gear.moment_b_nm))?;
        d.set_item("force_external_b_n", vector(py, &out.external.force_b_n))?;
        d.set_item(
            "moment_external_b_nm",
            vector(py, &out.external.moment_b_nm),
        )?;
        d.set_item("gravity_b_n", vector(py, &out.gravity_b_n))?;
        let thrust: Vec<f64> = out.rotor[..n].iter().map(|l| l.thrust_n).collect();
        d.set_item("thrust_n", array(py, &thrust))?;
        d.set_item("tilt_rate_radps", array(py, &out.tilt_rate_radps[..n]))?;
        d.set_item("alpha_rad", out.flight.alpha_rad)?;
        d.set_item("beta_rad", out.flight.beta_rad)?;
        d.set_item("airspeed_mps", out.flight.airspeed_mps)?;
        d.set_item("dynamic_pressure_pa", out.flight.dynamic_pressure_pa)?;
        d.set_item("load_factor_b", vector(py, &out.load_factor_b))?;
        d.set_item("airframe_load_factor", out.airframe_load_factor)?;
        d.set_item("propeller_load_factor", out.propeller_load_factor)?;
        d.set_item("mass_kg", out.mass.mass_kg)?;
        d.set_item("cg_b_m", vector(py, &out.mass.cg_b_m))?;
        d.set_item("inertia_b_kgm2", matrix(py, &out.mass.inertia_cg_b_kgm2))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Aircraft(name={:?}, rotors={}, surfaces={})",
            self.inner.name(),
            self.nr(),
            self.ns()
        )
    }
}
