//! A video of the camera rig's tank for the live tests: the synthetic camera's frames of the
//! simulated fish, encoded by the real FFmpeg, and the rig's tank file calibrated from it by
//! `robofish camera calibrate`.

use super::camera_rig::{encode_mp4, rendered, scene, tank_text};
use robofish::config::FishFile;
use robofish::vision::film::Manoeuvre;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A 9.6 s video of the camera rig (a 1.6 s clip of the fish swimming, played six times) and
/// the rig's tank file, calibrated by `robofish camera calibrate` from it.
pub fn looped_video(dir: &Path) -> (PathBuf, PathBuf) {
    let fish = FishFile::prototype().fish;
    let truth = robofish::vision::film::film(&fish, &scene(Manoeuvre::Straight)).unwrap();
    let clip = dir.join("clip.mp4");
    encode_mp4(&rendered(&truth, 3), 30.0, &clip, &[]);
    let video = dir.join("run.mp4");
    let status = Command::new("ffmpeg")
        .args([
            "-hide_banner",
            "-loglevel",
            "error",
            "-stream_loop",
            "5",
            "-i",
        ])
        .arg(&clip)
        .args(["-c", "copy"])
        .arg(&video)
        .status()
        .unwrap();
    assert!(status.success());
    let tank = dir.join("tank.toml");
    std::fs::write(&tank, tank_text(true)).unwrap();
    let o = super::robofish_in(
        dir,
        &[
            "camera",
            "calibrate",
            "--tank",
            "tank.toml",
            "--from",
            "run.mp4",
        ],
    );
    assert!(o.status.success(), "{}", super::output_text(&o));
    (video, tank)
}
