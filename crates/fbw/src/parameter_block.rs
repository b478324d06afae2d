//! The parameter block: the cascade's parameters and sample period as the bytes a flight
//! computer keeps in its own flash sector, checked at start-up.
//!
//! ```text
//! offset  size  field
//!      0     4  magic  "TSFB"
//!      4     4  layout version (u32 LE) = PARAMETER_LAYOUT_VERSION
//!      8     4  payload length in bytes (u32 LE) = 8 × PAYLOAD_VALUES
//!     12     4  CRC-32 of the payload (u32 LE; IEEE 802.3, reflected 0xEDB88320,
//!               initial and final XOR 0xFFFFFFFF: the CRC of zip, PNG and Ethernet)
//!     16     …  payload: PAYLOAD_VALUES values, each an IEEE-754 f64 LE
//! ```
//! The payload is every field of [`CascadeParams`] in declaration order, then the sample
//! period \[s\]: reals as they are, counts, iteration caps, flags and the mode as whole
//! numbers, vectors and arrays element by element (matrices column by column), every
//! array at its full capacity (unused engines, surfaces and schedule points as zeros) and
//! the velocity level's parameters after a presence flag (zeros when absent), so the
//! layout has one length. Values are f64 whatever [`Real`] is: a single-precision
//! build rounds them once, on reading.
//!
//! [`read`] refuses a block with the wrong magic, version or length, a checksum
//! mismatch, a count, flag or mode that is not one of its values, or parameters the
//! cascade rejects ([`Cascade::new`](crate::cascade::Cascade::new)); each refusal has
//! its [`status code`](ParameterBlockError::code). A flight computer that gets an error
//! outputs [`SAFE_STATE`] instead of flying.
use crate::attitude_level::AttitudeLevelParams;
use crate::cascade::{Cascade, CascadeMode, CascadeParams};
use crate::effectiveness::{EngineModel, SurfaceModel, VehicleModel};
use crate::inner_loop::{AllocationParams, DampingParams, InnerLoopParams, SurfaceScheduleParams};
use crate::math::Real;
use crate::rate_level::RateLevelParams;
use crate::reference_model::ReferenceModelParams;
use crate::velocity_level::{
    SchedulePoint, TransitionSchedule, VelocityLevelParams, MAX_SCHEDULE_POINTS,
};
use crate::wire::{walk_fields, whole, Counter, Reader, Walk, Walker, Writer};
use crate::{FbwError, PARAMETER_LAYOUT_VERSION};
use core::fmt;

/// The block's first four bytes.
pub const MAGIC: [u8; 4] = *b"TSFB";
/// Bytes before the payload.
pub const HEADER_BYTES: usize = 16;

/// The actuator commands of a flight computer without valid parameters: every rotor-speed
/// command 0 (motors stopped), every tilt and surface commanded to 0 rad.
pub const SAFE_STATE: [Real; crate::effectiveness::ACTUATORS] =
    [0.0; crate::effectiveness::ACTUATORS];

/// Why a block was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParameterBlockError {
    /// Shorter than its header.
    Truncated {
        /// Bytes given.
        bytes: usize,
    },
    /// The first four bytes are not [`MAGIC`].
    BadMagic {
        /// The bytes found.
        found: [u8; 4],
    },
    /// A layout version this build does not read.
    UnsupportedVersion {
        /// The version found.
        found: u32,
    },
    /// The declared payload length, or the bytes present, differ from the layout's.
    LengthMismatch {
        /// Declared in the header.
        declared: usize,
        /// Present after the header.
        present: usize,
        /// The layout's.
        expected: usize,
    },
    /// The payload's CRC-32 differs from the header's.
    ChecksumMismatch {
        /// In the header.
        stored: u32,
        /// Of the payload.
        computed: u32,
    },
    /// A count, flag or mode that is not one of its values.
    InvalidValue {
        /// Index of the value in the payload.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The cascade rejected the parameters.
    Rejected(FbwError),
    /// The output buffer of [`write()`] is too small.
    BufferTooSmall {
        /// Bytes needed.
        needed: usize,
    },
}

impl ParameterBlockError {
    /// The start-up status code of this refusal (0 is reserved for success).
    pub fn code(&self) -> u8 {
        match self {
            Self::Truncated { .. } => 2,
            Self::BadMagic { .. } => 3,
            Self::UnsupportedVersion { .. } => 4,
            Self::LengthMismatch { .. } => 5,
            Self::ChecksumMismatch { .. } => 6,
            Self::InvalidValue { .. } => 7,
            Self::Rejected(_) => 8,
            Self::BufferTooSmall { .. } => 9,
        }
    }
}

impl fmt::Display for ParameterBlockError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Truncated { bytes } => {
                write!(f, "{bytes} bytes, shorter than the {HEADER_BYTES}-byte header")
            }
            Self::BadMagic { found } => {
                write!(f, "magic \"{}\", expected \"TSFB\"", found.escape_ascii())
            }
            Self::UnsupportedVersion { found } => write!(
                f,
                "layout version {found}, this build reads {PARAMETER_LAYOUT_VERSION}"
            ),
            Self::LengthMismatch {
                declared,
                present,
                expected,
            } => write!(
                f,
                "payload of {declared} bytes declared and {present} present, the layout has {expected}"
            ),
            Self::ChecksumMismatch { stored, computed } => write!(
                f,
                "checksum {stored:#010x} in the header, {computed:#010x} computed"
            ),
            Self::InvalidValue { index, value } => {
                write!(f, "payload value {index} is {value}, not one of its values")
            }
            Self::Rejected(e) => write!(f, "parameters rejected: {e}"),
            Self::BufferTooSmall { needed } => write!(f, "the block needs {needed} bytes"),
        }
    }
}

/// CRC-32 (IEEE 802.3, reflected) of `bytes`, bit by bit (no table: a block is read once).
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFF_u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            let mask = (crc & 1).wrapping_neg();
            crc = (crc >> 1) ^ (0xEDB8_8320 & mask);
        }
    }
    !crc
}

impl Walk for CascadeMode {
    fn walk<W: Walker>(&mut self, w: &mut W) {
        let tag = match self {
            Self::Rate => 0,
            Self::Attitude => 1,
            Self::Velocity => 2,
        };
        *self = match whole(w, tag, 2) {
            0 => Self::Rate,
            2 => Self::Velocity,
            _ => Self::Attitude,
        };
    }
}

impl Walk for Option<VelocityLevelParams> {
    // Out of line, here and below: inlined into one frame, the temporaries of the whole
    // walk took 20 KiB of a flight computer's stack.
    #[inline(never)]
    fn walk<W: Walker>(&mut self, w: &mut W) {
        let mut present = self.is_some();
        present.walk(w);
        let mut p = self.unwrap_or_default();
        p.walk(w);
        *self = present.then_some(p);
    }
}

impl Walk for TransitionSchedule {
    #[inline(never)]
    fn walk<W: Walker>(&mut self, w: &mut W) {
        let mut points = [SchedulePoint::default(); MAX_SCHEDULE_POINTS];
        let mut len = self.points().len();
        points[..len].copy_from_slice(self.points());
        len.walk(w);
        points.walk(w);
        // A schedule that breaks its rules is refused with the cascade's parameters (an
        // empty one, which the velocity level rejects).
        *self =
            TransitionSchedule::new(&points[..len.min(MAX_SCHEDULE_POINTS)]).unwrap_or_default();
    }
}

walk_fields! {
    CascadeParams {
        mode, inner, velocity, rate_limit_radps, attitude_limit_rad,
        airspeed_filter_time_constant_s, airspeed_observer_radps,
    }
    InnerLoopParams {
        vehicle, rate, attitude, allocation, surfaces, damping, rate_turn_coordination,
        rate_turn_coordination_bank_s,
    }
    VehicleModel {
        engines, engine_count, surfaces, surface_count, cg_b_m, reference_area_m2, span_m,
        chord_m, density_kgpm3,
    }
    EngineModel {
        pivot_b_m, pylon_b_m, tilt_axis_b, thrust_axis_b, diameter_m, thrust_coefficients,
        power_coefficients, advance_ratio_max, spin_sign, speed_min_revps, speed_max_revps,
        speed_rate_revps2, tilt_min_rad, tilt_max_rad, tilt_rate_radps, thrust_offset_gain,
        h_force_coefficient,
    }
    SurfaceModel { moment_coefficients_per_rad, lift_per_rad, min_rad, max_rad, rate_radps }
    RateLevelParams {
        inertia_kgm2, reference, kp_per_s, ki_per_s2, integrator_limit_radps2,
        actuator_lag_s, disturbance_bandwidth_radps,
    }
    AttitudeLevelParams {
        reference, kp_per_s, ki_per_s2, integrator_limit_radps, turn_coordination_speed_mps,
        rate_loop_lag_s, command_filter_s,
    }
    ReferenceModelParams { natural_frequency_radps, damping_ratio, command_limit }
    AllocationParams {
        virtual_weights, speed_weight_per_revps, tilt_weight_per_rad, surface_weight_per_rad,
        gamma, max_iterations, motor_lag_s,
    }
    SurfaceScheduleParams { pitot_noise_variance_m2ps2, min_airspeed_mps, fade_width_mps }
    DampingParams {
        coefficients, cross_coefficients, pitch_stiffness_per_rad, yaw_stiffness_per_rad,
        sideslip_leak_per_s, fraction,
    }
    VelocityLevelParams {
        mass_kg, gravity_mps2, airspeed_observer_radps, pitot_min_airspeed_mps,
        climb_observer_radps, airspeed_ref_time_constant_s, airspeed_accel_limit_mps2,
        airspeed_decel_limit_mps2, airspeed_ref_lead_mps, airspeed_jerk_limit_mps3,
        airspeed_gains, climb_limits_mps, climb_accel_limit_mps2, climb_gains,
        inversion_filter_s, actuator_lag_s, pitch_gain_radps, pitch_brake_gain_radps,
        backward_force_ratio, pitch_washout_s, pitch_correction_limit_rad,
        integrator_limit_mps2, pitch_correction_down_limit_rad, pitch_brake_limit_rad,
        alpha_limit_rad, cruise_force_z_band, cruise_force_z_band_time_constant_s, schedule,
    }
    SchedulePoint { airspeed_mps, tilt_rad, pitch_rad, force_z_n, airframe_share, speed_revps }
}

/// What the block holds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlightParameters {
    /// The cascade's parameters.
    pub cascade: CascadeParams,
    /// Its sample period \[s\].
    pub dt_s: Real,
}

walk_fields! {
    FlightParameters { cascade, dt_s }
}

/// Values in the payload.
pub fn payload_values() -> usize {
    let mut c = Counter(0);
    FlightParameters::default().walk(&mut c);
    c.0
}

/// Bytes of a whole block.
pub fn block_bytes() -> usize {
    HEADER_BYTES + 8 * payload_values()
}

fn u32_le(b: &[u8]) -> u32 {
    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
}

/// Writes the block of `params` into `out`; returns its length in bytes.
pub fn write(params: &FlightParameters, out: &mut [u8]) -> Result<usize, ParameterBlockError> {
    let needed = block_bytes();
    let Some(block) = out.get_mut(..needed) else {
        return Err(ParameterBlockError::BufferTooSmall { needed });
    };
    let (header, payload) = block.split_at_mut(HEADER_BYTES);
    let mut p = *params;
    p.walk(&mut Writer {
        out: payload,
        at: 0,
    });
    header[0..4].copy_from_slice(&MAGIC);
    header[4..8].copy_from_slice(&PARAMETER_LAYOUT_VERSION.to_le_bytes());
    header[8..12].copy_from_slice(&((needed - HEADER_BYTES) as u32).to_le_bytes());
    header[12..16].copy_from_slice(&crc32(payload).to_le_bytes());
    Ok(needed)
}

/// Reads and checks a block (module header); the parameters are returned only when the
/// cascade accepts them.
pub fn read(block: &[u8]) -> Result<FlightParameters, ParameterBlockError> {
    if block.len() < HEADER_BYTES {
        return Err(ParameterBlockError::Truncated { bytes: block.len() });
    }
    let (header, payload) = block.split_at(HEADER_BYTES);
    let found = [header[0], header[1], header[2], header[3]];
    if found != MAGIC {
        return Err(ParameterBlockError::BadMagic { found });
    }
    let version = u32_le(&header[4..8]);
    if version != PARAMETER_LAYOUT_VERSION {
        return Err(ParameterBlockError::UnsupportedVersion { found: version });
    }
    let declared = u32_le(&header[8..12]) as usize;
    let expected = 8 * payload_values();
    if declared != expected || payload.len() != expected {
        return Err(ParameterBlockError::LengthMismatch {
            declared,
            present: payload.len(),
            expected,
        });
    }
    let stored = u32_le(&header[12..16]);
    let computed = crc32(payload);
    if stored != computed {
        return Err(ParameterBlockError::ChecksumMismatch { stored, computed });
    }
    let mut params = FlightParameters::default();
    let mut reader = Reader {
        payload,
        at: 0,
        invalid: None,
    };
    params.walk(&mut reader);
    if let Some((index, value)) = reader.invalid {
        return Err(ParameterBlockError::InvalidValue { index, value });
    }
    validate(&params)?;
    Ok(params)
}

/// The cascade's own check of the parameters (out of line: the cascade it builds is
/// dropped at once, and its frame with it).
#[inline(never)]
fn validate(params: &FlightParameters) -> Result<(), ParameterBlockError> {
    Cascade::new(params.cascade, params.dt_s)
        .map(|_| ())
        .map_err(ParameterBlockError::Rejected)
}
