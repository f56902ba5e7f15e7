//! The measured fish: frames rendered from the simulator's truth by the synthetic camera (a real
//! camera model: distortion, tilt, the markers' parallax), tracked through the AprilTag
//! detector and the floor's calibration, compared with the truth.

mod common;

use common::camera_rig::{self as rig, v};
use robofish::config::FishFile;
use robofish::vision::synthetic::{Effects, FishTruth};
use robofish::vision::tracker::Tracker;

fn straight_truth(x: f64, y: f64, heading: f64) -> FishTruth {
    let file = FishFile::prototype();
    let [l0, l1, l2] = file.fish.links.map(|l| l.length_m);
    let fwd = v(heading.cos(), heading.sin());
    let head = v(x, y);
    let body = head - fwd * (l0 / 2.0 + l1 / 2.0);
    let tail = body - fwd * (l1 / 2.0 + l2 / 2.0);
    FishTruth {
        centres_m: [head, body, tail],
        angles_rad: [heading; 3],
    }
}

#[test]
fn a_still_fish_is_measured_where_it_is() {
    // With the lens in the tank file its distortion is taken out; without it, the pixels' own
    // homography is exact only for a lens without distortion (a real lens's costs millimetres
    // toward the image's edges: docs/camera.md).
    for with_lens in [true, false] {
        let lens = if with_lens {
            rig::lens()
        } else {
            rig::lens().undistorted()
        };
        let cam = rig::synthetic_through(rig::camera_of(lens), Effects::none());
        let tank = rig::tank(with_lens);
        for (x, y, heading) in [(1.0, 0.45, 0.0), (1.2, 0.55, 0.7), (0.5, 0.35, -2.5)] {
            let truth = straight_truth(x, y, heading);
            let frame = cam.render(&truth, None, 0.0, 0);
            let floor = rig::floor_map(&tank, &frame);
            let file = FishFile::prototype();
            let mut tracker = Tracker::new(
                floor,
                file.markers.unwrap(),
                tank.marker_height_m,
                file.fish.clone(),
            );
            let m = tracker.track(&frame);
            let pose = m.pose().unwrap_or_else(|| panic!("{m:?}"));
            let error_mm = (v(pose.head_m[0], pose.head_m[1]) - truth.centres_m[0]).norm() * 1e3;
            let heading_deg =
                robofish::model::angle::wrap_angle(pose.heading_rad - heading).to_degrees();
            eprintln!(
                "lens {with_lens}: ({x}, {y}, {heading}): {error_mm:.3} mm, {heading_deg:.3} deg, bend {:?}",
                pose.bend_rad
            );
            // Without the lens the point under the camera is taken at the image's centre: a
            // tilt t puts it off by H tan t, and the parallax correction off by h tan t (here
            // 5 cm x tan 0.02 = 1 mm).
            let allowed_mm = if with_lens { 0.3 } else { 1.5 };
            assert!(error_mm < allowed_mm, "{error_mm} mm");
            assert!(heading_deg.abs() < 0.2, "{heading_deg} deg");
            assert!(pose.bend_rad.is_some_and(|b| b.abs() < 0.01));
        }
    }
}

/// Markers mounted wrong make no fish: the head's tag turned by 180 degrees (so OpenCV's
/// tag36h11 images are against the AprilTag project's), the tail's turned, or the head and
/// tail ids swapped in the fish file. Each frame is lost with the reason, where before it was
/// found with the heading 180 degrees off and the tail ahead of the head.
#[test]
fn markers_mounted_turned_or_swapped_are_lost_with_the_reason() {
    use robofish::vision::pose::{Lost, Measurement};
    use std::f64::consts::PI;
    let cam = rig::synthetic_through(rig::camera_of(rig::lens()), Effects::none());
    let tank = rig::tank(true);
    let file = FishFile::prototype();
    let markers = file.markers.unwrap();
    let swapped = robofish::config::FishMarkers {
        head_tag: markers.tail_tag,
        tail_tag: markers.head_tag,
        ..markers
    };
    for heading in [0.0, 0.7, -2.5] {
        let straight = straight_truth(0.8, 0.45, heading);
        let turned = |link: usize| {
            let mut t = straight;
            t.angles_rad[link] += PI;
            t
        };
        for (what, truth, markers, want) in [
            ("the head's tag turned", turned(0), markers, Lost::TailAhead),
            (
                "the tail's tag turned",
                turned(2),
                markers,
                Lost::BendBeyondJoints,
            ),
            ("the ids swapped", straight, swapped, Lost::TailAhead),
        ] {
            let frame = cam.render(&truth, None, 0.0, 0);
            let floor = rig::floor_map(&tank, &frame);
            let mut tracker = Tracker::new(floor, markers, tank.marker_height_m, file.fish.clone());
            let m = tracker.track(&frame);
            assert!(
                matches!(m, Measurement::Lost { why, .. } if why == want),
                "{what} at {heading} rad: {m:?}"
            );
            assert!(want.likely_cause().is_some());
        }
        // Mounted right, the same frames make the fish.
        let frame = cam.render(&straight, None, 0.0, 0);
        let floor = rig::floor_map(&tank, &frame);
        let mut tracker = Tracker::new(floor, markers, tank.marker_height_m, file.fish.clone());
        assert!(tracker.track(&frame).pose().is_some());
    }
}
