//! A time history as named columns, and its CSV form.
use crate::error::{Error, Result};
#[cfg(feature = "full")]
use crate::output::write_atomic;
#[cfg(feature = "full")]
use serde_json::ser::{CompactFormatter, Formatter};
use std::path::Path;

/// A table of named columns of equal length; the first is usually `time`.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Trajectory {
    /// An empty table with these column names.
    pub fn new(names: &[&str]) -> Self {
        Self {
            names: names.iter().map(|s| s.to_string()).collect(),
            columns: vec![Vec::new(); names.len()],
        }
    }

    /// Appends a row (extra values are ignored, missing ones are NaN).
    pub fn push_row(&mut self, row: &[f64]) {
        for (i, c) in self.columns.iter_mut().enumerate() {
            c.push(row.get(i).copied().unwrap_or(f64::NAN));
        }
    }

    /// Column names in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// A column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// Columns in order.
    pub fn columns(&self) -> impl Iterator<Item = (&str, &[f64])> {
        self.names
            .iter()
            .map(String::as_str)
            .zip(self.columns.iter().map(Vec::as_slice))
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The table as CSV text (header line, then rows with full round-trip precision:
    /// the shortest decimal form that reads back to the same `f64`, `NaN`, `inf`, `-inf`).
    /// With the `full` feature (serde_json's float formatter).
    #[cfg(feature = "full")]
    pub fn to_csv(&self) -> String {
        let mut s = self.names.join(",").into_bytes();
        s.push(b'\n');
        // A row is about 16 bytes per column.
        s.reserve(self.len() * self.columns.len() * 16);
        for r in 0..self.len() {
            for (i, c) in self.columns.iter().enumerate() {
                if i > 0 {
                    s.push(b',');
                }
                push_number(&mut s, c[r]);
            }
            s.push(b'\n');
        }
        // Only ASCII was written after the (UTF-8) names.
        String::from_utf8(s).unwrap_or_default()
    }

    /// Writes the CSV form to `path` atomically.
    #[cfg(feature = "full")]
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        write_atomic(path, self.to_csv().as_bytes())
    }

    /// Reads a CSV with a header line of column names and numeric rows. Empty cells are
    /// read as NaN.
    pub fn read_csv(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let mut lines = text.lines();
        let header = lines.next().ok_or_else(|| Error::Data {
            file: path.to_path_buf(),
            line: 1,
            reason: "empty file: expected a header line of column names".into(),
        })?;
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        let mut t = Self::new(&names);
        for (i, line) in lines.enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != names.len() {
                return Err(Error::Data {
                    file: path.to_path_buf(),
                    line: i + 2,
                    reason: format!("{} cells, the header has {}", cells.len(), names.len()),
                });
            }
            let mut row = Vec::with_capacity(cells.len());
            for (c, name) in cells.iter().zip(&names) {
                let c = c.trim();
                row.push(if c.is_empty() {
                    f64::NAN
                } else {
                    c.parse::<f64>().map_err(|_| Error::Data {
                        file: path.to_path_buf(),
                        line: i + 2,
                        reason: format!("column {name}: {c:?} is not a number"),
                    })?
                });
            }
            t.push_row(&row);
        }
        Ok(t)
    }
}

/// Appends `x` in its shortest round-trip decimal form (serde_json's float formatter),
/// or `NaN`, `inf`, `-inf`, all of which `str::parse::<f64>` reads back.
#[cfg(feature = "full")]
fn push_number(out: &mut Vec<u8>, x: f64) {
    if x.is_finite() {
        // Writing into a Vec cannot fail.
        let _ = CompactFormatter.write_f64(out, x);
    } else if x.is_nan() {
        out.extend_from_slice(b"NaN");
    } else if x > 0.0 {
        out.extend_from_slice(b"inf");
    } else {
        out.extend_from_slice(b"-inf");
    }
}

#[cfg(all(test, feature = "full"))]
mod tests {
    use super::*;

    #[test]
    fn csv_numbers_read_back_bit_for_bit() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            0.1,
            1.0 / 3.0,
            -1e-300,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            123_456_789.123_456_78,
            1e23,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let mut t = Trajectory::new(&["time", "x"]);
        for (i, &v) in values.iter().enumerate() {
            t.push_row(&[i as f64, v]);
        }
        let dir = std::env::temp_dir().join(format!("tiltsim-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        t.write_csv(&path).unwrap();
        let back = Trajectory::read_csv(&path).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(back.names(), t.names());
        let x = back.column("x").unwrap();
        assert_eq!(x.len(), values.len());
        for (a, b) in values.iter().zip(x) {
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{a:e} read back as {b:e}"
            );
        }
        assert!(t.to_csv().starts_with("time,x\n0.0,0.0\n1.0,-0.0\n"));
    }
}
