//! An image file (PNG or JPEG) read as a grey frame. Its declared size is checked against the
//! sizes robofish tracks before a pixel is decoded, and the decoder is held to a memory bound:
//! a small file can declare an image of gigabytes (a 390 KB PNG of 20000 x 20000 grey).

use super::frame::{Frame, MAX_FRAME_PIXELS, MAX_FRAME_SIDE_PX, check_frame_size};
use std::path::Path;

/// The most memory the decoder may take for one image: four bytes a pixel of the largest frame
/// (an RGBA PNG), and a little for its working buffers.
const MAX_DECODE_BYTES: u64 = 4 * MAX_FRAME_PIXELS as u64 + (64 << 20);

/// A reader of the image at `path`; `limited`: held to the tracked frames' sizes and memory.
fn reader(
    path: &Path,
    limited: bool,
) -> Result<image::ImageReader<std::io::BufReader<std::fs::File>>, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("it is not a regular file (a folder, a pipe or a device)".into());
    }
    let mut reader = image::ImageReader::open(path)
        .and_then(|r| r.with_guessed_format())
        .map_err(|e| e.to_string())?;
    if !limited {
        return Ok(reader);
    }
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_FRAME_SIDE_PX as u32);
    limits.max_image_height = Some(MAX_FRAME_SIDE_PX as u32);
    limits.max_alloc = Some(MAX_DECODE_BYTES);
    reader.limits(limits);
    Ok(reader)
}

/// The size the image file at `path` declares, `(width, height)`, checked against the frames
/// robofish tracks; nothing is decoded.
pub fn dimensions(path: &Path) -> Result<(u32, u32), String> {
    let (w, h) = reader(path, false)?
        .into_dimensions()
        .map_err(|e| format!("not an image that can be read: {e}"))?;
    check_frame_size(u64::from(w), u64::from(h))?;
    Ok((w, h))
}

/// The image at `path` in grey, its size checked before it is decoded.
pub fn read_grey(path: &Path) -> Result<Frame, String> {
    dimensions(path)?;
    let image = reader(path, true)?
        .decode()
        .map_err(|e| format!("not an image that can be read: {e}"))?;
    let (w, h) = (image.width() as usize, image.height() as usize);
    Ok(Frame {
        width: w,
        height: h,
        pixels: image.to_luma8().into_raw(),
        time_s: 0.0,
        index: 0,
    })
}
