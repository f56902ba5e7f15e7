//! How well a set of coefficients predicts runs the fit did not see: the steady speed at each
//! TBF, the turning radius at each steering bias, and the position 2, 5 and 10 s after a
//! start the fish was watched in. Each for the fitted coefficients and the original ones.

use super::coefficients::Candidate;
use super::run_data::RunData;
use super::shooting::{
    Start, Swimmer, Window, pose_residuals, start_fit, start_sensitivities, windows,
};
use crate::model::Vec2;

/// The horizons the position error is given at (s).
pub const HORIZONS_S: [f64; 3] = [2.0, 5.0, 10.0];
/// How long the fish is watched before a prediction starts (s): its state then is the one
/// that fits those frames best, as a navigator would estimate it.
pub const WATCHED_S: f64 = 1.0;
/// The first part of a segment is its transient, left out of the steady figures (s, at most
/// half the segment).
pub const SETTLE_S: f64 = 4.0;
/// The shortest steady part a segment's figures are taken over (s).
pub const MIN_STEADY_S: f64 = 2.5;

/// The speed over one straight segment.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SpeedCheck {
    pub run: String,
    pub frequency_hz: f64,
    pub tail_amplitude_bl: f64,
    pub measured_m_s: f64,
    pub fitted_m_s: f64,
    pub original_m_s: f64,
}

/// The radius over one steady turn.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TurnCheck {
    pub run: String,
    pub frequency_hz: f64,
    pub steering_deg: f64,
    pub measured_radius_m: f64,
    pub fitted_radius_m: f64,
    pub original_radius_m: f64,
}

/// The position error `horizon_s` after a watched start.
#[derive(Clone, Debug, serde::Serialize)]
pub struct HorizonCheck {
    pub horizon_s: f64,
    pub starts: usize,
    pub fitted_rms_m: f64,
    pub original_rms_m: f64,
}

#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct HeldOut {
    pub speeds: Vec<SpeedCheck>,
    pub turns: Vec<TurnCheck>,
    pub horizons: Vec<HorizonCheck>,
}

/// A run's segments: ticks over which the TBF, amplitude and steering hold (and the tail
/// beats), as `(first tick, last tick)`.
fn segments(run: &RunData) -> Vec<(usize, usize)> {
    let n = run.tick_time_s.len();
    let key = |i: usize| {
        (
            run.frequency_hz[i],
            run.tail_amplitude_bl.get(i).copied().unwrap_or(1.0),
            run.steering_rad[i],
        )
    };
    let mut out = Vec::new();
    let mut first = 0;
    for i in 1..=n {
        if i == n || key(i) != key(first) {
            let (f, a, _) = key(first);
            if f > 0.0 && a > 0.0 {
                out.push((first, i - 1));
            }
            first = i;
        }
    }
    out
}

/// The frame index at or after `t`.
fn frame_at(run: &RunData, t: f64) -> usize {
    run.measured.partition_point(|p| p.time_s < t)
}

/// The mean head position over one beat of `period_s` from `t`, of `poses` (time, head).
fn beat_mean(poses: &[(f64, Vec2)], t: f64, period_s: f64) -> Option<Vec2> {
    let inside: Vec<Vec2> = poses
        .iter()
        .filter(|(ts, _)| *ts >= t && *ts < t + period_s)
        .map(|(_, p)| *p)
        .collect();
    (inside.len() >= 3).then(|| inside.iter().sum::<Vec2>() / inside.len() as f64)
}

/// The radius of the least-squares circle through `points` (Kasa's fit).
pub fn circle_radius_m(points: &[Vec2]) -> Option<f64> {
    if points.len() < 5 {
        return None;
    }
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atb = nalgebra::Vector3::<f64>::zeros();
    let c = points.iter().sum::<Vec2>() / points.len() as f64;
    for p in points {
        let (x, y) = (p.x - c.x, p.y - c.y);
        let row = nalgebra::Vector3::new(x, y, 1.0);
        ata += row * row.transpose();
        atb += row * -(x * x + y * y);
    }
    let s = ata.try_inverse()? * atb;
    let r2 = 0.25 * (s[0] * s[0] + s[1] * s[1]) - s[2];
    (r2 > 0.0).then(|| r2.sqrt())
}

/// One segment's measured and predicted head paths, `(time, head)`, and where its steady part
/// begins.
struct SegmentPaths {
    frequency_hz: f64,
    tail_amplitude_bl: f64,
    steering_rad: f64,
    steady_from_s: f64,
    end_s: f64,
    measured: Vec<(f64, Vec2)>,
    predicted: [Vec<(f64, Vec2)>; 2],
}

fn segment_paths(
    swimmer: &Swimmer,
    candidates: [&Candidate; 2],
    run: &RunData,
    (a, b): (usize, usize),
) -> Option<SegmentPaths> {
    let (t0, t1) = (run.tick_time_s[a], run.tick_time_s[b]);
    let settle = SETTLE_S.min(0.5 * (t1 - t0));
    if t1 - t0 - settle < MIN_STEADY_S {
        return None;
    }
    // Swum from the segment's start, through its transient, as the fish was.
    let first = (frame_at(run, t0)..run.measured.len()).find(|&i| start_fit(run, i).is_some())?;
    let last = frame_at(run, t1).min(run.measured.len()).checked_sub(1)?;
    if last <= first + 10 {
        return None;
    }
    let start: Start = start_fit(run, first)?;
    let window = Window {
        run: 0,
        first,
        last,
        start,
    };
    let frames = &run.measured[first + 1..=last];
    let mut predicted: [Vec<(f64, Vec2)>; 2] = [Vec::new(), Vec::new()];
    for (k, c) in candidates.iter().enumerate() {
        let poses = swimmer.swim(c, run, &window)?;
        predicted[k] = frames
            .iter()
            .map(|p| p.time_s)
            .zip(poses.iter().map(|p| p.0))
            .collect();
    }
    Some(SegmentPaths {
        frequency_hz: run.frequency_hz[a],
        tail_amplitude_bl: run.tail_amplitude_bl.get(a).copied().unwrap_or(0.0),
        steering_rad: run.steering_rad[a],
        steady_from_s: t0 + settle,
        end_s: run.measured[last].time_s,
        measured: frames.iter().map(|p| (p.time_s, p.head_m)).collect(),
        predicted,
    })
}

/// The speed of `path` over `[from, to]`, between its beat-averaged positions at the ends.
fn speed_m_s(path: &[(f64, Vec2)], from: f64, to: f64, period_s: f64) -> Option<f64> {
    let a = beat_mean(path, from, period_s)?;
    let b = beat_mean(path, to - period_s, period_s)?;
    let span = to - period_s - from;
    (span > 0.0).then(|| (b - a).norm() / span)
}

/// The held-out figures of `fitted` and `original` on `runs`.
pub fn evaluate(fitted: &Candidate, original: &Candidate, runs: &[RunData]) -> HeldOut {
    let Ok(swimmer) = Swimmer::new(original, runs) else {
        return HeldOut::default();
    };
    let mut out = HeldOut::default();
    for run in runs {
        for seg in segments(run) {
            let Some(p) = segment_paths(&swimmer, [fitted, original], run, seg) else {
                continue;
            };
            let period = 1.0 / p.frequency_hz;
            if p.steering_rad == 0.0 {
                let speed =
                    |path: &[(f64, Vec2)]| speed_m_s(path, p.steady_from_s, p.end_s, period);
                if let (Some(m), Some(f), Some(o)) = (
                    speed(&p.measured),
                    speed(&p.predicted[0]),
                    speed(&p.predicted[1]),
                ) {
                    out.speeds.push(SpeedCheck {
                        run: run.name.clone(),
                        frequency_hz: p.frequency_hz,
                        tail_amplitude_bl: p.tail_amplitude_bl,
                        measured_m_s: m,
                        fitted_m_s: f,
                        original_m_s: o,
                    });
                }
            } else {
                let radius = |path: &[(f64, Vec2)]| {
                    let points: Vec<Vec2> = path
                        .iter()
                        .filter(|(t, _)| *t >= p.steady_from_s)
                        .map(|(_, x)| *x)
                        .collect();
                    circle_radius_m(&points)
                };
                if let (Some(m), Some(f), Some(o)) = (
                    radius(&p.measured),
                    radius(&p.predicted[0]),
                    radius(&p.predicted[1]),
                ) {
                    out.turns.push(TurnCheck {
                        run: run.name.clone(),
                        frequency_hz: p.frequency_hz,
                        steering_deg: p.steering_rad.to_degrees(),
                        measured_radius_m: m,
                        fitted_radius_m: f,
                        original_radius_m: o,
                    });
                }
            }
        }
    }
    for horizon_s in HORIZONS_S {
        let ws = windows(runs, WATCHED_S + horizon_s);
        let errors: Vec<[f64; 2]> = ws
            .iter()
            .filter_map(|w| {
                let run = &runs[w.run];
                Some([
                    prediction_error_m(&swimmer, fitted, run, w)?,
                    prediction_error_m(&swimmer, original, run, w)?,
                ])
            })
            .collect();
        if errors.is_empty() {
            continue;
        }
        let n = errors.len() as f64;
        out.horizons.push(HorizonCheck {
            horizon_s,
            starts: errors.len(),
            fitted_rms_m: (errors.iter().map(|e| e[0] * e[0]).sum::<f64>() / n).sqrt(),
            original_rms_m: (errors.iter().map(|e| e[1] * e[1]).sum::<f64>() / n).sqrt(),
        });
    }
    out
}

/// The head's distance from where it was measured at the end of `w`, predicted by
/// `candidate` from the state that best fits the window's first [`WATCHED_S`] (one
/// Gauss-Newton step on the start's position, heading and their rates).
fn prediction_error_m(
    swimmer: &Swimmer,
    candidate: &Candidate,
    run: &RunData,
    w: &Window,
) -> Option<f64> {
    let frames = &run.measured[w.first + 1..=w.last];
    let r0 = pose_residuals(&swimmer.swim(candidate, run, w)?, frames);
    let s = start_sensitivities(swimmer, candidate, run, w, None, &r0);
    let watched_end = run.measured[w.first].time_s + WATCHED_S;
    let rows: Vec<usize> = (0..frames.len())
        .filter(|&k| frames[k].time_s <= watched_end)
        .flat_map(|k| [3 * k, 3 * k + 1, 3 * k + 2])
        .collect();
    if rows.len() < 12 {
        return None;
    }
    let a = s.select_rows(&rows);
    let b = nalgebra::DVector::from_iterator(rows.len(), rows.iter().map(|&i| -r0[i]));
    let d = a.svd(true, true).solve(&b, 1e-12).ok()?;
    let better = Window {
        start: w.start.moved(d.as_slice()),
        ..*w
    };
    let end = swimmer.swim(candidate, run, &better)?.last()?.0;
    Some((end - run.measured[w.last].head_m).norm())
}
