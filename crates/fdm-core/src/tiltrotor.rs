//! The assembled tilt-rotor aircraft (METHODS §1): airframe aerodynamics, tilting
//! propellers with motors and tilt actuators, control-surface actuators, landing gear and
//! the rotor multibody coupling, on either Earth model.
//!
//! The executive evaluates the models in a fixed order and never lets one reach into
//! another's state:
//! 1. flight condition from the rigid-body state ([`crate::flight_condition`]);
//! 2. actuator and motor rates from their states and commands (tilt δ̇, surface rates,
//!    rotor ṅ), and the tilt acceleration `δ̈ = -δ̇/τ` of the first-order tilt law (0 when
//!    rate-limited or stuck);
//! 3. rotor poses and the whole-vehicle mass properties ([`crate::rotor_coupling`]);
//! 4. loads: airframe aerodynamics at the surface positions; each propeller from the air
//!    velocity at its hub `v_air + ω_eb × p_i + ṗ_i` in its own frame, moved to the
//!    reference point (`M += p_i × F_i`); landing gear; the internal-motion loads;
//! 5. the rigid-body equations with the current mass properties ([`crate::rigid_body`]).
//!
//! State layout ([`STATE_LEN`] scalars): rigid body (13, as [`RigidBodyState`]), rotor
//! speeds n_i [rev/s] (`MAX_ROTORS`), tilt angles δ_i \[rad\] (`MAX_ROTORS`), surface
//! positions \[rad\] (`MAX_SURFACES`); entries past the vehicle's counts stay zero.
//! Tilt: δ = 0 thrust along the zero-tilt rotor axis (body +x for a conventional layout),
//! δ = 90° thrust along -z (hover).
use crate::actuator::{Actuator, ActuatorMode, ActuatorParams};
use crate::aerodynamics::{self, AeroLoads, AeroParams, StallBlend};
use crate::bounds::at_least;
use crate::flight_condition::{Environment, FlightCondition};
use crate::landing_gear::{GearBodyState, GearInputs, GearOutput, LandingGear};
use crate::motor::{Motor, MotorHealth};
use crate::propeller::{density_in_range, speed_in_range, Propeller, RotorInflow, RotorLoads};
use crate::rigid_body::{self, Loads, MassProperties, RigidBodyState};
use crate::rotor_coupling::{Coupler, MassSums, RotorBody, RotorMotion, RotorPose};
use core::f64::consts::PI;
use nalgebra::{SVector, Vector3};

/// The compiled maximum number of rotors.
pub const MAX_ROTORS: usize = 8;
/// The compiled maximum number of control surfaces.
pub const MAX_SURFACES: usize = aerodynamics::MAX_SURFACES;
/// Offset of the rotor speeds in the state vector.
pub const SPEED_OFFSET: usize = rigid_body::STATE_LEN;
/// Offset of the tilt angles in the state vector.
pub const TILT_OFFSET: usize = SPEED_OFFSET + MAX_ROTORS;
/// Offset of the surface positions in the state vector.
pub const SURFACE_OFFSET: usize = TILT_OFFSET + MAX_ROTORS;
/// Length of the packed aircraft state.
pub const STATE_LEN: usize = SURFACE_OFFSET + MAX_SURFACES;

/// The packed aircraft state.
pub type StateVector = SVector<f64, STATE_LEN>;

/// One propulsion unit: the tilting assembly, its propeller, motor and tilt actuator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorUnit {
    /// Geometry and inertia of the tilting assembly.
    pub body: RotorBody,
    /// The propeller (its spin sense sets the sign of the spin rate).
    pub propeller: Propeller,
    /// The motor and its speed controller.
    pub motor: Motor,
    /// The tilt actuator (a fixed rotor has `min = max`-like tight limits and any rate).
    pub tilt: ActuatorParams,
}

/// A tilt-rotor aircraft.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltRotor {
    /// Mass properties of everything that does not tilt (airframe, fixed equipment).
    pub airframe: MassProperties,
    /// Airframe aerodynamics (its surface list sets the surface count).
    pub aero: AeroParams,
    /// Propulsion units; the first `rotor_count` are used.
    pub rotors: [RotorUnit; MAX_ROTORS],
    /// Number of propulsion units.
    pub rotor_count: usize,
    /// Surface actuators, in the order of `aero.surfaces`.
    pub surface_actuators: [ActuatorParams; MAX_SURFACES],
    /// Landing gear.
    pub gear: LandingGear,
}

/// Commands to the actuators.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Commands {
    /// Rotor speed commands to the speed controllers [rev/s].
    pub rotor_speed_revps: [f64; MAX_ROTORS],
    /// Tilt angle commands \[rad\].
    pub tilt_rad: [f64; MAX_ROTORS],
    /// Surface deflection commands \[rad\].
    pub surface_rad: [f64; MAX_SURFACES],
    /// Landing-gear steering and brakes.
    pub gear: GearInputs,
}

/// Failures in force at an instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Faults {
    /// Health of each motor.
    pub motor: [MotorHealth; MAX_ROTORS],
    /// Health of each tilt actuator.
    pub tilt: [ActuatorMode; MAX_ROTORS],
    /// Health of each surface actuator.
    pub surface: [ActuatorMode; MAX_SURFACES],
}

/// Everything the derivative evaluation computed, for logging and control.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs {
    /// The flight condition.
    pub flight: FlightCondition,
    /// Whole-vehicle mass properties at this configuration.
    pub mass: MassProperties,
    /// Airframe aerodynamics.
    pub aero: AeroLoads,
    /// Each propeller's loads in its own frame.
    pub rotor: [RotorLoads; MAX_ROTORS],
    /// Each propeller's loads in body axes about the reference point.
    pub rotor_loads_b: [Loads; MAX_ROTORS],
    /// Landing gear.
    pub gear: GearOutput,
    /// Internal-motion (multibody) loads.
    pub internal: Loads,
    /// Gravity on the whole vehicle, body axes \[N\].
    pub gravity_b_n: Vector3<f64>,
    /// Sum of aerodynamic, propeller and gear loads (no gravity, no internal loads).
    pub external: Loads,
    /// Load factor: external force over weight, body axes [-] (`-z` is 1 in level flight).
    pub load_factor_b: Vector3<f64>,
    /// Airframe share of the load factor: aerodynamic force along local up over weight.
    pub airframe_load_factor: f64,
    /// Propeller share of the load factor: rotor force along local up over weight.
    pub propeller_load_factor: f64,
    /// Tilt rates [rad/s].
    pub tilt_rate_radps: [f64; MAX_ROTORS],
}

/// The aircraft state, unpacked.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AircraftState {
    /// Rigid-body state.
    pub body: RigidBodyState,
    /// Rotor speeds [rev/s] (non-negative).
    pub rotor_speed_revps: [f64; MAX_ROTORS],
    /// Tilt angles \[rad\].
    pub tilt_rad: [f64; MAX_ROTORS],
    /// Surface positions \[rad\].
    pub surface_rad: [f64; MAX_SURFACES],
}

impl AircraftState {
    /// Packs the state (layout in the module header).
    pub fn to_vector(&self) -> StateVector {
        let mut x = StateVector::zeros();
        x.fixed_rows_mut::<{ rigid_body::STATE_LEN }>(0)
            .copy_from(&self.body.to_vector());
        for i in 0..MAX_ROTORS {
            x[SPEED_OFFSET + i] = self.rotor_speed_revps[i];
            x[TILT_OFFSET + i] = self.tilt_rad[i];
        }
        for i in 0..MAX_SURFACES {
            x[SURFACE_OFFSET + i] = self.surface_rad[i];
        }
        x
    }

    /// Unpacks a state packed by [`Self::to_vector`].
    pub fn from_vector(x: &StateVector) -> Self {
        let mut s = Self {
            body: RigidBodyState::from_vector(
                &x.fixed_rows::<{ rigid_body::STATE_LEN }>(0).into_owned(),
            ),
            ..Default::default()
        };
        for i in 0..MAX_ROTORS {
            s.rotor_speed_revps[i] = x[SPEED_OFFSET + i];
            s.tilt_rad[i] = x[TILT_OFFSET + i];
        }
        for i in 0..MAX_SURFACES {
            s.surface_rad[i] = x[SURFACE_OFFSET + i];
        }
        s
    }
}

/// Tilt acceleration of a first-order, rate-limited actuator with a held command:
/// `-δ̇/τ` while the first-order law is in force, 0 when rate-limited, stuck or ideal.
fn tilt_acceleration(a: &Actuator, rate: f64) -> f64 {
    let p = &a.params;
    let nominal = matches!(
        a.mode,
        ActuatorMode::Nominal | ActuatorMode::Floating { .. }
    );
    if nominal && p.time_constant_s > 0.0 && rate.abs() < p.rate_limit_per_s * (1.0 - 1e-9) {
        -rate / p.time_constant_s
    } else {
        0.0
    }
}

impl TiltRotor {
    /// Number of control surfaces.
    pub fn surface_count(&self) -> usize {
        self.aero.surfaces.len().min(MAX_SURFACES)
    }

    /// Number of rotors (clamped to the compiled maximum).
    pub fn rotors_used(&self) -> usize {
        self.rotor_count.min(MAX_ROTORS)
    }

    /// One rotor's motion at a state (tilt rate from its command) and its ṅ [rev/s²].
    #[inline(always)]
    fn rotor_motion(
        &self,
        i: usize,
        s: &AircraftState,
        cmd: &Commands,
        faults: &Faults,
    ) -> (RotorMotion, f64) {
        let u = &self.rotors[i];
        let act = Actuator {
            params: u.tilt,
            mode: faults.tilt[i],
        };
        let tilt_rate = act.derivative(s.tilt_rad[i], cmd.tilt_rad[i]);
        let n = at_least(s.rotor_speed_revps[i], 0.0); // NaN → 0
        let n_dot = u
            .motor
            .derivative_revps2(n, cmd.rotor_speed_revps[i], faults.motor[i]);
        let sign = u.propeller.spin.sign();
        (
            RotorMotion {
                tilt_rad: s.tilt_rad[i],
                tilt_rate_radps: tilt_rate,
                tilt_accel_radps2: tilt_acceleration(&act, tilt_rate),
                spin_radps: sign * 2.0 * PI * n,
                spin_accel_radps2: sign * 2.0 * PI * n_dot,
            },
            n_dot,
        )
    }

    /// The state derivative and every intermediate output, for state `x`, commands,
    /// faults and the wind (NED, m/s) at the aircraft.
    pub fn derivative(
        &self,
        env: &Environment,
        x: &StateVector,
        cmd: &Commands,
        faults: &Faults,
        wind_ned_mps: &Vector3<f64>,
    ) -> (StateVector, Outputs) {
        self.evaluate::<WithOutputs>(
            env,
            x,
            cmd,
            faults,
            wind_ned_mps,
            &mut FreshPoses::default(),
        )
    }

    /// The state derivative alone (what an integrator needs): the same evaluation as
    /// [`Self::derivative`] without assembling the outputs.
    pub fn rate(
        &self,
        env: &Environment,
        x: &StateVector,
        cmd: &Commands,
        faults: &Faults,
        wind_ned_mps: &Vector3<f64>,
    ) -> StateVector {
        self.evaluate::<NoOutputs>(
            env,
            x,
            cmd,
            faults,
            wind_ned_mps,
            &mut FreshPoses::default(),
        )
        .0
    }

    /// The evaluation behind [`Self::derivative`] and [`Self::rate`] (and those of
    /// [`crate::evaluator::Evaluator`]), with the rotor poses from `poses`.
    pub(crate) fn evaluate<K: OutputKind>(
        &self,
        env: &Environment,
        x: &StateVector,
        cmd: &Commands,
        faults: &Faults,
        wind_ned_mps: &Vector3<f64>,
        poses: &mut impl PoseSource,
    ) -> (StateVector, K::Out) {
        let s = AircraftState::from_vector(x);
        let nr = self.rotors_used();
        let ns = self.surface_count();
        let fc = FlightCondition::evaluate(env, &s.body, wind_ned_mps);

        // Airframe aerodynamics.
        let air = fc.air_data();
        let aero = aerodynamics::loads_blended(
            &self.aero,
            &poses.stall_blend(&self.aero),
            &air,
            &fc.omega_eb_b_radps,
            &s.surface_rad[..ns],
        );

        // Each rotor's motion; the mass sums if `poses` remembers them for these motions.
        let mut motions = [(RotorMotion::default(), 0.0); MAX_ROTORS];
        for (i, m) in motions.iter_mut().enumerate().take(nr) {
            *m = self.rotor_motion(i, &s, cmd, faults);
        }
        let motions = motions.get(..nr).unwrap_or(&motions);
        let known_mass = poses.mass_sums(motions);

        // Each rotor: pose, coupling sums, propeller loads.
        let mut dx = StateVector::zeros();
        let mut coupler = match known_mass {
            Some(mass) => Coupler::with_mass(mass, &s.body.omega_b_radps),
            None => Coupler::new(&self.airframe, &s.body.omega_b_radps),
        };
        let mut rotor = [RotorLoads::default(); MAX_ROTORS];
        let mut rotor_b = [Loads::default(); MAX_ROTORS];
        let mut tilt_rate = [0.0; MAX_ROTORS];
        let mut props = Loads::default();
        let w_air = fc.omega_eb_b_radps;
        let rho = density_in_range(fc.air.density_kgpm3);
        for (i, (unit, &(motion, n_dot))) in self.rotors.iter().zip(motions).enumerate() {
            let mut interval = poses.table_interval(i);
            let ps = poses.pose(i, &unit.body, &motion);
            if known_mass.is_some() {
                coupler.add_motion(&unit.body, &motion, ps);
            } else {
                coupler.add(&unit.body, &motion, ps);
            }
            let v_hub_b = fc.v_air_b_mps + w_air.cross(&ps.hub_b_m) + ps.hub_rate_b_mps;
            let v_hub_r = ps.c_br.transpose() * v_hub_b;
            let l = unit.propeller.loads_in_range(
                &RotorInflow::from_hub_velocity(v_hub_r),
                speed_in_range(s.rotor_speed_revps[i]),
                rho,
                fc.air.speed_of_sound_mps,
                &mut interval,
            );
            let f_b = ps.c_br * l.force_r_n;
            let m_b = ps.c_br * l.moment_r_nm + ps.hub_b_m.cross(&f_b);
            poses.remember_table_interval(i, interval);
            props.force_b_n += f_b;
            props.moment_b_nm += m_b;
            // A rotor cannot spin backwards under its speed controller.
            dx[SPEED_OFFSET + i] = if s.rotor_speed_revps[i] <= 0.0 && n_dot < 0.0 {
                0.0
            } else {
                n_dot
            };
            dx[TILT_OFFSET + i] = motion.tilt_rate_radps;
            if K::WANTED {
                rotor[i] = l;
                rotor_b[i] = Loads {
                    force_b_n: f_b,
                    moment_b_nm: m_b,
                };
                tilt_rate[i] = motion.tilt_rate_radps;
            }
        }
        if known_mass.is_none() {
            poses.remember_mass_sums(motions.len(), coupler.mass());
        }
        let coupled = coupler.finish();

        // Landing gear on flat ground at the environment's ground altitude.
        let c_nb = fc.q_nb.to_dcm();
        let gear = self.gear.evaluate(
            &GearBodyState {
                pos_ned_m: Vector3::new(0.0, 0.0, -fc.geodetic.altitude_m),
                c_nb,
                v_ned_mps: fc.v_ned_mps,
                omega_b_radps: fc.omega_eb_b_radps,
            },
            -env.ground_altitude_m,
            &cmd.gear,
        );
        let gear_loads = Loads {
            force_b_n: gear.force_b_n,
            moment_b_nm: gear.moment_b_nm,
        };
        let aero_loads = Loads {
            force_b_n: aero.force_b_n,
            moment_b_nm: aero.moment_b_nm,
        };
        let external = aero_loads + props + gear_loads;
        let total = external + coupled.internal_loads;
        let d = rigid_body::derivative_in_body_axes(
            &s.body,
            &coupled.mass,
            &coupled.inertia_ref_b_kgm2,
            &total,
            &fc.gravitation_b_mps2,
            &fc.omega_ie_b_radps,
        );

        // Derivative vector (the rotor entries are already in place).
        dx.fixed_rows_mut::<{ rigid_body::STATE_LEN }>(0)
            .copy_from(&d.to_vector());
        for j in 0..ns {
            let act = Actuator {
                params: self.surface_actuators[j],
                mode: faults.surface[j],
            };
            dx[SURFACE_OFFSET + j] = act.derivative(s.surface_rad[j], cmd.surface_rad[j]);
        }

        let out = K::make(|| {
            let m = coupled.mass.mass_kg;
            let weight = m * fc.gravitation_b_mps2.norm();
            let up_b = -fc.gravitation_b_mps2 / fc.gravitation_b_mps2.norm().max(f64::MIN_POSITIVE);
            let (lf, af, pf) = if weight > 0.0 {
                (
                    external.force_b_n / weight,
                    aero.force_b_n.dot(&up_b) / weight,
                    props.force_b_n.dot(&up_b) / weight,
                )
            } else {
                (Vector3::zeros(), 0.0, 0.0)
            };
            Outputs {
                flight: fc,
                mass: coupled.mass,
                aero,
                rotor,
                rotor_loads_b: rotor_b,
                gear,
                internal: coupled.internal_loads,
                gravity_b_n: fc.gravitation_b_mps2 * m,
                external,
                load_factor_b: lf,
                airframe_load_factor: af,
                propeller_load_factor: pf,
                tilt_rate_radps: tilt_rate,
            }
        });
        (dx, out)
    }
}

/// Where [`TiltRotor::evaluate`] gets what depends on the parameters and the tilts alone:
/// rotor `i`'s pose `body.pose(motion)` (lent, not copied), the mass sums and the stall
/// blend, computed or remembered.
pub(crate) trait PoseSource {
    /// The stall blend of the airframe `aero` ([`StallBlend::of`]).
    fn stall_blend(&self, aero: &AeroParams) -> StallBlend {
        StallBlend::of(aero)
    }

    /// The pose of rotor `i` (assembly `body`) at `motion`.
    fn pose(&mut self, i: usize, body: &RotorBody, motion: &RotorMotion) -> &RotorPose;

    /// The mass sums of airframe and rotors 0..n at the poses of `motions` (rotor `i` at
    /// `motions[i].0`), if remembered; `None`: the evaluation adds every rotor's mass.
    fn mass_sums(&mut self, motions: &[(RotorMotion, f64)]) -> Option<MassSums> {
        let _ = motions;
        None
    }

    /// Remembers the mass sums of airframe and rotors 0..n at the poses handed out by
    /// this evaluation.
    fn remember_mass_sums(&mut self, n: usize, mass: MassSums) {
        let _ = (n, mass);
    }

    /// The coefficient-table interval rotor `i`'s propeller found last (where its search
    /// starts; 0 if not remembered). Any value gives the same loads.
    fn table_interval(&self, i: usize) -> usize {
        let _ = i;
        0
    }

    /// Remembers the interval rotor `i`'s propeller found.
    fn remember_table_interval(&mut self, i: usize, interval: usize) {
        let _ = (i, interval);
    }
}

/// Every pose computed.
#[derive(Default)]
struct FreshPoses {
    last: Option<RotorPose>,
}

impl PoseSource for FreshPoses {
    #[inline(always)]
    fn pose(&mut self, _i: usize, body: &RotorBody, motion: &RotorMotion) -> &RotorPose {
        self.last.insert(body.pose(motion))
    }
}

/// What [`TiltRotor::evaluate`] returns besides the derivative: the outputs, or nothing.
pub(crate) trait OutputKind {
    /// Whether the outputs are built (the per-rotor outputs are kept only then).
    const WANTED: bool;
    /// The returned value.
    type Out;
    /// Builds the value (calling `build` only when outputs are wanted).
    fn make(build: impl FnOnce() -> Outputs) -> Self::Out;
}

/// Outputs not wanted (integration).
pub(crate) struct NoOutputs;

impl OutputKind for NoOutputs {
    const WANTED: bool = false;
    type Out = ();
    fn make(_build: impl FnOnce() -> Outputs) -> Self::Out {}
}

/// Outputs wanted.
pub(crate) struct WithOutputs;

impl OutputKind for WithOutputs {
    const WANTED: bool = true;
    type Out = Outputs;
    fn make(build: impl FnOnce() -> Outputs) -> Self::Out {
        build()
    }
}
