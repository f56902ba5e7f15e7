//! The camera in a live session, the real binary in tmux: `sim --camera synthetic` (the dry
//! run: the simulated fish filmed by a virtual camera and tracked back), `tank --camera
//! synthetic` against the Rust emulator and against the firmware in simavr, and `tank
//! --camera run.mp4` whose ffmpeg is killed while armed: camera LOST, the control loop carries
//! on, and the camera comes back; and a V4L2 camera (the kernel's V4L2 ioctls answered in user
//! space by `tests/v4l2/fake_camera.c`, preloaded, with MJPEG and YUYV frames FFmpeg made)
//! streaming into the tank interface, unplugged and plugged back, calibrating the floor, and
//! tracked by `camera track` until Ctrl-C.

mod common;

use common::board_process::BoardProcess;
use common::camera_rig as rig;
use common::rig_video::VideoTankSession;
use common::tmux::Tmux;
use common::{ffmpeg, temp_dir};
use robofish::recording::entities;
use robofish::recording::reader::RecordingData;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(40);
const BIN: &str = env!("CARGO_BIN_EXE_robofish");

fn quit_armed(tmux: &Tmux) -> String {
    tmux.keys(&["q"]);
    tmux.wait_for_within("E-stop and quit?", LIMIT);
    tmux.keys(&["y"]);
    let end = tmux.wait_for_within("EXIT=", LIMIT);
    assert!(end.contains("EXIT=0"), "{end}");
    end
}

/// The camera's frame rate as the status bar shows it (" cam 12 fps "), while it follows.
fn camera_fps_on_screen(screen: &str) -> Option<f64> {
    let line = screen.lines().next()?;
    let after = &line[line.find(" cam ")? + 5..];
    after.split_whitespace().next()?.parse().ok()
}

/// Waits at least `least`, then until the frame rate read once a second adds up to `frames`
/// frames, or `most` has passed (the assertions on the recording then say what was short).
fn dwell_for_frames(tmux: &Tmux, least: Duration, frames: f64, most: Duration) {
    let start = std::time::Instant::now();
    let mut counted = 0.0;
    while start.elapsed() < most {
        std::thread::sleep(Duration::from_secs(1));
        counted += camera_fps_on_screen(&tmux.screen()).unwrap_or(0.0);
        if start.elapsed() >= least && counted >= frames {
            return;
        }
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The measured fish in the recording: the frames, the share found, and the median ratio of
/// the measured speed to the model's at the same moments (over the last two thirds of the
/// frames: the fish is up to speed).
fn measured_against_model(rrd: &Path, model_speed: &str) -> (usize, f64, f64) {
    let data = RecordingData::read(rrd).unwrap();
    let found = data.scalars(entities::MEASURED_FOUND, "time");
    let share = found.iter().filter(|(_, f)| *f > 0.5).count() as f64 / found.len().max(1) as f64;
    let measured = data.scalars(entities::MEASURED_SPEED_M_S, "time");
    let model = data.scalars(model_speed, "time");
    assert!(
        !measured.is_empty() && !model.is_empty(),
        "no speeds recorded"
    );
    let ratios: Vec<f64> = measured[measured.len() / 3..]
        .iter()
        .map(|(t, v)| {
            let i = model.partition_point(|(tm, _)| tm < t).min(model.len() - 1);
            v / model[i].1
        })
        .collect();
    (found.len(), share, median(ratios))
}

#[test]
fn a_dry_run_with_the_synthetic_camera_measures_the_simulated_fish_it_films() {
    let dir = temp_dir("camera-live-sim");
    let rrd = dir.join("sim.rrd");
    let tmux = Tmux::start_sized(
        "camera-sim",
        &format!("{BIN} sim --camera synthetic --record {}", rrd.display()),
        160,
        45,
    );
    let s = tmux.wait_for("camera: synthetic camera");
    assert!(s.contains("robofish sim |"), "{s}");
    tmux.arm();
    let s = tmux.wait_until("the measured fish", LIMIT, |s| {
        s.contains("Tank floor: MEASURED (green) beside SIMULATED")
            && s.contains("measured   0.")
            && s.contains(" fps |")
    });
    assert!(s.contains("cam "), "{s}");
    // At least 12 s: the fish swims out of the dry-run tank and back in at least once. A
    // loaded machine slows the camera (its frame rate is no test here), so the run lasts
    // until the frame rate on screen adds up to enough frames for the figures below.
    dwell_for_frames(
        &tmux,
        Duration::from_secs(12),
        90.0,
        Duration::from_secs(90),
    );
    let end = quit_armed(&tmux);
    assert!(
        end.contains("camera: ") && end.contains("frames, the fish found"),
        "{end}"
    );
    let (frames, share, ratio) = measured_against_model(&rrd, entities::SPEED_M_S);
    // A loaded machine slows the camera (its frame rate is no test here), never the loop.
    assert!(
        frames > 60,
        "{frames} camera frames (at least 90 counted on screen)"
    );
    assert!(share > 0.7, "found in {:.0} % of the frames", share * 100.0);
    assert!(
        (ratio - 1.0).abs() < 0.05,
        "the measured speed is {ratio:.3} times the simulated one"
    );
    // The recording's camera tab: the measured fish beside the simulated one.
    let data = RecordingData::read(&rrd).unwrap();
    let over_time = data.entities_over_time();
    for e in [
        entities::MEASURED_HEAD,
        entities::MEASURED_PREDICTED_HEAD,
        entities::MEASURED_PATH,
        entities::CAMERA_VIDEO,
        entities::CAMERA_MARKERS,
    ] {
        assert!(over_time.contains(&format!("/{e}")), "{e}: {over_time:?}");
    }
    assert!(
        data.blueprint_views()
            .iter()
            .any(|v| v.name.contains("MEASURED (green) beside SIMULATED")),
        "no camera view in the blueprint"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn at_80_by_24_the_camera_keeps_its_place_in_the_status_bar() {
    let dir = temp_dir("camera-live-small");
    let tmux = Tmux::start_sized(
        "camera-small",
        &format!("{BIN} sim --camera synthetic --no-record"),
        80,
        24,
    );
    let s = tmux.wait_until("the camera in the status bar", LIMIT, |s| {
        s.lines().next().is_some_and(|l| l.contains("cam "))
    });
    assert!(s.lines().next().unwrap().contains("DISARMED"), "{s}");
    tmux.keys(&["q"]);
    tmux.wait_for("EXIT=0");
    let _ = std::fs::remove_dir_all(dir);
}

/// `tank --camera synthetic` on a board: the measured fish on screen beside the predicted one.
fn tank_with_the_synthetic_camera(name: &str, firmware: Option<PathBuf>) {
    let dir = temp_dir(name);
    let port = dir.join("board");
    let _board = BoardProcess::start(&port, firmware.as_deref());
    let rrd = dir.join("tank.rrd");
    let tmux = Tmux::start_sized(
        name,
        &format!(
            "{BIN} tank --port {} --camera synthetic --record {}",
            port.display(),
            rrd.display()
        ),
        160,
        45,
    );
    tmux.wait_for("link OK");
    tmux.arm();
    let s = tmux.wait_until("the measured fish at the tank", LIMIT, |s| {
        s.contains("Tank floor: MEASURED (green) beside PREDICTED")
            && s.contains("measured   0.")
            && s.contains("predicted  0.")
    });
    assert!(s.contains("link OK"), "{s}");
    dwell_for_frames(&tmux, Duration::from_secs(6), 45.0, Duration::from_secs(60));
    quit_armed(&tmux);
    let (frames, share, ratio) = measured_against_model(
        &rrd,
        &format!("{}/{}", entities::PREDICTED, entities::SPEED_M_S),
    );
    assert!(frames > 30 && share > 0.7, "{frames} frames, {share}");
    assert!(
        (ratio - 1.0).abs() < 0.05,
        "the measured speed is {ratio:.3} times the predicted one"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_tank_interface_on_the_emulator_shows_the_measured_fish() {
    tank_with_the_synthetic_camera("camera-tank-emulator", None);
}

#[cfg(feature = "firmware-sim")]
#[test]
fn the_tank_interface_on_the_firmware_in_simavr_shows_the_measured_fish() {
    tank_with_the_synthetic_camera("camera-tank-firmware", Some(common::boards::firmware_elf()));
}

#[test]
fn a_camera_killed_while_armed_is_lost_then_back_and_the_control_loop_carries_on() {
    let dir = temp_dir("camera-live-lost");
    let session = VideoTankSession::start(&dir, "camera-lost", "");
    let (tmux, rrd) = (&session.tmux, &session.rrd);
    let video = dir.join("run.mp4");
    tmux.arm();
    tmux.wait_until("the video's fish", LIMIT, |s| {
        s.contains("measured   0.") && s.contains(" fps |")
    });
    // Unplugged: the decoder killed under the camera thread.
    let killed = Command::new("pkill")
        .args(["-KILL", "-f"])
        .arg(format!("^ffmpeg .*{}", video.display()))
        .status()
        .unwrap();
    assert!(killed.success(), "no ffmpeg to kill");
    let s = tmux.wait_for("camera LOST");
    assert!(common::tmux::armed(&s) && s.contains("link OK"), "{s}");
    assert!(s.contains("measured   camera LOST"), "{s}");
    // Opened again a second later: the video plays from its start.
    let s = tmux.wait_for("camera back");
    assert!(common::tmux::armed(&s), "{s}");
    std::thread::sleep(Duration::from_secs(1));
    let end = quit_armed(tmux);
    assert!(end.contains("the source lost 1 time;"), "{end}");
    // The control loop carried on through the loss: its ticks go on in the recording, a tick
    // every 20 ms from the loss to the end (the camera's records too, once it is back). The
    // lateness with a camera is the benchmark's to measure (`cargo bench --bench tui`).
    let data = RecordingData::read(rrd).unwrap();
    let lost_ns = data
        .text_log(&format!("/{}", entities::EVENTS), "time")
        .into_iter()
        .find(|e| e.1.starts_with("camera LOST"))
        .expect("camera LOST in the recording's events")
        .0;
    let ticks_after: Vec<i64> = data
        .scalars(entities::JOINT_ANGLES, "time")
        .into_iter()
        .map(|(t, _)| t)
        .filter(|t| *t > lost_ns)
        .collect();
    let span_s = (ticks_after.last().unwrap() - ticks_after[0]) as f64 * 1e-9;
    assert!(span_s > 1.5, "ticks for {span_s} s after the loss");
    let gaps_ms = ticks_after.windows(2).map(|w| (w[1] - w[0]) as f64 * 1e-6);
    assert!(
        gaps_ms.fold(0.0, f64::max) < 100.0,
        "a tick gap after the camera was lost"
    );
    assert!(
        data.scalars(entities::MEASURED_FOUND, "time")
            .iter()
            .any(|(t, _)| *t > lost_ns),
        "no measurement after the camera came back"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// The user-space V4L2 camera (`tests/v4l2/fake_camera.c`), built with the machine's gcc.
fn fake_camera(dir: &Path) -> PathBuf {
    let so = dir.join("fakecam.so");
    let c = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/v4l2/fake_camera.c");
    let o = Command::new("gcc")
        .args(["-shared", "-fPIC", "-O2", "-Wall", "-Werror", "-o"])
        .arg(&so)
        .arg(&c)
        .arg("-ldl")
        .output()
        .expect("gcc runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    so
}

/// The device path the fake camera takes over: a real character device, so that robofish sees
/// a device node, and one nothing else in robofish opens.
const FAKE_DEVICE: &str = "/dev/full";

/// The environment that makes `/dev/full` a camera giving `frames` in `format`.
fn camera_env(
    so: &Path,
    format: &str,
    frames: &Path,
    unplugged: &Path,
    error_every: u32,
) -> Vec<(String, String)> {
    [
        ("LD_PRELOAD", so.display().to_string()),
        ("FAKE_V4L2_PATH", FAKE_DEVICE.to_string()),
        ("FAKE_V4L2_FORMAT", format.to_string()),
        ("FAKE_V4L2_FRAMES", frames.display().to_string()),
        ("FAKE_V4L2_WIDTH", "1920".to_string()),
        ("FAKE_V4L2_HEIGHT", "1080".to_string()),
        ("FAKE_V4L2_FPS", "30".to_string()),
        ("FAKE_V4L2_UNPLUGGED", unplugged.display().to_string()),
        ("FAKE_V4L2_ERROR_EVERY", error_every.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

#[test]
fn a_v4l2_camera_streams_into_the_tank_interface_is_unplugged_and_comes_back() {
    let dir = temp_dir("camera-live-v4l2");
    let (video, tank) = common::rig_video::looped_video(&dir);
    // What a USB webcam sends at 1080p: a JPEG a frame, made by FFmpeg's MJPEG encoder.
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    let video_s = video.display().to_string();
    let pattern = frames.join("%05d.jpg").display().to_string();
    ffmpeg(&[
        "-i",
        &video_s,
        "-c:v",
        "mjpeg",
        "-q:v",
        "3",
        "-frames:v",
        "96",
        &pattern,
    ]);
    let so = fake_camera(&dir);
    let unplugged = dir.join("unplugged");
    let env: Vec<String> = camera_env(&so, "MJPG", &frames, &unplugged, 0)
        .into_iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    let port = dir.join("board");
    let _board = BoardProcess::start(&port, None);
    let rrd = dir.join("tank.rrd");
    let tmux = Tmux::start_sized(
        "camera-v4l2",
        &format!(
            "env {} {BIN} tank --port {} --camera {FAKE_DEVICE} --tank {} --record {}",
            env.join(" "),
            port.display(),
            tank.display(),
            rrd.display()
        ),
        160,
        45,
    );
    tmux.wait_for("link OK");
    tmux.arm();
    let s = tmux.wait_until("the camera's fish", LIMIT, |s| {
        s.contains("measured   0.") && s.contains(" fps |")
    });
    assert!(s.contains("MEASURED"), "{s}");
    // The cable pulled: the driver's DQBUF fails with ENODEV, and the node is gone.
    std::fs::write(&unplugged, "").unwrap();
    let s = tmux.wait_for("camera LOST");
    assert!(common::tmux::armed(&s) && s.contains("link OK"), "{s}");
    std::thread::sleep(Duration::from_millis(2500));
    assert!(tmux.screen().contains("camera LOST"), "{}", tmux.screen());
    // Plugged back: reopened within a second.
    std::fs::remove_file(&unplugged).unwrap();
    tmux.wait_for("camera back");
    tmux.wait_until("the fish again", LIMIT, |s| s.contains("measured   0."));
    let end = quit_armed(&tmux);
    assert!(end.contains("the source lost 1 time;"), "{end}");
    let data = RecordingData::read(&rrd).unwrap();
    let found = data.scalars(entities::MEASURED_FOUND, "time");
    assert!(found.len() >= 5, "{} measurements", found.len());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_yuyv_v4l2_camera_calibrates_the_floor_and_is_tracked_until_ctrl_c() {
    let dir = temp_dir("camera-v4l2-yuyv");
    let (video, _) = common::rig_video::looped_video(&dir);
    let raw = dir.join("frames.yuyv");
    let (video_s, raw_s) = (video.display().to_string(), raw.display().to_string());
    ffmpeg(&[
        "-i",
        &video_s,
        "-frames:v",
        "48",
        "-f",
        "rawvideo",
        "-pix_fmt",
        "yuyv422",
        &raw_s,
    ]);
    let so = fake_camera(&dir);
    let unplugged = dir.join("unplugged");
    // Every 7th frame marked corrupt by the driver: passed over, never tracked.
    let env = camera_env(&so, "YUYV", &raw, &unplugged, 7);
    // The floor calibrated from the camera itself.
    std::fs::write(dir.join("tank.toml"), rig::tank_text(true)).unwrap();
    let o = Command::new(BIN)
        .current_dir(&dir)
        .envs(env.iter().map(|(k, v)| (k, v)))
        .args([
            "camera",
            "calibrate",
            "--tank",
            "tank.toml",
            "--from",
            FAKE_DEVICE,
        ])
        .output()
        .unwrap();
    let text = common::output_text(&o);
    assert!(o.status.success(), "{text}");
    assert!(
        text.contains("[calibration] written into tank.toml"),
        "{text}"
    );
    // Tracked live until Ctrl-C: the track so far is kept.
    let mut track = Command::new(BIN);
    track
        .current_dir(&dir)
        .envs(env.iter().map(|(k, v)| (k, v)))
        .args([
            "camera",
            "track",
            FAKE_DEVICE,
            "--tank",
            "tank.toml",
            "--out",
            "live.csv",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    common::own_group_default_signals(&mut track);
    let child = track.spawn().unwrap();
    std::thread::sleep(Duration::from_secs(3));
    common::signal(child.id(), "INT");
    let o = common::finish_within(child, LIMIT, "camera track of a camera");
    let text = common::output_text(&o);
    assert!(o.status.success(), "{text}");
    assert!(text.contains("stopped by SIGINT after "), "{text}");
    assert!(
        text.contains("robofish test camera, 1920x1080 YUYV"),
        "{text}"
    );
    let csv = std::fs::read_to_string(dir.join("live.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    // About 3 s at up to 30 fps, less the corrupt seventh of them (how many the tracker keeps
    // up with is the benchmark's business, not this test's).
    assert!(rows.len() >= 5, "{} frames tracked", rows.len());
    let found = rows
        .iter()
        .filter(|r| r.split(',').nth(2) == Some("1"))
        .count();
    assert!(
        found as f64 > 0.9 * rows.len() as f64,
        "{found} of {} found",
        rows.len()
    );
    let _ = std::fs::remove_dir_all(dir);
}
