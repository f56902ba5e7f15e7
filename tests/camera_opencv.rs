//! The camera against an independent renderer: tests/camera/render_with_opencv.py films a
//! swimming fish with OpenCV alone (its pinhole model and radial distortion, its own tag36h11
//! images turned to the AprilTag project's orientation, its pixel centres at 0 where robofish's
//! are at 0.5), as PNG frames and, encoded by FFmpeg, as an H.264 video. `robofish camera
//! calibrate` and `robofish camera track` must place the head within half a millimetre RMS and
//! its heading within half a degree, and find the tail where it is: a test of robofish's camera
//! that does not rest on robofish's own renderer.

mod common;

use common::{output_text, robofish_in, temp_dir};
use std::path::Path;
use std::process::Command;

/// A CSV's rows as maps from its header's names to the cells.
fn rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

fn number(row: &std::collections::HashMap<String, String>, key: &str) -> Option<f64> {
    row.get(key).and_then(|v| v.parse().ok())
}

/// Head, heading and tail errors of `track` against `truth`: RMS and worst head (mm), RMS
/// heading (deg), the tail's share found and its RMS (mm).
fn errors(track: &Path, truth: &Path) -> (f64, f64, f64, f64, f64) {
    let (m, t) = (rows(track), rows(truth));
    assert_eq!(m.len(), t.len(), "a row a frame");
    let (mut head, mut worst, mut heading, mut tail, mut tails) = (0.0, 0.0f64, 0.0, 0.0, 0);
    for (m, t) in m.iter().zip(&t) {
        let get = |r: &std::collections::HashMap<String, String>, k: &str| {
            number(r, k).unwrap_or_else(|| panic!("{k} in {r:?}"))
        };
        let d = (get(m, "head_x_m") - get(t, "head_x_m"))
            .hypot(get(m, "head_y_m") - get(t, "head_y_m"));
        head += d * d;
        worst = worst.max(d);
        let a = get(m, "heading_rad") - get(t, "heading_rad");
        heading += a.sin().atan2(a.cos()).powi(2);
        if let (Some(x), Some(y)) = (number(m, "tail_x_m"), number(m, "tail_y_m")) {
            let d = (x - get(t, "tail_x_m")).hypot(y - get(t, "tail_y_m"));
            tail += d * d;
            tails += 1;
        }
    }
    let n = m.len() as f64;
    (
        1e3 * (head / n).sqrt(),
        1e3 * worst,
        (heading / n).sqrt().to_degrees(),
        tails as f64 / n,
        1e3 * (tail / tails.max(1) as f64).sqrt(),
    )
}

/// tests/camera/render_with_opencv.py's frames in `dir` (with `flags`), and the tank file
/// calibrated from the first; `camera calibrate`'s output.
fn rendered_and_calibrated(dir: &Path, flags: &[&str]) -> String {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/camera/render_with_opencv.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg(dir)
        .args(flags)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{} (.ci/test-deps installs OpenCV from PyPI): {}",
        script.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let o = robofish_in(
        dir,
        &[
            "camera",
            "calibrate",
            "--tank",
            "tank.toml",
            "--from",
            "frames/frame_0000.png",
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    output_text(&o)
}

#[test]
fn frames_rendered_by_opencv_are_tracked_within_a_millimetre_as_images_and_as_video() {
    let dir = temp_dir("camera-opencv");
    let calibrated = rendered_and_calibrated(&dir, &[]);
    // The camera's place from the calibration: OpenCV's camera is at (0.77, 0.43) m, 1.5 m up,
    // tilted 0.02 rad.
    assert!(
        calibrated.contains("1.500 m above the floor"),
        "{calibrated}"
    );
    let o = Command::new("ffmpeg")
        .args(["-loglevel", "error", "-y", "-framerate", "30", "-i"])
        .arg(dir.join("frames/frame_%04d.png"))
        .args(["-c:v", "libx264", "-crf", "18", "-pix_fmt", "yuv420p"])
        .arg(dir.join("video.mp4"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (source, extra) in [("frames", &["--fps", "30"][..]), ("video.mp4", &[][..])] {
        let out = format!("track-{}.csv", source.replace('.', "-"));
        let mut args = vec![
            "camera",
            "track",
            source,
            "--tank",
            "tank.toml",
            "--out",
            &out,
        ];
        args.extend_from_slice(extra);
        let o = robofish_in(&dir, &args);
        assert!(o.status.success(), "{source}: {}", output_text(&o));
        assert!(
            output_text(&o).contains("the fish found in 120 (100.0 %)"),
            "{source}: {}",
            output_text(&o)
        );
        let (head, worst, heading, tail_share, tail) =
            errors(&dir.join(&out), &dir.join("truth.csv"));
        println!(
            "{source}: head {head:.3} mm RMS ({worst:.3} worst), heading {heading:.3} deg RMS, \
             tail found in {:.0} % at {tail:.3} mm RMS",
            100.0 * tail_share
        );
        assert!(
            head < 0.5 && worst < 1.0,
            "{source}: head {head} mm RMS, {worst} worst"
        );
        assert!(heading < 0.5, "{source}: heading {heading} deg RMS");
        assert!(
            tail_share > 0.8 && tail < 0.5,
            "{source}: tail {tail_share}, {tail} mm"
        );
    }
}

/// The fish's two tags printed from OpenCV's own tag36h11 images, unturned (they are the
/// AprilTag project's turned by 180 degrees): every frame would make a fish heading backwards
/// with its tail ahead of its head. `camera track` loses each with the reason and says the
/// likely cause, instead of reporting them found; a frame whose tail is not seen is lost too
/// once a few in a row were (its head alone cannot show the tag turned). The video's first 15
/// frames show no tail (as they do with the tags mounted right): those cannot be judged.
#[test]
fn fish_tags_printed_from_opencv_unturned_are_lost_and_the_likely_cause_said() {
    let dir = temp_dir("camera-opencv-unturned");
    rendered_and_calibrated(&dir, &["--fish-tags-as-opencv"]);
    let o = robofish_in(
        &dir,
        &[
            "camera",
            "track",
            "frames",
            "--fps",
            "30",
            "--tank",
            "tank.toml",
            "--out",
            "track.csv",
        ],
    );
    let text = output_text(&o);
    println!("{text}");
    assert!(text.contains("the fish found in 15 (12.5 %)"), "{text}");
    assert!(
        text.contains(
            "lost in 105 frames: the tail's tag ahead of the head, where the joints cannot put it"
        ),
        "{text}"
    );
    assert!(
        text.contains("the head's tag is likely mounted turned (by 180 degrees"),
        "{text}"
    );
    // Each frame's row from the first with a tail on says why, those before it seen with the
    // head alone.
    let track = std::fs::read_to_string(dir.join("track.csv")).unwrap();
    for (k, row) in track.lines().skip(1).enumerate() {
        if k < 15 {
            assert!(row.split(',').nth(6) == Some(""), "frame {k}: {row}");
        } else {
            assert!(row.ends_with(",TailAhead"), "frame {k}: {row}");
        }
    }
}
