//! robofish's own tracks: the CSV `camera track` writes (`frame, time_s, found, head_x_m,
//! head_y_m, heading_rad, tail_x_m, tail_y_m, ...`: the head's and the tail's markers on the
//! floor, a lost frame marked), and the one `track import` writes (`frame, time_s`, then
//! `NAME_x_m, NAME_y_m` for each point along the midline). Both are in metres on the tank's
//! floor already.

use super::csv_rows::{check_width, frame_number, number_or_gap, read_rows};
use super::{ReadOptions, point_order};
use crate::tracks::error::TrackError;
use crate::tracks::track::{RawFrame, RawTrack, SourceUnits};
use std::path::Path;

/// Whether a header is robofish's.
pub fn looks_like(header: &[String]) -> bool {
    header.len() >= 4 && header[0] == "frame" && header[1] == "time_s"
}

pub fn read(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<RawTrack, TrackError> {
    let rows = read_rows(path, bytes)?;
    let header = &rows[0];
    let column = |name: &str| header.cells.iter().position(|c| c == name);
    let found = column("found");
    // The points: each `NAME_x_m` followed by its `NAME_y_m`.
    let mut names = Vec::new();
    let mut columns = Vec::new();
    for (i, c) in header.cells.iter().enumerate() {
        if let Some(name) = c.strip_suffix("_x_m") {
            let y = format!("{name}_y_m");
            if header.cells.get(i + 1) != Some(&y) {
                return Err(TrackError::line(
                    path,
                    header.line,
                    Some(c),
                    format!("`{c}` is not followed by `{y}`"),
                ));
            }
            names.push(name.to_string());
            columns.push(i);
        }
    }
    if names.is_empty() {
        return Err(TrackError::line(
            path,
            header.line,
            None,
            "no point columns (`NAME_x_m, NAME_y_m`)",
        ));
    }
    let order = point_order(path, &names, &options.points)?;
    let mut frames = Vec::with_capacity(rows.len() - 1);
    for r in &rows[1..] {
        check_width(path, r, header.cells.len(), header.line)?;
        let frame = frame_number(path, r, 0, "frame")?;
        let time_s = number_or_gap(path, r, 1, "time_s")?.ok_or_else(|| {
            TrackError::line(path, r.line, Some("time_s"), "a frame without its time")
        })?;
        let lost = match found {
            Some(f) => number_or_gap(path, r, f, "found")? != Some(1.0),
            None => false,
        };
        let mut points = Vec::with_capacity(order.len());
        for &k in &order {
            let c = columns[k];
            let x = number_or_gap(path, r, c, &header.cells[c])?;
            let y = number_or_gap(path, r, c + 1, &header.cells[c + 1])?;
            points.push(if lost {
                None
            } else {
                x.zip(y).map(|(x, y)| [x, y])
            });
        }
        frames.push(RawFrame {
            frame,
            time_s: Some(time_s),
            points,
        });
    }
    Ok(RawTrack {
        point_names: order.iter().map(|&k| names[k].clone()).collect(),
        units: SourceUnits::TankMetres,
        fps_hz: None,
        individual: None,
        others: Vec::new(),
        chosen_because: None,
        frames,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `camera track`'s CSV: a found frame keeps both markers, a lost one is a gap in both.
    #[test]
    fn a_camera_track_reads_with_its_lost_frames_as_gaps() {
        let text = "frame,time_s,found,head_x_m,head_y_m,heading_rad,tail_x_m,tail_y_m,\
                    tail_heading_rad,bend_rad,head_tag_margin,tail_tag_margin,lost\n\
                    4,0.133333,1,1.000000,0.690000,0.100000,0.600000,0.650000,,,120.0,,\n\
                    5,0.166667,0,,,,,,,,,,NoHeadTag\n\
                    6,0.200000,1,1.010000,0.691000,0.100000,,,,,118.0,,\n";
        let path = Path::new("run-track.csv");
        let t = read(path, text.as_bytes(), &ReadOptions::default()).unwrap();
        assert_eq!(t.point_names, ["head", "tail"]);
        assert_eq!(t.units, SourceUnits::TankMetres);
        assert_eq!(t.frames[0].frame, 4);
        assert_eq!(t.frames[0].points, [Some([1.0, 0.69]), Some([0.6, 0.65])]);
        assert_eq!(t.frames[1].points, [None, None]);
        assert_eq!(t.frames[2].points, [Some([1.01, 0.691]), None]);
        assert_eq!(t.frames[2].time_s, Some(0.2));
        assert_eq!(
            super::super::detect(path, text.as_bytes()).unwrap(),
            super::super::Format::Robofish
        );
    }
}
