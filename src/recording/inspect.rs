//! `robofish inspect`: a recording summarised without a viewer.

use super::entities;
use super::framing::Damage;
use super::reader::{ReadError, RecordingData};
use super::schema::{TIMELINE_TICK, TIMELINE_TIME};
use serde::Serialize;
use std::fmt::Write;
use std::path::Path;

/// The operator parameters as they appear under `/params`.
pub fn param_keys() -> impl Iterator<Item = &'static str> {
    crate::model::Param::ALL
        .into_iter()
        .map(|p| p.key())
        .chain([entities::GAIT_KEY])
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ParamChange {
    pub time_s: f64,
    pub key: String,
    pub from: f64,
    pub to: f64,
}

/// The closed loop's steering, as one entry: the loop commands the steering every few ticks,
/// and listed one by one its commands would bury the operator's own changes.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct LoopSteering {
    /// The loop's steering commands in the recording.
    pub changes: usize,
    /// The first and the last (s).
    pub from_s: f64,
    pub to_s: f64,
    /// The steering it commanded, degrees, at the least and the most.
    pub min_deg: f64,
    pub max_deg: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SpeedStats {
    pub mean_m_s: f64,
    pub min_m_s: f64,
    pub max_m_s: f64,
    /// Straight-line distance from the first to the last centre of mass.
    pub net_displacement_m: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Inspection {
    pub path: String,
    /// The `meta/robofish` document: version, backend, command line.
    pub about: Option<String>,
    pub backend: Option<String>,
    pub duration_s: f64,
    pub ticks: usize,
    /// Control ticks between the first and the last recorded that are not in the file (records
    /// a real-time loop dropped because the writer fell behind).
    pub missing_ticks: u64,
    /// The operator's (and a profile's) parameter changes.
    pub parameter_changes: Vec<ParamChange>,
    /// The closed loop's steering, grouped, if the loop steered.
    pub loop_steering: Option<LoopSteering>,
    pub events: Vec<(f64, String)>,
    pub speed: Option<SpeedStats>,
    pub dropped_records: u64,
    /// Set when the file ends early (a crash, `kill -9`, a full disk): read up to there.
    pub cut_short: Option<String>,
    /// Set when bytes inside the file are not a recording's: read up to there.
    pub corrupt: Option<String>,
    /// The closing report (markdown), or why the run had none; absent from a file cut short.
    pub report: Option<String>,
    /// Temporary files of compactions that never finished, beside the recording.
    pub leftovers: Vec<String>,
    /// What the camera measured, when the recording holds it.
    pub measured: Option<MeasuredStats>,
}

/// The camera's frames in a recording.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MeasuredStats {
    pub frames: usize,
    pub found: usize,
    /// From the first to the last found frame (s).
    pub span_s: f64,
    /// Along the measured head's path (m).
    pub path_length_m: f64,
    /// The recording holds the video itself.
    pub video: bool,
}

impl MeasuredStats {
    fn of(data: &RecordingData) -> Option<Self> {
        let found = data.scalars(entities::MEASURED_FOUND, TIMELINE_TIME);
        if found.is_empty() {
            return None;
        }
        let x = data.scalars(entities::MEASURED_X_M, TIMELINE_TIME);
        let y = data.scalars(entities::MEASURED_Y_M, TIMELINE_TIME);
        let path_length_m = x
            .windows(2)
            .zip(y.windows(2))
            .map(|(a, b)| ((a[1].1 - a[0].1).powi(2) + (b[1].1 - b[0].1).powi(2)).sqrt())
            .sum();
        Some(Self {
            frames: found.len(),
            found: found.iter().filter(|(_, f)| *f > 0.5).count(),
            span_s: match (x.first(), x.last()) {
                (Some(a), Some(b)) => seconds(b.0 - a.0),
                _ => 0.0,
            },
            path_length_m,
            video: data
                .entities()
                .iter()
                .any(|e| e.trim_start_matches('/') == entities::CAMERA_VIDEO),
        })
    }
}

fn seconds(ns: i64) -> f64 {
    ns as f64 * 1e-9
}

impl Inspection {
    pub fn of(path: &Path) -> Result<Self, ReadError> {
        let data = RecordingData::read(path)?;
        Ok(Self::from_data(path, &data))
    }

    pub fn from_data(path: &Path, data: &RecordingData) -> Self {
        let about = data.text_document(entities::META_ABOUT);
        let backend = about.as_ref().and_then(|a| {
            a.lines()
                .find_map(|l| l.strip_prefix("backend: ").map(str::to_string))
        });
        let mut parameter_changes = vec![];
        // The joints are recorded every tick; the parameters when they change.
        let joints = data.scalars(super::schema::JOINT_ANGLES, TIMELINE_TIME);
        let ticks = joints.len();
        let tick_numbers = data.scalars(super::schema::JOINT_ANGLES, TIMELINE_TICK);
        let missing_ticks = match (tick_numbers.first(), tick_numbers.last()) {
            (Some((first, _)), Some((last, _))) => {
                (last - first + 1).max(0) as u64 - tick_numbers.len() as u64
            }
            _ => 0,
        };
        let mut duration_s: f64 = joints.last().map_or(0.0, |(t, _)| seconds(*t));
        for key in param_keys() {
            let series = data.scalars(
                &entities::param(entities::TARGET_PARAMS, key),
                TIMELINE_TIME,
            );
            if let Some((t, _)) = series.last() {
                duration_s = duration_s.max(seconds(*t));
            }
            for w in series.windows(2) {
                if (w[1].1 - w[0].1).abs() > 1e-12 {
                    parameter_changes.push(ParamChange {
                        time_s: seconds(w[1].0),
                        key: key.into(),
                        from: w[0].1,
                        to: w[1].1,
                    });
                }
            }
        }
        parameter_changes.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        // The steering the closed loop commanded (while it said it steers), grouped.
        let steers = data.scalars(entities::LOOP_STEERS, TIMELINE_TIME);
        let loop_steered = |t_s: f64| {
            let at = steers.partition_point(|(t, _)| seconds(*t) <= t_s);
            at > 0 && steers[at - 1].1 > 0.5
        };
        let steering_key = crate::model::Param::Steering.key();
        let (by_loop, by_operator): (Vec<ParamChange>, Vec<ParamChange>) = parameter_changes
            .into_iter()
            .partition(|c| c.key == steering_key && loop_steered(c.time_s));
        let parameter_changes = by_operator;
        let loop_steering = (!by_loop.is_empty()).then(|| LoopSteering {
            changes: by_loop.len(),
            from_s: by_loop[0].time_s,
            to_s: by_loop[by_loop.len() - 1].time_s,
            min_deg: by_loop.iter().map(|c| c.to).fold(f64::INFINITY, f64::min),
            max_deg: by_loop
                .iter()
                .map(|c| c.to)
                .fold(f64::NEG_INFINITY, f64::max),
        });
        let events: Vec<(f64, String)> = data
            .text_log(entities::EVENTS, TIMELINE_TIME)
            .into_iter()
            .map(|(t, s)| (seconds(t), s))
            .collect();
        let speed_series = data.scalars(entities::SPEED_M_S, TIMELINE_TIME);
        let xs = data.scalars(entities::CENTRE_X_M, TIMELINE_TIME);
        let ys = data.scalars(entities::CENTRE_Y_M, TIMELINE_TIME);
        let speed = (!speed_series.is_empty()).then(|| {
            let v: Vec<f64> = speed_series.iter().map(|(_, v)| *v).collect();
            let net = match (xs.first(), xs.last(), ys.first(), ys.last()) {
                (Some(x0), Some(x1), Some(y0), Some(y1)) => (x1.1 - x0.1).hypot(y1.1 - y0.1),
                _ => 0.0,
            };
            SpeedStats {
                mean_m_s: v.iter().sum::<f64>() / v.len() as f64,
                min_m_s: v.iter().copied().fold(f64::INFINITY, f64::min),
                max_m_s: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                net_displacement_m: net,
            }
        });
        let dropped_records = data
            .scalars(entities::DROPPED_RECORDS, TIMELINE_TIME)
            .last()
            .map_or(0, |(_, v)| *v as u64);
        Self {
            path: path.display().to_string(),
            about,
            backend,
            duration_s,
            ticks,
            missing_ticks,
            parameter_changes,
            loop_steering,
            events,
            speed,
            dropped_records,
            cut_short: match &data.damage {
                Some(d @ Damage::CutShort { .. }) => Some(d.to_string()),
                _ => None,
            },
            corrupt: match &data.damage {
                Some(d @ Damage::Corrupt { .. }) => Some(d.to_string()),
                _ => None,
            },
            report: data
                .text_documents(super::schema::REPORT, TIMELINE_TIME)
                .pop()
                .map(|(_, text)| text),
            leftovers: {
                let dir = path.parent().unwrap_or(Path::new(""));
                let found = super::output_file::leftovers(dir);
                found
                    .stale
                    .iter()
                    .map(|p| format!("{} (of a run that is gone: removable)", p.display()))
                    .chain(
                        found
                            .in_progress
                            .iter()
                            .map(|p| format!("{} (a compaction in progress)", p.display())),
                    )
                    .collect()
            },
            measured: MeasuredStats::of(data),
        }
    }

    pub fn render(&self) -> String {
        let mut o = String::new();
        let _ = writeln!(o, "recording {}", self.path);
        if let Some(a) = &self.about {
            for l in a.lines() {
                let _ = writeln!(o, "  {l}");
            }
        }
        let _ = writeln!(
            o,
            "  duration {:.2} s, {} ticks, {} missing",
            self.duration_s, self.ticks, self.missing_ticks
        );
        if let Some(t) = &self.cut_short {
            let _ = writeln!(
                o,
                "  CUT SHORT: read up to the last whole message; the file is {t}"
            );
        }
        if let Some(t) = &self.corrupt {
            let _ = writeln!(
                o,
                "  CORRUPTED: read up to the last whole message before the damage; the file is {t}"
            );
        }
        let _ = writeln!(o, "  dropped records: {}", self.dropped_records);
        if let Some(m) = &self.measured {
            let _ = writeln!(
                o,
                "  measured: {} camera frames, the fish found in {} ({:.1} %), over {:.2} s, the \
                 head's path {:.3} m{}",
                m.frames,
                m.found,
                100.0 * m.found as f64 / m.frames.max(1) as f64,
                m.span_s,
                m.path_length_m,
                if m.video {
                    "; the video is in the file"
                } else {
                    ""
                }
            );
        }
        for l in &self.leftovers {
            let _ = writeln!(o, "  LEFTOVER of an interrupted compaction beside it: {l}");
        }
        if let Some(s) = &self.speed {
            let _ = writeln!(
                o,
                "  head speed: mean {:.3} m/s, min {:.3}, max {:.3}; net displacement {:.2} m",
                s.mean_m_s, s.min_m_s, s.max_m_s, s.net_displacement_m
            );
        }
        let _ = writeln!(
            o,
            "\n  parameter changes ({}):",
            self.parameter_changes.len()
        );
        // Four decimals say every step the keys make (0.005 BL, 0.05 Hz).
        let value = |v: f64| {
            let text = format!("{v:.4}");
            let text = text.trim_end_matches('0').trim_end_matches('.');
            if text == "-0" {
                "0".to_string()
            } else {
                text.to_string()
            }
        };
        for c in &self.parameter_changes {
            let _ = writeln!(
                o,
                "    {:9.2} s  {:<18} {} -> {}",
                c.time_s,
                c.key,
                value(c.from),
                value(c.to)
            );
        }
        if let Some(l) = &self.loop_steering {
            let _ = writeln!(
                o,
                "  the closed loop's steering: {} commands from {:.2} to {:.2} s, between {} \
                 and {} deg",
                l.changes,
                l.from_s,
                l.to_s,
                value(l.min_deg),
                value(l.max_deg)
            );
        }
        let _ = writeln!(o, "\n  events ({}):", self.events.len());
        for (t, e) in &self.events {
            let _ = writeln!(o, "    {t:9.2} s  {e}");
        }
        match &self.report {
            Some(r) => {
                let _ = writeln!(o, "\n  closing report:");
                for l in r.lines() {
                    let _ = writeln!(o, "    {l}");
                }
            }
            None => {
                let _ = writeln!(
                    o,
                    "\n  closing report: none in the file (it was cut short, or written by a \
                     robofish that recorded none)"
                );
            }
        }
        o
    }
}
