//! Linearization of the assembled tilt-rotor about any state and command (METHODS §2,
//! [S 40–44]): `δẋ = A δx + B δu` by central differences with Richardson extrapolation.
//!
//! Linear state (the minimal coordinates of the aircraft state, [`LIN_STATE_LEN`]):
//! `u, v, w` body velocity relative to the Earth [m/s]; `p, q, r` body rate relative to
//! inertial space [rad/s]; `φ, θ, ψ` Euler angles relative to local NED at the point
//! \[rad\]; `north, east, down` displacement from the point, local NED \[m\]; then the rotor
//! speeds [rev/s], tilt angles \[rad\] and surface positions \[rad\] as in
//! [`crate::tiltrotor`]. Inputs ([`LIN_INPUT_LEN`]): rotor speed commands [rev/s], tilt
//! commands \[rad\], surface commands \[rad\].
//!
//! Rates of the attitude coordinates come from the quaternion rate: `ω_nb = 2 q_nb* ⊗ q̇_nb`
//! (the NED frame at the point is held fixed, so on WGS-84 the transport rate of a moving
//! local frame — below 1e-5 rad/s at aircraft speeds — is not in A), then
//! `φ̇ = p' + tan θ (q' sin φ + r' cos φ)`, `θ̇ = q' cos φ − r' sin φ`,
//! `ψ̇ = (q' sin φ + r' cos φ) / cos θ` with `(p', q', r') = ω_nb`.
//!
//! Step control: each coordinate has a scale `s_i` (1 m/s, 1 rad/s, 1 rad, 1 m, the motor's
//! top speed, 1 rad); the derivative is estimated with `h = 1e-4 s_i` and `h/2` and
//! combined as `(4 D(h/2) − D(h)) / 3`, which cancels the `h²` error term; the difference
//! of the two estimates is returned as an error estimate.
use crate::earth::{dcm_ecef_from_ned, EarthModel};
use crate::flight_condition::Environment;
use crate::quaternion::{EulerAngles, Quaternion};
use crate::tiltrotor::{
    AircraftState, Commands, Faults, TiltRotor, MAX_ROTORS, MAX_SURFACES, SPEED_OFFSET,
    SURFACE_OFFSET, TILT_OFFSET,
};
use libm::{cos, sin, tan};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Length of the linear state.
pub const LIN_STATE_LEN: usize = 12 + 2 * MAX_ROTORS + MAX_SURFACES;
/// Length of the linear input.
pub const LIN_INPUT_LEN: usize = 2 * MAX_ROTORS + MAX_SURFACES;

/// A linear state vector.
pub type LinState = SVector<f64, LIN_STATE_LEN>;
/// A linear input vector.
pub type LinInput = SVector<f64, LIN_INPUT_LEN>;
/// The state matrix A.
pub type MatrixA = SMatrix<f64, LIN_STATE_LEN, LIN_STATE_LEN>;
/// The input matrix B.
pub type MatrixB = SMatrix<f64, LIN_STATE_LEN, LIN_INPUT_LEN>;

/// The point linearized about, with the frames it fixes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatingPoint {
    /// The aircraft state.
    pub state: AircraftState,
    /// The commands.
    pub commands: Commands,
    /// Failures in force.
    pub faults: Faults,
    /// Wind, NED [m/s].
    pub wind_ned_mps: Vector3<f64>,
}

/// The Jacobians and their error estimates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearization {
    /// `∂ẋ/∂x`.
    pub a: MatrixA,
    /// `∂ẋ/∂u`.
    pub b: MatrixB,
    /// Largest |difference| between the `h` and `h/2` estimates in A.
    pub a_error: f64,
    /// Largest |difference| between the `h` and `h/2` estimates in B.
    pub b_error: f64,
    /// `ẋ` at the point (zero at a trim).
    pub x_dot: LinState,
}

/// The linear coordinates about a point: the local NED frame `C_en` and the point's
/// Earth-frame position, which the Euler angles and displacements are measured in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    c_en: Matrix3<f64>,
    q_en: Quaternion,
    pos0_e: Vector3<f64>,
}

impl Frame {
    /// The coordinates about the state `s`.
    pub fn at(env: &Environment, s: &AircraftState) -> Self {
        let g = env.earth.geodetic(&s.body.pos_e_m);
        let c_en = match env.earth {
            EarthModel::Flat(_) => Matrix3::identity(),
            EarthModel::Wgs84(_) => dcm_ecef_from_ned(g.latitude_rad, g.longitude_rad),
        };
        Self {
            c_en,
            q_en: env.earth.q_en(&g),
            pos0_e: s.body.pos_e_m,
        }
    }

    /// Linear coordinates of a full state.
    pub fn to_lin(&self, s: &AircraftState) -> LinState {
        let mut x = LinState::zeros();
        let q_nb = self.q_en.conjugate().mul(&s.body.q_eb);
        let e = q_nb.to_euler();
        let d = self.c_en.transpose() * (s.body.pos_e_m - self.pos0_e);
        let vals = [
            s.body.v_b_mps.x,
            s.body.v_b_mps.y,
            s.body.v_b_mps.z,
            s.body.omega_b_radps.x,
            s.body.omega_b_radps.y,
            s.body.omega_b_radps.z,
            e.roll_rad,
            e.pitch_rad,
            e.yaw_rad,
            d.x,
            d.y,
            d.z,
        ];
        for (i, v) in vals.iter().enumerate() {
            x[i] = *v;
        }
        for i in 0..MAX_ROTORS {
            x[12 + i] = s.rotor_speed_revps[i];
            x[12 + MAX_ROTORS + i] = s.tilt_rad[i];
        }
        for j in 0..MAX_SURFACES {
            x[12 + 2 * MAX_ROTORS + j] = s.surface_rad[j];
        }
        x
    }

    /// The full state of linear coordinates.
    pub fn from_lin(&self, x: &LinState) -> AircraftState {
        let mut s = AircraftState::default();
        s.body.v_b_mps = Vector3::new(x[0], x[1], x[2]);
        s.body.omega_b_radps = Vector3::new(x[3], x[4], x[5]);
        let q_nb = Quaternion::from_euler(&EulerAngles {
            roll_rad: x[6],
            pitch_rad: x[7],
            yaw_rad: x[8],
        });
        s.body.q_eb = self.q_en.mul(&q_nb);
        s.body.pos_e_m = self.pos0_e + self.c_en * Vector3::new(x[9], x[10], x[11]);
        for i in 0..MAX_ROTORS {
            s.rotor_speed_revps[i] = x[12 + i];
            s.tilt_rad[i] = x[12 + MAX_ROTORS + i];
        }
        for j in 0..MAX_SURFACES {
            s.surface_rad[j] = x[12 + 2 * MAX_ROTORS + j];
        }
        s
    }
}

/// The commands of a linear input vector (gear inputs from `base`).
pub fn commands_of(u: &LinInput, base: &Commands) -> Commands {
    let mut c = *base;
    for i in 0..MAX_ROTORS {
        c.rotor_speed_revps[i] = u[i];
        c.tilt_rad[i] = u[MAX_ROTORS + i];
    }
    for j in 0..MAX_SURFACES {
        c.surface_rad[j] = u[2 * MAX_ROTORS + j];
    }
    c
}

/// The linear input vector of commands.
pub fn input_of(c: &Commands) -> LinInput {
    let mut u = LinInput::zeros();
    for i in 0..MAX_ROTORS {
        u[i] = c.rotor_speed_revps[i];
        u[MAX_ROTORS + i] = c.tilt_rad[i];
    }
    for j in 0..MAX_SURFACES {
        u[2 * MAX_ROTORS + j] = c.surface_rad[j];
    }
    u
}

/// `ẋ` of the linear coordinates at `(x, u)`.
fn lin_rate(
    ac: &TiltRotor,
    env: &Environment,
    frame: &Frame,
    op: &OperatingPoint,
    x: &LinState,
    u: &LinInput,
) -> LinState {
    let s = frame.from_lin(x);
    let c = commands_of(u, &op.commands);
    let (dx, _) = ac.derivative(env, &s.to_vector(), &c, &op.faults, &op.wind_ned_mps);
    let mut r = LinState::zeros();
    for i in 0..3 {
        r[i] = dx[7 + i];
        r[3 + i] = dx[10 + i];
    }
    // Attitude: ω_nb = 2 q_nb* ⊗ q̇_nb with q̇_nb = q_ne q̇_eb.
    let q_nb = frame.q_en.conjugate().mul(&s.body.q_eb);
    let q_dot_eb = Quaternion::new(dx[3], dx[4], dx[5], dx[6]);
    let q_dot_nb = frame.q_en.conjugate().mul(&q_dot_eb);
    let w = q_nb.conjugate().mul(&q_dot_nb);
    let (p, q, rr) = (2.0 * w.x, 2.0 * w.y, 2.0 * w.z);
    let (phi, theta) = (x[6], x[7]);
    let (sp, cp) = (sin(phi), cos(phi));
    let ct = cos(theta);
    let ct = if ct.abs() < 1e-9 {
        1e-9f64.copysign(ct)
    } else {
        ct
    };
    r[6] = p + tan(theta) * (q * sp + rr * cp);
    r[7] = q * cp - rr * sp;
    r[8] = (q * sp + rr * cp) / ct;
    let d_ned = frame.c_en.transpose() * Vector3::new(dx[0], dx[1], dx[2]);
    r[9] = d_ned.x;
    r[10] = d_ned.y;
    r[11] = d_ned.z;
    for i in 0..MAX_ROTORS {
        r[12 + i] = dx[SPEED_OFFSET + i];
        r[12 + MAX_ROTORS + i] = dx[TILT_OFFSET + i];
    }
    for j in 0..MAX_SURFACES {
        r[12 + 2 * MAX_ROTORS + j] = dx[SURFACE_OFFSET + j];
    }
    r
}

/// `ẋ` of the linear coordinates at `(x, u)` about `op` in `frame` (the function
/// [`linearize`] differentiates; e.g. for checking its step control).
pub fn rate(
    ac: &TiltRotor,
    env: &Environment,
    frame: &Frame,
    op: &OperatingPoint,
    x: &LinState,
    u: &LinInput,
) -> LinState {
    lin_rate(ac, env, frame, op, x, u)
}

/// The scale of each linear state coordinate (sets the difference step).
pub fn state_scale(ac: &TiltRotor, i: usize) -> f64 {
    if (12..12 + MAX_ROTORS).contains(&i) {
        ac.rotors[i - 12].motor.max_speed_revps.abs().max(1.0)
    } else {
        1.0
    }
}

/// The scale of each input coordinate (sets the difference step).
pub fn input_scale(ac: &TiltRotor, i: usize) -> f64 {
    if i < MAX_ROTORS {
        ac.rotors[i].motor.max_speed_revps.abs().max(1.0)
    } else {
        1.0
    }
}

/// Linearizes about an operating point.
pub fn linearize(ac: &TiltRotor, env: &Environment, op: &OperatingPoint) -> Linearization {
    let frame = Frame::at(env, &op.state);
    let x0 = frame.to_lin(&op.state);
    let u0 = input_of(&op.commands);
    let f = |x: &LinState, u: &LinInput| lin_rate(ac, env, &frame, op, x, u);
    let mut a = MatrixA::zeros();
    let mut b = MatrixB::zeros();
    let (mut a_err, mut b_err) = (0.0f64, 0.0f64);
    let rich = |df_h: LinState, df_h2: LinState| -> (LinState, f64) {
        ((df_h2 * 4.0 - df_h) / 3.0, (df_h2 - df_h).amax())
    };
    for i in 0..LIN_STATE_LEN {
        let h = 1e-4 * state_scale(ac, i);
        let d = |h: f64| {
            let (mut xp, mut xm) = (x0, x0);
            xp[i] += h;
            xm[i] -= h;
            (f(&xp, &u0) - f(&xm, &u0)) / (2.0 * h)
        };
        let (col, err) = rich(d(h), d(0.5 * h));
        a.set_column(i, &col);
        a_err = a_err.max(err);
    }
    for i in 0..LIN_INPUT_LEN {
        let h = 1e-4 * input_scale(ac, i);
        let d = |h: f64| {
            let (mut up, mut um) = (u0, u0);
            up[i] += h;
            um[i] -= h;
            (f(&x0, &up) - f(&x0, &um)) / (2.0 * h)
        };
        let (col, err) = rich(d(h), d(0.5 * h));
        b.set_column(i, &col);
        b_err = b_err.max(err);
    }
    Linearization {
        a,
        b,
        a_error: a_err,
        b_error: b_err,
        x_dot: f(&x0, &u0),
    }
}

/// Names and units of the first nine linear state coordinates: body velocity, body
/// rates, Euler angles.
pub const RIGID_BODY_STATE_NAMES: [(&str, &str); 9] = [
    ("u", "m/s"),
    ("v", "m/s"),
    ("w", "m/s"),
    ("p", "rad/s"),
    ("q", "rad/s"),
    ("r", "rad/s"),
    ("phi", "rad"),
    ("theta", "rad"),
    ("psi", "rad"),
];

/// Name and unit of each linear state coordinate.
pub fn state_name(i: usize) -> (&'static str, usize, &'static str) {
    const POSITION: [(&str, &str); 3] = [("north", "m"), ("east", "m"), ("down", "m")];
    if i < 9 {
        let (n, u) = RIGID_BODY_STATE_NAMES[i];
        (n, usize::MAX, u)
    } else if i < 12 {
        (POSITION[i - 9].0, usize::MAX, POSITION[i - 9].1)
    } else if i < 12 + MAX_ROTORS {
        ("rotor_speed", i - 12, "rev/s")
    } else if i < 12 + 2 * MAX_ROTORS {
        ("tilt", i - 12 - MAX_ROTORS, "rad")
    } else {
        ("surface", i - 12 - 2 * MAX_ROTORS, "rad")
    }
}

/// Name, index and unit of each input coordinate.
pub fn input_name(i: usize) -> (&'static str, usize, &'static str) {
    if i < MAX_ROTORS {
        ("rotor_speed_cmd", i, "rev/s")
    } else if i < 2 * MAX_ROTORS {
        ("tilt_cmd", i - MAX_ROTORS, "rad")
    } else {
        ("surface_cmd", i - 2 * MAX_ROTORS, "rad")
    }
}
