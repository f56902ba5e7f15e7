//! A plain marker CSV, as a lab's own script writes it: a row a frame, `x0, y0, x1, y1, ...`
//! in pixels along the midline, head first, at the frame rate given with --fps. A first row of
//! names (`x0,y0,...`, or `head_x,head_y,...`) is optional; an empty cell or `nan` is a gap.

use super::csv_rows::{Row, check_width, number_or_gap, read_rows};
use super::{ReadOptions, point_order};
use crate::tracks::error::TrackError;
use crate::tracks::track::{RawFrame, RawTrack, SourceUnits};
use std::path::Path;

fn is_number_or_gap(cell: &str) -> bool {
    cell.is_empty() || cell.parse::<f64>().is_ok()
}

/// The point names of a header row of pairs (`x0,y0` or `NAME_x,NAME_y`), or None.
fn names(header: &[String]) -> Option<Vec<String>> {
    if header.is_empty() || !header.len().is_multiple_of(2) {
        return None;
    }
    let mut out = Vec::new();
    for (i, pair) in header.chunks(2).enumerate() {
        if pair[0] == format!("x{i}") && pair[1] == format!("y{i}") {
            out.push(format!("p{i}"));
        } else if let (Some(a), Some(b)) = (pair[0].strip_suffix("_x"), pair[1].strip_suffix("_y"))
            && a == b
            && !a.is_empty()
        {
            out.push(a.to_string());
        } else {
            return None;
        }
    }
    Some(out)
}

/// Whether a first row is a marker CSV's (numbers, or a header of x, y pairs).
pub fn looks_like(first: &[String]) -> bool {
    (first.len() >= 2 && first.len().is_multiple_of(2) && first.iter().all(|c| is_number_or_gap(c)))
        || names(first).is_some()
}

pub fn read(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<RawTrack, TrackError> {
    let rows = read_rows(path, bytes)?;
    let header_names = names(&rows[0].cells);
    let (data, width, header_line): (&[Row], usize, usize) = match &header_names {
        Some(n) => (&rows[1..], 2 * n.len(), rows[0].line),
        None => (&rows[..], rows[0].cells.len(), rows[0].line),
    };
    if width < 2 || !width.is_multiple_of(2) {
        return Err(TrackError::line(
            path,
            header_line,
            None,
            format!("{width} columns: a marker CSV has an x and a y for each point"),
        ));
    }
    let names = header_names.unwrap_or_else(|| (0..width / 2).map(|i| format!("p{i}")).collect());
    let order = point_order(path, &names, &options.points)?;
    let mut frames = Vec::with_capacity(data.len());
    for (i, r) in data.iter().enumerate() {
        check_width(path, r, width, header_line)?;
        let mut points = Vec::with_capacity(order.len());
        for &k in &order {
            let x = number_or_gap(path, r, 2 * k, &format!("{} x", names[k]))?;
            let y = number_or_gap(path, r, 2 * k + 1, &format!("{} y", names[k]))?;
            points.push(x.zip(y).map(|(x, y)| [x, y]));
        }
        frames.push(RawFrame {
            frame: i as i64,
            time_s: None,
            points,
        });
    }
    Ok(RawTrack {
        point_names: order.iter().map(|&k| names[k].clone()).collect(),
        units: SourceUnits::Pixels,
        fps_hz: None,
        individual: None,
        others: Vec::new(),
        chosen_because: None,
        frames,
    })
}
