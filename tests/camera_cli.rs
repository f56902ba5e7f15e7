//! `robofish camera` as an operator uses it: calibrate the floor from a still the camera took,
//! track a video to a CSV, and every file a user can get wrong refused with a clear message and
//! nothing written.

mod common;

use common::camera_rig::{self as rig, assert_in_view, encode_mp4, rendered, save_png, scene, v};
use common::{output_text, robofish_in, temp_dir};
use robofish::config::FishFile;
use robofish::vision::film::{Manoeuvre, film};
use std::path::Path;

/// A turning run filmed (its first `count` frames): its truth, its frames, and a still of the
/// first for calibrating.
fn filmed(
    dir: &Path,
    count: usize,
) -> (
    Vec<robofish::vision::source::TruthSample>,
    Vec<robofish::vision::Frame>,
) {
    let mut truth = film(
        &FishFile::prototype().fish,
        &scene(Manoeuvre::Turning { steering_rad: 0.2 }),
    )
    .unwrap();
    assert_in_view(&truth);
    truth.truncate(count);
    let frames = rendered(&truth, 3);
    save_png(&frames[0], &dir.join("still.png"));
    (truth, frames)
}

#[test]
fn a_still_calibrates_the_tank_and_a_video_is_tracked_to_the_truth() {
    let dir = temp_dir("camera-cli");
    let (truth, frames) = filmed(&dir, usize::MAX);
    std::fs::write(dir.join("tank.toml"), rig::tank_text(true)).unwrap();
    let before = std::fs::read_to_string(dir.join("tank.toml")).unwrap();

    // A dry run reports and writes nothing.
    let o = robofish_in(
        &dir,
        &[
            "camera",
            "calibrate",
            "--tank",
            "tank.toml",
            "--from",
            "still.png",
            "--dry-run",
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(output_text(&o).contains("nothing written"));
    assert_eq!(
        std::fs::read_to_string(dir.join("tank.toml")).unwrap(),
        before
    );

    let o = robofish_in(
        &dir,
        &[
            "camera",
            "calibrate",
            "--tank",
            "tank.toml",
            "--from",
            "still.png",
        ],
    );
    let text = output_text(&o);
    assert!(o.status.success(), "{text}");
    eprintln!("{text}");
    assert!(text.contains("calibrated from 4 points"), "{text}");
    // The camera found where the rig put it (1.5 m above the view's centre).
    assert!(
        text.contains("1.500 m above the floor")
            || text.contains("1.499 m")
            || text.contains("1.501 m"),
        "{text}"
    );
    let calibrated = std::fs::read_to_string(dir.join("tank.toml")).unwrap();
    assert!(
        calibrated.starts_with(&before[..before.len() - 1]),
        "the file's own text is kept"
    );
    assert!(calibrated.contains("[calibration]"));

    encode_mp4(&frames, 30.0, &dir.join("run.mp4"), &[]);
    let o = robofish_in(
        &dir,
        &[
            "camera",
            "track",
            "run.mp4",
            "--tank",
            "tank.toml",
            "--out",
            "track.csv",
            "--record",
            "track.rrd",
        ],
    );
    let text = output_text(&o);
    assert!(o.status.success(), "{text}");
    assert!(
        text.contains("48 frames, the fish found in 48 (100.0 %)"),
        "{text}"
    );
    let csv = std::fs::read_to_string(dir.join("track.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), truth.len());
    for (row, t) in rows.iter().zip(&truth) {
        let f: Vec<&str> = row.split(',').collect();
        let num = |i: usize| f[i].parse::<f64>().unwrap();
        assert!((num(1) - t.time_s).abs() < 1e-3, "{row}");
        let error_mm = (v(num(3), num(4)) - t.truth.centres_m[0]).norm() * 1e3;
        assert!(error_mm < 1.0, "{row}: {error_mm} mm off");
        let bend = num(9);
        let true_bend =
            robofish::model::angle::wrap_angle(t.truth.angles_rad[2] - t.truth.angles_rad[0]);
        assert!(
            (bend - true_bend).abs() < 0.01,
            "{row}: bend {bend}, true {true_bend}"
        );
    }

    // The recording (read by Rerun's own decoder): the video embedded, a measurement a frame
    // equal to the CSV's, the camera's layout.
    let data = robofish::recording::reader::RecordingData::read(&dir.join("track.rrd")).unwrap();
    use robofish::recording::entities;
    let xs = data.scalars(
        entities::MEASURED_X_M,
        robofish::recording::schema::TIMELINE_TIME,
    );
    assert_eq!(xs.len(), truth.len());
    for ((_, x), row) in xs.iter().zip(&rows) {
        let csv_x: f64 = row.split(',').nth(3).unwrap().parse().unwrap();
        assert!((x - csv_x).abs() < 1e-6, "{x} against {csv_x}");
    }
    assert!(
        data.entities()
            .iter()
            .any(|e| e.trim_start_matches('/') == entities::CAMERA_VIDEO)
    );
    let views: Vec<String> = data.blueprint_views().into_iter().map(|v| v.name).collect();
    assert!(views.iter().any(|v| v.starts_with("Camera")), "{views:?}");
    assert!(views.iter().any(|v| v.starts_with("MEASURED")), "{views:?}");
    let o = robofish_in(&dir, &["inspect", "track.rrd"]);
    let text = output_text(&o);
    assert!(
        text.contains("measured: 48 camera frames, the fish found in 48 (100.0 %)")
            && text.contains("the video is in the file"),
        "{text}"
    );

    // The CSV is not written over, unless asked.
    let o = robofish_in(
        &dir,
        &[
            "camera",
            "track",
            "run.mp4",
            "--tank",
            "tank.toml",
            "--out",
            "track.csv",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", output_text(&o));
    assert!(output_text(&o).contains("already there"));
    assert_eq!(std::fs::read_to_string(dir.join("track.csv")).unwrap(), csv);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn points_given_by_hand_calibrate_as_the_tags_do() {
    let dir = temp_dir("camera-points");
    filmed(&dir, 1);
    std::fs::write(dir.join("tank.toml"), rig::tank_text(true)).unwrap();
    // The floor tags' centres where the rig's camera sees them, as an operator would click them.
    let cam = rig::synthetic(robofish::vision::synthetic::Effects::none());
    let points: Vec<String> = rig::floor_tags()
        .iter()
        .map(|t| {
            let px = cam
                .camera
                .project(nalgebra::Vector3::new(t.x_m, t.y_m, 0.0))
                .unwrap();
            format!("{:.2},{:.2}={},{}", px.x, px.y, t.x_m, t.y_m)
        })
        .collect();
    let o = robofish_in(
        &dir,
        &[
            "camera",
            "calibrate",
            "--tank",
            "tank.toml",
            "--from",
            "still.png",
            "--points",
            &points.join(";"),
            "--out",
            "by-hand.toml",
        ],
    );
    let text = output_text(&o);
    assert!(o.status.success(), "{text}");
    assert!(text.contains("written to by-hand.toml"), "{text}");
    let rms: f64 = text
        .split("residual ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|r| r.parse().ok())
        .unwrap();
    assert!(rms < 0.1, "{text}");
    // Three points are not enough, and a point that is not a point is named.
    for (bad, says) in [
        (points[..3].join(";"), "at least four"),
        (
            format!("{};1,2=3", points[..3].join(";")),
            "is not PX,PY=X,Y",
        ),
    ] {
        let o = robofish_in(
            &dir,
            &[
                "camera",
                "calibrate",
                "--tank",
                "tank.toml",
                "--from",
                "still.png",
                "--points",
                &bad,
                "--dry-run",
            ],
        );
        assert_eq!(o.status.code(), Some(2), "{}", output_text(&o));
        assert!(output_text(&o).contains(says), "{}", output_text(&o));
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The command refused with exit code 2, its message saying `says`, and no `out` written.
fn refused(dir: &Path, args: &[&str], says: &str, out: &str) {
    let o = robofish_in(dir, args);
    let text = output_text(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {text}");
    assert!(
        text.contains(says),
        "{args:?}: expected `{says}` in: {text}"
    );
    assert!(!text.contains("panicked"), "{text}");
    assert!(!dir.join(out).exists(), "{args:?} wrote {out}");
}

#[test]
fn bad_sources_and_tank_files_are_refused_and_nothing_is_written() {
    let dir = temp_dir("camera-bad");
    let (_, frames) = filmed(&dir, 8);
    std::fs::write(dir.join("tank.toml"), rig::tank_text(true)).unwrap();
    let o = robofish_in(
        &dir,
        &[
            "camera",
            "calibrate",
            "--tank",
            "tank.toml",
            "--from",
            "still.png",
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    let track = |source: &str| {
        [
            "camera",
            "track",
            source,
            "--tank",
            "tank.toml",
            "--out",
            "out.csv",
        ]
        .map(str::to_string)
    };
    let run = |args: &[String], says: &str| {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&dir, &args, says, "out.csv")
    };

    // A file that is not a video, and an empty one.
    std::fs::write(dir.join("notes.mp4"), "this is not a video\n").unwrap();
    run(&track("notes.mp4"), "not a video that ffmpeg can read");
    std::fs::write(dir.join("empty.mp4"), "").unwrap();
    run(&track("empty.mp4"), "not a video that ffmpeg can read");
    // A truncated MP4: its index at the end (as a camera that lost power leaves it) ...
    encode_mp4(&frames, 30.0, &dir.join("whole.mp4"), &[]);
    let bytes = std::fs::read(dir.join("whole.mp4")).unwrap();
    std::fs::write(dir.join("cut.mp4"), &bytes[..bytes.len() / 2]).unwrap();
    run(&track("cut.mp4"), "not a video that ffmpeg can read");
    // ... or at the front, and the frames cut short.
    encode_mp4(
        &frames,
        30.0,
        &dir.join("fast.mp4"),
        &["-movflags", "+faststart"],
    );
    let bytes = std::fs::read(dir.join("fast.mp4")).unwrap();
    std::fs::write(dir.join("fast-cut.mp4"), &bytes[..bytes.len() / 2]).unwrap();
    run(&track("fast-cut.mp4"), "the video stopped after");
    // A device that is not a camera, a FIFO, a missing path.
    run(&track("/dev/null"), "/dev/null");
    let fifo = dir.join("pipe.mp4");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    run(
        &track("pipe.mp4"),
        "neither a video file, a folder of images nor a camera device",
    );
    run(&track("missing.mp4"), "missing.mp4: No such file");
    // A folder of mixed image sizes, a folder without --fps, an empty folder.
    let mixed = dir.join("mixed");
    std::fs::create_dir(&mixed).unwrap();
    for (i, f) in frames.iter().take(3).enumerate() {
        save_png(f, &mixed.join(format!("f{i:03}.png")));
    }
    image::GrayImage::new(640, 480)
        .save(mixed.join("f003.png"))
        .unwrap();
    let mut with_fps = track("mixed").to_vec();
    with_fps.extend(["--fps".to_string(), "30".to_string()]);
    run(
        &with_fps,
        "f003.png is 640x480 px, the folder's first image",
    );
    run(&track("mixed"), "give --fps");
    std::fs::create_dir(dir.join("nothing")).unwrap();
    let mut empty = track("nothing").to_vec();
    empty.extend(["--fps".to_string(), "30".to_string()]);
    run(&empty, "no PNG or JPEG images in it");
    // A video of another size than the calibration's.
    let small: Vec<_> = frames
        .iter()
        .take(3)
        .map(|f| f.crop(0, 0, 1280, 720).2)
        .collect();
    encode_mp4(&small, 30.0, &dir.join("small.mp4"), &[]);
    run(
        &track("small.mp4"),
        "the frames are 1280x720 px and the calibration was made for 1920x1080",
    );

    // Tank files: collinear corner tags, a tag id used twice, the fish's own tag on the floor,
    // a tank never calibrated.
    let text = rig::tank_text(true);
    let collinear = text.replacen(
        "y_m = 0.78\nsize_m = 0.06\n[[corner_tag]]\nid = 23",
        "y_m = 0.08\nsize_m = 0.06\n[[corner_tag]]\nid = 23",
        1,
    );
    let collinear = collinear.replacen(
        "id = 22\nx_m = 1.44\ny_m = 0.78",
        "id = 22\nx_m = 0.9\ny_m = 0.08",
        1,
    );
    std::fs::write(dir.join("collinear.toml"), &collinear).unwrap();
    refused(
        &dir,
        &[
            "camera",
            "calibrate",
            "--tank",
            "collinear.toml",
            "--from",
            "still.png",
        ],
        "on a line",
        "none",
    );
    std::fs::write(dir.join("twice.toml"), text.replace("id = 21", "id = 20")).unwrap();
    refused(
        &dir,
        &[
            "camera",
            "calibrate",
            "--tank",
            "twice.toml",
            "--from",
            "still.png",
        ],
        "has that id already",
        "none",
    );
    let calibrated = std::fs::read_to_string(dir.join("tank.toml")).unwrap();
    std::fs::write(
        dir.join("fishy.toml"),
        calibrated.replace("id = 20", "id = 0"),
    )
    .unwrap();
    run(
        &[
            "camera",
            "track",
            "whole.mp4",
            "--tank",
            "fishy.toml",
            "--out",
            "out.csv",
        ]
        .map(str::to_string),
        "is also one of the fish's markers",
    );
    std::fs::write(dir.join("raw.toml"), &text).unwrap();
    run(
        &[
            "camera",
            "track",
            "whole.mp4",
            "--tank",
            "raw.toml",
            "--out",
            "out.csv",
        ]
        .map(str::to_string),
        "it has no [calibration] yet",
    );
    // A still that shows too few of the floor's tags.
    save_png(&frames[0].crop(0, 0, 960, 1080).2, &dir.join("half.png"));
    refused(
        &dir,
        &[
            "camera",
            "calibrate",
            "--tank",
            "raw.toml",
            "--from",
            "half.png",
        ],
        "of the tank file's corner tags are seen",
        "none",
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("raw.toml")).unwrap(),
        text,
        "a refused calibration changes nothing"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn without_ffmpeg_a_video_is_refused_naming_the_package() {
    let dir = temp_dir("camera-noffmpeg");
    std::fs::write(dir.join("tank.toml"), rig::tank_text(true)).unwrap();
    std::fs::write(dir.join("run.mp4"), "x").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_robofish"))
        .current_dir(&dir)
        .env("PATH", "/nonexistent")
        .args([
            "camera",
            "calibrate",
            "--tank",
            "tank.toml",
            "--from",
            "run.mp4",
            "--dry-run",
        ])
        .output()
        .unwrap();
    let text = output_text(&o);
    assert_eq!(o.status.code(), Some(2), "{text}");
    assert!(text.contains("apt-get install ffmpeg"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_live_session_refuses_a_bad_camera_before_it_starts() {
    let dir = temp_dir("camera-live-flags");
    std::fs::write(dir.join("tank.toml"), rig::tank_text(true)).unwrap();
    std::fs::write(dir.join("notes.mp4"), "this is not a video\n").unwrap();
    // A floor the dry run's camera cannot see the fish's markers on, whole.
    let large = rig::tank_text(true)
        .replace("length_m = 1.54", "length_m = 6.0")
        .replace("width_m = 0.86", "width_m = 4.0");
    std::fs::write(dir.join("large.toml"), large).unwrap();
    // An uncalibrated tank file is no camera's yet.
    refused(
        &dir,
        &["sim", "--camera", "notes.mp4", "--tank", "tank.toml"],
        "it has no [calibration] yet",
        "logs",
    );
    filmed(&dir, 1);
    let o = robofish_in(
        &dir,
        &[
            "camera",
            "calibrate",
            "--tank",
            "tank.toml",
            "--from",
            "still.png",
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    let cases: [(&[&str], &str); 9] = [
        (&["sim", "--camera", "/dev/null"], "/dev/null"),
        (&["sim", "--camera", "missing.mp4"], "missing.mp4"),
        (
            &["sim", "--camera", "synthetic", "--tank", "large.toml"],
            "--tank large.toml: a 6.00 x 4.00 m floor is too large for the synthetic camera: seen \
             whole at the dry run's 1.3 mm a pixel it takes 4784 x 3200 pixels, and at most \
             4096 x 3072 are drawn",
        ),
        (&["sim", "--camera", "notes.mp4"], "give the tank file"),
        (
            &["sim", "--camera", "notes.mp4", "--tank", "tank.toml"],
            "not a video that ffmpeg can read",
        ),
        (
            &["sim", "--camera", "synthetic", "--camera-video-mbps", "-1"],
            "--camera-video-mbps -1: must be from 0",
        ),
        (
            &["sim", "--camera", ".", "--camera-fps", "0"],
            "--camera-fps 0: must be more than 0",
        ),
        (
            &["sim", "--headless", "--camera", "synthetic"],
            "--camera goes with the live interface",
        ),
        (
            &[
                "tank",
                "--port",
                "/nonexistent",
                "--camera",
                "notes.mp4",
                "--tank",
                "tank.toml",
            ],
            "not a video that ffmpeg can read",
        ),
    ];
    for (args, says) in cases {
        refused(&dir, args, says, "logs");
    }
    // A flag of the camera without the camera.
    let o = robofish_in(&dir, &["sim", "--tank", "tank.toml"]);
    assert_eq!(o.status.code(), Some(2), "{}", output_text(&o));
    assert!(output_text(&o).contains("--camera"), "{}", output_text(&o));
    std::fs::remove_dir_all(&dir).ok();
}
