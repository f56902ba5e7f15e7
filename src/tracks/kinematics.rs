//! The body wave a fish swam, from a track of points along its midline (head first): tail-beat
//! frequency, amplitudes and phases along the body, the envelope fitted to `c1 x + c2 x^2`, the
//! wavelength from the phase lag, speed, Strouhal number, stride, slip, the head's yaw and
//! Lighthill's efficiency (docs/tracking.md gives each formula). Pure: a track in, figures out.
//!
//! The lateral motion is measured across the mean path: the midline's centroid is fitted by a
//! straight line in time (its slope is the swimming velocity), and each point's displacement
//! across that line is fitted, at the tail-beat frequency, by a sinusoid plus a drift. The
//! frequency is the one whose sinusoid best explains the tail's motion, searched over a grid
//! finer than the track's resolution `1 / T` and refined; a track of few beats says how well it
//! is known rather than pretending.

use super::track::Track;
use crate::model::angle::unwrap_near;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// What the analysis needs beyond the track.
#[derive(Clone, Debug)]
pub struct KinematicsOptions {
    /// The part of the track analysed, seconds (the whole track when None).
    pub window_s: Option<(f64, f64)>,
    /// The body length BL, metres (the tracked midline's length when None).
    pub body_length_m: Option<f64>,
    /// Where the wave's envelope starts, metres behind the first point (0: at it). For
    /// robofish's robot the model's wave starts at joint 1, behind the head link.
    pub wave_origin_m: f64,
    /// The tail-beat frequency when it is known already (a single beat's window is too short
    /// to find it: [`per_beat`] gives the whole window's).
    pub frequency_hz: Option<f64>,
}

impl Default for KinematicsOptions {
    fn default() -> Self {
        Self {
            window_s: None,
            body_length_m: None,
            wave_origin_m: 0.0,
            frequency_hz: None,
        }
    }
}

/// One tracked point's motion across the path.
#[derive(Clone, Debug, PartialEq)]
pub struct PointWave {
    /// Its name in the track.
    pub name: String,
    /// Its mean distance along the midline from the first point, metres.
    pub s_m: f64,
    /// The amplitude of its lateral motion at the tail-beat frequency, metres.
    pub amplitude_m: f64,
    /// Its phase, radians (`h = A sin(omega t + phase)`); unwrapped along the body.
    pub phase_rad: f64,
    /// The RMS of what the sinusoid does not explain, metres.
    pub residual_m: f64,
}

/// The body wave measured over a window.
#[derive(Clone, Debug, PartialEq)]
pub struct Kinematics {
    /// The window analysed, seconds.
    pub window_s: (f64, f64),
    /// The frames in it with every point tracked (the others are left out).
    pub frames_used: usize,
    /// The frames in it with a point missing.
    pub frames_incomplete: usize,
    /// The tail-beat frequency, Hz.
    pub frequency_hz: f64,
    /// The track's frequency resolution `1 / T`: two frequencies closer than this are not told
    /// apart by this window.
    pub frequency_resolution_hz: f64,
    /// The frequency's standard error from the fit's residual (Cramér-Rao, white noise): the
    /// bound a steady beat in white noise allows, far under what a real fish's beat wanders.
    pub frequency_sigma_hz: f64,
    /// The standard deviation of the beats' own frequencies ([`per_beat`], [`beat_spread_hz`])
    /// when the window holds three beats or more and they were measured: how much the beat
    /// wanders, which the standard error above does not see.
    pub frequency_spread_hz: Option<f64>,
    /// Tail beats in the window.
    pub beats: f64,
    /// BL, metres.
    pub body_length_m: f64,
    /// Speed over the window, m/s.
    pub speed_m_s: f64,
    /// The swimming direction, radians from the tank's x axis.
    pub direction_rad: f64,
    /// The midline's centroid on the fitted path at the window's start (m), and its velocity
    /// (m/s): the line the lateral motion is measured from.
    pub path_start_m: [f64; 2],
    pub path_velocity_m_s: [f64; 2],
    /// Each point's motion, head first.
    pub points: Vec<PointWave>,
    /// The last point's amplitude, metres (half its peak-to-peak excursion across the path).
    pub tail_amplitude_m: f64,
    /// The envelope `A(x) = c1 x + c2 x^2` (in BL, x = (s - origin) / BL) fitted to the points'
    /// amplitudes behind the origin.
    pub c1: f64,
    /// See [`Kinematics::c1`].
    pub c2: f64,
    /// Where the envelope starts, metres behind the first point.
    pub wave_origin_m: f64,
    /// The envelope fit's RMS residual, BL.
    pub envelope_residual_bl: f64,
    /// The wavelength from the phase lag along the body, metres (None when the wave does not
    /// travel head to tail).
    pub wavelength_m: Option<f64>,
    /// The head's yaw amplitude (the first segment's heading), radians.
    pub head_yaw_amplitude_rad: f64,
    /// What to keep in mind reading the figures.
    pub warnings: Vec<String>,
}

impl Kinematics {
    /// A point on the floor at time `t` in the path's frame: metres ahead of the centroid's
    /// place on the path, and metres to the left of it.
    pub fn in_path_frame(&self, t: f64, p: [f64; 2]) -> [f64; 2] {
        let (sin, cos) = self.direction_rad.sin_cos();
        let dt = t - self.window_s.0;
        let on_path = [
            self.path_start_m[0] + self.path_velocity_m_s[0] * dt,
            self.path_start_m[1] + self.path_velocity_m_s[1] * dt,
        ];
        let d = [p[0] - on_path[0], p[1] - on_path[1]];
        [d[0] * cos + d[1] * sin, -d[0] * sin + d[1] * cos]
    }

    /// The fitted lateral position of point `i` at time `t` (m): `A_i sin(w t + phi_i)`.
    pub fn fitted_lateral_m(&self, i: usize, t: f64) -> f64 {
        let p = &self.points[i];
        p.amplitude_m * (2.0 * PI * self.frequency_hz * t + p.phase_rad).sin()
    }

    /// Speed in body lengths a second.
    pub fn speed_bl_s(&self) -> f64 {
        self.speed_m_s / self.body_length_m
    }
    /// The tail's amplitude in body lengths.
    pub fn tail_amplitude_bl(&self) -> f64 {
        self.tail_amplitude_m / self.body_length_m
    }
    /// The wave's speed `c = f lambda`, m/s.
    pub fn wave_speed_m_s(&self) -> Option<f64> {
        self.wavelength_m.map(|l| self.frequency_hz * l)
    }
    /// Strouhal number `2 f a_tip / U` (None at no speed).
    pub fn strouhal(&self) -> Option<f64> {
        (self.speed_m_s > 0.0)
            .then(|| 2.0 * self.frequency_hz * self.tail_amplitude_m / self.speed_m_s)
    }
    /// Stride length, body lengths a beat: `U / (f BL)`.
    pub fn stride_bl(&self) -> f64 {
        self.speed_m_s / (self.frequency_hz * self.body_length_m)
    }
    /// Slip `U / c`.
    pub fn slip(&self) -> Option<f64> {
        self.wave_speed_m_s()
            .filter(|c| *c > 0.0)
            .map(|c| self.speed_m_s / c)
    }
    /// Lighthill's efficiency `(1 + U/c) / 2` (outside the theory when `U > c`).
    pub fn lighthill_efficiency(&self) -> Option<f64> {
        self.slip().map(|s| (1.0 + s) / 2.0)
    }
}

/// Why a track gives no kinematics.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct KinematicsError(pub String);

/// The least squares of `y ~ X b`: the coefficients and the residual's sum of squares.
fn least_squares(x: &DMatrix<f64>, y: &DVector<f64>) -> Option<(DVector<f64>, f64)> {
    // nalgebra's SVD panics on a NaN: a value that overflowed is no fit.
    if !x.iter().chain(y.iter()).all(|v| v.is_finite()) {
        return None;
    }
    let svd = x.clone().svd(true, true);
    let b = svd.solve(y, 1e-12).ok()?;
    let r = y - x * &b;
    Some((b, r.norm_squared()))
}

/// The sinusoid at `omega` plus an offset and a drift, `a cos(wt) + b sin(wt) + c + d t`,
/// fitted to `y` at times `t` by its normal equations (4 x 4: linear in the track's length, where
/// a decomposition of the whole design was quadratic over the frequency search): amplitude,
/// phase (`A sin(wt + phase)`) and the residual's sum of squares.
fn fit_sinusoid(t: &[f64], y: &DVector<f64>, omega: f64) -> Option<(f64, f64, f64)> {
    let n = t.len();
    if n < 4 || y.len() != n {
        return None;
    }
    let t0 = t[0];
    let span = (t[n - 1] - t0).max(1e-9);
    let row = |i: usize| {
        let (s, c) = (omega * t[i]).sin_cos();
        [c, s, 1.0, (t[i] - t0) / span]
    };
    let mut xtx = nalgebra::Matrix4::<f64>::zeros();
    let mut xty = nalgebra::Vector4::<f64>::zeros();
    for i in 0..n {
        let r = nalgebra::Vector4::from(row(i));
        xtx += r * r.transpose();
        xty += r * y[i];
    }
    if !(xtx.iter().chain(xty.iter()).all(|v| v.is_finite())) {
        return None;
    }
    let b = xtx.svd(true, true).solve(&xty, 1e-12).ok()?;
    let ss: f64 = (0..n)
        .map(|i| {
            let r = row(i);
            let fit = r[0] * b[0] + r[1] * b[1] + r[2] * b[2] + r[3] * b[3];
            (y[i] - fit).powi(2)
        })
        .sum();
    ss.is_finite()
        .then(|| ((b[0] * b[0] + b[1] * b[1]).sqrt(), b[0].atan2(b[1]), ss))
}

/// An in-place radix-2 FFT of `re`, `im` (their length a power of two).
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let angle = -2.0 * PI / len as f64;
        let (ws, wc) = angle.sin_cos();
        for start in (0..n).step_by(len) {
            let (mut cr, mut ci) = (1.0, 0.0);
            for k in 0..len / 2 {
                let (a, b) = (start + k, start + k + len / 2);
                let (xr, xi) = (re[b] * cr - im[b] * ci, re[b] * ci + im[b] * cr);
                re[b] = re[a] - xr;
                im[b] = im[a] - xi;
                re[a] += xr;
                im[a] += xi;
                let next = cr * wc - ci * ws;
                ci = cr * ws + ci * wc;
                cr = next;
            }
        }
        len <<= 1;
    }
}

/// The frequencies (Hz, between `lo` and `hi`) of the strongest peaks of `y`'s spectrum, on a
/// grid of about `step` Hz: `y` resampled at the track's median interval `dt` (gaps
/// interpolated), its line removed, padded and transformed. In time `n log n` of the track.
fn spectral_peaks(t: &[f64], y: &DVector<f64>, dt: f64, lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let span = t[t.len() - 1] - t[0];
    let m = ((span / dt).round() as usize + 1).max(2);
    let mut grid = Vec::with_capacity(m);
    let mut j = 0;
    for k in 0..m {
        let tk = t[0] + k as f64 * dt;
        while j + 2 < t.len() && t[j + 1] < tk {
            j += 1;
        }
        let (ta, tb) = (t[j], t[j + 1]);
        let u = ((tk - ta) / (tb - ta).max(1e-12)).clamp(0.0, 1.0);
        grid.push(y[j] + (y[j + 1] - y[j]) * u);
    }
    // The line through it removed: a drift would be the largest peak of all.
    let mf = m as f64;
    let (mean_k, mean_y) = ((mf - 1.0) / 2.0, grid.iter().sum::<f64>() / mf);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (k, v) in grid.iter().enumerate() {
        sxy += (k as f64 - mean_k) * (v - mean_y);
        sxx += (k as f64 - mean_k).powi(2);
    }
    let slope = sxy / sxx.max(1e-12);
    // Padded so that the bins are no coarser than `step`.
    let wanted = (1.0 / (dt * step)).ceil() as usize;
    let size = wanted
        .max(m)
        .next_power_of_two()
        .min(1 << 23)
        .max(m.next_power_of_two());
    let mut re = vec![0.0; size];
    let mut im = vec![0.0; size];
    for (k, v) in grid.iter().enumerate() {
        re[k] = v - mean_y - slope * (k as f64 - mean_k);
    }
    fft(&mut re, &mut im);
    let bin_hz = 1.0 / (size as f64 * dt);
    let power = |k: usize| re[k] * re[k] + im[k] * im[k];
    let (k_lo, k_hi) = (
        ((lo / bin_hz).ceil() as usize).max(1),
        ((hi / bin_hz).floor() as usize).min(size / 2 - 1),
    );
    let mut peaks: Vec<(usize, f64)> = (k_lo..=k_hi)
        .filter(|&k| power(k) >= power(k - 1) && power(k) >= power(k + 1))
        .map(|k| (k, power(k)))
        .collect();
    peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
    peaks
        .into_iter()
        .take(5)
        .map(|(k, _)| k as f64 * bin_hz)
        .collect()
}

/// The frequency whose sinusoid leaves the least of `y`, Hz, between `lo` and `hi`: the
/// spectrum's strongest peaks, each refined on the fit's own residual within a grid step.
fn best_frequency(
    t: &[f64],
    y: &DVector<f64>,
    dt: f64,
    lo: f64,
    hi: f64,
    step: f64,
) -> Option<f64> {
    let residual = |f: f64| fit_sinusoid(t, y, 2.0 * PI * f).map_or(f64::INFINITY, |r| r.2);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let refine = |centre: f64| -> (f64, f64) {
        let (mut a, mut b) = ((centre - step).max(lo), (centre + step).min(hi));
        let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
        let (mut rc, mut rd) = (residual(c), residual(d));
        for _ in 0..60 {
            if rc < rd {
                b = d;
                d = c;
                rd = rc;
                c = b - g * (b - a);
                rc = residual(c);
            } else {
                a = c;
                c = d;
                rc = rd;
                d = a + g * (b - a);
                rd = residual(d);
            }
        }
        let f = (a + b) / 2.0;
        (f, residual(f))
    };
    spectral_peaks(t, y, dt, lo, hi, step)
        .into_iter()
        .map(refine)
        .filter(|(_, r)| r.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(f, _)| f)
}

/// The body wave of `track` over the window of `options`.
pub fn analyse(track: &Track, options: &KinematicsOptions) -> Result<Kinematics, KinematicsError> {
    let n_points = track.point_names.len();
    if n_points < 3 {
        return Err(KinematicsError(format!(
            "the track has {n_points} point(s) a frame ({}): the body wave needs three or more \
             along the midline, head first (DeepLabCut's or SLEAP's bodyparts, a marker CSV)",
            track.point_names.join(", ")
        )));
    }
    let (t_lo, t_hi) = options
        .window_s
        .unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
    // The frames' times increase (`RawTrack::to_tank` refuses a track whose do not): the window
    // is found by bisection, so that a beat of an hour's track costs its own frames only.
    let first = track.frames.partition_point(|f| f.time_s < t_lo);
    let end = track.frames.partition_point(|f| f.time_s <= t_hi);
    let in_window: Vec<_> = track.frames[first..end.max(first)].iter().collect();
    let complete: Vec<(f64, Vec<[f64; 2]>)> = in_window
        .iter()
        .filter_map(|f| {
            let p: Option<Vec<[f64; 2]>> = f.points_m.iter().copied().collect();
            p.map(|p| (f.time_s, p))
        })
        .collect();
    let frames_incomplete = in_window.len() - complete.len();
    // Finding the frequency needs a few beats' worth; fitting a known one, a beat's.
    let (min_frames, min_span_s) = match options.frequency_hz {
        None => (20, 0.5),
        Some(f) => (8, 0.8 / f),
    };
    if complete.len() < min_frames {
        return Err(KinematicsError(format!(
            "{} frames with every point tracked in the window: at least {min_frames} are needed",
            complete.len()
        )));
    }
    let t: Vec<f64> = complete.iter().map(|c| c.0).collect();
    let span_s = t[t.len() - 1] - t[0];
    if span_s < min_span_s {
        return Err(KinematicsError(format!(
            "the window holds {span_s:.2} s of complete frames: at least {min_span_s:.2} s is \
             needed"
        )));
    }
    let mut warnings = Vec::new();
    // A first length for the thresholds: the mean distance from the first point to the last.
    let reach_m = complete
        .iter()
        .map(|(_, p)| (p[0][0] - p[n_points - 1][0]).hypot(p[0][1] - p[n_points - 1][1]))
        .sum::<f64>()
        / complete.len() as f64;
    let length_guess_m = options.body_length_m.unwrap_or(reach_m);
    if !(length_guess_m.is_finite() && length_guess_m > 0.0) {
        return Err(KinematicsError(
            "the midline has no length: its points lie on one another".into(),
        ));
    }
    // The mean path: the centroid fitted by a line in time.
    let n = complete.len();
    let design = DMatrix::from_fn(n, 2, |i, j| if j == 0 { 1.0 } else { t[i] - t[0] });
    let centroid = |k: usize| {
        DVector::from_iterator(
            n,
            complete
                .iter()
                .map(|(_, p)| p.iter().map(|q| q[k]).sum::<f64>() / n_points as f64),
        )
    };
    let (bx, _) = least_squares(&design, &centroid(0))
        .ok_or_else(|| KinematicsError("the centroid's path cannot be fitted".into()))?;
    let (by, _) = least_squares(&design, &centroid(1))
        .ok_or_else(|| KinematicsError("the centroid's path cannot be fitted".into()))?;
    let velocity = [bx[1], by[1]];
    let speed_m_s = velocity[0].hypot(velocity[1]);
    // The direction: the path's, or the body's axis for a fish that hardly moves (tethered).
    let direction = if speed_m_s > 0.02 * length_guess_m {
        [velocity[0] / speed_m_s, velocity[1] / speed_m_s]
    } else {
        warnings.push(format!(
            "the fish hardly moves ({:.3} BL/s): the lateral motion is taken across its mean \
             body axis",
            speed_m_s / length_guess_m
        ));
        let (mut ax, mut ay) = (0.0, 0.0);
        for (_, p) in &complete {
            ax += p[0][0] - p[n_points - 1][0];
            ay += p[0][1] - p[n_points - 1][1];
        }
        let norm = ax.hypot(ay).max(1e-12);
        [ax / norm, ay / norm]
    };
    let across = [-direction[1], direction[0]];
    // The points' places along the body: their mean distance behind the first point along the
    // swimming direction (the wave's x, as in the model, not the bent midline's arc length).
    let mut s_m = vec![0.0; n_points];
    for (_, p) in &complete {
        for i in 0..n_points {
            s_m[i] += (p[0][0] - p[i][0]) * direction[0] + (p[0][1] - p[i][1]) * direction[1];
        }
    }
    for s in &mut s_m {
        *s /= n as f64;
    }
    let body_length_m = options.body_length_m.unwrap_or(s_m[n_points - 1]);
    if !(body_length_m.is_finite() && body_length_m > 0.0) {
        return Err(KinematicsError(
            "the last point is not behind the first along the path: give the points head first"
                .into(),
        ));
    }
    let lateral = |k: usize| {
        DVector::from_iterator(
            n,
            complete.iter().enumerate().map(|(i, (_, p))| {
                let dt = t[i] - t[0];
                let on_path = [bx[0] + bx[1] * dt, by[0] + by[1] * dt];
                (p[k][0] - on_path[0]) * across[0] + (p[k][1] - on_path[1]) * across[1]
            }),
        )
    };
    // The tail-beat frequency from the last point.
    let tail = lateral(n_points - 1);
    let dt_median = {
        let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        d.sort_by(f64::total_cmp);
        d[d.len() / 2]
    };
    let nyquist_hz = 0.5 / dt_median;
    let resolution_hz = 1.0 / span_s;
    let lo = (0.5 * resolution_hz).max(0.05);
    let hi = (0.9 * nyquist_hz).min(20.0);
    let frequency_hz =
        match options.frequency_hz {
            Some(f) => f,
            None => best_frequency(&t, &tail, dt_median, lo, hi, resolution_hz / 8.0).ok_or_else(
                || KinematicsError("no tail-beat frequency fits the tail's motion".into()),
            )?,
        };
    let omega = 2.0 * PI * frequency_hz;
    let mut points = Vec::with_capacity(n_points);
    for k in 0..n_points {
        let (amplitude_m, phase_rad, ss) = fit_sinusoid(&t, &lateral(k), omega)
            .ok_or_else(|| KinematicsError("a point's motion cannot be fitted".into()))?;
        points.push(PointWave {
            name: track.point_names[k].clone(),
            s_m: s_m[k],
            amplitude_m,
            phase_rad,
            residual_m: (ss / n as f64).sqrt(),
        });
    }
    let tail_fit = &points[n_points - 1];
    let tail_amplitude_m = tail_fit.amplitude_m;
    // Cramér-Rao for a sinusoid's frequency in white noise: sigma_w^2 = 12 s^2 / (A^2 N T^2).
    let frequency_sigma_hz = if tail_amplitude_m > 0.0 {
        (12.0f64).sqrt() * tail_fit.residual_m
            / (2.0 * PI * tail_amplitude_m * (n as f64).sqrt() * span_s)
    } else {
        f64::INFINITY
    };
    let beats = frequency_hz * span_s;
    if beats < 3.0 && options.frequency_hz.is_none() {
        warnings.push(format!(
            "only {beats:.1} tail beats in {span_s:.1} s: the frequency is known to about \
             +-{resolution_hz:.2} Hz (1/T), whatever the fit's own error"
        ));
    }
    if options.frequency_hz.is_none()
        && (frequency_hz < lo + resolution_hz || frequency_hz > hi - resolution_hz)
    {
        warnings.push(format!(
            "the frequency found ({frequency_hz:.3} Hz) is at the edge of what this track can \
             show ({lo:.2} to {hi:.2} Hz)"
        ));
    }
    // Phases unwrapped from the tail forward (the tail's is the best measured).
    for k in (0..n_points - 1).rev() {
        points[k].phase_rad = unwrap_near(points[k].phase_rad, points[k + 1].phase_rad);
    }
    // The wavelength: h = E(s) sin(k s - w t) = E sin(w t + phase) with phase = pi - k s, so the
    // phase falls along the body at k rad/m; fitted weighted by the amplitude squared (a point
    // that hardly moves has a phase that means little).
    let weights: Vec<f64> = points.iter().map(|p| p.amplitude_m.powi(2)).collect();
    let sw: f64 = weights.iter().sum();
    let wavelength_m = if sw > 0.0 {
        let ms = points
            .iter()
            .zip(&weights)
            .map(|(p, w)| w * p.s_m)
            .sum::<f64>()
            / sw;
        let mp = points
            .iter()
            .zip(&weights)
            .map(|(p, w)| w * p.phase_rad)
            .sum::<f64>()
            / sw;
        let sxy: f64 = points
            .iter()
            .zip(&weights)
            .map(|(p, w)| w * (p.s_m - ms) * (p.phase_rad - mp))
            .sum();
        let sxx: f64 = points
            .iter()
            .zip(&weights)
            .map(|(p, w)| w * (p.s_m - ms).powi(2))
            .sum();
        let k = -sxy / sxx.max(1e-12);
        if k > 0.0 {
            Some(2.0 * PI / k)
        } else {
            warnings.push(
                "the phase does not lag from head to tail: no travelling wave, no wavelength"
                    .into(),
            );
            None
        }
    } else {
        None
    };
    // The envelope behind the origin.
    let behind: Vec<&PointWave> = points
        .iter()
        .filter(|p| p.s_m > options.wave_origin_m)
        .collect();
    let (c1, c2, envelope_residual_bl) = if behind.len() >= 2 {
        let x: Vec<f64> = behind
            .iter()
            .map(|p| (p.s_m - options.wave_origin_m) / body_length_m)
            .collect();
        let design = DMatrix::from_fn(
            behind.len(),
            2,
            |i, j| if j == 0 { x[i] } else { x[i] * x[i] },
        );
        let a = DVector::from_iterator(
            behind.len(),
            behind.iter().map(|p| p.amplitude_m / body_length_m),
        );
        let (b, ss) = least_squares(&design, &a)
            .ok_or_else(|| KinematicsError("the envelope cannot be fitted".into()))?;
        if behind.len() == 2 {
            warnings.push(
                "two points behind the origin: the envelope passes through them exactly".into(),
            );
        }
        (b[0], b[1], (ss / behind.len() as f64).sqrt())
    } else {
        return Err(KinematicsError(format!(
            "{} tracked point(s) behind the wave's origin ({} m): the envelope needs two",
            behind.len(),
            options.wave_origin_m
        )));
    };
    // The head's yaw: the first segment's heading about its mean, at the tail-beat frequency.
    let mut yaw = Vec::with_capacity(n);
    let mut last = f64::NAN;
    for (_, p) in &complete {
        let mut a = (p[0][1] - p[1][1]).atan2(p[0][0] - p[1][0]);
        if last.is_finite() {
            a = unwrap_near(a, last);
        }
        yaw.push(a);
        last = a;
    }
    let head_yaw_amplitude_rad =
        fit_sinusoid(&t, &DVector::from_vec(yaw), omega).map_or(0.0, |f| f.0);
    if frames_incomplete > 0 {
        warnings.push(format!(
            "{frames_incomplete} frame(s) with a point missing left out"
        ));
    }
    Ok(Kinematics {
        window_s: (t[0], t[t.len() - 1]),
        frames_used: n,
        frames_incomplete,
        frequency_hz,
        frequency_resolution_hz: resolution_hz,
        frequency_sigma_hz,
        frequency_spread_hz: None,
        beats,
        body_length_m,
        speed_m_s,
        direction_rad: direction[1].atan2(direction[0]),
        path_start_m: [bx[0], by[0]],
        path_velocity_m_s: velocity,
        points,
        tail_amplitude_m,
        c1,
        c2,
        wave_origin_m: options.wave_origin_m,
        envelope_residual_bl,
        wavelength_m,
        head_yaw_amplitude_rad,
        warnings,
    })
}

/// The standard deviation of the beats' frequencies (Hz), with three beats or more.
pub fn beat_spread_hz(beats: &[BeatFigures]) -> Option<f64> {
    if beats.len() < 3 {
        return None;
    }
    let n = beats.len() as f64;
    let mean = beats.iter().map(|b| b.frequency_hz).sum::<f64>() / n;
    let var = beats
        .iter()
        .map(|b| (b.frequency_hz - mean).powi(2))
        .sum::<f64>()
        / (n - 1.0);
    Some(var.sqrt())
}

/// One tail beat's figures.
#[derive(Clone, Debug, PartialEq)]
pub struct BeatFigures {
    /// The beat's start and end (s).
    pub window_s: (f64, f64),
    /// The beat's own frequency: the window's, corrected by how fast the tail's phase runs
    /// against it from the beat before to the beat after (Hz).
    pub frequency_hz: f64,
    pub speed_m_s: f64,
    pub tail_amplitude_bl: f64,
    pub wavelength_m: Option<f64>,
    pub head_yaw_amplitude_rad: f64,
    pub strouhal: Option<f64>,
}

/// The window of `whole` cut into tail beats (one period each). Each beat is analysed at the
/// window's frequency, which gives its tail's phase; the phases' progress from beat to beat
/// gives each beat's own frequency; and each beat is fitted again at its own. Beats with too
/// few complete frames are left out.
pub fn per_beat(
    track: &Track,
    options: &KinematicsOptions,
    whole: &Kinematics,
) -> Vec<BeatFigures> {
    let period_s = 1.0 / whole.frequency_hz;
    let (t0, t1) = whole.window_s;
    let count = ((t1 - t0) / period_s).floor() as usize;
    let fits: Vec<Option<Kinematics>> = (0..count)
        .map(|k| {
            let from = t0 + k as f64 * period_s;
            analyse(
                track,
                &KinematicsOptions {
                    window_s: Some((from, from + period_s)),
                    body_length_m: Some(whole.body_length_m),
                    frequency_hz: Some(whole.frequency_hz),
                    ..options.clone()
                },
            )
            .ok()
        })
        .collect();
    let tail_phase =
        |k: usize| -> Option<f64> { fits.get(k)?.as_ref()?.points.last().map(|p| p.phase_rad) };
    let mut out = vec![];
    for (k, fit) in fits.iter().enumerate() {
        let Some(b) = fit else { continue };
        // The phase of `A sin(w t + phi)` runs at 2 pi (f_beat - f).
        let before = if k > 0 {
            tail_phase(k - 1).map(|p| (p, k - 1))
        } else {
            None
        };
        let after = tail_phase(k + 1).map(|p| (p, k + 1));
        let here = tail_phase(k).map(|p| (p, k));
        let frequency_hz = match (before.or(here), after.or(here)) {
            (Some((pa, ka)), Some((pb, kb))) if kb > ka => {
                let d = unwrap_near(pb - pa, 0.0);
                whole.frequency_hz + d / (2.0 * PI * (kb - ka) as f64 * period_s)
            }
            _ => whole.frequency_hz,
        };
        // Fitted again at the beat's own frequency: a sinusoid fitted over a single period at
        // a frequency a little off loses amplitude to the offset and drift terms (about 3 %
        // for a beat 1.5 % slower than the window).
        let from = t0 + k as f64 * period_s;
        let own = analyse(
            track,
            &KinematicsOptions {
                window_s: Some((from, from + period_s)),
                body_length_m: Some(whole.body_length_m),
                frequency_hz: Some(frequency_hz),
                ..options.clone()
            },
        );
        let b = own.as_ref().unwrap_or(b);
        out.push(BeatFigures {
            window_s: b.window_s,
            frequency_hz,
            speed_m_s: b.speed_m_s,
            tail_amplitude_bl: b.tail_amplitude_bl(),
            wavelength_m: b.wavelength_m,
            head_yaw_amplitude_rad: b.head_yaw_amplitude_rad,
            strouhal: b.strouhal(),
        });
    }
    out
}
