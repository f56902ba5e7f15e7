//! DeepLabCut's CSV: three header rows (`scorer`, `bodyparts`, `coords`: x, y, likelihood for
//! each bodypart), or four for a multi-animal project (`scorer`, `individuals`, `bodyparts`,
//! `coords`), then a row a frame whose first cell is the frame's index (or a labelled image's
//! name). Positions are pixels; a point whose likelihood is under the threshold is a gap.

use super::ReadOptions;
use super::csv_rows::{Row, check_width, frame_number, number_or_gap, read_rows};
use crate::tracks::error::TrackError;
use crate::tracks::track::{RawFrame, RawTrack, SourceUnits};
use std::path::Path;

/// Whether the first row is DeepLabCut's.
pub fn looks_like(first_row: &[String]) -> bool {
    first_row.first().is_some_and(|c| c == "scorer")
}

/// One bodypart of one individual: its x, y and likelihood columns.
struct Columns {
    individual: String,
    bodypart: String,
    x: usize,
}

pub fn read(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<RawTrack, TrackError> {
    let min = options.min_likelihood;
    if !(0.0..=1.0).contains(&min) {
        return Err(TrackError::file(
            path,
            format!("--min-likelihood {min}: a likelihood is from 0 to 1"),
        ));
    }
    let rows = read_rows(path, bytes)?;
    let label = |r: &Row| r.cells.first().cloned().unwrap_or_default();
    let multi = rows.get(1).is_some_and(|r| label(r) == "individuals");
    let header_rows = if multi { 4 } else { 3 };
    if rows.len() < header_rows {
        return Err(TrackError::file(
            path,
            format!(
                "{} rows: DeepLabCut's CSV has {header_rows} header rows ({})",
                rows.len(),
                if multi {
                    "scorer, individuals, bodyparts, coords"
                } else {
                    "scorer, bodyparts, coords"
                }
            ),
        ));
    }
    let expected: &[&str] = if multi {
        &["scorer", "individuals", "bodyparts", "coords"]
    } else {
        &["scorer", "bodyparts", "coords"]
    };
    for (r, want) in rows.iter().zip(expected) {
        if label(r) != *want {
            return Err(TrackError::line(
                path,
                r.line,
                None,
                format!(
                    "the header row starts `{}` where DeepLabCut writes `{want}`",
                    label(r)
                ),
            ));
        }
    }
    let width = rows[0].cells.len();
    for r in &rows[1..header_rows] {
        check_width(path, r, width, rows[0].line)?;
    }
    // The labelled frames of a project (labeled-data/*/CollectedData_*.csv): x and y only, a
    // row an image. They are the training set, not a video's track.
    let coords = &rows[header_rows - 1].cells;
    if coords.len() > 1 && coords[1..].iter().all(|c| c == "x" || c == "y") {
        return Err(TrackError::line(
            path,
            rows[header_rows - 1].line,
            Some("coords"),
            "x and y without a likelihood, as in DeepLabCut's labelled frames \
             (CollectedData_*.csv, a row an image): that is a training set, not a video's \
             track; analyse the video (deeplabcut.analyze_videos(..., save_as_csv=True)) and \
             import its CSV",
        ));
    }
    if width < 4 || !(width - 1).is_multiple_of(3) {
        return Err(TrackError::line(
            path,
            rows[0].line,
            None,
            format!(
                "{width} columns: DeepLabCut's CSV has an index column, then x, y and \
                 likelihood for each bodypart"
            ),
        ));
    }
    let coords = &rows[header_rows - 1];
    let bodyparts = &rows[header_rows - 2];
    let mut columns = Vec::new();
    for x in (1..width).step_by(3) {
        for (k, want) in ["x", "y", "likelihood"].iter().enumerate() {
            if coords.cells[x + k] != *want {
                return Err(TrackError::line(
                    path,
                    coords.line,
                    Some(&format!("column {}", x + k + 1)),
                    format!(
                        "`{}` where the coords run x, y, likelihood",
                        coords.cells[x + k]
                    ),
                ));
            }
        }
        let part = &bodyparts.cells[x];
        if bodyparts.cells[x + 1] != *part || bodyparts.cells[x + 2] != *part {
            return Err(TrackError::line(
                path,
                bodyparts.line,
                Some(&format!("column {}", x + 1)),
                format!("bodypart `{part}`'s x, y and likelihood are not under one name"),
            ));
        }
        columns.push(Columns {
            individual: if multi {
                rows[1].cells[x].clone()
            } else {
                String::new()
            },
            bodypart: part.clone(),
            x,
        });
    }
    // The individuals, in the file's order (`single` holds a multi-animal project's unique
    // bodyparts, not an animal).
    let mut individuals: Vec<String> = Vec::new();
    for c in &columns {
        if !individuals.contains(&c.individual) {
            individuals.push(c.individual.clone());
        }
    }
    let data = &rows[header_rows..];
    for r in data {
        check_width(path, r, width, rows[0].line)?;
    }
    let animals: Vec<&String> = individuals.iter().filter(|i| *i != "single").collect();
    let chosen = if multi {
        let counts: Vec<(String, usize)> = animals
            .iter()
            .map(|ind| {
                let n = data
                    .iter()
                    .map(|r| {
                        columns
                            .iter()
                            .filter(|c| &c.individual == *ind)
                            .filter(|c| !r.cells[c.x].is_empty() && r.cells[c.x] != "nan")
                            .count()
                    })
                    .sum();
                ((*ind).clone(), n)
            })
            .collect();
        Some(super::choose_individual(
            path,
            &counts,
            &options.individual,
        )?)
    } else {
        None
    };
    let (chosen, chosen_because) = match chosen {
        Some((name, why)) => (Some(name), Some(why)),
        None => (None, None),
    };
    let mine: Vec<&Columns> = columns
        .iter()
        .filter(|c| chosen.as_ref().is_none_or(|i| &c.individual == i))
        .collect();
    let names: Vec<String> = mine.iter().map(|c| c.bodypart.clone()).collect();
    let order = super::point_order(path, &names, &options.points)?;
    let mut frames = Vec::with_capacity(data.len());
    for r in data {
        let frame = frame_number(path, r, 0, "the index column")?;
        let mut points = Vec::with_capacity(order.len());
        for &k in &order {
            let c = mine[k];
            let field = |what: &str| format!("{} {what}", c.bodypart);
            let x = number_or_gap(path, r, c.x, &field("x"))?;
            let y = number_or_gap(path, r, c.x + 1, &field("y"))?;
            let l = number_or_gap(path, r, c.x + 2, &field("likelihood"))?;
            if let Some(l) = l
                && !(0.0..=1.0).contains(&l)
            {
                return Err(TrackError::line(
                    path,
                    r.line,
                    Some(&field("likelihood")),
                    format!("{l}: a likelihood is from 0 to 1"),
                ));
            }
            points.push(match (x, y, l) {
                (Some(x), Some(y), Some(l)) if l >= min => Some([x, y]),
                (Some(x), Some(y), None) => Some([x, y]),
                _ => None,
            });
        }
        frames.push(RawFrame {
            frame,
            time_s: None,
            points,
        });
    }
    Ok(RawTrack {
        point_names: order.iter().map(|&k| names[k].clone()).collect(),
        units: SourceUnits::Pixels,
        fps_hz: None,
        others: animals
            .iter()
            .filter(|a| chosen.as_ref() != Some(**a))
            .map(|a| (*a).clone())
            .collect(),
        individual: chosen,
        chosen_because,
        frames,
    })
}
