//! Repeated evaluations of one model that remember each rotor's pose and the mass sums.
//!
//! A rotor's pose ([`RotorBody::pose`]: `C_br(δ) = R(a, δ) C_br0`, the hub position, the
//! hub's velocity and acceleration from δ̇, δ̈, the inertia `C_br J^r C_rb`) is a pure
//! function of the assembly's parameters and of `(δ, δ̇, δ̈)`. An integrator evaluates the
//! model several times per step, and while a tilt holds still (at its command, stuck, or
//! a rotor that does not tilt) every evaluation finds the same `(δ, δ̇, δ̈)`: the
//! [`Evaluator`] keeps each rotor's last pose with the bit patterns of its `(δ, δ̇, δ̈)` and
//! computes a pose again only when one of them changed. The vehicle's mass sums (mass,
//! first moment, inertia about the origin: [`MassSums`]) are a pure function of the poses:
//! it keeps the last ones until a pose is computed again, and an evaluation whose every
//! rotor finds its remembered `(δ, δ̇, δ̈)` reuses them. Each propeller's coefficient
//! table starts its search at the interval it found last
//! ([`crate::propeller::CoefficientTable::lookup_near`], the same bits as a search from
//! the first point). The stall blend's normalization
//! ([`crate::aerodynamics::StallBlend`]) depends on the airframe's parameters alone and is
//! computed once. It borrows the model, so the parameters cannot change under what it
//! remembers; its derivatives and outputs are those of [`TiltRotor::rate`] and
//! [`TiltRotor::derivative`] bit for bit.
use crate::aerodynamics::{AeroParams, StallBlend};
use crate::flight_condition::Environment;
use crate::rotor_coupling::{MassSums, RotorBody, RotorMotion, RotorPose};
use crate::tiltrotor::{
    Commands, Faults, NoOutputs, Outputs, PoseSource, StateVector, TiltRotor, WithOutputs,
    MAX_ROTORS,
};
use nalgebra::Vector3;

/// Evaluations of `model` with each rotor's last pose remembered (module header).
#[derive(Clone, Debug)]
pub struct Evaluator<'a> {
    model: &'a TiltRotor,
    poses: PoseMemo,
}

impl<'a> Evaluator<'a> {
    /// Evaluations of `model`, nothing remembered yet.
    pub fn new(model: &'a TiltRotor) -> Self {
        Self {
            model,
            poses: PoseMemo {
                last: [None; MAX_ROTORS],
                spare: None,
                mass: None,
                stall: StallBlend::of(&model.aero),
                interval: [0; MAX_ROTORS],
            },
        }
    }

    /// [`TiltRotor::rate`] (the same bits).
    pub fn rate(
        &mut self,
        env: &Environment,
        x: &StateVector,
        cmd: &Commands,
        faults: &Faults,
        wind_ned_mps: &Vector3<f64>,
    ) -> StateVector {
        self.model
            .evaluate::<NoOutputs>(env, x, cmd, faults, wind_ned_mps, &mut self.poses)
            .0
    }

    /// [`TiltRotor::derivative`] (the same bits).
    pub fn derivative(
        &mut self,
        env: &Environment,
        x: &StateVector,
        cmd: &Commands,
        faults: &Faults,
        wind_ned_mps: &Vector3<f64>,
    ) -> (StateVector, Outputs) {
        self.model
            .evaluate::<WithOutputs>(env, x, cmd, faults, wind_ned_mps, &mut self.poses)
    }
}

/// Each rotor's last `(δ, δ̇, δ̈)` bit patterns and the pose computed from them.
#[derive(Clone, Debug)]
struct PoseMemo {
    last: [Option<([u64; 3], RotorPose)>; MAX_ROTORS],
    /// A pose for a rotor index beyond `MAX_ROTORS` (never remembered).
    spare: Option<RotorPose>,
    /// The mass sums of rotors 0..n at the remembered poses (forgotten when a pose is
    /// computed again).
    mass: Option<(usize, MassSums)>,
    /// The stall blend of the borrowed model's airframe.
    stall: StallBlend,
    /// Each rotor's last coefficient-table interval (where its next search starts).
    interval: [usize; MAX_ROTORS],
}

/// The bit patterns of `(δ, δ̇, δ̈)` that a pose depends on.
fn pose_key(motion: &RotorMotion) -> [u64; 3] {
    [
        motion.tilt_rad.to_bits(),
        motion.tilt_rate_radps.to_bits(),
        motion.tilt_accel_radps2.to_bits(),
    ]
}

/// Whether `key` holds the bit patterns of `motion`'s `(δ, δ̇, δ̈)`: compared one by one
/// from the motion itself. (Comparing with a freshly built [`pose_key`] array made the
/// compiler store the new key and reload it as one 16-byte word, a store-to-load
/// forwarding stall on x86-64 on every rotor of every evaluation.)
#[inline(always)]
fn is_key_of(key: &[u64; 3], motion: &RotorMotion) -> bool {
    key[0] == motion.tilt_rad.to_bits()
        && key[1] == motion.tilt_rate_radps.to_bits()
        && key[2] == motion.tilt_accel_radps2.to_bits()
}

impl PoseSource for PoseMemo {
    /// The blend computed when the model was borrowed (the model cannot change).
    fn stall_blend(&self, _aero: &AeroParams) -> StallBlend {
        self.stall
    }

    #[inline(always)]
    fn pose(&mut self, i: usize, body: &RotorBody, motion: &RotorMotion) -> &RotorPose {
        let Some(slot) = self.last.get_mut(i) else {
            self.mass = None;
            return self.spare.insert(body.pose(motion));
        };
        if !matches!(slot, Some((k, _)) if is_key_of(k, motion)) {
            *slot = Some((pose_key(motion), body.pose(motion)));
            self.mass = None;
        }
        match slot {
            Some((_, pose)) => pose,
            None => self.spare.insert(body.pose(motion)),
        }
    }

    fn mass_sums(&mut self, motions: &[(RotorMotion, f64)]) -> Option<MassSums> {
        let (n, mass) = self.mass?;
        let same = n == motions.len()
            && motions.iter().enumerate().all(
                |(i, (m, _))| matches!(self.last.get(i), Some(Some((k, _))) if is_key_of(k, m)),
            );
        same.then_some(mass)
    }

    fn table_interval(&self, i: usize) -> usize {
        self.interval.get(i).copied().unwrap_or(0)
    }

    fn remember_table_interval(&mut self, i: usize, interval: usize) {
        if let Some(k) = self.interval.get_mut(i) {
            *k = interval;
        }
    }

    fn remember_mass_sums(&mut self, n: usize, mass: MassSums) {
        // Valid only if every rotor's pose was remembered by this evaluation.
        let all = n <= MAX_ROTORS && self.last.iter().take(n).all(Option::is_some);
        self.mass = all.then_some((n, mass));
    }
}
