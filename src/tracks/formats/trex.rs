//! TRex's per-individual export (`data/[VIDEO]_id0.csv` or `.npz`, one file an individual): a
//! `frame` column (array), then the fields chosen for export. robofish reads the position (`X`,
//! `Y`: the head when postures are computed, else `X#wcentroid`, `Y#wcentroid`), `time` and
//! `missing` (1 where the individual was not found: a gap even when TRex interpolated the
//! position). TRex writes `inf` for values it does not have. Positions are centimetres on the
//! image's axes (its `cm_per_pixel`), y down. The NPZ holds the same fields as arrays
//! (`np.savez`, one `.npy` an array); the CSV as columns.
//!
//! TRex's own exports name each column with its unit, `X (cm)`, `X#wcentroid (cm)`,
//! `SPEED#wcentroid (cm/s)` (its comparison data has since 2023), and may repeat a column
//! (`frame`); older exports and scripts write bare `X`, `Y`. Both are read: a field is known by
//! its name without the unit, its first column taken, and a position in `(px)` is pixels (TRex
//! without a `cm_per_pixel`), in `(cm)` or unmarked centimetres; any other unit is refused.

use super::ReadOptions;
use super::csv_rows::{check_width, number_or_gap, read_rows};
use super::npz;
use crate::tracks::error::TrackError;
use crate::tracks::track::{RawFrame, RawTrack, SourceUnits};
use std::collections::HashMap;
use std::path::Path;

/// The position columns robofish takes, in order of preference.
const POSITIONS: &[(&str, &str, &str)] = &[
    ("X", "Y", "head"),
    ("X#head", "Y#head", "head"),
    ("X#wcentroid", "Y#wcentroid", "wcentroid"),
    ("X#centroid", "Y#centroid", "centroid"),
    ("X#pcentroid", "Y#pcentroid", "pcentroid"),
];

/// A column's field and its unit: `X#wcentroid (cm)` is `X#wcentroid` in `cm`; a bare name
/// has no unit.
fn field_and_unit(column: &str) -> (&str, Option<&str>) {
    let column = column.trim();
    if let Some(open) = column.rfind(" (")
        && let Some(unit) = column[open + 2..].strip_suffix(')')
    {
        return (column[..open].trim_end(), Some(unit.trim()));
    }
    (column, None)
}

/// Whether a header is TRex's.
pub fn looks_like(header: &[String]) -> bool {
    let fields: Vec<&str> = header.iter().map(|c| field_and_unit(c).0).collect();
    fields.first() == Some(&"frame")
        && POSITIONS
            .iter()
            .any(|(x, y, _)| fields.contains(x) && fields.contains(y))
}

/// TRex's fields, a value (or a gap) a frame each, by their names without the unit, and the
/// unit each was written in.
struct Fields {
    values: HashMap<String, Vec<Option<f64>>>,
    units: HashMap<String, String>,
    frames: usize,
}

/// What is wrong, at which frame (row) and field: placed by the caller as a line of the CSV
/// or an array of the NPZ.
struct Blame {
    row: usize,
    field: String,
    why: String,
}

pub fn read(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<RawTrack, TrackError> {
    let rows = read_rows(path, bytes)?;
    let header = &rows[0];
    if header.cells.first().map(|c| field_and_unit(c).0) != Some("frame") {
        return Err(TrackError::line(
            path,
            header.line,
            Some("frame"),
            "TRex's CSV starts with a `frame` column",
        ));
    }
    let data = &rows[1..];
    let mut values: HashMap<String, Vec<Option<f64>>> = HashMap::new();
    let mut units: HashMap<String, String> = HashMap::new();
    for r in data {
        check_width(path, r, header.cells.len(), header.line)?;
    }
    for (c, cell) in header.cells.iter().enumerate() {
        // Only the fields robofish reads are parsed (TRex's other fields may hold anything),
        // each from its first column (TRex repeats `frame`).
        let (name, unit) = field_and_unit(cell);
        if !wanted_field(name) || values.contains_key(name) {
            continue;
        }
        let column = data
            .iter()
            .map(|r| number_or_gap(path, r, c, cell))
            .collect::<Result<Vec<_>, _>>()?;
        values.insert(name.to_string(), column);
        if let Some(unit) = unit {
            units.insert(name.to_string(), unit.to_string());
        }
    }
    let fields = Fields {
        values,
        units,
        frames: data.len(),
    };
    assemble(&fields, options).map_err(|b| {
        let line = data.get(b.row).map_or(header.line, |r| r.line);
        TrackError::line(path, line, Some(&b.field), b.why)
    })
}

/// TRex's NPZ: the same fields, an array each.
pub fn read_npz(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<RawTrack, TrackError> {
    let named = npz::read(path, bytes, |n| wanted_field(field_and_unit(n).0))?;
    let mut arrays: HashMap<String, Vec<Option<f64>>> = HashMap::new();
    let mut units: HashMap<String, String> = HashMap::new();
    let mut names: Vec<&String> = named.keys().collect();
    names.sort();
    for entry in names {
        let (name, unit) = field_and_unit(entry);
        if arrays.contains_key(name) {
            continue;
        }
        arrays.insert(name.to_string(), named[entry].clone());
        if let Some(unit) = unit {
            units.insert(name.to_string(), unit.to_string());
        }
    }
    let Some(frames) = arrays.get("frame").map(Vec::len) else {
        return Err(TrackError::file(
            path,
            format!(
                "no `frame` array: TRex's NPZ holds `frame`, `X`, `Y`, ...; this one holds {}",
                npz::names(path, bytes)?.join(", ")
            ),
        ));
    };
    for (name, a) in &arrays {
        if a.len() != frames {
            return Err(TrackError::dataset(
                path,
                name,
                format!("{} values where `frame` has {frames}", a.len()),
            ));
        }
    }
    let fields = Fields {
        values: arrays,
        units,
        frames,
    };
    assemble(&fields, options)
        .map_err(|b| TrackError::dataset(path, &b.field, format!("value {}: {}", b.row, b.why)))
}

/// The fields robofish reads.
fn wanted_field(name: &str) -> bool {
    matches!(name, "frame" | "time" | "missing")
        || POSITIONS.iter().any(|(x, y, _)| name == *x || name == *y)
}

/// The track from TRex's fields.
fn assemble(fields: &Fields, options: &ReadOptions) -> Result<RawTrack, Blame> {
    let has = |n: &str| fields.values.contains_key(n);
    let wanted: Vec<&(&str, &str, &str)> = if options.points.is_empty() {
        POSITIONS.iter().collect()
    } else {
        POSITIONS
            .iter()
            .filter(|(_, _, n)| options.points.iter().any(|p| p == n))
            .collect()
    };
    let Some(&&(xc, yc, name)) = wanted.iter().find(|(x, y, _)| has(x) && has(y)) else {
        return Err(Blame {
            row: 0,
            field: "X, Y".into(),
            why: "no position: TRex's export needs X and Y (or X#wcentroid and Y#wcentroid, \
                  ...); choose them in TRex's output_fields"
                .into(),
        });
    };
    let units = position_units(fields, xc, yc)?;
    let get = |n: &str, i: usize| fields.values.get(n).and_then(|v| v[i]);
    let mut frames = Vec::with_capacity(fields.frames);
    for i in 0..fields.frames {
        let frame = match get("frame", i) {
            Some(f) if f.fract() == 0.0 && f.abs() < 1e15 => f as i64,
            other => {
                return Err(Blame {
                    row: i,
                    field: "frame".into(),
                    why: match other {
                        Some(v) => format!(
                            "{} is not a frame number (a whole number)",
                            crate::config::error::number(v)
                        ),
                        None => "it is empty: every row needs its frame number".into(),
                    },
                });
            }
        };
        let gone = if has("missing") {
            match get("missing", i) {
                Some(0.0) => false,
                Some(1.0) | None => true,
                Some(v) => {
                    return Err(Blame {
                        row: i,
                        field: "missing".into(),
                        why: format!("{v}: TRex writes 0 (found) or 1 (missing)"),
                    });
                }
            }
        } else {
            false
        };
        frames.push(RawFrame {
            frame,
            time_s: get("time", i),
            points: vec![match (gone, get(xc, i), get(yc, i)) {
                (false, Some(px), Some(py)) => Some([px, py]),
                _ => None,
            }],
        });
    }
    // A frame without a time (TRex writes inf where it has none) takes its time from the
    // others' frame rate; a file without times takes them from --fps.
    fill_times(&mut frames)?;
    Ok(RawTrack {
        point_names: vec![name.to_string()],
        units,
        fps_hz: None,
        individual: None,
        others: Vec::new(),
        chosen_because: None,
        frames,
    })
}

/// The units of the position columns `xc`, `yc`: centimetres when unmarked or `(cm)`, pixels
/// in `(px)`; the two alike.
fn position_units(fields: &Fields, xc: &str, yc: &str) -> Result<SourceUnits, Blame> {
    let unit_of = |c: &str| -> Result<SourceUnits, Blame> {
        match fields.units.get(c).map(String::as_str) {
            None | Some("cm") => Ok(SourceUnits::Centimetres),
            Some("px") => Ok(SourceUnits::Pixels),
            Some(other) => Err(Blame {
                row: 0,
                field: format!("{c} ({other})"),
                why: format!(
                    "positions in `{other}`: robofish reads TRex's positions in cm (its \
                     cm_per_pixel set) or px"
                ),
            }),
        }
    };
    let (x, y) = (unit_of(xc)?, unit_of(yc)?);
    if x != y {
        return Err(Blame {
            row: 0,
            field: format!("{xc}, {yc}"),
            why: "x and y are in different units".into(),
        });
    }
    Ok(x)
}

/// Fills a frame's missing time from the frame rate of the times around it, when some frames
/// have times and others do not.
fn fill_times(frames: &mut [RawFrame]) -> Result<(), Blame> {
    let timed: Vec<(i64, f64)> = frames
        .iter()
        .filter_map(|f| f.time_s.map(|t| (f.frame, t)))
        .collect();
    if timed.len() == frames.len() || timed.is_empty() {
        return Ok(());
    }
    let (f0, t0) = timed[0];
    let (f1, t1) = timed[timed.len() - 1];
    if f1 == f0 {
        return Err(Blame {
            row: 0,
            field: "time".into(),
            why: "only one frame has a time: give --fps and leave out the time".into(),
        });
    }
    let per_frame_s = (t1 - t0) / (f1 - f0) as f64;
    for f in frames.iter_mut().filter(|f| f.time_s.is_none()) {
        f.time_s = Some(t0 + (f.frame - f0) as f64 * per_frame_s);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(text: &str) -> Result<RawTrack, TrackError> {
        read(
            Path::new("id0.csv"),
            text.as_bytes(),
            &ReadOptions::default(),
        )
    }

    #[test]
    fn columns_named_with_their_units_are_read_in_those_units() {
        assert_eq!(
            field_and_unit("X#wcentroid (cm)"),
            ("X#wcentroid", Some("cm"))
        );
        assert_eq!(field_and_unit("SPEED (cm/s)"), ("SPEED", Some("cm/s")));
        assert_eq!(field_and_unit("X"), ("X", None));
        // TRex's own header: units, `frame` twice (its first column read).
        let t =
            csv("frame,X (cm),Y (cm),missing,frame,time\n0,1.5,2.5,0,0,0\n1,inf,inf,1,1,0.04\n")
                .unwrap();
        assert_eq!(t.units, SourceUnits::Centimetres);
        assert_eq!(t.frames[0].points[0], Some([1.5, 2.5]));
        assert_eq!(t.frames[1].points[0], None);
        assert_eq!(t.frames[1].time_s, Some(0.04));
        let t = csv("frame,X (px),Y (px)\n0,10,20\n1,11,21\n").unwrap();
        assert_eq!(t.units, SourceUnits::Pixels);
        let e = csv("frame,X (m),Y (m)\n0,1,2\n").unwrap_err().to_string();
        assert!(
            e.contains("X (m)") && e.contains("cm") && e.contains("px"),
            "{e}"
        );
        let e = csv("frame,X (cm),Y (px)\n0,1,2\n").unwrap_err().to_string();
        assert!(e.contains("different units"), "{e}");
    }
}
