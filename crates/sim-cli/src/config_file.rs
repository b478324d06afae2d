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

/// Deserializes TOML text that came from `path` (see [`read_toml`]). The key of an error
/// is the full path of the offending entry, with array-of-tables indices counted from 0
/// (e.g. `rotors[3].propeller.diameter_m`, see [`key_path_at`]).
pub fn parse_toml<T: DeserializeOwned>(path: &Path, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        let (key, line) = match e.span() {
            Some(span) => {
                let start = span.start.min(text.len());
                let line = text.get(..start).unwrap_or("").matches('\n').count() + 1;
                (key_path_at(text, span), Some(line))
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

/// The dotted key path of the TOML entry at byte range `span` of `text`: the enclosing
/// table header with array-of-tables indices resolved (`[[rotors]]` → `rotors[k]`), any
/// inline tables opened on the same line, and the key itself (when the span is a key or a
/// value). A span covering a whole table gives that table's path.
pub fn key_path_at(text: &str, span: std::ops::Range<usize>) -> String {
    let start = span.start.min(text.len());
    let end = span.end.clamp(start, text.len());
    let before = text.get(..start).unwrap_or("");
    let (table, line_start) = table_path_before(before);
    let line_prefix = text.get(line_start.min(start)..start).unwrap_or("");
    let snippet = text.get(start..end).unwrap_or("").trim();
    let after = text.get(end..).unwrap_or("").trim_start();
    let is_header = line_prefix.trim().is_empty() && snippet.starts_with('[');
    if is_header {
        // The table this header opens.
        let line_end = text
            .get(start..)
            .and_then(|r| r.find('\n'))
            .map_or(text.len(), |i| start + i);
        return table_path_before(text.get(..line_end).unwrap_or("")).0;
    }
    if snippet.contains('\n') && snippet.contains('=') {
        return table;
    }
    // Inline tables opened on this line, and the key whose value the span is (if any).
    let (mut inline, pending) = inline_keys(line_prefix);
    let is_key = after.starts_with('=')
        && !snippet.is_empty()
        && snippet
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '"' | '\'' | '.'));
    if is_key {
        inline.push(snippet.trim_matches(|c| c == '"' || c == '\'').to_string());
    } else if let Some(k) = pending {
        inline.push(k);
    }
    let mut parts: Vec<String> = Vec::new();
    if !table.is_empty() {
        parts.push(table);
    }
    parts.extend(inline);
    parts.join(".")
}

/// Keys of the inline tables still open at the end of `line_prefix`, and the key of a
/// value that starts there (`key = ` with nothing after it), if any.
fn inline_keys(line_prefix: &str) -> (Vec<String>, Option<String>) {
    let mut stack: Vec<String> = Vec::new();
    let mut token = String::new();
    let mut last_key: Option<String> = None;
    let mut in_string: Option<char> = None;
    let mut after_eq = false;
    for c in line_prefix.chars() {
        if let Some(q) = in_string {
            if c == q {
                in_string = None;
            }
            continue;
        }
        match c {
            '"' | '\'' => in_string = Some(c),
            '#' => break,
            '=' => {
                last_key = Some(
                    token
                        .trim()
                        .trim_matches(|c| c == '"' || c == '\'')
                        .to_string(),
                );
                token.clear();
                after_eq = true;
            }
            '{' => {
                if let Some(k) = last_key.take() {
                    stack.push(k);
                }
                token.clear();
                after_eq = false;
            }
            '}' => {
                stack.pop();
                token.clear();
                after_eq = false;
            }
            ',' => {
                token.clear();
                after_eq = false;
                last_key = None;
            }
            _ => {
                if !after_eq {
                    token.push(c);
                } else if !c.is_whitespace() {
                    // A value has started: the key belongs to it, not to what follows.
                    last_key = None;
                    after_eq = false;
                    token.clear();
                }
            }
        }
    }
    let pending = if after_eq { last_key } else { None };
    (stack, pending)
}

/// The resolved path of the table in force at the end of `before` (see [`key_path_at`]),
/// and the byte offset where the statement in progress there begins (the last line that
/// started outside any multi-line value).
fn table_path_before(before: &str) -> (String, usize) {
    use std::collections::HashMap;
    let mut counts: HashMap<String, usize> = HashMap::new();
    let mut current = String::new();
    let mut depth: i32 = 0; // bracket depth of multi-line values
    let mut statement_start = 0;
    let mut offset = 0;
    for line in before.split_inclusive('\n') {
        let line_offset = offset;
        offset += line.len();
        if depth == 0 {
            statement_start = line_offset;
        }
        let t = line.trim();
        if depth == 0 && t.starts_with('[') {
            if let Some((segments, array)) = parse_header(t) {
                let mut resolved = String::new();
                let n = segments.len();
                for (i, seg) in segments.iter().enumerate() {
                    let cand = if resolved.is_empty() {
                        seg.clone()
                    } else {
                        format!("{resolved}.{seg}")
                    };
                    if array && i + 1 == n {
                        let c = counts.entry(cand.clone()).or_insert(0);
                        *c += 1;
                        resolved = format!("{cand}[{}]", *c - 1);
                    } else if let Some(c) = counts.get(&cand) {
                        resolved = format!("{cand}[{}]", c.saturating_sub(1));
                    } else {
                        resolved = cand;
                    }
                }
                current = resolved;
                continue;
            }
        }
        let mut in_string: Option<char> = None;
        for c in line.chars() {
            if let Some(q) = in_string {
                if c == q {
                    in_string = None;
                }
                continue;
            }
            match c {
                '"' | '\'' => in_string = Some(c),
                '#' => break,
                '[' | '{' => depth += 1,
                ']' | '}' => depth -= 1,
                _ => {}
            }
        }
        depth = depth.max(0);
    }
    if depth == 0 && (before.is_empty() || before.ends_with('\n')) {
        statement_start = before.len();
    }
    (current, statement_start)
}

/// `[a.b]` → `(["a", "b"], false)`, `[[a.b]]` → `(["a", "b"], true)`; `None` when the line
/// is not a table header.
fn parse_header(line: &str) -> Option<(Vec<String>, bool)> {
    let body = line.split('#').next().unwrap_or("").trim();
    let (inner, array) = if let Some(r) = body.strip_prefix("[[") {
        (r.strip_suffix("]]")?, true)
    } else {
        (body.strip_prefix('[')?.strip_suffix(']')?, false)
    };
    let ok = !inner.trim().is_empty()
        && inner
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | ' ' | '"' | '\''));
    if !ok
        || inner
            .trim()
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_digit() || c == '-')
    {
        return None;
    }
    let segments = inner
        .split('.')
        .map(|s| s.trim().trim_matches(|c| c == '"' || c == '\'').to_string())
        .collect();
    Some((segments, array))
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

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "name = \"x\"\n\
[aero]\n\
c_d0 = 0.1\n\
[[rotors]]\n\
name = \"a\"\n\
[rotors.propeller]\n\
diameter_m = 1.0\n\
table = { advance_ratio = [0.0,\n\
  0.5], c_t = [0.1, 0.0] }\n\
[[rotors]]\n\
name = \"b\"\n\
[rotors.propeller]\n\
diameter_m = 2.0\n\
motor = { max_speed_rpm = 5, bogus = 1 }\n\
[[landing_gear.wheels]]\n\
k = 1\n\
[[landing_gear.wheels]]\n\
k = 2\n";

    fn at(needle: &str, nth: usize) -> std::ops::Range<usize> {
        let start = DOC.match_indices(needle).nth(nth).unwrap().0;
        start..start + needle.len()
    }

    #[test]
    fn key_paths_resolve_tables_arrays_and_inline_tables() {
        assert_eq!(key_path_at(DOC, at("name", 0)), "name");
        assert_eq!(key_path_at(DOC, at("c_d0", 0)), "aero.c_d0");
        assert_eq!(key_path_at(DOC, at("0.1", 0)), "aero.c_d0");
        assert_eq!(
            key_path_at(DOC, at("diameter_m", 0)),
            "rotors[0].propeller.diameter_m"
        );
        assert_eq!(
            key_path_at(DOC, at("diameter_m", 1)),
            "rotors[1].propeller.diameter_m"
        );
        assert_eq!(
            key_path_at(DOC, at("2.0", 0)),
            "rotors[1].propeller.diameter_m"
        );
        assert_eq!(
            key_path_at(DOC, at("c_t", 0)),
            "rotors[0].propeller.table.c_t"
        );
        assert_eq!(
            key_path_at(DOC, at("bogus", 0)),
            "rotors[1].propeller.motor.bogus"
        );
        assert_eq!(key_path_at(DOC, at("k", 1)), "landing_gear.wheels[1].k");
        assert_eq!(key_path_at(DOC, at("[[rotors]]", 1)), "rotors[1]");
    }

    #[test]
    fn parse_errors_name_the_full_key_path() {
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct R {
            name: String,
            mass_kg: f64,
        }
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct F {
            rotors: Vec<R>,
        }
        let text =
            "[[rotors]]\nname = \"a\"\nmass_kg = 1.0\n[[rotors]]\nname = \"b\"\nmass_kgg = 1.0\n";
        let e = parse_toml::<F>(Path::new("f.toml"), text).unwrap_err();
        let s = e.to_string();
        assert!(s.contains("rotors[1].mass_kgg"), "{s}");
        assert!(s.contains("unknown field"), "{s}");
        let text = "[[rotors]]\nname = \"a\"\nmass_kg = \"heavy\"\n";
        let s = parse_toml::<F>(Path::new("f.toml"), text)
            .unwrap_err()
            .to_string();
        assert!(s.contains("rotors[0].mass_kg"), "{s}");
    }
}
