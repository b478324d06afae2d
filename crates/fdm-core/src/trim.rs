//! Trim of the assembled tilt-rotor (METHODS §2): find the values of chosen unknowns that
//! make the aircraft's accelerations vanish at a flight condition.
//!
//! Flight condition: airspeed `V`, climb rate `ḣ` (so the Earth-relative velocity is
//! `v_n = (√(V² − ḣ²), 0, −ḣ)`, track north, still air), turn rate `ψ̇` (body rates
//! `ω_eb = C_bn (0, 0, ψ̇)`), a prescribed NED acceleration `a_n` (vertical take-off with
//! acceleration), altitude, and optionally a sideslip target. Unknowns: any of pitch,
//! roll, yaw, rotor speeds and tilts (each rotor alone, or a group moved together), and
//! surfaces. Everything not unknown keeps its value from the base point; actuator and
//! motor commands equal their states (steady state).
//!
//! Residual `S` (dimensionless): `(v̇_b − C_bn a_n) / g` (3), `ω̇ · t_ref` with
//! `t_ref = 1 s` (3), and `β − β_target` when sideslip is a condition — or the subset the
//! problem selects. Newton–Raphson with a central-difference Jacobian
//! `Δq = −J⁺ S` [S 47–48]; `J⁺` is the Moore–Penrose pseudo-inverse, evaluated as
//! `Jᵀ (J Jᵀ + λ1)⁻¹` (more unknowns than residuals, the minimum-norm step) or
//! `(Jᵀ J + λ1)⁻¹ Jᵀ` (fewer), with a tiny λ for rank deficiency; each step is clamped to
//! the bounds (a variable at a bound whose step points outward is frozen for that
//! iteration and the step recomputed without it) and halved until `‖S‖` decreases. After
//! convergence, when the problem has more unknowns than residuals and asks for it, the
//! peak rotor speed is lowered inside the solution set (min ‖n‖∞ of [S 49–50]): a
//! projected-gradient step on the smooth peak `(Σ xᵢᵖ)^(1/p)` in the null space of `J`,
//! followed by Newton corrections, until the peak stops falling. Each speed counts
//! relative to its unknown's upper bound, `xᵢ = nᵢ / n_max,ᵢ` (the motor's maximum when
//! bounded by [`Problem::add_with_limits`]): rotors with different motors are compared by
//! the share of their range they use, the same as min ‖n‖∞ for identical rotors.
//!
//! Diagnostics: [`Problem::residual_at`] and [`Problem::jacobian_at`] give the residual
//! and the Jacobian at any values of the unknowns, e.g. to name the residuals no unknown
//! affects after a [`Status::SingularJacobian`] or [`Status::NoProgress`].
//!
//! Everything is fixed-size and allocation-free; the outcome is a status with the best
//! point found, never a panic.
use crate::earth::EarthModel;
use crate::flight_condition::Environment;
use crate::quaternion::{EulerAngles, Quaternion};
use crate::tiltrotor::{AircraftState, Commands, Faults, TiltRotor, MAX_ROTORS, MAX_SURFACES};
use libm::{pow, sqrt};
use nalgebra::{SMatrix, SVector, Vector3};

/// Most unknowns in one trim problem.
pub const MAX_UNKNOWNS: usize = 2 * MAX_ROTORS + MAX_SURFACES + 3;
/// Most residuals in one trim problem.
pub const MAX_RESIDUALS: usize = 7;

/// One unknown of a trim problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unknown {
    /// Pitch angle θ \[rad\].
    Pitch,
    /// Roll angle φ \[rad\].
    Roll,
    /// Yaw angle ψ relative to the track \[rad\] (sets sideslip).
    Yaw,
    /// Speed of the rotors in the bit mask (bit i = rotor i), moved together [rev/s].
    RotorSpeed(u16),
    /// Tilt of the rotors in the bit mask, moved together \[rad\].
    Tilt(u16),
    /// Deflection of one surface \[rad\].
    Surface(usize),
    /// Deflection of the surfaces in the bit mask (bit j = surface j), moved together
    /// \[rad\] (e.g. both ruddervators of a V-tail as a pitch control).
    Surfaces(u16),
}

/// Which equations must balance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ResidualSet {
    /// Bit i selects residual i of: u̇, v̇, ẇ, ṗ, q̇, ṙ, sideslip.
    pub mask: u8,
}

impl ResidualSet {
    /// All six accelerations.
    pub const ALL: Self = Self { mask: 0b0011_1111 };
    /// Longitudinal only: u̇, ẇ, q̇ (symmetric flight of a symmetric vehicle, [S 45]).
    pub const LONGITUDINAL: Self = Self { mask: 0b0001_0101 };
    /// Vertical take-off: ẇ, ṗ, q̇, ṙ ([S 49]).
    pub const VERTICAL: Self = Self { mask: 0b0011_1100 };

    /// This set plus the sideslip condition.
    pub const fn with_sideslip(self) -> Self {
        Self {
            mask: self.mask | 0b0100_0000,
        }
    }

    fn count(&self) -> usize {
        (self.mask & 0x7f).count_ones() as usize
    }
}

/// The flight condition to trim at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Condition {
    /// True airspeed [m/s] (still air).
    pub airspeed_mps: f64,
    /// Climb rate [m/s] (positive up); |ḣ| ≤ V.
    pub climb_rate_mps: f64,
    /// Turn rate about local down [rad/s].
    pub turn_rate_radps: f64,
    /// Prescribed acceleration, NED [m/s²] (e.g. vertical take-off: `(0, 0, −a)`).
    pub accel_ned_mps2: Vector3<f64>,
    /// Altitude \[m\].
    pub altitude_m: f64,
    /// Sideslip target \[rad\] (used when the residual set includes sideslip).
    pub sideslip_rad: f64,
}

impl Default for Condition {
    fn default() -> Self {
        Self {
            airspeed_mps: 0.0,
            climb_rate_mps: 0.0,
            turn_rate_radps: 0.0,
            accel_ned_mps2: Vector3::zeros(),
            altitude_m: 0.0,
            sideslip_rad: 0.0,
        }
    }
}

/// Solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Convergence: `‖S‖₂ ≤ tolerance`.
    pub tolerance: f64,
    /// Most Newton iterations (each costs `2 k + 1` evaluations for k unknowns).
    pub max_iterations: usize,
    /// Lower the peak rotor speed among redundant solutions.
    pub minimize_peak_speed: bool,
    /// Exponent p of the smooth peak `(Σ xᵢᵖ)^(1/p)` (xᵢ: speed over its upper bound).
    pub peak_exponent: f64,
    /// Most projected-gradient rounds of the peak-speed minimization.
    pub max_peak_rounds: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_iterations: 60,
            minimize_peak_speed: true,
            peak_exponent: 24.0,
            max_peak_rounds: 200,
        }
    }
}

/// A trim problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Problem {
    /// The condition.
    pub condition: Condition,
    /// The unknowns (first `unknown_count` used).
    pub unknowns: [Unknown; MAX_UNKNOWNS],
    /// Number of unknowns.
    pub unknown_count: usize,
    /// Initial values of the unknowns.
    pub initial: [f64; MAX_UNKNOWNS],
    /// Lower bounds of the unknowns.
    pub lower: [f64; MAX_UNKNOWNS],
    /// Upper bounds of the unknowns.
    pub upper: [f64; MAX_UNKNOWNS],
    /// Residuals to balance.
    pub residuals: ResidualSet,
    /// The base point: values of everything that is not an unknown (rotor speeds, tilts,
    /// surfaces; attitude angles).
    pub base: AircraftState,
    /// Base attitude (roll, pitch, yaw) used where not unknown.
    pub base_attitude: EulerAngles,
    /// Failures (a failed rotor is held at its base speed and should not be an unknown).
    pub faults: Faults,
    /// Solver settings.
    pub settings: Settings,
}

/// Why the solver stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// `‖S‖ ≤ tolerance`.
    Converged,
    /// The Jacobian has no usable column (unknowns do not affect the residuals).
    SingularJacobian,
    /// No step reduced the residual; bounds may be limiting (see `active`).
    NoProgress,
    /// The iteration budget ran out.
    MaxIterations,
    /// The problem is malformed (no unknowns, too many, bad bounds, non-finite values).
    InvalidProblem,
}

/// The outcome of a trim.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrimResult {
    /// Why the solver stopped.
    pub status: Status,
    /// The unknowns at the best point found.
    pub values: [f64; MAX_UNKNOWNS],
    /// Whether each unknown ended on a bound.
    pub active: [bool; MAX_UNKNOWNS],
    /// The trimmed (or best) state.
    pub state: AircraftState,
    /// The matching commands (equal to the actuator states).
    pub commands: Commands,
    /// The residual vector (first `residual_count` entries).
    pub residual: [f64; MAX_RESIDUALS],
    /// Number of residuals.
    pub residual_count: usize,
    /// `‖S‖₂`.
    pub residual_norm: f64,
    /// Newton iterations used.
    pub iterations: usize,
    /// Derivative evaluations used.
    pub evaluations: usize,
}

type Vars = SVector<f64, MAX_UNKNOWNS>;
/// A residual vector (the first [`Problem::residual_count`] entries are used).
pub type Res = SVector<f64, MAX_RESIDUALS>;
/// A Jacobian of the residuals with respect to the unknowns.
pub type Jac = SMatrix<f64, MAX_RESIDUALS, MAX_UNKNOWNS>;

impl Problem {
    /// A problem at `condition` from a base point, with no unknowns yet.
    pub fn new(condition: Condition, base: AircraftState, base_attitude: EulerAngles) -> Self {
        Self {
            condition,
            unknowns: [Unknown::Pitch; MAX_UNKNOWNS],
            unknown_count: 0,
            initial: [0.0; MAX_UNKNOWNS],
            lower: [0.0; MAX_UNKNOWNS],
            upper: [0.0; MAX_UNKNOWNS],
            residuals: ResidualSet::ALL,
            base,
            base_attitude,
            faults: Faults::default(),
            settings: Settings::default(),
        }
    }

    /// Adds an unknown with its initial value and bounds; false if full.
    pub fn add(&mut self, u: Unknown, initial: f64, lower: f64, upper: f64) -> bool {
        if self.unknown_count >= MAX_UNKNOWNS {
            return false;
        }
        let k = self.unknown_count;
        self.unknowns[k] = u;
        self.initial[k] = initial;
        self.lower[k] = lower;
        self.upper[k] = upper;
        self.unknown_count += 1;
        true
    }

    /// Adds an unknown bounded by the aircraft's own limits (motor speed range, tilt and
    /// surface actuator limits; ±90° pitch, ±80° roll, ±180° yaw).
    pub fn add_with_limits(&mut self, ac: &TiltRotor, u: Unknown, initial: f64) -> bool {
        let (lo, hi) = match u {
            Unknown::Pitch => (-1.5, 1.5),
            Unknown::Roll => (-1.4, 1.4),
            Unknown::Yaw => (-core::f64::consts::PI, core::f64::consts::PI),
            Unknown::RotorSpeed(mask) => mask_range(mask, ac.rotors_used(), |i| {
                (
                    ac.rotors[i].motor.min_speed_revps,
                    ac.rotors[i].motor.max_speed_revps,
                )
            }),
            Unknown::Tilt(mask) => mask_range(mask, ac.rotors_used(), |i| {
                (ac.rotors[i].tilt.min, ac.rotors[i].tilt.max)
            }),
            Unknown::Surface(j) if j < MAX_SURFACES => {
                (ac.surface_actuators[j].min, ac.surface_actuators[j].max)
            }
            Unknown::Surface(_) => (0.0, 0.0),
            Unknown::Surfaces(mask) => mask_range(mask, ac.surface_count(), |j| {
                (ac.surface_actuators[j].min, ac.surface_actuators[j].max)
            }),
        };
        self.add(u, initial.clamp(lo.min(hi), hi.max(lo)), lo, hi)
    }

    /// The state and commands for values of the unknowns.
    pub fn point(&self, env: &Environment, values: &[f64]) -> (AircraftState, Commands) {
        let mut s = self.base;
        let mut e = self.base_attitude;
        for (k, u) in self.unknowns[..self.unknown_count].iter().enumerate() {
            let v = values[k];
            match *u {
                Unknown::Pitch => e.pitch_rad = v,
                Unknown::Roll => e.roll_rad = v,
                Unknown::Yaw => e.yaw_rad = v,
                Unknown::RotorSpeed(mask) => each(mask, |i| s.rotor_speed_revps[i] = v),
                Unknown::Tilt(mask) => each(mask, |i| s.tilt_rad[i] = v),
                Unknown::Surface(j) => {
                    if j < MAX_SURFACES {
                        s.surface_rad[j] = v
                    }
                }
                Unknown::Surfaces(mask) => {
                    for j in 0..MAX_SURFACES {
                        if mask & (1 << j) != 0 {
                            s.surface_rad[j] = v;
                        }
                    }
                }
            }
        }
        let c = &self.condition;
        let climb = c
            .climb_rate_mps
            .clamp(-c.airspeed_mps.abs(), c.airspeed_mps.abs());
        let horizontal = sqrt((c.airspeed_mps * c.airspeed_mps - climb * climb).max(0.0));
        let v_n = Vector3::new(horizontal, 0.0, -climb);
        let q_nb = Quaternion::from_euler(&e);
        let geodetic = match env.earth {
            EarthModel::Flat(f) => crate::earth::Geodetic {
                altitude_m: c.altitude_m,
                ..f.origin
            },
            EarthModel::Wgs84(_) => crate::earth::Geodetic {
                latitude_rad: 0.0,
                longitude_rad: 0.0,
                altitude_m: c.altitude_m,
            },
        };
        let q_en = env.earth.q_en(&geodetic);
        s.body.q_eb = q_en.mul(&q_nb);
        s.body.pos_e_m = env.earth.position_e(&geodetic);
        s.body.v_b_mps = q_nb.inverse_rotate(&v_n);
        let omega_eb = q_nb.inverse_rotate(&Vector3::new(0.0, 0.0, c.turn_rate_radps));
        s.body.omega_b_radps = omega_eb + s.body.q_eb.inverse_rotate(&env.earth.omega_ie_e());
        let cmd = Commands {
            rotor_speed_revps: s.rotor_speed_revps,
            tilt_rad: s.tilt_rad,
            surface_rad: s.surface_rad,
            ..Default::default()
        };
        (s, cmd)
    }

    /// The residual vector at values of the unknowns.
    fn residual(&self, ac: &TiltRotor, env: &Environment, values: &[f64]) -> Res {
        let (s, cmd) = self.point(env, values);
        let (dx, out) = ac.derivative(env, &s.to_vector(), &cmd, &self.faults, &Vector3::zeros());
        let g = out.flight.gravitation_b_mps2.norm().max(1e-6);
        let a_b = out
            .flight
            .q_nb
            .inverse_rotate(&self.condition.accel_ned_mps2);
        let full = [
            (dx[7] - a_b.x) / g,
            (dx[8] - a_b.y) / g,
            (dx[9] - a_b.z) / g,
            dx[10],
            dx[11],
            dx[12],
            out.flight.beta_rad - self.condition.sideslip_rad,
        ];
        let mut r = Res::zeros();
        let mut k = 0;
        for (i, v) in full.iter().enumerate() {
            if self.residuals.mask & (1 << i) != 0 {
                r[k] = if v.is_finite() { *v } else { 1e6 };
                k += 1;
            }
        }
        r
    }

    /// The residual vector at values of the unknowns (the first [`ResidualSet`] count
    /// entries are used; a non-finite residual is reported as 10⁶).
    pub fn residual_at(&self, ac: &TiltRotor, env: &Environment, values: &[f64]) -> Res {
        let mut q = Vars::zeros();
        for (i, v) in values.iter().take(MAX_UNKNOWNS).enumerate() {
            q[i] = *v;
        }
        self.residual(ac, env, q.as_slice())
    }

    /// The central-difference Jacobian of the residuals at values of the unknowns
    /// (one-sided at a bound; columns of unknowns without range are zero).
    pub fn jacobian_at(&self, ac: &TiltRotor, env: &Environment, values: &[f64]) -> Jac {
        let mut q = Vars::zeros();
        for (i, v) in values.iter().take(MAX_UNKNOWNS).enumerate() {
            q[i] = *v;
        }
        let k = self.unknown_count.min(MAX_UNKNOWNS);
        let m = self.residuals.count().min(MAX_RESIDUALS);
        self.jacobian(ac, env, &q, k, m).0
    }

    /// Number of residuals the problem balances.
    pub fn residual_count(&self) -> usize {
        self.residuals.count().min(MAX_RESIDUALS)
    }

    fn valid(&self) -> bool {
        let k = self.unknown_count;
        k > 0
            && k <= MAX_UNKNOWNS
            && self.residuals.count() > 0
            && (0..k).all(|i| {
                self.lower[i].is_finite()
                    && self.upper[i].is_finite()
                    && self.lower[i] <= self.upper[i]
                    && self.initial[i].is_finite()
            })
            && self.condition.airspeed_mps.is_finite()
            && self.condition.climb_rate_mps.is_finite()
            && self.condition.turn_rate_radps.is_finite()
            && self.condition.altitude_m.is_finite()
            && self.condition.accel_ned_mps2.iter().all(|v| v.is_finite())
    }

    /// Solves the problem.
    pub fn solve(&self, ac: &TiltRotor, env: &Environment) -> TrimResult {
        let k = self.unknown_count.min(MAX_UNKNOWNS);
        let m = self.residuals.count().min(MAX_RESIDUALS);
        let mut q = Vars::zeros();
        for i in 0..k {
            q[i] = self.initial[i].clamp(self.lower[i].min(self.upper[i]), self.upper[i]);
        }
        let mut evals = 0usize;
        if !self.valid() {
            return self.result(ac, env, &q, Status::InvalidProblem, 0, 0);
        }
        let set = &self.settings;
        let mut status = Status::MaxIterations;
        let mut iterations = 0;
        let mut s = self.residual(ac, env, q.as_slice());
        evals += 1;
        // Newton phase.
        while iterations < set.max_iterations {
            if s.norm() <= set.tolerance {
                status = Status::Converged;
                break;
            }
            iterations += 1;
            let (j, free, n_eval) = self.jacobian(ac, env, &q, k, m);
            evals += n_eval;
            if free.iter().take(k).all(|f| !f) || j.iter().all(|v| *v == 0.0) {
                status = Status::SingularJacobian;
                break;
            }
            let step = self.bounded_step(&j, &s, &q, free, k, m);
            match self.line_search(ac, env, &q, &step, &s, k, &mut evals) {
                Some((q1, s1)) => {
                    q = q1;
                    s = s1;
                }
                None => {
                    status = Status::NoProgress;
                    break;
                }
            }
        }
        if status == Status::MaxIterations && s.norm() <= set.tolerance {
            status = Status::Converged;
        }
        if status == Status::Converged && set.minimize_peak_speed && k > m {
            let (q1, s1, extra_iter) = self.lower_peak_speed(ac, env, &q, &s, k, m, &mut evals);
            q = q1;
            s = s1;
            iterations += extra_iter;
            if s.norm() > set.tolerance {
                status = Status::NoProgress;
            }
        }
        self.result(ac, env, &q, status, iterations, evals)
    }

    fn result(
        &self,
        ac: &TiltRotor,
        env: &Environment,
        q: &Vars,
        status: Status,
        iterations: usize,
        evaluations: usize,
    ) -> TrimResult {
        let k = self.unknown_count.min(MAX_UNKNOWNS);
        let s = self.residual(ac, env, q.as_slice());
        let (state, commands) = self.point(env, q.as_slice());
        let mut values = [0.0; MAX_UNKNOWNS];
        let mut active = [false; MAX_UNKNOWNS];
        for i in 0..k {
            values[i] = q[i];
            let span = (self.upper[i] - self.lower[i]).abs().max(1e-12);
            active[i] = (q[i] - self.lower[i]).abs() <= 1e-9 * span
                || (self.upper[i] - q[i]).abs() <= 1e-9 * span;
        }
        let m = self.residuals.count().min(MAX_RESIDUALS);
        let mut residual = [0.0; MAX_RESIDUALS];
        residual[..m].copy_from_slice(&s.as_slice()[..m]);
        TrimResult {
            status,
            values,
            active,
            state,
            commands,
            residual,
            residual_count: m,
            residual_norm: s.norm(),
            iterations,
            evaluations: evaluations + 1,
        }
    }

    /// Central-difference Jacobian; one-sided at a bound. Returns the free-variable mask.
    fn jacobian(
        &self,
        ac: &TiltRotor,
        env: &Environment,
        q: &Vars,
        k: usize,
        m: usize,
    ) -> (Jac, [bool; MAX_UNKNOWNS], usize) {
        let mut j = Jac::zeros();
        let mut free = [false; MAX_UNKNOWNS];
        let mut n = 0;
        for i in 0..k {
            let span = self.upper[i] - self.lower[i];
            if span <= 0.0 {
                continue;
            }
            free[i] = true;
            let h = 1e-6 * q[i].abs().max(1.0).min(span.max(1e-9));
            let (mut hi, mut lo) = (*q, *q);
            hi[i] = (q[i] + h).min(self.upper[i]);
            lo[i] = (q[i] - h).max(self.lower[i]);
            let d = hi[i] - lo[i];
            if d <= 0.0 {
                free[i] = false;
                continue;
            }
            let col =
                (self.residual(ac, env, hi.as_slice()) - self.residual(ac, env, lo.as_slice())) / d;
            n += 2;
            for r in 0..m {
                j[(r, i)] = col[r];
            }
        }
        (j, free, n)
    }

    /// The Newton step over the free unknowns, with every unknown that sits on a bound
    /// and whose step points outward frozen (removed from the step) and the step
    /// recomputed, so that the other unknowns still take up the residual.
    fn bounded_step(
        &self,
        j: &Jac,
        s: &Res,
        q: &Vars,
        mut free: [bool; MAX_UNKNOWNS],
        k: usize,
        m: usize,
    ) -> Vars {
        let mut step = newton_step(j, s, &free, k, m);
        for _ in 0..k {
            let mut frozen = false;
            for i in 0..k {
                let outward = (q[i] <= self.lower[i] && step[i] < 0.0)
                    || (q[i] >= self.upper[i] && step[i] > 0.0);
                if free[i] && outward {
                    free[i] = false;
                    frozen = true;
                }
            }
            if !frozen {
                break;
            }
            step = newton_step(j, s, &free, k, m);
        }
        for i in 0..k {
            if !free[i] {
                step[i] = 0.0;
            }
        }
        step
    }

    /// Backtracking along `step` (clamped to the bounds) until ‖S‖ decreases.
    #[allow(clippy::too_many_arguments)]
    fn line_search(
        &self,
        ac: &TiltRotor,
        env: &Environment,
        q: &Vars,
        step: &Vars,
        s: &Res,
        k: usize,
        evals: &mut usize,
    ) -> Option<(Vars, Res)> {
        let s0 = s.norm();
        let mut t = 1.0;
        for _ in 0..30 {
            let mut q1 = *q;
            for i in 0..k {
                q1[i] = (q[i] + t * step[i]).clamp(self.lower[i], self.upper[i]);
            }
            let s1 = self.residual(ac, env, q1.as_slice());
            *evals += 1;
            if s1.norm() < s0 * (1.0 - 1e-4 * t) || (s1.norm() <= self.settings.tolerance) {
                return Some((q1, s1));
            }
            t *= 0.5;
        }
        None
    }

    /// Index set of rotor-speed unknowns (for the peak objective).
    fn is_speed(&self, i: usize) -> bool {
        matches!(self.unknowns[i], Unknown::RotorSpeed(_))
    }

    /// Lowers the smooth peak rotor speed in the null space of the Jacobian.
    #[allow(clippy::too_many_arguments)]
    fn lower_peak_speed(
        &self,
        ac: &TiltRotor,
        env: &Environment,
        q0: &Vars,
        s0: &Res,
        k: usize,
        m: usize,
        evals: &mut usize,
    ) -> (Vars, Res, usize) {
        let p = self.settings.peak_exponent.max(2.0);
        let mut q = *q0;
        let mut rounds = 0;
        // Each speed relative to its upper bound (the motor's maximum speed when bounded
        // by the aircraft's limits), so that rotors with different motors are compared by
        // the fraction of their range they use.
        let unit = |i: usize| self.upper[i].abs().max(self.lower[i].abs()).max(1e-9);
        let peak = |q: &Vars| -> f64 {
            (0..k)
                .filter(|&i| self.is_speed(i))
                .map(|i| q[i].abs() / unit(i))
                .fold(0.0, f64::max)
        };
        let peak_abs = |q: &Vars| -> f64 {
            (0..k)
                .filter(|&i| self.is_speed(i))
                .map(|i| q[i].abs())
                .fold(0.0, f64::max)
        };
        if !(0..k).any(|i| self.is_speed(i)) {
            return (q, *s0, 0);
        }
        let mut best = (q, *s0, peak(&q));
        let mut gain = 0.05;
        while rounds < self.settings.max_peak_rounds {
            rounds += 1;
            let (j, mut free, n_eval) = self.jacobian(ac, env, &q, k, m);
            *evals += n_eval;
            // Gradient of (Σ (xᵢ/x_peak)^p)^(1/p) with xᵢ = nᵢ / n_unit,ᵢ.
            let np = peak(&q).max(1e-9);
            let mut grad = Vars::zeros();
            let mut sum = 0.0;
            for i in 0..k {
                if self.is_speed(i) {
                    sum += pow(q[i].abs() / unit(i) / np, p);
                }
            }
            for i in 0..k {
                if self.is_speed(i) {
                    grad[i] =
                        pow(sum, 1.0 / p - 1.0) * pow(q[i].abs() / unit(i) / np, p - 1.0) / unit(i);
                }
                // A variable on its bound stays there when the descent would push it out.
                if q[i] <= self.lower[i] && grad[i] > 0.0 || q[i] >= self.upper[i] && grad[i] < 0.0
                {
                    free[i] = false;
                }
            }
            let d = project_null(&j, &grad, &free, k, m);
            if d.norm() < 1e-10 {
                break;
            }
            // Move down the gradient by a fraction of the peak, then restore S = 0.
            let scale = gain * peak_abs(&q).max(1e-9) / d.amax().max(1e-12);
            let mut q1 = q;
            for i in 0..k {
                q1[i] = (q[i] - scale * d[i]).clamp(self.lower[i], self.upper[i]);
            }
            let mut s1 = self.residual(ac, env, q1.as_slice());
            *evals += 1;
            for _ in 0..10 {
                if s1.norm() <= self.settings.tolerance {
                    break;
                }
                let (j1, free1, n1) = self.jacobian(ac, env, &q1, k, m);
                *evals += n1;
                let st = self.bounded_step(&j1, &s1, &q1, free1, k, m);
                match self.line_search(ac, env, &q1, &st, &s1, k, evals) {
                    Some((a, b)) => {
                        q1 = a;
                        s1 = b;
                    }
                    None => break,
                }
            }
            let pk = peak(&q1);
            if s1.norm() <= self.settings.tolerance && pk < best.2 * (1.0 - 1e-12) {
                best = (q1, s1, pk);
                q = q1;
            } else {
                gain *= 0.5;
                if gain < 1e-7 {
                    break;
                }
            }
        }
        (best.0, best.1, rounds)
    }
}

fn each(mask: u16, mut f: impl FnMut(usize)) {
    for i in 0..MAX_ROTORS {
        if mask & (1 << i) != 0 {
            f(i);
        }
    }
}

fn mask_range(mask: u16, n: usize, f: impl Fn(usize) -> (f64, f64)) -> (f64, f64) {
    let mut lo = f64::NEG_INFINITY;
    let mut hi = f64::INFINITY;
    let mut any = false;
    for i in 0..n.min(MAX_ROTORS) {
        if mask & (1 << i) != 0 {
            let (a, b) = f(i);
            lo = lo.max(a);
            hi = hi.min(b);
            any = true;
        }
    }
    if any && lo <= hi {
        (lo, hi)
    } else {
        (0.0, 0.0)
    }
}

/// The pseudo-inverse step `−J⁺ S` over the free columns.
fn newton_step(j: &Jac, s: &Res, free: &[bool; MAX_UNKNOWNS], k: usize, m: usize) -> Vars {
    let mut jf = *j;
    for (i, f) in free.iter().enumerate() {
        if i >= k || !f {
            jf.column_mut(i).fill(0.0);
        }
    }
    let kf = free.iter().take(k).filter(|f| **f).count();
    let scale = jf.amax().max(1e-300);
    let lambda = 1e-14 * scale * scale;
    let mut step = Vars::zeros();
    if kf >= m {
        // Minimum-norm step: Jᵀ (J Jᵀ + λ)⁻¹ S (unused residual rows are padded).
        let mut a = jf * jf.transpose();
        for r in 0..MAX_RESIDUALS {
            a[(r, r)] += if r < m { lambda } else { 1.0 };
        }
        if let Some(ch) = a.cholesky() {
            step = -(jf.transpose() * ch.solve(s));
        }
    } else {
        // Least-squares step: (JᵀJ + λ)⁻¹ Jᵀ S.
        let mut a = jf.transpose() * jf;
        for c in 0..MAX_UNKNOWNS {
            a[(c, c)] += if c < k && free[c] { lambda } else { 1.0 };
        }
        if let Some(ch) = a.cholesky() {
            step = -ch.solve(&(jf.transpose() * s));
        }
    }
    if step.iter().all(|v| v.is_finite()) {
        step
    } else {
        Vars::zeros()
    }
}

/// Projection of `g` onto the null space of the free columns of `J`:
/// `(1 − J⁺ J) g` with `J⁺ = Jᵀ (J Jᵀ)⁻¹`; entries of fixed variables are zero.
fn project_null(j: &Jac, g: &Vars, free: &[bool; MAX_UNKNOWNS], k: usize, m: usize) -> Vars {
    let mut jf = *j;
    let mut gf = *g;
    for (i, f) in free.iter().enumerate() {
        if i >= k || !f {
            jf.column_mut(i).fill(0.0);
            gf[i] = 0.0;
        }
    }
    let scale = jf.amax().max(1e-300);
    let mut a = jf * jf.transpose();
    for r in 0..MAX_RESIDUALS {
        a[(r, r)] += if r < m { 1e-12 * scale * scale } else { 1.0 };
    }
    match a.cholesky() {
        Some(ch) => gf - jf.transpose() * ch.solve(&(jf * gf)),
        None => Vars::zeros(),
    }
}
