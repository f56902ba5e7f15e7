//! Putting a track on a run's timeline. The video's clock and the command log's are different
//! clocks: they start at different moments and run at slightly different rates. The mapping
//! `t_run = offset + (1 + drift) * t_video` is found from the data, not assumed:
//!
//! 1. **Coarse**: the measured tail angle in the head's frame (the last midline segment's
//!    direction against the first's) and the run's tail angle (joint 1 plus joint 2, as the
//!    servo law follows the command) are resampled on one 50 Hz grid and cross-correlated at
//!    every lag that leaves enough overlap. The best lag must fit clearly better than any lag
//!    outside its own lobe: a run of one steady gait is periodic, and its offsets one tail beat
//!    apart fit about equally; that is reported as ambiguous instead of guessed.
//! 2. **Fine**: offset, drift, gain and bias fitted by Gauss-Newton to the measured angles, the
//!    run's angle interpolated by a cubic (Catmull-Rom) between its ticks. Sub-frame offsets
//!    come from here.
//! 3. **Uncertainty**: the fit's covariance scaled by the residual variance and inflated by
//!    the residuals' correlation from frame to frame (`(1 + rho) / (1 - rho)`, the effective
//!    number of independent frames), since tracking errors and unmodelled lag are not white.
//!
//! Pure: plain numbers in and out.

use super::Track;
use crate::model::angle::{unwrap_near, wrap_angle};
use nalgebra::{Matrix4, Vector4};

/// The run's side: its ticks' times (s), the tail angle the servos were driven to (rad, joint 1
/// plus joint 2) and the steering command (rad), sampled together; and the time constant of
/// the servo that drove them (the run's fish file), when known.
#[derive(Clone, Debug, Default)]
pub struct RunSignals {
    pub time_s: Vec<f64>,
    pub tail_angle_rad: Vec<f64>,
    pub steering_rad: Vec<f64>,
    pub servo_time_constant_s: Option<f64>,
}

/// How the search is bounded and judged.
#[derive(Clone, Copy, Debug)]
pub struct AlignOptions {
    /// The weakest correlation accepted at the best lag.
    pub min_correlation: f64,
    /// How much worse than the best the best lag outside its lobe must fit: the ratio of their
    /// misfits `(1 - r)`.
    pub min_misfit_ratio: f64,
    /// The least overlap of the track with the run, seconds.
    pub min_overlap_s: f64,
}

impl Default for AlignOptions {
    fn default() -> Self {
        Self {
            min_correlation: 0.6,
            min_misfit_ratio: 3.0,
            min_overlap_s: 5.0,
        }
    }
}

/// The mapping found, with what it rests on.
#[derive(Clone, Debug, PartialEq)]
pub struct Alignment {
    /// `t_run` at `t_video = 0` (s).
    pub offset_s: f64,
    /// Its standard error (s).
    pub offset_sigma_s: f64,
    /// The video clock's rate error, parts per million (`t_run = offset + (1 + drift) t_video`).
    pub drift_ppm: f64,
    pub drift_sigma_ppm: f64,
    /// The correlation of the measured and the run's tail angle at the coarse lag.
    pub correlation: f64,
    /// The best correlation outside the best lag's lobe, and its offset (s).
    pub runner_up: Option<(f64, f64)>,
    /// The measured angle over the run's, fitted (1 when the track sees the joints as the servo
    /// law drives them; less when the body bends less than commanded).
    pub gain: f64,
    /// RMS of the fine fit's residuals (rad).
    pub residual_rms_rad: f64,
    /// Frames used by the fine fit.
    pub frames_used: usize,
    /// The correlation of the measured heading rate with the run's steering command at the
    /// offset found (both averaged over a second), when the steering changed during the run.
    pub steering_correlation: Option<f64>,
    /// How far off the offset found would be (s, found minus true) if the fish's servo lagged
    /// [`SERVO_LAG_ALLOWED`]`.0` and `.1` times the run's file's: a servo that lags more delays
    /// the tail angle as a later clock would, and `offset_sigma_s` covers it.
    pub servo_lag_shift_s: Option<(f64, f64)>,
    /// The run's own (its fish file's) servo time constant (s).
    pub file_servo_lag_s: Option<f64>,
    /// The offset's standard error from the fit alone (s), before the servo's allowance.
    pub fit_sigma_s: f64,
    /// Misfit of the worst two-second blocks at the best offset and at the runner-up's
    /// (`1 - r`, the mean of the worst three): a wrong offset fits the run's changes (its start
    /// from rest, its steps in TBF) badly, however well it fits its steady beats.
    pub worst_blocks_misfit: Option<(f64, f64)>,
}

impl Alignment {
    /// A fixed offset, set by hand: no drift, nothing measured.
    pub fn by_hand(offset_s: f64) -> Self {
        Self {
            offset_s,
            offset_sigma_s: 0.0,
            drift_ppm: 0.0,
            drift_sigma_ppm: 0.0,
            correlation: f64::NAN,
            runner_up: None,
            gain: f64::NAN,
            residual_rms_rad: f64::NAN,
            frames_used: 0,
            steering_correlation: None,
            servo_lag_shift_s: None,
            file_servo_lag_s: None,
            fit_sigma_s: 0.0,
            worst_blocks_misfit: None,
        }
    }

    /// A video time on the run's timeline.
    pub fn run_time_s(&self, video_time_s: f64) -> f64 {
        self.offset_s + (1.0 + self.drift_ppm * 1e-6) * video_time_s
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum AlignError {
    #[error("{0}")]
    NotEnough(String),
    #[error(
        "the best correlation of the measured tail angle with the run's is {correlation:.2} \
         (at an offset of {offset_s:.3} s), under the {min:.2} accepted: the track and the run \
         may not be of the same swim, or the points are not along the midline head first; give \
         the offset by hand with --offset SECONDS"
    )]
    Weak {
        correlation: f64,
        offset_s: f64,
        min: f64,
    },
    #[error(
        "the measured tail angle correlates best with the run's negated ({correlation:.2} at \
         {offset_s:.3} s): the track is mirrored (an image's y axis not flipped, or the points \
         tail first)"
    )]
    Mirrored { correlation: f64, offset_s: f64 },
    #[error(
        "ambiguous: offsets of {best_s:.3} s (r = {best_r:.4}) and {other_s:.3} s (r = \
         {other_r:.4}) fit about as well. The run's gait was too steady over the track to tell \
         its tail beats apart; film a run whose frequency or amplitude changes (or its start \
         from rest), or give the offset with --offset SECONDS"
    )]
    Ambiguous {
        best_s: f64,
        best_r: f64,
        other_s: f64,
        other_r: f64,
    },
}

/// The angle of the midline's last segment against its first (rad, counter-clockwise
/// positive, as joint 1 plus joint 2), per frame with both segments tracked.
pub fn measured_tail_angle(track: &Track) -> Vec<(f64, f64)> {
    let n = track.point_names.len();
    if n < 3 {
        return vec![];
    }
    let mut out: Vec<(f64, f64)> = vec![];
    for f in &track.frames {
        let p = &f.points_m;
        let (Some(a), Some(b), Some(c), Some(d)) = (p[0], p[1], p[n - 2], p[n - 1]) else {
            continue;
        };
        let head = (a[1] - b[1]).atan2(a[0] - b[0]);
        let tail = (c[1] - d[1]).atan2(c[0] - d[0]);
        let angle = wrap_angle(tail - head);
        out.push((f.time_s, angle));
    }
    out
}

/// The head segment's heading per frame (rad, unwrapped across frames).
pub fn measured_heading(track: &Track) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = vec![];
    for f in &track.frames {
        let (Some(a), Some(b)) = (f.points_m[0], f.points_m.get(1).copied().flatten()) else {
            continue;
        };
        let h = (a[1] - b[1]).atan2(a[0] - b[0]);
        let h = match out.last() {
            Some(&(_, last)) => unwrap_near(h, last),
            None => h,
        };
        out.push((f.time_s, h));
    }
    out
}

/// The grid the coarse search works on (s): the run's tick at 50 Hz.
const GRID_S: f64 = 0.02;
/// Gaps in the track longer than this are not bridged on the grid.
const MAX_BRIDGE_S: f64 = 0.2;

/// `samples` (in time order) on a grid from `t0` with step `dt`, linear between samples less
/// than [`MAX_BRIDGE_S`] apart, `NaN` elsewhere. A grid time within a nanosecond of the last
/// sample is that sample: `t0 + i dt` lands a rounding error past a run's last tick, which a
/// track filmed to the run's end reaches.
fn on_grid(samples: &[(f64, f64)], t0: f64, dt: f64, len: usize) -> Vec<f64> {
    let mut out = vec![f64::NAN; len];
    let mut j = 0;
    let last_s = samples.last().map_or(f64::NAN, |s| s.0);
    for (i, v) in out.iter_mut().enumerate() {
        let t = t0 + i as f64 * dt;
        let t = if (t - last_s).abs() < 1e-9 { last_s } else { t };
        while j + 1 < samples.len() && samples[j + 1].0 < t {
            j += 1;
        }
        if j + 1 >= samples.len() {
            break;
        }
        let (ta, a) = samples[j];
        let (tb, b) = samples[j + 1];
        if ta <= t && t <= tb && tb - ta <= MAX_BRIDGE_S {
            *v = a + (b - a) * (t - ta) / (tb - ta);
        }
    }
    out
}

/// Pearson's correlation of `x[i]` with `y[i + lag]` over the indices where both are known,
/// and how many those are.
fn correlation_at(x: &[f64], y: &[f64], lag: isize) -> (f64, usize) {
    let (mut n, mut sx, mut sy, mut sxx, mut syy, mut sxy) = (0usize, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (i, &a) in x.iter().enumerate() {
        let j = i as isize + lag;
        if j < 0 || j as usize >= y.len() {
            continue;
        }
        let b = y[j as usize];
        if a.is_nan() || b.is_nan() {
            continue;
        }
        n += 1;
        sx += a;
        sy += b;
        sxx += a * a;
        syy += b * b;
        sxy += a * b;
    }
    if n < 3 {
        return (f64::NAN, n);
    }
    let nf = n as f64;
    let vx = sxx - sx * sx / nf;
    let vy = syy - sy * sy / nf;
    if vx <= 0.0 || vy <= 0.0 {
        return (f64::NAN, n);
    }
    ((sxy - sx * sy / nf) / (vx * vy).sqrt(), n)
}

/// The run's signal and its time derivative at `t`, by Catmull-Rom between its samples
/// (uniformly spaced at `dt` from `t0`); `None` outside them, at a time that is not a number,
/// and where any of the four samples is unknown (a gap in the run's log, or its end).
fn interpolate(values: &[f64], t0: f64, dt: f64, t: f64) -> Option<(f64, f64)> {
    let u = (t - t0) / dt;
    if !u.is_finite() {
        return None;
    }
    let i = u.floor();
    if i < 1.0 || i + 2.0 >= values.len() as f64 {
        return None;
    }
    let i = i as usize;
    let s = u - i as f64;
    let (p0, p1, p2, p3) = (values[i - 1], values[i], values[i + 1], values[i + 2]);
    if !(p0.is_finite() && p1.is_finite() && p2.is_finite() && p3.is_finite()) {
        return None;
    }
    let a = -0.5 * p0 + 1.5 * p1 - 1.5 * p2 + 0.5 * p3;
    let b = p0 - 2.5 * p1 + 2.0 * p2 - 0.5 * p3;
    let c = -0.5 * p0 + 0.5 * p2;
    let value = ((a * s + b) * s + c) * s + p1;
    let slope = ((3.0 * a * s + 2.0 * b) * s + c) / dt;
    Some((value, slope))
}

/// A moving average over `half` samples each side, of the known values.
fn smooth(x: &[f64], half: usize) -> Vec<f64> {
    (0..x.len())
        .map(|i| {
            let lo = i.saturating_sub(half);
            let hi = (i + half + 1).min(x.len());
            let known: Vec<f64> = x[lo..hi].iter().copied().filter(|v| !v.is_nan()).collect();
            if known.len() * 2 < hi - lo {
                f64::NAN
            } else {
                known.iter().sum::<f64>() / known.len() as f64
            }
        })
        .collect()
}

/// The run's signals on the uniform grid of its ticks (they are logged every tick; a missing
/// tick is bridged linearly).
fn run_on_grid(run: &RunSignals) -> Option<(f64, Vec<f64>, Vec<f64>)> {
    let t0 = *run.time_s.first()?;
    let t1 = *run.time_s.last()?;
    let len = ((t1 - t0) / GRID_S).floor() as usize + 1;
    let pairs = |v: &[f64]| -> Vec<(f64, f64)> {
        run.time_s.iter().copied().zip(v.iter().copied()).collect()
    };
    let tail = on_grid(&pairs(&run.tail_angle_rad), t0, GRID_S, len);
    let steering = on_grid(&pairs(&run.steering_rad), t0, GRID_S, len);
    Some((t0, tail, steering))
}

/// Finds the mapping from the track's times to the run's.
pub fn align(
    run: &RunSignals,
    track: &Track,
    options: &AlignOptions,
) -> Result<Alignment, AlignError> {
    let measured = measured_tail_angle(track);
    if measured.len() < 30 {
        return Err(AlignError::NotEnough(format!(
            "{} frames with the first two and the last two points tracked: the tail angle \
             needs at least 30",
            measured.len()
        )));
    }
    if run.time_s.len() < 50 || run.tail_angle_rad.len() != run.time_s.len() {
        return Err(AlignError::NotEnough(format!(
            "the run logs {} ticks of joint angles: at least 50 are needed",
            run.time_s.len()
        )));
    }
    let (run_t0, run_tail, run_steering) =
        run_on_grid(run).ok_or_else(|| AlignError::NotEnough("the run is empty".into()))?;
    let m_t0 = measured[0].0;
    let m_t1 = measured[measured.len() - 1].0;
    let m_len = ((m_t1 - m_t0) / GRID_S).floor() as usize + 1;
    let m_grid = on_grid(&measured, m_t0, GRID_S, m_len);
    // Every lag that leaves the overlap: run index = measured index + lag.
    let min_overlap = (options.min_overlap_s.min(0.8 * (m_t1 - m_t0)) / GRID_S) as usize;
    let min_overlap = min_overlap.max(30);
    let lo = -(m_len as isize) + min_overlap as isize;
    let hi = run_tail.len() as isize - min_overlap as isize;
    if hi <= lo {
        return Err(AlignError::NotEnough(format!(
            "the run ({:.1} s) and the track ({:.1} s) cannot overlap by {:.1} s",
            run_tail.len() as f64 * GRID_S,
            m_t1 - m_t0,
            min_overlap as f64 * GRID_S
        )));
    }
    let lags: Vec<isize> = (lo..=hi).collect();
    let (scores, overlaps): (Vec<f64>, Vec<usize>) = {
        use rayon::prelude::*;
        lags.par_iter()
            .map(|&lag| {
                let (r, n) = correlation_at(&m_grid, &run_tail, lag);
                (if n >= min_overlap { r } else { f64::NAN }, n)
            })
            .unzip()
    };
    let lag_offset_s = |k: usize| run_t0 + lags[k] as f64 * GRID_S - m_t0;
    let best_by = |sign: f64| {
        scores
            .iter()
            .enumerate()
            .filter(|(_, r)| !r.is_nan())
            .max_by(|a, b| (sign * a.1).total_cmp(&(sign * b.1)))
            .map(|(k, r)| (k, *r))
    };
    let Some((best, best_r)) = best_by(1.0) else {
        return Err(AlignError::NotEnough(
            "the measured tail angle or the run's does not vary".into(),
        ));
    };
    if let Some((k, r)) = best_by(-1.0)
        && -r > best_r.max(options.min_correlation)
    {
        return Err(AlignError::Mirrored {
            correlation: r,
            offset_s: lag_offset_s(k),
        });
    }
    if best_r < options.min_correlation {
        return Err(AlignError::Weak {
            correlation: best_r,
            offset_s: lag_offset_s(best),
            min: options.min_correlation,
        });
    }
    // The peaks of the lobes (the lags around each peak while the correlation stays
    // positive), the best first. A run that beats steadily has a peak every beat, all alike;
    // the run's changes (its start from rest, its steps in TBF, its turns) tell the right one
    // from the others, but they are a small part of a long run's correlation. So the peaks
    // that fit about as well overall are told apart by their worst two-second blocks.
    let peaks = lobe_peaks(&scores);
    // An offset that leaves much of the track beside the run explains fewer of its frames
    // than one that covers it, however well it fits those: only the peaks of about the most
    // overlap compete.
    let close: Vec<(usize, f64)> = peaks
        .iter()
        .copied()
        .filter(|&(_, r)| (1.0 - r) < options.min_misfit_ratio * (1.0 - best_r))
        .collect();
    let most_overlap = close.iter().map(|&(k, _)| overlaps[k]).max().unwrap_or(0);
    let close: Vec<(usize, f64)> = close
        .into_iter()
        .filter(|&(k, _)| overlaps[k] as f64 >= MIN_OVERLAP_SHARE * most_overlap as f64)
        .take(MAX_CLOSE_PEAKS)
        .collect();
    let (best, best_r, runner_up, worst_blocks_misfit) = if close.len() > 1 {
        let mut judged: Vec<(usize, f64, f64)> = close
            .iter()
            .map(|&(k, r)| (k, r, worst_blocks(&m_grid, &run_tail, lags[k])))
            .collect();
        judged.sort_by(|a, b| a.2.total_cmp(&b.2));
        let (k, r, w) = judged[0];
        let (ko, ro, wo) = judged[1];
        // Not clearly worse (a NaN, no block to judge, is not clearly worse either).
        let clearly_worse = wo >= options.min_misfit_ratio * w.max(MIN_BLOCK_MISFIT);
        if !clearly_worse {
            return Err(AlignError::Ambiguous {
                best_s: lag_offset_s(k),
                best_r: r,
                other_s: lag_offset_s(ko),
                other_r: ro,
            });
        }
        (k, r, Some((ro, lag_offset_s(ko))), Some((w, wo)))
    } else {
        let (best, best_r) = close.first().copied().unwrap_or((best, best_r));
        let runner_up = peaks
            .iter()
            .find(|&&(k, _)| k != best)
            .map(|&(k, r)| (r, lag_offset_s(k)));
        (best, best_r, runner_up, None)
    };
    let fine = refine_allowing_lag(
        &measured,
        &run_tail,
        run_t0,
        lag_offset_s(best),
        run.servo_time_constant_s,
    )?;
    let steering_correlation = steering_check(track, &run_steering, run_t0, &fine);
    Ok(Alignment {
        correlation: best_r,
        runner_up,
        steering_correlation,
        worst_blocks_misfit,
        ..fine
    })
}

/// The least overlap, as a share of the most among the peaks of about equal fit, of a peak that
/// competes with them.
const MIN_OVERLAP_SHARE: f64 = 0.9;
/// The most peaks of about equal overall fit judged by their worst blocks.
const MAX_CLOSE_PEAKS: usize = 12;
/// A block's length on the grid (2 s), and the fewest known pairs it is judged on.
const BLOCK_SAMPLES: usize = 100;
const BLOCK_MIN_KNOWN: usize = 50;
/// How many of the worst blocks are averaged.
const WORST_BLOCKS: usize = 3;
/// The least misfit a block is credited with (noise-free tracks fit to 1e-6 and less).
const MIN_BLOCK_MISFIT: f64 = 1e-3;

/// Each lobe's peak `(index, r)`, the best first: a lobe is a run of lags whose correlation
/// stays positive.
fn lobe_peaks(scores: &[f64]) -> Vec<(usize, f64)> {
    let mut peaks = vec![];
    let mut current: Option<(usize, f64)> = None;
    for (k, &r) in scores.iter().enumerate() {
        if r > 0.0 {
            if current.is_none_or(|(_, best)| r > best) {
                current = Some((k, r));
            }
        } else if let Some(p) = current.take() {
            peaks.push(p);
        }
    }
    peaks.extend(current);
    peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
    peaks
}

/// The mean misfit of the worst [`WORST_BLOCKS`] two-second blocks of `measured[i]` against
/// `run[i + lag]`: each block's mean squared residual from the line `g run + b` fitted over
/// the whole overlap, over the measured angle's variance there. Unlike a block's correlation,
/// it sees amplitude: the measured tail still or starting from rest against the run's full
/// beat misfits however well the two are in phase.
fn worst_blocks(measured: &[f64], run: &[f64], lag: isize) -> f64 {
    let pair = |i: usize| -> Option<(f64, f64)> {
        let j = i as isize + lag;
        let b = *run.get(usize::try_from(j).ok()?)?;
        let a = measured[i];
        (a.is_finite() && b.is_finite()).then_some((a, b))
    };
    let all: Vec<(f64, f64)> = (0..measured.len()).filter_map(pair).collect();
    if all.len() < BLOCK_MIN_KNOWN {
        return f64::NAN;
    }
    let n = all.len() as f64;
    let (ma, mb) = (
        all.iter().map(|p| p.0).sum::<f64>() / n,
        all.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sab: f64 = all.iter().map(|p| (p.0 - ma) * (p.1 - mb)).sum();
    let sbb: f64 = all.iter().map(|p| (p.1 - mb).powi(2)).sum();
    let saa: f64 = all.iter().map(|p| (p.0 - ma).powi(2)).sum();
    if sbb <= 0.0 || saa <= 0.0 {
        return f64::NAN;
    }
    let g = sab / sbb;
    let b = ma - g * mb;
    let variance = saa / n;
    let mut misfits = vec![];
    for block in (0..measured.len()).step_by(BLOCK_SAMPLES) {
        let residuals: Vec<f64> = (block..(block + BLOCK_SAMPLES).min(measured.len()))
            .filter_map(pair)
            .map(|(m, r)| m - (g * r + b))
            .collect();
        if residuals.len() < BLOCK_MIN_KNOWN {
            continue;
        }
        let mean_square = residuals.iter().map(|e| e * e).sum::<f64>() / residuals.len() as f64;
        misfits.push((mean_square / variance).max(MIN_BLOCK_MISFIT));
    }
    if misfits.is_empty() {
        return f64::NAN;
    }
    misfits.sort_by(|a, b| b.total_cmp(a));
    let worst = &misfits[..misfits.len().min(WORST_BLOCKS)];
    worst.iter().sum::<f64>() / worst.len() as f64
}

/// The run's tail angle as a servo of time constant `tau_s` would have driven it, where the
/// run's own servo of `tau_file_s` drove it to `x` (on the grid): the command the run's servo
/// followed, `u = x + tau_file x'` (its lag law, linearised), through a first-order lag of
/// `tau_s`, solved exactly for `u` linear between samples; `x` itself where `tau_s` is the
/// file's (the correction is taken relative to the file's own lag, so that the linearisation's
/// error cancels). Unknown samples stay unknown and restart the lag settled.
fn relagged(x: &[f64], tau_file_s: f64, tau_s: f64) -> Vec<f64> {
    let slope = |i: usize| -> f64 {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(x.len() - 1));
        if b > a {
            (x[b] - x[a]) / ((b - a) as f64 * GRID_S)
        } else {
            0.0
        }
    };
    let u: Vec<f64> = (0..x.len()).map(|i| x[i] + tau_file_s * slope(i)).collect();
    let lag = |tau: f64| -> Vec<f64> {
        let decay = (-GRID_S / tau).exp();
        let mut y = vec![f64::NAN; u.len()];
        for i in 0..u.len() {
            if !u[i].is_finite() {
                continue;
            }
            y[i] = match (i.checked_sub(1).map(|p| (u[p], y[p])), u[i]) {
                (Some((u0, y0)), u1) if u0.is_finite() && y0.is_finite() => {
                    let s = (u1 - u0) / GRID_S;
                    u1 - tau * s + decay * (y0 - u0 + tau * s)
                }
                // Settled on a ramp at a restart.
                _ => u[i] - tau * slope(i),
            };
        }
        y
    };
    let (ours, theirs) = (lag(tau_s), lag(tau_file_s));
    (0..x.len()).map(|i| x[i] + ours[i] - theirs[i]).collect()
}

/// The servo time constants, as multiples of the run's fish file's, that the offset's standard
/// error allows for: a real servo within them of its file's.
pub const SERVO_LAG_ALLOWED: (f64, f64) = (0.6, 1.5);
const SERVO_LAG_SIGMA_SHARE: f64 = 0.6;

/// [`refine`], and how far the offset would move if the fish's servo lagged
/// [`SERVO_LAG_ALLOWED`] times the run's file's (`tau_file_s`): the tail angle alone cannot
/// tell a servo that lags more from a clock that runs later (a first-order lag of `tau` delays
/// a beat by `atan(w tau) / w`, nearly `tau` whatever the TBF), so the offset found holds the
/// servo's extra lag, and its standard error is widened to cover it: [`SERVO_LAG_SIGMA_SHARE`]
/// of the larger move, added in quadrature, so that two standard errors cover either end with
/// a fifth to spare for what the linearised lag misses (the servo's rate limit and torque: a
/// 1.5x servo moved a turn's offset 10.6 ms where the linear estimate said 9.7).
fn refine_allowing_lag(
    measured: &[(f64, f64)],
    run: &[f64],
    run_t0: f64,
    offset0: f64,
    tau_file_s: Option<f64>,
) -> Result<Alignment, AlignError> {
    let mut fit = refine(measured, run, run_t0, offset0)?;
    let Some(tau) = tau_file_s.filter(|t| t.is_finite() && *t > 1e-4) else {
        return Ok(fit);
    };
    // A fish whose servo lags `scale` times the file's has its tail angle where the run's,
    // relagged so, would have it: the offset found against the run's own is then off by the
    // opposite of how far it moves against the relagged.
    let moved = |scale: f64| -> Option<f64> {
        let relagged = relagged(run, tau, tau * scale);
        refine(measured, &relagged, run_t0, fit.offset_s)
            .ok()
            .map(|f| fit.offset_s - f.offset_s)
    };
    let (lo, hi) = (moved(SERVO_LAG_ALLOWED.0), moved(SERVO_LAG_ALLOWED.1));
    if let (Some(lo), Some(hi)) = (lo, hi) {
        let allowance = SERVO_LAG_SIGMA_SHARE * lo.abs().max(hi.abs());
        fit.fit_sigma_s = fit.offset_sigma_s;
        fit.offset_sigma_s = fit.offset_sigma_s.hypot(allowance);
        fit.servo_lag_shift_s = Some((lo, hi));
        fit.file_servo_lag_s = Some(tau);
    }
    Ok(fit)
}

/// Gauss-Newton on `measured(t) = gain * run(offset + (1 + drift) t) + bias`, from `offset0`.
fn refine(
    measured: &[(f64, f64)],
    run: &[f64],
    run_t0: f64,
    offset0: f64,
) -> Result<Alignment, AlignError> {
    let t_mid = 0.5 * (measured[0].0 + measured[measured.len() - 1].0);
    // Parameters: the offset at the track's middle, the drift, the gain, the bias.
    let mut p = Vector4::new(offset0 + t_mid, 0.0, 1.0, 0.0);
    let rows = |p: &Vector4<f64>| -> Vec<(f64, [f64; 4])> {
        measured
            .iter()
            .filter_map(|&(t, m)| {
                let dt = t - t_mid;
                let tau = p[0] + (1.0 + p[1]) * dt;
                let (value, slope) = interpolate(run, run_t0, GRID_S, tau)?;
                let residual = m - (p[2] * value + p[3]);
                Some((residual, [p[2] * slope, p[2] * slope * dt, value, 1.0]))
            })
            .collect()
    };
    let mut normal = Matrix4::zeros();
    let mut current = rows(&p);
    for _ in 0..30 {
        normal = Matrix4::zeros();
        let mut rhs = Vector4::zeros();
        for (r, j) in &current {
            let j = Vector4::from(*j);
            normal += j * j.transpose();
            rhs += j * *r;
        }
        let Some(step) = normal
            .lu()
            .solve(&rhs)
            .filter(|s| s.iter().all(|v| v.is_finite()))
        else {
            return Err(AlignError::NotEnough(
                "the fit of the offset is singular: the tail angle hardly varies".into(),
            ));
        };
        // Never more than a tick at once in the offset: the coarse search has the lobe.
        let scale = (GRID_S / step[0].abs().max(1e-300)).min(1.0);
        let candidate = p + step * scale;
        let next = rows(&candidate);
        if next.len() < measured.len() / 2 {
            break;
        }
        p = candidate;
        current = next;
        if step[0].abs() < 1e-7 && step[1].abs() < 1e-9 {
            break;
        }
    }
    let n = current.len();
    let rss: f64 = current.iter().map(|(r, _)| r * r).sum();
    let variance = rss / (n.saturating_sub(4).max(1)) as f64;
    // The residuals' correlation from one frame to the next.
    let rho = {
        let num: f64 = current.windows(2).map(|w| w[0].0 * w[1].0).sum();
        (num / rss.max(1e-300)).clamp(0.0, 0.99)
    };
    let inflation = (1.0 + rho) / (1.0 - rho);
    let covariance = normal
        .try_inverse()
        .map(|c| c * variance * inflation)
        .unwrap_or_else(|| Matrix4::from_element(f64::NAN));
    // The offset at t_video = 0: p0 - (1 + drift) t_mid.
    let offset_s = p[0] - (1.0 + p[1]) * t_mid;
    let offset_var =
        covariance[(0, 0)] + t_mid * t_mid * covariance[(1, 1)] - 2.0 * t_mid * covariance[(0, 1)];
    Ok(Alignment {
        offset_s,
        offset_sigma_s: offset_var.max(0.0).sqrt(),
        drift_ppm: p[1] * 1e6,
        drift_sigma_ppm: covariance[(1, 1)].max(0.0).sqrt() * 1e6,
        correlation: f64::NAN,
        runner_up: None,
        gain: p[2],
        residual_rms_rad: (rss / n.max(1) as f64).sqrt(),
        frames_used: n,
        steering_correlation: None,
        servo_lag_shift_s: None,
        file_servo_lag_s: None,
        fit_sigma_s: offset_var.max(0.0).sqrt(),
        worst_blocks_misfit: None,
    })
}

/// The measured heading rate against the steering command, both over a second, at the mapping
/// found; `None` when the steering hardly changed.
fn steering_check(
    track: &Track,
    run_steering: &[f64],
    run_t0: f64,
    alignment: &Alignment,
) -> Option<f64> {
    let known: Vec<f64> = run_steering
        .iter()
        .copied()
        .filter(|v| !v.is_nan())
        .collect();
    let mean = known.iter().sum::<f64>() / known.len().max(1) as f64;
    let spread =
        (known.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / known.len().max(1) as f64).sqrt();
    if spread < 1f64.to_radians() {
        return None;
    }
    let heading: Vec<(f64, f64)> = measured_heading(track)
        .into_iter()
        .map(|(t, h)| (alignment.run_time_s(t), h))
        .collect();
    if heading.len() < 30 {
        return None;
    }
    let h = smooth(
        &on_grid(&heading, run_t0, GRID_S, run_steering.len()),
        (0.5 / GRID_S) as usize,
    );
    let rate: Vec<f64> = (0..h.len())
        .map(|i| {
            if i == 0 || i + 1 >= h.len() {
                f64::NAN
            } else {
                (h[i + 1] - h[i - 1]) / (2.0 * GRID_S)
            }
        })
        .collect();
    let steering = smooth(run_steering, (0.5 / GRID_S) as usize);
    let (r, n) = correlation_at(&rate, &steering, 0);
    (n >= 50 && r.is_finite()).then_some(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracks::TrackFrame;

    #[test]
    fn catmull_rom_is_exact_on_a_quadratic() {
        // Catmull-Rom reproduces polynomials up to the second degree, values and slopes.
        let f = |t: f64| -1.3 * t * t + 2.0 * t - 1.0;
        let values: Vec<f64> = (0..20).map(|i| f(i as f64 * 0.1)).collect();
        let (v, s) = interpolate(&values, 0.0, 0.1, 0.537).unwrap();
        assert!((v - f(0.537)).abs() < 1e-9, "{v}");
        let slope = -2.6 * 0.537 + 2.0;
        assert!((s - slope).abs() < 1e-9, "{s} against {slope}");
        assert!(interpolate(&values, 0.0, 0.1, 1.85).is_none());
    }

    /// A straight head and a tail link at `angle(t)` (rad) against it, `frames` frames at
    /// 30 fps from 0.
    fn track_of_tail_angle(frames: i64, mut angle: impl FnMut(f64) -> f64) -> Track {
        let frames = (0..frames)
            .map(|i| {
                let t = i as f64 / 30.0;
                let a = angle(t);
                TrackFrame {
                    frame: i,
                    time_s: t,
                    points_m: vec![
                        Some([0.1, 0.0]),
                        Some([0.0, 0.0]),
                        Some([-0.3, 0.0]),
                        Some([-0.3 - 0.2 * a.cos(), -0.2 * a.sin()]),
                    ],
                }
            })
            .collect();
        Track {
            point_names: ["nose", "joint1", "joint2", "tail"]
                .map(String::from)
                .to_vec(),
            frames,
        }
    }

    /// A run whose tail angle steps from 1 to 1.5 Hz at 8 s, ticking at 50 Hz to 20 s with
    /// no ticks inside `gap_s`, and a track of it at 30 fps on the run's own clock from 0 to
    /// 21 s (past the run's last tick, as a video of a whole run is).
    fn run_and_track(gap_s: (f64, f64)) -> (RunSignals, Track) {
        let phase = |t: f64| if t < 8.0 { t } else { 8.0 + 1.5 * (t - 8.0) };
        let angle = |t: f64| 0.4 * (std::f64::consts::TAU * phase(t)).sin() * (t / 2.0).min(1.0);
        let mut run = RunSignals::default();
        for k in 1..=1000 {
            let t = k as f64 * GRID_S;
            if t > gap_s.0 && t < gap_s.1 {
                continue;
            }
            run.time_s.push(t);
            run.tail_angle_rad.push(angle(t));
            run.steering_rad.push(0.0);
        }
        let track = track_of_tail_angle(21 * 30 + 1, |t| angle(t.min(20.0)));
        (run, track)
    }

    #[test]
    fn a_gap_in_the_runs_log_and_a_track_past_its_end_are_aligned_around() {
        // A half-second gap in the ticks leaves unknown samples on the run's grid: the fine
        // fit must step around them (it once indexed the run at -1 there), and the track's
        // frames past the run's last tick fall outside it.
        for gap_s in [(14.0, 14.5), (19.5, 19.8), (f64::NAN, f64::NAN)] {
            let (run, track) = run_and_track(gap_s);
            let found = align(&run, &track, &AlignOptions::default()).unwrap();
            assert!(
                found.offset_s.abs() < 1e-4 && found.offset_sigma_s < 1e-3,
                "gap {gap_s:?}: {found:?}"
            );
            assert!(found.frames_used > 500, "{found:?}");
        }
    }

    #[test]
    fn a_far_offset_that_fits_part_of_the_track_as_well_loses_to_one_that_covers_it() {
        // 120 s at 1 Hz but for 2 s at 1.5 Hz in the middle (three beats for two: after it the
        // beat is where it would have been one beat later), filmed from 5 s to 115 s with
        // noise: the offset one beat off fits everywhere but those 2 s, and its correlation
        // over the whole run is nearly the best's, which the correlation alone took for
        // ambiguous; its worst blocks, the burst's, do not fit.
        let phase = |t: f64| {
            if t < 60.0 {
                t
            } else if t < 62.0 {
                60.0 + 1.5 * (t - 60.0)
            } else {
                t + 1.0
            }
        };
        let angle = |t: f64| 0.4 * (std::f64::consts::TAU * phase(t)).sin();
        let mut run = RunSignals::default();
        for k in 1..=6000 {
            let t = k as f64 * GRID_S;
            run.time_s.push(t);
            run.tail_angle_rad.push(angle(t));
            run.steering_rad.push(0.0);
        }
        let mut noise = 0x2545_f491_4f6c_dd1du64;
        let mut gaussian = || {
            // Twelve uniforms less six: near enough to a normal draw for a test's noise.
            (0..12)
                .map(|_| {
                    noise ^= noise << 13;
                    noise ^= noise >> 7;
                    noise ^= noise << 17;
                    (noise >> 11) as f64 / (1u64 << 53) as f64
                })
                .sum::<f64>()
                - 6.0
        };
        let offset_s = 5.4137;
        let track = track_of_tail_angle(110 * 30, |t| angle(t + offset_s) + 0.06 * gaussian());
        let found = align(&run, &track, &AlignOptions::default()).unwrap();
        assert!((found.offset_s - offset_s).abs() < 2e-3, "{found:?}");
        // An offset far off, which leaves a third of the track beside the run, correlates
        // better over what it overlaps (the correlation alone took it for the best and found
        // its neighbours as good: ambiguous); it explains fewer of the track's frames.
        let (other_r, other_s) = found.runner_up.unwrap();
        assert!(other_r > found.correlation, "{other_r} at {other_s} s");
        assert!((other_s - offset_s).abs() > 10.0, "{other_s}");
    }

    #[test]
    fn offsets_a_beat_apart_are_told_apart_by_the_block_the_change_is_in() {
        // The same run, filmed from before its start to past its end: every offset overlaps
        // the run alike, and those a beat either side of the true one fit everywhere but the
        // burst's blocks.
        let phase = |t: f64| {
            if t < 60.0 {
                t
            } else if t < 62.0 {
                60.0 + 1.5 * (t - 60.0)
            } else {
                t + 1.0
            }
        };
        let angle = |t: f64| 0.4 * (std::f64::consts::TAU * phase(t)).sin();
        let run_signal: Vec<f64> = (0..3000).map(|k| angle(30.0 + k as f64 * GRID_S)).collect();
        let measured: Vec<f64> = (0..3000)
            .map(|k| angle(30.0 + k as f64 * GRID_S) + 0.01 * ((k * 7919) % 13) as f64 / 13.0)
            .collect();
        let right = worst_blocks(&measured, &run_signal, 0);
        let beat = (1.0 / GRID_S) as isize;
        for lag in [-beat, beat] {
            let wrong = worst_blocks(&measured, &run_signal, lag);
            assert!(
                wrong > 3.0 * right.max(MIN_BLOCK_MISFIT),
                "{right} against {wrong}"
            );
        }
        // A steady stretch alone: a beat off fits as well.
        let steady = worst_blocks(&measured[..1400], &run_signal[..1400 + 50], beat);
        assert!(
            steady < 3.0 * right.max(MIN_BLOCK_MISFIT) + 0.01,
            "{steady}"
        );
    }

    #[test]
    fn unknown_samples_are_never_interpolated() {
        let mut values: Vec<f64> = (0..10).map(|i| i as f64).collect();
        values[9] = f64::NAN;
        assert!(interpolate(&values, 0.0, 1.0, 7.5).is_none());
        assert!(interpolate(&values, 0.0, 1.0, 6.5).is_some());
        assert!(interpolate(&values, 0.0, 1.0, f64::NAN).is_none());
        assert!(interpolate(&values, 0.0, 1.0, f64::INFINITY).is_none());
    }

    #[test]
    fn angles_wrap_into_a_half_turn() {
        assert!((wrap_angle(3.5) - (3.5 - std::f64::consts::TAU)).abs() < 1e-12);
        assert!((wrap_angle(-0.2) + 0.2).abs() < 1e-12);
    }
}
