//! Following the fish from frame to frame fast enough for the tank: the whole frame is searched
//! (decimated) only when the fish was lost; otherwise a window around each tag's last place. A
//! 1080p frame then costs two windows of a few hundred pixels: 10 ms on one core against 80 ms
//! for the whole frame (`cargo bench --bench camera`).

use super::detect::{TagDetector, TagSighting};
use super::floor::FloorMap;
use super::frame::Frame;
use super::pose::{Lost, Measurement, pose_from};
use crate::config::FishMarkers;
use crate::model::Fish;
use nalgebra::Vector2;

/// Decimation of a whole-frame search (quads found at half resolution, bits read at full).
pub const FULL_FRAME_DECIMATION: f32 = 2.0;
/// Decimation of a window's search: a 40 mm marker is 50 pixels across at 0.8 mm a pixel, 25
/// at half resolution, which the quad search finds; the edges are then refined, and the bits
/// decoded, at full resolution.
pub const WINDOW_DECIMATION: f32 = 2.0;
/// Quads are sought at half resolution only where a marker is at least this many pixels
/// across (12 at half resolution: the dry-run tank's 31-pixel markers are found at half
/// resolution in every frame); a smaller one is sought at full resolution.
pub const DECIMATE_FROM_SIDE_PX: f64 = 24.0;

/// The frame rate the window's margin is made for: frames further apart (a slow camera, a
/// frame dropped) widen it in proportion, up to [`MAX_GAP_FRAMES`] times.
pub const MARGIN_FPS: f64 = 30.0;
pub const MAX_GAP_FRAMES: f64 = 4.0;

/// The decimation for a marker `side_px` across.
fn decimation_for(side_px: f64, decimated: f32) -> f32 {
    if side_px >= DECIMATE_FROM_SIDE_PX {
        decimated
    } else {
        1.0
    }
}

/// The window's margin around the last sightings, in tag sides: a fish at 1 m/s moves about a
/// tag's side a frame at 30 fps and 0.8 mm a pixel.
pub const WINDOW_MARGIN_SIDES: f64 = 3.0;

/// A marker's window stays at its last sighting for this many frames after it was last seen
/// (half a second at 30 fps), its margin widened: the tail's tag hidden by a reflection for a
/// few frames is sought where it was, not given up.
pub const MAX_WINDOW_AGE_FRAMES: u32 = 15;
/// While the head is followed and the tail's tag is not, the tail's reach around the head is
/// searched for it every this many frames (twice a second at 30 fps: a few ms a frame on
/// average).
pub const TAIL_SEARCH_EVERY_FRAMES: u32 = 15;

/// Where a marker was last seen.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LastSeen {
    id: u32,
    centre_px: Vector2<f64>,
    side_px: f64,
    /// Frames since it was seen there.
    age: u32,
    /// The frame's time when it was seen there, s.
    seen_s: f64,
}

/// The tracker's state between frames.
pub struct Tracker {
    detector: TagDetector,
    floor: FloorMap,
    markers: FishMarkers,
    marker_height_m: f64,
    fish: Fish,
    /// The fish's markers where they were last seen, while the fish is followed (empty after a
    /// loss: the next frame is searched whole).
    last: Vec<LastSeen>,
    /// Frames since the tail's tag was last part of a pose.
    without_tail: u32,
    /// The markers' side in the image's middle, pixels.
    expected_side_px: f64,
    /// Whether the markers are in doubt.
    doubt: MarkerDoubt,
}

/// Frames in a row lost for the markers before the head alone is doubted too.
pub const DOUBT_AFTER_FRAMES: u32 = 3;

/// Frames in a row whose tail was seen where the joints cannot put it, and why: from
/// [`DOUBT_AFTER_FRAMES`] on, a frame without the tail is lost for the same reason until a
/// tail fits again, since its head alone cannot show that its tag is mounted turned.
#[derive(Clone, Copy, Debug, Default)]
pub struct MarkerDoubt {
    frames: u32,
    why: Option<Lost>,
}

impl MarkerDoubt {
    /// `m`, lost too where the markers are in doubt and it has no tail to clear them.
    pub fn judge(&mut self, m: Measurement) -> Measurement {
        match &m {
            Measurement::Lost { why, .. } if why.likely_cause().is_some() => {
                self.frames += 1;
                self.why = Some(*why);
                m
            }
            Measurement::Found(p) if p.tail_m.is_some() => {
                *self = Self::default();
                m
            }
            Measurement::Found(p) => match self.why {
                Some(why) if self.frames >= DOUBT_AFTER_FRAMES => Measurement::Lost {
                    time_s: p.time_s,
                    why,
                },
                _ => m,
            },
            Measurement::Lost { .. } => m,
        }
    }
}

impl Tracker {
    /// A tracker of `fish`'s `markers` (at `marker_height_m` above the floor) through `floor`.
    pub fn new(floor: FloorMap, markers: FishMarkers, marker_height_m: f64, fish: Fish) -> Self {
        let (w, h) = floor.image_size_px;
        let middle = Vector2::new(f64::from(w) / 2.0, f64::from(h) / 2.0);
        let step_px = 10.0;
        let metres_per_px = (floor
            .floor_point(middle + Vector2::new(step_px, 0.0), marker_height_m)
            - floor.floor_point(middle, marker_height_m))
        .norm()
            / step_px;
        let expected_side_px = markers.tag_size_m / metres_per_px.max(1e-9);
        Self {
            expected_side_px,
            detector: TagDetector::new(),
            floor,
            markers,
            marker_height_m,
            fish,
            last: vec![],
            without_tail: 0,
            doubt: MarkerDoubt::default(),
        }
    }

    /// The fish in one frame.
    pub fn track(&mut self, frame: &Frame) -> Measurement {
        let head = self.markers.head_tag;
        let tail_window = self.last.iter().any(|t| t.id == self.markers.tail_tag);
        let sightings = if self.last.is_empty() {
            self.whole_frame(frame)
        } else {
            let last = std::mem::take(&mut self.last);
            let near = self.in_window(frame, &last);
            self.last = last;
            let tail_due = !tail_window
                && self.without_tail > 0
                && self.without_tail.is_multiple_of(TAIL_SEARCH_EVERY_FRAMES);
            match near.iter().find(|s| s.id == head).cloned() {
                None => self.whole_frame(frame),
                Some(head_seen) if tail_due => {
                    let mut sightings = near;
                    let tail = self.within_reach_of(frame, &head_seen);
                    sightings.extend(tail.into_iter().filter(|s| s.id != head));
                    sightings
                }
                Some(_) => near,
            }
        };
        let m = pose_from(
            &sightings,
            &self.floor,
            &self.markers,
            self.marker_height_m,
            &self.fish,
            frame.time_s,
        );
        self.remember(&sightings, &m);
        self.doubt.judge(m)
    }

    fn whole_frame(&mut self, frame: &Frame) -> Vec<TagSighting> {
        let decimation = decimation_for(self.expected_side_px, FULL_FRAME_DECIMATION);
        self.detector.detect(frame, (0, 0), decimation)
    }

    /// The tags found within the tail's reach of the head seen at `head`: a square about it of
    /// the farthest the tail's tag can be from the head's (the joints bent either way), at the
    /// scale the head's tag gives. A tail lost for longer than its window is kept is sought
    /// there, a fifteenth of a 5.1 x 3.8 m floor's image: a whole frame of it takes the camera's
    /// thread 0.6 s, in which the closed loop has no pose.
    fn within_reach_of(&mut self, frame: &Frame, head: &TagSighting) -> Vec<TagSighting> {
        let [head_link, body_link, tail_link] = self.fish.links.each_ref().map(|l| l.length_m);
        let reach_m = 0.5 * head_link
            + self.markers.head_tag_offset_m
            + body_link
            + (0.5 * tail_link - self.markers.tail_tag_offset_m).max(0.0);
        let px_per_m = head.side_px() / self.markers.tag_size_m.max(1e-9);
        let r = px_per_m * (reach_m + 2.0 * self.markers.tag_size_m);
        let decimation = decimation_for(self.expected_side_px, FULL_FRAME_DECIMATION);
        self.detect_in_square(frame, head.centre_px, r, decimation)
    }

    /// The tags in the square of half-side `half_px` about `centre_px`, cut to the frame;
    /// none where that leaves too little to hold a tag.
    fn detect_in_square(
        &mut self,
        frame: &Frame,
        centre_px: Vector2<f64>,
        half_px: f64,
        decimation: f32,
    ) -> Vec<TagSighting> {
        let c = centre_px;
        let left = (c.x - half_px).max(0.0) as usize;
        let top = (c.y - half_px).max(0.0) as usize;
        let right = ((c.x + half_px).max(0.0) as usize).min(frame.width);
        let bottom = ((c.y + half_px).max(0.0) as usize).min(frame.height);
        if right <= left + 8 || bottom <= top + 8 {
            return vec![];
        }
        let (l, t, crop) = frame.crop(left, top, right - left, bottom - top);
        self.detector.detect(&crop, (l, t), decimation)
    }

    /// The markers of a pose where they were seen; those of the last frames kept a while.
    fn remember(&mut self, sightings: &[TagSighting], m: &Measurement) {
        let Some(pose) = m.pose() else {
            self.last.clear();
            self.without_tail = 0;
            return;
        };
        let used = [
            Some(self.markers.head_tag),
            pose.tail_tag.map(|_| self.markers.tail_tag),
        ];
        let mut next: Vec<LastSeen> = used
            .iter()
            .flatten()
            .filter_map(|id| {
                let s = sightings
                    .iter()
                    .filter(|s| s.id == *id)
                    .max_by(|a, b| a.decision_margin.total_cmp(&b.decision_margin))?;
                Some(LastSeen {
                    id: *id,
                    centre_px: s.centre_px,
                    side_px: s.side_px(),
                    age: 0,
                    seen_s: m.time_s(),
                })
            })
            .collect();
        for old in &self.last {
            if !next.iter().any(|n| n.id == old.id) && old.age < MAX_WINDOW_AGE_FRAMES {
                next.push(LastSeen {
                    age: old.age + 1,
                    ..*old
                });
            }
        }
        self.without_tail = if pose.tail_tag.is_some() {
            0
        } else {
            self.without_tail + 1
        };
        self.last = next;
    }

    /// The tags found in a window around each marker's last place (one window a marker: the
    /// head's and the tail's are half a metre apart, and one box around both would be most of
    /// the fish), quads sought at [`WINDOW_DECIMATION`]. A marker not seen for a frame or two
    /// has a margin twice or three times as wide.
    fn in_window(&mut self, frame: &Frame, tags: &[LastSeen]) -> Vec<TagSighting> {
        let mut found = vec![];
        for t in tags {
            let (c, side) = (t.centre_px, t.side_px);
            let gap_frames = ((frame.time_s - t.seen_s) * MARGIN_FPS).clamp(1.0, MAX_GAP_FRAMES);
            let widen = f64::from(1 + t.age.min(2)).max(gap_frames);
            let r = side * (WINDOW_MARGIN_SIDES * widen + 0.75);
            let decimation = decimation_for(side, WINDOW_DECIMATION);
            found.extend(self.detect_in_square(frame, c, r, decimation));
        }
        found
    }

    /// The fish's markers' centres (pixels) seen in the last frame, or none after a loss.
    pub fn last_markers_px(&self) -> Vec<[f64; 2]> {
        self.last
            .iter()
            .filter(|t| t.age == 0)
            .map(|t| [t.centre_px.x, t.centre_px.y])
            .collect()
    }

    /// The map from the image to the floor it tracks through.
    pub fn floor(&self) -> &FloorMap {
        &self.floor
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::pose::{FloorTag, MeasuredPose};

    fn found(time_s: f64, with_tail: bool) -> Measurement {
        let tag = FloorTag {
            centre_m: [1.0, 1.0],
            angle_rad: 0.0,
            side_m: 0.04,
            decision_margin: 100.0,
        };
        Measurement::Found(MeasuredPose {
            time_s,
            head_m: [1.0, 1.0],
            heading_rad: 0.0,
            tail_m: with_tail.then_some([0.5, 1.0]),
            tail_heading_rad: with_tail.then_some(0.0),
            bend_rad: with_tail.then_some(0.0),
            head_tag: tag,
            tail_tag: with_tail.then_some(tag),
        })
    }

    fn lost(time_s: f64, why: Lost) -> Measurement {
        Measurement::Lost { time_s, why }
    }

    #[test]
    fn after_a_few_frames_with_the_tail_where_it_cannot_be_the_head_alone_is_doubted_too() {
        let mut d = MarkerDoubt::default();
        // Two such frames: a head alone is still taken.
        for t in 0..2 {
            d.judge(lost(f64::from(t), Lost::TailAhead));
        }
        assert!(d.judge(found(2.0, false)).pose().is_some());
        // A third: from now on a head alone is lost for the same reason...
        d.judge(lost(3.0, Lost::TailAhead));
        assert_eq!(d.judge(found(4.0, false)), lost(4.0, Lost::TailAhead));
        // ... and a missing head tag is not the markers' fault: it leaves the doubt as it is.
        assert_eq!(
            d.judge(lost(5.0, Lost::NoHeadTag)),
            lost(5.0, Lost::NoHeadTag)
        );
        assert_eq!(d.judge(found(6.0, false)), lost(6.0, Lost::TailAhead));
        // A tail where it can be clears it.
        assert!(d.judge(found(7.0, true)).pose().is_some());
        assert!(d.judge(found(8.0, false)).pose().is_some());
    }
}
