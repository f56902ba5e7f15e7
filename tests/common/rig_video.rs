//! A video of the camera rig's tank for the live tests: the synthetic camera's frames of the
//! simulated fish, encoded by the real FFmpeg, and the rig's tank file calibrated from it by
//! `robofish camera calibrate`.

use super::board_process::BoardProcess;
use super::camera_rig::{encode_mp4, rendered, scene, tank_text};
use super::tmux::Tmux;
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

/// `robofish tank` in tmux (160 x 45) on a board (the emulator), filming the rig's looped
/// video in its calibrated tank, recorded; `extra` more flags. The board lives as long as it.
pub struct VideoTankSession {
    pub tmux: Tmux,
    pub rrd: PathBuf,
    _board: BoardProcess,
}

impl VideoTankSession {
    /// The session, once its link to the board is up.
    pub fn start(dir: &Path, name: &str, extra: &str) -> VideoTankSession {
        let (video, tank) = looped_video(dir);
        let port = dir.join("board");
        let board = BoardProcess::start(&port, None);
        let rrd = dir.join(format!("{name}.rrd"));
        let tmux = Tmux::start_sized(
            name,
            &format!(
                "{} tank --port {} --camera {} --tank {} {extra} --record {}",
                env!("CARGO_BIN_EXE_robofish"),
                port.display(),
                video.display(),
                tank.display(),
                rrd.display()
            ),
            160,
            45,
        );
        tmux.wait_for("link OK");
        VideoTankSession {
            tmux,
            rrd,
            _board: board,
        }
    }
}
