//! Aircraft definition files (`assets/aircraft/*.toml`): a generic tilt-rotor described
//! without code, built into [`fdm_core::tiltrotor::TiltRotor`].
//!
//! # Frames, units, conventions
//! Body axes x forward, y right, z down, from the body reference point. SI units, except
//! angles in files: every angle is in degrees and its key ends in `_deg` (rates `_degps`);
//! rotor speeds are in rpm (`_rpm`, `_rpmps`) because that is how motors and propeller
//! data are quoted — inside the model they are rev/s. Tilt δ = 0 puts the thrust along
//! body +x (cruise), δ = 90° along −z (hover); the tilt turns the rotor frame about the
//! tilt axis (default body y) through the pivot.
//!
//! # What the sections become
//! - `[airframe]`: mass, CG and inertia of everything that does not tilt
//!   ([`fdm_core::rigid_body::MassProperties`]); the rotor assemblies add their own mass
//!   at the hubs, so the whole-vehicle CG and inertia depend on the tilts.
//! - `[aero]`: every field of [`fdm_core::aerodynamics::AeroParams`] (equations in that
//!   module), the stall angle in degrees.
//! - `[[surfaces]]`: up to [`MAX_SURFACES`] control surfaces, each with its coefficient
//!   increments per radian and a first-order actuator `[surfaces.actuator]` (τ, limits in
//!   degrees, rate in deg/s). Deflection order = file order.
//! - `[[rotors]]`: the propulsion units in file order; `mirror = true` adds, right after
//!   the entry, its mirror image in y (pivot and pylon y negated, tilt axis
//!   `(−a_x, a_y, −a_z)`, opposite spin, name `mirror_name` or the name with `left` and
//!   `right` swapped, else `<name>_mirror`). At most [`MAX_ROTORS`] after mirroring. Each
//!   unit: tilting-assembly mass (centred at the hub) and inertia about the hub (spin
//!   axis x_r, transverse axes), the propeller with exactly one thrust model
//!   (`[rotors.propeller.linear]`, `.table` or `.constant`, see
//!   [`fdm_core::propeller`]), the motor (first order, speeds in rpm), and the tilt: either
//!   `fixed_deg` or an actuator (τ, `min_deg`, `max_deg`, `rate_degps`) with the
//!   `hover_deg` (default 90) and `cruise_deg` (default 0) used for reports and initial
//!   states. A fixed tilt δ is an actuator with limits δ ± [`FIXED_TILT_HALF_RANGE_RAD`]
//!   (τ = 0.02 s, 180°/s): initialise its state at δ ([`Aircraft::hover_tilts_rad`]).
//! - `[landing_gear]` with `[[landing_gear.wheels]]`: spring-damper wheels
//!   ([`fdm_core::landing_gear`]).
//!
//! Validation on load: finite numbers everywhere; positive masses, areas, lengths and
//! diameters; positive-definite airframe inertia obeying the triangle inequality; rotor
//! spin inertia ≤ 2 × transverse (axisymmetric body); ordered tilt and surface limits
//! with the hover and cruise tilts inside; strictly increasing advance ratios; a
//! propeller that makes positive static thrust; unique names; counts within the compiled
//! limits. Errors name the file, the key path (`rotors[3].propeller.diameter_m`, entries
//! counted from 0 in file order) and the reason.
//!
//! # Example (a complete file)
//! ```toml
//! name = "Example quad tilt-rotor"
//! description = "Four tilting rotors on a small wing"   # optional
//!
//! [airframe]                      # everything that does not tilt
//! mass_kg = 8.0
//! cg_m = [0.0, 0.0, 0.02]         # from the reference point, body axes (optional)
//! [airframe.inertia]              # about the airframe CG [kg·m²]
//! ixx_kgm2 = 0.9
//! iyy_kgm2 = 0.8
//! izz_kgm2 = 1.6
//! ixz_kgm2 = 0.02                 # products ∫xz dm etc. (optional, default 0)
//!
//! [aero]
//! reference_area_m2 = 0.5
//! span_m = 2.0
//! chord_m = 0.25
//! reference_point_m = [0.0, 0.0, 0.0]   # optional
//! c_d0 = 0.04                     # drag at α = β = 0
//! c_d = 0.05                      # induced-drag factor: c_d (c_l α)²
//! c_l_per_rad = 5.0               # lift-curve slope
//! c_l0 = 0.3
//! c_s_per_rad = -0.4              # side force
//! c_r_per_rad = -0.05             # dihedral effect
//! c_p = -0.1                      # pitch per unit linear lift (≈ −static margin)
//! c_p0 = 0.02
//! c_y_per_rad = 0.06              # weathercock
//! c_d90 = 1.2                     # flat plate at α = 90°
//! c_d_beta90 = 1.0                # sideways flow
//! c_p90 = -0.5                    # stalled pitching moment
//! alpha_stall_deg = 13.0
//! stall_sharpness_per_rad = 40.0
//! c_lp = -0.5                     # roll damping (p b / 2V)
//! c_lr = 0.1
//! c_mq = -12.0                    # pitch damping (q c / 2V)
//! c_np = -0.03
//! c_nr = -0.1
//!
//! [[surfaces]]
//! name = "aileron_left"           # positive: trailing edge down
//! roll_per_rad = 0.15             # ΔC_l per rad; also pitch_per_rad, yaw_per_rad,
//! yaw_per_rad = -0.01             # lift_per_rad, side_force_per_rad, drag_per_rad2
//! negative_deflection_scale = 1.0 # effect of negative deflections (default 1)
//! [surfaces.actuator]
//! time_constant_s = 0.03
//! min_deg = -25.0
//! max_deg = 25.0
//! rate_degps = 300.0
//!
//! [[rotors]]
//! name = "front_left"
//! mirror = true                   # also "front_right": y mirrored, opposite spin
//! pivot_m = [0.4, -0.5, 0.0]      # tilt pivot, body axes
//! pylon_m = [0.1, 0.0, 0.0]       # hub from the pivot, rotor frame (x_r = thrust axis)
//! tilt_axis = [0.0, 1.0, 0.0]     # body axes (optional, default body y)
//! mass_kg = 0.4                   # tilting assembly, centred at the hub
//! spin_inertia_kgm2 = 0.001       # about x_r
//! transverse_inertia_kgm2 = 0.001 # about y_r, z_r through the hub
//! [rotors.propeller]
//! diameter_m = 0.4
//! spin = "cw"                     # "cw" or "ccw", seen looking along the thrust
//! thrust_offset_gain = 0.0        # edgewise thrust-point shift (optional, default 0)
//! h_force_coefficient = 0.0       # in-plane H-force (optional, default 0)
//! [rotors.propeller.table]        # c_T(J), c_P(J), J strictly increasing, ≤ 16 points
//! advance_ratio = [0.0, 0.3, 0.6, 0.8]
//! c_t = [0.10, 0.05, 0.0, -0.03]
//! c_p = [0.045, 0.035, 0.012, -0.004]
//! [rotors.motor]
//! time_constant_s = 0.05
//! min_speed_rpm = 1000.0          # optional, default 0
//! max_speed_rpm = 8000.0
//! [rotors.tilt]
//! time_constant_s = 0.1
//! min_deg = 0.0
//! max_deg = 95.0
//! rate_degps = 30.0
//! hover_deg = 90.0                # optional, default 90
//! cruise_deg = 0.0                # optional, default 0
//!
//! [[rotors]]
//! name = "rear_left"
//! mirror = true
//! pivot_m = [-0.4, -0.5, 0.0]
//! mass_kg = 0.4
//! spin_inertia_kgm2 = 0.001
//! transverse_inertia_kgm2 = 0.001
//! [rotors.propeller]
//! diameter_m = 0.4
//! spin = "ccw"
//! [rotors.propeller.linear]       # F = (c_T0 + c_T v) n², Q = (c_Q0 + c_Q v) n², n rev/s
//! c_t0_n_per_revps2 = 4.0e-3
//! c_tv_n_per_mps_revps2 = -1.4e-4
//! c_q0_nm_per_revps2 = 1.0e-4
//! c_qv_nm_per_mps_revps2 = 0.0
//! reference_density_kgpm3 = 1.225 # optional: scale by ρ/ρ_ref
//! # or [rotors.propeller.constant] with c_t, c_q ([S 33]: F = C_T ρ A (ΩR)²)
//! [rotors.motor]
//! time_constant_s = 0.05
//! max_speed_rpm = 8000.0
//! [rotors.tilt]
//! fixed_deg = 90.0                # a rotor that does not tilt
//!
//! [landing_gear]                  # optional; settings optional
//! friction_speed_mps = 0.05
//! [[landing_gear.wheels]]
//! name = "nose"
//! position_m = [0.5, 0.0, 0.25]   # contact point at full extension
//! stiffness_npm = 3000.0
//! damping_nspm = 150.0
//! rolling_friction = 0.02         # optional: side_friction, brake_friction,
//! max_steer_deg = 30.0            # friction_limit, max_steer_deg
//! ```
use crate::config_file::{finite, positive, read_toml};
use crate::error::{Error, Result};
use crate::vehicle_file::{validate_mass, InertiaFile};
use fdm_core::actuator::{ActuatorParamError, ActuatorParams};
use fdm_core::aerodynamics::{AeroParams, ControlSurface, ControlSurfaces};
use fdm_core::hover::reaction_torque_per_thrust_m;
use fdm_core::landing_gear::{GearError, LandingGear, Wheel, WheelParamError};
use fdm_core::motor::Motor;
use fdm_core::propeller::{
    CoefficientPoint, CoefficientTable, ConstantCoefficients, LinearCoefficients, Propeller,
    SpinDirection, ThrustModel, TABLE_CAPACITY,
};
use fdm_core::rigid_body::MassProperties;
use fdm_core::rotor_coupling::RotorBody;
use fdm_core::tiltrotor::{
    AircraftState, Commands, RotorUnit, TiltRotor, MAX_ROTORS, MAX_SURFACES,
};
use fdm_core::{Matrix3, Vector3};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Half-width of the actuator limits that hold a fixed tilt \[rad\].
pub const FIXED_TILT_HALF_RANGE_RAD: f64 = 1.0e-9;
/// Time constant of the actuator that holds a fixed tilt \[s\].
pub const FIXED_TILT_TIME_CONSTANT_S: f64 = 0.02;
/// Density at which a propeller's static thrust is checked \[kg/m³\] (sea level).
const CHECK_DENSITY_KGPM3: f64 = 1.225;

const DEG: f64 = std::f64::consts::PI / 180.0;
const REVPS_PER_RPM: f64 = 1.0 / 60.0;

/// An aircraft file as written (see the module header).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AircraftFile {
    /// Display name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Everything that does not tilt.
    pub airframe: AirframeFile,
    /// Airframe aerodynamics.
    pub aero: AeroFile,
    /// Control surfaces, in deflection order.
    #[serde(default)]
    pub surfaces: Vec<SurfaceFile>,
    /// Propulsion units, in file order (mirrors follow their entry).
    pub rotors: Vec<RotorFile>,
    /// Landing gear.
    pub landing_gear: Option<GearFile>,
    /// Fly-by-wire gains and limits ([`crate::fbw_config`]; defaults when absent).
    #[serde(default)]
    pub fbw: Option<crate::fbw_config::FbwFile>,
}

/// `[airframe]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AirframeFile {
    /// Mass of everything that does not tilt \[kg\].
    pub mass_kg: f64,
    /// Its CG from the reference point, body axes \[m\].
    #[serde(default)]
    pub cg_m: [f64; 3],
    /// Its inertia about its CG.
    pub inertia: InertiaFile,
}

/// `[aero]`: the fields of [`AeroParams`] (meanings there).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeroFile {
    /// Reference area \[m²\].
    pub reference_area_m2: f64,
    /// Reference span \[m\].
    pub span_m: f64,
    /// Reference chord \[m\].
    pub chord_m: f64,
    /// Aerodynamic reference point, body axes \[m\].
    #[serde(default)]
    pub reference_point_m: [f64; 3],
    /// Drag coefficient at α = β = 0 (≥ 0).
    pub c_d0: f64,
    /// Induced-drag factor: attached-flow drag `c_d (c_l α)²` (≥ 0).
    pub c_d: f64,
    /// Lift-curve slope [1/rad].
    pub c_l_per_rad: f64,
    /// Lift coefficient at α = 0.
    pub c_l0: f64,
    /// Side-force slope [1/rad].
    pub c_s_per_rad: f64,
    /// Rolling-moment slope (dihedral effect) [1/rad].
    pub c_r_per_rad: f64,
    /// Pitching moment per unit linear lift (≈ −static margin in chords).
    pub c_p: f64,
    /// Pitching-moment coefficient at α = 0.
    pub c_p0: f64,
    /// Yawing-moment slope (weathercock stability) [1/rad].
    pub c_y_per_rad: f64,
    /// Flat-plate drag coefficient at α = ±90° (≥ 0).
    pub c_d90: f64,
    /// Drag coefficient in sideways flow, β = ±90° (≥ 0).
    pub c_d_beta90: f64,
    /// Pitching-moment coefficient of the stalled airframe at α = 90°.
    pub c_p90: f64,
    /// Stall angle \[deg\], in (0, 90).
    pub alpha_stall_deg: f64,
    /// Stall blend sharpness [1/rad].
    pub stall_sharpness_per_rad: f64,
    /// Roll damping (per unit p b / 2V).
    pub c_lp: f64,
    /// Roll due to yaw rate (per unit r b / 2V).
    pub c_lr: f64,
    /// Pitch damping (per unit q c / 2V).
    pub c_mq: f64,
    /// Yaw due to roll rate (per unit p b / 2V).
    pub c_np: f64,
    /// Yaw damping (per unit r b / 2V).
    pub c_nr: f64,
}

/// `[[surfaces]]`: effectiveness per radian (see [`ControlSurface`]) and actuator.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceFile {
    /// Name (for output labels).
    pub name: String,
    /// ΔC_l per rad.
    #[serde(default)]
    pub roll_per_rad: f64,
    /// ΔC_m per rad.
    #[serde(default)]
    pub pitch_per_rad: f64,
    /// ΔC_n per rad.
    #[serde(default)]
    pub yaw_per_rad: f64,
    /// ΔC_L per rad.
    #[serde(default)]
    pub lift_per_rad: f64,
    /// ΔC_Y per rad.
    #[serde(default)]
    pub side_force_per_rad: f64,
    /// ΔC_D per rad² (≥ 0).
    #[serde(default)]
    pub drag_per_rad2: f64,
    /// Effect of negative deflections relative to positive ones (≥ 0).
    #[serde(default = "one")]
    pub negative_deflection_scale: f64,
    /// The surface actuator.
    pub actuator: ActuatorFile,
}

fn one() -> f64 {
    1.0
}

/// A first-order actuator in degrees.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorFile {
    /// Time constant τ \[s\] (≥ 0).
    pub time_constant_s: f64,
    /// Lower limit \[deg\].
    pub min_deg: f64,
    /// Upper limit \[deg\].
    pub max_deg: f64,
    /// Rate limit \[deg/s\].
    pub rate_degps: f64,
}

/// `[[rotors]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorFile {
    /// Name (for output labels).
    pub name: String,
    /// Also generate the mirror image in y with the opposite spin.
    #[serde(default)]
    pub mirror: bool,
    /// Name of the mirror image (default: `left`/`right` swapped, else `<name>_mirror`).
    pub mirror_name: Option<String>,
    /// Tilt pivot, body axes \[m\].
    pub pivot_m: [f64; 3],
    /// Hub relative to the pivot, rotor frame \[m\].
    #[serde(default)]
    pub pylon_m: [f64; 3],
    /// Tilt axis, body axes (normalised on load).
    #[serde(default = "body_y")]
    pub tilt_axis: [f64; 3],
    /// Mass of the tilting assembly \[kg\].
    pub mass_kg: f64,
    /// Inertia about the spin axis x_r through the hub \[kg·m²\].
    pub spin_inertia_kgm2: f64,
    /// Inertia about the transverse axes through the hub \[kg·m²\].
    pub transverse_inertia_kgm2: f64,
    /// The propeller.
    pub propeller: PropellerFile,
    /// The motor.
    pub motor: MotorFile,
    /// The tilt.
    pub tilt: TiltFile,
}

fn body_y() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

/// Spin sense seen looking along the thrust axis.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum SpinFile {
    /// Clockwise.
    Cw,
    /// Counter-clockwise.
    Ccw,
}

/// `[rotors.propeller]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropellerFile {
    /// Diameter \[m\].
    pub diameter_m: f64,
    /// Spin sense.
    pub spin: SpinFile,
    /// Edgewise thrust-point offset gain k \[-\].
    #[serde(default)]
    pub thrust_offset_gain: f64,
    /// H-force coefficient c_H \[-\].
    #[serde(default)]
    pub h_force_coefficient: f64,
    /// Linear model [B 3.16–3.19].
    pub linear: Option<LinearFile>,
    /// Tabulated c_T(J), c_P(J) [B 3.10–3.15].
    pub table: Option<TableFile>,
    /// Constant C_T, C_Q [S 33].
    pub constant: Option<ConstantFile>,
}

/// `[rotors.propeller.linear]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearFile {
    /// c_T0 [N/(rev/s)²].
    pub c_t0_n_per_revps2: f64,
    /// c_T [N/((m/s)(rev/s)²)].
    #[serde(default)]
    pub c_tv_n_per_mps_revps2: f64,
    /// c_Q0 [N·m/(rev/s)²].
    pub c_q0_nm_per_revps2: f64,
    /// c_Q [N·m/((m/s)(rev/s)²)].
    #[serde(default)]
    pub c_qv_nm_per_mps_revps2: f64,
    /// Density of the constants \[kg/m³\] (none: independent of density).
    pub reference_density_kgpm3: Option<f64>,
}

/// `[rotors.propeller.table]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableFile {
    /// Advance ratios J \[-\], strictly increasing.
    pub advance_ratio: Vec<f64>,
    /// Thrust coefficients c_T \[-\].
    pub c_t: Vec<f64>,
    /// Power coefficients c_P \[-\].
    pub c_p: Vec<f64>,
}

/// `[rotors.propeller.constant]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantFile {
    /// C_T \[-\].
    pub c_t: f64,
    /// C_Q \[-\].
    pub c_q: f64,
}

/// `[rotors.motor]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorFile {
    /// Speed-controller time constant \[s\].
    pub time_constant_s: f64,
    /// Idle speed \[rpm\].
    #[serde(default)]
    pub min_speed_rpm: f64,
    /// Maximum speed \[rpm\].
    pub max_speed_rpm: f64,
    /// Acceleration limit \[rpm/s\] (none: unlimited).
    pub max_acceleration_rpmps: Option<f64>,
    /// Unpowered spin-down time constant \[s\] (default: the time constant).
    pub spin_down_time_constant_s: Option<f64>,
}

/// `[rotors.tilt]`: `fixed_deg`, or an actuator.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TiltFile {
    /// Fixed tilt \[deg\] (excludes every other key).
    pub fixed_deg: Option<f64>,
    /// Time constant \[s\].
    pub time_constant_s: Option<f64>,
    /// Lower limit \[deg\].
    pub min_deg: Option<f64>,
    /// Upper limit \[deg\].
    pub max_deg: Option<f64>,
    /// Rate limit \[deg/s\].
    pub rate_degps: Option<f64>,
    /// Tilt in hover \[deg\] (default 90).
    pub hover_deg: Option<f64>,
    /// Tilt in cruise \[deg\] (default 0).
    pub cruise_deg: Option<f64>,
}

/// `[landing_gear]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GearFile {
    /// Friction regularisation speed \[m/s\].
    #[serde(default = "friction_speed")]
    pub friction_speed_mps: f64,
    /// Damping onset depth \[m\].
    #[serde(default = "damping_onset")]
    pub damping_onset_m: f64,
    /// Weight-on-wheels threshold \[N\].
    #[serde(default)]
    pub weight_on_wheels_threshold_n: f64,
    /// The wheels.
    #[serde(default)]
    pub wheels: Vec<WheelFile>,
}

fn friction_speed() -> f64 {
    fdm_core::landing_gear::DEFAULT_FRICTION_SPEED_MPS
}

fn damping_onset() -> f64 {
    fdm_core::landing_gear::DEFAULT_DAMPING_ONSET_M
}

/// `[[landing_gear.wheels]]` (defaults as [`Wheel::new`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelFile {
    /// Name (for output labels).
    #[serde(default)]
    pub name: String,
    /// Contact point at full extension, body axes \[m\].
    pub position_m: [f64; 3],
    /// Stiffness \[N/m\].
    pub stiffness_npm: f64,
    /// Damping \[N·s/m\].
    pub damping_nspm: f64,
    /// Rolling friction \[-\].
    #[serde(default = "rolling")]
    pub rolling_friction: f64,
    /// Side friction \[-\].
    #[serde(default = "side")]
    pub side_friction: f64,
    /// Braking friction \[-\].
    #[serde(default)]
    pub brake_friction: f64,
    /// Friction circle \[-\].
    #[serde(default = "circle")]
    pub friction_limit: f64,
    /// Steering authority \[deg\].
    #[serde(default)]
    pub max_steer_deg: f64,
}

fn rolling() -> f64 {
    0.02
}
fn side() -> f64 {
    0.5
}
fn circle() -> f64 {
    0.8
}

/// Labels and reference tilts of one built rotor.
#[derive(Debug, Clone, PartialEq)]
pub struct RotorInfo {
    /// Name.
    pub name: String,
    /// Index of its `[[rotors]]` entry in the file.
    pub entry: usize,
    /// True for the image generated by `mirror = true`.
    pub mirrored: bool,
    /// True when the tilt is fixed.
    pub fixed_tilt: bool,
    /// Tilt in hover \[rad\].
    pub hover_tilt_rad: f64,
    /// Tilt in cruise \[rad\].
    pub cruise_tilt_rad: f64,
}

/// A loaded aircraft: the model and the labels for output.
#[derive(Debug, Clone)]
pub struct Aircraft {
    /// The file it came from.
    pub path: PathBuf,
    /// The file as parsed.
    pub file: AircraftFile,
    /// The assembled model.
    pub model: TiltRotor,
    /// Per built rotor, in model order.
    pub rotors: Vec<RotorInfo>,
    /// Surface names, in deflection order.
    pub surface_names: Vec<String>,
    /// Wheel names, in gear order.
    pub wheel_names: Vec<String>,
}

impl Aircraft {
    /// Reads, validates and builds an aircraft file.
    pub fn load(path: &Path) -> Result<Self> {
        let f: AircraftFile = read_toml(path)?;
        f.build(path)
    }

    /// Parses, validates and builds aircraft-file text that came from `path`.
    pub fn parse(path: &Path, text: &str) -> Result<Self> {
        let f: AircraftFile = crate::config_file::parse_toml(path, text)?;
        f.build(path)
    }

    /// Display name.
    pub fn name(&self) -> &str {
        &self.file.name
    }

    /// Rotor names in model order.
    pub fn rotor_names(&self) -> Vec<&str> {
        self.rotors.iter().map(|r| r.name.as_str()).collect()
    }

    /// Hover tilts \[rad\] per model rotor (0 past the rotor count).
    pub fn hover_tilts_rad(&self) -> [f64; MAX_ROTORS] {
        let mut t = [0.0; MAX_ROTORS];
        for (x, r) in t.iter_mut().zip(&self.rotors) {
            *x = r.hover_tilt_rad;
        }
        t
    }

    /// The state and commands of the derivative benchmarks (`benches/aircraft.rs`,
    /// `examples/derivative_count.rs`): the rotor speeds of the hover solution at the
    /// hover tilts (standard gravity, sea-level density), commanded where they are, and
    /// a body velocity of (3, 0.5, −0.2) m/s so that every aerodynamic term is evaluated.
    pub fn benchmark_point(&self) -> (AircraftState, Commands) {
        let tilts = self.hover_tilts_rad();
        let h = fdm_core::hover::hover(&self.model, &tilts, 9.80665, 1.225);
        let mut s = AircraftState::default();
        let mut c = Commands::default();
        let n = self.model.rotors_used();
        s.rotor_speed_revps[..n].copy_from_slice(&h.speed_revps[..n]);
        c.rotor_speed_revps[..n].copy_from_slice(&h.speed_revps[..n]);
        s.tilt_rad[..n].copy_from_slice(&tilts[..n]);
        c.tilt_rad[..n].copy_from_slice(&tilts[..n]);
        s.body.v_b_mps = Vector3::new(3.0, 0.5, -0.2);
        (s, c)
    }

    /// Cruise tilts \[rad\] per model rotor (0 past the rotor count).
    pub fn cruise_tilts_rad(&self) -> [f64; MAX_ROTORS] {
        let mut t = [0.0; MAX_ROTORS];
        for (x, r) in t.iter_mut().zip(&self.rotors) {
            *x = r.cruise_tilt_rad;
        }
        t
    }
}

fn finite3(file: &Path, key: &str, v: &[f64; 3]) -> Result<Vector3<f64>> {
    for (i, x) in v.iter().enumerate() {
        finite(file, &format!("{key}[{i}]"), *x)?;
    }
    Ok(Vector3::from(*v))
}

fn non_negative(file: &Path, key: &str, v: f64) -> Result<f64> {
    finite(file, key, v)?;
    if v < 0.0 {
        return Err(Error::config(
            file,
            key,
            format!("must not be negative, got {v}"),
        ));
    }
    Ok(v)
}

/// An actuator in degrees → radians, with keys under `prefix` (`…actuator.`).
fn actuator(file: &Path, prefix: &str, a: &ActuatorFile) -> Result<ActuatorParams> {
    non_negative(file, &format!("{prefix}time_constant_s"), a.time_constant_s)?;
    finite(file, &format!("{prefix}min_deg"), a.min_deg)?;
    finite(file, &format!("{prefix}max_deg"), a.max_deg)?;
    positive(file, &format!("{prefix}rate_degps"), a.rate_degps)?;
    if a.min_deg >= a.max_deg {
        return Err(Error::config(
            file,
            format!("{prefix}min_deg"),
            format!(
                "must be below max_deg ({}), got {}: limits must be ordered",
                a.max_deg, a.min_deg
            ),
        ));
    }
    let p = ActuatorParams::new(
        a.time_constant_s,
        a.min_deg * DEG,
        a.max_deg * DEG,
        a.rate_degps * DEG,
    );
    p.validate().map_err(|e| {
        let reason = match e {
            ActuatorParamError::NonFinite => "holds a non-finite value",
            ActuatorParamError::NegativeTimeConstant => "time constant is negative",
            ActuatorParamError::MinNotBelowMax => "limits are not ordered",
            ActuatorParamError::NonPositiveRateLimit => "rate limit is not positive",
        };
        Error::config(file, prefix.trim_end_matches('.'), reason)
    })?;
    Ok(p)
}

/// The default name of a mirror image.
fn mirrored_name(name: &str) -> String {
    if name.contains("left") {
        name.replace("left", "right")
    } else if name.contains("right") {
        name.replace("right", "left")
    } else if name.contains("Left") {
        name.replace("Left", "Right")
    } else if name.contains("Right") {
        name.replace("Right", "Left")
    } else {
        format!("{name}_mirror")
    }
}

impl AircraftFile {
    /// Validates the file's values and builds the aircraft.
    pub fn build(&self, path: &Path) -> Result<Aircraft> {
        if self.name.trim().is_empty() {
            return Err(Error::config(path, "name", "must not be empty"));
        }
        // Airframe.
        let a = &self.airframe;
        let airframe = MassProperties {
            mass_kg: a.mass_kg,
            cg_b_m: finite3(path, "airframe.cg_m", &a.cg_m)?,
            inertia_cg_b_kgm2: a.inertia.tensor(),
        };
        validate_mass(path, "airframe.", &airframe)?;

        // Surfaces.
        if self.surfaces.len() > MAX_SURFACES {
            return Err(Error::config(
                path,
                "surfaces",
                format!(
                    "{} surfaces given; at most {MAX_SURFACES} are supported",
                    self.surfaces.len()
                ),
            ));
        }
        let mut surfaces = ControlSurfaces::new();
        let mut surface_actuators = [ActuatorParams::new(0.05, -0.5, 0.5, 5.0); MAX_SURFACES];
        let mut surface_names: Vec<String> = Vec::new();
        for (k, s) in self.surfaces.iter().enumerate() {
            let p = format!("surfaces[{k}].");
            check_name(
                path,
                &format!("{p}name"),
                &s.name,
                &surface_names,
                "surface",
            )?;
            for (key, v) in [
                ("roll_per_rad", s.roll_per_rad),
                ("pitch_per_rad", s.pitch_per_rad),
                ("yaw_per_rad", s.yaw_per_rad),
                ("lift_per_rad", s.lift_per_rad),
                ("side_force_per_rad", s.side_force_per_rad),
            ] {
                finite(path, &format!("{p}{key}"), v)?;
            }
            non_negative(path, &format!("{p}drag_per_rad2"), s.drag_per_rad2)?;
            non_negative(
                path,
                &format!("{p}negative_deflection_scale"),
                s.negative_deflection_scale,
            )?;
            let act = actuator(path, &format!("{p}actuator."), &s.actuator)?;
            surfaces
                .try_push(ControlSurface {
                    roll_per_rad: s.roll_per_rad,
                    pitch_per_rad: s.pitch_per_rad,
                    yaw_per_rad: s.yaw_per_rad,
                    lift_per_rad: s.lift_per_rad,
                    side_force_per_rad: s.side_force_per_rad,
                    drag_per_rad2: s.drag_per_rad2,
                    negative_deflection_scale: s.negative_deflection_scale,
                })
                .map_err(|_| Error::config(path, "surfaces", "too many surfaces"))?;
            if let Some(slot) = surface_actuators.get_mut(k) {
                *slot = act;
            }
            surface_names.push(s.name.clone());
        }
        let aero = self.aero.build(path, surfaces)?;

        // Rotors.
        if self.rotors.is_empty() {
            return Err(Error::config(
                path,
                "rotors",
                "at least one rotor is required",
            ));
        }
        let built = self.rotors.len() + self.rotors.iter().filter(|r| r.mirror).count();
        if built > MAX_ROTORS {
            return Err(Error::config(
                path,
                "rotors",
                format!(
                    "{} entries ({} with mirror = true) make {built} rotors; at most \
                     {MAX_ROTORS} are supported",
                    self.rotors.len(),
                    self.rotors.iter().filter(|r| r.mirror).count()
                ),
            ));
        }
        let mut units: Vec<RotorUnit> = Vec::new();
        let mut infos: Vec<RotorInfo> = Vec::new();
        let mut names: Vec<String> = Vec::new();
        for (k, r) in self.rotors.iter().enumerate() {
            let p = format!("rotors[{k}].");
            check_name(path, &format!("{p}name"), &r.name, &names, "rotor")?;
            names.push(r.name.clone());
            let (unit, info) = r.build(path, &p, k)?;
            units.push(unit);
            infos.push(info.clone());
            if r.mirror {
                let m_name = r
                    .mirror_name
                    .clone()
                    .unwrap_or_else(|| mirrored_name(&r.name));
                check_name(path, &format!("{p}mirror_name"), &m_name, &names, "rotor")?;
                names.push(m_name.clone());
                units.push(mirror_unit(&unit));
                infos.push(RotorInfo {
                    name: m_name,
                    mirrored: true,
                    ..info
                });
            } else if r.mirror_name.is_some() {
                return Err(Error::config(
                    path,
                    format!("{p}mirror_name"),
                    "is only meaningful with mirror = true",
                ));
            }
        }
        let mut rotors = [units[0]; MAX_ROTORS];
        for (slot, u) in rotors.iter_mut().zip(&units) {
            *slot = *u;
        }

        // Landing gear.
        let (gear, wheel_names) = match &self.landing_gear {
            None => (LandingGear::new(), Vec::new()),
            Some(g) => g.build(path)?,
        };

        Ok(Aircraft {
            path: path.to_path_buf(),
            file: self.clone(),
            model: TiltRotor {
                airframe,
                aero,
                rotors,
                rotor_count: units.len(),
                surface_actuators,
                gear,
            },
            rotors: infos,
            surface_names,
            wheel_names,
        })
    }
}

fn check_name(file: &Path, key: &str, name: &str, taken: &[String], what: &str) -> Result<()> {
    if name.trim().is_empty() {
        return Err(Error::config(
            file,
            key,
            format!("{what} name must not be empty"),
        ));
    }
    if taken.iter().any(|t| t == name) {
        return Err(Error::config(
            file,
            key,
            format!("duplicate {what} name `{name}`"),
        ));
    }
    Ok(())
}

impl AeroFile {
    fn build(&self, path: &Path, surfaces: ControlSurfaces) -> Result<AeroParams> {
        let k = |s: &str| format!("aero.{s}");
        for (key, v) in [
            ("reference_area_m2", self.reference_area_m2),
            ("span_m", self.span_m),
            ("chord_m", self.chord_m),
            ("stall_sharpness_per_rad", self.stall_sharpness_per_rad),
        ] {
            positive(path, &k(key), v)?;
        }
        for (key, v) in [
            ("c_d0", self.c_d0),
            ("c_d", self.c_d),
            ("c_d90", self.c_d90),
            ("c_d_beta90", self.c_d_beta90),
        ] {
            non_negative(path, &k(key), v)?;
        }
        for (key, v) in [
            ("c_l_per_rad", self.c_l_per_rad),
            ("c_l0", self.c_l0),
            ("c_s_per_rad", self.c_s_per_rad),
            ("c_r_per_rad", self.c_r_per_rad),
            ("c_p", self.c_p),
            ("c_p0", self.c_p0),
            ("c_y_per_rad", self.c_y_per_rad),
            ("c_p90", self.c_p90),
            ("c_lp", self.c_lp),
            ("c_lr", self.c_lr),
            ("c_mq", self.c_mq),
            ("c_np", self.c_np),
            ("c_nr", self.c_nr),
        ] {
            finite(path, &k(key), v)?;
        }
        let a = self.alpha_stall_deg;
        if !(a.is_finite() && a > 0.0 && a < 90.0) {
            return Err(Error::config(
                path,
                k("alpha_stall_deg"),
                format!("must lie strictly between 0 and 90 degrees, got {a}"),
            ));
        }
        Ok(AeroParams {
            reference_area_m2: self.reference_area_m2,
            span_m: self.span_m,
            chord_m: self.chord_m,
            reference_point_b_m: finite3(path, &k("reference_point_m"), &self.reference_point_m)?,
            c_d0: self.c_d0,
            c_d: self.c_d,
            c_l_per_rad: self.c_l_per_rad,
            c_l0: self.c_l0,
            c_s_per_rad: self.c_s_per_rad,
            c_r_per_rad: self.c_r_per_rad,
            c_p: self.c_p,
            c_p0: self.c_p0,
            c_y_per_rad: self.c_y_per_rad,
            c_d90: self.c_d90,
            c_d_beta90: self.c_d_beta90,
            c_p90: self.c_p90,
            alpha_stall_rad: a * DEG,
            stall_sharpness_per_rad: self.stall_sharpness_per_rad,
            c_lp: self.c_lp,
            c_lr: self.c_lr,
            c_mq: self.c_mq,
            c_np: self.c_np,
            c_nr: self.c_nr,
            surfaces,
        })
    }
}

impl RotorFile {
    fn build(&self, path: &Path, p: &str, entry: usize) -> Result<(RotorUnit, RotorInfo)> {
        let pivot = finite3(path, &format!("{p}pivot_m"), &self.pivot_m)?;
        let pylon = finite3(path, &format!("{p}pylon_m"), &self.pylon_m)?;
        let axis = finite3(path, &format!("{p}tilt_axis"), &self.tilt_axis)?;
        if axis.norm() < 1e-9 {
            return Err(Error::config(
                path,
                format!("{p}tilt_axis"),
                "must not be the zero vector",
            ));
        }
        let axis = axis / axis.norm();
        positive(path, &format!("{p}mass_kg"), self.mass_kg)?;
        let spin = positive(
            path,
            &format!("{p}spin_inertia_kgm2"),
            self.spin_inertia_kgm2,
        )?;
        let trans = positive(
            path,
            &format!("{p}transverse_inertia_kgm2"),
            self.transverse_inertia_kgm2,
        )?;
        if spin > 2.0 * trans * (1.0 + 1e-12) {
            return Err(Error::config(
                path,
                format!("{p}spin_inertia_kgm2"),
                format!(
                    "must not exceed twice the transverse inertia ({}) for an axisymmetric \
                     body (triangle inequality), got {spin}",
                    trans
                ),
            ));
        }
        let propeller = self.propeller.build(path, &format!("{p}propeller."))?;
        let motor = self.motor.build(path, &format!("{p}motor."))?;
        let (tilt, fixed, hover, cruise) = self.tilt.build(path, &format!("{p}tilt."))?;
        let unit = RotorUnit {
            body: RotorBody {
                mass_kg: self.mass_kg,
                inertia_r_kgm2: Matrix3::from_diagonal(&Vector3::new(spin, trans, trans)),
                pivot_b_m: pivot,
                pylon_r_m: pylon,
                tilt_axis_b: axis,
                c_br0: Matrix3::identity(),
            },
            propeller,
            motor,
            tilt,
        };
        let info = RotorInfo {
            name: self.name.clone(),
            entry,
            mirrored: false,
            fixed_tilt: fixed,
            hover_tilt_rad: hover,
            cruise_tilt_rad: cruise,
        };
        Ok((unit, info))
    }
}

/// The mirror image of a unit in the body x–z plane, with the opposite spin.
fn mirror_unit(u: &RotorUnit) -> RotorUnit {
    let mut m = *u;
    m.body.pivot_b_m.y = -u.body.pivot_b_m.y;
    m.body.pylon_r_m.y = -u.body.pylon_r_m.y;
    // The tilt axis is an axial vector: reflected and negated.
    let a = u.body.tilt_axis_b;
    m.body.tilt_axis_b = Vector3::new(-a.x, a.y, -a.z);
    m.propeller.spin = match u.propeller.spin {
        SpinDirection::Clockwise => SpinDirection::CounterClockwise,
        SpinDirection::CounterClockwise => SpinDirection::Clockwise,
    };
    m
}

impl PropellerFile {
    /// Scales every thrust coefficient by `thrust` and every torque (power) coefficient
    /// by `torque`, whichever propeller model the file uses (parameter studies).
    pub fn scale_coefficients(&mut self, thrust: f64, torque: f64) {
        if let Some(l) = &mut self.linear {
            l.c_t0_n_per_revps2 *= thrust;
            l.c_tv_n_per_mps_revps2 *= thrust;
            l.c_q0_nm_per_revps2 *= torque;
            l.c_qv_nm_per_mps_revps2 *= torque;
        }
        if let Some(t) = &mut self.table {
            t.c_t.iter_mut().for_each(|c| *c *= thrust);
            t.c_p.iter_mut().for_each(|c| *c *= torque);
        }
        if let Some(c) = &mut self.constant {
            c.c_t *= thrust;
            c.c_q *= torque;
        }
    }

    fn build(&self, path: &Path, p: &str) -> Result<Propeller> {
        positive(path, &format!("{p}diameter_m"), self.diameter_m)?;
        non_negative(
            path,
            &format!("{p}thrust_offset_gain"),
            self.thrust_offset_gain,
        )?;
        non_negative(
            path,
            &format!("{p}h_force_coefficient"),
            self.h_force_coefficient,
        )?;
        let given = [
            self.linear.is_some(),
            self.table.is_some(),
            self.constant.is_some(),
        ]
        .iter()
        .filter(|x| **x)
        .count();
        if given != 1 {
            return Err(Error::config(
                path,
                p.trim_end_matches('.'),
                format!("give exactly one thrust model (linear, table or constant), found {given}"),
            ));
        }
        let (model, static_key) = if let Some(l) = &self.linear {
            let q = format!("{p}linear.");
            for (key, v) in [
                ("c_t0_n_per_revps2", l.c_t0_n_per_revps2),
                ("c_tv_n_per_mps_revps2", l.c_tv_n_per_mps_revps2),
                ("c_q0_nm_per_revps2", l.c_q0_nm_per_revps2),
                ("c_qv_nm_per_mps_revps2", l.c_qv_nm_per_mps_revps2),
            ] {
                finite(path, &format!("{q}{key}"), v)?;
            }
            if let Some(r) = l.reference_density_kgpm3 {
                positive(path, &format!("{q}reference_density_kgpm3"), r)?;
            }
            (
                ThrustModel::Linear(LinearCoefficients {
                    c_t0_n_per_revps2: l.c_t0_n_per_revps2,
                    c_tv_n_per_mps_revps2: l.c_tv_n_per_mps_revps2,
                    c_q0_nm_per_revps2: l.c_q0_nm_per_revps2,
                    c_qv_nm_per_mps_revps2: l.c_qv_nm_per_mps_revps2,
                    reference_density_kgpm3: l.reference_density_kgpm3,
                }),
                format!("{q}c_t0_n_per_revps2"),
            )
        } else if let Some(t) = &self.table {
            let q = format!("{p}table.");
            (
                ThrustModel::Coefficient(t.build(path, &q)?),
                format!("{q}c_t"),
            )
        } else if let Some(c) = &self.constant {
            let q = format!("{p}constant.");
            finite(path, &format!("{q}c_t"), c.c_t)?;
            finite(path, &format!("{q}c_q"), c.c_q)?;
            (
                ThrustModel::Constant(ConstantCoefficients {
                    c_t: c.c_t,
                    c_q: c.c_q,
                }),
                format!("{q}c_t"),
            )
        } else {
            return Err(Error::config(
                path,
                p.trim_end_matches('.'),
                "no thrust model",
            ));
        };
        let prop = Propeller {
            diameter_m: self.diameter_m,
            model,
            spin: match self.spin {
                SpinFile::Cw => SpinDirection::Clockwise,
                SpinFile::Ccw => SpinDirection::CounterClockwise,
            },
            thrust_offset_gain: self.thrust_offset_gain,
            h_force_coefficient: self.h_force_coefficient,
        };
        prop.validate()
            .map_err(|e| Error::config(path, p.trim_end_matches('.'), e.to_string()))?;
        if reaction_torque_per_thrust_m(&prop, CHECK_DENSITY_KGPM3).is_none() {
            return Err(Error::config(
                path,
                static_key,
                "the propeller makes no positive static thrust (J = 0): it cannot hover",
            ));
        }
        Ok(prop)
    }
}

impl TableFile {
    fn build(&self, path: &Path, q: &str) -> Result<CoefficientTable> {
        let (nj, nt, np) = (self.advance_ratio.len(), self.c_t.len(), self.c_p.len());
        if nj != nt || nj != np {
            return Err(Error::config(
                path,
                q.trim_end_matches('.'),
                format!(
                    "advance_ratio, c_t and c_p must have the same length, got {nj}, {nt}, {np}"
                ),
            ));
        }
        if !(2..=TABLE_CAPACITY).contains(&nj) {
            return Err(Error::config(
                path,
                format!("{q}advance_ratio"),
                format!("must hold 2 to {TABLE_CAPACITY} points, got {nj}"),
            ));
        }
        for (name, v) in [
            ("advance_ratio", &self.advance_ratio),
            ("c_t", &self.c_t),
            ("c_p", &self.c_p),
        ] {
            for (i, x) in v.iter().enumerate() {
                finite(path, &format!("{q}{name}[{i}]"), *x)?;
            }
        }
        for i in 1..nj {
            let (a, b) = (self.advance_ratio[i - 1], self.advance_ratio[i]);
            if b <= a {
                return Err(Error::config(
                    path,
                    format!("{q}advance_ratio[{i}]"),
                    format!("must be strictly increasing, got {b} after {a}"),
                ));
            }
        }
        let points: Vec<CoefficientPoint> = (0..nj)
            .map(|i| CoefficientPoint {
                advance_ratio: self.advance_ratio[i],
                c_t: self.c_t[i],
                c_p: self.c_p[i],
            })
            .collect();
        CoefficientTable::new(&points)
            .map_err(|e| Error::config(path, q.trim_end_matches('.'), e.to_string()))
    }
}

impl MotorFile {
    fn build(&self, path: &Path, p: &str) -> Result<Motor> {
        positive(path, &format!("{p}time_constant_s"), self.time_constant_s)?;
        non_negative(path, &format!("{p}min_speed_rpm"), self.min_speed_rpm)?;
        positive(path, &format!("{p}max_speed_rpm"), self.max_speed_rpm)?;
        if self.min_speed_rpm > self.max_speed_rpm {
            return Err(Error::config(
                path,
                format!("{p}min_speed_rpm"),
                format!(
                    "must not exceed max_speed_rpm ({}), got {}",
                    self.max_speed_rpm, self.min_speed_rpm
                ),
            ));
        }
        let mut m = Motor::new(
            self.time_constant_s,
            self.min_speed_rpm * REVPS_PER_RPM,
            self.max_speed_rpm * REVPS_PER_RPM,
        );
        if let Some(a) = self.max_acceleration_rpmps {
            positive(path, &format!("{p}max_acceleration_rpmps"), a)?;
            m.max_acceleration_revps2 = Some(a * REVPS_PER_RPM);
        }
        if let Some(t) = self.spin_down_time_constant_s {
            positive(path, &format!("{p}spin_down_time_constant_s"), t)?;
            m.spin_down_time_constant_s = t;
        }
        m.validate()
            .map_err(|e| Error::config(path, p.trim_end_matches('.'), e.to_string()))?;
        Ok(m)
    }
}

impl TiltFile {
    /// `(actuator, fixed, hover tilt, cruise tilt)`, angles in rad.
    fn build(&self, path: &Path, p: &str) -> Result<(ActuatorParams, bool, f64, f64)> {
        if let Some(d) = self.fixed_deg {
            finite(path, &format!("{p}fixed_deg"), d)?;
            for (key, given) in [
                ("time_constant_s", self.time_constant_s.is_some()),
                ("min_deg", self.min_deg.is_some()),
                ("max_deg", self.max_deg.is_some()),
                ("rate_degps", self.rate_degps.is_some()),
                ("hover_deg", self.hover_deg.is_some()),
                ("cruise_deg", self.cruise_deg.is_some()),
            ] {
                if given {
                    return Err(Error::config(
                        path,
                        format!("{p}{key}"),
                        "a fixed tilt (fixed_deg) takes no actuator keys",
                    ));
                }
            }
            let r = d * DEG;
            let a = ActuatorParams::new(
                FIXED_TILT_TIME_CONSTANT_S,
                r - FIXED_TILT_HALF_RANGE_RAD,
                r + FIXED_TILT_HALF_RANGE_RAD,
                std::f64::consts::PI,
            );
            return Ok((a, true, r, r));
        }
        let need = |key: &str, v: Option<f64>| {
            v.ok_or_else(|| {
                Error::config(
                    path,
                    format!("{p}{key}"),
                    "is required unless the tilt is fixed (fixed_deg)",
                )
            })
        };
        let file = ActuatorFile {
            time_constant_s: need("time_constant_s", self.time_constant_s)?,
            min_deg: need("min_deg", self.min_deg)?,
            max_deg: need("max_deg", self.max_deg)?,
            rate_degps: need("rate_degps", self.rate_degps)?,
        };
        let a = actuator(path, p, &file)?;
        let tilt = |key: &str, v: Option<f64>, default: f64| -> Result<f64> {
            let d = v.unwrap_or(default);
            finite(path, &format!("{p}{key}"), d)?;
            if d < file.min_deg || d > file.max_deg {
                return Err(Error::config(
                    path,
                    format!("{p}{key}"),
                    format!(
                        "must lie within the tilt limits [{}, {}] degrees, got {d}{}",
                        file.min_deg,
                        file.max_deg,
                        if v.is_none() { " (default)" } else { "" }
                    ),
                ));
            }
            Ok(d * DEG)
        };
        let hover = tilt("hover_deg", self.hover_deg, 90.0)?;
        let cruise = tilt("cruise_deg", self.cruise_deg, 0.0)?;
        Ok((a, false, hover, cruise))
    }
}

impl GearFile {
    fn build(&self, path: &Path) -> Result<(LandingGear, Vec<String>)> {
        let mut g = LandingGear::new();
        g.friction_speed_mps = positive(
            path,
            "landing_gear.friction_speed_mps",
            self.friction_speed_mps,
        )?;
        g.damping_onset_m =
            non_negative(path, "landing_gear.damping_onset_m", self.damping_onset_m)?;
        g.weight_on_wheels_threshold_n = non_negative(
            path,
            "landing_gear.weight_on_wheels_threshold_n",
            self.weight_on_wheels_threshold_n,
        )?;
        if self.wheels.len() > fdm_core::landing_gear::MAX_WHEELS {
            return Err(Error::config(
                path,
                "landing_gear.wheels",
                format!(
                    "{} wheels given; at most {} are supported",
                    self.wheels.len(),
                    fdm_core::landing_gear::MAX_WHEELS
                ),
            ));
        }
        let mut names = Vec::new();
        for (k, w) in self.wheels.iter().enumerate() {
            let p = format!("landing_gear.wheels[{k}].");
            let wheel = Wheel {
                position_b_m: finite3(path, &format!("{p}position_m"), &w.position_m)?,
                stiffness_npm: positive(path, &format!("{p}stiffness_npm"), w.stiffness_npm)?,
                damping_nspm: non_negative(path, &format!("{p}damping_nspm"), w.damping_nspm)?,
                rolling_friction: w.rolling_friction,
                side_friction: w.side_friction,
                brake_friction: w.brake_friction,
                friction_limit: w.friction_limit,
                max_steer_rad: w.max_steer_deg * DEG,
            };
            g.add_wheel(wheel).map_err(|e| {
                let (key, reason) = match e {
                    GearError::InvalidWheel(_, WheelParamError::RollingFrictionOutOfRange) => {
                        ("rolling_friction", "must lie within [0, 0.7]".to_string())
                    }
                    GearError::InvalidWheel(_, WheelParamError::NegativeFriction) => (
                        "side_friction",
                        "friction coefficients (side, brake, limit) must not be negative"
                            .to_string(),
                    ),
                    GearError::InvalidWheel(_, WheelParamError::NegativeSteerLimit) => {
                        ("max_steer_deg", "must not be negative".to_string())
                    }
                    other => ("", format!("invalid wheel: {other:?}")),
                };
                Error::config(path, format!("{p}{key}").trim_end_matches('.'), reason)
            })?;
            names.push(if w.name.is_empty() {
                format!("wheel{k}")
            } else {
                w.name.clone()
            });
        }
        g.validate()
            .map_err(|e| Error::config(path, "landing_gear", format!("invalid gear: {e:?}")))?;
        Ok((g, names))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The example of the module header, extracted from this file.
    fn header_example() -> String {
        let src = include_str!("aircraft_file.rs");
        let mut out = String::new();
        let mut inside = false;
        for line in src.lines() {
            let l = line
                .strip_prefix("//!")
                .map(|s| s.strip_prefix(' ').unwrap_or(s));
            match (l, inside) {
                (Some("```toml"), false) => inside = true,
                (Some("```"), true) => break,
                (Some(t), true) => {
                    out.push_str(t);
                    out.push('\n');
                }
                _ => {}
            }
        }
        out
    }

    #[test]
    fn the_header_example_builds_with_mirrors_and_a_fixed_tilt() {
        let text = header_example();
        assert!(text.contains("[[rotors]]"));
        let a = Aircraft::parse(Path::new("example.toml"), &text).unwrap();
        assert_eq!(
            a.rotor_names(),
            ["front_left", "front_right", "rear_left", "rear_right"]
        );
        assert_eq!(a.model.rotor_count, 4);
        assert_eq!(a.surface_names, ["aileron_left"]);
        assert_eq!(a.wheel_names, ["nose"]);
        let m = &a.model.rotors;
        assert_eq!(m[1].body.pivot_b_m, Vector3::new(0.4, 0.5, 0.0));
        assert_eq!(m[0].propeller.spin, SpinDirection::Clockwise);
        assert_eq!(m[1].propeller.spin, SpinDirection::CounterClockwise);
        assert_eq!(m[3].propeller.spin, SpinDirection::Clockwise);
        assert_eq!(m[1].body.tilt_axis_b, Vector3::y());
        assert!(a.rotors[2].fixed_tilt && a.rotors[3].fixed_tilt && !a.rotors[0].fixed_tilt);
        assert!((a.rotors[3].hover_tilt_rad - 90.0 * DEG).abs() < 1e-15);
        assert!((a.model.rotors[0].motor.max_speed_revps - 8000.0 / 60.0).abs() < 1e-12);
        assert!((a.model.aero.alpha_stall_rad - 13.0 * DEG).abs() < 1e-15);
        assert!((a.model.surface_actuators[0].max - 25.0 * DEG).abs() < 1e-15);
        // Mirrored rotors tilt the same way: both hubs go up at 90°.
        use fdm_core::rotor_coupling::RotorMotion;
        for u in &m[..2] {
            let pose = u.body.pose(&RotorMotion {
                tilt_rad: 90.0 * DEG,
                ..Default::default()
            });
            assert!((pose.c_br.column(0) + Vector3::z()).norm() < 1e-12);
        }
    }

    fn expect(text: &str, key: &str, reason: &str) {
        let e = Aircraft::parse(Path::new("bad.toml"), text).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let s = e.to_string();
        assert!(s.starts_with("bad.toml: "), "{s}");
        assert!(s.contains(key), "key {key}: {s}");
        assert!(s.contains(reason), "reason {reason}: {s}");
    }

    #[test]
    fn bad_values_name_their_key() {
        let ex = header_example();
        let with = |a: &str, b: &str| {
            assert!(ex.contains(a), "{a}");
            ex.replacen(a, b, 1)
        };
        expect(
            &with("diameter_m = 0.4", "diameter_m = -0.4"),
            "rotors[0].propeller.diameter_m",
            "positive",
        );
        expect(
            &with(
                "advance_ratio = [0.0, 0.3, 0.6, 0.8]",
                "advance_ratio = [0.0, 0.3, 0.3, 0.8]",
            ),
            "rotors[0].propeller.table.advance_ratio[2]",
            "strictly increasing",
        );
        expect(
            &with("c_t = [0.10, 0.05, 0.0, -0.03]", "c_t = [0.10, 0.05, 0.0]"),
            "rotors[0].propeller.table",
            "same length",
        );
        expect(
            &with("c_t = [0.10,", "c_t = [-0.10,"),
            "rotors[0].propeller.table.c_t",
            "static thrust",
        );
        expect(
            &with("spin_inertia_kgm2 = 0.001", "spin_inertia_kgm2 = 0.003"),
            "rotors[0].spin_inertia_kgm2",
            "triangle",
        );
        expect(
            &with(
                "[rotors.tilt]\nfixed_deg = 90.0",
                "[rotors.tilt]\nfixed_deg = 90.0\nmin_deg = 0.0",
            ),
            "rotors[1].tilt.min_deg",
            "fixed",
        );
        expect(
            &with("hover_deg = 90.0", "hover_deg = 100.0"),
            "rotors[0].tilt.hover_deg",
            "within the tilt limits",
        );
        expect(
            &with("max_deg = 25.0", "max_deg = -30.0"),
            "surfaces[0].actuator.min_deg",
            "ordered",
        );
        expect(
            &with("name = \"rear_left\"", "name = \"front_right\""),
            "rotors[1].name",
            "duplicate rotor name",
        );
        expect(
            &with("alpha_stall_deg = 13.0", "alpha_stall_deg = 95.0"),
            "aero.alpha_stall_deg",
            "between 0 and 90",
        );
        expect(
            &with(
                "[rotors.propeller.linear]",
                "[rotors.propeller.constant]\nc_t = 0.01\nc_q = 0.001\n[rotors.propeller.linear]",
            ),
            "rotors[1].propeller",
            "exactly one thrust model",
        );
        expect(
            &with("max_speed_rpm = 8000.0", "max_speed_rpm = 0.0"),
            "rotors[0].motor.max_speed_rpm",
            "positive",
        );
        expect(
            &with("rolling_friction = 0.02", "rolling_friction = 0.9"),
            "landing_gear.wheels[0].rolling_friction",
            "[0, 0.7]",
        );
        expect(
            &with("c_t0_n_per_revps2 = 4.0e-3", "c_t0_n_per_revps2 = inf"),
            "rotors[1].propeller.linear.c_t0_n_per_revps2",
            "finite",
        );
        expect(
            &with("tilt_axis = [0.0, 1.0, 0.0]", "tilt_axis = [0.0, 0.0, 0.0]"),
            "rotors[0].tilt_axis",
            "zero vector",
        );
        expect(
            &with(
                "transverse_inertia_kgm2 = 0.001",
                "transverse_inertia_kgm2 = 0.001\nspin = 1",
            ),
            "rotors[0].spin",
            "unknown field",
        );
        let nine: String = (0..MAX_SURFACES + 1)
            .map(|i| {
                format!(
                    "[[surfaces]]\nname = \"s{i}\"\n[surfaces.actuator]\ntime_constant_s = 0.0\n\
                     min_deg = -1.0\nmax_deg = 1.0\nrate_degps = 1.0\n"
                )
            })
            .collect();
        expect(
            &with("[[surfaces]]", &format!("{nine}[[surfaces]]")),
            "surfaces",
            "at most 8",
        );
    }
}
