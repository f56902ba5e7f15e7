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

    /// The joint command at `t` (s) and its rate: [`Self::command_curve_at`] without the
    /// acceleration.
    pub fn command_at(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let (q, rate, _) = self.command_curve_at(t);
        (q, rate)
    }

    /// The command stream over a step of `h_s` from `t0_s`, as the quadratic in the time since
    /// `t0_s` that passes through [`Self::command_curve_at`] at the step's start, middle and end
    /// (RK4's stage times): its value at the start, rate and acceleration. The curve's own
    /// second derivative jumps at every tick; the quadratic through its values does not need it.
    pub fn command_over_step(&self, t0_s: f64, h_s: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let q0 = self.command_curve_at(t0_s).0;
        let qm = self.command_curve_at(t0_s + 0.5 * h_s).0;
        let q1 = self.command_curve_at(t0_s + h_s).0;
        let h = h_s.max(1e-9);
        (
            q0,
            [0, 1].map(|j| (4.0 * qm[j] - 3.0 * q0[j] - q1[j]) / h),
            [0, 1].map(|j| 4.0 * (q1[j] - 2.0 * qm[j] + q0[j]) / (h * h)),
        )
    }

    /// The joint command stream at `t` (s), its rate and acceleration: a cubic Hermite curve
    /// through the recorded ticks, each tick's slope that of the quartic through it and two
    /// ticks either side ([`tick_slope`]); held at the ends, never extrapolated. A sinusoid's
    /// ticks at 50 Hz come back within 0.01 % of its amplitude and 0.05 % of its rate at 2.4
    /// Hz. Straight lines between them lose 0.8 % of the amplitude, which a fit would read as
    /// a weaker fish; the central difference's slopes (Catmull-Rom) make the rate 1.5 % slow
    /// at the ticks, which the servo's demand (docs/model.md, section 3) turns into a joint
    /// that lags by more than the fish's own servo, a bias of about 1 % in the water's
    /// coefficients of a fit.
    pub fn command_curve_at(&self, t: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let times = &self.tick_time_s;
        let q = &self.joint_command_rad;
        let n = times.len().min(q.len());
        if n < 2 || t.is_nan() || t <= times[0] {
            return (q.first().copied().unwrap_or([0.0; 2]), [0.0; 2], [0.0; 2]);
        }
        let i = times[..n].partition_point(|ts| *ts <= t);
        if i >= n {
            return (q[n - 1], [0.0; 2], [0.0; 2]);
        }
        let (t0, t1) = (times[i - 1], times[i]);
        let h = (t1 - t0).max(1e-9);
        let slope = |k: usize| tick_slope(&times[..n], &q[..n], k);
        let (m0, m1) = (slope(i - 1), slope(i));
        let u = (t - t0) / h;
        let (u2, u3) = (u * u, u * u * u);
        let mut value = [0.0; 2];
        let mut rate = [0.0; 2];
        let mut acceleration = [0.0; 2];
        for j in 0..2 {
            let (p0, p1) = (q[i - 1][j], q[i][j]);
            let (d0, d1) = (m0[j] * h, m1[j] * h);
            value[j] = (2.0 * u3 - 3.0 * u2 + 1.0) * p0
                + (u3 - 2.0 * u2 + u) * d0
                + (-2.0 * u3 + 3.0 * u2) * p1
                + (u3 - u2) * d1;
            rate[j] = ((6.0 * u2 - 6.0 * u) * p0
                + (3.0 * u2 - 4.0 * u + 1.0) * d0
                + (-6.0 * u2 + 6.0 * u) * p1
                + (3.0 * u2 - 2.0 * u) * d1)
                / h;
            acceleration[j] = ((12.0 * u - 6.0) * p0
                + (6.0 * u - 4.0) * d0
                + (-12.0 * u + 6.0) * p1
                + (6.0 * u - 2.0) * d1)
                / (h * h);
        }
        (value, rate, acceleration)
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

    /// The stamp the camera's delay is given at: the middle of the measured frames, where the
    /// delay and the drift that grows it either way are least tied to one another.
    pub fn clock_reference_s(&self) -> f64 {
        match (self.measured.first(), self.measured.last()) {
            (Some(a), Some(b)) => 0.5 * (a.time_s + b.time_s),
            _ => 0.0,
        }
    }
}

/// The command stream's slope at tick `k` (rad/s): the derivative there of the polynomial
/// through the ticks as far either side as both sides have, up to two (a quartic, error of
/// order `(omega h)^4`; three ticks, the central difference, `(omega h)^2 / 6`: 1 % at 2 Hz
/// and 50 Hz), one-sided at the stream's ends. The ticks' times need not be even.
fn tick_slope(times: &[f64], q: &[[f64; 2]], k: usize) -> [f64; 2] {
    let n = times.len();
    if n < 2 {
        return [0.0; 2];
    }
    let reach = k.min(n - 1 - k).min(2);
    // At most five nodes, on the stack: this runs twice for every command looked up.
    let mut held = [0usize; 5];
    let count = match reach {
        // An end: the line to its one neighbour.
        0 => {
            held[..2].copy_from_slice(&if k == 0 { [0, 1] } else { [n - 2, n - 1] });
            2
        }
        r => {
            for (slot, i) in held.iter_mut().zip(k - r..=k + r) {
                *slot = i;
            }
            2 * r + 1
        }
    };
    let nodes = &held[..count];
    // The derivative at node k of each Lagrange basis polynomial of the nodes.
    let x = times[k];
    let mut out = [0.0; 2];
    for &i in nodes {
        let weight = if i == k {
            nodes
                .iter()
                .filter(|&&m| m != k)
                .map(|&m| 1.0 / gap(x - times[m]))
                .sum::<f64>()
        } else {
            nodes
                .iter()
                .filter(|&&m| m != i && m != k)
                .fold(1.0 / gap(times[i] - x), |w, &m| {
                    w * (x - times[m]) / gap(times[i] - times[m])
                })
        };
        for j in 0..2 {
            out[j] += weight * q[i][j];
        }
    }
    out
}

/// `d`, kept away from zero with its sign (two ticks logged at one time).
fn gap(d: f64) -> f64 {
    if d.abs() < 1e-9 {
        1e-9f64.copysign(d)
    } else {
        d
    }
}

/// Unwraps `heading` in place so that no step between samples exceeds half a turn.
pub fn unwrap_headings(samples: &mut [PoseSample]) {
    for i in 1..samples.len() {
        samples[i].heading_rad =
            crate::model::angle::unwrap_near(samples[i].heading_rad, samples[i - 1].heading_rad);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A run whose joint commands are `a sin(2 pi f t)` and `2a sin(...)`, logged at 50 Hz.
    fn sinusoid_run(f_hz: f64, a_rad: f64) -> RunData {
        let tick_time_s: Vec<f64> = (0..500).map(|k| k as f64 * 0.02).collect();
        let joint_command_rad = tick_time_s
            .iter()
            .map(|t| {
                let s = (std::f64::consts::TAU * f_hz * t).sin();
                [a_rad * s, 2.0 * a_rad * s]
            })
            .collect();
        RunData {
            name: "sine".into(),
            path: None,
            fish_file: None,
            fish: crate::config::FishFile::prototype().fish,
            tick_time_s,
            joint_command_rad,
            frequency_hz: vec![f_hz; 500],
            steering_rad: vec![0.0; 500],
            tail_amplitude_bl: vec![0.1; 500],
            measured: vec![],
        }
    }

    #[test]
    fn the_command_stream_between_ticks_keeps_a_beats_amplitude_and_its_derivatives() {
        let (f, a) = (2.4, 0.3);
        let run = sinusoid_run(f, a);
        let w = std::f64::consts::TAU * f;
        let mut worst = [0.0f64; 2];
        let mut t = 1.0;
        while t < 9.0 {
            let (q, v, _) = run.command_curve_at(t);
            let phase = w * t;
            worst[0] = worst[0].max((q[0] - a * phase.sin()).abs() / a);
            worst[1] = worst[1].max((v[0] - a * w * phase.cos()).abs() / (a * w));
            assert!((q[1] - 2.0 * q[0]).abs() < 1e-12);
            // A 10 ms step's quadratic passes through the curve at the step's stage times.
            let h = 0.01;
            let (q0, r, acc) = run.command_over_step(t, h);
            for e in [0.0, 0.5 * h, h] {
                let on_curve = run.command_curve_at(t + e).0[0];
                let quadratic = q0[0] + e * (r[0] + 0.5 * e * acc[0]);
                assert!((quadratic - on_curve).abs() < 1e-12, "{t} + {e}");
            }
            t += 0.0013;
        }
        // Straight lines between the ticks would be 1.1 % off at worst here, and the central
        // difference's slopes 1.5 % slow at the ticks.
        assert!(worst[0] < 1e-4, "value {worst:?}");
        assert!(worst[1] < 5e-4, "rate {worst:?}");
        // Held at the ends, never extrapolated.
        assert_eq!(run.command_curve_at(-5.0).0, run.joint_command_rad[0]);
        assert_eq!(run.command_curve_at(1e6).0, run.joint_command_rad[499]);
        assert_eq!(run.command_curve_at(1e6).1, [0.0; 2]);
        assert_eq!(run.command_curve_at(f64::NAN).1, [0.0; 2]);
    }
}
