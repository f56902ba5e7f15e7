//! A track put on a run's timeline, ready for the run's recording: each frame's time mapped by
//! the alignment, the run's tail angle beside the measured one, and the body the servos were
//! driven to drawn on the measured head (the measured nose and head direction, then the fish
//! file's link lengths at the commanded joint angles).

use super::Track;
use super::align::{Alignment, measured_tail_angle};
use super::run_log::RunLog;
use crate::recording::imported_track::{ImportedFrame, ImportedTrack};

/// The commanded body on the measured head: nose, joint 1, joint 2, tail tip.
fn commanded_midline(
    nose: [f64; 2],
    heading_rad: f64,
    joints_rad: [f64; 2],
    lengths_m: [f64; 3],
) -> [[f64; 2]; 4] {
    let back = |from: [f64; 2], angle: f64, length: f64| {
        [
            from[0] - length * angle.cos(),
            from[1] - length * angle.sin(),
        ]
    };
    let j1 = back(nose, heading_rad, lengths_m[0]);
    let j2 = back(j1, heading_rad + joints_rad[0], lengths_m[1]);
    let tip = back(
        j2,
        heading_rad + joints_rad[0] + joints_rad[1],
        lengths_m[2],
    );
    [nose, j1, j2, tip]
}

/// The track's frames on the run's timeline, with what the run commanded at each.
pub fn on_run(track: &Track, run: &RunLog, alignment: &Alignment, about: String) -> ImportedTrack {
    let lengths = run
        .fish_file
        .as_ref()
        .map(|f| f.fish.links.map(|l| l.length_m));
    let tail: std::collections::BTreeMap<i64, f64> = measured_tail_angle(track)
        .into_iter()
        .map(|(t, a)| ((t * 1e9).round() as i64, a))
        .collect();
    let frames = track
        .frames
        .iter()
        .map(|f| {
            let run_time_s = alignment.run_time_s(f.time_s);
            let joints = run.joints_at(run_time_s);
            let head = match (f.points_m.first(), f.points_m.get(1)) {
                (Some(Some(a)), Some(Some(b))) => Some((*a, (a[1] - b[1]).atan2(a[0] - b[0]))),
                _ => None,
            };
            let commanded_midline_m = match (head, joints, lengths) {
                (Some((nose, heading)), Some((command, _)), Some(l)) => {
                    Some(commanded_midline(nose, heading, command, l))
                }
                _ => None,
            };
            ImportedFrame {
                run_time_s,
                tick: run.tick_at(run_time_s),
                frame: f.frame,
                points_m: f.points_m.clone(),
                tail_angle_rad: tail.get(&((f.time_s * 1e9).round() as i64)).copied(),
                run_tail_angle_rad: joints.map(|(_, driven)| driven[0] + driven[1]),
                commanded_midline_m,
            }
        })
        .collect();
    ImportedTrack {
        point_names: track.point_names.clone(),
        about_markdown: about,
        frames,
    }
}

/// The floor the track covers, with a margin: `[x_min, x_max, y_min, y_max]` (m).
pub fn extent_m(track: &Track) -> [f64; 4] {
    let mut e = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for p in track
        .frames
        .iter()
        .flat_map(|f| f.points_m.iter().flatten())
    {
        e[0] = e[0].min(p[0]);
        e[1] = e[1].max(p[0]);
        e[2] = e[2].min(p[1]);
        e[3] = e[3].max(p[1]);
    }
    if !e.iter().all(|v| v.is_finite()) {
        return [0.0, 1.0, 0.0, 1.0];
    }
    let margin = 0.1 * (e[1] - e[0]).max(e[3] - e[2]).max(0.5);
    [e[0] - margin, e[1] + margin, e[2] - margin, e[3] + margin]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_command_lays_the_links_behind_the_nose() {
        let m = commanded_midline([1.0, 2.0], 0.0, [0.0, 0.0], [0.27, 0.2, 0.27]);
        assert_eq!(m[0], [1.0, 2.0]);
        assert!((m[3][0] - (1.0 - 0.74)).abs() < 1e-12);
        assert!((m[3][1] - 2.0).abs() < 1e-12);
        // Joint 1 bent left (counter-clockwise): the tail swings to the right of the axis
        // seen from behind, i.e. its link points further left, its tip lies at negative y.
        let bent = commanded_midline([0.0, 0.0], 0.0, [0.5, 0.0], [0.27, 0.2, 0.27]);
        assert!(bent[3][1] < 0.0);
    }
}
