//! Writing and loading stitched-model tables (the format of
//! [`fdm_core::stitch_table`], documented in `docs/stitch-table-format.md`).
//!
//! [`TableData`] is the owned, in-memory form a builder fills; [`TableData::to_bytes`]
//! serializes it (header, names, records, checksum) and [`TableData::write`] writes it
//! atomically. [`load`] reads a file with one read and validates it with the no_std
//! reader ([`parse`]), turning its errors into [`Error::Data`] naming the file; [`check_names`]
//! compares a table's states and inputs with the ones a model expects.
use crate::error::{Error, Result};
use crate::output::write_atomic;
use fdm_core::stitch_table::{
    checksum, AxisKind, Layout, Table, AXIS_VALUES_OFFSET, MAGIC, MAX_AXES, NAME_BYTES, NAME_PART,
    RIGID_STATES, VERSION,
};
use std::path::Path;

/// The names of the rigid-body states that open every table, with their units (those of
/// the linear model's first coordinates).
pub const RIGID_NAMES: [(&str, &str); RIGID_STATES] = fdm_core::linearize::RIGID_BODY_STATE_NAMES;

/// One scheduling parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisData {
    /// Where its value comes from.
    pub kind: AxisKind,
    /// Name with unit, e.g. `airspeed_mps`.
    pub name: String,
    /// Grid values, strictly increasing.
    pub values: Vec<f64>,
}

/// A table in memory (module header).
#[derive(Clone, Debug, PartialEq)]
pub struct TableData {
    /// Scheduling parameters (1–4).
    pub axes: Vec<AxisData>,
    /// State names and units (the first nine are [`RIGID_NAMES`]).
    pub states: Vec<(String, String)>,
    /// Input names and units.
    pub inputs: Vec<(String, String)>,
    /// Output names and units (empty: no C, D).
    pub outputs: Vec<(String, String)>,
    /// Whole-vehicle mass \[kg\].
    pub mass_kg: f64,
    /// Jxx, Jyy, Jzz, Jxy, Jxz, Jyz [kg m²].
    pub inertia_kgm2: [f64; 6],
    /// Gravity [m/s²].
    pub gravity_mps2: f64,
    /// The records of every grid point, row-major (last axis fastest), each
    /// [`Layout::record_len`] f64: trim, `[A B]` column-major, `[C D]` column-major.
    pub records: Vec<f64>,
}

impl TableData {
    /// The sizes.
    pub fn layout(&self) -> Layout {
        let mut counts = [0usize; MAX_AXES];
        for (c, a) in counts.iter_mut().zip(&self.axes) {
            *c = a.values.len();
        }
        Layout {
            n_x: self.states.len(),
            n_u: self.inputs.len(),
            n_y: self.outputs.len(),
            counts,
            n_axes: self.axes.len(),
        }
    }

    /// A table of these names and axes with zeroed records.
    pub fn zeroed(
        axes: Vec<AxisData>,
        states: Vec<(String, String)>,
        inputs: Vec<(String, String)>,
    ) -> Self {
        let mut t = Self {
            axes,
            states,
            inputs,
            outputs: Vec::new(),
            mass_kg: 1.0,
            inertia_kgm2: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
            gravity_mps2: crate::units::G0_MPS2,
            records: Vec::new(),
        };
        let l = t.layout();
        t.records = vec![0.0; l.n_points() * l.record_len()];
        t
    }

    /// The record of grid point `p`, mutable.
    pub fn record_mut(&mut self, p: usize) -> &mut [f64] {
        let n = self.layout().record_len();
        &mut self.records[p * n..(p + 1) * n]
    }

    /// The serialized table (module header). Fails on names too long for their fields,
    /// more than four axes or records of the wrong length.
    pub fn to_bytes(&self) -> std::result::Result<Vec<u8>, String> {
        let l = self.layout();
        if !(1..=MAX_AXES).contains(&l.n_axes) {
            return Err(format!("{} scheduling axes (1 to {MAX_AXES})", l.n_axes));
        }
        if self.records.len() != l.n_points() * l.record_len() {
            return Err(format!(
                "{} record values, the grid needs {}",
                self.records.len(),
                l.n_points() * l.record_len()
            ));
        }
        let mut b: Vec<u8> = Vec::with_capacity(l.file_len());
        b.extend_from_slice(&MAGIC);
        for v in [
            VERSION,
            l.n_axes as u32,
            l.n_x as u32,
            l.n_u as u32,
            l.n_y as u32,
            RIGID_STATES as u32,
        ] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in [l.data_offset(), l.record_len(), l.n_points()] {
            b.extend_from_slice(&(v as u64).to_le_bytes());
        }
        b.extend_from_slice(&self.mass_kg.to_le_bytes());
        for j in self.inertia_kgm2 {
            b.extend_from_slice(&j.to_le_bytes());
        }
        b.extend_from_slice(&self.gravity_mps2.to_le_bytes());
        for a in 0..MAX_AXES {
            let code = self.axes.get(a).map_or(0, |x| x.kind.code());
            b.extend_from_slice(&code.to_le_bytes());
        }
        for a in 0..MAX_AXES {
            b.extend_from_slice(&(l.counts[a] as u32).to_le_bytes());
        }
        for a in 0..MAX_AXES {
            let name = self.axes.get(a).map_or("", |x| x.name.as_str());
            put_text(&mut b, name, NAME_BYTES, "axis name")?;
        }
        debug_assert_eq!(b.len(), AXIS_VALUES_OFFSET);
        for a in &self.axes {
            for v in &a.values {
                b.extend_from_slice(&v.to_le_bytes());
            }
        }
        for (n, u) in self.states.iter().chain(&self.inputs).chain(&self.outputs) {
            put_text(&mut b, n, NAME_PART, "name")?;
            put_text(&mut b, u, NAME_BYTES - NAME_PART, "unit")?;
        }
        b.resize(l.data_offset(), 0);
        for v in &self.records {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let sum = checksum(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        Ok(b)
    }

    /// Serializes, checks the bytes with the reader and writes them atomically to `path`.
    pub fn write(&self, path: &Path) -> Result<()> {
        let bytes = self.to_bytes().map_err(|r| data_error(path, r))?;
        Table::parse(&bytes).map_err(|e| data_error(path, e.to_string()))?;
        write_atomic(path, &bytes)
    }
}

fn put_text(b: &mut Vec<u8>, s: &str, len: usize, what: &str) -> std::result::Result<(), String> {
    if s.len() > len || s.as_bytes().contains(&0) {
        return Err(format!(
            "{what} {s:?} is longer than {len} bytes or holds NUL"
        ));
    }
    b.extend_from_slice(s.as_bytes());
    b.resize(b.len() + len - s.len(), 0);
    Ok(())
}

fn data_error(path: &Path, reason: impl Into<String>) -> Error {
    Error::Data {
        file: path.to_path_buf(),
        line: 0,
        reason: reason.into(),
    }
}

/// Reads the table file at `path` with one read and validates it ([`parse`]); the bytes
/// are returned for [`Table::parse`] to borrow (it cannot fail on them again).
pub fn load(path: &Path) -> Result<Vec<u8>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(path, &bytes)?;
    Ok(bytes)
}

/// Validates table bytes that came from `path` with the no_std reader; its error becomes
/// an [`Error::Data`] naming the file.
pub fn parse<'a>(path: &Path, bytes: &'a [u8]) -> Result<Table<'a>> {
    Table::parse(bytes).map_err(|e| data_error(path, e.to_string()))
}

/// Checks that `table` has exactly the `states` and `inputs` (names) expected, in order,
/// and the axis names `axes` when given.
pub fn check_names(
    path: &Path,
    table: &Table<'_>,
    states: &[String],
    inputs: &[String],
    axes: Option<&[String]>,
) -> Result<()> {
    if table.n_x() != states.len() || table.n_u() != inputs.len() {
        return Err(data_error(
            path,
            format!(
                "{} states and {} inputs, the model has {} and {}",
                table.n_x(),
                table.n_u(),
                states.len(),
                inputs.len()
            ),
        ));
    }
    for (i, s) in states.iter().enumerate() {
        let (n, _) = table.state_name(i);
        if n != s {
            return Err(data_error(
                path,
                format!("state {i} is {n:?}, the model's is {s:?}"),
            ));
        }
    }
    for (i, s) in inputs.iter().enumerate() {
        let (n, _) = table.input_name(i);
        if n != s {
            return Err(data_error(
                path,
                format!("input {i} is {n:?}, the model's is {s:?}"),
            ));
        }
    }
    if let Some(axes) = axes {
        let names: Vec<&str> = (0..table.n_axes())
            .filter_map(|a| table.axis(a).map(|x| x.name))
            .collect();
        if names != axes.iter().map(String::as_str).collect::<Vec<_>>() {
            return Err(data_error(
                path,
                format!("scheduling axes {names:?}, expected {axes:?}"),
            ));
        }
    }
    Ok(())
}
