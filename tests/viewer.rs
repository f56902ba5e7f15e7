//! Recordings against the real Rerun parts: the blueprint read back from the file (every view's
//! query must match recorded data, so no view can silently go empty again), a live stream to a
//! real receiver (`rerun --port P --save FILE`), and the real viewer rendering a recording under
//! Xvfb (`rerun FILE --screenshot-to PNG`). The viewer comes from `pip install
//! rerun-sdk==0.36.3`; `.ci/test-deps` installs it with Xvfb and Mesa's software Vulkan.

mod common;

use common::{output_text, robofish_in, temp_dir};
use robofish::recording::reader::{BlueprintView, RecordingData};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const VIEWER: &str = "rerun-sdk==0.36.3";

/// The `rerun` command of the pinned version, or a failure that says how to install it.
fn rerun_cli() -> Command {
    let version = Command::new("rerun").arg("--version").output();
    let ok = version
        .as_ref()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("0.36.3"));
    assert!(
        ok,
        "these tests need the Rerun viewer 0.36.3 on the PATH: pip install {VIEWER} \
         (or run .ci/test-deps); found {version:?}"
    );
    let mut c = Command::new("rerun");
    common::own_group_default_signals(&mut c);
    c
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn wait_for_port(port: u16) {
    let deadline = Instant::now() + Duration::from_secs(20);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(Instant::now() < deadline, "nothing listens on port {port}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Ends a child (and its process group: the viewer under its wrapper) as Ctrl-C does, so it
/// finishes its files.
fn interrupt(child: &mut Child) {
    let _ = Command::new("kill")
        .args(["-INT", "--", &format!("-{}", child.id())])
        .status();
    let deadline = Instant::now() + Duration::from_secs(20);
    while child.try_wait().unwrap().is_none() {
        assert!(Instant::now() < deadline, "it did not stop");
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn sim_recording(dir: &Path) -> PathBuf {
    let rrd = dir.join("sim.rrd");
    let o = robofish_in(
        dir,
        &[
            "sim",
            "--headless",
            "--duration",
            "5",
            "--record",
            rrd.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    rrd
}

fn tank_recording(dir: &Path) -> PathBuf {
    use robofish::config::FishFile;
    use robofish::tank::emulator::Emulator;
    use robofish::tank::fish_limits::{board_limits, servo_rate_us_per_s};
    let file = FishFile::prototype();
    let port = dir.join("port");
    let _emulator =
        Emulator::start(&port, board_limits(&file), servo_rate_us_per_s(&file)).unwrap();
    let rrd = dir.join("tank.rrd");
    let profile = concat!(env!("CARGO_MANIFEST_DIR"), "/profiles/turn.toml");
    let o = robofish_in(
        dir,
        &[
            "play",
            profile,
            "--on",
            "tank",
            "--port",
            port.to_str().unwrap(),
            "--headless",
            "--speed",
            "15",
            "--record",
            rrd.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    rrd
}

/// Whether a view query (`+ /a/b` or `+ /a/**`) takes the entity `e`.
fn matches(query: &str, e: &str) -> bool {
    let q = query.trim_start_matches("+ ").trim();
    match q.strip_suffix("/**") {
        Some("") => true,
        Some(prefix) => e == prefix || e.starts_with(&format!("{prefix}/")),
        None => e == q,
    }
}

fn check_views(rrd: &Path, want: &[&str]) -> Vec<BlueprintView> {
    let data = RecordingData::read(rrd).unwrap();
    let views = data.blueprint_views();
    assert!(!views.is_empty(), "{}: no blueprint", rrd.display());
    let recorded = data.entities_over_time();
    for v in &views {
        for q in &v.queries {
            assert!(
                q.starts_with("+ /") && !q.trim_end_matches("/**").contains('*'),
                "view '{}': the query '{q}' is not one Rerun's filters have",
                v.name
            );
        }
        let hits: Vec<&String> = recorded
            .iter()
            .filter(|e| v.queries.iter().any(|q| matches(q, e)))
            .collect();
        assert!(
            !hits.is_empty(),
            "view '{}' ({}) shows nothing: its queries {:?} match none of {recorded:?}",
            v.name,
            v.class,
            v.queries
        );
    }
    for name in want {
        assert!(
            views.iter().any(|v| v.name.starts_with(name)),
            "no view '{name}' in {:?}",
            views.iter().map(|v| &v.name).collect::<Vec<_>>()
        );
    }
    views
}

#[test]
fn every_view_of_the_blueprint_shows_recorded_data_on_the_simulator_and_at_the_tank() {
    let dir = temp_dir("viewer-blueprint");
    let sim = check_views(
        &sim_recording(&dir),
        &[
            "Top view",
            "Speed (m/s)",
            "Heading (deg)",
            "Joints (deg)",
            "Joint torque",
            "tail-beat frequency (Hz)",
            "Events",
            "Report",
        ],
    );
    let top = sim.iter().find(|v| v.class == "2D").unwrap();
    assert_eq!(top.origin, "/world/fish", "the top view follows the fish");
    let tank_rrd = tank_recording(&dir);
    // The tank recording carries the predicted pose and path, under their own root.
    let recorded = RecordingData::read(&tank_rrd).unwrap().entities_over_time();
    for e in [
        "/predicted/world/fish",
        "/predicted/world/path",
        "/predicted/world/tail_tip",
        "/predicted/state/speed_m_s",
    ] {
        assert!(recorded.contains(e), "no {e} in {recorded:?}");
    }
    assert!(
        !recorded.contains("/world/fish"),
        "the prediction is never the fish itself"
    );
    let tank = check_views(
        &tank_rrd,
        &[
            "PREDICTED top view",
            "Predicted speed (m/s)",
            "Joints (deg)",
            "Servo pulses (us)",
            "Link round trip (ms)",
            "Events",
        ],
    );
    // No pose sensor at the tank: the top view is the predicted fish's, and says so.
    let top = tank
        .iter()
        .find(|v| v.class == "2D")
        .expect("a predicted top view");
    assert!(top.name.starts_with("PREDICTED"), "{top:?}");
    assert_eq!(top.origin, "/predicted/world/fish");
    assert!(
        tank.iter().all(|v| !v.name.starts_with("Speed")),
        "no speed of the robot itself: {tank:?}"
    );
    // One quantity per view: no view mixes the gait parameters.
    for v in sim.iter().chain(&tank) {
        let params = v
            .queries
            .iter()
            .filter(|q| q.contains("/params/") || q.contains("/applied/"))
            .map(|q| q.rsplit('/').next().unwrap().to_string())
            .collect::<std::collections::BTreeSet<_>>();
        assert!(params.len() <= 1, "view '{}' mixes {params:?}", v.name);
    }
}

#[test]
fn every_recording_has_its_start_and_its_report_as_events() {
    let dir = temp_dir("viewer-events");
    let data = RecordingData::read(&sim_recording(&dir)).unwrap();
    let events: Vec<String> = data
        .text_log("/events", "time")
        .into_iter()
        .map(|(_, t)| t)
        .collect();
    assert!(
        events
            .first()
            .is_some_and(|e| e.starts_with("started: robofish")
                && e.contains("sim backend")
                && e.contains("--headless")),
        "{events:?}"
    );
    assert!(
        events.iter().any(|e| e.starts_with("report: ")),
        "{events:?}"
    );
    let report = data.text_document("/report").expect("the closing report");
    assert!(report.contains("| speed |"), "{report}");
}

#[test]
fn connect_streams_to_a_real_receiver_what_the_file_holds() {
    let dir = temp_dir("viewer-connect");
    let port = free_port();
    let received = dir.join("received.rrd");
    let mut receiver = rerun_cli()
        .args(["--port", &port.to_string(), "--save"])
        .arg(&received)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_port(port);
    let file = dir.join("file.rrd");
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    // Five headless seconds recorded to `file` and streamed to `url`.
    let record_and_stream = |file: &std::path::Path, url: &str| {
        robofish_in(
            &dir,
            &[
                "sim",
                "--headless",
                "--duration",
                "5",
                "--record",
                file.to_str().unwrap(),
                "--connect",
                url,
            ],
        )
    };
    let o = record_and_stream(&file, &url);
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(
        !output_text(&o).contains("no Rerun viewer"),
        "{}",
        output_text(&o)
    );
    std::thread::sleep(Duration::from_millis(500));
    interrupt(&mut receiver);
    let (a, b) = (
        RecordingData::read(&file).unwrap(),
        RecordingData::read(&received).expect("the receiver saved the stream"),
    );
    assert_eq!(a.entities(), b.entities(), "the stream and the file differ");
    let (ja, jb) = (
        a.scalars("/joints/angle_deg", "tick"),
        b.scalars("/joints/angle_deg", "tick"),
    );
    assert!(ja.len() > 1000, "{} ticks", ja.len());
    assert_eq!(ja, jb, "the joints streamed are the joints written");
    assert_eq!(b.blueprint_views().len(), a.blueprint_views().len());

    // Nobody listening: a warning, and the file is written all the same.
    let port = free_port();
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let alone = dir.join("alone.rrd");
    let o = record_and_stream(&alone, &url);
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(
        output_text(&o).contains(&format!("no Rerun viewer answers at {url}")),
        "{}",
        output_text(&o)
    );
    assert!(RecordingData::read(&alone).is_ok());
    // A URL that is not a viewer's is refused before anything runs.
    let o = robofish_in(
        &dir,
        &["sim", "--headless", "--connect", "http://example/x"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", output_text(&o));
    assert!(
        output_text(&o).contains("--connect http://example/x"),
        "{}",
        output_text(&o)
    );
}

/// `rrd` rendered by the real viewer under Xvfb at 1600x1000: the picture's bytes, checked to be
/// a picture of that size with something in it.
fn screenshot(rrd: &Path, shot: &Path) -> Vec<u8> {
    // A display of its own for each screenshot of this process (the tests run in parallel;
    // two Xvfb on one display and the second viewer finds no X server), and apart from other
    // processes' by the process id.
    static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed) % 16;
    let display = format!(":{}", 100 + (std::process::id() % 500) * 16 + n);
    let mut xvfb = Command::new("Xvfb")
        .args([display.as_str(), "-screen", "0", "1600x1000x24"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("Xvfb: apt-get install -y xvfb mesa-vulkan-drivers (or run .ci/test-deps)");
    std::thread::sleep(Duration::from_millis(500));
    let o = rerun_cli()
        .arg(rrd)
        .arg("--screenshot-to")
        .arg(shot)
        .args([
            "--window-size",
            "1600x1000",
            "--port",
            &free_port().to_string(),
        ])
        .env("DISPLAY", &display)
        .output()
        .unwrap();
    let _ = xvfb.kill();
    let _ = xvfb.wait();
    let log = output_text(&o);
    // The viewer 0.36.3 panics on its way out after a screenshot ("Failed to take store hub");
    // the picture is written before that.
    assert!(log.contains("Screenshot saved"), "{log}");
    let png = std::fs::read(shot).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let width = u32::from_be_bytes(png[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(png[20..24].try_into().unwrap());
    // 1600x1000 logical points, at the display's scale factor.
    assert_eq!(width * 1000, height * 1600, "{width}x{height}");
    assert!(width >= 1600, "{width}x{height}");
    // A blank window compresses to a few kB; plots, text and the fish do not.
    assert!(png.len() > 100_000, "{} bytes: a blank picture?", png.len());
    png
}

#[test]
fn the_real_viewer_renders_a_recording() {
    let dir = temp_dir("viewer-screenshot");
    let rrd = sim_recording(&dir);
    let shot = dir.join("viewer.png");
    screenshot(&rrd, &shot);
    if let Ok(out) = std::env::var("ROBOFISH_SCREENSHOT_TO") {
        std::fs::copy(&shot, out).unwrap();
    }
}

/// A camera's recording as an operator makes one: a turning run filmed by the synthetic camera,
/// encoded by ffmpeg, the floor calibrated from a still, the video tracked with `--record`.
fn camera_recording(dir: &Path) -> PathBuf {
    use common::camera_rig::{self as rig, encode_mp4, rendered, scene};
    use robofish::vision::film::{Manoeuvre, film};
    let mut truth = film(
        &robofish::config::FishFile::prototype().fish,
        &scene(Manoeuvre::Turning { steering_rad: 0.2 }),
    )
    .unwrap();
    truth.truncate(12);
    let frames = rendered(&truth, 2);
    common::camera_rig::save_png(&frames[0], &dir.join("still.png"));
    encode_mp4(&frames, 30.0, &dir.join("run.mp4"), &[]);
    std::fs::write(dir.join("tank.toml"), rig::tank_text(true)).unwrap();
    for args in [
        &[
            "camera",
            "calibrate",
            "--tank",
            "tank.toml",
            "--from",
            "still.png",
        ][..],
        &[
            "camera",
            "track",
            "run.mp4",
            "--tank",
            "tank.toml",
            "--out",
            "t.csv",
            "--record",
            "camera.rrd",
        ],
    ] {
        let o = robofish_in(dir, args);
        assert!(o.status.success(), "{args:?}: {}", output_text(&o));
    }
    dir.join("camera.rrd")
}

#[test]
fn a_camera_recording_shows_the_video_the_markers_and_the_measured_fish() {
    let dir = temp_dir("viewer-camera");
    let rrd = camera_recording(&dir);
    let views = check_views(
        &rrd,
        &[
            "Camera",
            "MEASURED on the tank's floor",
            "Measured speed",
            "Measured heading",
            "Found",
            "Events",
        ],
    );
    let camera = views.iter().find(|v| v.name.starts_with("Camera")).unwrap();
    assert_eq!(
        camera.origin, "/camera",
        "the markers are drawn over the video"
    );
    let recorded = RecordingData::read(&rrd).unwrap().entities_over_time();
    for e in ["/camera/video", "/camera/markers", "/measured/world/head"] {
        assert!(recorded.contains(e), "no {e} over time in {recorded:?}");
    }
    screenshot(&rrd, &dir.join("camera.png"));
    if let Ok(out) = std::env::var("ROBOFISH_CAMERA_SCREENSHOT_TO") {
        std::fs::copy(dir.join("camera.png"), out).unwrap();
    }
}

/// A dry run with the synthetic camera, as an operator does it: the real binary in tmux,
/// armed for eight seconds (the fish crosses the dry-run tank's floor).
fn live_camera_recording(dir: &Path) -> PathBuf {
    let rrd = dir.join("live.rrd");
    let tmux = common::tmux::Tmux::start_sized(
        "viewer-live-camera",
        &format!(
            "{} sim --camera synthetic --goal 2.1,1.0 --record {}",
            env!("CARGO_BIN_EXE_robofish"),
            rrd.display()
        ),
        160,
        45,
    );
    tmux.wait_for("camera: synthetic camera");
    tmux.keys(&["a"]);
    tmux.wait_for("Arm the fish?");
    tmux.keys(&["y"]);
    tmux.wait_for("Tank floor: MEASURED (green)");
    // The closed loop swims to the goal: its route and set heading are in the recording too.
    std::thread::sleep(Duration::from_secs(1));
    tmux.keys(&["G"]);
    tmux.wait_for("LOOP ");
    std::thread::sleep(Duration::from_secs(7));
    tmux.keys(&["q"]);
    tmux.wait_for("E-stop and quit?");
    tmux.keys(&["y"]);
    let end = tmux.wait_for_within("EXIT=", Duration::from_secs(40));
    assert!(end.contains("EXIT=0"), "{end}");
    rrd
}

#[test]
fn a_live_session_with_a_camera_shows_the_measured_and_the_simulated_fish_together() {
    let dir = temp_dir("viewer-live-camera");
    let rrd = live_camera_recording(&dir);
    let views = check_views(
        &rrd,
        &[
            "Camera: the video",
            "Tank floor (m): MEASURED (green) beside SIMULATED",
            "Speed (m/s): measured, simulated",
            "Heading (deg): measured",
            "Found",
            "Top view",
            "Events",
        ],
    );
    let floor = views
        .iter()
        .find(|v| v.name.starts_with("Tank floor"))
        .unwrap();
    assert_eq!(floor.origin, "/measured/world", "both paths in one view");
    let recorded = RecordingData::read(&rrd).unwrap().entities_over_time();
    for e in [
        "/camera/video",
        "/camera/markers",
        "/measured/world/path",
        "/measured/world/predicted_path",
        "/measured/world/loop/goal",
        "/measured/state/set_heading_deg",
        "/world/fish",
    ] {
        assert!(recorded.contains(e), "no {e} over time in {recorded:?}");
    }
    screenshot(&rrd, &dir.join("live.png"));
    if let Ok(out) = std::env::var("ROBOFISH_LIVE_SCREENSHOT_TO") {
        std::fs::copy(dir.join("live.png"), out).unwrap();
    }
}

/// A run of the simulator filmed (its true midline at 30 fps with 1 mm of noise, on a clock 0.9
/// s off), the track imported into a copy of the run's recording with the offset found.
fn imported_track_recording(dir: &Path) -> PathBuf {
    use common::filmed_run::{film, swim};
    let run = dir.join("run.rrd");
    let truth = swim(&run, &[(0.0, 1.0), (6.0, 1.5)], 14.0);
    let csv = dir.join("video.csv");
    film(&truth, &csv, 30.0, 0.9, 0.0, (0.9, 13.5), 1e-3, 11, false);
    let o = robofish_in(
        dir,
        &[
            "track",
            "import",
            csv.to_str().unwrap(),
            "--to",
            run.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    dir.join("run.measured.rrd")
}

#[test]
fn an_imported_track_shows_the_measured_midline_and_the_commanded_body_in_one_view() {
    let dir = temp_dir("viewer-imported-track");
    let rrd = imported_track_recording(&dir);
    let views = check_views(
        &rrd,
        &[
            "Tank floor (m): the MEASURED midline",
            "Close up (m, about the midline's centroid)",
            "Tail angle in the head's frame",
            "Joints (deg)",
            "The track",
        ],
    );
    let floor = views
        .iter()
        .find(|v| v.name.starts_with("Tank floor"))
        .unwrap();
    for e in [
        "/measured/world/midline",
        "/measured/world/commanded_midline",
    ] {
        assert!(
            floor.queries.iter().any(|q| matches(q, e)),
            "{e} is not in the floor's view: {:?}",
            floor.queries
        );
    }
    // The run's own data came with it.
    let data = RecordingData::read(&rrd).unwrap();
    let recorded = data.entities_over_time();
    for e in [
        "/joints/angle_deg",
        "/measured/world/midline",
        "/measured/world/commanded_midline",
        "/measured/track/p3/x_m",
    ] {
        assert!(recorded.contains(e), "no {e} over time in {recorded:?}");
    }
    screenshot(&rrd, &dir.join("imported.png"));
    if let Ok(out) = std::env::var("ROBOFISH_TRACK_SCREENSHOT_TO") {
        std::fs::copy(dir.join("imported.png"), out).unwrap();
    }
    // The body wave of the copy, as its own recording.
    let o = robofish_in(
        &dir,
        &[
            "kinematics",
            rrd.to_str().unwrap(),
            "--window",
            "7,13.5",
            "--record",
            "wave.rrd",
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    let wave = dir.join("wave.rrd");
    check_views(
        &wave,
        &[
            "The midline in the path's frame",
            "Envelope",
            "The tail's lateral motion",
            "The figures",
        ],
    );
    screenshot(&wave, &dir.join("wave.png"));
    if let Ok(out) = std::env::var("ROBOFISH_WAVE_SCREENSHOT_TO") {
        std::fs::copy(dir.join("wave.png"), out).unwrap();
    }
}

#[test]
fn identify_s_recording_shows_the_measured_the_refitted_and_the_original_fish() {
    let dir = temp_dir("viewer-identify");
    let run = common::filmed_run::measured_run(&dir, "run", (1.0, 16.0));
    let o = robofish_in(
        &dir,
        &[
            "identify",
            run.to_str().unwrap(),
            "--fit",
            "cn,ct,lighthill",
            "--out",
            "fit",
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    let rrd = dir.join("fit").join("identify.rrd");
    let views = check_views(
        &rrd,
        &[
            "Tank floor (m): the head MEASURED",
            "The head's distance from the measurement",
            "The report",
        ],
    );
    let floor = views
        .iter()
        .find(|v| v.name.starts_with("Tank floor"))
        .unwrap();
    for which in ["measured", "refitted", "original"] {
        let e = format!("/identify/floor/01_run_measured_rrd/{which}");
        assert!(
            floor.queries.iter().any(|q| matches(q, &e)),
            "{e} is not in the floor's view: {:?}",
            floor.queries
        );
    }
    let data = RecordingData::read(&rrd).unwrap();
    let report = data
        .text_documents(
            "/identify/report",
            robofish::recording::schema::TIMELINE_TIME,
        )
        .pop()
        .map(|(_, t)| t)
        .unwrap_or_default();
    assert!(report.contains("lighthill"), "{report}");
    screenshot(&rrd, &dir.join("identify.png"));
    if let Ok(out) = std::env::var("ROBOFISH_IDENTIFY_SCREENSHOT_TO") {
        std::fs::copy(dir.join("identify.png"), out).unwrap();
    }
}
