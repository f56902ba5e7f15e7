//! A V4L2 camera (`--camera /dev/video0`), read with the pure-Rust `linuxvideo` crate: MJPEG
//! (what a USB webcam gives at 1080p and its full frame rate) decoded with `zune-jpeg`, or YUYV
//! (the Y plane taken, its limited range spread to the full 0-255). Each frame's time is the
//! host's monotonic clock when it is dequeued, from the moment the camera was opened (the
//! crate does not hand on the driver's own buffer timestamps; a UVC driver stamps them on the
//! same monotonic clock when the frame arrives, so the two differ by the driver's latency).

use super::{FrameSource, SourceError};
use crate::vision::frame::Frame;
use std::path::Path;
use std::time::Instant;

/// The size asked of the camera; the driver gives the nearest it has.
pub const WANTED_SIZE_PX: (u32, u32) = (1920, 1080);
/// Frames marked corrupt in a row after which the camera is taken as broken (a second at
/// 30 fps).
const MAX_CORRUPT_IN_A_ROW: usize = 30;

/// How the camera's frames are laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PixelLayout {
    /// YUYV 4:2:2, `bytes_per_line` a row.
    Yuyv { bytes_per_line: usize },
    /// A JPEG a frame.
    Mjpeg,
}

/// A camera streaming frames.
pub struct V4l2Camera {
    stream: linuxvideo::stream::ReadStream,
    path: String,
    card: String,
    width: usize,
    height: usize,
    layout: PixelLayout,
    opened: Instant,
    next: u64,
}

impl V4l2Camera {
    /// Opens the camera at `path`, asks for MJPEG at [`WANTED_SIZE_PX`] and starts it.
    pub fn open(path: &Path) -> Result<Self, SourceError> {
        let shown = path.display().to_string();
        let refuse = |why: String| SourceError::NotACamera {
            path: shown.clone(),
            why,
        };
        let device = linuxvideo::Device::open(path).map_err(|e| {
            refuse(format!(
                "not a V4L2 camera ({e}); expected a video capture device such as /dev/video0 \
                 (`v4l2-ctl --list-devices` lists them)"
            ))
        })?;
        let caps = device
            .capabilities()
            .map_err(|e| refuse(format!("its capabilities cannot be read: {e}")))?;
        let card = caps.card().to_string();
        let flags = caps.device_capabilities();
        use linuxvideo::CapabilityFlags;
        if !flags.contains(CapabilityFlags::VIDEO_CAPTURE) {
            return Err(refuse(format!(
                "{card} does not capture video (a metadata node, an output, a radio?): give \
                 the camera's capture node"
            )));
        }
        if !flags.contains(CapabilityFlags::STREAMING) {
            return Err(refuse(format!(
                "{card} has no streaming I/O, which robofish reads cameras with"
            )));
        }
        use linuxvideo::format::{PixFormat, PixelFormat};
        let capture = device
            .video_capture(PixFormat::new(
                WANTED_SIZE_PX.0,
                WANTED_SIZE_PX.1,
                PixelFormat::MJPG,
            ))
            .map_err(|e| refuse(format!("{card}: its format cannot be set: {e}")))?;
        let format = capture.format();
        let (width, height) = (format.width() as usize, format.height() as usize);
        crate::vision::frame::check_frame_size(width as u64, height as u64)
            .map_err(|why| refuse(format!("{card}: {why}")))?;
        let pixel_format = format.pixel_format();
        let layout = if pixel_format == PixelFormat::MJPG || pixel_format == PixelFormat::JPEG {
            PixelLayout::Mjpeg
        } else if pixel_format == PixelFormat::YUYV {
            PixelLayout::Yuyv {
                bytes_per_line: format.bytes_per_line() as usize,
            }
        } else {
            return Err(refuse(format!(
                "{card} gives {pixel_format}, and robofish reads MJPEG and YUYV cameras"
            )));
        };
        let stream = capture
            .into_stream()
            .map_err(|e| refuse(format!("{card}: it does not start streaming: {e}")))?;
        Ok(Self {
            stream,
            path: shown,
            card,
            width,
            height,
            layout,
            opened: Instant::now(),
            next: 0,
        })
    }
}

impl FrameSource for V4l2Camera {
    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
        let (width, height, layout) = (self.width, self.height, self.layout);
        let frames = self.next;
        let broken = |path: &str, why: String| SourceError::VideoBroken {
            path: path.to_string(),
            frames,
            why,
        };
        // A frame the driver marks as corrupt is passed over (a lost frame to the tracker,
        // never a wrong one); a run of them is a camera that no longer works.
        for _ in 0..MAX_CORRUPT_IN_A_ROW {
            let decoded = self
                .stream
                .dequeue(|buf| {
                    if buf.is_error() {
                        return Ok(None);
                    }
                    Ok(Some(match layout {
                        PixelLayout::Yuyv { bytes_per_line } => {
                            grey_from_yuyv(&buf, width, height, bytes_per_line)
                        }
                        PixelLayout::Mjpeg => grey_from_jpeg(&buf, width, height),
                    }))
                })
                .map_err(|e| broken(&self.path, format!("the camera stopped: {e}")))?;
            let time_s = self.opened.elapsed().as_secs_f64();
            let Some(pixels) = decoded else {
                continue;
            };
            let pixels = pixels.map_err(|why| broken(&self.path, why))?;
            self.next += 1;
            return Ok(Some(Frame {
                width,
                height,
                pixels,
                time_s,
                index: frames,
            }));
        }
        Err(broken(
            &self.path,
            format!(
                "{MAX_CORRUPT_IN_A_ROW} frames in a row the driver marked as corrupt (a USB \
                 bandwidth or cable problem?)"
            ),
        ))
    }

    fn size_px(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    fn describe(&self) -> String {
        format!(
            "{} ({}, {}x{} {})",
            self.path,
            self.card,
            self.width,
            self.height,
            match self.layout {
                PixelLayout::Mjpeg => "MJPEG",
                PixelLayout::Yuyv { .. } => "YUYV",
            }
        )
    }
}

/// The grey of a YUYV 4:2:2 frame: its Y samples (every other byte), their limited range
/// (16 to 235, as V4L2 gives YUV by default) spread to 0 to 255.
pub fn grey_from_yuyv(
    data: &[u8],
    width: usize,
    height: usize,
    bytes_per_line: usize,
) -> Result<Vec<u8>, String> {
    let line = bytes_per_line.max(2 * width);
    if width == 0 || height == 0 {
        return Err(format!(
            "a camera that says its frames are {width}x{height}"
        ));
    }
    if data.len() < line * (height - 1) + 2 * width {
        return Err(format!(
            "a YUYV frame of {} bytes, short of {width}x{height} ({} bytes a line)",
            data.len(),
            line
        ));
    }
    let mut out = Vec::with_capacity(width * height);
    for y in 0..height {
        let row = &data[y * line..y * line + 2 * width];
        out.extend(row.iter().step_by(2).map(|&v| full_range(v)));
    }
    Ok(out)
}

/// A limited-range luma sample on the full range.
fn full_range(y: u8) -> u8 {
    ((f64::from(y) - 16.0) * 255.0 / 219.0)
        .round()
        .clamp(0.0, 255.0) as u8
}

/// The grey of one MJPEG frame (its luma, decoded; a frame of another size than the camera
/// said is refused).
pub fn grey_from_jpeg(data: &[u8], width: usize, height: usize) -> Result<Vec<u8>, String> {
    use zune_jpeg::JpegDecoder;
    use zune_jpeg::zune_core::bytestream::ZCursor;
    use zune_jpeg::zune_core::colorspace::ColorSpace;
    use zune_jpeg::zune_core::options::DecoderOptions;
    // Strict: a frame cut short is an error, not a picture padded out with grey.
    let options = DecoderOptions::default()
        .set_strict_mode(true)
        .jpeg_set_out_colorspace(ColorSpace::Luma);
    let mut decoder = JpegDecoder::new_with_options(ZCursor::new(data), options);
    let pixels = decoder
        .decode()
        .map_err(|e| format!("a frame that is not a JPEG the decoder reads: {e:?}"))?;
    let info = decoder.info().ok_or("a JPEG with no size")?;
    let (w, h) = (usize::from(info.width), usize::from(info.height));
    if (w, h) != (width, height) || pixels.len() != w * h {
        return Err(format!(
            "a {w}x{h} JPEG from a camera set to {width}x{height}"
        ));
    }
    Ok(pixels)
}
