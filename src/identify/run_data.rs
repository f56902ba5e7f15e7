//! A tank run as the fit sees it: the joint commands the servos were sent, tick by tick, and
//! the fish's measured pose (the head link's centre and heading on the tank's floor), both on
//! the run's clock. Read from a run's recording with `/measured/...` (a live session with a
//! camera, or a track imported with `track import --to`), or made in memory.

use crate::config::FishFile;
use crate::model::{Fish, Param, Vec2};
use crate::recording::entities;
use crate::recording::schema::TIMELINE_TIME;
use crate::tracks::run_log::{RunLog, value_at};
use std::path::{Path, PathBuf};

/// The fish as measured at one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseSample {
    /// The frame's stamp on the run's clock (s): the fish was there a camera delay earlier.
    pub time_s: f64,
    /// The head link's centre on the floor (m).
    pub head_m: Vec2,
    /// The head's heading (rad, counter-clockwise from `+X`), unwrapped along the run.
    pub heading_rad: f64,
}

/// One run.
#[derive(Clone, Debug)]
pub struct RunData {
    /// For messages and the report: the recording's file name.
    pub name: String,
    pub path: Option<PathBuf>,
    /// The fish file the run was swum with (as recorded), and its fish.
    pub fish_file: Option<FishFile>,
    pub fish: Fish,
    /// Tick times (s), evenly spaced.
    pub tick_time_s: Vec<f64>,
    /// The joints as commanded to the servos at each tick (rad).
    pub joint_command_rad: Vec<[f64; 2]>,
    /// The tail-beat frequency (Hz) and steering bias (rad) the operator had set, per tick
    /// (the report's segments are cut where they change).
    pub frequency_hz: Vec<f64>,
    pub steering_rad: Vec<f64>,
    /// The tail amplitude (BL) the operator had set, per tick (0: the tail held straight).
    pub tail_amplitude_bl: Vec<f64>,
    /// The measured frames, in time order, lost frames left out.
    pub measured: Vec<PoseSample>,
}

/// Why a run cannot be used; the message names the file and what is missing.
#[derive(Debug, thiserror::Error)]
pub enum RunDataError {
    #[error("{0}")]
    Recording(String),
    #[error(
        "{path}: the recording holds no measured fish (no /measured/state from a camera, no \
         track imported with `robofish track import FILE --to RUN.rrd`); identify fits the \
         simulator to what was measured"
    )]
    NoMeasurement { path: PathBuf },
    #[error(
        "{path}: the recording holds no fish file (meta/fish_file): identify needs the fish \
         the run was swum with"
    )]
    NoFishFile { path: PathBuf },
    #[error(
        "{first} and {other} were swum with different fish files; identify fits one fish, from \
         runs with the same file"
    )]
    DifferentFish { first: String, other: String },
    #[error(
        "{path}: the imported track is a robofish camera track (the head's and the tail's \
         centres), which keeps the head's centre but not its heading; identify needs both: \
         record the run with the camera in the session (`robofish tank --camera`), or import a \
         track whose first two points are the nose and a point on the head's axis"
    )]
    CameraTrackWithoutHeading { path: PathBuf },
    #[error(
        "{path}: the imported track has {points} point(s); the head's heading needs two on the \
         head, the first two of the track"
    )]
    TrackTooThin { path: PathBuf, points: usize },
}

impl RunData {
    /// The run in the recording at `path`.
    pub fn read(path: &Path) -> Result<Self, RunDataError> {
        let log = RunLog::read(path).map_err(|e| RunDataError::Recording(e.to_string()))?;
        let fish_file: &FishFile =
            log.fish_file
                .as_ref()
                .ok_or_else(|| RunDataError::NoFishFile {
                    path: path.to_path_buf(),
                })?;
        let measured = measured_poses(&log, fish_file.fish.links[0].length_m)?;
        if measured.is_empty() {
            return Err(RunDataError::NoMeasurement {
                path: path.to_path_buf(),
            });
        }
        let applied = |p: Param| &log.applied[p.index()];
        let frequency_hz = log
            .time_s
            .iter()
            .map(|t| value_at(applied(Param::Frequency), *t).unwrap_or(0.0))
            .collect();
        let steering_rad = log
            .time_s
            .iter()
            .map(|t| {
                value_at(applied(Param::Steering), *t)
                    .unwrap_or(0.0)
                    .to_radians()
            })
            .collect();
        let tail_amplitude_bl = log
            .time_s
            .iter()
            .map(|t| value_at(applied(Param::Amplitude), *t).unwrap_or(0.0))
            .collect();
        Ok(Self {
            name: path.file_name().map_or_else(
                || path.display().to_string(),
                |n| n.to_string_lossy().into(),
            ),
            path: Some(path.to_path_buf()),
            fish: fish_file.fish.clone(),
            fish_file: Some(fish_file.clone()),
            tick_time_s: log.time_s.clone(),
            joint_command_rad: log.joint_command_rad.clone(),
            frequency_hz,
            steering_rad,
            tail_amplitude_bl,
            measured,
        })
    }

    /// The tick period (s).
    pub fn tick_s(&self) -> f64 {
        let n = self.tick_time_s.len();
        if n < 2 {
            return 0.02;
        }
        (self.tick_time_s[n - 1] - self.tick_time_s[0]) / (n - 1) as f64
    }

    /// The joint command at `t` (s), linear between ticks, and its rate over that tick; held at
    /// the ends.
    pub fn command_at(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let times = &self.tick_time_s;
        let q = &self.joint_command_rad;
        if times.len() < 2 || t <= times[0] {
            return (q.first().copied().unwrap_or([0.0; 2]), [0.0; 2]);
        }
        let i = times.partition_point(|ts| *ts <= t);
        if i >= times.len() {
            return (q[q.len() - 1], [0.0; 2]);
        }
        let (t0, t1) = (times[i - 1], times[i]);
        let span = (t1 - t0).max(1e-9);
        let u = (t - t0) / span;
        let rate = [0, 1].map(|j| (q[i][j] - q[i - 1][j]) / span);
        (
            [0, 1].map(|j| q[i - 1][j] + (q[i][j] - q[i - 1][j]) * u),
            rate,
        )
    }

    /// The tick at or before `t`.
    pub fn tick_at(&self, t: f64) -> usize {
        self.tick_time_s
            .partition_point(|ts| *ts <= t)
            .saturating_sub(1)
            .min(self.frequency_hz.len().saturating_sub(1))
    }

    /// The operator's TBF and steering at `t`; a tail held straight beats at none.
    pub fn setting_at(&self, t: f64) -> (f64, f64) {
        let i = self.tick_at(t);
        let beating = self.tail_amplitude_bl.get(i).is_none_or(|a| *a > 0.0);
        (
            if beating {
                self.frequency_hz.get(i).copied().unwrap_or(0.0)
            } else {
                0.0
            },
            self.steering_rad.get(i).copied().unwrap_or(0.0),
        )
    }

    /// The measured span (s).
    pub fn measured_span_s(&self) -> f64 {
        match (self.measured.first(), self.measured.last()) {
            (Some(a), Some(b)) => b.time_s - a.time_s,
            _ => 0.0,
        }
    }
}

/// Unwraps `heading` in place so that no step between samples exceeds half a turn.
pub fn unwrap_headings(samples: &mut [PoseSample]) {
    use std::f64::consts::{PI, TAU};
    for i in 1..samples.len() {
        let prev = samples[i - 1].heading_rad;
        let mut h = samples[i].heading_rad;
        while h - prev > PI {
            h -= TAU;
        }
        while h - prev < -PI {
            h += TAU;
        }
        samples[i].heading_rad = h;
    }
}

/// The run's measured poses: the camera's (`measured/state`) or, failing those, the imported
/// track's first two points: the nose, and a point behind it on the head's axis (the head
/// link's centre is half the head's length `head_length_m` behind the nose).
fn measured_poses(log: &RunLog, head_length_m: f64) -> Result<Vec<PoseSample>, RunDataError> {
    let ns = |t: i64| t as f64 * 1e-9;
    let x = log.data.scalars(entities::MEASURED_X_M, TIMELINE_TIME);
    let y = log.data.scalars(entities::MEASURED_Y_M, TIMELINE_TIME);
    let h = log
        .data
        .scalars(entities::MEASURED_HEADING_DEG, TIMELINE_TIME);
    let mut out = Vec::new();
    if !x.is_empty() {
        let y: std::collections::HashMap<i64, f64> = y.into_iter().collect();
        let h: std::collections::HashMap<i64, f64> = h.into_iter().collect();
        for (t, xv) in x {
            if let (Some(yv), Some(hv)) = (y.get(&t), h.get(&t)) {
                out.push(PoseSample {
                    time_s: ns(t),
                    head_m: Vec2::new(xv, *yv),
                    heading_rad: hv.to_radians(),
                });
            }
        }
    } else if let Some(track) = log.imported_track() {
        if track.point_names.first().map(String::as_str) == Some("head")
            && track.point_names.get(1).map(String::as_str) == Some("tail")
        {
            return Err(RunDataError::CameraTrackWithoutHeading {
                path: log.path.clone(),
            });
        }
        if track.point_names.len() < 2 {
            return Err(RunDataError::TrackTooThin {
                path: log.path.clone(),
                points: track.point_names.len(),
            });
        }
        for f in &track.frames {
            if let (Some(Some(a)), Some(Some(b))) = (f.points_m.first(), f.points_m.get(1)) {
                let heading = (a[1] - b[1]).atan2(a[0] - b[0]);
                let back = 0.5 * head_length_m;
                out.push(PoseSample {
                    time_s: f.time_s,
                    head_m: Vec2::new(a[0] - back * heading.cos(), a[1] - back * heading.sin()),
                    heading_rad: heading,
                });
            }
        }
    }
    out.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    out.dedup_by(|a, b| a.time_s == b.time_s);
    unwrap_headings(&mut out);
    Ok(out)
}

/// All of `runs` swum with one fish file (the first's), or which is not.
pub fn one_fish(runs: &[RunData]) -> Result<(), RunDataError> {
    let Some(first) = runs.first() else {
        return Ok(());
    };
    match runs.iter().find(|r| r.fish != first.fish) {
        Some(other) => Err(RunDataError::DifferentFish {
            first: first.name.clone(),
            other: other.name.clone(),
        }),
        None => Ok(()),
    }
}
