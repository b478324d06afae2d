//! 6-DOF check-case files (`assets/checkcases/*.toml`) and their runs.
//!
//! A check-case flies one constant-coefficient body from an initial condition for a fixed
//! time in still air, and records the trajectory with the column names and US customary
//! units of the NASA NESC check-case data (NASA/TM-2015-218675), so our run and the
//! reference tools' runs plot on one chart:
//!
//! ```toml
//! name = "atmos_01"
//! description = "Dragless sphere dropped from 30 000 ft"
//! vehicle = "../vehicles/nesc_sphere_dragless.toml"  # relative to this file
//! duration_s = 30.0
//! output_interval_s = 0.1
//! reference = ["../../tests/reference/nesc/atmos_01_sim_01.csv"]
//!
//! [integrator]
//! method = "rk4"          # or "dopri5"
//! step_s = 0.005          # rk4: fixed step; dopri5: initial step
//! rtol = 1e-11            # dopri5 only (optional)
//! atol = 1e-9             # dopri5 only (optional)
//!
//! [earth]
//! model = "wgs84"         # or "flat"
//! # wgs84: semi_major_axis_m, inverse_flattening, rotation_rate_radps, gm_m3ps2, j2
//! #        (each optional, WGS-84 values by default)
//! # flat:  gravity_mps2 (default 9.80665), inverse_square (bool), origin_latitude_deg, …
//!
//! [atmosphere]
//! temperature_offset_k = 0.0
//!
//! [initial]
//! latitude_deg = 0.0
//! longitude_deg = 0.0
//! altitude_m = 9144.0
//! velocity_ned_mps = [0.0, 0.0, 0.0]  # relative to the Earth
//! euler_deg = [0.0, 0.0, 0.0]         # roll, pitch, yaw relative to local NED
//! body_rate_inertial_degps = [0.0, 0.0, 0.0]  # or body_rate_earth_degps (exactly one)
//! ```
use crate::config_file::{finite, positive, read_toml, resolve, within};
use crate::error::{Error, Result};
use crate::trajectory::Trajectory;
use crate::units::*;
use crate::vehicle_file::VehicleFile;
use fdm_core::atmosphere::Us1976;
use fdm_core::coefficient_body::CoefficientBody;
use fdm_core::earth::{EarthModel, FlatEarth, FlatGravity, Geodetic, Wgs84};
use fdm_core::flight_condition::Environment;
use fdm_core::integrator::{rk4_step, Dopri5};
use fdm_core::quaternion::{EulerAngles, Quaternion};
use fdm_core::rigid_body::{RigidBodyState, STATE_LEN};
use fdm_core::Vector3;
use nalgebra::SVector;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// `[integrator]` of a case file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorFile {
    /// `"rk4"` or `"dopri5"`.
    pub method: String,
    /// Fixed step (rk4) or initial step (dopri5) \[s\].
    pub step_s: f64,
    /// Relative tolerance (dopri5).
    pub rtol: Option<f64>,
    /// Absolute tolerance (dopri5).
    pub atol: Option<f64>,
}

/// `[earth]` of a case file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EarthFile {
    /// `"wgs84"` or `"flat"`.
    pub model: String,
    /// WGS-84 semi-major axis \[m\].
    pub semi_major_axis_m: Option<f64>,
    /// WGS-84 inverse flattening [-].
    pub inverse_flattening: Option<f64>,
    /// Earth rotation rate [rad/s].
    pub rotation_rate_radps: Option<f64>,
    /// Gravitational parameter [m³/s²].
    pub gm_m3ps2: Option<f64>,
    /// Second zonal harmonic [-].
    pub j2: Option<f64>,
    /// Flat Earth: gravity at the origin [m/s²].
    pub gravity_mps2: Option<f64>,
    /// Flat Earth: gravity falls with the inverse square of the distance from the centre.
    pub inverse_square: Option<bool>,
    /// Flat Earth: origin latitude \[deg\].
    pub origin_latitude_deg: Option<f64>,
    /// Flat Earth: origin longitude \[deg\].
    pub origin_longitude_deg: Option<f64>,
}

/// `[atmosphere]` of a case file.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AtmosphereFile {
    /// Offset added to the standard temperature \[K\].
    #[serde(default)]
    pub temperature_offset_k: f64,
}

/// `[initial]` of a case file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialFile {
    /// Geodetic latitude \[deg\].
    pub latitude_deg: f64,
    /// Longitude \[deg\].
    pub longitude_deg: f64,
    /// Height above the ellipsoid \[m\].
    pub altitude_m: f64,
    /// Earth-relative velocity, north/east/down [m/s].
    #[serde(default)]
    pub velocity_ned_mps: [f64; 3],
    /// Roll, pitch, yaw relative to local NED \[deg\].
    #[serde(default)]
    pub euler_deg: [f64; 3],
    /// Body rate relative to inertial space, body axes [deg/s].
    pub body_rate_inertial_degps: Option<[f64; 3]>,
    /// Body rate relative to the Earth, body axes [deg/s].
    pub body_rate_earth_degps: Option<[f64; 3]>,
}

/// A check-case file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    /// Short name, used for output file names.
    pub name: String,
    /// One line on what the case verifies.
    #[serde(default)]
    pub description: String,
    /// The vehicle file, relative to this file.
    pub vehicle: String,
    /// Flight time \[s\].
    pub duration_s: f64,
    /// Interval between trajectory rows \[s\].
    pub output_interval_s: f64,
    /// Reference trajectories (CSV), relative to this file.
    #[serde(default)]
    pub reference: Vec<String>,
    /// The integrator.
    pub integrator: IntegratorFile,
    /// The Earth model.
    pub earth: EarthFile,
    /// The atmosphere.
    #[serde(default)]
    pub atmosphere: AtmosphereFile,
    /// The initial condition.
    pub initial: InitialFile,
}

/// How a case is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Fixed-step RK4 with this step \[s\].
    Rk4(f64),
    /// Adaptive Dormand–Prince with these settings and initial step \[s\].
    Dopri5(Dopri5, f64),
}

/// A validated check-case, ready to run.
#[derive(Debug, Clone)]
pub struct CheckCase {
    /// The file it came from.
    pub path: PathBuf,
    /// Short name.
    pub name: String,
    /// Description.
    pub description: String,
    /// The body.
    pub body: CoefficientBody,
    /// Earth and atmosphere.
    pub env: Environment,
    /// Initial state.
    pub initial: RigidBodyState,
    /// Flight time \[s\].
    pub duration_s: f64,
    /// Output interval \[s\].
    pub output_interval_s: f64,
    /// Integration method.
    pub method: Method,
    /// Reference files (resolved paths).
    pub reference: Vec<PathBuf>,
}

fn earth_model(path: &Path, e: &EarthFile) -> Result<EarthModel> {
    match e.model.as_str() {
        "wgs84" => {
            let d = Wgs84::default();
            let w = Wgs84 {
                semi_major_axis_m: positive(
                    path,
                    "earth.semi_major_axis_m",
                    e.semi_major_axis_m.unwrap_or(d.semi_major_axis_m),
                )?,
                flattening: 1.0
                    / positive(
                        path,
                        "earth.inverse_flattening",
                        e.inverse_flattening.unwrap_or(1.0 / d.flattening),
                    )?,
                rotation_rate_radps: finite(
                    path,
                    "earth.rotation_rate_radps",
                    e.rotation_rate_radps.unwrap_or(d.rotation_rate_radps),
                )?,
                gm_m3ps2: positive(path, "earth.gm_m3ps2", e.gm_m3ps2.unwrap_or(d.gm_m3ps2))?,
                j2: finite(path, "earth.j2", e.j2.unwrap_or(d.j2))?,
            };
            Ok(EarthModel::Wgs84(w))
        }
        "flat" => {
            let g = positive(
                path,
                "earth.gravity_mps2",
                e.gravity_mps2
                    .unwrap_or(fdm_core::earth::STANDARD_GRAVITY_MPS2),
            )?;
            let lat = within(
                path,
                "earth.origin_latitude_deg",
                e.origin_latitude_deg.unwrap_or(0.0),
                -90.0,
                90.0,
            )?;
            let lon = within(
                path,
                "earth.origin_longitude_deg",
                e.origin_longitude_deg.unwrap_or(0.0),
                -180.0,
                360.0,
            )?;
            Ok(EarthModel::Flat(FlatEarth {
                origin: Geodetic {
                    latitude_rad: lat.to_radians(),
                    longitude_rad: lon.to_radians(),
                    altitude_m: 0.0,
                },
                gravity: if e.inverse_square.unwrap_or(false) {
                    FlatGravity::InverseSquare {
                        g0_mps2: g,
                        radius_m: fdm_core::earth::MEAN_RADIUS_M,
                    }
                } else {
                    FlatGravity::Constant(g)
                },
            }))
        }
        other => Err(Error::config(
            path,
            "earth.model",
            format!("unknown Earth model {other:?}; expected \"wgs84\" or \"flat\""),
        )),
    }
}

fn vec3(path: &Path, key: &str, v: [f64; 3]) -> Result<Vector3<f64>> {
    for (i, x) in v.iter().enumerate() {
        finite(path, &format!("{key}[{i}]"), *x)?;
    }
    Ok(Vector3::from(v))
}

impl CheckCase {
    /// Reads and validates a case file and the vehicle file it names. Nothing is run and
    /// nothing is written.
    pub fn load(path: &Path) -> Result<Self> {
        let f: CaseFile = read_toml(path)?;
        if f.name.trim().is_empty()
            || !f
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
        {
            return Err(Error::config(
                path,
                "name",
                "must be a non-empty file-name-safe word (letters, digits, _ - .)",
            ));
        }
        let vehicle_path = resolve(path, &f.vehicle);
        if !vehicle_path.is_file() {
            return Err(Error::config(
                path,
                "vehicle",
                format!("no such file {}", vehicle_path.display()),
            ));
        }
        let body = VehicleFile::load(&vehicle_path)?;
        let earth = earth_model(path, &f.earth)?;
        let atmosphere = Us1976 {
            temperature_offset_k: within(
                path,
                "atmosphere.temperature_offset_k",
                f.atmosphere.temperature_offset_k,
                -100.0,
                100.0,
            )?,
        };
        let duration_s = positive(path, "duration_s", f.duration_s)?;
        let output_interval_s = positive(path, "output_interval_s", f.output_interval_s)?;
        let step = positive(path, "integrator.step_s", f.integrator.step_s)?;
        let method = match f.integrator.method.as_str() {
            "rk4" => {
                let n = output_interval_s / step;
                if (n - n.round()).abs() > 1e-9 * n.max(1.0) {
                    return Err(Error::config(
                        path,
                        "integrator.step_s",
                        format!(
                            "the output interval {output_interval_s} s must be a whole number of steps of {step} s"
                        ),
                    ));
                }
                Method::Rk4(step)
            }
            "dopri5" => {
                let d = Dopri5::default();
                let rtol = positive(path, "integrator.rtol", f.integrator.rtol.unwrap_or(d.rtol))?;
                let atol = positive(path, "integrator.atol", f.integrator.atol.unwrap_or(d.atol))?;
                Method::Dopri5(
                    Dopri5 {
                        rtol,
                        atol,
                        h_max: output_interval_s,
                        ..d
                    },
                    step,
                )
            }
            other => {
                return Err(Error::config(
                    path,
                    "integrator.method",
                    format!("unknown method {other:?}; expected \"rk4\" or \"dopri5\""),
                ))
            }
        };
        let i = &f.initial;
        let lat = within(path, "initial.latitude_deg", i.latitude_deg, -90.0, 90.0)?;
        let lon = within(
            path,
            "initial.longitude_deg",
            i.longitude_deg,
            -180.0,
            360.0,
        )?;
        let alt = within(
            path,
            "initial.altitude_m",
            i.altitude_m,
            -5_000.0,
            1_000_000.0,
        )?;
        let v_ned = vec3(path, "initial.velocity_ned_mps", i.velocity_ned_mps)?;
        let e = vec3(path, "initial.euler_deg", i.euler_deg)?;
        let geodetic = Geodetic {
            latitude_rad: lat.to_radians(),
            longitude_rad: lon.to_radians(),
            altitude_m: alt,
        };
        let q_nb = Quaternion::from_euler(&EulerAngles {
            roll_rad: e.x.to_radians(),
            pitch_rad: e.y.to_radians(),
            yaw_rad: e.z.to_radians(),
        });
        let q_eb = earth.q_en(&geodetic).mul(&q_nb);
        let omega_ie_b = q_eb.inverse_rotate(&earth.omega_ie_e());
        let omega_b = match (i.body_rate_inertial_degps, i.body_rate_earth_degps) {
            (Some(w), None) => {
                vec3(path, "initial.body_rate_inertial_degps", w)?.map(f64::to_radians)
            }
            (None, Some(w)) => {
                vec3(path, "initial.body_rate_earth_degps", w)?.map(f64::to_radians) + omega_ie_b
            }
            (None, None) => omega_ie_b,
            (Some(_), Some(_)) => {
                return Err(Error::config(
                    path,
                    "initial.body_rate_earth_degps",
                    "give either body_rate_inertial_degps or body_rate_earth_degps, not both",
                ))
            }
        };
        let initial = RigidBodyState {
            pos_e_m: earth.position_e(&geodetic),
            q_eb,
            v_b_mps: q_nb.inverse_rotate(&v_ned),
            omega_b_radps: omega_b,
        };
        let mut reference = Vec::new();
        for (k, r) in f.reference.iter().enumerate() {
            let p = resolve(path, r);
            if !p.is_file() {
                return Err(Error::config(
                    path,
                    format!("reference[{k}]"),
                    format!("no such file {}", p.display()),
                ));
            }
            reference.push(p);
        }
        Ok(Self {
            path: path.to_path_buf(),
            name: f.name,
            description: f.description,
            body,
            env: Environment {
                earth,
                atmosphere,
                ground_altitude_m: 0.0,
            },
            initial,
            duration_s,
            output_interval_s,
            method,
            reference,
        })
    }

    /// Flies the case and returns the trajectory in the reference data's columns.
    pub fn run(&self) -> Result<Trajectory> {
        let env = self.env;
        let body = self.body;
        let still = Vector3::zeros();
        let mut f = |_t: f64, x: &SVector<f64, STATE_LEN>| {
            body.derivative(&env, &RigidBodyState::from_vector(x), &still)
                .0
                .to_vector()
        };
        let n_out = (self.duration_s / self.output_interval_s).round() as usize;
        let mut traj = Trajectory::new(NESC_COLUMNS);
        let mut x = self.initial.to_vector();
        traj.push_row(&self.row(0.0, &x));
        for k in 0..n_out {
            let t0 = k as f64 * self.output_interval_s;
            let t1 = (k + 1) as f64 * self.output_interval_s;
            match self.method {
                Method::Rk4(h) => {
                    let n = ((t1 - t0) / h).round() as usize;
                    for j in 0..n {
                        x = rk4_step(&mut f, t0 + j as f64 * h, &x, h);
                        normalize_quaternion(&mut x);
                    }
                }
                Method::Dopri5(d, h0) => {
                    let (x1, _) = d.integrate(&mut f, t0, &x, t1, h0).map_err(|e| {
                        Error::Run(format!("{}: integration failed: {e:?}", self.name))
                    })?;
                    x = x1;
                    normalize_quaternion(&mut x);
                }
            }
            if x.iter().any(|v| !v.is_finite()) {
                return Err(Error::Run(format!(
                    "{}: the state became non-finite at t = {t1} s",
                    self.name
                )));
            }
            traj.push_row(&self.row(t1, &x));
        }
        Ok(traj)
    }

    /// One trajectory row (the columns of [`NESC_COLUMNS`]) at time `t`.
    fn row(&self, t: f64, x: &SVector<f64, STATE_LEN>) -> Vec<f64> {
        let s = RigidBodyState::from_vector(x);
        let (_, fc, aero) = self.body.derivative(&self.env, &s, &Vector3::zeros());
        let e = fc.q_nb.to_euler();
        let w = s.omega_b_radps;
        let (ang, omega_ie) = match self.env.earth {
            EarthModel::Wgs84(w) => (w.rotation_rate_radps * t, w.rotation_rate_radps),
            EarthModel::Flat(_) => (0.0, 0.0),
        };
        // ECI axes coincide with ECEF at t = 0.
        let rot = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), ang);
        let r_e = s.pos_e_m;
        let v_e = s.q_eb.rotate(&s.v_b_mps);
        let r_i = rot * r_e;
        let v_i = rot * (v_e + Vector3::new(0.0, 0.0, omega_ie).cross(&r_e));
        let ft = 1.0 / M_PER_FT;
        let lbf = 1.0 / N_PER_LBF;
        vec![
            t,
            r_e.x * ft,
            r_e.y * ft,
            r_e.z * ft,
            r_i.x * ft,
            r_i.y * ft,
            r_i.z * ft,
            v_i.x * ft,
            v_i.y * ft,
            v_i.z * ft,
            fc.v_ned_mps.x * ft,
            fc.v_ned_mps.y * ft,
            fc.v_ned_mps.z * ft,
            fc.geodetic.altitude_m * ft,
            fc.geodetic.longitude_rad.to_degrees(),
            fc.geodetic.latitude_rad.to_degrees(),
            fc.gravitation_b_mps2.norm() * ft,
            e.yaw_rad.to_degrees(),
            e.pitch_rad.to_degrees(),
            e.roll_rad.to_degrees(),
            w.x.to_degrees(),
            w.y.to_degrees(),
            w.z.to_degrees(),
            -fc.v_ned_mps.z * ft * 60.0,
            fc.air.speed_of_sound_mps * ft,
            fc.air.density_kgpm3 / KGPM3_PER_SLUGPFT3,
            fc.air.pressure_pa / PA_PER_PSF,
            fc.air.temperature_k / K_PER_RANKINE,
            aero.force_b_n.x * lbf,
            aero.force_b_n.y * lbf,
            aero.force_b_n.z * lbf,
            aero.moment_b_nm.x / NM_PER_FTLBF,
            aero.moment_b_nm.y / NM_PER_FTLBF,
            aero.moment_b_nm.z / NM_PER_FTLBF,
            fc.mach,
            fc.dynamic_pressure_pa / PA_PER_PSF,
            fc.airspeed_mps / M_PER_NMI * 3600.0,
        ]
    }
}

fn normalize_quaternion(x: &mut SVector<f64, STATE_LEN>) {
    let q = Quaternion::new(x[3], x[4], x[5], x[6]).normalized();
    x.fixed_rows_mut::<4>(3).copy_from_slice(&q.to_array());
}

/// The trajectory columns, named and in the units of the NESC check-case data.
pub const NESC_COLUMNS: &[&str] = &[
    "time",
    "gePosition_ft_X",
    "gePosition_ft_Y",
    "gePosition_ft_Z",
    "eiPosition_ft_X",
    "eiPosition_ft_Y",
    "eiPosition_ft_Z",
    "eiVelocity_ft_s_X",
    "eiVelocity_ft_s_Y",
    "eiVelocity_ft_s_Z",
    "feVelocity_ft_s_X",
    "feVelocity_ft_s_Y",
    "feVelocity_ft_s_Z",
    "altitudeMsl_ft",
    "longitude_deg",
    "latitude_deg",
    "localGravity_ft_s2",
    "eulerAngle_deg_Yaw",
    "eulerAngle_deg_Pitch",
    "eulerAngle_deg_Roll",
    "bodyAngularRateWrtEi_deg_s_Roll",
    "bodyAngularRateWrtEi_deg_s_Pitch",
    "bodyAngularRateWrtEi_deg_s_Yaw",
    "altitudeRateWrtMsl_ft_min",
    "speedOfSound_ft_s",
    "airDensity_slug_ft3",
    "ambientPressure_lbf_ft2",
    "ambientTemperature_dgR",
    "aero_bodyForce_lbf_X",
    "aero_bodyForce_lbf_Y",
    "aero_bodyForce_lbf_Z",
    "aero_bodyMoment_ftlbf_L",
    "aero_bodyMoment_ftlbf_M",
    "aero_bodyMoment_ftlbf_N",
    "mach",
    "dynamicPressure_lbf_ft2",
    "trueAirspeed_nmi_h",
];
