//! Errors in a file the operator wrote, located to line and column.

use std::ops::Range;
use std::path::{Path, PathBuf};

/// Line and column (both from 1) of a byte offset in `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// A number as a person reads it in a message: `1e300` rather than three hundred digits,
/// `1e-7` rather than `0.0000001`.
pub fn number(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e6).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

#[derive(Debug, thiserror::Error)]
/// What is wrong with an operator's file, located: the message names the file, the line and column, the key and the value, and what is allowed.
pub enum FileError {
    #[error("{}: cannot read the file: {source}", path.display())]
    /// The file could not be read (missing, not a regular file, too large, not UTF-8).
    Io {
        /// The file.
        path: PathBuf,
        /// Why it could not be read.
        source: std::io::Error,
    },
    /// Not valid TOML, an unknown key, a missing key or a value of the wrong type.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// Line of the error, from 1.
        line: usize,
        /// Column of the error, from 1.
        column: usize,
        /// What the TOML parser said (an unknown key, a missing one, a wrong type).
        message: String,
    },
    /// Well-formed, but a value is outside what it may be.
    #[error("{}:{line}:{column}: {key} = {value} is not allowed: {allowed}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Line of the value, from 1.
        line: usize,
        /// Column of the value, from 1.
        column: usize,
        /// The key, with its table (`servo.time_constant_s`, `keyframe[2].frequency_hz`).
        key: String,
        /// The value as written.
        value: String,
        /// What the value may be.
        allowed: String,
    },
}

impl FileError {
    /// A read error of `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A TOML parse or deserialisation error, located in `text`.
    pub fn syntax(path: &Path, text: &str, error: &toml::de::Error) -> Self {
        let (line, column) = error.span().map_or((1, 1), |s| line_column(text, s.start));
        let message = error.message().trim();
        // The parser names the type it wanted, not the key: name it from the text.
        let message = match key_of_line(text, line) {
            Some(key) if message.starts_with("invalid type") => format!("{key}: {message}"),
            _ => message.to_string(),
        };
        Self::Syntax {
            path: path.to_path_buf(),
            line,
            column,
            message,
        }
    }

    /// A value at `span` of `text` that fails validation.
    pub fn invalid(
        path: &Path,
        text: &str,
        span: Range<usize>,
        key: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        let (line, column) = line_column(text, span.start);
        Self::Invalid {
            path: path.to_path_buf(),
            line,
            column,
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// The line the error points at, if any.
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::Io { .. } => None,
            Self::Syntax { line, .. } | Self::Invalid { line, .. } => Some(*line),
        }
    }
}

/// The dotted key set on line `line` (from 1) of a TOML text: the nearest table header above it
/// and the key before the line's `=` (`servo.dead_time_s`), or `None` when the line sets none.
fn key_of_line(text: &str, line: usize) -> Option<String> {
    let lines: Vec<&str> = text.lines().collect();
    let here = lines.get(line.checked_sub(1)?)?;
    let (key, _) = here.split_once('=')?;
    let key = key.trim();
    if key.is_empty() || key.starts_with('#') || key.starts_with('[') {
        return None;
    }
    let table = lines[..line - 1].iter().rev().find_map(|l| {
        let l = l.trim();
        l.starts_with('[').then(|| {
            l.trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
        })
    });
    Some(match table {
        Some(t) if !t.is_empty() => format!("{t}.{key}"),
        _ => key.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_map_to_lines_and_columns() {
        let text = "a = 1\nbb = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        assert_eq!(line_column(text, 11), (2, 6));
    }
}
