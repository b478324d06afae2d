//! The aircraft model as bytes: a [`TiltRotor`] and its [`Environment`] written by the
//! host and read where there is no file parser, such as a flight computer that evaluates
//! the model processor-in-the-loop (`firmware/src/model.rs`).
//!
//! # Layout
//! ```text
//! offset 0   magic  b"TSMB"
//!        4   layout version, u32 LE (MODEL_LAYOUT_VERSION)
//!        8   number of values n, u32 LE
//!       12   n values, f64 LE, in the order of the walk below
//! ```
//! Every scalar of the model in declaration order; vectors and matrices element by
//! element (matrices column by column); arrays at full capacity; counts, enum tags and
//! flags as whole numbers, refused on reading when they are not one of their field's
//! values; a propeller's coefficient table as its points. Reading validates what the
//! model's constructors validate (mass properties, propellers, motors, actuators, landing
//! gear): a block is refused with the first reason found, never half read.
//!
//! An evaluation point of the model (state, commands, wind) is [`POINT_VALUES`] f64 LE
//! ([`write_point`], [`read_point`]).
//!
//! The block carries no checksum: it is a fixture between two programs of this repository
//! (the flight computer's own data block is `fbw::parameter_block`, with one).
use crate::actuator::ActuatorParams;
use crate::aerodynamics::{AeroParams, ControlSurface, ControlSurfaces, MAX_SURFACES};
use crate::atmosphere::Us1976;
use crate::earth::{EarthModel, FlatEarth, FlatGravity, Geodetic, Wgs84};
use crate::flight_condition::Environment;
use crate::landing_gear::{LandingGear, Wheel, MAX_WHEELS};
use crate::motor::Motor;
use crate::propeller::{
    CoefficientPoint, CoefficientTable, ConstantCoefficients, LinearCoefficients, Propeller,
    SpinDirection, ThrustModel, TABLE_CAPACITY,
};
use crate::rigid_body::MassProperties;
use crate::rotor_coupling::RotorBody;
use crate::tiltrotor::{Commands, RotorUnit, StateVector, TiltRotor, MAX_ROTORS, STATE_LEN};
use nalgebra::{Matrix3, Vector3};

const ZERO_POINT: CoefficientPoint = CoefficientPoint {
    advance_ratio: 0.0,
    c_t: 0.0,
    c_p: 0.0,
};
const ZERO_CONSTANT: ConstantCoefficients = ConstantCoefficients { c_t: 0.0, c_q: 0.0 };

/// Magic of a model block.
pub const MAGIC: [u8; 4] = *b"TSMB";
/// Layout version written and read.
pub const MODEL_LAYOUT_VERSION: u32 = 1;
/// Bytes before the values.
pub const HEADER_BYTES: usize = 12;

/// Why a block was refused, or could not be written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ModelBlockError {
    /// Shorter than its header, or than the values it declares.
    Truncated {
        /// Bytes needed.
        needed: usize,
        /// Bytes present.
        present: usize,
    },
    /// The magic is not [`MAGIC`].
    Magic([u8; 4]),
    /// A layout this build does not read.
    Version(u32),
    /// The values do not make up a model: the walk needed more than the block has, or
    /// left some over.
    Length {
        /// Values declared.
        declared: usize,
        /// Values the walk read.
        read: usize,
    },
    /// A value that is not one of its field's values (a count, tag or flag), or a part
    /// the model's validation refuses.
    Invalid {
        /// The field or part.
        field: &'static str,
        /// The value read (NaN for a part refused as a whole).
        value: f64,
    },
    /// The output buffer is too small.
    BufferTooSmall {
        /// Bytes needed.
        needed: usize,
    },
}

impl core::fmt::Display for ModelBlockError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Truncated { needed, present } => {
                write!(f, "truncated: {present} bytes, {needed} needed")
            }
            Self::Magic(m) => write!(f, "magic {m:?}, expected {MAGIC:?}"),
            Self::Version(v) => write!(
                f,
                "layout version {v}, this build reads {MODEL_LAYOUT_VERSION}"
            ),
            Self::Length { declared, read } => {
                write!(f, "{declared} values declared, the model has {read}")
            }
            Self::Invalid { field, value } => write!(f, "{field}: invalid ({value})"),
            Self::BufferTooSmall { needed } => write!(f, "buffer too small: {needed} bytes needed"),
        }
    }
}

/// A pass over the values: writing, reading or counting.
trait Walker {
    /// The value of a field holding `v`: a writer stores `v`, a reader returns the next
    /// stored value, a counter counts.
    fn value(&mut self, v: f64) -> f64;
    /// `field` was refused; the first refusal is kept.
    fn refuse(&mut self, field: &'static str, value: f64);
}

fn real<W: Walker>(w: &mut W, x: &mut f64) {
    *x = w.value(*x);
}

fn whole<W: Walker>(w: &mut W, field: &'static str, current: usize, max: usize) -> usize {
    let v = w.value(current as f64);
    if v >= 0.0 && v <= max as f64 && v == (v as usize) as f64 {
        v as usize
    } else {
        w.refuse(field, v);
        0
    }
}

fn vector<W: Walker>(w: &mut W, v: &mut Vector3<f64>) {
    for x in v.iter_mut() {
        real(w, x);
    }
}

fn matrix<W: Walker>(w: &mut W, m: &mut Matrix3<f64>) {
    for x in m.iter_mut() {
        real(w, x);
    }
}

fn optional<W: Walker>(w: &mut W, field: &'static str, x: &mut Option<f64>) {
    let present = whole(w, field, usize::from(x.is_some()), 1) == 1;
    let mut v = x.unwrap_or(0.0);
    real(w, &mut v);
    *x = present.then_some(v);
}

fn check<W: Walker, E>(w: &mut W, field: &'static str, r: Result<(), E>) {
    if r.is_err() {
        w.refuse(field, f64::NAN);
    }
}

fn mass<W: Walker>(w: &mut W, m: &mut MassProperties) {
    real(w, &mut m.mass_kg);
    vector(w, &mut m.cg_b_m);
    matrix(w, &mut m.inertia_cg_b_kgm2);
}

fn surface<W: Walker>(w: &mut W, s: &mut ControlSurface) {
    for x in [
        &mut s.roll_per_rad,
        &mut s.pitch_per_rad,
        &mut s.yaw_per_rad,
        &mut s.lift_per_rad,
        &mut s.side_force_per_rad,
        &mut s.drag_per_rad2,
        &mut s.negative_deflection_scale,
    ] {
        real(w, x);
    }
}

fn aero<W: Walker>(w: &mut W, a: &mut AeroParams) {
    real(w, &mut a.reference_area_m2);
    real(w, &mut a.span_m);
    real(w, &mut a.chord_m);
    vector(w, &mut a.reference_point_b_m);
    for x in [
        &mut a.c_d0,
        &mut a.c_d,
        &mut a.c_l_per_rad,
        &mut a.c_l0,
        &mut a.c_s_per_rad,
        &mut a.c_r_per_rad,
        &mut a.c_p,
        &mut a.c_p0,
        &mut a.c_y_per_rad,
        &mut a.c_d90,
        &mut a.c_d_beta90,
        &mut a.c_p90,
        &mut a.alpha_stall_rad,
        &mut a.stall_sharpness_per_rad,
        &mut a.c_lp,
        &mut a.c_lr,
        &mut a.c_mq,
        &mut a.c_np,
        &mut a.c_nr,
    ] {
        real(w, x);
    }
    for s in a.surfaces.surfaces.iter_mut() {
        surface(w, s);
    }
    a.surfaces.count = whole(w, "aero.surfaces.count", a.surfaces.count, MAX_SURFACES);
}

fn rotor_body<W: Walker>(w: &mut W, b: &mut RotorBody) {
    real(w, &mut b.mass_kg);
    matrix(w, &mut b.inertia_r_kgm2);
    vector(w, &mut b.pivot_b_m);
    vector(w, &mut b.pylon_r_m);
    vector(w, &mut b.tilt_axis_b);
    matrix(w, &mut b.c_br0);
}

fn table<W: Walker>(w: &mut W, t: &mut CoefficientTable) {
    let mut points = [ZERO_POINT; TABLE_CAPACITY];
    let mut len = 0;
    for (slot, p) in points.iter_mut().zip(t.points()) {
        *slot = p;
        len += 1;
    }
    let len = whole(w, "propeller.table.len", len, TABLE_CAPACITY);
    for p in points.iter_mut() {
        real(w, &mut p.advance_ratio);
        real(w, &mut p.c_t);
        real(w, &mut p.c_p);
    }
    match CoefficientTable::new(&points[..len.min(TABLE_CAPACITY)]) {
        Ok(read) => *t = read,
        Err(_) => w.refuse("propeller.table", f64::NAN),
    }
}

fn propeller<W: Walker>(w: &mut W, p: &mut Propeller) {
    real(w, &mut p.diameter_m);
    let tag = match p.model {
        ThrustModel::Linear(_) => 0,
        ThrustModel::Coefficient(_) => 1,
        ThrustModel::Constant(_) => 2,
    };
    let read_tag = whole(w, "propeller.model", tag, 2);
    if read_tag != tag {
        // The variant read, its values next (a table's are rebuilt by `table`).
        p.model = match read_tag {
            0 => ThrustModel::Linear(LinearCoefficients {
                c_t0_n_per_revps2: 0.0,
                c_tv_n_per_mps_revps2: 0.0,
                c_q0_nm_per_revps2: 0.0,
                c_qv_nm_per_mps_revps2: 0.0,
                reference_density_kgpm3: None,
            }),
            1 => match CoefficientTable::new(&[ZERO_POINT]) {
                Ok(t) => ThrustModel::Coefficient(t),
                Err(_) => ThrustModel::Constant(ZERO_CONSTANT),
            },
            _ => ThrustModel::Constant(ZERO_CONSTANT),
        };
    }
    match &mut p.model {
        ThrustModel::Linear(c) => {
            real(w, &mut c.c_t0_n_per_revps2);
            real(w, &mut c.c_tv_n_per_mps_revps2);
            real(w, &mut c.c_q0_nm_per_revps2);
            real(w, &mut c.c_qv_nm_per_mps_revps2);
            optional(
                w,
                "propeller.reference_density",
                &mut c.reference_density_kgpm3,
            );
        }
        ThrustModel::Coefficient(t) => table(w, t),
        ThrustModel::Constant(c) => {
            real(w, &mut c.c_t);
            real(w, &mut c.c_q);
        }
    }
    let spin = whole(
        w,
        "propeller.spin",
        usize::from(p.spin == SpinDirection::CounterClockwise),
        1,
    );
    p.spin = if spin == 1 {
        SpinDirection::CounterClockwise
    } else {
        SpinDirection::Clockwise
    };
    real(w, &mut p.thrust_offset_gain);
    real(w, &mut p.h_force_coefficient);
}

fn motor<W: Walker>(w: &mut W, m: &mut Motor) {
    real(w, &mut m.time_constant_s);
    real(w, &mut m.min_speed_revps);
    real(w, &mut m.max_speed_revps);
    optional(w, "motor.max_acceleration", &mut m.max_acceleration_revps2);
    real(w, &mut m.spin_down_time_constant_s);
}

fn actuator<W: Walker>(w: &mut W, a: &mut ActuatorParams) {
    real(w, &mut a.time_constant_s);
    real(w, &mut a.min);
    real(w, &mut a.max);
    real(w, &mut a.rate_limit_per_s);
}

fn wheel<W: Walker>(w: &mut W, k: &mut Wheel) {
    vector(w, &mut k.position_b_m);
    for x in [
        &mut k.stiffness_npm,
        &mut k.damping_nspm,
        &mut k.rolling_friction,
        &mut k.side_friction,
        &mut k.brake_friction,
        &mut k.friction_limit,
        &mut k.max_steer_rad,
    ] {
        real(w, x);
    }
}

fn gear<W: Walker>(w: &mut W, g: &mut LandingGear) {
    let count = whole(w, "gear.count", g.count(), MAX_WHEELS);
    let mut read = LandingGear::new();
    for k in 0..count {
        let mut k_wheel =
            g.wheels()
                .get(k)
                .copied()
                .unwrap_or(Wheel::new(Vector3::zeros(), 1.0, 0.0));
        wheel(w, &mut k_wheel);
        if read.add_wheel(k_wheel).is_err() {
            w.refuse("gear.wheel", f64::NAN);
        }
    }
    read.friction_speed_mps = w.value(g.friction_speed_mps);
    read.damping_onset_m = w.value(g.damping_onset_m);
    read.weight_on_wheels_threshold_n = w.value(g.weight_on_wheels_threshold_n);
    check(w, "gear", read.validate());
    *g = read;
}

fn model<W: Walker>(w: &mut W, m: &mut TiltRotor) {
    mass(w, &mut m.airframe);
    check(w, "airframe", m.airframe.validate());
    aero(w, &mut m.aero);
    for r in m.rotors.iter_mut() {
        rotor_body(w, &mut r.body);
        propeller(w, &mut r.propeller);
        motor(w, &mut r.motor);
        actuator(w, &mut r.tilt);
    }
    m.rotor_count = whole(w, "rotor_count", m.rotor_count, MAX_ROTORS);
    for r in m.rotors.iter().take(m.rotor_count) {
        check(w, "rotors.propeller", r.propeller.validate());
        check(w, "rotors.motor", r.motor.validate());
        check(w, "rotors.tilt", r.tilt.validate());
    }
    for a in m.surface_actuators.iter_mut() {
        actuator(w, a);
    }
    for a in m
        .surface_actuators
        .iter()
        .take(m.aero.surfaces.count.min(MAX_SURFACES))
    {
        check(w, "surface_actuators", a.validate());
    }
    gear(w, &mut m.gear);
}

fn geodetic<W: Walker>(w: &mut W, g: &mut Geodetic) {
    real(w, &mut g.latitude_rad);
    real(w, &mut g.longitude_rad);
    real(w, &mut g.altitude_m);
}

fn environment<W: Walker>(w: &mut W, e: &mut Environment) {
    let tag = usize::from(matches!(e.earth, EarthModel::Wgs84(_)));
    if whole(w, "earth", tag, 1) != tag {
        e.earth = if tag == 0 {
            EarthModel::Wgs84(Wgs84::default())
        } else {
            EarthModel::Flat(FlatEarth::default())
        };
    }
    match &mut e.earth {
        EarthModel::Flat(f) => {
            geodetic(w, &mut f.origin);
            let tag = usize::from(matches!(f.gravity, FlatGravity::InverseSquare { .. }));
            if whole(w, "earth.gravity", tag, 1) != tag {
                f.gravity = if tag == 0 {
                    FlatGravity::InverseSquare {
                        g0_mps2: 0.0,
                        radius_m: 0.0,
                    }
                } else {
                    FlatGravity::Constant(0.0)
                };
            }
            match &mut f.gravity {
                FlatGravity::Constant(g) => real(w, g),
                FlatGravity::InverseSquare { g0_mps2, radius_m } => {
                    real(w, g0_mps2);
                    real(w, radius_m);
                }
            }
        }
        EarthModel::Wgs84(g) => {
            for x in [
                &mut g.semi_major_axis_m,
                &mut g.flattening,
                &mut g.rotation_rate_radps,
                &mut g.gm_m3ps2,
                &mut g.j2,
            ] {
                real(w, x);
            }
        }
    }
    let Us1976 {
        temperature_offset_k,
    } = &mut e.atmosphere;
    real(w, temperature_offset_k);
    real(w, &mut e.ground_altitude_m);
}

struct Counter(usize);

impl Walker for Counter {
    fn value(&mut self, v: f64) -> f64 {
        self.0 += 1;
        v
    }
    fn refuse(&mut self, _: &'static str, _: f64) {}
}

struct Writer<'a> {
    out: &'a mut [u8],
    at: usize,
}

impl Walker for Writer<'_> {
    fn value(&mut self, v: f64) -> f64 {
        if let Some(slot) = self.out.get_mut(self.at..self.at + 8) {
            slot.copy_from_slice(&v.to_le_bytes());
        }
        self.at += 8;
        v
    }
    fn refuse(&mut self, _: &'static str, _: f64) {}
}

struct Reader<'a> {
    values: &'a [u8],
    read: usize,
    refused: Option<(&'static str, f64)>,
}

impl Walker for Reader<'_> {
    fn value(&mut self, _: f64) -> f64 {
        let at = self.read * 8;
        self.read += 1;
        match self.values.get(at..at + 8) {
            Some(b) => {
                let mut le = [0; 8];
                le.copy_from_slice(b);
                f64::from_le_bytes(le)
            }
            // Past the end: the length check below refuses the block.
            None => 0.0,
        }
    }
    fn refuse(&mut self, field: &'static str, value: f64) {
        self.refused.get_or_insert((field, value));
    }
}

/// Values of the block of `m` and `e`.
fn values(m: &TiltRotor, e: &Environment) -> usize {
    let mut c = Counter(0);
    model(&mut c, &mut m.clone());
    environment(&mut c, &mut e.clone());
    c.0
}

/// Bytes of the block of `m` and `e`.
pub fn block_bytes(m: &TiltRotor, e: &Environment) -> usize {
    HEADER_BYTES + 8 * values(m, e)
}

/// Writes the block of `m` and `e` into `out`; returns its length.
pub fn write(m: &TiltRotor, e: &Environment, out: &mut [u8]) -> Result<usize, ModelBlockError> {
    let n = values(m, e);
    let needed = HEADER_BYTES + 8 * n;
    let count = u32::try_from(n).map_err(|_| ModelBlockError::BufferTooSmall { needed })?;
    let Some(block) = out.get_mut(..needed) else {
        return Err(ModelBlockError::BufferTooSmall { needed });
    };
    block[..4].copy_from_slice(&MAGIC);
    block[4..8].copy_from_slice(&MODEL_LAYOUT_VERSION.to_le_bytes());
    block[8..12].copy_from_slice(&count.to_le_bytes());
    let mut w = Writer {
        out: &mut block[HEADER_BYTES..],
        at: 0,
    };
    model(&mut w, &mut m.clone());
    environment(&mut w, &mut e.clone());
    Ok(needed)
}

/// A model with every value zero and no rotors, surfaces or wheels: what a block is read
/// into.
fn blank() -> (TiltRotor, Environment) {
    let zero3 = Vector3::zeros();
    let actuator = ActuatorParams {
        time_constant_s: 0.0,
        min: 0.0,
        max: 0.0,
        rate_limit_per_s: 0.0,
    };
    let unit = RotorUnit {
        body: RotorBody {
            mass_kg: 0.0,
            inertia_r_kgm2: Matrix3::zeros(),
            pivot_b_m: zero3,
            pylon_r_m: zero3,
            tilt_axis_b: zero3,
            c_br0: Matrix3::zeros(),
        },
        propeller: Propeller {
            diameter_m: 0.0,
            model: ThrustModel::Constant(ZERO_CONSTANT),
            spin: SpinDirection::Clockwise,
            thrust_offset_gain: 0.0,
            h_force_coefficient: 0.0,
        },
        motor: Motor::new(0.0, 0.0, 0.0),
        tilt: actuator,
    };
    let model = TiltRotor {
        airframe: MassProperties {
            mass_kg: 0.0,
            cg_b_m: zero3,
            inertia_cg_b_kgm2: Matrix3::zeros(),
        },
        aero: AeroParams {
            reference_area_m2: 0.0,
            span_m: 0.0,
            chord_m: 0.0,
            reference_point_b_m: zero3,
            c_d0: 0.0,
            c_d: 0.0,
            c_l_per_rad: 0.0,
            c_l0: 0.0,
            c_s_per_rad: 0.0,
            c_r_per_rad: 0.0,
            c_p: 0.0,
            c_p0: 0.0,
            c_y_per_rad: 0.0,
            c_d90: 0.0,
            c_d_beta90: 0.0,
            c_p90: 0.0,
            alpha_stall_rad: 0.0,
            stall_sharpness_per_rad: 0.0,
            c_lp: 0.0,
            c_lr: 0.0,
            c_mq: 0.0,
            c_np: 0.0,
            c_nr: 0.0,
            surfaces: ControlSurfaces::default(),
        },
        rotors: [unit; MAX_ROTORS],
        rotor_count: 0,
        surface_actuators: [actuator; MAX_SURFACES],
        gear: LandingGear::new(),
    };
    let env = Environment {
        earth: EarthModel::Flat(FlatEarth::default()),
        atmosphere: Us1976::default(),
        ground_altitude_m: 0.0,
    };
    (model, env)
}

/// Reads a block (module header): the model and its environment, or why it was refused.
pub fn read(bytes: &[u8]) -> Result<(TiltRotor, Environment), ModelBlockError> {
    let Some(header) = bytes.get(..HEADER_BYTES) else {
        return Err(ModelBlockError::Truncated {
            needed: HEADER_BYTES,
            present: bytes.len(),
        });
    };
    let word =
        |k: usize| u32::from_le_bytes([header[k], header[k + 1], header[k + 2], header[k + 3]]);
    let magic = [header[0], header[1], header[2], header[3]];
    if magic != MAGIC {
        return Err(ModelBlockError::Magic(magic));
    }
    let version = word(4);
    if version != MODEL_LAYOUT_VERSION {
        return Err(ModelBlockError::Version(version));
    }
    let declared = word(8) as usize;
    let needed = declared
        .checked_mul(8)
        .and_then(|b| b.checked_add(HEADER_BYTES))
        .unwrap_or(usize::MAX);
    let Some(values) = bytes.get(HEADER_BYTES..needed) else {
        return Err(ModelBlockError::Truncated {
            needed,
            present: bytes.len(),
        });
    };
    let (mut m, mut e) = blank();
    let mut r = Reader {
        values,
        read: 0,
        refused: None,
    };
    model(&mut r, &mut m);
    environment(&mut r, &mut e);
    if r.read != declared {
        return Err(ModelBlockError::Length {
            declared,
            read: r.read,
        });
    }
    if let Some((field, value)) = r.refused {
        return Err(ModelBlockError::Invalid { field, value });
    }
    Ok((m, e))
}

/// Values of one evaluation point ([`write_point`]): the packed state, the rotor-speed,
/// tilt and surface commands, and the wind (NED).
pub const POINT_VALUES: usize = STATE_LEN + 2 * MAX_ROTORS + MAX_SURFACES + 3;
/// Bytes of one evaluation point.
pub const POINT_BYTES: usize = 8 * POINT_VALUES;

/// Writes one evaluation point of the model (state `x`, commands, wind `wind_ned_mps`;
/// the landing-gear inputs are not part of it) as [`POINT_VALUES`] f64 LE into `out`.
pub fn write_point(
    x: &StateVector,
    cmd: &Commands,
    wind_ned_mps: &Vector3<f64>,
    out: &mut [u8],
) -> Result<(), ModelBlockError> {
    let Some(out) = out.get_mut(..POINT_BYTES) else {
        return Err(ModelBlockError::BufferTooSmall {
            needed: POINT_BYTES,
        });
    };
    let values = x
        .iter()
        .chain(&cmd.rotor_speed_revps)
        .chain(&cmd.tilt_rad)
        .chain(&cmd.surface_rad)
        .chain(wind_ned_mps.iter());
    for (slot, v) in out.chunks_exact_mut(8).zip(values) {
        slot.copy_from_slice(&v.to_le_bytes());
    }
    Ok(())
}

/// Reads a point written by [`write_point`] (the gear inputs zero), or `None` if `bytes`
/// is shorter than [`POINT_BYTES`].
pub fn read_point(bytes: &[u8]) -> Option<(StateVector, Commands, Vector3<f64>)> {
    let bytes = bytes.get(..POINT_BYTES)?;
    let mut v = [0.0; POINT_VALUES];
    for (x, b) in v.iter_mut().zip(bytes.chunks_exact(8)) {
        let mut le = [0; 8];
        le.copy_from_slice(b);
        *x = f64::from_le_bytes(le);
    }
    let x = StateVector::from_fn(|i, _| v[i]);
    let mut cmd = Commands::default();
    let (speeds, rest) = v[STATE_LEN..].split_at(MAX_ROTORS);
    let (tilts, rest) = rest.split_at(MAX_ROTORS);
    let (surfaces, wind) = rest.split_at(MAX_SURFACES);
    cmd.rotor_speed_revps.copy_from_slice(speeds);
    cmd.tilt_rad.copy_from_slice(tilts);
    cmd.surface_rad.copy_from_slice(surfaces);
    Some((x, cmd, Vector3::new(wind[0], wind[1], wind[2])))
}
