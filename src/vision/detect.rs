//! Marker detection: AprilTag tag36h11 with the reference C library (`apriltag`, bundled and
//! built with `cc`). A decimated search of the whole frame, or a full-resolution search of a
//! window around where the markers were.

use super::frame::Frame;
use nalgebra::Vector2;

/// A tag found in a frame, in the frame's pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct TagSighting {
    pub id: u32,
    /// The tag's centre.
    pub centre_px: Vector2<f64>,
    /// The black border's corners, in the library's order (counter-clockwise in the image,
    /// from the tag's own lower left).
    pub corners_px: [Vector2<f64>; 4],
    /// The library's decoding margin (larger is surer).
    pub decision_margin: f64,
    /// Bits the decoder corrected.
    pub hamming: u32,
}

impl TagSighting {
    /// The tag's own `+x` axis in the image, as a unit vector (from the middle of its left edge
    /// to the middle of its right edge).
    pub fn x_axis_px(&self) -> Vector2<f64> {
        let c = &self.corners_px;
        let left = (c[0] + c[3]) / 2.0;
        let right = (c[1] + c[2]) / 2.0;
        (right - left).normalize()
    }

    /// The black border's mean side, in pixels.
    pub fn side_px(&self) -> f64 {
        let c = &self.corners_px;
        (0..4).map(|i| (c[(i + 1) % 4] - c[i]).norm()).sum::<f64>() / 4.0
    }
}

/// The least decoding margin a sighting must have (the library's own examples use 50 for
/// clean images; blur, noise and compression lower honest margins to 30 or so).
pub const MIN_DECISION_MARGIN: f64 = 25.0;

/// A tag36h11 detector. Not `Send` (it wraps the C library's detector): each thread that
/// detects makes its own.
pub struct TagDetector {
    detector: apriltag::Detector,
}

impl TagDetector {
    /// A detector that corrects at most one bit (a false tag then needs ten wrong bits).
    pub fn new() -> Self {
        let mut detector = apriltag::DetectorBuilder::new()
            .add_family_bits(apriltag::Family::tag_36h11(), 1)
            .build()
            .expect("a detector with one family builds");
        detector.set_thread_number(1);
        detector.set_refine_edges(true);
        Self { detector }
    }

    /// The tags in `frame` (the part from `left`, `top` if it is a crop of a larger one, whose
    /// pixels the sightings are given in), quads sought at `1 / decimation` of the resolution
    /// (bits decoded at full resolution), kept if they decode with a margin of at least
    /// [`MIN_DECISION_MARGIN`].
    pub fn detect(
        &mut self,
        frame: &Frame,
        offset: (usize, usize),
        decimation: f32,
    ) -> Vec<TagSighting> {
        use super::frame::{MAX_FRAME_PIXELS, MAX_FRAME_SIDE_PX, MIN_FRAME_SIDE_PX};
        // The C library crashes on a frame under 3 pixels a side and aborts at 32768: a frame
        // (or a crop at the image's edge) outside the tracked sizes holds no tag it could read.
        let side_ok = |s: usize| (MIN_FRAME_SIDE_PX..=MAX_FRAME_SIDE_PX).contains(&s);
        if !side_ok(frame.width)
            || !side_ok(frame.height)
            || frame.width * frame.height > MAX_FRAME_PIXELS
            || frame.pixels.len() != frame.width * frame.height
        {
            return vec![];
        }
        // The quads are sought in the decimated image: never let it fall under the least side.
        let smaller_side = frame.width.min(frame.height) as f32;
        let decimation = decimation.clamp(1.0, (smaller_side / MIN_FRAME_SIDE_PX as f32).max(1.0));
        let Ok(mut image) =
            apriltag::Image::zeros_with_stride(frame.width, frame.height, frame.width)
        else {
            return vec![];
        };
        let stride = image.stride();
        {
            let buf = image.as_slice_mut();
            for y in 0..frame.height {
                buf[y * stride..y * stride + frame.width]
                    .copy_from_slice(&frame.pixels[y * frame.width..(y + 1) * frame.width]);
            }
        }
        self.detector.set_decimation(decimation);
        let (dx, dy) = (offset.0 as f64, offset.1 as f64);
        self.detector
            .detect(&image)
            .into_iter()
            .filter(|d| f64::from(d.decision_margin()) >= MIN_DECISION_MARGIN)
            .map(|d| {
                let c = d.center();
                let k = d.corners();
                TagSighting {
                    id: d.id() as u32,
                    centre_px: Vector2::new(c[0] + dx, c[1] + dy),
                    corners_px: k.map(|p| Vector2::new(p[0] + dx, p[1] + dy)),
                    decision_margin: f64::from(d.decision_margin()),
                    hamming: d.hamming() as u32,
                }
            })
            .collect()
    }
}

impl Default for TagDetector {
    fn default() -> Self {
        Self::new()
    }
}
