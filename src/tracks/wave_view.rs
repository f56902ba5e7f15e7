//! The body wave measured, as `robofish kinematics --record` shows it: each frame of the window
//! in the path's frame beside the sinusoids fitted to its points, and the envelope along the
//! body beside the commanded one and the simulator's.

use super::Track;
use super::kinematics::Kinematics;
use crate::recording::wave_recording::{BodyFrame, WaveRecording};

/// The envelope `c1 u + c2 u^2` (in BL, `u` from the wave's origin) from the origin to `x_max`
/// (s / BL from the first point).
fn envelope_curve(k: &Kinematics, c1: f64, c2: f64, x_max: f64) -> Vec<[f64; 2]> {
    let from = k.wave_origin_m / k.body_length_m;
    (0..=40)
        .map(|i| {
            let x = from + (x_max - from) * i as f64 / 40.0;
            let u = x - from;
            [x, c1 * u + c2 * u * u]
        })
        .collect()
}

/// What the recording shows; `commanded` is the command's `(c1, c2)`.
pub fn wave_recording(
    track: &Track,
    k: &Kinematics,
    commanded: Option<(f64, f64)>,
    predicted: Option<&Kinematics>,
    report_markdown: String,
) -> WaveRecording {
    let (t0, t1) = k.window_s;
    let mean_s_m = k.points.iter().map(|p| p.s_m).sum::<f64>() / k.points.len().max(1) as f64;
    let frames: Vec<BodyFrame> = track
        .frames
        .iter()
        .filter(|f| f.time_s >= t0 && f.time_s <= t1)
        .filter_map(|f| {
            let points: Option<Vec<[f64; 2]>> = f.points_m.iter().copied().collect();
            let points = points?;
            let measured_m = points
                .iter()
                .map(|p| k.in_path_frame(f.time_s, *p))
                .collect();
            // The fit places each point at its mean place along the body: the centroid is
            // `mean_s_m` behind the first point.
            let fitted_m = k
                .points
                .iter()
                .enumerate()
                .map(|(i, p)| [mean_s_m - p.s_m, k.fitted_lateral_m(i, f.time_s)])
                .collect();
            Some(BodyFrame {
                time_s: f.time_s,
                measured_m,
                fitted_m,
            })
        })
        .collect();
    let bl = k.body_length_m;
    let envelope_measured: Vec<[f64; 2]> = k
        .points
        .iter()
        .map(|p| [p.s_m / bl, p.amplitude_m / bl])
        .collect();
    let x_max = envelope_measured.iter().map(|p| p[0]).fold(0.0, f64::max);
    let half_extent_m = [0.6 * bl + 0.1, 0.35 * bl + 0.05];
    WaveRecording {
        point_names: track.point_names.clone(),
        frames,
        envelope_fitted: envelope_curve(k, k.c1, k.c2, x_max),
        envelope_commanded: commanded.map(|(c1, c2)| envelope_curve(k, c1, c2, x_max)),
        envelope_simulator: predicted.map(|p| {
            p.points
                .iter()
                .map(|q| [q.s_m / p.body_length_m, q.amplitude_m / p.body_length_m])
                .collect()
        }),
        envelope_measured,
        report_markdown,
        half_extent_m,
    }
}
