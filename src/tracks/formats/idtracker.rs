//! idtracker.ai's `trajectories.csv` (from `idtrackerai_csv`, or the session's CSV export):
//! a header `x1, y1, x2, y2, ...` (one pair an animal, the animal's centroid in pixels), with a
//! leading `seconds` column when it was written with times; `nan` where an animal was not
//! identified. Without the time column the frame rate comes from `attributes.json` beside the
//! file (its `frames_per_second`) or --fps.

use super::csv_rows::{check_width, number_or_gap, read_rows};
use super::{ReadOptions, choose_individual};
use crate::tracks::error::TrackError;
use crate::tracks::track::{RawFrame, RawTrack, SourceUnits};
use std::path::Path;

/// The animals' numbers of a header `[seconds,] x1, y1, x2, y2, ...`, or None.
fn animals(header: &[String]) -> Option<(bool, usize)> {
    let timed = header.first().is_some_and(|c| c == "seconds");
    let pairs = &header[usize::from(timed)..];
    if pairs.is_empty() || !pairs.len().is_multiple_of(2) {
        return None;
    }
    for (i, pair) in pairs.chunks(2).enumerate() {
        if pair[0] != format!("x{}", i + 1) || pair[1] != format!("y{}", i + 1) {
            return None;
        }
    }
    Some((timed, pairs.len() / 2))
}

/// Whether a header is idtracker.ai's.
pub fn looks_like(header: &[String]) -> bool {
    animals(header).is_some()
}

pub fn read(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<RawTrack, TrackError> {
    let rows = read_rows(path, bytes)?;
    let header = &rows[0];
    let Some((timed, n)) = animals(&header.cells) else {
        return Err(TrackError::line(
            path,
            header.line,
            None,
            "idtracker.ai's header is `x1,y1,x2,y2,...`, with `seconds` first when it has \
             times",
        ));
    };
    let first = usize::from(timed);
    let data = &rows[1..];
    for r in data {
        check_width(path, r, header.cells.len(), header.line)?;
    }
    let mut counts = Vec::with_capacity(n);
    for a in 0..n {
        let c = first + 2 * a;
        let found = data
            .iter()
            .filter(|r| r.cells[c].parse::<f64>().is_ok_and(f64::is_finite))
            .count();
        counts.push(((a + 1).to_string(), found));
    }
    let chosen = choose_individual(path, &counts, &options.individual)?;
    let a: usize = chosen.0.parse::<usize>().unwrap_or(1) - 1;
    let (xc, yc) = (first + 2 * a, first + 2 * a + 1);
    let mut frames = Vec::with_capacity(data.len());
    for (i, r) in data.iter().enumerate() {
        let x = number_or_gap(path, r, xc, &header.cells[xc])?;
        let y = number_or_gap(path, r, yc, &header.cells[yc])?;
        let time_s = if timed {
            Some(number_or_gap(path, r, 0, "seconds")?.ok_or_else(|| {
                TrackError::line(path, r.line, Some("seconds"), "a frame without its time")
            })?)
        } else {
            None
        };
        frames.push(RawFrame {
            frame: i as i64,
            time_s,
            points: vec![x.zip(y).map(|(x, y)| [x, y])],
        });
    }
    let fps_hz = if timed { None } else { attributes_fps(path)? };
    Ok(one_animal(chosen, &counts, fps_hz, frames))
}

/// The `frames_per_second` of the `attributes.json` idtracker.ai writes beside its CSVs.
fn attributes_fps(path: &Path) -> Result<Option<f64>, TrackError> {
    let Some(json) = path.parent().map(|d| d.join("attributes.json")) else {
        return Ok(None);
    };
    if !json.is_file() {
        return Ok(None);
    }
    let text =
        std::fs::read_to_string(&json).map_err(|e| TrackError::file(&json, e.to_string()))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| TrackError::file(&json, e.to_string()))?;
    match value.get("frames_per_second") {
        None => Ok(None),
        Some(v) => match v.as_f64() {
            Some(f) if crate::vision::frame::check_fps(f).is_ok() => Ok(Some(f)),
            _ => Err(TrackError {
                path: json.clone(),
                place: crate::tracks::error::Place::File,
                field: Some("frames_per_second".into()),
                why: format!(
                    "{v}: {}",
                    crate::vision::frame::check_fps(f64::NAN).unwrap_err()
                ),
            }),
        },
    }
}

/// Whether an HDF5 file is idtracker.ai's.
pub fn looks_like_h5(h5: &super::h5::H5) -> bool {
    h5.has("trajectories")
}

/// idtracker.ai's `trajectories.h5`: `trajectories` of shape (frames, animals, 2), pixels,
/// NaN where an animal is missing, and the `frames_per_second` attribute (on the file, or on
/// the dataset).
pub fn read_h5(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<RawTrack, TrackError> {
    let h5 = super::h5::H5::open(path, bytes)?;
    let traj = h5.numbers(
        "trajectories",
        "idtracker.ai's positions, frames x animals x 2",
    )?;
    let s = &traj.shape;
    if s.len() != 3 || s[2] != 2 {
        return Err(TrackError::dataset(
            path,
            "trajectories",
            format!(
                "shape ({}): idtracker.ai's is (frames, animals, 2)",
                super::h5::shape_text(s)
            ),
        ));
    }
    let (n_frames, n_animals) = (s[0], s[1]);
    let at = |f: usize, a: usize, c: usize| traj.values[(f * n_animals + a) * 2 + c];
    let counts: Vec<(String, usize)> = (0..n_animals)
        .map(|a| {
            let found = (0..n_frames).filter(|&f| at(f, a, 0).is_finite()).count();
            ((a + 1).to_string(), found)
        })
        .collect();
    let chosen = choose_individual(path, &counts, &options.individual)?;
    let a: usize = chosen.0.parse::<usize>().unwrap_or(1) - 1;
    let fps = match h5.number_attribute(None, "frames_per_second")? {
        Some(f) => Some(f),
        None => h5.number_attribute(Some("trajectories"), "frames_per_second")?,
    };
    if let Some(f) = fps
        && let Err(allowed) = crate::vision::frame::check_fps(f)
    {
        return Err(TrackError {
            path: path.to_path_buf(),
            place: crate::tracks::error::Place::File,
            field: Some("frames_per_second".into()),
            why: format!("{}: {allowed}", crate::config::error::number(f)),
        });
    }
    let frames = (0..n_frames)
        .map(|f| {
            let (x, y) = (at(f, a, 0), at(f, a, 1));
            RawFrame {
                frame: f as i64,
                time_s: None,
                points: vec![(x.is_finite() && y.is_finite()).then_some([x, y])],
            }
        })
        .collect();
    Ok(one_animal(chosen, &counts, fps, frames))
}

/// The track of the animal `chosen` (the others named as in the file).
fn one_animal(
    (chosen, chosen_because): (String, String),
    counts: &[(String, usize)],
    fps_hz: Option<f64>,
    frames: Vec<RawFrame>,
) -> RawTrack {
    RawTrack {
        point_names: vec!["centroid".into()],
        units: SourceUnits::Pixels,
        fps_hz,
        others: counts
            .iter()
            .map(|(n, _)| n.clone())
            .filter(|n| *n != chosen)
            .collect(),
        individual: Some(chosen),
        chosen_because: Some(chosen_because),
        frames,
    }
}
