//! Reading run logs ([`crate::log_mcap`]) back into columns: channel → field → `Vec<f64>`,
//! with each channel's time column (the messages' log times in seconds).
//!
//! The file is read front to back with the `mcap` crate's streaming record reader, so a
//! log whose writer was killed (no summary, a chunk cut short) still yields every message
//! of its complete chunks. A chunk's messages are taken only once the whole chunk has been
//! read and decompressed, so a partial chunk adds nothing. How reading ended is reported in
//! [`ReadStatus`], not as an error: only a file that cannot be opened or is not MCAP at
//! all is an error.
//!
//! Messages are decoded by their channel's message encoding: `json`, or `protobuf` with
//! the channel's `FileDescriptorSet` schema ([`crate::protobuf_wire::Schema`]; absent
//! fields at their protobuf defaults), into the same JSON tree. A channel whose protobuf
//! schema cannot be parsed, or does not declare the schema's message, keeps its messages
//! undecoded ([`ChannelData::undecoded`]). They are flattened to field
//! names: objects by `.` (`aero.force_b_n`), arrays
//! by index (`pos_ned_m[2]`, `rotors[1].force_b_n[0]`). Numbers are read as `f64`, booleans
//! as 0/1, `null` as NaN; strings go to text columns. Every column of a channel has one
//! entry per message: a field missing from a message (a variable-length array that was
//! shorter) is NaN there (an empty string for text).
use crate::error::{Error, Result};
use crate::protobuf_wire::Schema;
use crate::trajectory::Trajectory;
use mcap::records::{op, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

/// One channel's messages as columns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChannelData {
    /// The channel's topic.
    pub topic: String,
    /// Its schema's name (empty without a schema).
    pub schema_name: String,
    /// Its schema's encoding (`protobuf` or `jsonschema` for tiltsim logs).
    pub schema_encoding: String,
    /// Its message encoding (`protobuf` or `json` for tiltsim logs).
    pub message_encoding: String,
    /// Log time of each message \[s\].
    pub time: Vec<f64>,
    /// Numeric fields by flattened name, one entry per message.
    pub fields: BTreeMap<String, Vec<f64>>,
    /// Text fields by flattened name, one entry per message.
    pub text: BTreeMap<String, Vec<String>>,
    /// Messages that could not be decoded (not a JSON object, not a message of the channel's
    /// protobuf schema, another encoding): counted in `time`, their fields are missing.
    pub undecoded: u64,
}

impl ChannelData {
    /// Number of messages.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// True when the channel has no message.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// A numeric column by flattened name.
    pub fn field(&self, name: &str) -> Option<&[f64]> {
        self.fields.get(name).map(Vec::as_slice)
    }

    /// The numeric columns as a table: `time` first, then the fields in name order.
    pub fn to_trajectory(&self) -> Trajectory {
        let mut names = vec!["time"];
        names.extend(self.fields.keys().map(String::as_str));
        let mut t = Trajectory::new(&names);
        let cols: Vec<&Vec<f64>> = self.fields.values().collect();
        let mut row = Vec::with_capacity(names.len());
        for (i, &time) in self.time.iter().enumerate() {
            row.clear();
            row.push(time);
            row.extend(cols.iter().map(|c| c[i]));
            t.push_row(&row);
        }
        t
    }

    fn push(&mut self, log_time_ns: u64, data: &[u8], proto: Option<&Schema>) {
        let row = self.time.len();
        self.time.push(log_time_ns as f64 * 1e-9);
        let value = match (self.message_encoding.as_str(), proto) {
            ("json", _) => serde_json::from_slice::<Value>(data).ok(),
            ("protobuf", Some(schema)) => schema.decode(&self.schema_name, data).ok(),
            _ => None,
        };
        match value {
            Some(v @ Value::Object(_)) => {
                flatten(&v, &mut String::new(), &mut |name, leaf| match leaf {
                    Leaf::Number(x) => {
                        let col = self
                            .fields
                            .entry(name.to_string())
                            .or_insert_with(|| vec![f64::NAN; row]);
                        // A repeated key within one message keeps the last value.
                        if col.len() > row {
                            col.truncate(row);
                        }
                        col.push(x);
                    }
                    Leaf::Text(s) => {
                        let col = self
                            .text
                            .entry(name.to_string())
                            .or_insert_with(|| vec![String::new(); row]);
                        if col.len() > row {
                            col.truncate(row);
                        }
                        col.push(s.to_string());
                    }
                });
            }
            _ => self.undecoded += 1,
        }
        let n = row + 1;
        for col in self.fields.values_mut() {
            col.resize(n, f64::NAN);
        }
        for col in self.text.values_mut() {
            col.resize(n, String::new());
        }
    }
}

enum Leaf<'a> {
    Number(f64),
    Text(&'a str),
}

fn flatten<'a>(v: &'a Value, name: &mut String, out: &mut dyn FnMut(&str, Leaf<'a>)) {
    let len = name.len();
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                if len > 0 {
                    name.push('.');
                }
                name.push_str(k);
                flatten(x, name, out);
                name.truncate(len);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                name.push('[');
                name.push_str(&i.to_string());
                name.push(']');
                flatten(x, name, out);
                name.truncate(len);
            }
        }
        Value::Number(x) => out(name, Leaf::Number(x.as_f64().unwrap_or(f64::NAN))),
        Value::Bool(b) => out(name, Leaf::Number(if *b { 1.0 } else { 0.0 })),
        Value::Null => out(name, Leaf::Number(f64::NAN)),
        Value::String(s) => out(name, Leaf::Text(s)),
    }
}

/// How reading a log ended.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadStatus {
    /// The file's size \[bytes\].
    pub bytes: u64,
    /// The data section ended properly (a data-end record was read).
    pub data_end: bool,
    /// The summary section (with its statistics) and the footer were read: the writer
    /// finished the file.
    pub summary_present: bool,
    /// Why reading stopped before the end of a complete file (`None` for a complete file):
    /// for a killed writer, the incomplete record (usually a chunk) at the end.
    pub truncated: Option<String>,
    /// Byte offset just past the last complete record read.
    pub complete_bytes: u64,
    /// Complete chunks read.
    pub chunks: u64,
    /// Messages read.
    pub messages: u64,
    /// Message counts per topic from the summary's statistics (when present).
    pub expected_messages: Option<BTreeMap<String, u64>>,
}

/// A log read back as columns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogData {
    /// Channels by topic (every channel declared, with or without messages).
    pub channels: BTreeMap<String, ChannelData>,
    /// Metadata records by name (a repeated name keeps the last record).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// How reading ended.
    pub status: ReadStatus,
}

impl LogData {
    /// A channel by topic.
    pub fn channel(&self, topic: &str) -> Option<&ChannelData> {
        self.channels.get(topic)
    }
}

/// Reads the log at `path` (complete or cut short).
pub fn read_log(path: impl AsRef<Path>) -> Result<LogData> {
    let path = path.as_ref();
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    read_from(std::io::BufReader::new(file), len, path)
}

/// Reads a log held in memory; `name` is used in error messages.
pub fn read_log_bytes(bytes: &[u8], name: &Path) -> Result<LogData> {
    read_from(bytes, bytes.len() as u64, name)
}

struct Reader {
    data: LogData,
    /// Schema id → name, encoding, data.
    schemas: BTreeMap<u16, (String, String, Vec<u8>)>,
    /// Channel id → topic.
    channels: BTreeMap<u16, String>,
    /// Channel id → the parsed schema of a protobuf channel.
    proto: BTreeMap<u16, Schema>,
    stats: Option<BTreeMap<u16, u64>>,
}

impl Reader {
    /// Takes one record from the file (or from a chunk).
    fn take(&mut self, record: Record<'_>) -> std::result::Result<(), String> {
        match record {
            Record::Schema { header, data } => {
                self.schemas
                    .entry(header.id)
                    .or_insert_with(|| (header.name, header.encoding, data.into_owned()));
            }
            // A channel repeated (in the summary) is already known.
            Record::Channel(c) if !self.channels.contains_key(&c.id) => {
                let (schema_name, schema_encoding, schema_data) =
                    match c.schema_id {
                        0 => Default::default(),
                        id => self.schemas.get(&id).cloned().ok_or_else(|| {
                            format!("channel {} uses unknown schema {id}", c.topic)
                        })?,
                    };
                // A schema this reader cannot use leaves the channel's messages undecoded
                // (counted, no fields) rather than ending the read.
                if c.message_encoding == "protobuf" && schema_encoding == "protobuf" {
                    if let Ok(schema) = Schema::parse(&schema_data) {
                        if schema.has(&schema_name) {
                            self.proto.insert(c.id, schema);
                        }
                    }
                }
                self.data
                    .channels
                    .entry(c.topic.clone())
                    .or_insert_with(|| ChannelData {
                        topic: c.topic.clone(),
                        schema_name,
                        schema_encoding,
                        message_encoding: c.message_encoding.clone(),
                        ..Default::default()
                    });
                self.channels.insert(c.id, c.topic);
            }
            Record::Message { header, data } => {
                let topic = self
                    .channels
                    .get(&header.channel_id)
                    .ok_or_else(|| format!("message on unknown channel {}", header.channel_id))?;
                if let Some(ch) = self.data.channels.get_mut(topic) {
                    ch.push(header.log_time, &data, self.proto.get(&header.channel_id));
                }
                self.data.status.messages += 1;
            }
            Record::Metadata(m) => {
                self.data.metadata.insert(m.name, m.metadata);
            }
            Record::Statistics(s) => self.stats = Some(s.channel_message_counts),
            Record::DataEnd(_) => self.data.status.data_end = true,
            _ => {}
        }
        Ok(())
    }
}

fn read_from<R: Read>(mut source: R, len: u64, path: &Path) -> Result<LogData> {
    let mut reader = Reader {
        data: LogData::default(),
        schemas: BTreeMap::new(),
        channels: BTreeMap::new(),
        proto: BTreeMap::new(),
        stats: None,
    };
    reader.data.status.bytes = len;
    // No record can be longer than the file: this bounds what a corrupt or placeholder
    // length (a chunk whose writer was killed) can make the reader allocate.
    let limit = usize::try_from(len).unwrap_or(usize::MAX);
    let mut lin = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_record_length_limit(limit),
    );
    let magic = mcap::MAGIC.len() as u64;
    let mut offset = 0u64;
    let mut footer = false;
    let mut stop: Option<String> = None;
    while let Some(event) = lin.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(n)) => {
                let n = source.read(lin.insert(n)).map_err(|e| Error::io(path, e))?;
                lin.notify_read(n);
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                let record_len = 1 + 8 + data.len() as u64;
                let result = mcap::parse_record(opcode, data)
                    .map_err(|e| e.to_string())
                    .and_then(|record| match record {
                        Record::Chunk { header, data } => {
                            // Decompress the whole chunk before taking any of it.
                            let records = mcap::read::ChunkReader::new(header, &data)
                                .and_then(|r| r.collect::<mcap::McapResult<Vec<_>>>())
                                .map_err(|e| format!("chunk: {e}"))?;
                            for r in records {
                                reader.take(r)?;
                            }
                            reader.data.status.chunks += 1;
                            Ok(())
                        }
                        other => reader.take(other),
                    });
                if let Err(reason) = result {
                    stop = Some(format!("record at byte {}: {reason}", offset.max(magic)));
                    break;
                }
                offset = offset.max(magic) + record_len;
                if opcode == op::FOOTER {
                    footer = true;
                }
            }
            Err(mcap::McapError::BadMagic) if offset == 0 => {
                return Err(Error::log(path, "not an MCAP file (no MCAP magic)"));
            }
            Err(e) => {
                stop = Some(match e {
                    mcap::McapError::UnexpectedEof | mcap::McapError::RecordTooLarge { .. } => {
                        format!(
                            "incomplete record after byte {offset} of {len} \
                             (the writer stopped before finishing the file)"
                        )
                    }
                    other => format!("after byte {offset}: {other}"),
                });
                break;
            }
        }
    }
    if stop.is_none() && footer {
        offset += magic; // the end magic after the footer
    }
    let status = &mut reader.data.status;
    status.complete_bytes = offset;
    status.truncated = stop;
    if let Some(stats) = &reader.stats {
        status.summary_present = footer;
        status.expected_messages = Some(
            stats
                .iter()
                .filter_map(|(id, n)| reader.channels.get(id).map(|t| (t.clone(), *n)))
                .collect(),
        );
    }
    Ok(reader.data)
}
