//! One camera frame: 8-bit grey (what marker detection reads), stamped with its time; and the
//! sizes of frame robofish tracks, checked at every source before a frame is decoded, and again
//! before the AprilTag library sees it (which crashes on a frame under 3 pixels a side, and
//! aborts on one of 32768 or more).

/// The least width and height of a frame tracked: no tag fits in less (the smallest a tag36h11
/// decodes at is about 10 pixels across), and the detector's thresholding tiles need it.
pub const MIN_FRAME_SIDE_PX: usize = 16;
/// The largest width and height of a frame tracked (an 8K camera is 7680 x 4320); the detector
/// itself refuses 32768.
pub const MAX_FRAME_SIDE_PX: usize = 16_384;
/// The most pixels a frame may have: 40 megapixels (an 8K frame is 33); the detector's working
/// images are several times that in memory.
pub const MAX_FRAME_PIXELS: usize = 40_000_000;

/// Whether a frame of `width` x `height` pixels is one robofish tracks; the error says its size
/// and what is allowed.
pub fn check_frame_size(width: u64, height: u64) -> Result<(), String> {
    let (lo, hi) = (MIN_FRAME_SIDE_PX as u64, MAX_FRAME_SIDE_PX as u64);
    let side_ok = |s: u64| (lo..=hi).contains(&s);
    if !side_ok(width) || !side_ok(height) || width * height > MAX_FRAME_PIXELS as u64 {
        return Err(format!(
            "its frames are {width}x{height} px; frames of {lo} to {hi} px a side and at most \
             {} megapixels are tracked",
            MAX_FRAME_PIXELS / 1_000_000
        ));
    }
    Ok(())
}

/// The slowest frame rate taken: a frame a minute and a half (a time-lapse camera); slower
/// would put a frame's time past what the track's seconds can hold exactly.
pub const MIN_FPS: f64 = 0.01;
/// The fastest frame rate taken (a high-speed camera).
pub const MAX_FPS: f64 = 10_000.0;

/// Whether `fps` is a frame rate robofish takes; the error says what is allowed.
pub fn check_fps(fps: f64) -> Result<(), String> {
    if fps.is_finite() && (MIN_FPS..=MAX_FPS).contains(&fps) {
        Ok(())
    } else {
        Err(format!(
            "a frame rate is from {MIN_FPS} to {MAX_FPS} frames a second"
        ))
    }
}

/// A grey image, row by row, no padding.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub width: usize,
    pub height: usize,
    /// `width * height` grey levels, row-major from the top-left.
    pub pixels: Vec<u8>,
    /// When it was taken, in seconds: the video's own frame time, the camera's timestamp, or the
    /// host's monotonic clock at dequeue.
    pub time_s: f64,
    /// Its number in its source, from 0.
    pub index: u64,
}

impl Frame {
    /// A frame of one grey level.
    pub fn filled(width: usize, height: usize, level: u8) -> Self {
        Self {
            width,
            height,
            pixels: vec![level; width * height],
            time_s: 0.0,
            index: 0,
        }
    }

    /// The grey level at column `x`, row `y`.
    pub fn at(&self, x: usize, y: usize) -> u8 {
        self.pixels[y * self.width + x]
    }

    /// A rectangle of it (clipped to the frame): `(left, top, the crop)`.
    pub fn crop(
        &self,
        left: usize,
        top: usize,
        width: usize,
        height: usize,
    ) -> (usize, usize, Frame) {
        let left = left.min(self.width);
        let top = top.min(self.height);
        let width = width.min(self.width - left);
        let height = height.min(self.height - top);
        let mut pixels = Vec::with_capacity(width * height);
        for y in top..top + height {
            let row = y * self.width;
            pixels.extend_from_slice(&self.pixels[row + left..row + left + width]);
        }
        (
            left,
            top,
            Frame {
                width,
                height,
                pixels,
                time_s: self.time_s,
                index: self.index,
            },
        )
    }
}
