//! A synthetic camera over a synthetic tank, as the camera tests use it: 1920 x 1080 pixels at
//! about 0.8 mm a pixel (a camera 1.5 m up, f = 1875 px), a mild barrel distortion and tilt,
//! four calibration tags on the floor near the image's corners, the prototype's markers 5 cm
//! above the floor on its back.

use nalgebra::Vector2;
use robofish::config::FishFile;
use robofish::config::tank_file::{CornerTag, TankFile};
use robofish::vision::Frame;
use robofish::vision::camera::{Camera, Intrinsics};
use robofish::vision::film::{Manoeuvre, Scene};
use robofish::vision::source::{FrameSource, SyntheticSource, TruthSample};
use robofish::vision::synthetic::{Effects, SyntheticCamera};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

pub const WIDTH: usize = 1920;
pub const HEIGHT: usize = 1080;
pub const HEIGHT_M: f64 = 1.5;
pub const MARKER_HEIGHT_M: f64 = 0.05;
/// The field of view's centre on the floor.
pub const CENTRE_M: (f64, f64) = (0.77, 0.43);

pub fn lens() -> Intrinsics {
    Intrinsics {
        fx_px: 1875.0,
        fy_px: 1875.0,
        cx_px: 960.0,
        cy_px: 540.0,
        k1: -0.05,
        k2: 0.0,
    }
}

pub fn camera() -> Camera {
    camera_of(lens())
}

/// The rig's camera with another lens.
pub fn camera_of(lens: Intrinsics) -> Camera {
    Camera::overhead(lens, CENTRE_M.0, CENTRE_M.1, HEIGHT_M, 0.0, 0.02)
}

pub fn floor_tags() -> Vec<CornerTag> {
    [
        (20, 0.10, 0.08),
        (21, 1.44, 0.08),
        (22, 1.44, 0.78),
        (23, 0.10, 0.78),
    ]
    .map(|(id, x, y)| CornerTag {
        id,
        x_m: x,
        y_m: y,
        size_m: 0.06,
    })
    .to_vec()
}

/// The tank file of this rig: with the lens (`with_lens`) or with only the camera's height.
pub fn tank_text(with_lens: bool) -> String {
    let l = lens();
    let camera = if with_lens {
        format!(
            "[camera]\nfx_px = {}\nfy_px = {}\ncx_px = {}\ncy_px = {}\nk1 = {}\nk2 = {}\n",
            l.fx_px, l.fy_px, l.cx_px, l.cy_px, l.k1, l.k2
        )
    } else {
        format!("[camera]\nheight_m = {HEIGHT_M}\n")
    };
    let tags: String = floor_tags()
        .iter()
        .map(|t| {
            format!(
                "[[corner_tag]]\nid = {}\nx_m = {}\ny_m = {}\nsize_m = {}\n",
                t.id, t.x_m, t.y_m, t.size_m
            )
        })
        .collect();
    format!(
        "name = \"synthetic tank\"\n[floor]\nlength_m = 1.54\nwidth_m = 0.86\n[markers]\nheight_m = \
         {MARKER_HEIGHT_M}\n{camera}{tags}"
    )
}

pub fn tank(with_lens: bool) -> TankFile {
    TankFile::parse(std::path::Path::new("tank.toml"), &tank_text(with_lens)).unwrap()
}

pub fn synthetic(effects: Effects) -> SyntheticCamera {
    synthetic_through(camera(), effects)
}

/// The synthetic camera of this rig, through `camera`.
pub fn synthetic_through(camera: Camera, effects: Effects) -> SyntheticCamera {
    let file = FishFile::prototype();
    SyntheticCamera::new(
        camera,
        WIDTH,
        HEIGHT,
        &floor_tags(),
        MARKER_HEIGHT_M,
        file.markers.expect("the prototype carries markers"),
        file.fish.links.map(|l| l.length_m),
        [0.09, 0.07, 0.05],
        effects,
    )
    .unwrap()
}

/// The typical camera's faults of the issue of record: noise of 3 grey levels, 1 px of blur,
/// JPEG at quality 80.
pub fn realistic(seed: u64) -> Effects {
    Effects {
        noise_sigma: 3.0,
        blur_px: 1.0,
        jpeg_quality: Some(80),
        seed,
    }
}

pub fn v(x: f64, y: f64) -> Vector2<f64> {
    Vector2::new(x, y)
}

pub fn scene(manoeuvre: Manoeuvre) -> Scene {
    Scene {
        manoeuvre,
        warm_up_s: 6.0,
        // The view is 1.54 m long and the fish 0.74 m: at its 0.4 m/s, 1.6 s of swimming is
        // what stays in it whole (checked by `assert_in_view`).
        duration_s: 1.6,
        fps: 30.0,
        centre_m: v(0.77, 0.43),
        heading_rad: 0.0,
    }
}

/// Both markers stay inside the frame, a tag's width from its edges, all the way: a frame
/// where the fish has swum out is rightly lost and would not test the tracker.
pub fn assert_in_view(truth: &[TruthSample]) {
    let cam = synthetic(robofish::vision::synthetic::Effects::none());
    let markers = FishFile::prototype().markers.unwrap();
    for t in truth {
        for (link, offset) in [
            (0, markers.head_tag_offset_m),
            (2, markers.tail_tag_offset_m),
        ] {
            let (c, _, _) = t.truth.tag_on(link, offset);
            let px = cam
                .camera
                .project(nalgebra::Vector3::new(c.x, c.y, MARKER_HEIGHT_M))
                .unwrap();
            let margin = 60.0;
            assert!(
                px.x > margin
                    && px.y > margin
                    && px.x < (WIDTH as f64 - margin)
                    && px.y < (HEIGHT as f64 - margin),
                "at {} s link {link}'s marker is at {px:?} px, out of view",
                t.time_s
            );
        }
    }
}

/// The frames encoded by ffmpeg into an H.264 MP4 at the scene's rate.
pub fn encode_mp4(frames: &[Frame], fps: f64, out: &Path, options: &[&str]) {
    let (w, h) = (frames[0].width, frames[0].height);
    let mut ffmpeg = Command::new("ffmpeg")
        .args([
            "-hide_banner",
            "-loglevel",
            "error",
            "-y",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "gray",
        ])
        .args([
            "-s",
            &format!("{w}x{h}"),
            "-r",
            &fps.to_string(),
            "-i",
            "pipe:0",
        ])
        .args([
            "-c:v", "libx264", "-preset", "veryfast", "-crf", "18", "-pix_fmt", "yuv420p",
        ])
        .args(options)
        .arg(out)
        .stdin(Stdio::piped())
        .spawn()
        .expect("ffmpeg runs (.ci/test-deps installs it)");
    let mut stdin = ffmpeg.stdin.take().unwrap();
    for f in frames {
        stdin.write_all(&f.pixels).unwrap();
    }
    drop(stdin);
    assert!(ffmpeg.wait().unwrap().success());
}

/// A frame written as a grey PNG (a still to calibrate from, or a folder's image).
pub fn save_png(frame: &Frame, path: &Path) {
    image::GrayImage::from_raw(
        frame.width as u32,
        frame.height as u32,
        frame.pixels.clone(),
    )
    .expect("a frame's pixels fill it")
    .save(path)
    .unwrap();
}

pub fn rendered(samples: &[TruthSample], seed: u64) -> Vec<Frame> {
    let mut source = SyntheticSource::of_samples(synthetic(realistic(seed)), samples.to_vec());
    std::iter::from_fn(|| source.next_frame().unwrap()).collect()
}

/// The floor's map of `tank`, calibrated from its corner tags seen in `frame` (as `robofish
/// camera calibrate` does).
pub fn floor_map(tank: &TankFile, frame: &Frame) -> robofish::vision::floor::FloorMap {
    use robofish::vision::floor::{FloorMap, calibrate, corner_tag_points};
    let seen = robofish::vision::detect::TagDetector::new().detect(frame, (0, 0), 1.0);
    let pairs = corner_tag_points(tank, &seen).expect("the corner tags are seen");
    let cal = calibrate(tank, &pairs, (frame.width as u32, frame.height as u32)).unwrap();
    FloorMap::from_calibration(tank, &cal).unwrap()
}
