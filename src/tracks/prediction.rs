//! What the simulator predicts for a command: the fish swum from rest at steady settings, its
//! true midline (nose, joint 1, joint 2, tail tip) sampled like a camera's track once it has
//! settled, so that the measured fish and the predicted one go through the same analysis.

use super::{Track, TrackFrame};
use crate::model::{Fish, SwimSettings};
use crate::sim::run::{RunSpec, run};

/// The midline's points, as the track names them.
pub const MIDLINE_POINTS: [&str; 4] = ["nose", "joint1", "joint2", "tail_tip"];

/// The simulated midline from `settle_s` to `settle_s + span_s`, sampled at `rate_hz`.
pub fn simulated_track(
    fish: &Fish,
    settings: &SwimSettings,
    settle_s: f64,
    span_s: f64,
    rate_hz: f64,
) -> Result<Track, String> {
    let mut spec = RunSpec::new(fish.clone());
    spec.settings = *settings;
    spec.duration_s = settle_s + span_s;
    let every_s = 1.0 / rate_hz;
    let mut frames: Vec<TrackFrame> = vec![];
    let mut next_s = settle_s;
    run(&spec, &mut |s| {
        if s.time_s + 1e-9 >= next_s && s.time_s <= settle_s + span_s {
            let outline = s.chain.outline_world_m();
            frames.push(TrackFrame {
                frame: frames.len() as i64,
                time_s: s.time_s,
                points_m: outline.iter().map(|p| Some([p.x, p.y])).collect(),
            });
            next_s += every_s;
        }
    })
    .map_err(|e| e.to_string())?;
    Ok(Track {
        point_names: MIDLINE_POINTS.iter().map(|s| s.to_string()).collect(),
        frames,
    })
}
