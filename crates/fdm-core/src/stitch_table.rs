//! Stitched-model tables (METHODS §4.1–4.3): trim states, trim inputs and the entries of
//! `[A B]` (and optionally `[C D]`) at the anchor points of a rectilinear grid of 1–4
//! scheduling parameters, in a versioned little-endian binary format.
//!
//! This module is the reader: [`Table::parse`] validates a whole file held in a borrowed
//! byte slice (a memory map, one `read`, or a `static` array on the flight computer) and
//! returns a view into it; nothing is copied, nothing is allocated, and no input makes it
//! panic. The writer lives in the host crate (`sim_cli::stitch_file`). The format is
//! documented in `docs/stitch-table-format.md`; in short (byte offsets, little-endian):
//!
//! ```text
//!   0  [u8; 8]  magic "TSSTITCH"
//!   8  u32      version (1)
//!  12  u32      n_axes (1..=4)         16 u32 n_x   20 u32 n_u   24 u32 n_y (0: no C, D)
//!  28  u32      n_rigid (9: u v w p q r φ θ ψ, in that order, first in the state)
//!  32  u64      data_offset (bytes, multiple of 8)   40 u64 record_len (f64 per point)
//!  48  u64      n_points (Π k_i)
//!  56  f64      mass [kg]   64 f64 × 6 inertia Jxx Jyy Jzz Jxy Jxz Jyz [kg m²]
//! 112  f64      gravity [m/s²]
//! 120  u32 × 4  axis kinds (1 airspeed m/s, 2 altitude m, 3 external)
//! 136  u32 × 4  axis point counts k_i (0 for unused axes)
//! 152  4 × 32 B axis names (UTF-8, NUL-padded)
//! 280  f64 × Σk_i  axis values (strictly increasing per axis)
//!      (n_x + n_u + n_y) × 32 B: name (24 B) and unit (8 B) of each state, input, output
//!      zero padding up to data_offset
//! data n_points records of record_len f64, grid points in row-major order (last axis
//!      fastest); a record is z_trim = [x_trim; u_trim] (n_z = n_x + n_u), then [A B]
//!      column-major (n_x × n_z), then [C D] column-major (n_y × n_z) when n_y > 0
//! end  u64      checksum: FNV-1a-64 over the preceding 8-byte words read as u64
//! ```
//!
//! Rows and columns of A for the Euler angles (states 6–8) follow METHODS §4.1: tables built
//! from a physical model hold no gravity or kinematic terms; the stitched plant
//! ([`crate::stitched`]) replaces the Euler-angle rows with the nonlinear kinematics.
use core::fmt;

/// The file's first eight bytes.
pub const MAGIC: [u8; 8] = *b"TSSTITCH";
/// The format version this reader understands.
pub const VERSION: u32 = 1;
/// Most scheduling parameters.
pub const MAX_AXES: usize = 4;
/// Bytes of one axis name, and of one state/input/output name record.
pub const NAME_BYTES: usize = 32;
/// Bytes of the name part of a name record (the rest is the unit).
pub const NAME_PART: usize = 24;
/// Rigid-body states at the head of the state vector: u, v, w, p, q, r, φ, θ, ψ.
pub const RIGID_STATES: usize = 9;
/// Offset of the axis values.
pub const AXIS_VALUES_OFFSET: usize = 280;
/// Largest state or input count accepted (keeps every size computation far from overflow).
pub const MAX_DIM: usize = 4096;

/// What a scheduling parameter is, so the plant knows where its value comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisKind {
    /// Airspeed `V = √(u² + w²)` [m/s] (METHODS §4.2); the matrices see it low-pass filtered.
    Airspeed,
    /// Altitude \[m\] (minus the NED down position).
    Altitude,
    /// Set by the caller (nacelle or tilt angle, flap) in the axis's own unit.
    External,
}

impl AxisKind {
    /// The kind of a header code.
    pub fn from_code(c: u32) -> Option<Self> {
        match c {
            1 => Some(Self::Airspeed),
            2 => Some(Self::Altitude),
            3 => Some(Self::External),
            _ => None,
        }
    }

    /// The header code of a kind.
    pub fn code(self) -> u32 {
        match self {
            Self::Airspeed => 1,
            Self::Altitude => 2,
            Self::External => 3,
        }
    }
}

/// Why a byte slice is not a valid table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TableError {
    /// Fewer bytes than the header (or the sizes it declares) need.
    Truncated {
        /// Bytes needed.
        needed: u64,
        /// Bytes present.
        got: u64,
    },
    /// More bytes than the header declares.
    TrailingBytes {
        /// Bytes expected.
        expected: u64,
        /// Bytes present.
        got: u64,
    },
    /// The first eight bytes are not [`MAGIC`].
    BadMagic,
    /// A version this reader does not know.
    UnsupportedVersion(u32),
    /// A header field is out of range.
    BadHeader {
        /// The field.
        field: &'static str,
        /// Its value.
        value: u64,
    },
    /// A value is NaN or infinite.
    NotFinite {
        /// What the value is.
        what: &'static str,
        /// Byte offset in the file.
        offset: u64,
    },
    /// Axis values are not strictly increasing.
    AxisNotIncreasing {
        /// Axis index.
        axis: usize,
        /// Index of the offending value.
        index: usize,
    },
    /// Two neighbouring axis values are further apart than the largest f64.
    AxisSpacing {
        /// Axis index.
        axis: usize,
        /// Index of the upper value.
        index: usize,
    },
    /// A name is not UTF-8.
    BadName {
        /// Byte offset of the name record.
        offset: u64,
    },
    /// The stored checksum does not match the contents.
    Checksum {
        /// The stored value.
        stored: u64,
        /// The computed value.
        computed: u64,
    },
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Truncated { needed, got } => {
                write!(f, "truncated: {got} bytes, the header needs {needed}")
            }
            Self::TrailingBytes { expected, got } => {
                write!(f, "{got} bytes, the header declares {expected}")
            }
            Self::BadMagic => write!(f, "not a stitched-model table (bad magic)"),
            Self::UnsupportedVersion(v) => {
                write!(f, "format version {v} (this reader knows {VERSION})")
            }
            Self::BadHeader { field, value } => write!(f, "header field {field} = {value}"),
            Self::NotFinite { what, offset } => {
                write!(f, "{what} at byte {offset} is NaN or infinite")
            }
            Self::AxisNotIncreasing { axis, index } => {
                write!(f, "axis {axis}: value {index} is not above the one before")
            }
            Self::AxisSpacing { axis, index } => write!(
                f,
                "axis {axis}: values {} and {index} are further apart than the largest f64",
                index - 1
            ),
            Self::BadName { offset } => write!(f, "name at byte {offset} is not UTF-8"),
            Self::Checksum { stored, computed } => write!(
                f,
                "checksum mismatch (stored {stored:#018x}, contents {computed:#018x})"
            ),
        }
    }
}

/// FNV-1a-64 offset basis.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
/// FNV-1a-64 prime.
pub const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// The checksum of `bytes` (length a multiple of 8; a ragged tail is ignored): FNV-1a-64
/// over 8-byte little-endian words.
pub fn checksum(bytes: &[u8]) -> u64 {
    let mut h = FNV_OFFSET;
    for c in bytes.chunks_exact(8) {
        h = (h ^ word(c)).wrapping_mul(FNV_PRIME);
    }
    h
}

fn word(c: &[u8]) -> u64 {
    match c.first_chunk::<8>() {
        Some(a) => u64::from_le_bytes(*a),
        None => 0,
    }
}

fn u32_at(b: &[u8], o: usize) -> u32 {
    match b.get(o..).and_then(|s| s.first_chunk::<4>()) {
        Some(a) => u32::from_le_bytes(*a),
        None => 0,
    }
}

fn u64_at(b: &[u8], o: usize) -> u64 {
    match b.get(o..).and_then(|s| s.first_chunk::<8>()) {
        Some(a) => u64::from_le_bytes(*a),
        None => 0,
    }
}

/// The f64 at byte offset `o` of `b` (0 past the end).
#[inline]
pub fn f64_at(b: &[u8], o: usize) -> f64 {
    f64::from_bits(u64_at(b, o))
}

/// A text field: the bytes up to the first NUL.
fn text(b: &[u8], o: usize, len: usize) -> Result<&str, TableError> {
    let raw = b.get(o..o + len).unwrap_or(&[]);
    let end = raw.iter().position(|&c| c == 0).unwrap_or(raw.len());
    core::str::from_utf8(&raw[..end]).map_err(|_| TableError::BadName { offset: o as u64 })
}

/// Bytes of the fixed part of the header, the axis values and the names.
fn header_bytes(n_axis_values: usize, n_names: usize) -> usize {
    AXIS_VALUES_OFFSET + 8 * n_axis_values + NAME_BYTES * n_names
}

/// The sizes a header declares, as the writer and the reader compute them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// States.
    pub n_x: usize,
    /// Inputs.
    pub n_u: usize,
    /// Outputs.
    pub n_y: usize,
    /// Points per axis (unused axes 0).
    pub counts: [usize; MAX_AXES],
    /// Scheduling parameters.
    pub n_axes: usize,
}

impl Layout {
    /// `n_x + n_u`.
    pub fn n_z(&self) -> usize {
        self.n_x + self.n_u
    }
    /// f64 per grid point.
    pub fn record_len(&self) -> usize {
        self.n_z() * (1 + self.n_x + self.n_y)
    }
    /// Grid points.
    pub fn n_points(&self) -> usize {
        self.counts[..self.n_axes].iter().product()
    }
    /// Offset of the data section (the header padded to 8 bytes).
    pub fn data_offset(&self) -> usize {
        let n_vals: usize = self.counts[..self.n_axes].iter().sum();
        header_bytes(n_vals, self.n_x + self.n_u + self.n_y).next_multiple_of(8)
    }
    /// Bytes of the whole file.
    pub fn file_len(&self) -> usize {
        self.data_offset() + 8 * self.n_points() * self.record_len() + 8
    }
    /// Byte offset of the name record of state `i`, input `n_x + i`, output `n_x + n_u + i`.
    pub fn name_offset(&self, i: usize) -> usize {
        let n_vals: usize = self.counts[..self.n_axes].iter().sum();
        AXIS_VALUES_OFFSET + 8 * n_vals + NAME_BYTES * i
    }
}

/// One scheduling parameter of a table.
#[derive(Clone, Copy, Debug)]
pub struct Axis<'a> {
    /// Where its value comes from.
    pub kind: AxisKind,
    /// Its name (e.g. `airspeed_mps`, `tilt_deg`).
    pub name: &'a str,
    values: &'a [u8],
}

impl<'a> Axis<'a> {
    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.values.len() / 8
    }
    /// True when the axis has no points (never, in a parsed table).
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
    /// Grid value `i` (0 past the end).
    pub fn value(&self, i: usize) -> f64 {
        f64_at(self.values, 8 * i)
    }
    /// The cell and weight of `v`: `(i, t)` with `v = (1 − t) x_i + t x_{i+1}`, by binary
    /// search; outside the grid the end cell is extended (`t < 0` or `t > 1`: linear
    /// extrapolation). A one-point axis gives `(0, 0)`.
    pub fn locate(&self, v: f64) -> (usize, f64) {
        let k = self.len();
        if k < 2 {
            return (0, 0.0);
        }
        // Largest i in [0, k-2] with x_i <= v (0 when v is below the grid).
        let (mut lo, mut hi) = (0usize, k - 1);
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if self.value(mid) <= v {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (x0, x1) = (self.value(lo), self.value(lo + 1));
        let t = (v - x0) / (x1 - x0);
        (lo, if t.is_finite() { t } else { 0.0 })
    }
}

/// A validated table borrowed from a byte slice.
#[derive(Clone, Copy, Debug)]
pub struct Table<'a> {
    bytes: &'a [u8],
    layout: Layout,
    axes: [Option<Axis<'a>>; MAX_AXES],
    data_offset: usize,
    /// Whole-vehicle mass \[kg\].
    pub mass_kg: f64,
    /// Inertia about the reference point, body axes: Jxx, Jyy, Jzz, Jxy, Jxz, Jyz [kg m²]
    /// (products with the sign of the tensor's off-diagonal entries).
    pub inertia_kgm2: [f64; 6],
    /// Gravity [m/s²].
    pub gravity_mps2: f64,
}

impl<'a> Table<'a> {
    /// Validates `bytes` (magic, version, sizes, axes, names, every value finite,
    /// checksum) and returns a view into them.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, TableError> {
        let got = bytes.len() as u64;
        if bytes.len() < AXIS_VALUES_OFFSET {
            if bytes.len() >= 8 && bytes[..8] != MAGIC {
                return Err(TableError::BadMagic);
            }
            return Err(TableError::Truncated {
                needed: AXIS_VALUES_OFFSET as u64,
                got,
            });
        }
        if bytes[..8] != MAGIC {
            return Err(TableError::BadMagic);
        }
        let version = u32_at(bytes, 8);
        if version != VERSION {
            return Err(TableError::UnsupportedVersion(version));
        }
        let bad = |field, value: u64| TableError::BadHeader { field, value };
        let n_axes = u32_at(bytes, 12) as usize;
        if !(1..=MAX_AXES).contains(&n_axes) {
            return Err(bad("n_axes", n_axes as u64));
        }
        let n_x = u32_at(bytes, 16) as usize;
        let n_u = u32_at(bytes, 20) as usize;
        let n_y = u32_at(bytes, 24) as usize;
        let n_rigid = u32_at(bytes, 28) as usize;
        if !(RIGID_STATES..=MAX_DIM).contains(&n_x) {
            return Err(bad("n_x", n_x as u64));
        }
        if n_u > MAX_DIM {
            return Err(bad("n_u", n_u as u64));
        }
        if n_y > MAX_DIM {
            return Err(bad("n_y", n_y as u64));
        }
        if n_rigid != RIGID_STATES {
            return Err(bad("n_rigid", n_rigid as u64));
        }
        let mut counts = [0usize; MAX_AXES];
        let mut kinds = [AxisKind::External; MAX_AXES];
        for a in 0..MAX_AXES {
            let k = u32_at(bytes, 136 + 4 * a) as usize;
            let code = u32_at(bytes, 120 + 4 * a);
            if a < n_axes {
                if !(1..=1 << 16).contains(&k) {
                    return Err(bad("axis_count", k as u64));
                }
                kinds[a] = AxisKind::from_code(code).ok_or(bad("axis_kind", code as u64))?;
                counts[a] = k;
            } else if k != 0 || code != 0 {
                return Err(bad("unused_axis", a as u64));
            }
        }
        let layout = Layout {
            n_x,
            n_u,
            n_y,
            counts,
            n_axes,
        };
        // Dimensions are bounded (MAX_DIM, 2^16 points per axis), so the record length and
        // header size fit; the point count and file size are checked.
        let n_points = counts[..n_axes]
            .iter()
            .try_fold(1u64, |p, &k| p.checked_mul(k as u64))
            .ok_or(bad("n_points", u64::MAX))?;
        let record_len = layout.record_len() as u64;
        let data_offset = layout.data_offset() as u64;
        if u64_at(bytes, 32) != data_offset {
            return Err(bad("data_offset", u64_at(bytes, 32)));
        }
        if u64_at(bytes, 40) != record_len {
            return Err(bad("record_len", u64_at(bytes, 40)));
        }
        if u64_at(bytes, 48) != n_points {
            return Err(bad("n_points", u64_at(bytes, 48)));
        }
        let needed = n_points
            .checked_mul(record_len)
            .and_then(|n| n.checked_mul(8))
            .and_then(|n| n.checked_add(data_offset + 8))
            .ok_or(bad("n_points", n_points))?;
        if got < needed {
            return Err(TableError::Truncated { needed, got });
        }
        if got > needed {
            return Err(TableError::TrailingBytes {
                expected: needed,
                got,
            });
        }
        let end = needed as usize - 8;
        let computed = checksum(&bytes[..end]);
        let stored = u64_at(bytes, end);
        if stored != computed {
            return Err(TableError::Checksum { stored, computed });
        }
        // Scalars.
        let finite = |what, o: usize| {
            let v = f64_at(bytes, o);
            if v.is_finite() {
                Ok(v)
            } else {
                Err(TableError::NotFinite {
                    what,
                    offset: o as u64,
                })
            }
        };
        let mass_kg = finite("mass", 56)?;
        if mass_kg <= 0.0 {
            return Err(bad("mass", mass_kg.to_bits()));
        }
        let mut inertia_kgm2 = [0.0; 6];
        for (i, j) in inertia_kgm2.iter_mut().enumerate() {
            *j = finite("inertia", 64 + 8 * i)?;
        }
        if inertia_kgm2[..3].iter().any(|&d| d <= 0.0) {
            return Err(bad("inertia", 0));
        }
        let gravity_mps2 = finite("gravity", 112)?;
        // Axes.
        let mut axes = [None; MAX_AXES];
        let mut o = AXIS_VALUES_OFFSET;
        for a in 0..n_axes {
            let name = text(bytes, 152 + NAME_BYTES * a, NAME_BYTES)?;
            let k = counts[a];
            for i in 0..k {
                let v = finite("axis value", o + 8 * i)?;
                if i > 0 {
                    let before = f64_at(bytes, o + 8 * (i - 1));
                    if v <= before {
                        return Err(TableError::AxisNotIncreasing { axis: a, index: i });
                    }
                    // The cell width divides in `Axis::locate`: an overflowing one (values
                    // of both signs near f64::MAX) would put the cell's top at weight 0.
                    if !(v - before).is_finite() {
                        return Err(TableError::AxisSpacing { axis: a, index: i });
                    }
                }
            }
            axes[a] = Some(Axis {
                kind: kinds[a],
                name,
                values: &bytes[o..o + 8 * k],
            });
            o += 8 * k;
        }
        for i in 0..n_x + n_u + n_y {
            let r = layout.name_offset(i);
            text(bytes, r, NAME_PART)?;
            text(bytes, r + NAME_PART, NAME_BYTES - NAME_PART)?;
        }
        // Data.
        let d0 = data_offset as usize;
        for (k, c) in bytes[d0..end].chunks_exact(8).enumerate() {
            if !f64::from_bits(word(c)).is_finite() {
                return Err(TableError::NotFinite {
                    what: "table entry",
                    offset: (d0 + 8 * k) as u64,
                });
            }
        }
        Ok(Self {
            bytes,
            layout,
            axes,
            data_offset: d0,
            mass_kg,
            inertia_kgm2,
            gravity_mps2,
        })
    }

    /// The sizes.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }
    /// States.
    pub fn n_x(&self) -> usize {
        self.layout.n_x
    }
    /// Inputs.
    pub fn n_u(&self) -> usize {
        self.layout.n_u
    }
    /// Outputs (0 when the table holds no C, D).
    pub fn n_y(&self) -> usize {
        self.layout.n_y
    }
    /// Scheduling parameters.
    pub fn n_axes(&self) -> usize {
        self.layout.n_axes
    }
    /// Axis `a` (None past the last).
    pub fn axis(&self, a: usize) -> Option<Axis<'a>> {
        self.axes.get(a).copied().flatten()
    }
    /// Grid points.
    pub fn n_points(&self) -> usize {
        self.layout.n_points()
    }

    fn name_record(&self, i: usize) -> (&'a str, &'a str) {
        let o = self.layout.name_offset(i);
        (
            text(self.bytes, o, NAME_PART).unwrap_or(""),
            text(self.bytes, o + NAME_PART, NAME_BYTES - NAME_PART).unwrap_or(""),
        )
    }
    /// Name and unit of state `i`.
    pub fn state_name(&self, i: usize) -> (&'a str, &'a str) {
        if i < self.layout.n_x {
            self.name_record(i)
        } else {
            ("", "")
        }
    }
    /// Name and unit of input `i`.
    pub fn input_name(&self, i: usize) -> (&'a str, &'a str) {
        if i < self.layout.n_u {
            self.name_record(self.layout.n_x + i)
        } else {
            ("", "")
        }
    }
    /// Name and unit of output `i`.
    pub fn output_name(&self, i: usize) -> (&'a str, &'a str) {
        if i < self.layout.n_y {
            self.name_record(self.layout.n_x + self.layout.n_u + i)
        } else {
            ("", "")
        }
    }

    /// Row-major index of a grid point from its per-axis indices (None when out of range).
    pub fn point_index(&self, idx: &[usize]) -> Option<usize> {
        if idx.len() != self.layout.n_axes {
            return None;
        }
        let mut p = 0usize;
        for (a, &i) in idx.iter().enumerate() {
            let k = self.layout.counts[a];
            if i >= k {
                return None;
            }
            p = p * k + i;
        }
        Some(p)
    }

    /// The record bytes of grid point `p` (empty past the last).
    pub fn record(&self, p: usize) -> &'a [u8] {
        let len = 8 * self.layout.record_len();
        let o = self.data_offset + p.saturating_mul(len);
        self.bytes.get(o..o.saturating_add(len)).unwrap_or(&[])
    }

    /// Entry `k` of the trim vector `z_trim = [x_trim; u_trim]` at point `p`.
    pub fn trim(&self, p: usize, k: usize) -> f64 {
        f64_at(self.record(p), 8 * k)
    }

    /// Entry `(i, j)` of `[A B]` at point `p` (`j < n_x`: A, else B column `j − n_x`).
    pub fn ab(&self, p: usize, i: usize, j: usize) -> f64 {
        let l = &self.layout;
        f64_at(self.record(p), 8 * (l.n_z() + j * l.n_x + i))
    }

    /// Entry `(i, j)` of `[C D]` at point `p` (0 when the table has no outputs).
    pub fn cd(&self, p: usize, i: usize, j: usize) -> f64 {
        let l = &self.layout;
        if i >= l.n_y {
            return 0.0;
        }
        f64_at(self.record(p), 8 * (l.n_z() * (1 + l.n_x) + j * l.n_y + i))
    }

    /// The bytes of `[A B]` at point `p` (column-major f64).
    pub fn ab_bytes(&self, p: usize) -> &'a [u8] {
        let l = &self.layout;
        let r = self.record(p);
        r.get(8 * l.n_z()..8 * l.n_z() * (1 + l.n_x)).unwrap_or(&[])
    }

    /// The bytes of the trim vector at point `p`.
    pub fn trim_bytes(&self, p: usize) -> &'a [u8] {
        let r = self.record(p);
        r.get(..8 * self.layout.n_z()).unwrap_or(&[])
    }
}
