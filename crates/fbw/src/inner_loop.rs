//! The inner loops of the cascade in one step (METHODS §3.1–§3.4): attitude level →
//! rate level → actuator level (constrained allocation over rotor speeds, tilts and
//! surfaces at once).
//!
//! ```text
//! attitude mode:  (Φ_cmd, Θ_cmd, ψ̇_cmd) ─ AttitudeLevel ─▶ (ω_ref, ω̇_ref, ω̈_ref)
//! rate mode:      ω_cmd + (0, 0, k_tc g sin Φ_c cos Θ / V) ─ reference models ─▶ (ω_ref, ω̇_ref, ω̈_ref)
//! RateLevel:      M_req = J α_cmd + ω × J ω − k_d M_damp(ω, V)
//! request:        v = (M_req, X_req, Z_req)
//! allocation:     B = ∂v/∂u and v₀ at the last commands u₀ (VehicleModel::evaluate, its
//!                 propellers in the held airspeed from the last valid α),
//!                 WLS on  B u ≈ v − v₀ + B u₀  within position and rate limits;
//!                 with `motor_lag_s` > 0 the rotor speeds of u₀ in B and v₀ are
//!                 the on-board estimate `n̂ ← n̂ + (1 − e^{−Δt/τ_m}) (n_cmd − n̂)` instead of the
//!                 commands (commands that jump between the speed limits would
//!                 otherwise be taken for the speeds the motors run at),
//!                 preferred tilts and speeds from the caller (speeds at u₀ when NaN),
//!                 surfaces at 0
//! ```
//! `M_damp = ½ ρ V S (b² (c_lp p + c_lr r), c̄² c_mq q, b² (c_np p + c_nr r)) / 2` is the
//! airframe's rate damping, plus the pitch stiffness `½ ρ V² S c̄ c_mα (α − α₀)` while an α measurement is
//! valid (α₀ the first valid α after engagement), plus the weathercock moment
//! `½ ρ V² S b c_nβ β̂`; a fraction `k_d` of it is cancelled so that the designed rate dynamics hold
//! at every airspeed (the airspeed-scheduled damper of METHODS §3.3). The force request
//! comes from the level above (the velocity level, or a thrust hold); the moments have
//! priority through the allocator's virtual-control weights.
//!
//! # Turn coordination in rate mode
//! Above the attitude level's turn-coordination speed, rate mode adds the share `k_tc`
//! (`rate_turn_coordination`) of the steady-turn yaw rate of METHODS §3.3 to the yaw-rate
//! command, for the bank the pilot commands: `Φ_c` integrates the roll-rate reference and
//! follows the measured bank with the time constant `τ_c`
//! (`rate_turn_coordination_bank_s`; 0: `Φ_c` is the measured bank),
//!
//! ```text
//! Φ_c ← Φ_c + Δt (p_ref + (Φ − Φ_c)/τ_c),   r_cmd ← r_cmd + k_tc g sin Φ_c cos Θ / V
//! ```
//! (`Φ_c` starts at the measured bank when rate mode engages). A body-rate command with
//! the yaw rate held at zero is a flat skid once the wing banks; the measured bank alone
//! would turn every bank the roll loop lets drift — in a yaw-rate step, the roll due to
//! the side-slip it builds — into more yaw rate.
//!
//! # Side-slip estimate
//! No side-slip vane: `β̂` integrates the lateral kinematics of the body axes,
//!
//! ```text
//! β̂̇ = (f_y + g cos Θ sin Φ)/V − r cos α + p sin α − λ β̂
//! ```
//! (`f_y` the accelerometer's lateral specific force, `α` from the vane or 0), with a
//! slow leak `λ` against accelerometer bias, above the airspeed where the surfaces are
//! fully faded in; below it, or without a valid accelerometer or attitude, it decays at
//! `λ`. Bounded to ±[`SIDESLIP_LIMIT_RAD`]. Without its cancellation a yaw-rate step in
//! wing-borne flight builds side-slip as `−∫r dt` and the weathercock moment grows with
//! it, a ramp the rate level follows only with a lag.
//!
//! # Anti-windup and fallbacks
//! - a moment axis whose request the allocator could not meet (unachieved part above
//!   [`SATURATION_FRACTION`] of the request plus [`SATURATION_FLOOR_NM`]) freezes the
//!   rate and attitude integrators of that axis on the next step;
//! - a non-finite body rate: that axis' rate feedback is dropped (feed-forward only);
//! - a non-finite roll or pitch: that axis' attitude feedback is dropped;
//! - a non-finite airspeed: the last valid airspeed is held (0 before the first);
//! - a non-finite α (or |α| ≥ 1 rad): the on-board propellers keep the last valid α (the
//!   engagement's, or 0 when that one was not valid either);
//! - non-finite commands: the reference models keep their last target; a non-finite force
//!   request axis is ignored by the allocator;
//! - an actuator flagged failed is removed from the allocation (held where it is; a failed
//!   motor is taken to make no thrust).
//!
//! All of it is reported in [`InnerLoopStatus`]. Whatever the inputs, the actuator
//! commands are finite and within the position limits (and the rate limits from the last
//! command).
use crate::allocation::{ActuatorLimits, Allocation, AllocationStatus, WlsAllocator, WlsSettings};
use crate::attitude_level::{AttitudeLevel, AttitudeLevelParams, GRAVITY_MPS2};
use crate::effectiveness::{
    ActuatorVector, Effectiveness, OperatingPoint, VehicleModel, VirtualControls, ACTUATORS,
    MAX_ENGINES, MAX_SURFACES, SURFACE_OFFSET, TILT_OFFSET, VIRTUAL_CONTROLS,
};
use crate::error::{non_negative, positive};
use crate::finite_or;
use crate::math::{cos, sin, sincos, Real};
use crate::rate_level::{RateLevel, RateLevelParams, RateOutput};
use crate::FbwError;
use nalgebra::{SVector, Vector3};

/// Bound of the side-slip estimate \[rad\].
pub const SIDESLIP_LIMIT_RAD: Real = 0.5;
/// Relative unachieved moment above which an axis counts as saturated.
pub const SATURATION_FRACTION: Real = 0.05;
/// Absolute unachieved moment above which an axis counts as saturated \[N·m\].
pub const SATURATION_FLOOR_NM: Real = 0.05;

/// Weights of the allocation problem.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AllocationParams {
    /// Weights of L, M, N \[1/(N·m)\] and X, Z \[1/N\].
    pub virtual_weights: [Real; VIRTUAL_CONTROLS],
    /// Weight of a rotor-speed change \[1/(rev/s)\].
    pub speed_weight_per_revps: Real,
    /// Weight of a tilt away from the preferred tilt \[1/rad\].
    pub tilt_weight_per_rad: Real,
    /// Weight of a surface deflection \[1/rad\].
    pub surface_weight_per_rad: Real,
    /// γ of the secondary objective.
    pub gamma: Real,
    /// Iteration cap of the active-set solver.
    pub max_iterations: u16,
    /// Motor lag of the on-board speed estimate \[s\]: the model is linearized at the
    /// speeds the motors reach through this lag from the commands (0: at the commands;
    /// module header).
    pub motor_lag_s: Real,
}

/// Surface scheduling on the pitot airspeed (module header of
/// [`crate::effectiveness`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SurfaceScheduleParams {
    /// Pitot noise variance R after filtering \[m²/s²\].
    pub pitot_noise_variance_m2ps2: Real,
    /// Airspeed below which the surfaces are not used \[m/s\].
    pub min_airspeed_mps: Real,
    /// Airspeed band over which they fade in \[m/s\].
    pub fade_width_mps: Real,
}

/// Airframe rate damping and pitch stiffness cancelled by the rate level.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DampingParams {
    /// `c_lp`, `c_mq`, `c_nr` of the airframe (per `p b / 2V`, `q c̄ / 2V`, `r b / 2V`).
    pub coefficients: [Real; 3],
    /// `c_lr`, `c_np` of the airframe (roll due to yaw rate, yaw due to roll rate, per
    /// `r b / 2V` and `p b / 2V`).
    pub cross_coefficients: [Real; 2],
    /// `∂c_m/∂α` \[1/rad\] (negative: statically stable); cancelled with the measured α
    /// against its value at engagement while the α measurement is valid.
    pub pitch_stiffness_per_rad: Real,
    /// `∂c_n/∂β` of the whole vehicle \[1/rad\] (per span; positive: weathercock
    /// stable); cancelled with the kinematic side-slip estimate (module header). 0: off.
    pub yaw_stiffness_per_rad: Real,
    /// Leak of the side-slip estimate \[1/s\] (≥ 0).
    pub sideslip_leak_per_s: Real,
    /// Fraction cancelled (0 … 1).
    pub fraction: Real,
}

/// Everything the inner loop needs (validated by [`InnerLoop::new`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InnerLoopParams {
    /// The on-board effectiveness model.
    pub vehicle: VehicleModel,
    /// Rate level.
    pub rate: RateLevelParams,
    /// Attitude level.
    pub attitude: AttitudeLevelParams,
    /// Allocation weights.
    pub allocation: AllocationParams,
    /// Surface scheduling.
    pub surfaces: SurfaceScheduleParams,
    /// Rate-damping cancellation.
    pub damping: DampingParams,
    /// Share of the steady-turn yaw rate `g sin Φ cos Θ / V` added to the yaw-rate
    /// command in rate mode above the turn-coordination speed (0: none, 1: all).
    pub rate_turn_coordination: Real,
    /// Time constant with which the bank of that turn rate follows the measured bank
    /// \[s\]; between, it integrates the roll-rate reference (0: the measured bank).
    pub rate_turn_coordination_bank_s: Real,
}

/// Which level the pilot (or the level above) commands.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum InnerMode {
    /// Body-rate commands (CAS).
    Rate,
    /// Roll and pitch attitude with a yaw-rate command.
    #[default]
    Attitude,
}

/// Inputs of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InnerLoopInput {
    /// Mode of this step.
    pub mode: InnerMode,
    /// Rate mode: body-rate commands \[rad/s\]. Attitude mode: roll and pitch commands
    /// \[rad\] in the first two entries, the yaw-rate command \[rad/s\] in the third.
    pub command: Vector3<Real>,
    /// Measured body rates \[rad/s\].
    pub omega_b_radps: Vector3<Real>,
    /// Measured roll and pitch \[rad\].
    pub attitude_rad: [Real; 2],
    /// Measured airspeed \[m/s\].
    pub airspeed_mps: Real,
    /// Measured angle of attack \[rad\] (NaN when the vane is not valid).
    pub alpha_rad: Real,
    /// Requested body force X, Z of the propellers and surfaces \[N\].
    pub force_request_n: [Real; 2],
    /// Preferred tilt of each engine \[rad\] (NaN: stay where it is).
    pub preferred_tilt_rad: [Real; MAX_ENGINES],
    /// Preferred speed of each engine \[rev/s\] (NaN: stay where it is), e.g. the trim
    /// speeds, so that the speeds do not wander in the allocation's null space.
    pub preferred_speed_revps: [Real; MAX_ENGINES],
    /// Actuators known to have failed (speeds, tilts, surfaces, as in the actuator vector).
    pub failed: [bool; ACTUATORS],
    /// Flight-test excitation added to the moment request after the levels, L M N
    /// \[N·m\]: the loop-break point of frequency sweeps for stability margins. Zero in
    /// normal flight; a non-finite entry counts as zero.
    pub excitation_nm: [Real; 3],
    /// Measured specific force along body y \[m/s²\] (accelerometer; NaN: none, the
    /// side-slip estimate then decays).
    pub lateral_specific_force_mps2: Real,
}

/// Status of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InnerLoopStatus {
    /// Outcome of the allocation.
    pub allocation: AllocationStatus,
    /// Active-set iterations used.
    pub iterations: u16,
    /// Body-rate feedback valid per axis.
    pub rate_valid: [bool; 3],
    /// Attitude feedback valid (roll, pitch).
    pub attitude_valid: [bool; 2],
    /// Airspeed valid (else the last valid one is held).
    pub airspeed_valid: bool,
    /// Moment axes saturated this step.
    pub saturated: [bool; 3],
}

/// Outputs of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InnerLoopOutput {
    /// Rotor-speed commands \[rev/s\] (first `engine_count` used).
    pub speed_cmd_revps: [Real; MAX_ENGINES],
    /// Tilt commands \[rad\].
    pub tilt_cmd_rad: [Real; MAX_ENGINES],
    /// Surface commands \[rad\] (first `surface_count` used).
    pub surface_cmd_rad: [Real; MAX_SURFACES],
    /// The virtual-control request (L, M, N, X, Z), the excitation included.
    pub request: VirtualControls,
    /// What the commands achieve according to the on-board model.
    pub achieved: VirtualControls,
    /// Rate level internals.
    pub rate: RateOutput,
    /// Reference roll and pitch \[rad\] (attitude mode; the measured values in rate mode).
    pub attitude_ref_rad: [Real; 2],
    /// Status.
    pub status: InnerLoopStatus,
    /// Side-slip estimate \[rad\] (module header).
    pub sideslip_est_rad: Real,
}

/// The inner loops (module header).
#[derive(Clone, Copy, Debug)]
pub struct InnerLoop {
    params: InnerLoopParams,
    rate: RateLevel,
    attitude: AttitudeLevel,
    allocator: WlsAllocator<VIRTUAL_CONTROLS, ACTUATORS>,
    limits: ActuatorLimits<ACTUATORS>,
    b: Effectiveness,
    moment_offset_nm: Vector3<Real>,
    alpha_trim_rad: Real,
    /// Angle of attack the on-board propellers see: the last valid vane reading.
    propeller_alpha_rad: Real,
    sideslip_est_rad: Real,
    /// Bank of the rate mode's turn coordination \[rad\] (NaN: not yet set).
    coordination_bank_rad: Real,
    airspeed_mps: Real,
    saturated: [bool; 3],
    /// The last allocation stopped short of convergence.
    allocation_unconverged: bool,
    /// On-board estimate of the rotor speeds \[rev/s\] and its gain `1 − e^{−Δt/τ_m}`.
    speed_est_revps: [Real; MAX_ENGINES],
    speed_est_gain: Real,
    dt_s: Real,
    mode: InnerMode,
}

impl InnerLoop {
    /// An inner loop stepping every `dt_s`, at rest with every actuator at its lower
    /// limit until [`Self::reset`].
    pub fn new(params: InnerLoopParams, dt_s: Real) -> Result<Self, FbwError> {
        positive("dt_s", dt_s)?;
        let v = &params.vehicle;
        if v.engine_count > MAX_ENGINES || v.surface_count > MAX_SURFACES {
            return Err(FbwError::InvalidParameter {
                parameter: "vehicle.engine_count / surface_count",
                value: v.engine_count.max(v.surface_count) as Real,
                reason: "more than the compiled maximum",
            });
        }
        positive("vehicle.density_kgpm3", v.density_kgpm3)?;
        positive("vehicle.reference_area_m2", v.reference_area_m2)?;
        positive("vehicle.span_m", v.span_m)?;
        positive("vehicle.chord_m", v.chord_m)?;
        let mut limits = ActuatorLimits::<ACTUATORS>::symmetric(0.0, Real::INFINITY);
        limits.failed = [true; ACTUATORS];
        for (i, e) in v.engines.iter().enumerate().take(v.engine_count) {
            positive("engine diameter_m", e.diameter_m)?;
            non_negative("engine speed_min_revps", e.speed_min_revps)?;
            positive("engine speed_max_revps", e.speed_max_revps)?;
            positive("engine tilt_rate_radps", e.tilt_rate_radps)?;
            if !(e.speed_rate_revps2 > 0.0) {
                return Err(FbwError::InvalidParameter {
                    parameter: "engine speed_rate_revps2",
                    value: e.speed_rate_revps2,
                    reason: "must be > 0 (+inf for none)",
                });
            }
            if !(e.speed_min_revps < e.speed_max_revps && e.tilt_min_rad <= e.tilt_max_rad) {
                return Err(FbwError::InvalidParameter {
                    parameter: "engine limits",
                    value: e.speed_min_revps,
                    reason: "minimum must be below maximum",
                });
            }
            let scalars = [
                e.advance_ratio_max,
                e.spin_sign,
                e.tilt_min_rad,
                e.tilt_max_rad,
            ];
            let all = e
                .pivot_b_m
                .iter()
                .chain(e.pylon_b_m.iter())
                .chain(e.tilt_axis_b.iter())
                .chain(e.thrust_axis_b.iter())
                .chain(e.thrust_coefficients.iter())
                .chain(e.power_coefficients.iter())
                .chain(scalars.iter());
            for &x in all {
                if !x.is_finite() {
                    return Err(FbwError::InvalidParameter {
                        parameter: "engine geometry or coefficients",
                        value: x,
                        reason: "must be finite",
                    });
                }
            }
            limits.position_min[i] = e.speed_min_revps;
            limits.position_max[i] = e.speed_max_revps;
            limits.rate_max_per_s[i] = e.speed_rate_revps2;
            limits.failed[i] = false;
            let t = TILT_OFFSET + i;
            limits.position_min[t] = e.tilt_min_rad;
            limits.position_max[t] = e.tilt_max_rad;
            limits.rate_max_per_s[t] = e.tilt_rate_radps;
            limits.failed[t] = false;
        }
        for (j, s) in v.surfaces.iter().enumerate().take(v.surface_count) {
            positive("surface rate_radps", s.rate_radps)?;
            if !(s.min_rad <= s.max_rad && s.min_rad.is_finite() && s.max_rad.is_finite()) {
                return Err(FbwError::InvalidParameter {
                    parameter: "surface limits",
                    value: s.min_rad,
                    reason: "must be finite and ordered",
                });
            }
            let k = SURFACE_OFFSET + j;
            limits.position_min[k] = s.min_rad;
            limits.position_max[k] = s.max_rad;
            limits.rate_max_per_s[k] = s.rate_radps;
            limits.failed[k] = false;
        }
        non_negative(
            "surfaces.pitot_noise_variance_m2ps2",
            params.surfaces.pitot_noise_variance_m2ps2,
        )?;
        non_negative(
            "surfaces.min_airspeed_mps",
            params.surfaces.min_airspeed_mps,
        )?;
        positive("surfaces.fade_width_mps", params.surfaces.fade_width_mps)?;
        let d = params.damping;
        if !(d.fraction.is_finite() && (0.0..=1.0).contains(&d.fraction))
            || d.coefficients.iter().any(|c| !c.is_finite())
            || d.cross_coefficients.iter().any(|c| !c.is_finite())
        {
            return Err(FbwError::InvalidParameter {
                parameter: "damping",
                value: d.fraction,
                reason: "fraction must lie in [0, 1] and coefficients be finite",
            });
        }
        if !d.yaw_stiffness_per_rad.is_finite() {
            return Err(FbwError::InvalidParameter {
                parameter: "damping.yaw_stiffness_per_rad",
                value: d.yaw_stiffness_per_rad,
                reason: "must be finite",
            });
        }
        non_negative("damping.sideslip_leak_per_s", d.sideslip_leak_per_s)?;
        if !(0.0..=1.0).contains(&params.rate_turn_coordination) {
            return Err(FbwError::InvalidParameter {
                parameter: "rate_turn_coordination",
                value: params.rate_turn_coordination,
                reason: "must lie in [0, 1]",
            });
        }
        non_negative(
            "rate_turn_coordination_bank_s",
            params.rate_turn_coordination_bank_s,
        )?;
        let a = params.allocation;
        non_negative("allocation.motor_lag_s", a.motor_lag_s)?;
        let mut settings = WlsSettings::<VIRTUAL_CONTROLS, ACTUATORS>::uniform(a.gamma);
        settings.max_iterations = a.max_iterations;
        for (k, w) in a.virtual_weights.iter().enumerate() {
            settings.virtual_weights[k] = *w;
        }
        for i in 0..ACTUATORS {
            settings.actuator_weights[i] = if i < TILT_OFFSET {
                a.speed_weight_per_revps
            } else if i < SURFACE_OFFSET {
                a.tilt_weight_per_rad
            } else {
                a.surface_weight_per_rad
            };
        }
        let mut lp = Self {
            params,
            rate: RateLevel::new(params.rate, dt_s)?,
            attitude: AttitudeLevel::new(params.attitude, dt_s)?,
            allocator: WlsAllocator::new(settings)?,
            limits,
            b: Effectiveness::zeros(),
            moment_offset_nm: Vector3::zeros(),
            alpha_trim_rad: Real::NAN,
            propeller_alpha_rad: 0.0,
            sideslip_est_rad: 0.0,
            coordination_bank_rad: Real::NAN,
            airspeed_mps: 0.0,
            saturated: [false; 3],
            allocation_unconverged: false,
            speed_est_revps: [0.0; MAX_ENGINES],
            speed_est_gain: if a.motor_lag_s > 0.0 {
                1.0 - crate::math::exp(-dt_s / a.motor_lag_s)
            } else {
                1.0
            },
            dt_s,
            mode: InnerMode::Attitude,
        };
        lp.limits.position = lp.limits.position_min;
        lp.limits.preferred = lp.limits.position_min;
        Ok(lp)
    }

    /// The parameters.
    pub fn params(&self) -> &InnerLoopParams {
        &self.params
    }

    /// Engages at a known state: actuators at `actuators` (speeds, tilts, surfaces as in
    /// the actuator vector; clamped into the limits), the given rates, attitude, airspeed
    /// and angle of attack (NaN: unknown, read as 0); every integrator cleared. The moment the on-board model finds at these
    /// actuators is taken as the model's error at the engagement point (the actuators
    /// were trimmed to zero moment) and added to every later request: engagement is
    /// bumpless even where the model and the aircraft disagree.
    pub fn reset(
        &mut self,
        actuators: &ActuatorVector,
        omega_b_radps: &Vector3<Real>,
        attitude_rad: [Real; 2],
        airspeed_mps: Real,
        alpha_rad: Real,
    ) {
        for i in 0..ACTUATORS {
            let lo = self.limits.position_min[i];
            let hi = self.limits.position_max[i];
            let u = finite_or(actuators[i], lo);
            self.limits.position[i] = u.max(lo).min(hi);
        }
        self.limits.preferred = self.limits.position;
        self.speed_est_revps
            .copy_from_slice(&self.limits.position.as_slice()[..MAX_ENGINES]);
        let omega = Vector3::new(
            finite_or(omega_b_radps[0], 0.0),
            finite_or(omega_b_radps[1], 0.0),
            finite_or(omega_b_radps[2], 0.0),
        );
        self.rate.reset(&omega);
        self.attitude.reset(
            finite_or(attitude_rad[0], 0.0),
            finite_or(attitude_rad[1], 0.0),
            omega[2],
        );
        self.airspeed_mps = finite_or(airspeed_mps, 0.0).max(0.0);
        self.saturated = [false; 3];
        self.allocation_unconverged = false;
        self.alpha_trim_rad = Real::NAN;
        self.propeller_alpha_rad = if crate::plausible_alpha(alpha_rad) {
            alpha_rad
        } else {
            0.0
        };
        self.sideslip_est_rad = 0.0;
        self.coordination_bank_rad = Real::NAN;
        self.allocator.reset();
        let v = self.virtual_controls(&self.limits.position);
        self.moment_offset_nm = Vector3::new(v[0], v[1], v[2]);
        if !self.moment_offset_nm.iter().all(|m| m.is_finite()) {
            self.moment_offset_nm = Vector3::zeros();
        }
    }

    /// The last commands (the actuator vector).
    pub fn commands(&self) -> &ActuatorVector {
        &self.limits.position
    }

    /// The virtual controls of the actuator vector `u` at the held airspeed, by the
    /// on-board model (e.g. the trim force to hold).
    pub fn virtual_controls(&self, u: &ActuatorVector) -> VirtualControls {
        let mut b = Effectiveness::zeros();
        self.params
            .vehicle
            .evaluate(&self.operating_point(u), &mut b)
    }

    fn operating_point(&self, u: &ActuatorVector) -> OperatingPoint {
        let s = &self.params.surfaces;
        let v = self.airspeed_mps;
        let fade = ((v - s.min_airspeed_mps) / s.fade_width_mps).clamp(0.0, 1.0);
        let v2 = (v * v - s.pitot_noise_variance_m2ps2).max(0.0);
        OperatingPoint {
            actuators: *u,
            airspeed_mps: v,
            alpha_rad: self.propeller_alpha_rad,
            surface_dynamic_pressure_pa: 0.5 * self.params.vehicle.density_kgpm3 * v2 * fade,
        }
    }

    /// The side-slip estimate, integrated from the lateral kinematics (module header)
    /// while the airspeed is above the surfaces' fade-in and the accelerometer and
    /// attitude are valid; otherwise decaying at the leak rate.
    /// The rate-mode command with the steady-turn yaw rate of the commanded bank added
    /// (module header, "Turn coordination in rate mode").
    fn coordinated_rate_command(&mut self, input: &InnerLoopInput) -> Vector3<Real> {
        let mut command = input.command;
        let share = self.params.rate_turn_coordination;
        if !(share > 0.0) {
            return command;
        }
        let (roll, pitch) = (input.attitude_rad[0], input.attitude_rad[1]);
        let tau = self.params.rate_turn_coordination_bank_s;
        let bank = &mut self.coordination_bank_rad;
        if !bank.is_finite() || self.mode != InnerMode::Rate || !(tau > 0.0) {
            *bank = roll;
        } else {
            // The roll-rate reference of the last step, where the reference model rests.
            let p_ref = finite_or(self.rate.reference_rate_radps()[0], 0.0);
            let pull = if roll.is_finite() {
                (roll - *bank) / tau
            } else {
                0.0
            };
            *bank += self.dt_s * (p_ref + pull);
        }
        let (bank, v) = (*bank, self.airspeed_mps);
        if bank.is_finite()
            && pitch.is_finite()
            && v > self.params.attitude.turn_coordination_speed_mps
        {
            command[2] += share
                * GRAVITY_MPS2
                * crate::math::sin(bank.clamp(-1.2, 1.2))
                * crate::math::cos(pitch)
                / v;
        }
        command
    }

    fn update_sideslip(&mut self, input: &InnerLoopInput, omega: &Vector3<Real>) {
        let leak = self.params.damping.sideslip_leak_per_s;
        let s = &self.params.surfaces;
        let v = self.airspeed_mps;
        let [phi, theta] = input.attitude_rad;
        let f_y = input.lateral_specific_force_mps2;
        let beta = self.sideslip_est_rad;
        let next = if v > s.min_airspeed_mps + s.fade_width_mps
            && v > 1.0
            && f_y.is_finite()
            && phi.is_finite()
            && theta.is_finite()
        {
            let (sa, ca) = sincos(finite_or(input.alpha_rad, 0.0));
            let beta_rate = (f_y + GRAVITY_MPS2 * cos(theta) * sin(phi)) / v - omega[2] * ca
                + omega[0] * sa
                - leak * beta;
            beta + self.dt_s * beta_rate
        } else {
            beta * (1.0 - leak * self.dt_s).max(0.0)
        };
        self.sideslip_est_rad = finite_or(next, 0.0).clamp(-SIDESLIP_LIMIT_RAD, SIDESLIP_LIMIT_RAD);
    }

    /// One step (module header).
    pub fn step(&mut self, input: &InnerLoopInput) -> InnerLoopOutput {
        let airspeed_valid = input.airspeed_mps.is_finite();
        if airspeed_valid {
            self.airspeed_mps = input.airspeed_mps.max(0.0);
        }
        if crate::plausible_alpha(input.alpha_rad) {
            self.propeller_alpha_rad = input.alpha_rad;
        }
        let sat = self.saturated;
        let omega = &input.omega_b_radps;
        self.rate.hold_observer(self.allocation_unconverged);
        let (rate, attitude_ref, attitude_valid) = match input.mode {
            InnerMode::Attitude => {
                if self.mode != InnerMode::Attitude {
                    self.attitude.reset(
                        finite_or(input.attitude_rad[0], 0.0),
                        finite_or(input.attitude_rad[1], 0.0),
                        finite_or(omega[2], 0.0),
                    );
                }
                let a = self.attitude.update(
                    [input.command[0], input.command[1]],
                    input.command[2],
                    input.attitude_rad,
                    self.airspeed_mps,
                    &sat,
                );
                self.rate.track(&a.rate_ref_radps);
                let r = self.rate.regulate(
                    &a.rate_ref_radps,
                    &a.accel_ref_radps2,
                    &a.jerk_ref_radps3,
                    omega,
                    &sat,
                );
                (r, a.attitude_ref_rad, a.attitude_valid)
            }
            InnerMode::Rate => {
                let command = self.coordinated_rate_command(input);
                let r = self.rate.update(&command, omega, &sat);
                let valid = [
                    input.attitude_rad[0].is_finite(),
                    input.attitude_rad[1].is_finite(),
                ];
                (r, input.attitude_rad, valid)
            }
        };
        self.mode = input.mode;

        let w = Vector3::new(
            if rate.rate_valid[0] {
                omega[0]
            } else {
                rate.rate_ref_radps[0]
            },
            if rate.rate_valid[1] {
                omega[1]
            } else {
                rate.rate_ref_radps[1]
            },
            if rate.rate_valid[2] {
                omega[2]
            } else {
                rate.rate_ref_radps[2]
            },
        );
        self.update_sideslip(input, &w);
        // Cancel the airframe's rate damping.
        let d = &self.params.damping;
        let veh = &self.params.vehicle;
        let q_v = 0.25 * veh.density_kgpm3 * self.airspeed_mps * veh.reference_area_m2;
        let damping = Vector3::new(
            q_v * veh.span_m
                * veh.span_m
                * (d.coefficients[0] * w[0] + d.cross_coefficients[0] * w[2]),
            q_v * veh.chord_m * veh.chord_m * d.coefficients[1] * w[1],
            q_v * veh.span_m
                * veh.span_m
                * (d.cross_coefficients[1] * w[0] + d.coefficients[2] * w[2]),
        );
        // The pitch stiffness against α at the first valid α after engagement.
        let mut stiffness = 0.0;
        if crate::plausible_alpha(input.alpha_rad) {
            if !self.alpha_trim_rad.is_finite() {
                self.alpha_trim_rad = input.alpha_rad;
            }
            stiffness = 2.0
                * q_v
                * self.airspeed_mps
                * veh.chord_m
                * d.pitch_stiffness_per_rad
                * (input.alpha_rad - self.alpha_trim_rad);
        }
        let yaw_stiffness = 2.0
            * q_v
            * self.airspeed_mps
            * veh.span_m
            * d.yaw_stiffness_per_rad
            * self.sideslip_est_rad;
        let excitation = Vector3::new(
            finite_or(input.excitation_nm[0], 0.0),
            finite_or(input.excitation_nm[1], 0.0),
            finite_or(input.excitation_nm[2], 0.0),
        );
        let moment = rate.moment_request_b_nm
            - (damping + Vector3::new(0.0, stiffness, yaw_stiffness)) * d.fraction
            + self.moment_offset_nm
            + excitation;

        let request = VirtualControls::new(
            moment[0],
            moment[1],
            moment[2],
            input.force_request_n[0],
            input.force_request_n[1],
        );
        // A failed motor makes no thrust, whatever it was last commanded.
        for i in 0..MAX_ENGINES {
            if input.failed[i] {
                self.limits.position[i] = 0.0;
            }
        }
        let u0 = self.limits.position;
        for i in 0..ACTUATORS {
            let unused = if i < TILT_OFFSET {
                i >= veh.engine_count
            } else if i < SURFACE_OFFSET {
                i - TILT_OFFSET >= veh.engine_count
            } else {
                i - SURFACE_OFFSET >= veh.surface_count
            };
            self.limits.failed[i] = unused || input.failed[i];
            self.limits.preferred[i] = if i < TILT_OFFSET {
                finite_or(input.preferred_speed_revps[i], u0[i])
            } else if i < SURFACE_OFFSET {
                finite_or(input.preferred_tilt_rad[i - TILT_OFFSET], u0[i])
            } else {
                0.0
            };
        }
        // Linearized at the last step's commands, the rotor speeds replaced by their
        // estimate through the motor lag; the rate limits stay around the commands.
        let mut u_lin = u0;
        for i in 0..MAX_ENGINES {
            let n = &mut self.speed_est_revps[i];
            *n = finite_or(*n + self.speed_est_gain * (u0[i] - *n), u0[i]);
            u_lin[i] = *n;
        }
        let op = self.operating_point(&u_lin);
        let v_lin = self.params.vehicle.evaluate(&op, &mut self.b);
        // Allocated as an increment about the linearization point (the rotor moments in
        // `B u_lin` are large and cancel; single precision would lose the increment).
        let increment: SVector<Real, VIRTUAL_CONTROLS> = request - v_lin;
        let out: Allocation<VIRTUAL_CONTROLS, ACTUATORS> =
            self.allocator
                .allocate_about(&self.b, &increment, &u_lin, &self.limits, self.dt_s);
        self.limits.position = out.command;
        self.allocation_unconverged = out.status != AllocationStatus::Converged;
        // `B (u − u_lin)`, from the allocator (its columns that are not finite left out).
        let achieved = v_lin + out.achieved;
        let mut saturated = [false; 3];
        for k in 0..3 {
            let miss = (request[k] - achieved[k]).abs();
            saturated[k] = request[k].is_finite()
                && miss > SATURATION_FRACTION * request[k].abs() + SATURATION_FLOOR_NM;
        }
        self.saturated = saturated;

        let mut speed = [0.0; MAX_ENGINES];
        let mut tilt = [0.0; MAX_ENGINES];
        let mut surface = [0.0; MAX_SURFACES];
        for i in 0..MAX_ENGINES {
            speed[i] = out.command[i];
            tilt[i] = out.command[TILT_OFFSET + i];
        }
        for j in 0..MAX_SURFACES {
            surface[j] = out.command[SURFACE_OFFSET + j];
        }
        InnerLoopOutput {
            speed_cmd_revps: speed,
            tilt_cmd_rad: tilt,
            surface_cmd_rad: surface,
            request,
            achieved,
            rate,
            attitude_ref_rad: attitude_ref,
            status: InnerLoopStatus {
                allocation: out.status,
                iterations: out.iterations,
                rate_valid: rate.rate_valid,
                attitude_valid,
                airspeed_valid,
                saturated,
            },
            sideslip_est_rad: self.sideslip_est_rad,
        }
    }
}
