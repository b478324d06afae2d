//! Reading TOML configuration files with errors that name the file, key and reason.
use crate::error::{Error, Result};
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// Reads and deserializes a TOML file. Unknown keys, wrong types and syntax errors come
/// back as [`Error::Config`] with the offending key (taken from the error's span) and the
/// parser's reason with its line number.
pub fn read_toml<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_toml(path, &text)
}

/// Deserializes TOML text that came from `path` (see [`read_toml`]).
pub fn parse_toml<T: DeserializeOwned>(path: &Path, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        let (key, line) = match e.span() {
            Some(span) => {
                let key = text
                    .get(span.clone())
                    .unwrap_or("")
                    .trim()
                    .trim_matches(|c| c == '[' || c == ']')
                    .to_string();
                let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
                (key, Some(line))
            }
            None => (String::new(), None),
        };
        let reason = match line {
            Some(l) => format!("line {l}: {}", e.message()),
            None => e.message().to_string(),
        };
        Error::config(path, key, reason)
    })
}

/// Resolves `relative` against the directory of the file `base`.
pub fn resolve(base: &Path, relative: &str) -> PathBuf {
    let p = Path::new(relative);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.parent().unwrap_or(Path::new(".")).join(p)
    }
}

/// Checks that a number is finite and positive.
pub fn positive(file: &Path, key: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::config(
            file,
            key,
            format!("must be a finite positive number, got {value}"),
        ))
    }
}

/// Checks that a number is finite.
pub fn finite(file: &Path, key: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::config(
            file,
            key,
            format!("must be finite, got {value}"),
        ))
    }
}

/// Checks that a number lies in `[lo, hi]`.
pub fn within(file: &Path, key: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(Error::config(
            file,
            key,
            format!("must lie within [{lo}, {hi}], got {value}"),
        ))
    }
}
