//! A flight recorded step by step for back-to-back replay (processor-in-the-loop): the
//! cascade's engagement, then every step's sensors, pilot inputs and the actuator
//! commands the recording flight computer gave. A second flight computer (the firmware)
//! replays the inputs through its own [`Cascade`](crate::cascade::Cascade) and its
//! commands are compared with the recorded ones.
//!
//! ```text
//! offset  size  field
//!      0     4  magic "TSFR"
//!      4     4  version (u32 LE) = VERSION
//!      8     4  steps (u32 LE)
//!     12     4  bytes per step (u32 LE) = step_bytes()
//!     16     …  the engagement (CascadeEngagement), engagement_bytes()
//!      …     …  steps × (CascadeSensors, CascadePilot, commands [ACTUATORS])
//! ```
//! Values in the wire format of [`crate::parameter_block`] (f64 LE, field by field).
//! Commands are the actuator vector: rotor speeds, tilts, surfaces.
use crate::cascade::{CascadeEngagement, CascadeOutput, CascadePilot, CascadeSensors};
use crate::effectiveness::{ACTUATORS, MAX_ENGINES, MAX_SURFACES, SURFACE_OFFSET, TILT_OFFSET};
use crate::math::Real;
use crate::wire::{walk_fields, Counter, Reader, Walk, Walker, Writer};
use core::fmt;

/// The record's first four bytes.
pub const MAGIC: [u8; 4] = *b"TSFR";
/// Version of the layout.
pub const VERSION: u32 = 1;
/// Bytes before the engagement.
pub const HEADER_BYTES: usize = 16;

/// One recorded step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RecordedStep {
    /// The sensors (NaN where invalid).
    pub sensors: CascadeSensors,
    /// The pilot's inputs.
    pub pilot: CascadePilot,
    /// The commands the recording gave: speeds \[rev/s\], tilts \[rad\], surfaces \[rad\].
    pub commands: [Real; ACTUATORS],
}

walk_fields! {
    RecordedStep { sensors, pilot, commands }
    CascadeSensors {
        omega_b_radps, euler_rad, specific_force_b_mps2, pitot_mps, baro_altitude_m,
        gps_v_ned_mps, alpha_rad,
    }
    CascadePilot { stick, airspeed_mps, climb_mps, tilt_rad, failed }
    CascadeEngagement { actuators, attitude_rad, airspeed_mps, altitude_m }
}

/// Why a record was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RecordError {
    /// Fewer bytes than the part read needs.
    Truncated {
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        bytes: usize,
    },
    /// Not a flight record.
    BadMagic,
    /// A version this build does not read.
    UnsupportedVersion {
        /// The version found.
        found: u32,
    },
    /// Steps of another size than this build's.
    StepSizeMismatch {
        /// In the header.
        declared: usize,
        /// This build's.
        expected: usize,
    },
    /// A flag that is neither 0 nor 1.
    InvalidValue {
        /// Index of the value in the part read.
        index: usize,
        /// The value.
        value: f64,
    },
}

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Truncated { needed, bytes } => {
                write!(f, "{bytes} bytes where {needed} are needed")
            }
            Self::BadMagic => write!(f, "not a flight record (magic is not \"TSFR\")"),
            Self::UnsupportedVersion { found } => {
                write!(f, "record version {found}, this build reads {VERSION}")
            }
            Self::StepSizeMismatch { declared, expected } => {
                write!(f, "steps of {declared} bytes, this build's are {expected}")
            }
            Self::InvalidValue { index, value } => {
                write!(f, "value {index} is {value}, not one of its values")
            }
        }
    }
}

fn bytes_of<T: Walk + Default>() -> usize {
    let mut c = Counter(0);
    T::default().walk(&mut c);
    8 * c.0
}

/// Bytes of the engagement.
pub fn engagement_bytes() -> usize {
    bytes_of::<CascadeEngagement>()
}

/// Bytes of one step.
pub fn step_bytes() -> usize {
    bytes_of::<RecordedStep>()
}

fn write_value<T: Walk + Copy>(
    value: &T,
    out: &mut [u8],
    bytes: usize,
) -> Result<usize, RecordError> {
    if out.len() < bytes {
        return Err(RecordError::Truncated {
            needed: bytes,
            bytes: out.len(),
        });
    }
    let mut v = *value;
    v.walk(&mut Writer { out, at: 0 });
    Ok(bytes)
}

fn read_value<T: Walk + Default>(bytes: &[u8], needed: usize) -> Result<T, RecordError> {
    if bytes.len() < needed {
        return Err(RecordError::Truncated {
            needed,
            bytes: bytes.len(),
        });
    }
    let mut v = T::default();
    let mut r = Reader {
        payload: &bytes[..needed],
        at: 0,
        invalid: None,
    };
    v.walk(&mut r);
    match r.invalid {
        Some((index, value)) => Err(RecordError::InvalidValue { index, value }),
        None => Ok(v),
    }
}

/// Writes the header of a record of `steps` steps; returns its length.
pub fn write_header(steps: u32, out: &mut [u8]) -> Result<usize, RecordError> {
    let Some(h) = out.get_mut(..HEADER_BYTES) else {
        return Err(RecordError::Truncated {
            needed: HEADER_BYTES,
            bytes: out.len(),
        });
    };
    h[0..4].copy_from_slice(&MAGIC);
    h[4..8].copy_from_slice(&VERSION.to_le_bytes());
    h[8..12].copy_from_slice(&steps.to_le_bytes());
    h[12..16].copy_from_slice(&(step_bytes() as u32).to_le_bytes());
    Ok(HEADER_BYTES)
}

/// Checks a header; returns the number of steps.
pub fn read_header(bytes: &[u8]) -> Result<u32, RecordError> {
    let Some(h) = bytes.get(..HEADER_BYTES) else {
        return Err(RecordError::Truncated {
            needed: HEADER_BYTES,
            bytes: bytes.len(),
        });
    };
    let u32_at = |k: usize| u32::from_le_bytes([h[k], h[k + 1], h[k + 2], h[k + 3]]);
    if h[0..4] != MAGIC {
        return Err(RecordError::BadMagic);
    }
    if u32_at(4) != VERSION {
        return Err(RecordError::UnsupportedVersion { found: u32_at(4) });
    }
    if u32_at(12) as usize != step_bytes() {
        return Err(RecordError::StepSizeMismatch {
            declared: u32_at(12) as usize,
            expected: step_bytes(),
        });
    }
    Ok(u32_at(8))
}

/// Writes the engagement; returns its length.
pub fn write_engagement(e: &CascadeEngagement, out: &mut [u8]) -> Result<usize, RecordError> {
    write_value(e, out, engagement_bytes())
}

/// Reads the engagement.
pub fn read_engagement(bytes: &[u8]) -> Result<CascadeEngagement, RecordError> {
    read_value(bytes, engagement_bytes())
}

/// Writes one step; returns its length.
pub fn write_step(step: &RecordedStep, out: &mut [u8]) -> Result<usize, RecordError> {
    write_value(step, out, step_bytes())
}

/// Reads one step.
pub fn read_step(bytes: &[u8]) -> Result<RecordedStep, RecordError> {
    read_value(bytes, step_bytes())
}

/// The actuator vector of a step's output (speeds, tilts, surfaces).
pub fn commands(out: &CascadeOutput) -> [Real; ACTUATORS] {
    let mut u = [0.0; ACTUATORS];
    u[..MAX_ENGINES].copy_from_slice(&out.inner.speed_cmd_revps);
    u[TILT_OFFSET..TILT_OFFSET + MAX_ENGINES].copy_from_slice(&out.inner.tilt_cmd_rad);
    u[SURFACE_OFFSET..SURFACE_OFFSET + MAX_SURFACES].copy_from_slice(&out.inner.surface_cmd_rad);
    u
}

/// Writes a trace of commands (one step's actuator vector, f64 LE); returns its length.
pub fn write_commands(u: &[Real; ACTUATORS], out: &mut [u8]) -> Result<usize, RecordError> {
    write_value(u, out, 8 * ACTUATORS)
}

/// Reads one step's actuator vector of a trace.
pub fn read_commands(bytes: &[u8]) -> Result<[Real; ACTUATORS], RecordError> {
    read_value(bytes, 8 * ACTUATORS)
}

/// The largest difference of the commands `u` from `reference`, `|u − r| / max(|r|, 1)`
/// (rev/s for the rotor speeds, rad for tilts and surfaces), with its actuator.
/// Actuators whose reference is NaN (not recorded: a flight in the loop) are left out,
/// so `None` when none is recorded; a NaN command is the largest difference.
pub fn command_difference(
    u: &[Real; ACTUATORS],
    reference: &[Real; ACTUATORS],
) -> Option<(Real, usize)> {
    let mut worst: Option<(Real, usize)> = None;
    for (i, (a, r)) in u.iter().zip(reference).enumerate() {
        if r.is_nan() {
            continue;
        }
        let d = (a - r).abs() / r.abs().max(1.0);
        if worst.is_none_or(|(w, _)| d > w || d.is_nan()) {
            worst = Some((d, i));
        }
    }
    worst
}

/// [`command_difference`] over two traces, step by step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceDifference {
    /// The largest difference (0 when nothing was compared).
    pub largest: Real,
    /// Its step.
    pub step: usize,
    /// Its actuator.
    pub actuator: usize,
    /// The first step whose difference is above the threshold (or NaN).
    pub first_above: Option<usize>,
}

/// The largest [`command_difference`] of trace `a` from trace `b` (over their common
/// steps), and the first step above `threshold`.
pub fn trace_difference(
    a: &[[Real; ACTUATORS]],
    b: &[[Real; ACTUATORS]],
    threshold: Real,
) -> TraceDifference {
    let mut t = TraceDifference {
        largest: 0.0,
        step: 0,
        actuator: 0,
        first_above: None,
    };
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        let Some((d, i)) = command_difference(x, y) else {
            continue;
        };
        if d > t.largest || d.is_nan() {
            (t.largest, t.step, t.actuator) = (d, k, i);
        }
        if t.first_above.is_none() && !(d <= threshold) {
            t.first_above = Some(k);
        }
    }
    t
}
