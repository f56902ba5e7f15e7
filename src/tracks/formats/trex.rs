//! TRex's per-individual CSV export (`[VIDEO]_id0.csv`, one file an individual): a leading
//! `frame` column, then the fields chosen for export. robofish reads the position (`X`, `Y`:
//! the head when postures are computed, else `X#wcentroid`, `Y#wcentroid`), `time` and
//! `missing` (1 where the individual was not found: a gap even when TRex interpolated the
//! position). TRex writes `inf` for values it does not have. Positions are centimetres on the
//! image's axes (its `cm_per_pixel`), y down.

use super::ReadOptions;
use super::csv_rows::{check_width, frame_number, number_or_gap, read_rows};
use crate::tracks::error::TrackError;
use crate::tracks::track::{RawFrame, RawTrack, SourceUnits};
use std::path::Path;

/// The position columns robofish takes, in order of preference.
const POSITIONS: &[(&str, &str, &str)] = &[
    ("X", "Y", "head"),
    ("X#head", "Y#head", "head"),
    ("X#wcentroid", "Y#wcentroid", "wcentroid"),
    ("X#centroid", "Y#centroid", "centroid"),
    ("X#pcentroid", "Y#pcentroid", "pcentroid"),
];

/// Whether a header is TRex's.
pub fn looks_like(header: &[String]) -> bool {
    header.first().is_some_and(|c| c == "frame")
        && POSITIONS
            .iter()
            .any(|(x, y, _)| header.iter().any(|c| c == x) && header.iter().any(|c| c == y))
}

pub fn read(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<RawTrack, TrackError> {
    let rows = read_rows(path, bytes)?;
    let header = &rows[0];
    let column = |name: &str| header.cells.iter().position(|c| c == name);
    if column("frame") != Some(0) {
        return Err(TrackError::line(
            path,
            header.line,
            Some("frame"),
            "TRex's CSV starts with a `frame` column",
        ));
    }
    let wanted: Vec<&(&str, &str, &str)> = if options.points.is_empty() {
        POSITIONS.iter().collect()
    } else {
        POSITIONS
            .iter()
            .filter(|(_, _, n)| options.points.iter().any(|p| p == n))
            .collect()
    };
    let Some(&(xc, yc, name)) = wanted
        .iter()
        .copied()
        .find(|(x, y, _)| column(x).is_some() && column(y).is_some())
    else {
        return Err(TrackError::line(
            path,
            header.line,
            None,
            "no position columns: TRex's CSV needs X and Y (or X#wcentroid and Y#wcentroid); \
             export them from TRex (output_fields)",
        ));
    };
    let (x, y) = (column(xc).unwrap_or(0), column(yc).unwrap_or(0));
    let time = column("time");
    let missing = column("missing");
    let mut frames = Vec::with_capacity(rows.len() - 1);
    for r in &rows[1..] {
        check_width(path, r, header.cells.len(), header.line)?;
        let frame = frame_number(path, r, 0, "frame")?;
        let gone = match missing {
            Some(m) => match number_or_gap(path, r, m, "missing")? {
                Some(0.0) => false,
                Some(1.0) => true,
                None => true,
                Some(v) => {
                    return Err(TrackError::line(
                        path,
                        r.line,
                        Some("missing"),
                        format!("{v}: TRex writes 0 (found) or 1 (missing)"),
                    ));
                }
            },
            None => false,
        };
        let px = number_or_gap(path, r, x, xc)?;
        let py = number_or_gap(path, r, y, yc)?;
        let time_s = match time {
            Some(t) => number_or_gap(path, r, t, "time")?,
            None => None,
        };
        frames.push(RawFrame {
            frame,
            time_s,
            points: vec![match (gone, px, py) {
                (false, Some(px), Some(py)) => Some([px, py]),
                _ => None,
            }],
        });
    }
    // A frame without a time (TRex writes inf where it has none) takes its time from its
    // neighbours' frame rate; a file without the column takes it from --fps.
    fill_times(path, &mut frames)?;
    Ok(RawTrack {
        point_names: vec![name.to_string()],
        units: SourceUnits::Centimetres,
        fps_hz: None,
        individual: None,
        others: Vec::new(),
        frames,
    })
}

/// Fills a frame's missing time from the frame rate of the times around it, when some frames
/// have times and others do not.
fn fill_times(path: &Path, frames: &mut [RawFrame]) -> Result<(), TrackError> {
    let timed: Vec<(i64, f64)> = frames
        .iter()
        .filter_map(|f| f.time_s.map(|t| (f.frame, t)))
        .collect();
    if timed.len() == frames.len() || timed.is_empty() {
        return Ok(());
    }
    if timed.len() < 2 {
        return Err(TrackError::file(
            path,
            "only one frame has a time: give --fps and leave out the time column",
        ));
    }
    let (f0, t0) = timed[0];
    let (f1, t1) = timed[timed.len() - 1];
    if f1 == f0 {
        return Err(TrackError::file(
            path,
            "the timed frames share one frame number",
        ));
    }
    let per_frame_s = (t1 - t0) / (f1 - f0) as f64;
    for f in frames.iter_mut().filter(|f| f.time_s.is_none()) {
        f.time_s = Some(t0 + (f.frame - f0) as f64 * per_frame_s);
    }
    Ok(())
}
