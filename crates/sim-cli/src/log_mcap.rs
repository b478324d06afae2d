//! Run logs in MCAP: one file per run, messages on channels declared up front, each with a
//! self-describing schema, so that Foxglove, the `mcap` command line tool and any MCAP
//! reader can open them without tiltsim:
//! - the channels written at the logging rate (`/state`, `/forces`, `/actuators`,
//!   `/sensors`, `/pilot`, `/controller`, `/tf`, `/pose`) are **protobuf** (`protobuf`
//!   schema and message encoding): the schema of tiltsim's channels is a
//!   `FileDescriptorSet` of one file `tiltsim.proto` (package `tiltsim`,
//!   [`proto_schema`], field tables such as [`STATE_TYPE`], wire format in
//!   [`crate::protobuf_wire`]); `/tf` and `/pose` have Foxglove's own schemas
//!   ([`frame_transform_schema`], [`pose_in_frame_schema`]: the files
//!   `foxglove/FrameTransform.proto`, `foxglove/PoseInFrame.proto` and those they import,
//!   `google/protobuf/timestamp.proto` among them). Numbers are IEEE doubles as computed,
//!   NaN and ±inf included; every field is written, zeros too.
//! - the others (`/events`, channels declared with [`LogOptions::channel`]) are **JSON**
//!   with a JSON Schema (`jsonschema`, `json`).
//!
//! Binary doubles make the messages about half the size of their JSON text and cost
//! almost nothing to format; [`crate::read_mcap`] decodes both encodings into the same
//! columns (`/tf`'s time as `timestamp.seconds` and `timestamp.nanos`, the fields of
//! `google.protobuf.Timestamp`).
//!
//! # Layout of a log
//! - **Header** (`library` = `tiltsim <version>`), then every schema and channel (in a
//!   first chunk of their own, which holds no message), then the
//!   [`Metadata`](https://mcap.dev/spec#metadata-op0x0c) records of the run, all flushed to
//!   the file before the first message:
//!   - `tiltsim`: `version` (tiltsim's), `log_format` ([`LOG_FORMAT`]), `frames` (the
//!     frame conventions below, as text);
//!   - `scenario`: `path`, `text` (the scenario file as read);
//!   - `aircraft`: `path`, `text` (the aircraft file as read);
//!   - `run`: the free key/values of [`RunMetadata::extra`];
//!   - further records written with [`RunLog::log_metadata`] during or after the run.
//! - **Channels** (topic, schema name): `/state` `tiltsim.State`, `/forces`
//!   `tiltsim.Forces`, `/actuators` `tiltsim.Actuators`, `/sensors` `tiltsim.Sensors`,
//!   `/controller` `tiltsim.Controller`, `/pilot` `tiltsim.Pilot`, `/events`
//!   `tiltsim.Event`, `/tf` `foxglove.FrameTransform`, `/pose` `foxglove.PoseInFrame`,
//!   plus any declared with [`LogOptions::channel`]. Every tiltsim message carries
//!   `time_s`, the simulation time \[s\] (field 1 of the protobuf messages). Field names
//!   carry their units; the JSON Schemas also describe each field.
//! - **Messages**: log time = publish time = simulation time in integer nanoseconds
//!   (rounded); sequence numbers count per channel from 0. Non-finite numbers are written
//!   as they are in protobuf and as `null` in JSON (JSON has no NaN).
//! - **Chunks**, zstd-compressed. A chunk is closed (and the file flushed to the operating
//!   system) before a message whose time is at least [`LogOptions::chunk_period_s`]
//!   (default 0.5 s of simulated time) past the chunk's first message, or once the chunk
//!   holds [`LogOptions::chunk_max_messages`] messages (default 5000) or about
//!   [`LogOptions::chunk_max_bytes`] uncompressed bytes (default 1 MiB). A chunk therefore
//!   holds whole time steps unless a size bound cuts one. A process killed at any instant
//!   (SIGKILL, power cut aside) loses at most the chunk being filled: everything before it is
//!   complete, compressed and indexed in the file. [`RunLog::flush`] closes a chunk on demand.
//! - **Summary** (statistics, chunk and metadata indexes) and footer, written by
//!   [`RunLog::finish`] or, when the caller did not call it (an error, a panic unwinding),
//!   by `Drop`. A log without a summary is still readable up to its last complete chunk
//!   ([`crate::read_mcap`]).
//!
//! The log is written in place at its path (not through a temporary file and a rename) so
//! that a run killed mid-way leaves what it had logged where the user looks for it.
//!
//! # Frames
//! tiltsim: Earth NED (x north, y east, z down), body FRD (x forward, y right, z down),
//! Hamilton quaternions scalar first, `q_nb` rotates body vectors into NED. `/state`,
//! `/forces`, `/actuators` and `/sensors` use these frames.
//!
//! Foxglove's 3-D panel is z-up (ROS REP 103 habits), so `/tf` and `/pose` are converted
//! ([`to_foxglove_pose`]): the parent frame `world` is ENU with the NED origin (x east,
//! y north, z up) and the child `base_link` is FLU (x forward, y left, z up):
//! `p_world = (E, N, -D)` and `C_world_base = T · C_nb · F` with
//! `T = [[0,1,0],[1,0,0],[0,0,-1]]` (NED → ENU) and `F = diag(1,-1,-1)` (FLU → FRD),
//! i.e. `q_world_base = q_T ⊗ q_nb ⊗ q_F` with `q_T = (0, 1/√2, 1/√2, 0)`,
//! `q_F = (0, 1, 0, 0)`, which is `(w,x,y,z) = ((w+z), (x+y), (x-y), (w-z)) / √2` of
//! `q_nb = (w,x,y,z)`. Foxglove writes quaternions as `{x, y, z, w}`.
use crate::error::{Error, Result};
use crate::protobuf_wire::{
    file_descriptor_set, file_descriptor_set_of, Encoder, Field, Kind, MessageType, ProtoFile,
};
use mcap::records::{MessageHeader, Metadata};
use mcap::{McapError, WriteOptions, Writer};
use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Version of the log layout (channels, schemas, metadata names) written in the `tiltsim`
/// metadata record. Raised when a field is renamed or removed or an encoding changes
/// (3: `/tf` and `/pose` in protobuf with Foxglove's schemas, their time a
/// `google.protobuf.Timestamp`; 2: the other channels written at the logging rate in
/// protobuf, `/tf` and `/pose` in JSON with `timestamp.sec`/`nsec`; 1 had every channel in
/// JSON).
pub const LOG_FORMAT: &str = "3";

/// Schema encoding of the JSON channels.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// Message encoding of the JSON channels.
pub const MESSAGE_ENCODING: &str = "json";
/// Schema encoding of the protobuf channels (`/state`, `/forces`, `/actuators`,
/// `/sensors`, `/pilot`, `/controller`, `/tf`, `/pose`): a serialized `FileDescriptorSet`.
pub const PROTO_SCHEMA_ENCODING: &str = "protobuf";
/// Message encoding of the protobuf channels.
pub const PROTO_MESSAGE_ENCODING: &str = "protobuf";

/// Topics of the standard channels.
pub mod topic {
    /// Aircraft state ([`super::StateRecord`]).
    pub const STATE: &str = "/state";
    /// Loads by component ([`super::ForcesRecord`]).
    pub const FORCES: &str = "/forces";
    /// Actuator commands and positions ([`super::ActuatorsRecord`]).
    pub const ACTUATORS: &str = "/actuators";
    /// Sensor outputs ([`super::SensorsRecord`]).
    pub const SENSORS: &str = "/sensors";
    /// Controller internals, named numbers ([`super::RunLog::log_controller`]).
    pub const CONTROLLER: &str = "/controller";
    /// Pilot inputs ([`super::PilotRecord`]).
    pub const PILOT: &str = "/pilot";
    /// Events: failures, criteria, warnings ([`super::RunLog::log_event`]).
    pub const EVENTS: &str = "/events";
    /// `foxglove.FrameTransform` world → base_link, from `/state`.
    pub const TF: &str = "/tf";
    /// `foxglove.PoseInFrame` in `world`, from `/state`.
    pub const POSE: &str = "/pose";
}

/// The parent frame of `/tf` and the frame of `/pose` (ENU, z up).
pub const WORLD_FRAME: &str = "world";
/// The child frame of `/tf` (the aircraft, FLU).
pub const BODY_FRAME: &str = "base_link";

const FRAMES_TEXT: &str = "state/forces/actuators/sensors: Earth NED (x north, y east, z \
down), body FRD (x forward, y right, z down), quaternions Hamilton scalar first (w,x,y,z), \
q_nb rotates body vectors into NED, Euler 3-2-1 (yaw, pitch, roll); /tf and /pose: world = \
ENU (x east, y north, z up) at the NED origin, base_link = FLU (x forward, y left, z up), \
quaternion {x,y,z,w}: p_world = (E, N, -D), q_world_base = q_T * q_nb * q_F with q_T = \
(0, 1/sqrt2, 1/sqrt2, 0), q_F = (0, 1, 0, 0)";

// ---------------------------------------------------------------------------------------
// Records
// ---------------------------------------------------------------------------------------

/// The aircraft state at one instant (`/state`). Frames and units in the field names.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StateRecord {
    /// Position of the reference point, NED \[m\].
    pub pos_ned_m: [f64; 3],
    /// Velocity relative to the Earth, NED axes [m/s].
    pub v_ned_mps: [f64; 3],
    /// Velocity relative to the Earth, body axes [m/s].
    pub v_b_mps: [f64; 3],
    /// Attitude quaternion `q_nb` (w, x, y, z): rotates body vectors into NED.
    pub q_nb: [f64; 4],
    /// Roll φ (3-2-1 Euler) \[rad\].
    pub roll_rad: f64,
    /// Pitch θ \[rad\].
    pub pitch_rad: f64,
    /// Yaw ψ \[rad\].
    pub yaw_rad: f64,
    /// Body rates relative to inertial space, body axes [rad/s].
    pub omega_b_radps: [f64; 3],
    /// Rotor speeds, one per rotor [rev/s].
    pub rotor_speed_revps: Vec<f64>,
    /// Tilt angles, one per rotor (0 = thrust along +x, 90° = along -z) \[rad\].
    pub tilt_rad: Vec<f64>,
    /// Control-surface positions, one per surface \[rad\].
    pub surface_rad: Vec<f64>,
}

/// A force and a moment in body axes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Wrench {
    /// Force, body axes \[N\].
    pub force_b_n: [f64; 3],
    /// Moment about the reference point, body axes [N·m].
    pub moment_b_nm: [f64; 3],
}

impl From<&fdm_core::rigid_body::Loads> for Wrench {
    fn from(l: &fdm_core::rigid_body::Loads) -> Self {
        Self {
            force_b_n: [l.force_b_n.x, l.force_b_n.y, l.force_b_n.z],
            moment_b_nm: [l.moment_b_nm.x, l.moment_b_nm.y, l.moment_b_nm.z],
        }
    }
}

/// Loads by component (`/forces`), body axes, moments about the reference point.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ForcesRecord {
    /// Airframe aerodynamics.
    pub aero: Wrench,
    /// Each propeller, moved to the reference point.
    pub rotors: Vec<Wrench>,
    /// Landing gear.
    pub gear: Wrench,
    /// Gravity (its moment is that of the weight at the CG).
    pub gravity: Wrench,
    /// Internal-motion (multibody) loads.
    pub internal: Wrench,
    /// Sum of all the above.
    pub total: Wrench,
}

/// Actuator commands and positions (`/actuators`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ActuatorsRecord {
    /// Rotor speed commands to the speed controllers [rev/s].
    pub rotor_speed_cmd_revps: Vec<f64>,
    /// Rotor speeds [rev/s].
    pub rotor_speed_revps: Vec<f64>,
    /// Tilt commands \[rad\].
    pub tilt_cmd_rad: Vec<f64>,
    /// Tilt angles \[rad\].
    pub tilt_rad: Vec<f64>,
    /// Surface deflection commands \[rad\].
    pub surface_cmd_rad: Vec<f64>,
    /// Surface positions \[rad\].
    pub surface_rad: Vec<f64>,
}

/// Sensor outputs as the flight software sees them (`/sensors`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SensorsRecord {
    /// Accelerometer: specific force, body axes [m/s²].
    pub accel_b_mps2: [f64; 3],
    /// Gyroscope: body rates, body axes [rad/s].
    pub gyro_b_radps: [f64; 3],
    /// Barometric altitude \[m\].
    pub baro_alt_m: f64,
    /// Indicated airspeed [m/s].
    pub airspeed_mps: f64,
    /// GNSS position, NED \[m\].
    pub gnss_pos_ned_m: [f64; 3],
    /// GNSS velocity, NED [m/s].
    pub gnss_vel_ned_mps: [f64; 3],
    /// Any further sensor, by name (unit in the name).
    pub extra: BTreeMap<String, f64>,
}

/// Pilot inputs (`/pilot`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PilotRecord {
    /// Roll stick, -1 (left) to 1 (right).
    pub roll: f64,
    /// Pitch stick, -1 (push) to 1 (pull).
    pub pitch: f64,
    /// Yaw pedals, -1 (left) to 1 (right).
    pub yaw: f64,
    /// Throttle or collective, 0 to 1.
    pub throttle: f64,
    /// Conversion (tilt) lever, 0 (cruise) to 1 (hover).
    pub tilt: f64,
    /// Selected flight mode (free text, may be empty).
    pub mode: String,
    /// Any further input, by name.
    pub extra: BTreeMap<String, f64>,
}

/// What an event on `/events` reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EventKind {
    /// Informational (phase change, scenario step).
    Info,
    /// A warning (a limit approached, a sensor invalid).
    Warning,
    /// A failure injected or detected (motor out, actuator stuck).
    Failure,
    /// A pass/fail criterion evaluated.
    Criterion,
}

impl EventKind {
    /// The kind's name as written in the log.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Info => "info",
            Self::Warning => "warning",
            Self::Failure => "failure",
            Self::Criterion => "criterion",
        }
    }
}

/// What the run is, written as metadata records at the start of the log.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunMetadata {
    /// Path of the scenario file (as given).
    pub scenario_path: String,
    /// The scenario file's text.
    pub scenario_text: String,
    /// Path of the aircraft file (as given).
    pub aircraft_path: String,
    /// The aircraft file's text.
    pub aircraft_text: String,
    /// Free key/values (seed, command line, host), written as the `run` record.
    pub extra: BTreeMap<String, String>,
}

impl RunMetadata {
    /// Reads the scenario and aircraft files' texts.
    pub fn from_files(scenario: &Path, aircraft: &Path) -> Result<Self> {
        let read = |p: &Path| std::fs::read_to_string(p).map_err(|e| Error::io(p, e));
        Ok(Self {
            scenario_path: scenario.display().to_string(),
            scenario_text: read(scenario)?,
            aircraft_path: aircraft.display().to_string(),
            aircraft_text: read(aircraft)?,
            extra: BTreeMap::new(),
        })
    }

    /// Adds a free key/value.
    pub fn with(mut self, key: impl Into<String>, value: impl Into<String>) -> Self {
        self.extra.insert(key.into(), value.into());
        self
    }
}

/// What [`RunLog::finish`] reports.
#[derive(Clone, Debug, PartialEq)]
pub struct LogSummary {
    /// The log file.
    pub path: PathBuf,
    /// Messages written per topic (every declared channel, zero included).
    pub messages: BTreeMap<String, u64>,
    /// All messages.
    pub total_messages: u64,
    /// Chunks in the file.
    pub chunks: u32,
    /// Metadata records.
    pub metadata_records: u32,
    /// Size of the finished file \[bytes\].
    pub bytes: u64,
    /// Log time of the first and the last message \[s\] (`None` without messages).
    pub time_span_s: Option<(f64, f64)>,
}

// ---------------------------------------------------------------------------------------
// Options (the builder)
// ---------------------------------------------------------------------------------------

/// How a log is written. Defaults: chunks closed every 0.5 s of simulated time, 5000
/// messages or 1 MiB uncompressed, zstd at its default level, `/tf` and `/pose` written.
#[derive(Clone, Debug)]
pub struct LogOptions {
    chunk_period_s: f64,
    chunk_max_messages: u32,
    chunk_max_bytes: u64,
    zstd_level: u32,
    frames: bool,
    extra_channels: Vec<(String, String, Value)>,
}

/// The default chunk period of [`LogOptions`] \[s of simulated time\].
pub const DEFAULT_CHUNK_PERIOD_S: f64 = 0.5;

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            chunk_period_s: DEFAULT_CHUNK_PERIOD_S,
            chunk_max_messages: 5000,
            chunk_max_bytes: 1 << 20,
            zstd_level: 0,
            frames: true,
            extra_channels: Vec::new(),
        }
    }
}

impl LogOptions {
    /// The defaults.
    pub fn new() -> Self {
        Self::default()
    }

    /// Closes a chunk before a message at least this much simulated time \[s\] after the
    /// chunk's first message (positive, finite; default 0.5).
    pub fn chunk_period_s(mut self, period_s: f64) -> Self {
        self.chunk_period_s = period_s;
        self
    }

    /// Closes a chunk once it holds this many messages (at least 1; default 5000).
    pub fn chunk_max_messages(mut self, n: u32) -> Self {
        self.chunk_max_messages = n;
        self
    }

    /// Closes a chunk once it holds about this many uncompressed bytes (at least 1024;
    /// default 1 MiB).
    pub fn chunk_max_bytes(mut self, bytes: u64) -> Self {
        self.chunk_max_bytes = bytes;
        self
    }

    /// zstd compression level (0 = zstd's default; 1..=22).
    pub fn zstd_level(mut self, level: u32) -> Self {
        self.zstd_level = level;
        self
    }

    /// Whether [`RunLog::log_state`] also writes `/tf` and `/pose` (default true).
    pub fn frames(mut self, on: bool) -> Self {
        self.frames = on;
        self
    }

    /// Declares a further channel: `topic`, schema name (e.g. `tiltsim.Estimator`) and its
    /// JSON Schema. Messages go to it with [`RunLog::log_json`].
    pub fn channel(mut self, topic: &str, schema_name: &str, schema: Value) -> Self {
        self.extra_channels
            .push((topic.to_string(), schema_name.to_string(), schema));
        self
    }

    /// Creates the log at `path` (creating its directory, replacing an existing file) and
    /// writes the header, schemas, channels and metadata records.
    pub fn create(self, path: impl AsRef<Path>, meta: &RunMetadata) -> Result<RunLog> {
        RunLog::with_options(path.as_ref(), meta, self)
    }

    fn validate(&self, path: &Path) -> Result<()> {
        let bad = |what: String| Err(Error::log(path, what));
        if !(self.chunk_period_s.is_finite() && self.chunk_period_s > 0.0) {
            return bad(format!(
                "chunk period {} s: must be positive and finite",
                self.chunk_period_s
            ));
        }
        if self.chunk_max_messages == 0 {
            return bad("chunk message limit 0: must be at least 1".into());
        }
        if self.chunk_max_bytes < 1024 {
            return bad(format!(
                "chunk size limit {} bytes: must be at least 1024",
                self.chunk_max_bytes
            ));
        }
        if self.zstd_level > 22 {
            return bad(format!("zstd level {}: must be 0..=22", self.zstd_level));
        }
        for (i, (t, ..)) in self.extra_channels.iter().enumerate() {
            let standard = STANDARD.iter().any(|s| s.0 == t)
                || (self.frames && (t == topic::TF || t == topic::POSE));
            if standard || self.extra_channels[..i].iter().any(|c| &c.0 == t) {
                return bad(format!("channel {t} declared twice"));
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// The writer
// ---------------------------------------------------------------------------------------

struct Slot {
    topic: String,
    id: u16,
    sequence: u32,
    count: u64,
    /// JSON messages (else protobuf).
    json: bool,
}

#[derive(Default)]
struct OpenChunk {
    start_ns: Option<u64>,
    messages: u32,
    bytes: u64,
}

/// Indices of the standard channels in `RunLog::slots` (the order of [`STANDARD`]).
const STATE: usize = 0;
const FORCES: usize = 1;
const ACTUATORS: usize = 2;
const SENSORS: usize = 3;
const CONTROLLER: usize = 4;
const PILOT: usize = 5;
const EVENTS: usize = 6;
const TF: usize = 7;
const POSE: usize = 8;

/// A run log being written. Create with [`RunLog::create`] or [`LogOptions::create`],
/// log with the typed `log_*` methods, end with [`RunLog::finish`] (or let it drop).
pub struct RunLog {
    path: PathBuf,
    writer: Option<Writer<BufWriter<File>>>,
    slots: Vec<Slot>,
    chunk: OpenChunk,
    period_ns: u64,
    max_messages: u32,
    max_bytes: u64,
    frames: bool,
    committed: u64,
    buf: Vec<u8>,
}

impl std::fmt::Debug for RunLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunLog")
            .field("path", &self.path)
            .field("open", &self.writer.is_some())
            .field("committed", &self.committed)
            .finish_non_exhaustive()
    }
}

/// The `mcap` writer's options of every run log: zstd chunks at `zstd_level`, one thread
/// (chunks are small and closed often: no worker pool), chunks closed by [`RunLog`]'s own
/// policy (time, count, bytes) rather than by the writer's size target. Public so that
/// the SIL benchmark can time the writer alone with the runner's settings.
pub fn mcap_write_options(zstd_level: u32) -> WriteOptions {
    WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(zstd_level)
        .compression_threads(0)
        .chunk_size(None)
        .library(format!("tiltsim {}", env!("CARGO_PKG_VERSION")))
}

/// Bytes of a message record beyond its payload (opcode, length, header).
const MESSAGE_OVERHEAD: u64 = 1 + 8 + 2 + 4 + 8 + 8;

fn mcap_error(path: &Path, e: McapError) -> Error {
    match e {
        McapError::Io(io) => Error::io(path, io),
        other => Error::log(path, other.to_string()),
    }
}

impl RunLog {
    /// Creates a log at `path` with the default [`LogOptions`].
    pub fn create(path: impl AsRef<Path>, meta: &RunMetadata) -> Result<Self> {
        LogOptions::default().create(path, meta)
    }

    fn with_options(path: &Path, meta: &RunMetadata, opts: LogOptions) -> Result<Self> {
        opts.validate(path)?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let me = |e| mcap_error(path, e);
        let mut writer = mcap_write_options(opts.zstd_level)
            .create(BufWriter::new(file))
            .map_err(me)?;

        let json_schema = |topic: &str, schema: &Value| {
            serde_json::to_vec_pretty(schema)
                .map_err(|e| Error::log(path, format!("schema of {topic}: {e}")))
        };
        // Topic, schema name, schema encoding and data, whether messages are JSON.
        let mut declared: Vec<(String, String, &str, Vec<u8>, bool)> = Vec::new();
        let proto = proto_schema();
        for (topic, name, encoding) in STANDARD {
            declared.push(match encoding {
                Encoding::Proto => (
                    topic.into(),
                    name.into(),
                    PROTO_SCHEMA_ENCODING,
                    proto.clone(),
                    false,
                ),
                Encoding::Json(schema) => (
                    topic.into(),
                    name.into(),
                    SCHEMA_ENCODING,
                    json_schema(topic, &schema())?,
                    true,
                ),
            });
        }
        if opts.frames {
            for (topic, name, data) in [
                (topic::TF, FRAME_TRANSFORM_NAME, frame_transform_schema()),
                (topic::POSE, POSE_IN_FRAME_NAME, pose_in_frame_schema()),
            ] {
                declared.push((
                    topic.into(),
                    name.into(),
                    PROTO_SCHEMA_ENCODING,
                    data,
                    false,
                ));
            }
        }
        for (topic, name, schema) in &opts.extra_channels {
            let data = json_schema(topic, schema)?;
            declared.push((topic.into(), name.into(), SCHEMA_ENCODING, data, true));
        }

        let mut slots = Vec::with_capacity(declared.len());
        for (topic, name, schema_encoding, data, json) in declared {
            let schema_id = writer
                .add_schema(&name, schema_encoding, &data)
                .map_err(me)?;
            let message_encoding = if json {
                MESSAGE_ENCODING
            } else {
                PROTO_MESSAGE_ENCODING
            };
            let id = writer
                .add_channel(schema_id, &topic, message_encoding, &BTreeMap::new())
                .map_err(me)?;
            slots.push(Slot {
                topic,
                id,
                sequence: 0,
                count: 0,
                json,
            });
        }

        let records = [
            (
                "tiltsim",
                BTreeMap::from([
                    ("version".into(), env!("CARGO_PKG_VERSION").into()),
                    ("log_format".into(), LOG_FORMAT.into()),
                    ("frames".into(), FRAMES_TEXT.into()),
                ]),
            ),
            (
                "scenario",
                BTreeMap::from([
                    ("path".into(), meta.scenario_path.clone()),
                    ("text".into(), meta.scenario_text.clone()),
                ]),
            ),
            (
                "aircraft",
                BTreeMap::from([
                    ("path".into(), meta.aircraft_path.clone()),
                    ("text".into(), meta.aircraft_text.clone()),
                ]),
            ),
            ("run", meta.extra.clone()),
        ];
        for (name, metadata) in records {
            writer
                .write_metadata(&Metadata {
                    name: name.into(),
                    metadata,
                })
                .map_err(me)?;
        }
        writer.flush().map_err(me)?;

        Ok(Self {
            path: path.to_path_buf(),
            writer: Some(writer),
            slots,
            chunk: OpenChunk::default(),
            period_ns: (opts.chunk_period_s * 1e9).round().max(1.0) as u64,
            max_messages: opts.chunk_max_messages,
            max_bytes: opts.chunk_max_bytes,
            frames: opts.frames,
            committed: 0,
            buf: Vec::with_capacity(1024),
        })
    }

    /// The log file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Messages in closed chunks: in the file whatever happens to this process next.
    pub fn messages_committed(&self) -> u64 {
        self.committed
    }

    /// Messages written so far (committed or in the open chunk).
    pub fn messages_written(&self) -> u64 {
        self.slots.iter().map(|s| s.count).sum()
    }

    /// Topics of the declared channels, in declaration order.
    pub fn topics(&self) -> impl Iterator<Item = &str> {
        self.slots.iter().map(|s| s.topic.as_str())
    }

    /// Logs the state on `/state` and, unless turned off, the derived `/tf` and `/pose`.
    pub fn log_state(&mut self, t_s: f64, state: &StateRecord) -> Result<()> {
        self.log_proto(STATE, t_s, state)?;
        if self.frames {
            let t_ns = self.time_ns(t_s)?;
            // Below 1.8e10 s (`time_ns`), so both parts fit their fields.
            let (seconds, nanos) = ((t_ns / 1_000_000_000) as i64, (t_ns % 1_000_000_000) as i64);
            let (p, q) = to_foxglove_pose(state.pos_ned_m, state.q_nb);
            let stamp = |e: &mut Encoder<'_>| {
                e.int(1, seconds);
                e.int(2, nanos);
            };
            // foxglove.FrameTransform
            self.write_encoded(TF, t_ns, |e| {
                e.message(1, stamp);
                e.text(2, WORLD_FRAME);
                e.text(3, BODY_FRAME);
                e.message(4, |v| numbered_doubles(v, &p));
                e.message(5, |r| numbered_doubles(r, &q));
            })?;
            // foxglove.PoseInFrame
            self.write_encoded(POSE, t_ns, |e| {
                e.message(1, stamp);
                e.text(2, WORLD_FRAME);
                e.message(3, |pose| {
                    pose.message(1, |v| numbered_doubles(v, &p));
                    pose.message(2, |r| numbered_doubles(r, &q));
                });
            })?;
        }
        Ok(())
    }

    /// Logs loads by component on `/forces`.
    pub fn log_forces(&mut self, t_s: f64, forces: &ForcesRecord) -> Result<()> {
        self.log_proto(FORCES, t_s, forces)
    }

    /// Logs actuator commands and positions on `/actuators`.
    pub fn log_actuators(&mut self, t_s: f64, actuators: &ActuatorsRecord) -> Result<()> {
        self.log_proto(ACTUATORS, t_s, actuators)
    }

    /// Logs sensor outputs on `/sensors`.
    pub fn log_sensors(&mut self, t_s: f64, sensors: &SensorsRecord) -> Result<()> {
        self.log_proto(SENSORS, t_s, sensors)
    }

    /// Logs pilot inputs on `/pilot`.
    pub fn log_pilot(&mut self, t_s: f64, pilot: &PilotRecord) -> Result<()> {
        self.log_proto(PILOT, t_s, pilot)
    }

    /// Logs controller internals on `/controller`: the active mode or phase and named
    /// numbers (names should be unique; units in the names), written as
    /// `tiltsim.Controller` `{time_s, mode, values: map<string, double>}`.
    pub fn log_controller(&mut self, t_s: f64, mode: &str, values: &[(&str, f64)]) -> Result<()> {
        self.log_proto(
            CONTROLLER,
            t_s,
            &ControllerMsg {
                mode,
                values: NamedValues(values),
            },
        )
    }

    /// Logs an event on `/events` as `{"time_s", "kind", "text"}`.
    pub fn log_event(&mut self, t_s: f64, kind: EventKind, text: &str) -> Result<()> {
        self.log_record(EVENTS, t_s, &EventMsg { kind, text })
    }

    /// Logs a JSON value on any declared channel (`time_s` is not added: include it if the
    /// channel's schema has it). The value should match the channel's schema.
    pub fn log_json(&mut self, topic: &str, t_s: f64, value: &Value) -> Result<()> {
        self.log_serialized(topic, t_s, value)
    }

    /// Like [`Self::log_json`] for any serializable value, without building a `Value`.
    pub fn log_serialized<T: Serialize + ?Sized>(
        &mut self,
        topic: &str,
        t_s: f64,
        value: &T,
    ) -> Result<()> {
        let slot = self
            .slots
            .iter()
            .position(|s| s.topic == topic)
            .ok_or_else(|| Error::log(&self.path, format!("channel {topic} is not declared")))?;
        if !self.slots[slot].json {
            return Err(Error::log(
                &self.path,
                format!("channel {topic} holds protobuf messages: log it with its log_* method"),
            ));
        }
        let t_ns = self.time_ns(t_s)?;
        self.write_serialized(slot, t_ns, value)
    }

    /// Writes a further metadata record (e.g. the run's outcome). Closes the open chunk.
    pub fn log_metadata(&mut self, name: &str, values: &BTreeMap<String, String>) -> Result<()> {
        self.flush()?;
        let path = self.path.clone();
        let w = self.writer_mut()?;
        w.write_metadata(&Metadata {
            name: name.into(),
            metadata: values.clone(),
        })
        .map_err(|e| mcap_error(&path, e))?;
        w.flush().map_err(|e| mcap_error(&path, e))
    }

    /// Closes the open chunk (if any) and hands everything written so far to the operating
    /// system.
    pub fn flush(&mut self) -> Result<()> {
        let path = self.path.clone();
        self.writer_mut()?
            .flush()
            .map_err(|e| mcap_error(&path, e))?;
        self.committed += u64::from(self.chunk.messages);
        self.chunk = OpenChunk::default();
        Ok(())
    }

    /// Closes the last chunk, writes the summary and footer, syncs the file and reports
    /// what the log holds.
    pub fn finish(mut self) -> Result<LogSummary> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<LogSummary> {
        let path = self.path.clone();
        let mut writer = self
            .writer
            .take()
            .ok_or_else(|| Error::log(&path, "the log was already finished"))?;
        let summary = writer.finish().map_err(|e| mcap_error(&path, e))?;
        self.committed += u64::from(self.chunk.messages);
        self.chunk = OpenChunk::default();
        let file = writer
            .into_inner()
            .into_inner()
            .map_err(|e| Error::io(&path, e.into_error()))?;
        file.sync_all().map_err(|e| Error::io(&path, e))?;
        let bytes = file.metadata().map_err(|e| Error::io(&path, e))?.len();
        let stats = summary.stats.unwrap_or_default();
        let total_messages: u64 = self.slots.iter().map(|s| s.count).sum();
        Ok(LogSummary {
            path,
            messages: self
                .slots
                .iter()
                .map(|s| (s.topic.clone(), s.count))
                .collect(),
            total_messages,
            chunks: stats.chunk_count,
            metadata_records: stats.metadata_count,
            bytes,
            time_span_s: (total_messages > 0).then_some((
                stats.message_start_time as f64 * 1e-9,
                stats.message_end_time as f64 * 1e-9,
            )),
        })
    }

    fn writer_mut(&mut self) -> Result<&mut Writer<BufWriter<File>>> {
        self.writer
            .as_mut()
            .ok_or_else(|| Error::log(&self.path, "the log is finished"))
    }

    fn time_ns(&self, t_s: f64) -> Result<u64> {
        // 1.8e10 s (570 years) keeps the nanoseconds inside u64.
        if t_s.is_finite() && (0.0..1.8e10).contains(&t_s) {
            Ok((t_s * 1e9).round() as u64)
        } else {
            Err(Error::log(
                &self.path,
                format!("time {t_s} s: log times must be finite and non-negative"),
            ))
        }
    }

    fn log_record<T: Serialize + ?Sized>(&mut self, slot: usize, t_s: f64, rec: &T) -> Result<()> {
        let t_ns = self.time_ns(t_s)?;
        self.write_serialized(slot, t_ns, &Stamped { time_s: t_s, rec })
    }

    fn log_proto(&mut self, slot: usize, t_s: f64, rec: &impl ProtoRecord) -> Result<()> {
        let t_ns = self.time_ns(t_s)?;
        self.write_encoded(slot, t_ns, |e| {
            e.double(1, t_s);
            rec.encode(e);
        })
    }

    /// Writes the protobuf message `body` encodes on channel `slot`.
    fn write_encoded(
        &mut self,
        slot: usize,
        t_ns: u64,
        body: impl FnOnce(&mut Encoder<'_>),
    ) -> Result<()> {
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        body(&mut Encoder::new(&mut buf));
        let result = self.write_raw(slot, t_ns, &buf);
        self.buf = buf;
        result
    }

    fn write_serialized<T: Serialize + ?Sized>(
        &mut self,
        slot: usize,
        t_ns: u64,
        value: &T,
    ) -> Result<()> {
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        let result = serde_json::to_writer(&mut buf, value)
            .map_err(|e| {
                Error::log(
                    &self.path,
                    format!("{}: message not serializable: {e}", self.slots[slot].topic),
                )
            })
            .and_then(|()| self.write_raw(slot, t_ns, &buf));
        self.buf = buf;
        result
    }

    fn write_raw(&mut self, slot: usize, t_ns: u64, data: &[u8]) -> Result<()> {
        let size = data.len() as u64 + MESSAGE_OVERHEAD;
        if let Some(start) = self.chunk.start_ns {
            if t_ns.saturating_sub(start) >= self.period_ns
                || self.chunk.messages >= self.max_messages
                || self.chunk.bytes + size > self.max_bytes
            {
                self.flush()?;
            }
        }
        let s = &mut self.slots[slot];
        let header = MessageHeader {
            channel_id: s.id,
            sequence: s.sequence,
            log_time: t_ns,
            publish_time: t_ns,
        };
        let Some(w) = self.writer.as_mut() else {
            return Err(Error::log(&self.path, "the log is finished"));
        };
        w.write_to_known_channel(&header, data)
            .map_err(|e| mcap_error(&self.path, e))?;
        s.sequence = s.sequence.wrapping_add(1);
        s.count += 1;
        self.chunk.start_ns.get_or_insert(t_ns);
        self.chunk.messages += 1;
        self.chunk.bytes += size;
        Ok(())
    }
}

impl Drop for RunLog {
    /// Finishes the file if the caller did not (errors cannot be reported here).
    fn drop(&mut self) {
        if self.writer.is_some() {
            let _ = self.finish_inner();
        }
    }
}

/// `values` as the `double` fields 1, 2, … of a message (`foxglove.Vector3` x, y, z;
/// `foxglove.Quaternion` x, y, z, w).
fn numbered_doubles(e: &mut Encoder<'_>, values: &[f64]) {
    for (number, &v) in (1..).zip(values) {
        e.double(number, v);
    }
}

/// Converts a tiltsim pose (NED position, `q_nb` scalar first) to Foxglove's `world`
/// (ENU) → `base_link` (FLU) transform: translation `(x, y, z)` and rotation
/// `(x, y, z, w)` (module header for the derivation).
pub fn to_foxglove_pose(pos_ned_m: [f64; 3], q_nb: [f64; 4]) -> ([f64; 3], [f64; 4]) {
    let [w, x, y, z] = q_nb;
    let s = std::f64::consts::FRAC_1_SQRT_2;
    (
        [pos_ned_m[1], pos_ned_m[0], -pos_ned_m[2]],
        [s * (x + y), s * (x - y), s * (w - z), s * (w + z)],
    )
}

// ---------------------------------------------------------------------------------------
// Serialized shapes
// ---------------------------------------------------------------------------------------

#[derive(Serialize)]
struct Stamped<'a, T: ?Sized> {
    time_s: f64,
    #[serde(flatten)]
    rec: &'a T,
}

#[derive(Serialize)]
struct ControllerMsg<'a> {
    mode: &'a str,
    values: NamedValues<'a>,
}

struct NamedValues<'a>(&'a [(&'a str, f64)]);

impl Serialize for NamedValues<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

#[derive(Serialize)]
struct EventMsg<'a> {
    kind: EventKind,
    text: &'a str,
}

// ---------------------------------------------------------------------------------------
// Schemas
// ---------------------------------------------------------------------------------------

/// How a standard channel is encoded.
#[derive(Clone, Copy)]
enum Encoding {
    /// Protobuf messages of the type the schema name names (schema: [`proto_schema`]).
    Proto,
    /// JSON messages with this JSON Schema.
    Json(fn() -> Value),
}

/// The standard tiltsim channels: topic, schema name, encoding (in slot order).
const STANDARD: [(&str, &str, Encoding); 7] = [
    (topic::STATE, "tiltsim.State", Encoding::Proto),
    (topic::FORCES, "tiltsim.Forces", Encoding::Proto),
    (topic::ACTUATORS, "tiltsim.Actuators", Encoding::Proto),
    (topic::SENSORS, "tiltsim.Sensors", Encoding::Proto),
    (topic::CONTROLLER, "tiltsim.Controller", Encoding::Proto),
    (topic::PILOT, "tiltsim.Pilot", Encoding::Proto),
    (topic::EVENTS, "tiltsim.Event", Encoding::Json(event_schema)),
];

// The slot constants follow STANDARD's order, then /tf and /pose.
const _: () = assert!(STATE == 0 && FORCES == 1 && ACTUATORS == 2 && SENSORS == 3);
const _: () = assert!(CONTROLLER == 4 && PILOT == 5 && EVENTS == 6 && TF == 7 && POSE == 8);

fn num(desc: &str) -> Value {
    json!({"type": "number", "description": desc})
}

fn text(desc: &str) -> Value {
    json!({"type": "string", "description": desc})
}

fn object(title: &str, desc: &str, props: &[(&str, Value)]) -> Value {
    let properties: serde_json::Map<String, Value> = props
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    let required: Vec<&str> = props.iter().map(|(k, _)| *k).collect();
    json!({
        "title": title,
        "description": desc,
        "type": "object",
        "properties": properties,
        "required": required,
    })
}

fn time_prop() -> (&'static str, Value) {
    (
        "time_s",
        num("simulation time [s] (also the message's log time)"),
    )
}

// ---------------------------------------------------------------------------------------
// Protobuf messages of the channels written at the logging rate
// ---------------------------------------------------------------------------------------
//
// Field numbers are the wire format: a field is never renumbered or its number reused
// (LOG_FORMAT is raised when one is removed). `time_s` is field 1 of every message.

const fn field(name: &'static str, number: u32, kind: Kind) -> Field {
    Field { name, number, kind }
}

/// `tiltsim.State` (`/state`, [`StateRecord`]).
pub static STATE_TYPE: MessageType = MessageType {
    name: "State",
    fields: &[
        field("time_s", 1, Kind::Double),
        field("pos_ned_m", 2, Kind::Doubles),
        field("v_ned_mps", 3, Kind::Doubles),
        field("v_b_mps", 4, Kind::Doubles),
        field("q_nb", 5, Kind::Doubles),
        field("roll_rad", 6, Kind::Double),
        field("pitch_rad", 7, Kind::Double),
        field("yaw_rad", 8, Kind::Double),
        field("omega_b_radps", 9, Kind::Doubles),
        field("rotor_speed_revps", 10, Kind::Doubles),
        field("tilt_rad", 11, Kind::Doubles),
        field("surface_rad", 12, Kind::Doubles),
    ],
};

/// `tiltsim.Wrench` ([`Wrench`]), the element of `tiltsim.Forces`.
pub static WRENCH_TYPE: MessageType = MessageType {
    name: "Wrench",
    fields: &[
        field("force_b_n", 1, Kind::Doubles),
        field("moment_b_nm", 2, Kind::Doubles),
    ],
};

/// `tiltsim.Forces` (`/forces`, [`ForcesRecord`]).
pub static FORCES_TYPE: MessageType = MessageType {
    name: "Forces",
    fields: &[
        field("time_s", 1, Kind::Double),
        field("aero", 2, Kind::Message(&WRENCH_TYPE)),
        field("rotors", 3, Kind::Messages(&WRENCH_TYPE)),
        field("gear", 4, Kind::Message(&WRENCH_TYPE)),
        field("gravity", 5, Kind::Message(&WRENCH_TYPE)),
        field("internal", 6, Kind::Message(&WRENCH_TYPE)),
        field("total", 7, Kind::Message(&WRENCH_TYPE)),
    ],
};

/// `tiltsim.Actuators` (`/actuators`, [`ActuatorsRecord`]).
pub static ACTUATORS_TYPE: MessageType = MessageType {
    name: "Actuators",
    fields: &[
        field("time_s", 1, Kind::Double),
        field("rotor_speed_cmd_revps", 2, Kind::Doubles),
        field("rotor_speed_revps", 3, Kind::Doubles),
        field("tilt_cmd_rad", 4, Kind::Doubles),
        field("tilt_rad", 5, Kind::Doubles),
        field("surface_cmd_rad", 6, Kind::Doubles),
        field("surface_rad", 7, Kind::Doubles),
    ],
};

/// `tiltsim.Sensors` (`/sensors`, [`SensorsRecord`]).
pub static SENSORS_TYPE: MessageType = MessageType {
    name: "Sensors",
    fields: &[
        field("time_s", 1, Kind::Double),
        field("accel_b_mps2", 2, Kind::Doubles),
        field("gyro_b_radps", 3, Kind::Doubles),
        field("baro_alt_m", 4, Kind::Double),
        field("airspeed_mps", 5, Kind::Double),
        field("gnss_pos_ned_m", 6, Kind::Doubles),
        field("gnss_vel_ned_mps", 7, Kind::Doubles),
        field("extra", 8, Kind::NamedDoubles),
    ],
};

/// `tiltsim.Pilot` (`/pilot`, [`PilotRecord`]).
pub static PILOT_TYPE: MessageType = MessageType {
    name: "Pilot",
    fields: &[
        field("time_s", 1, Kind::Double),
        field("roll", 2, Kind::Double),
        field("pitch", 3, Kind::Double),
        field("yaw", 4, Kind::Double),
        field("throttle", 5, Kind::Double),
        field("tilt", 6, Kind::Double),
        field("mode", 7, Kind::Text),
        field("extra", 8, Kind::NamedDoubles),
    ],
};

/// `tiltsim.Controller` (`/controller`, [`RunLog::log_controller`]).
pub static CONTROLLER_TYPE: MessageType = MessageType {
    name: "Controller",
    fields: &[
        field("time_s", 1, Kind::Double),
        field("mode", 2, Kind::Text),
        field("values", 3, Kind::NamedDoubles),
    ],
};

/// Every protobuf message type of the log, in the one file `tiltsim.proto` that each
/// protobuf channel's schema holds.
const PROTO_TYPES: [&MessageType; 7] = [
    &STATE_TYPE,
    &WRENCH_TYPE,
    &FORCES_TYPE,
    &ACTUATORS_TYPE,
    &SENSORS_TYPE,
    &PILOT_TYPE,
    &CONTROLLER_TYPE,
];

/// The schema data of the protobuf channels: a `FileDescriptorSet` of `tiltsim.proto`.
pub fn proto_schema() -> Vec<u8> {
    file_descriptor_set("tiltsim.proto", &PROTO_TYPES)
}

/// A record written as protobuf: its fields after `time_s` (field 1), numbered as in its
/// message type's table.
trait ProtoRecord {
    fn encode(&self, e: &mut Encoder<'_>);
}

impl ProtoRecord for StateRecord {
    fn encode(&self, e: &mut Encoder<'_>) {
        e.doubles(2, &self.pos_ned_m);
        e.doubles(3, &self.v_ned_mps);
        e.doubles(4, &self.v_b_mps);
        e.doubles(5, &self.q_nb);
        e.double(6, self.roll_rad);
        e.double(7, self.pitch_rad);
        e.double(8, self.yaw_rad);
        e.doubles(9, &self.omega_b_radps);
        e.doubles(10, &self.rotor_speed_revps);
        e.doubles(11, &self.tilt_rad);
        e.doubles(12, &self.surface_rad);
    }
}

fn encode_wrench(e: &mut Encoder<'_>, number: u32, w: &Wrench) {
    e.message(number, |m| {
        m.doubles(1, &w.force_b_n);
        m.doubles(2, &w.moment_b_nm);
    });
}

impl ProtoRecord for ForcesRecord {
    fn encode(&self, e: &mut Encoder<'_>) {
        encode_wrench(e, 2, &self.aero);
        for r in &self.rotors {
            encode_wrench(e, 3, r);
        }
        encode_wrench(e, 4, &self.gear);
        encode_wrench(e, 5, &self.gravity);
        encode_wrench(e, 6, &self.internal);
        encode_wrench(e, 7, &self.total);
    }
}

impl ProtoRecord for ActuatorsRecord {
    fn encode(&self, e: &mut Encoder<'_>) {
        e.doubles(2, &self.rotor_speed_cmd_revps);
        e.doubles(3, &self.rotor_speed_revps);
        e.doubles(4, &self.tilt_cmd_rad);
        e.doubles(5, &self.tilt_rad);
        e.doubles(6, &self.surface_cmd_rad);
        e.doubles(7, &self.surface_rad);
    }
}

impl ProtoRecord for ControllerMsg<'_> {
    fn encode(&self, e: &mut Encoder<'_>) {
        e.text(2, self.mode);
        e.named_doubles(3, self.values.0.iter().map(|(k, v)| (*k, *v)));
    }
}

impl ProtoRecord for PilotRecord {
    fn encode(&self, e: &mut Encoder<'_>) {
        e.double(2, self.roll);
        e.double(3, self.pitch);
        e.double(4, self.yaw);
        e.double(5, self.throttle);
        e.double(6, self.tilt);
        e.text(7, &self.mode);
        e.named_doubles(8, self.extra.iter().map(|(k, v)| (k.as_str(), *v)));
    }
}

impl ProtoRecord for SensorsRecord {
    fn encode(&self, e: &mut Encoder<'_>) {
        e.doubles(2, &self.accel_b_mps2);
        e.doubles(3, &self.gyro_b_radps);
        e.double(4, self.baro_alt_m);
        e.double(5, self.airspeed_mps);
        e.doubles(6, &self.gnss_pos_ned_m);
        e.doubles(7, &self.gnss_vel_ned_mps);
        e.named_doubles(8, self.extra.iter().map(|(k, v)| (k.as_str(), *v)));
    }
}

fn event_schema() -> Value {
    let mut s = object(
        "tiltsim.Event",
        "a run event: failure, criterion, warning or info",
        &[
            time_prop(),
            ("kind", text("info | warning | failure | criterion")),
            ("text", text("what happened")),
        ],
    );
    s["properties"]["kind"]["enum"] = json!(["info", "warning", "failure", "criterion"]);
    s
}

/// Schema name of `/tf`.
const FRAME_TRANSFORM_NAME: &str = "foxglove.FrameTransform";
/// Schema name of `/pose`.
const POSE_IN_FRAME_NAME: &str = "foxglove.PoseInFrame";

/// `google.protobuf.Timestamp` (Foxglove's time type): here the simulation time.
pub static TIMESTAMP_TYPE: MessageType = MessageType {
    name: "Timestamp",
    fields: &[
        field("seconds", 1, Kind::Int64),
        field("nanos", 2, Kind::Int32),
    ],
};

/// `foxglove.Vector3` \[m\].
pub static VECTOR3_TYPE: MessageType = MessageType {
    name: "Vector3",
    fields: &[
        field("x", 1, Kind::Double),
        field("y", 2, Kind::Double),
        field("z", 3, Kind::Double),
    ],
};

/// `foxglove.Quaternion` (`x, y, z, w`).
pub static QUATERNION_TYPE: MessageType = MessageType {
    name: "Quaternion",
    fields: &[
        field("x", 1, Kind::Double),
        field("y", 2, Kind::Double),
        field("z", 3, Kind::Double),
        field("w", 4, Kind::Double),
    ],
};

/// `foxglove.Pose`.
pub static POSE_TYPE: MessageType = MessageType {
    name: "Pose",
    fields: &[
        field("position", 1, Kind::Message(&VECTOR3_TYPE)),
        field("orientation", 2, Kind::Message(&QUATERNION_TYPE)),
    ],
};

/// `foxglove.FrameTransform` (`/tf`: `world` → `base_link`).
pub static FRAME_TRANSFORM_TYPE: MessageType = MessageType {
    name: "FrameTransform",
    fields: &[
        field("timestamp", 1, Kind::Message(&TIMESTAMP_TYPE)),
        field("parent_frame_id", 2, Kind::Text),
        field("child_frame_id", 3, Kind::Text),
        field("translation", 4, Kind::Message(&VECTOR3_TYPE)),
        field("rotation", 5, Kind::Message(&QUATERNION_TYPE)),
    ],
};

/// `foxglove.PoseInFrame` (`/pose`, in `world`).
pub static POSE_IN_FRAME_TYPE: MessageType = MessageType {
    name: "PoseInFrame",
    fields: &[
        field("timestamp", 1, Kind::Message(&TIMESTAMP_TYPE)),
        field("frame_id", 2, Kind::Text),
        field("pose", 3, Kind::Message(&POSE_TYPE)),
    ],
};

const TIMESTAMP_FILE: ProtoFile<'static> = ProtoFile {
    name: "google/protobuf/timestamp.proto",
    package: "google.protobuf",
    dependencies: &[],
    types: &[&TIMESTAMP_TYPE],
};
const VECTOR3_FILE: ProtoFile<'static> = ProtoFile {
    name: "foxglove/Vector3.proto",
    package: "foxglove",
    dependencies: &[],
    types: &[&VECTOR3_TYPE],
};
const QUATERNION_FILE: ProtoFile<'static> = ProtoFile {
    name: "foxglove/Quaternion.proto",
    package: "foxglove",
    dependencies: &[],
    types: &[&QUATERNION_TYPE],
};

/// The schema data of `/tf`: Foxglove's `foxglove/FrameTransform.proto` after the files it
/// imports.
pub fn frame_transform_schema() -> Vec<u8> {
    file_descriptor_set_of(&[
        TIMESTAMP_FILE,
        VECTOR3_FILE,
        QUATERNION_FILE,
        ProtoFile {
            name: "foxglove/FrameTransform.proto",
            package: "foxglove",
            dependencies: &[
                "foxglove/Quaternion.proto",
                "foxglove/Vector3.proto",
                "google/protobuf/timestamp.proto",
            ],
            types: &[&FRAME_TRANSFORM_TYPE],
        },
    ])
}

/// The schema data of `/pose`: Foxglove's `foxglove/PoseInFrame.proto` after the files it
/// imports.
pub fn pose_in_frame_schema() -> Vec<u8> {
    file_descriptor_set_of(&[
        TIMESTAMP_FILE,
        VECTOR3_FILE,
        QUATERNION_FILE,
        ProtoFile {
            name: "foxglove/Pose.proto",
            package: "foxglove",
            dependencies: &["foxglove/Quaternion.proto", "foxglove/Vector3.proto"],
            types: &[&POSE_TYPE],
        },
        ProtoFile {
            name: "foxglove/PoseInFrame.proto",
            package: "foxglove",
            dependencies: &["foxglove/Pose.proto", "google/protobuf/timestamp.proto"],
            types: &[&POSE_IN_FRAME_TYPE],
        },
    ])
}

/// The JSON Schema of a standard JSON channel, by topic (`None` for other topics and for
/// the protobuf channels, whose schemas are [`proto_schema`], [`frame_transform_schema`]
/// and [`pose_in_frame_schema`]).
pub fn standard_schema(topic: &str) -> Option<(&'static str, Value)> {
    STANDARD
        .iter()
        .find(|s| s.0 == topic)
        .and_then(|s| match s.2 {
            Encoding::Json(schema) => Some((s.1, schema())),
            Encoding::Proto => None,
        })
}

// ---------------------------------------------------------------------------------------
// A synthetic log of known content
// ---------------------------------------------------------------------------------------

/// The state of the synthetic log at `t_s` (the formulas readers' tests check against):
/// `pos_ned_m = (10 sin t, 5 cos t, -100 - t)`, yaw `ψ = 0.5 sin(0.5 t)`, roll `φ = 0.1
/// sin t`, pitch `θ = 0.05 cos t`, `q_nb` from these Euler angles, `v_ned_mps` the time
/// derivative of the position, `v_b_mps = C_nbᵀ v_ned`, `omega_b_radps = (0.1 cos t, 0, 0)`
/// (a label, not the kinematic rate), four rotors at `50 + k + sin t` rev/s, tilts
/// `k · 0.1 + 0.01 t` rad, two surfaces at `±0.02 sin(2t)` rad.
pub fn synthetic_state(t_s: f64) -> StateRecord {
    use fdm_core::quaternion::{EulerAngles, Quaternion};
    let t = t_s;
    let e = EulerAngles {
        roll_rad: 0.1 * t.sin(),
        pitch_rad: 0.05 * t.cos(),
        yaw_rad: 0.5 * (0.5 * t).sin(),
    };
    let q = Quaternion::from_euler(&e);
    let v_ned = nalgebra::Vector3::new(10.0 * t.cos(), -5.0 * t.sin(), -1.0);
    let v_b = q.inverse_rotate(&v_ned);
    StateRecord {
        pos_ned_m: [10.0 * t.sin(), 5.0 * t.cos(), -100.0 - t],
        v_ned_mps: [v_ned.x, v_ned.y, v_ned.z],
        v_b_mps: [v_b.x, v_b.y, v_b.z],
        q_nb: q.to_array(),
        roll_rad: e.roll_rad,
        pitch_rad: e.pitch_rad,
        yaw_rad: e.yaw_rad,
        omega_b_radps: [0.1 * t.cos(), 0.0, 0.0],
        rotor_speed_revps: (0..4).map(|k| 50.0 + k as f64 + t.sin()).collect(),
        tilt_rad: (0..4).map(|k| k as f64 * 0.1 + 0.01 * t).collect(),
        surface_rad: vec![0.02 * (2.0 * t).sin(), -0.02 * (2.0 * t).sin()],
    }
}

/// Logs one step of the synthetic log at `t_s`: [`synthetic_state`] on `/state` (with
/// `/tf` and `/pose`), `/forces` (aero force `(-t, 0, -9.81 t)` N; one rotor per rotor
/// with force `(0, 0, -(k+1))` N), `/actuators` (commands = positions of the state),
/// `/sensors`, `/controller` (`phase_err = sin t`, `step`) and `/pilot` (`roll = sin t`).
/// `step` is the step number, also written as the controller value `step`.
pub fn log_synthetic_step(log: &mut RunLog, t_s: f64, step: u64) -> Result<()> {
    let s = synthetic_state(t_s);
    log.log_state(t_s, &s)?;
    let rotors: Vec<Wrench> = (0..s.rotor_speed_revps.len())
        .map(|k| Wrench {
            force_b_n: [0.0, 0.0, -((k + 1) as f64)],
            moment_b_nm: [0.0; 3],
        })
        .collect();
    let aero = Wrench {
        force_b_n: [-t_s, 0.0, -9.81 * t_s],
        moment_b_nm: [0.0; 3],
    };
    log.log_forces(
        t_s,
        &ForcesRecord {
            aero,
            rotors,
            total: aero,
            ..Default::default()
        },
    )?;
    log.log_actuators(
        t_s,
        &ActuatorsRecord {
            rotor_speed_cmd_revps: s.rotor_speed_revps.clone(),
            rotor_speed_revps: s.rotor_speed_revps.clone(),
            tilt_cmd_rad: s.tilt_rad.clone(),
            tilt_rad: s.tilt_rad.clone(),
            surface_cmd_rad: s.surface_rad.clone(),
            surface_rad: s.surface_rad.clone(),
        },
    )?;
    log.log_sensors(
        t_s,
        &SensorsRecord {
            accel_b_mps2: [0.0, 0.0, -9.81],
            gyro_b_radps: s.omega_b_radps,
            baro_alt_m: -s.pos_ned_m[2],
            airspeed_mps: 20.0,
            gnss_pos_ned_m: s.pos_ned_m,
            gnss_vel_ned_mps: s.v_ned_mps,
            extra: BTreeMap::new(),
        },
    )?;
    log.log_controller(
        t_s,
        "synthetic",
        &[("phase_err", t_s.sin()), ("step", step as f64)],
    )?;
    log.log_pilot(
        t_s,
        &PilotRecord {
            roll: t_s.sin(),
            throttle: 0.5,
            tilt: 1.0,
            mode: "synthetic".into(),
            ..Default::default()
        },
    )
}

/// Writes a synthetic log of `duration_s` at `rate_hz` ([`log_synthetic_step`] every step
/// from t = 0, an `info` event at the start and a `criterion` event at the end) with the
/// given options, and finishes it. For checking readers (Python, Foxglove) against known
/// content.
pub fn write_synthetic_log(
    path: impl AsRef<Path>,
    duration_s: f64,
    rate_hz: f64,
    options: LogOptions,
) -> Result<LogSummary> {
    let meta = RunMetadata {
        scenario_path: "synthetic.toml".into(),
        scenario_text: "# synthetic scenario\nduration_s = 10.0\n".into(),
        aircraft_path: "synthetic-aircraft.toml".into(),
        aircraft_text: "# synthetic aircraft\nmass_kg = 25.0\n".into(),
        extra: BTreeMap::from([
            ("generator".into(), "synthetic".into()),
            ("rate_hz".into(), rate_hz.to_string()),
            ("duration_s".into(), duration_s.to_string()),
        ]),
    };
    let mut log = options.create(path, &meta)?;
    let steps = (duration_s * rate_hz).round() as u64;
    log.log_event(0.0, EventKind::Info, "synthetic run start")?;
    for k in 0..steps {
        log_synthetic_step(&mut log, k as f64 / rate_hz, k)?;
    }
    let t_end = steps.saturating_sub(1) as f64 / rate_hz;
    log.log_event(t_end, EventKind::Criterion, "synthetic run end: pass")?;
    log.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use fdm_core::quaternion::{EulerAngles, Quaternion};
    use nalgebra::Matrix3;

    fn dcm_xyzw(q: [f64; 4]) -> Matrix3<f64> {
        Quaternion::new(q[3], q[0], q[1], q[2]).to_dcm()
    }

    #[test]
    fn foxglove_pose_is_enu_flu_of_ned_frd() {
        let t = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
        let f = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, -1.0, -1.0));
        for (roll, pitch, yaw) in [(0.0, 0.0, 0.0), (0.3, -0.2, 1.1), (-2.0, 0.7, -2.9)] {
            let q = Quaternion::from_euler(&EulerAngles {
                roll_rad: roll,
                pitch_rad: pitch,
                yaw_rad: yaw,
            });
            let (p, qf) = to_foxglove_pose([1.0, 2.0, -3.0], q.to_array());
            assert_eq!(p, [2.0, 1.0, 3.0]);
            let expected = t * q.to_dcm() * f;
            let got = dcm_xyzw(qf);
            assert!((got - expected).abs().max() < 1e-12, "{got} vs {expected}");
        }
        // Level, nose north: the aircraft's FLU x axis points along world +y (north).
        let (_, q) = to_foxglove_pose([0.0; 3], [1.0, 0.0, 0.0, 0.0]);
        let nose = dcm_xyzw(q) * nalgebra::Vector3::x();
        assert!((nose - nalgebra::Vector3::y()).norm() < 1e-12);
        // Level: body up (FLU +z) is world up.
        let up = dcm_xyzw(q) * nalgebra::Vector3::z();
        assert!((up - nalgebra::Vector3::z()).norm() < 1e-12);
    }

    fn keys(v: &Value) -> Vec<String> {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    }

    /// Each JSON record serializes to exactly the properties its schema lists.
    #[test]
    fn records_match_their_schemas() {
        let check = |topic: &str, v: Value| {
            let (_, schema) = standard_schema(topic).unwrap();
            assert_eq!(keys(&schema["properties"]), keys(&v), "{topic}");
        };
        check(
            topic::EVENTS,
            serde_json::to_value(Stamped {
                time_s: 0.0,
                rec: &EventMsg {
                    kind: EventKind::Info,
                    text: "",
                },
            })
            .unwrap(),
        );
        for t in [
            topic::STATE,
            topic::FORCES,
            topic::ACTUATORS,
            topic::SENSORS,
            topic::PILOT,
            topic::CONTROLLER,
            topic::TF,
            topic::POSE,
        ] {
            assert!(standard_schema(t).is_none(), "{t} is a protobuf channel");
        }
    }

    /// `/tf` and `/pose` decode with their own schemas (Foxglove's message and field
    /// names and numbers, the timestamp a `google.protobuf.Timestamp`) to the pose of the
    /// state; seconds beyond 32 bits need the int64 field.
    #[test]
    fn frames_decode_with_foxglove_schemas() {
        let dir = std::env::temp_dir().join(format!("tiltsim-frames-{}", std::process::id()));
        let p = dir.join("f.mcap");
        let mut log = RunLog::create(&p, &RunMetadata::default()).unwrap();
        let state = StateRecord {
            pos_ned_m: [1.0, 2.0, -3.0],
            q_nb: [0.5, 0.5, -0.5, 0.5],
            ..Default::default()
        };
        // 2³² + 2 s: exact in nanoseconds, its seconds beyond 32 bits.
        for t_s in [1.25, 4_294_967_298.0] {
            log.log_state(t_s, &state).unwrap();
        }
        log.finish().unwrap();
        let read = crate::read_mcap::read_log(&p).unwrap();
        let _ = std::fs::remove_dir_all(&dir);

        let (t, q) = to_foxglove_pose(state.pos_ned_m, state.q_nb);
        let (tf, pose) = (
            read.channel(topic::TF).unwrap(),
            read.channel(topic::POSE).unwrap(),
        );
        assert_eq!(
            (tf.schema_name.as_str(), tf.message_encoding.as_str()),
            (FRAME_TRANSFORM_NAME, PROTO_MESSAGE_ENCODING)
        );
        assert_eq!(pose.schema_name, POSE_IN_FRAME_NAME);
        for c in [tf, pose] {
            assert_eq!(c.undecoded, 0);
            let seconds = c.field("timestamp.seconds").unwrap();
            assert_eq!(seconds, [1.0, 4_294_967_298.0]);
            assert_eq!(c.field("timestamp.nanos").unwrap(), [250_000_000.0, 0.0]);
        }
        for (k, a) in ["x", "y", "z"].iter().enumerate() {
            assert_eq!(tf.field(&format!("translation.{a}")).unwrap(), [t[k]; 2]);
            assert_eq!(
                pose.field(&format!("pose.position.{a}")).unwrap(),
                [t[k]; 2]
            );
        }
        for (k, a) in ["x", "y", "z", "w"].iter().enumerate() {
            assert_eq!(tf.field(&format!("rotation.{a}")).unwrap(), [q[k]; 2]);
            let orientation = pose.field(&format!("pose.orientation.{a}")).unwrap();
            assert_eq!(orientation, [q[k]; 2]);
        }
        assert_eq!(tf.text["parent_frame_id"], [WORLD_FRAME; 2]);
        assert_eq!(tf.text["child_frame_id"], [BODY_FRAME; 2]);
        assert_eq!(pose.text["frame_id"], [WORLD_FRAME; 2]);

        // Each schema declares its types under their own packages.
        let tf_schema = crate::protobuf_wire::Schema::parse(&frame_transform_schema()).unwrap();
        let pose_schema = crate::protobuf_wire::Schema::parse(&pose_in_frame_schema()).unwrap();
        for name in [
            "google.protobuf.Timestamp",
            "foxglove.Vector3",
            "foxglove.Quaternion",
        ] {
            assert!(tf_schema.has(name) && pose_schema.has(name), "{name}");
        }
        assert!(tf_schema.has(FRAME_TRANSFORM_NAME) && !tf_schema.has("tiltsim.Timestamp"));
        assert!(pose_schema.has("foxglove.Pose") && pose_schema.has(POSE_IN_FRAME_NAME));
    }

    /// A protobuf record decoded with the log's own schema is the record's JSON (the
    /// field tables, the encoders and the serde names agree), with distinct values in
    /// every field so that a swapped field number shows.
    #[test]
    fn protobuf_records_decode_to_their_json() {
        let schema = crate::protobuf_wire::Schema::parse(&proto_schema()).unwrap();
        let mut k = 0.0;
        let mut next = || {
            k += 1.0;
            k * 0.125 - 3.0
        };
        let mut v3 = || [next(), next(), next()];
        let state = StateRecord {
            pos_ned_m: v3(),
            v_ned_mps: v3(),
            v_b_mps: v3(),
            q_nb: [0.5, -0.5, 0.25, 0.75],
            roll_rad: 0.1,
            pitch_rad: -0.2,
            yaw_rad: 0.3,
            omega_b_radps: v3(),
            rotor_speed_revps: vec![50.0, 51.0, 52.0],
            tilt_rad: vec![1.5, 1.4, 1.3],
            surface_rad: vec![-0.01],
        };
        let wrench = |v3: &mut dyn FnMut() -> [f64; 3]| Wrench {
            force_b_n: v3(),
            moment_b_nm: v3(),
        };
        let forces = ForcesRecord {
            aero: wrench(&mut v3),
            rotors: vec![wrench(&mut v3), wrench(&mut v3)],
            gear: wrench(&mut v3),
            gravity: wrench(&mut v3),
            internal: wrench(&mut v3),
            total: wrench(&mut v3),
        };
        let actuators = ActuatorsRecord {
            rotor_speed_cmd_revps: vec![1.0, 2.0],
            rotor_speed_revps: vec![3.0, 4.0],
            tilt_cmd_rad: vec![5.0],
            tilt_rad: vec![6.0],
            surface_cmd_rad: vec![7.0, 8.0, 9.0],
            surface_rad: vec![],
        };
        let sensors = SensorsRecord {
            accel_b_mps2: v3(),
            gyro_b_radps: v3(),
            baro_alt_m: 120.5,
            airspeed_mps: 33.25,
            gnss_pos_ned_m: v3(),
            gnss_vel_ned_mps: v3(),
            extra: BTreeMap::from([("alpha_rad".into(), 0.05), ("beta_rad".into(), -0.01)]),
        };
        let check = |name: &str, rec: &dyn ProtoRecord, json: Value| {
            let mut buf = Vec::new();
            let mut e = Encoder::new(&mut buf);
            e.double(1, 12.5);
            rec.encode(&mut e);
            let mut expected = json;
            expected["time_s"] = 12.5.into();
            assert_eq!(schema.decode(name, &buf).unwrap(), expected, "{name}");
        };
        check("tiltsim.State", &state, st(&state));
        check("tiltsim.Forces", &forces, st(&forces));
        check("tiltsim.Actuators", &actuators, st(&actuators));
        check("tiltsim.Sensors", &sensors, st(&sensors));
        let pilot = PilotRecord {
            roll: 0.1,
            pitch: -0.2,
            yaw: 0.3,
            throttle: 0.6,
            tilt: 0.9,
            mode: "velocity".into(),
            extra: BTreeMap::from([("gear_down".into(), 1.0)]),
        };
        check("tiltsim.Pilot", &pilot, st(&pilot));
        let values = [("p_ref_degps", 1.5), ("moment_req_x_nm", -250.0)];
        let controller = ControllerMsg {
            mode: "velocity",
            values: NamedValues(&values),
        };
        check("tiltsim.Controller", &controller, st(&controller));
        // Every protobuf channel's schema name is a message type of the schema.
        for (topic, name, encoding) in STANDARD {
            if let Encoding::Proto = encoding {
                assert!(schema.has(name), "{topic}: {name}");
            }
        }
    }

    fn st<T: Serialize>(rec: &T) -> Value {
        serde_json::to_value(Stamped { time_s: 0.0, rec }).unwrap()
    }

    #[test]
    fn event_kinds_serialize_as_their_names() {
        for k in [
            EventKind::Info,
            EventKind::Warning,
            EventKind::Failure,
            EventKind::Criterion,
        ] {
            assert_eq!(serde_json::to_value(k).unwrap(), json!(k.as_str()));
        }
    }

    #[test]
    fn bad_options_and_times_are_errors() {
        let dir = std::env::temp_dir().join(format!("tiltsim-logopt-{}", std::process::id()));
        let p = dir.join("x.mcap");
        let m = RunMetadata::default();
        assert!(LogOptions::new()
            .chunk_period_s(0.0)
            .create(&p, &m)
            .is_err());
        assert!(LogOptions::new()
            .chunk_max_messages(0)
            .create(&p, &m)
            .is_err());
        assert!(LogOptions::new()
            .channel(topic::STATE, "x", json!({}))
            .create(&p, &m)
            .is_err());
        let mut log = RunLog::create(&p, &m).unwrap();
        assert!(log.log_event(-1.0, EventKind::Info, "x").is_err());
        assert!(log.log_event(f64::NAN, EventKind::Info, "x").is_err());
        assert!(log.log_json("/nope", 0.0, &json!({})).is_err());
        log.log_event(0.0, EventKind::Info, "ok").unwrap();
        let s = log.finish().unwrap();
        assert_eq!(s.total_messages, 1);
        assert_eq!(s.messages[topic::EVENTS], 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
