//! AprilTag tag36h11 markers as the reference library defines them: its own image of each tag
//! (`apriltag_to_image`, one pixel a cell), which the synthetic camera draws and the detector
//! then reads, so the two can never disagree about a bit.
//!
//! A tag36h11 image is 10 x 10 cells: a white ring, a black border 8 cells wide, and 6 x 6 data
//! bits. A tag's *size* is the width of its black border (8 cells), as AprilTag measures it; the
//! whole printed square with the white ring is 10/8 of that.

/// Cells across a tag's image, white ring included.
pub const TOTAL_CELLS: usize = 10;
/// Cells across the black border: the tag's size.
pub const BORDER_CELLS: usize = 8;
/// Codes in the family.
pub const TAG36H11_CODES: u32 = 587;

/// A tag's cells, row by row from the top of the printed tag: true is white.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TagImage {
    pub id: u32,
    pub cells: [[bool; TOTAL_CELLS]; TOTAL_CELLS],
}

/// The tag36h11 tag of `id`, from the library; `None` beyond the family's 587 codes.
pub fn tag36h11(id: u32) -> Option<TagImage> {
    if id >= TAG36H11_CODES {
        return None;
    }
    // SAFETY: the family is created, read and destroyed here; the image it returns is owned
    // here, read within its width, height and stride, and destroyed.
    unsafe {
        let family = apriltag_sys::tag36h11_create();
        if family.is_null() {
            return None;
        }
        let image = apriltag_sys::apriltag_to_image(family, id as i32);
        let mut cells = [[false; TOTAL_CELLS]; TOTAL_CELLS];
        let ok = !image.is_null()
            && (*image).width as usize == TOTAL_CELLS
            && (*image).height as usize == TOTAL_CELLS;
        if ok {
            let stride = (*image).stride as usize;
            for (y, row) in cells.iter_mut().enumerate() {
                for (x, cell) in row.iter_mut().enumerate() {
                    *cell = *(*image).buf.add(y * stride + x) > 127;
                }
            }
        }
        if !image.is_null() {
            apriltag_sys::image_u8_destroy(image);
        }
        apriltag_sys::tag36h11_destroy(family);
        ok.then_some(TagImage { id, cells })
    }
}

impl TagImage {
    /// Whether the point `(u, v)` of the tag, in units of its size (the black border spans
    /// `-0.5..0.5` on both axes, `u` to the tag's right, `v` to its top), is white; outside the
    /// printed square (with its white ring) it is `None`.
    pub fn white_at(&self, u: f64, v: f64) -> Option<bool> {
        let cells = BORDER_CELLS as f64;
        let half = TOTAL_CELLS as f64 / 2.0;
        let x = u * cells + half;
        let y = half - v * cells;
        if !(0.0..TOTAL_CELLS as f64).contains(&x) || !(0.0..TOTAL_CELLS as f64).contains(&y) {
            return None;
        }
        Some(self.cells[y as usize][x as usize])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tags_have_a_white_ring_a_black_border_and_differ() {
        let a = tag36h11(0).unwrap();
        let b = tag36h11(1).unwrap();
        assert_ne!(a.cells, b.cells);
        for i in 0..TOTAL_CELLS {
            assert!(a.cells[0][i] && a.cells[TOTAL_CELLS - 1][i]);
            assert!(a.cells[i][0] && a.cells[i][TOTAL_CELLS - 1]);
        }
        for i in 1..TOTAL_CELLS - 1 {
            assert!(!a.cells[1][i] && !a.cells[TOTAL_CELLS - 2][i]);
        }
        assert!(tag36h11(TAG36H11_CODES).is_none());
        assert_eq!(a.white_at(0.0, 0.7), None);
        assert_eq!(a.white_at(0.45, 0.0), Some(false));
    }
}
