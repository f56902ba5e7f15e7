//! Following the fish from frame to frame fast enough for the tank: the whole frame is searched
//! (decimated) only when the fish was lost; otherwise a window around each tag's last place. A
//! 1080p frame then costs two windows of a few hundred pixels: 10 ms on one core against 80 ms
//! for the whole frame (`cargo bench --bench camera`).

use super::detect::{TagDetector, TagSighting};
use super::floor::FloorMap;
use super::frame::Frame;
use super::pose::{Measurement, pose_from};
use crate::config::FishMarkers;
use crate::model::Fish;
use nalgebra::Vector2;

/// Decimation of a whole-frame search (quads found at half resolution, bits read at full).
pub const FULL_FRAME_DECIMATION: f32 = 2.0;
/// Decimation of a window's search: a 40 mm marker is 50 pixels across at 0.8 mm a pixel, 25
/// at half resolution, which the quad search finds; the edges are then refined, and the bits
/// decoded, at full resolution.
pub const WINDOW_DECIMATION: f32 = 2.0;
/// The window's margin around the last sightings, in tag sides: a fish at 1 m/s moves about a
/// tag's side a frame at 30 fps and 0.8 mm a pixel.
pub const WINDOW_MARGIN_SIDES: f64 = 3.0;

/// The tracker's state between frames.
pub struct Tracker {
    detector: TagDetector,
    floor: FloorMap,
    markers: FishMarkers,
    marker_height_m: f64,
    fish: Fish,
    /// The tags' pixels and sides in the last frame where the fish was found.
    last: Option<Vec<(Vector2<f64>, f64)>>,
}

impl Tracker {
    /// A tracker of `fish`'s `markers` (at `marker_height_m` above the floor) through `floor`.
    pub fn new(floor: FloorMap, markers: FishMarkers, marker_height_m: f64, fish: Fish) -> Self {
        Self {
            detector: TagDetector::new(),
            floor,
            markers,
            marker_height_m,
            fish,
            last: None,
        }
    }

    /// The fish in one frame.
    pub fn track(&mut self, frame: &Frame) -> Measurement {
        let sightings = match self.last.take() {
            Some(tags) => {
                let near = self.in_window(frame, &tags);
                if near.iter().any(|s| s.id == self.markers.head_tag) {
                    near
                } else {
                    self.detector.detect(frame, (0, 0), FULL_FRAME_DECIMATION)
                }
            }
            None => self.detector.detect(frame, (0, 0), FULL_FRAME_DECIMATION),
        };
        let m = pose_from(
            &sightings,
            &self.floor,
            &self.markers,
            self.marker_height_m,
            &self.fish,
            frame.time_s,
        );
        self.last = m.pose().map(|_| {
            sightings
                .iter()
                .filter(|s| s.id == self.markers.head_tag || s.id == self.markers.tail_tag)
                .map(|s| (s.centre_px, s.side_px()))
                .collect()
        });
        m
    }

    /// The tags found in a window around each tag's last place (one window a tag: the head's
    /// and the tail's are half a metre apart, and one box around both would be most of the
    /// fish), quads sought at [`WINDOW_DECIMATION`].
    fn in_window(&mut self, frame: &Frame, tags: &[(Vector2<f64>, f64)]) -> Vec<TagSighting> {
        let mut found = vec![];
        for (c, side) in tags {
            let r = side * (WINDOW_MARGIN_SIDES + 0.75);
            let left = (c.x - r).max(0.0) as usize;
            let top = (c.y - r).max(0.0) as usize;
            let right = ((c.x + r).max(0.0) as usize).min(frame.width);
            let bottom = ((c.y + r).max(0.0) as usize).min(frame.height);
            if right <= left + 8 || bottom <= top + 8 {
                continue;
            }
            let (l, t, crop) = frame.crop(left, top, right - left, bottom - top);
            found.extend(self.detector.detect(&crop, (l, t), WINDOW_DECIMATION));
        }
        found
    }

    /// The fish's markers' centres (pixels) in the last frame it was found in, or none after a
    /// loss.
    pub fn last_markers_px(&self) -> Vec<[f64; 2]> {
        self.last
            .iter()
            .flatten()
            .map(|(c, _)| [c.x, c.y])
            .collect()
    }

    /// The map from the image to the floor it tracks through.
    pub fn floor(&self) -> &FloorMap {
        &self.floor
    }
}
