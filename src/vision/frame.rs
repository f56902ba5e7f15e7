//! One camera frame: 8-bit grey (what marker detection reads), stamped with its time.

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
