//! What a USB webcam sends, MJPEG and YUYV 4:2:2, made by the real FFmpeg from a synthetic
//! 1080p frame: the V4L2 source's readers give back the grey FFmpeg itself decodes from them,
//! and the fish tracked from it is where the original frame puts it. A frame that is short,
//! of another size or not a JPEG is an error, never a panic.

mod common;

use common::camera_rig::{self as rig, rendered, scene};
use common::ffmpeg;
use robofish::config::FishFile;
use robofish::vision::Frame;
use robofish::vision::film::{Manoeuvre, film};
use robofish::vision::source::v4l2::{grey_from_jpeg, grey_from_yuyv};
use robofish::vision::tracker::Tracker;
use std::path::Path;

/// A frame of the rig, and its grey written raw.
fn a_frame(dir: &Path) -> Frame {
    let truth = film(&FishFile::prototype().fish, &scene(Manoeuvre::Straight)).unwrap();
    let frame = rendered(&truth[..1], 5).remove(0);
    std::fs::write(dir.join("frame.gray"), &frame.pixels).unwrap();
    frame
}

fn size(f: &Frame) -> String {
    format!("{}x{}", f.width, f.height)
}

/// The largest difference between two images, and the mean one.
fn differences(a: &[u8], b: &[u8]) -> (u8, f64) {
    assert_eq!(a.len(), b.len());
    let max = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
    let mean = a
        .iter()
        .zip(b)
        .map(|(x, y)| f64::from(x.abs_diff(*y)))
        .sum::<f64>()
        / a.len() as f64;
    (max, mean)
}

fn head_m(frame: &Frame) -> [f64; 2] {
    let tank = rig::tank(true);
    let file = FishFile::prototype();
    let mut tracker = Tracker::new(
        rig::floor_map(&tank, frame),
        file.markers.unwrap(),
        tank.marker_height_m,
        file.fish,
    );
    tracker
        .track(frame)
        .pose()
        .expect("the fish is found")
        .head_m
}

#[test]
fn yuyv_frames_read_as_ffmpeg_reads_them_and_track_where_the_original_does() {
    let dir = common::temp_dir("camera-yuyv");
    let frame = a_frame(&dir);
    let s = size(&frame);
    let raw = |name: &str| dir.join(name).to_str().unwrap().to_string();
    // The camera's frame: grey to YUYV 4:2:2 (limited range, as V4L2 gives it) ...
    ffmpeg(&[
        "-f",
        "rawvideo",
        "-pix_fmt",
        "gray",
        "-s",
        &s,
        "-i",
        &raw("frame.gray"),
        "-f",
        "rawvideo",
        "-pix_fmt",
        "yuyv422",
        &raw("frame.yuyv"),
    ]);
    // ... and FFmpeg's own reading of it back to grey.
    ffmpeg(&[
        "-f",
        "rawvideo",
        "-pix_fmt",
        "yuyv422",
        "-s",
        &s,
        "-i",
        &raw("frame.yuyv"),
        "-f",
        "rawvideo",
        "-pix_fmt",
        "gray",
        &raw("back.gray"),
    ]);
    let yuyv = std::fs::read(dir.join("frame.yuyv")).unwrap();
    let theirs = std::fs::read(dir.join("back.gray")).unwrap();
    let (w, h) = (frame.width, frame.height);
    let ours = grey_from_yuyv(&yuyv, w, h, 2 * w).unwrap();
    let (max, mean) = differences(&ours, &theirs);
    assert!(
        max <= 1,
        "YUYV read {max} grey levels off FFmpeg's (mean {mean:.3})"
    );
    // A driver's padded lines (bytes_per_line beyond 2 x width) read the same.
    let padded: Vec<u8> = yuyv
        .chunks(2 * w)
        .flat_map(|line| line.iter().copied().chain([0x80; 64]))
        .collect();
    assert_eq!(grey_from_yuyv(&padded, w, h, 2 * w + 64).unwrap(), ours);
    // Short frames are errors.
    assert!(grey_from_yuyv(&yuyv[..yuyv.len() / 2], w, h, 2 * w).is_err());
    assert!(grey_from_yuyv(&[], w, h, 2 * w).is_err());
    let tracked = Frame {
        pixels: ours,
        ..frame.clone()
    };
    let (a, b) = (head_m(&frame), head_m(&tracked));
    let off_mm = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt() * 1e3;
    assert!(off_mm < 0.2, "the head {off_mm:.3} mm from the original's");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn mjpeg_frames_decode_as_ffmpeg_decodes_them_and_track_where_the_original_does() {
    let dir = common::temp_dir("camera-mjpeg");
    let frame = a_frame(&dir);
    let s = size(&frame);
    let path = |name: &str| dir.join(name).to_str().unwrap().to_string();
    // A webcam's MJPEG frame (4:2:0, as UVC cameras send), by FFmpeg's MJPEG encoder ...
    ffmpeg(&[
        "-f",
        "rawvideo",
        "-pix_fmt",
        "gray",
        "-s",
        &s,
        "-i",
        &path("frame.gray"),
        "-c:v",
        "mjpeg",
        "-pix_fmt",
        "yuvj420p",
        "-q:v",
        "3",
        "-f",
        "mjpeg",
        &path("frame.jpg"),
    ]);
    // ... and FFmpeg's own decoding of it.
    ffmpeg(&[
        "-i",
        &path("frame.jpg"),
        "-f",
        "rawvideo",
        "-pix_fmt",
        "gray",
        &path("back.gray"),
    ]);
    let jpeg = std::fs::read(dir.join("frame.jpg")).unwrap();
    let theirs = std::fs::read(dir.join("back.gray")).unwrap();
    let (w, h) = (frame.width, frame.height);
    let ours = grey_from_jpeg(&jpeg, w, h).unwrap();
    let (max, mean) = differences(&ours, &theirs);
    // Two IDCTs: a level or two apart here and there, none on average.
    assert!(
        max <= 3 && mean < 0.2,
        "MJPEG decoded {max} levels off FFmpeg's (mean {mean:.3})"
    );
    // Another size than the camera said, a cut frame, no JPEG at all: errors.
    assert!(grey_from_jpeg(&jpeg, w / 2, h,).is_err());
    assert!(grey_from_jpeg(&jpeg[..jpeg.len() / 3], w, h).is_err());
    assert!(grey_from_jpeg(b"not a jpeg", w, h).is_err());
    assert!(grey_from_jpeg(&[], w, h).is_err());
    let tracked = Frame {
        pixels: ours,
        ..frame.clone()
    };
    let (a, b) = (head_m(&frame), head_m(&tracked));
    let off_mm = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt() * 1e3;
    assert!(off_mm < 0.5, "the head {off_mm:.3} mm from the original's");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_device_that_is_not_a_camera_is_refused_naming_it() {
    for path in ["/dev/null", "/dev/zero"] {
        let e = robofish::vision::source::v4l2::V4l2Camera::open(Path::new(path))
            .err()
            .expect("refused");
        let text = e.to_string();
        assert!(
            text.contains(path) && text.contains("not a V4L2 camera"),
            "{text}"
        );
    }
}
