//! A CSV file as rows of cells with their line numbers: the readers of the trackers' CSVs check
//! their own headers and row lengths, so that a header that lies about its columns, or a file
//! cut off in the middle of a row, is an error naming the line.

use crate::tracks::error::TrackError;
use std::path::Path;

/// One row of a CSV file.
#[derive(Clone, Debug)]
pub struct Row {
    /// Its line in the file, from 1.
    pub line: usize,
    /// Its cells, trimmed.
    pub cells: Vec<String>,
}

/// The rows of a CSV file (lines starting with `#` are comments).
pub fn read_rows(path: &Path, bytes: &[u8]) -> Result<Vec<Row>, TrackError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(bytes);
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line() as usize);
            let why = match e.kind() {
                csv::ErrorKind::Utf8 { .. } => {
                    "it is not text (invalid UTF-8): is it the tracker's CSV?".to_string()
                }
                _ => e.to_string(),
            };
            if line > 0 {
                TrackError::line(path, line, None, why)
            } else {
                TrackError::file(path, why)
            }
        })?;
        let line = record.position().map_or(0, |p| p.line() as usize);
        // A blank line (some exporters end with one) is not a row.
        if record.len() == 1 && record[0].is_empty() {
            continue;
        }
        rows.push(Row {
            line,
            cells: record.iter().map(str::to_string).collect(),
        });
    }
    if rows.is_empty() {
        return Err(TrackError::file(path, "it is empty: no header and no rows"));
    }
    Ok(rows)
}

/// The largest magnitude a number in a tracker's CSV may have: no pixel, centimetre, second or
/// likelihood comes near it, and arithmetic on it (a homography, a mean of squares) stays
/// finite. A larger value (`1e308`) is a broken cell.
pub const MAX_CELL_MAGNITUDE: f64 = 1e9;

/// A number in a cell, or `None` for a missing value (empty, `nan`, `inf`, which the trackers
/// write for a frame without the point).
pub fn number_or_gap(
    path: &Path,
    row: &Row,
    column: usize,
    field: &str,
) -> Result<Option<f64>, TrackError> {
    let text = row.cells.get(column).map(String::as_str).unwrap_or("");
    if text.is_empty() {
        return Ok(None);
    }
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v.abs() <= MAX_CELL_MAGNITUDE => Ok(Some(v)),
        Ok(v) if v.is_finite() => Err(TrackError::line(
            path,
            row.line,
            Some(field),
            format!(
                "`{text}` is beyond any position, time or score a tracker writes (at most \
                 {MAX_CELL_MAGNITUDE:e} either way); a missing value is empty, nan or inf"
            ),
        )),
        Ok(_) => Ok(None),
        Err(_) => Err(TrackError::line(
            path,
            row.line,
            Some(field),
            format!("`{text}` is not a number (a missing value is empty, nan or inf)"),
        )),
    }
}

/// Checks that a data row has as many cells as the header.
pub fn check_width(
    path: &Path,
    row: &Row,
    width: usize,
    header_line: usize,
) -> Result<(), TrackError> {
    if row.cells.len() != width {
        return Err(TrackError::line(
            path,
            row.line,
            None,
            format!(
                "{} cells where the header (line {header_line}) has {width} columns: a row cut \
                 short, or a header that does not match its rows",
                row.cells.len()
            ),
        ));
    }
    Ok(())
}

/// A frame number in a cell: an integer, or the last digits of an image's name (DeepLabCut's
/// labelled frames, `img0042.png`).
pub fn frame_number(path: &Path, row: &Row, column: usize, field: &str) -> Result<i64, TrackError> {
    let text = row.cells.get(column).map(String::as_str).unwrap_or("");
    if let Ok(n) = text.parse::<i64>() {
        return Ok(n);
    }
    if let Ok(x) = text.parse::<f64>()
        && x.fract() == 0.0
        && x.abs() < 1e15
    {
        return Ok(x as i64);
    }
    let stem = text.rsplit(['/', '\\']).next().unwrap_or(text);
    let stem = stem.split('.').next().unwrap_or(stem);
    let digits: String = stem
        .chars()
        .rev()
        .take_while(char::is_ascii_digit)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    digits.parse::<i64>().map_err(|_| {
        TrackError::line(
            path,
            row.line,
            Some(field),
            format!("`{text}` is not a frame number"),
        )
    })
}
