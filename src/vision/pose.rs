//! From tag sightings to the fish's pose on the floor: where the head is, where it points, where
//! the tail is and how far the body is bent between them, each with how sure the sighting was.
//! A frame whose sightings do not make a fish (the head's tag missing, a tag of the wrong size
//! on the floor, the tail farther from the head than the fish is long, or where the joints
//! cannot put it: ahead of the head, or its tag turned further than they bend) is lost, never
//! a guess.

use super::detect::TagSighting;
use super::floor::FloorMap;
use crate::config::FishMarkers;
use crate::model::Fish;
use crate::model::angle::wrap_angle;
use nalgebra::Vector2;

/// A tag's size seen on the floor may differ from the fish file's by this fraction (blur and
/// the marker's height are in it) before the sighting is taken for something else.
pub const SIZE_TOLERANCE: f64 = 0.15;

/// One marker seen on the floor.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FloorTag {
    /// Its centre on the floor (m).
    pub centre_m: [f64; 2],
    /// Its `+x` axis's direction, counter-clockwise from `+X` (rad).
    pub angle_rad: f64,
    /// Its side on the floor (m).
    pub side_m: f64,
    /// The decoder's margin.
    pub decision_margin: f64,
}

/// The fish as the camera saw it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MeasuredPose {
    /// The frame's time (s).
    pub time_s: f64,
    /// The head link's centre on the floor (m).
    pub head_m: [f64; 2],
    /// The head's heading, counter-clockwise from `+X` (rad).
    pub heading_rad: f64,
    /// The tail link's centre and heading, when its tag was seen and fits.
    pub tail_m: Option<[f64; 2]>,
    /// The tail link's heading.
    pub tail_heading_rad: Option<f64>,
    /// `q_1 + q_2`, the body's bend from the head to the tail link (rad): what two markers
    /// measure of the joints.
    pub bend_rad: Option<f64>,
    /// The head tag as seen.
    pub head_tag: FloorTag,
    /// The tail tag as seen.
    pub tail_tag: Option<FloorTag>,
}

/// Why a frame gave no pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Lost {
    /// The head's tag was not among the sightings.
    NoHeadTag,
    /// The head's tag was seen at a size on the floor it does not have.
    HeadTagSize,
    /// The tail's tag was seen ahead of the head, or beside it further round than the joints
    /// can bend the body: the head's heading is wrong (its tag mounted turned, or the head and
    /// tail ids swapped), since a fish's tail is behind its head.
    TailAhead,
    /// The two tags disagree on the heading by more than the joints can bend: one tag is
    /// mounted turned (OpenCV's tag36h11 images are the AprilTag project's turned by 180
    /// degrees).
    BendBeyondJoints,
}

impl Lost {
    /// What it means, for the operator.
    pub fn describe(self) -> &'static str {
        match self {
            Lost::NoHeadTag => "the head's tag not seen",
            Lost::HeadTagSize => "the head's tag seen at a size it does not have",
            Lost::TailAhead => "the tail's tag ahead of the head, where the joints cannot put it",
            Lost::BendBeyondJoints => {
                "the two tags' headings further apart than the joints can bend the body"
            }
        }
    }

    /// The likely cause, where frames lost so say more of the markers than of the frame.
    pub fn likely_cause(self) -> Option<&'static str> {
        match self {
            Lost::TailAhead => Some(
                "the head's tag is likely mounted turned (by 180 degrees: OpenCV's tag36h11 \
                 images are the AprilTag project's turned so), or the head and tail ids are \
                 swapped in the fish file's [markers]",
            ),
            Lost::BendBeyondJoints => Some(
                "one of the tags is likely mounted turned (by 180 degrees: OpenCV's tag36h11 \
                 images are the AprilTag project's turned so)",
            ),
            Lost::NoHeadTag | Lost::HeadTagSize => None,
        }
    }
}

/// What one frame says of the fish.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub enum Measurement {
    Found(MeasuredPose),
    Lost { time_s: f64, why: Lost },
}

impl Measurement {
    /// The frame's time, s.
    pub fn time_s(&self) -> f64 {
        match self {
            Measurement::Found(p) => p.time_s,
            Measurement::Lost { time_s, .. } => *time_s,
        }
    }

    /// The pose, if the fish was found.
    pub fn pose(&self) -> Option<&MeasuredPose> {
        match self {
            Measurement::Found(p) => Some(p),
            Measurement::Lost { .. } => None,
        }
    }
}

/// A sighting on the floor at the markers' height.
pub fn on_floor(s: &TagSighting, floor: &FloorMap, height_m: f64) -> FloorTag {
    let corners: Vec<Vector2<f64>> = s
        .corners_px
        .iter()
        .map(|c| floor.floor_point(*c, height_m))
        .collect();
    let centre = corners.iter().fold(Vector2::zeros(), |a, c| a + c) / 4.0;
    let left = (corners[0] + corners[3]) / 2.0;
    let right = (corners[1] + corners[2]) / 2.0;
    let axis = right - left;
    let side = (0..4)
        .map(|i| (corners[(i + 1) % 4] - corners[i]).norm())
        .sum::<f64>()
        / 4.0;
    FloorTag {
        centre_m: [centre.x, centre.y],
        angle_rad: axis.y.atan2(axis.x),
        side_m: side,
        decision_margin: s.decision_margin,
    }
}

/// How far apart the two tags' centres can be: at most the fish straight, at least with both
/// joints at their limits bending the same way (a tail sighting outside is something else).
fn tag_distance_range_m(fish: &Fish, m: &FishMarkers) -> (f64, f64) {
    let [l0, l1, l2] = fish.links.map(|l| l.length_m);
    // From joint 1 back to the head tag, and from joint 2 to the tail tag.
    let a = l0 / 2.0 + m.head_tag_offset_m;
    let b = l2 / 2.0 - m.tail_tag_offset_m;
    let q = fish.joint_limit_rad;
    let j2 = Vector2::new(-l1 * q.cos(), l1 * q.sin());
    let tail = j2 + Vector2::new(-b * (2.0 * q).cos(), b * (2.0 * q).sin());
    let folded = (tail - Vector2::new(a, 0.0)).norm();
    let straight = a + l1 + b;
    (folded.min(straight) * 0.9, straight * 1.03)
}

/// How far round from straight behind the head the tail's tag can be seen from the head's
/// (rad), and how far the two tags' headings can differ: both joints at any angle within
/// their limit, with a tenth and 3 degrees more for the sightings' own error.
fn tail_bearing_and_bend_limits_rad(fish: &Fish, m: &FishMarkers) -> (f64, f64) {
    let [l0, l1, l2] = fish.links.map(|l| l.length_m);
    let q = fish.joint_limit_rad;
    let head_tag = Vector2::new(m.head_tag_offset_m, 0.0);
    let back = |angle: f64| -Vector2::new(angle.cos(), angle.sin());
    let mut bearing = 0f64;
    let steps = 10;
    for i in 0..=steps {
        for k in 0..=steps {
            let q1 = q * (2.0 * i as f64 / steps as f64 - 1.0);
            let q2 = q * (2.0 * k as f64 / steps as f64 - 1.0);
            let j1 = back(0.0) * (l0 / 2.0);
            let j2 = j1 + back(q1) * l1;
            let tail_tag = j2 + back(q1 + q2) * (l2 / 2.0 - m.tail_tag_offset_m);
            let d = tail_tag - head_tag;
            bearing = bearing.max(d.y.atan2(-d.x).abs());
        }
    }
    let allowance = |a: f64| 1.1 * a + 3f64.to_radians();
    (allowance(bearing), allowance(2.0 * q))
}

/// The pose from one frame's sightings.
pub fn pose_from(
    sightings: &[TagSighting],
    floor: &FloorMap,
    markers: &FishMarkers,
    marker_height_m: f64,
    fish: &Fish,
    time_s: f64,
) -> Measurement {
    let best = |id: u32| {
        sightings
            .iter()
            .filter(|s| s.id == id)
            .max_by(|a, b| a.decision_margin.total_cmp(&b.decision_margin))
    };
    let size_ok = |t: &FloorTag| (t.side_m / markers.tag_size_m - 1.0).abs() <= SIZE_TOLERANCE;
    let Some(head) = best(markers.head_tag) else {
        return Measurement::Lost {
            time_s,
            why: Lost::NoHeadTag,
        };
    };
    let head_tag = on_floor(head, floor, marker_height_m);
    if !size_ok(&head_tag) {
        return Measurement::Lost {
            time_s,
            why: Lost::HeadTagSize,
        };
    }
    let forward = |angle: f64| Vector2::new(angle.cos(), angle.sin());
    let heading = head_tag.angle_rad;
    let head_centre =
        Vector2::from(head_tag.centre_m) - forward(heading) * markers.head_tag_offset_m;
    let (near, far) = tag_distance_range_m(fish, markers);
    let tail_tag = best(markers.tail_tag)
        .map(|s| on_floor(s, floor, marker_height_m))
        .filter(|t| {
            let d = (Vector2::from(t.centre_m) - Vector2::from(head_tag.centre_m)).norm();
            size_ok(t) && d >= near && d <= far
        });
    // A tail seen where no bend of the joints puts it: the markers are wrong, not the frame.
    if let Some(t) = &tail_tag {
        let (bearing_limit, bend_limit) = tail_bearing_and_bend_limits_rad(fish, markers);
        let d = Vector2::from(t.centre_m) - Vector2::from(head_tag.centre_m);
        let (s, c) = heading.sin_cos();
        let along = c * d.x + s * d.y;
        let across = -s * d.x + c * d.y;
        if across.atan2(-along).abs() > bearing_limit {
            return Measurement::Lost {
                time_s,
                why: Lost::TailAhead,
            };
        }
        if wrap_angle(t.angle_rad - heading).abs() > bend_limit {
            return Measurement::Lost {
                time_s,
                why: Lost::BendBeyondJoints,
            };
        }
    }
    let tail = tail_tag.map(|t| {
        let centre = Vector2::from(t.centre_m) - forward(t.angle_rad) * markers.tail_tag_offset_m;
        let bend = wrap_angle(t.angle_rad - heading);
        ([centre.x, centre.y], t.angle_rad, bend)
    });
    Measurement::Found(MeasuredPose {
        time_s,
        head_m: [head_centre.x, head_centre.y],
        heading_rad: heading,
        tail_m: tail.map(|t| t.0),
        tail_heading_rad: tail.map(|t| t.1),
        bend_rad: tail.map(|t| t.2),
        head_tag,
        tail_tag,
    })
}
