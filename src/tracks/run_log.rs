//! What a run's recording says was commanded: the joints tick by tick, the parameters as they
//! were applied, the fish file it ran with; and the track imported into it, if any.

use super::align::RunSignals;
use super::{Track, TrackFrame};
use crate::config::FishFile;
use crate::model::{Param, SwimSettings};
use crate::recording::entities;
use crate::recording::imported_track;
use crate::recording::reader::RecordingData;
use crate::recording::schema::TIMELINE_TIME;
use std::path::{Path, PathBuf};

/// One applied parameter, as logged (when it changed, and once a second), in its operator unit.
pub type Series = Vec<(f64, f64)>;

pub struct RunLog {
    pub path: PathBuf,
    pub data: RecordingData,
    /// Per tick: time (s), joints commanded and as the servo law drove them (rad).
    pub time_s: Vec<f64>,
    pub joint_command_rad: Vec<[f64; 2]>,
    pub joint_rad: Vec<[f64; 2]>,
    /// The applied parameters, per [`Param::ALL`].
    pub applied: Vec<Series>,
    /// The fish file the run used, as recorded.
    pub fish_file: Option<FishFile>,
}

/// Why a recording cannot serve as a run; the message names the file.
#[derive(Debug, thiserror::Error)]
#[error("{why}")]
pub struct RunLogError {
    pub path: PathBuf,
    pub why: String,
}

fn seconds(ns: i64) -> f64 {
    ns as f64 * 1e-9
}

/// The value of a logged series at `t`: the last logged at or before it (the recording logs a
/// parameter when it changes).
pub fn value_at(series: &Series, t: f64) -> Option<f64> {
    let i = series.partition_point(|(ts, _)| *ts <= t);
    (i > 0).then(|| series[i - 1].1)
}

impl RunLog {
    pub fn read(path: &Path) -> Result<Self, RunLogError> {
        let error = |why: String| RunLogError {
            path: path.to_path_buf(),
            why,
        };
        // The reader's errors name the file already.
        let data = RecordingData::read(path).map_err(|e| error(e.to_string()))?;
        let series = |i| data.scalars_at(entities::JOINT_ANGLES, i, TIMELINE_TIME);
        let [c1, a1, c2, a2] = [0, 1, 2, 3].map(series);
        if c1.is_empty() {
            return Err(error(format!(
                "{}: the recording logs no joint angles ({}): it is not a robofish run (sim or \
                 tank), or it was stopped before its first tick",
                path.display(),
                entities::JOINT_ANGLES
            )));
        }
        let n = c1.len().min(a1.len()).min(c2.len()).min(a2.len());
        let deg = |v: f64| v.to_radians();
        let time_s: Vec<f64> = c1[..n].iter().map(|(t, _)| seconds(*t)).collect();
        let joint_command_rad = (0..n).map(|i| [deg(c1[i].1), deg(c2[i].1)]).collect();
        let joint_rad = (0..n).map(|i| [deg(a1[i].1), deg(a2[i].1)]).collect();
        let applied = Param::ALL
            .iter()
            .map(|p| {
                data.scalars(
                    &entities::param(entities::APPLIED_PARAMS, p.key()),
                    TIMELINE_TIME,
                )
                .into_iter()
                .map(|(t, v)| (seconds(t), v))
                .collect()
            })
            .collect();
        let fish_file = data.text_document(entities::META_FISH_FILE).and_then(|md| {
            let text = md
                .trim()
                .strip_prefix("```toml")
                .and_then(|t| t.strip_suffix("```"))
                .map(str::to_string)?;
            FishFile::parse(&path.join("meta/fish_file"), &text).ok()
        });
        Ok(Self {
            path: path.to_path_buf(),
            data,
            time_s,
            joint_command_rad,
            joint_rad,
            applied,
            fish_file,
        })
    }

    /// The run's tail angle (joint 1 plus joint 2, as the servo law drove them) and steering,
    /// tick by tick, for the alignment.
    pub fn signals(&self) -> RunSignals {
        let steering = &self.applied[Param::Steering.index()];
        RunSignals {
            servo_time_constant_s: self
                .fish_file
                .as_ref()
                .map(|f| f.fish.servo.time_constant_s),
            time_s: self.time_s.clone(),
            tail_angle_rad: self.joint_rad.iter().map(|q| q[0] + q[1]).collect(),
            steering_rad: self
                .time_s
                .iter()
                .map(|t| value_at(steering, *t).unwrap_or(0.0).to_radians())
                .collect(),
        }
    }

    /// The joints at `t` (s), linearly between ticks: commanded and as driven.
    pub fn joints_at(&self, t: f64) -> Option<([f64; 2], [f64; 2])> {
        let i = self.time_s.partition_point(|ts| *ts <= t);
        if i == 0 || i >= self.time_s.len() {
            return None;
        }
        let (t0, t1) = (self.time_s[i - 1], self.time_s[i]);
        let u = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
        let lerp = |a: [f64; 2], b: [f64; 2]| [0, 1].map(|j| a[j] + (b[j] - a[j]) * u);
        Some((
            lerp(self.joint_command_rad[i - 1], self.joint_command_rad[i]),
            lerp(self.joint_rad[i - 1], self.joint_rad[i]),
        ))
    }

    /// The run's tick at `t`: ticks are evenly spaced from the first.
    pub fn tick_at(&self, t: f64) -> i64 {
        let n = self.time_s.len();
        if n < 2 {
            return 0;
        }
        let dt = (self.time_s[n - 1] - self.time_s[0]) / (n - 1) as f64;
        ((t - self.time_s[0]) / dt).round() as i64
    }

    /// The tick rate (Hz).
    pub fn tick_rate_hz(&self) -> f64 {
        let n = self.time_s.len();
        if n < 2 {
            return 50.0;
        }
        (n - 1) as f64 / (self.time_s[n - 1] - self.time_s[0])
    }

    /// The mean of each applied parameter over `[t0, t1]` (time-weighted, as held between
    /// logs), as swim settings.
    pub fn mean_applied(&self, t0: f64, t1: f64) -> Option<SwimSettings> {
        let mut settings = self
            .fish_file
            .as_ref()
            .map(|f| SwimSettings::defaults(&f.fish))?;
        for p in Param::ALL {
            let series = &self.applied[p.index()];
            let steps = 200;
            let mut sum = 0.0;
            for k in 0..steps {
                let t = t0 + (t1 - t0) * (k as f64 + 0.5) / steps as f64;
                sum += value_at(series, t)?;
            }
            p.set(&mut settings, sum / steps as f64);
        }
        Some(settings)
    }

    /// The track imported into this recording, if any.
    pub fn imported_track(&self) -> Option<Track> {
        let (point_names, frames) = imported_track::read_track(&self.data)?;
        Some(Track {
            point_names,
            frames: frames
                .into_iter()
                .enumerate()
                .map(|(i, (time_s, points_m))| TrackFrame {
                    frame: i as i64,
                    time_s,
                    points_m,
                })
                .collect(),
        })
    }
}
