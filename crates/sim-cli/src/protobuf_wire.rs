//! Protocol Buffers for the log's numeric channels: the wire format
//! (<https://protobuf.dev/programming-guides/encoding/>), message types declared as field
//! tables, their schema as a serialized `google.protobuf.FileDescriptorSet` (what MCAP's
//! `protobuf` schema encoding holds), and a decoder that reads any message of such a
//! schema into JSON.
//!
//! # Wire format used
//! A message is a sequence of `tag = (field_number << 3) | wire_type` (varint) followed by
//! the value: wire type 1 (I64) for `double` (8 bytes, little-endian, NaN and ±inf as
//! they are), wire type 2 (LEN: varint length, then the bytes) for strings, nested
//! messages and packed `repeated double`. A map `map<string, double>` is a repeated nested
//! entry message `{1: key, 2: value}`. The encoder writes every field, zeros included, and
//! packs repeated doubles; the decoder also takes unpacked repeated doubles, varint and
//! 32-bit numbers, and skips unknown fields, as any protobuf reader does.
//!
//! # Descriptors
//! A schema is a set of `.proto` files (`proto3`): [`file_descriptor_set`] makes one file
//! of package `tiltsim` holding every [`MessageType`] passed to it;
//! [`file_descriptor_set_of`] makes several [`ProtoFile`]s of any packages, each naming
//! the files it imports (as `foxglove/FrameTransform.proto` imports
//! `google/protobuf/timestamp.proto`), listed after them. A channel's schema name is the
//! full name of its message (`tiltsim.State`, `foxglove.FrameTransform`). Readers that
//! decode protobuf (Foxglove, the `mcap` tools, Python's `mcap-protobuf-support`) build the
//! message class from it.
use serde_json::{Map, Number, Value};
use std::collections::BTreeMap;

/// What a field holds.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    /// `double`.
    Double,
    /// `int64` (varint, two's complement).
    Int64,
    /// `int32` (varint, two's complement sign-extended to 64 bits).
    Int32,
    /// `repeated double` (packed).
    Doubles,
    /// `string`.
    Text,
    /// A nested message.
    Message(&'static MessageType),
    /// `repeated` nested messages.
    Messages(&'static MessageType),
    /// `map<string, double>`.
    NamedDoubles,
}

/// One field of a message type.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    /// Field name (also its JSON name).
    pub name: &'static str,
    /// Field number (the tag on the wire).
    pub number: u32,
    /// What it holds.
    pub kind: Kind,
}

/// A message type: its name in the package and its fields.
#[derive(Debug)]
pub struct MessageType {
    /// Name without the package (`State`).
    pub name: &'static str,
    /// Fields in declaration order.
    pub fields: &'static [Field],
}

/// The package of every message type.
pub const PACKAGE: &str = "tiltsim";

// ---------------------------------------------------------------------------------------
// Encoding
// ---------------------------------------------------------------------------------------

const WIRE_VARINT: u32 = 0;
const WIRE_I64: u32 = 1;
const WIRE_LEN: u32 = 2;
const WIRE_I32: u32 = 5;

fn put_varint(buf: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        buf.push((v as u8) | 0x80);
        v >>= 7;
    }
    buf.push(v as u8);
}

fn put_tag(buf: &mut Vec<u8>, number: u32, wire: u32) {
    put_varint(buf, u64::from(number << 3 | wire));
}

/// Appends protobuf fields to a buffer.
pub struct Encoder<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> Encoder<'a> {
    /// Appends to `buf` (which is not cleared).
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        Self { buf }
    }

    /// A varint field (`uint64`, `int32` ≥ 0, `bool`, an enum).
    pub fn varint(&mut self, number: u32, v: u64) {
        put_tag(self.buf, number, WIRE_VARINT);
        put_varint(self.buf, v);
    }

    /// An `int64` or `int32` field (a negative value takes ten bytes, as protobuf writes
    /// it).
    pub fn int(&mut self, number: u32, v: i64) {
        self.varint(number, v as u64);
    }

    /// A `double` field.
    pub fn double(&mut self, number: u32, v: f64) {
        put_tag(self.buf, number, WIRE_I64);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A packed `repeated double` field (nothing for an empty slice, as protobuf does).
    pub fn doubles(&mut self, number: u32, v: &[f64]) {
        if v.is_empty() {
            return;
        }
        put_tag(self.buf, number, WIRE_LEN);
        put_varint(self.buf, 8 * v.len() as u64);
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }

    /// A `string` field.
    pub fn text(&mut self, number: u32, s: &str) {
        self.bytes(number, s.as_bytes());
    }

    fn bytes(&mut self, number: u32, b: &[u8]) {
        put_tag(self.buf, number, WIRE_LEN);
        put_varint(self.buf, b.len() as u64);
        self.buf.extend_from_slice(b);
    }

    /// A nested message written by `body`.
    pub fn message(&mut self, number: u32, body: impl FnOnce(&mut Encoder<'_>)) {
        put_tag(self.buf, number, WIRE_LEN);
        // One byte of length reserved; the body is moved right if its length needs more.
        let at = self.buf.len();
        self.buf.push(0);
        body(&mut Encoder { buf: self.buf });
        let len = self.buf.len() - at - 1;
        if len < 0x80 {
            self.buf[at] = len as u8;
        } else {
            let mut head = Vec::with_capacity(10);
            put_varint(&mut head, len as u64);
            self.buf.splice(at..at + 1, head);
        }
    }

    /// A `map<string, double>` field.
    pub fn named_doubles<'k>(
        &mut self,
        number: u32,
        entries: impl IntoIterator<Item = (&'k str, f64)>,
    ) {
        for (k, v) in entries {
            self.message(number, |e| {
                e.text(1, k);
                e.double(2, v);
            });
        }
    }
}

// ---------------------------------------------------------------------------------------
// Descriptors (google/protobuf/descriptor.proto field numbers)
// ---------------------------------------------------------------------------------------

const TYPE_DOUBLE: u64 = 1;
const TYPE_INT64: u64 = 3;
const TYPE_INT32: u64 = 5;
const TYPE_STRING: u64 = 9;
const TYPE_MESSAGE: u64 = 11;
const LABEL_OPTIONAL: u64 = 1;
const LABEL_REPEATED: u64 = 3;

/// The map entry type's name of a map field (`extra` → `ExtraEntry`), as protoc names it.
fn map_entry_name(field: &str) -> String {
    let mut out = String::with_capacity(field.len() + 5);
    let mut upper = true;
    for c in field.chars() {
        if c == '_' {
            upper = true;
        } else if upper {
            out.extend(c.to_uppercase());
            upper = false;
        } else {
            out.push(c);
        }
    }
    out + "Entry"
}

fn field_descriptor(
    e: &mut Encoder<'_>,
    name: &str,
    number: u32,
    label: u64,
    ty: u64,
    type_name: &str,
) {
    e.text(1, name);
    e.varint(3, u64::from(number));
    e.varint(4, label);
    e.varint(5, ty);
    if !type_name.is_empty() {
        e.text(6, type_name);
    }
    e.text(10, name); // json_name: the field name itself
}

/// One `.proto` file of a [`file_descriptor_set_of`].
#[derive(Clone, Copy, Debug)]
pub struct ProtoFile<'a> {
    /// File name (`foxglove/FrameTransform.proto`).
    pub name: &'a str,
    /// Package (`foxglove`).
    pub package: &'a str,
    /// The files it imports, by name.
    pub dependencies: &'a [&'a str],
    /// The message types it declares.
    pub types: &'a [&'a MessageType],
}

/// The full name, with the leading dot, of message type `t` of one of `files` (by
/// identity); types of no file are taken to be of package `own_package`.
fn full_type_name(t: &MessageType, files: &[ProtoFile<'_>], own_package: &str) -> String {
    let package = files
        .iter()
        .find(|f| f.types.iter().any(|&u| core::ptr::eq(u, t)))
        .map_or(own_package, |f| f.package);
    format!(".{package}.{}", t.name)
}

fn message_descriptor(
    e: &mut Encoder<'_>,
    m: &MessageType,
    package: &str,
    files: &[ProtoFile<'_>],
) {
    e.text(1, m.name);
    for f in m.fields {
        e.message(2, |d| {
            let (label, ty, type_name) = match f.kind {
                Kind::Double => (LABEL_OPTIONAL, TYPE_DOUBLE, String::new()),
                Kind::Int64 => (LABEL_OPTIONAL, TYPE_INT64, String::new()),
                Kind::Int32 => (LABEL_OPTIONAL, TYPE_INT32, String::new()),
                Kind::Doubles => (LABEL_REPEATED, TYPE_DOUBLE, String::new()),
                Kind::Text => (LABEL_OPTIONAL, TYPE_STRING, String::new()),
                Kind::Message(t) => (
                    LABEL_OPTIONAL,
                    TYPE_MESSAGE,
                    full_type_name(t, files, package),
                ),
                Kind::Messages(t) => (
                    LABEL_REPEATED,
                    TYPE_MESSAGE,
                    full_type_name(t, files, package),
                ),
                Kind::NamedDoubles => (
                    LABEL_REPEATED,
                    TYPE_MESSAGE,
                    format!(".{package}.{}.{}", m.name, map_entry_name(f.name)),
                ),
            };
            field_descriptor(d, f.name, f.number, label, ty, &type_name);
        });
    }
    for f in m.fields {
        if let Kind::NamedDoubles = f.kind {
            e.message(3, |n| {
                n.text(1, &map_entry_name(f.name));
                n.message(2, |d| {
                    field_descriptor(d, "key", 1, LABEL_OPTIONAL, TYPE_STRING, "")
                });
                n.message(2, |d| {
                    field_descriptor(d, "value", 2, LABEL_OPTIONAL, TYPE_DOUBLE, "")
                });
                n.message(7, |o| o.varint(7, 1)); // MessageOptions.map_entry = true
            });
        }
    }
}

/// A serialized `FileDescriptorSet` of one file `file_name` (`proto3`, package
/// [`PACKAGE`]) declaring `types` (every type a field refers to must be among them).
pub fn file_descriptor_set(file_name: &str, types: &[&MessageType]) -> Vec<u8> {
    file_descriptor_set_of(&[ProtoFile {
        name: file_name,
        package: PACKAGE,
        dependencies: &[],
        types,
    }])
}

/// A serialized `FileDescriptorSet` of `files` (`proto3`), in their order (each after the
/// files it imports). A field's message type is named with the package of the file that
/// declares it.
pub fn file_descriptor_set_of(files: &[ProtoFile<'_>]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut e = Encoder::new(&mut out);
    for file in files {
        e.message(1, |f| {
            f.text(1, file.name);
            f.text(2, file.package);
            for d in file.dependencies {
                f.text(3, d);
            }
            for t in file.types {
                f.message(4, |m| message_descriptor(m, t, file.package, files));
            }
            f.text(12, "proto3");
        });
    }
    out
}

// ---------------------------------------------------------------------------------------
// Decoding
// ---------------------------------------------------------------------------------------

/// A field of a parsed descriptor.
#[derive(Clone, Debug, PartialEq)]
struct FieldInfo {
    name: String,
    number: u32,
    repeated: bool,
    ty: u64,
    /// Full name without the leading dot, for message fields.
    type_name: String,
    /// A map field: its type is a map entry (resolved once the whole set is parsed).
    map: bool,
}

#[derive(Clone, Debug, Default, PartialEq)]
struct MessageInfo {
    fields: Vec<FieldInfo>,
    map_entry: bool,
}

/// Message types parsed from a `FileDescriptorSet`, to decode messages into JSON.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Schema {
    types: BTreeMap<String, MessageInfo>,
}

/// A cursor over protobuf bytes.
struct Wire<'a> {
    b: &'a [u8],
}

type WireResult<T> = std::result::Result<T, String>;

impl<'a> Wire<'a> {
    fn varint(&mut self) -> WireResult<u64> {
        let mut v = 0u64;
        for i in 0..10 {
            let (&byte, rest) = self.b.split_first().ok_or("truncated varint")?;
            self.b = rest;
            v |= u64::from(byte & 0x7f) << (7 * i);
            if byte < 0x80 {
                return Ok(v);
            }
        }
        Err("varint longer than 10 bytes".into())
    }

    fn take(&mut self, n: usize) -> WireResult<&'a [u8]> {
        if n > self.b.len() {
            return Err(format!("{n} bytes announced, {} left", self.b.len()));
        }
        let (head, rest) = self.b.split_at(n);
        self.b = rest;
        Ok(head)
    }

    fn len_delimited(&mut self) -> WireResult<&'a [u8]> {
        let n = usize::try_from(self.varint()?).map_err(|_| "length beyond memory")?;
        self.take(n)
    }

    /// A value of wire type `wire` (`Varint` as the number, fixed-width as little-endian
    /// bytes, LEN as the contents); `None` for a wire type not supported (groups).
    fn value(&mut self, wire: u32) -> WireResult<Option<Raw<'a>>> {
        Ok(Some(match wire {
            WIRE_VARINT => Raw::Varint(self.varint()?),
            WIRE_I64 => Raw::I64(self.take(8)?.try_into().map_err(|_| "i64")?),
            WIRE_LEN => Raw::Len(self.len_delimited()?),
            WIRE_I32 => Raw::I32(self.take(4)?.try_into().map_err(|_| "i32")?),
            _ => return Ok(None),
        }))
    }

    /// The next field: number and raw value.
    fn field(&mut self) -> WireResult<(u32, Raw<'a>)> {
        let tag = self.varint()?;
        let number = u32::try_from(tag >> 3).map_err(|_| "field number too large")?;
        let wire = (tag & 7) as u32;
        let raw = self
            .value(wire)?
            .ok_or_else(|| format!("wire type {wire} of field {number} not supported"))?;
        Ok((number, raw))
    }
}

enum Raw<'a> {
    Varint(u64),
    I64([u8; 8]),
    Len(&'a [u8]),
    I32([u8; 4]),
}

fn parse_fields<'a>(
    bytes: &'a [u8],
    mut each: impl FnMut(u32, Raw<'a>) -> WireResult<()>,
) -> WireResult<()> {
    let mut w = Wire { b: bytes };
    while !w.b.is_empty() {
        let (n, raw) = w.field()?;
        each(n, raw)?;
    }
    Ok(())
}

fn text_of(raw: Raw<'_>, what: &str) -> WireResult<String> {
    match raw {
        Raw::Len(b) => String::from_utf8(b.to_vec()).map_err(|_| format!("{what}: not UTF-8")),
        _ => Err(format!("{what}: not a string")),
    }
}

fn varint_of(raw: Raw<'_>, what: &str) -> WireResult<u64> {
    match raw {
        Raw::Varint(v) => Ok(v),
        _ => Err(format!("{what}: not a varint")),
    }
}

impl Schema {
    /// Parses a serialized `FileDescriptorSet` (its messages, nested messages and fields;
    /// options other than `map_entry`, enums and services are ignored).
    pub fn parse(descriptor_set: &[u8]) -> WireResult<Self> {
        let mut schema = Schema::default();
        parse_fields(descriptor_set, |n, raw| {
            if n != 1 {
                return Ok(());
            }
            let Raw::Len(file) = raw else {
                return Err("FileDescriptorSet.file: not a message".into());
            };
            let mut package = String::new();
            let mut messages = Vec::new();
            parse_fields(file, |n, raw| {
                match (n, raw) {
                    (2, raw) => package = text_of(raw, "FileDescriptorProto.package")?,
                    (4, Raw::Len(m)) => messages.push(m),
                    _ => {}
                }
                Ok(())
            })?;
            let prefix = if package.is_empty() {
                String::new()
            } else {
                package + "."
            };
            for m in messages {
                schema.add_message(&prefix, m)?;
            }
            Ok(())
        })?;
        let entries: Vec<String> = (schema.types.iter())
            .filter(|(_, t)| t.map_entry)
            .map(|(name, _)| name.clone())
            .collect();
        for t in schema.types.values_mut() {
            for f in &mut t.fields {
                f.map = f.ty == TYPE_MESSAGE && entries.contains(&f.type_name);
            }
        }
        Ok(schema)
    }

    fn add_message(&mut self, prefix: &str, bytes: &[u8]) -> WireResult<()> {
        let mut name = String::new();
        let mut info = MessageInfo::default();
        let mut nested = Vec::new();
        parse_fields(bytes, |n, raw| {
            match (n, raw) {
                (1, raw) => name = text_of(raw, "DescriptorProto.name")?,
                (2, Raw::Len(f)) => info.fields.push(parse_field(f)?),
                (3, Raw::Len(m)) => nested.push(m),
                (7, Raw::Len(o)) => parse_fields(o, |n, raw| {
                    if n == 7 {
                        info.map_entry = varint_of(raw, "MessageOptions.map_entry")? != 0;
                    }
                    Ok(())
                })?,
                _ => {}
            }
            Ok(())
        })?;
        let full = format!("{prefix}{name}");
        for m in nested {
            self.add_message(&format!("{full}."), m)?;
        }
        self.types.insert(full, info);
        Ok(())
    }

    /// True when the schema declares the message type `full_name` (`tiltsim.State`).
    pub fn has(&self, full_name: &str) -> bool {
        self.types.contains_key(full_name)
    }

    /// Decodes one message of type `full_name` into a JSON object: every declared field,
    /// absent ones at their protobuf default (0, "", empty list or map; `null` for a
    /// message); repeated fields as arrays, maps as objects, nested messages as objects.
    /// Non-finite numbers become `null`. Unknown fields are skipped.
    pub fn decode(&self, full_name: &str, bytes: &[u8]) -> WireResult<Value> {
        self.decode_depth(full_name, bytes, 0)
    }

    fn decode_depth(&self, full_name: &str, bytes: &[u8], depth: u32) -> WireResult<Value> {
        if depth > 32 {
            return Err("messages nested deeper than 32".into());
        }
        let info = self
            .types
            .get(full_name)
            .ok_or_else(|| format!("message type {full_name} is not in the schema"))?;
        let mut values: Vec<Vec<Value>> = vec![Vec::new(); info.fields.len()];
        parse_fields(bytes, |n, raw| {
            let Some(i) = info.fields.iter().position(|f| f.number == n) else {
                return Ok(());
            };
            let f = &info.fields[i];
            let out = &mut values[i];
            match (f.ty, raw) {
                (TYPE_MESSAGE, Raw::Len(b)) => {
                    out.push(self.decode_depth(&f.type_name, b, depth + 1)?)
                }
                (TYPE_STRING, raw) => out.push(Value::String(text_of(raw, &f.name)?)),
                // Packed numbers.
                (ty, Raw::Len(b)) => {
                    let mut w = Wire { b };
                    while !w.b.is_empty() {
                        let raw = w.value(wire_type_of(ty))?.ok_or("packed element")?;
                        out.push(number(ty, raw, &f.name)?);
                    }
                }
                (ty, raw) => out.push(number(ty, raw, &f.name)?),
            }
            Ok(())
        })?;
        let mut obj = Map::new();
        for (f, vals) in info.fields.iter().zip(values) {
            let v = if f.map {
                let mut map = Map::new();
                for e in vals {
                    let key = match e.get("key") {
                        Some(Value::String(s)) => s.clone(),
                        Some(other) => other.to_string(),
                        None => String::new(),
                    };
                    map.insert(key, e.get("value").cloned().unwrap_or(Value::Null));
                }
                Value::Object(map)
            } else if f.repeated {
                Value::Array(vals)
            } else if let Some(last) = vals.into_iter().last() {
                last
            } else if f.ty == TYPE_MESSAGE {
                // Not set (message fields have presence; a default instance could recurse).
                Value::Null
            } else if f.ty == TYPE_STRING {
                Value::String(String::new())
            } else {
                Value::Number(Number::from(0))
            };
            obj.insert(f.name.clone(), v);
        }
        Ok(Value::Object(obj))
    }
}

fn parse_field(bytes: &[u8]) -> WireResult<FieldInfo> {
    let mut f = FieldInfo {
        name: String::new(),
        number: 0,
        repeated: false,
        ty: 0,
        type_name: String::new(),
        map: false,
    };
    parse_fields(bytes, |n, raw| {
        match n {
            1 => f.name = text_of(raw, "FieldDescriptorProto.name")?,
            3 => {
                f.number = u32::try_from(varint_of(raw, "FieldDescriptorProto.number")?)
                    .map_err(|_| "field number too large")?
            }
            4 => f.repeated = varint_of(raw, "FieldDescriptorProto.label")? == LABEL_REPEATED,
            5 => f.ty = varint_of(raw, "FieldDescriptorProto.type")?,
            6 => {
                let t = text_of(raw, "FieldDescriptorProto.type_name")?;
                f.type_name = t.strip_prefix('.').unwrap_or(&t).to_string();
            }
            _ => {}
        }
        Ok(())
    })?;
    Ok(f)
}

/// The wire type of a packed element of scalar type `ty` (descriptor.proto's numbering).
fn wire_type_of(ty: u64) -> u32 {
    match ty {
        1 | 6 | 16 => WIRE_I64, // double, fixed64, sfixed64
        2 | 7 | 15 => WIRE_I32, // float, fixed32, sfixed32
        _ => WIRE_VARINT,
    }
}

fn float(x: f64) -> Value {
    Number::from_f64(x).map_or(Value::Null, Value::Number)
}

/// A scalar of descriptor type `ty` from its raw value.
fn number(ty: u64, raw: Raw<'_>, name: &str) -> WireResult<Value> {
    Ok(match (ty, raw) {
        (1, Raw::I64(b)) => float(f64::from_le_bytes(b)),
        (6, Raw::I64(b)) => Value::from(u64::from_le_bytes(b)),
        (16, Raw::I64(b)) => Value::from(i64::from_le_bytes(b)),
        (2, Raw::I32(b)) => float(f64::from(f32::from_le_bytes(b))),
        (7, Raw::I32(b)) => Value::from(u32::from_le_bytes(b)),
        (15, Raw::I32(b)) => Value::from(i32::from_le_bytes(b)),
        (8, Raw::Varint(v)) => Value::Bool(v != 0),
        // int64, int32, enum: two's complement in 64 bits.
        (3 | 5 | 14, Raw::Varint(v)) => Value::from(v as i64),
        (4 | 13, Raw::Varint(v)) => Value::from(v),
        // sint32, sint64: zigzag.
        (17 | 18, Raw::Varint(v)) => Value::from((v >> 1) as i64 ^ -((v & 1) as i64)),
        (ty, _) => {
            return Err(format!(
                "field {name}: wire value does not fit its type {ty}"
            ))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    static INNER: MessageType = MessageType {
        name: "Inner",
        fields: &[Field {
            name: "x",
            number: 1,
            kind: Kind::Doubles,
        }],
    };
    static OUTER: MessageType = MessageType {
        name: "Outer",
        fields: &[
            Field {
                name: "time_s",
                number: 1,
                kind: Kind::Double,
            },
            Field {
                name: "inner",
                number: 2,
                kind: Kind::Message(&INNER),
            },
            Field {
                name: "list",
                number: 3,
                kind: Kind::Messages(&INNER),
            },
            Field {
                name: "mode",
                number: 4,
                kind: Kind::Text,
            },
            Field {
                name: "named_values",
                number: 5,
                kind: Kind::NamedDoubles,
            },
            Field {
                name: "empty",
                number: 300,
                kind: Kind::Doubles,
            },
        ],
    };

    fn encode_outer(long: usize) -> Vec<u8> {
        let mut buf = Vec::new();
        let mut e = Encoder::new(&mut buf);
        e.double(1, -0.5);
        e.message(2, |i| i.doubles(1, &[1.0, f64::NAN]));
        for k in [0, long] {
            e.message(3, |i| i.doubles(1, &vec![2.5; k]));
        }
        e.text(4, "hover");
        e.named_doubles(5, [("a_m", 1.0), ("b", 2.0)]);
        e.doubles(300, &[]);
        buf
    }

    #[test]
    fn a_message_decodes_to_the_json_of_its_fields() {
        let schema = Schema::parse(&file_descriptor_set("t.proto", &[&INNER, &OUTER])).unwrap();
        assert!(schema.has("tiltsim.Outer") && schema.has("tiltsim.Outer.NamedValuesEntry"));
        // 20 doubles make a nested message longer than 127 bytes (two length bytes).
        let v = schema.decode("tiltsim.Outer", &encode_outer(20)).unwrap();
        let expected = serde_json::json!({
            "time_s": -0.5,
            "inner": {"x": [1.0, null]},
            "list": [{"x": []}, {"x": vec![2.5; 20]}],
            "mode": "hover",
            "named_values": {"a_m": 1.0, "b": 2.0},
            "empty": [],
        });
        assert_eq!(v, expected);
        // Absent fields take their defaults.
        let d = schema.decode("tiltsim.Outer", &[]).unwrap();
        assert_eq!(d["time_s"], 0);
        assert_eq!(d["inner"], Value::Null);
        assert_eq!(d["list"], serde_json::json!([]));
        assert_eq!(d["mode"], "");
    }

    #[test]
    fn varints_and_tags_follow_the_protobuf_examples() {
        // protobuf.dev's encoding guide: 150 in field 1 is 08 96 01.
        let mut b = Vec::new();
        Encoder::new(&mut b).varint(1, 150);
        assert_eq!(b, [0x08, 0x96, 0x01]);
        // A double 1.0 in field 2: tag 0x11, then the IEEE bytes little-endian.
        let mut d = Vec::new();
        Encoder::new(&mut d).double(2, 1.0);
        assert_eq!(d, [0x11, 0, 0, 0, 0, 0, 0, 0xf0, 0x3f]);
    }

    #[test]
    fn damaged_messages_are_errors_not_panics() {
        let schema = Schema::parse(&file_descriptor_set("t.proto", &[&INNER, &OUTER])).unwrap();
        let good = encode_outer(20);
        for cut in 0..good.len() {
            let _ = schema.decode("tiltsim.Outer", &good[..cut]);
        }
        assert!(schema
            .decode("tiltsim.Outer", &good[..good.len() - 3])
            .is_err());
        assert!(schema.decode("tiltsim.Nope", &good).is_err());
        assert!(Schema::parse(&[0x0a, 0x05, 1]).is_err());
    }

    proptest::proptest! {
        /// Any bytes, as a message or as a schema: a value or an error, never a panic.
        #[test]
        fn any_bytes_decode_or_fail_cleanly(
            bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..300),
            flip in 0usize..300,
        ) {
            let set = file_descriptor_set("t.proto", &[&INNER, &OUTER]);
            let schema = Schema::parse(&set).unwrap();
            let _ = schema.decode("tiltsim.Outer", &bytes);
            let _ = Schema::parse(&bytes);
            // A good message and a good schema with one byte changed.
            let mut msg = encode_outer(20);
            let i = flip % msg.len();
            msg[i] ^= 0x5a;
            let _ = schema.decode("tiltsim.Outer", &msg);
            let mut bad_set = set.clone();
            let j = flip % bad_set.len();
            bad_set[j] ^= 0xa5;
            if let Ok(s) = Schema::parse(&bad_set) {
                let _ = s.decode("tiltsim.Outer", &encode_outer(3));
            }
        }
    }
}
