//! A track: time-stamped points along a fish's midline, head first. A tracker's file is read to
//! a [`RawTrack`] in the tracker's own units and image axes; [`RawTrack::to_tank`] puts it on
//! the tank's floor in metres, the one form everything after import works on.

use super::error::TrackError;
use super::plane::ToTank;
use std::path::Path;

/// The units a tracker writes its positions in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceUnits {
    /// Image pixels, x to the right, y down (DeepLabCut, SLEAP, idtracker.ai, a marker CSV).
    Pixels,
    /// Centimetres on TRex's image axes (x right, y down), through its `cm_per_pixel`.
    Centimetres,
    /// Metres on the tank's floor already (robofish's own camera tracks).
    TankMetres,
}

/// One frame of a track in the tracker's units: a point (or a gap) for each tracked point.
#[derive(Clone, Debug, PartialEq)]
pub struct RawFrame {
    /// The tracker's frame number (it may start anywhere).
    pub frame: i64,
    /// The frame's time in the file, when the file gives one (seconds from the video's start).
    pub time_s: Option<f64>,
    /// A position for each point of [`RawTrack::point_names`], `None` where it is missing.
    pub points: Vec<Option<[f64; 2]>>,
}

/// A track as a tracker's file holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct RawTrack {
    /// The points along the midline, head first.
    pub point_names: Vec<String>,
    /// Its positions' units.
    pub units: SourceUnits,
    /// The frame rate the file states, when it states one.
    pub fps_hz: Option<f64>,
    /// The individual read, when the file holds several (its name in the file).
    pub individual: Option<String>,
    /// The other individuals in the file, not read.
    pub others: Vec<String>,
    /// Why the individual read was chosen, when the file holds several.
    pub chosen_because: Option<String>,
    /// The frames, in the file's order.
    pub frames: Vec<RawFrame>,
}

/// One frame on the tank's floor.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackFrame {
    /// The tracker's frame number.
    pub frame: i64,
    /// Seconds from the video's start.
    pub time_s: f64,
    /// Each point on the floor, metres, `None` where it is missing.
    pub points_m: Vec<Option<[f64; 2]>>,
}

/// A track on the tank's floor, in metres and seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// The points along the midline, head first.
    pub point_names: Vec<String>,
    /// The frames, in time order.
    pub frames: Vec<TrackFrame>,
}

/// The farthest a tracked point may lie from the floor's origin, metres: no tank is 10 km
/// across. A position beyond it (a tracker's 1e308, a scale of 1e-320 that turns every
/// position to 0 or NaN) is a broken value, refused naming the frame and the point.
pub const MAX_POSITION_M: f64 = 10_000.0;

/// The latest time a frame may have, seconds (a year).
pub const MAX_TIME_S: f64 = 365.0 * 86_400.0;

impl RawTrack {
    /// On the tank's floor: positions through `plane`, times from the file or, where it gives
    /// none, from the frame numbers at `fps_hz` (given, else the file's own).
    pub fn to_tank(
        &self,
        path: &Path,
        plane: &ToTank,
        fps_hz: Option<f64>,
    ) -> Result<Track, TrackError> {
        let fps = fps_hz.or(self.fps_hz);
        if let Some(f) = fps
            && let Err(allowed) = crate::vision::frame::check_fps(f)
        {
            return Err(TrackError::file(
                path,
                format!(
                    "a frame rate of {} frames a second: {allowed}",
                    crate::config::error::number(f)
                ),
            ));
        }
        let mut frames = Vec::with_capacity(self.frames.len());
        for f in &self.frames {
            let time_s = match (f.time_s, fps) {
                (Some(t), _) => t,
                (None, Some(fps)) => f.frame as f64 / fps,
                (None, None) => {
                    return Err(TrackError::file(
                        path,
                        "the file gives no times and no frame rate: give --fps",
                    ));
                }
            };
            if !(time_s.is_finite() && time_s.abs() <= MAX_TIME_S) {
                return Err(TrackError::file(
                    path,
                    format!(
                        "frame {}: its time is {} s; a frame's time is finite and within a year \
                         ({MAX_TIME_S} s) of the video's start",
                        f.frame,
                        crate::config::error::number(time_s)
                    ),
                ));
            }
            let points_m = f
                .points
                .iter()
                .zip(&self.point_names)
                .map(|(p, name)| {
                    let Some(p) = p else { return Ok(None) };
                    let m = plane.apply(self.units, *p)?;
                    let within = |v: f64| v.is_finite() && v.abs() <= MAX_POSITION_M;
                    if within(m[0]) && within(m[1]) {
                        Ok(Some(m))
                    } else {
                        Err(format!(
                            "frame {}: point `{name}` at ({}, {}) in the file is ({}, {}) m on \
                             the floor; a position is finite and within {MAX_POSITION_M} m of \
                             the floor's origin",
                            f.frame,
                            crate::config::error::number(p[0]),
                            crate::config::error::number(p[1]),
                            crate::config::error::number(m[0]),
                            crate::config::error::number(m[1]),
                        ))
                    }
                })
                .collect::<Result<Vec<_>, String>>()
                .map_err(|why| TrackError::file(path, why))?;
            frames.push(TrackFrame {
                frame: f.frame,
                time_s,
                points_m,
            });
        }
        if let Some(w) = frames.windows(2).find(|w| w[1].time_s <= w[0].time_s) {
            return Err(TrackError::file(
                path,
                format!(
                    "frame {} at {} s comes after frame {} at {} s: times must increase",
                    w[1].frame, w[1].time_s, w[0].frame, w[0].time_s
                ),
            ));
        }
        Ok(Track {
            point_names: self.point_names.clone(),
            frames,
        })
    }
}

impl Track {
    /// How many frames have each point.
    pub fn found_per_point(&self) -> Vec<usize> {
        (0..self.point_names.len())
            .map(|i| {
                self.frames
                    .iter()
                    .filter(|f| f.points_m[i].is_some())
                    .count()
            })
            .collect()
    }

    /// Whether the points look out of order along the body: among the frames with every point,
    /// the share in which a point is no farther from the first than the point before it (a
    /// midline read head first moves away from the head point by point), and the pair that
    /// breaks the order most often. `None` with fewer than three points or no complete frame.
    pub fn out_of_order(&self) -> Option<(f64, usize)> {
        let n = self.point_names.len();
        if n < 3 {
            return None;
        }
        let mut complete = 0usize;
        let mut broken = 0usize;
        let mut by_pair = vec![0usize; n];
        for f in &self.frames {
            let Some(points) = f.points_m.iter().copied().collect::<Option<Vec<_>>>() else {
                continue;
            };
            complete += 1;
            let from_first = |p: [f64; 2]| {
                ((p[0] - points[0][0]).powi(2) + (p[1] - points[0][1]).powi(2)).sqrt()
            };
            let first_break = (2..n).find(|&k| from_first(points[k]) <= from_first(points[k - 1]));
            if let Some(k) = first_break {
                broken += 1;
                by_pair[k] += 1;
            }
        }
        if complete == 0 {
            return None;
        }
        let worst = (0..n).max_by_key(|&k| by_pair[k]).unwrap_or(2);
        Some((broken as f64 / complete as f64, worst))
    }

    /// The median frame interval's rate, frames a second (None under two frames).
    pub fn median_fps_hz(&self) -> Option<f64> {
        let mut dt: Vec<f64> = self
            .frames
            .windows(2)
            .map(|w| (w[1].time_s - w[0].time_s) / (w[1].frame - w[0].frame).max(1) as f64)
            .collect();
        if dt.is_empty() {
            return None;
        }
        dt.sort_by(f64::total_cmp);
        Some(1.0 / dt[dt.len() / 2])
    }
}
