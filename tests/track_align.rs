//! A track put on its run's timeline, then the body wave it swam, on synthetic runs whose truth
//! is known: the simulator swims a run with tail-beat frequency steps, its recording is written
//! the way `robofish sim` writes one, and its true three-link midline is sampled like a camera
//! at 30 and 60 fps with 1 mm of noise, on a clock that starts up to 2 s off the run's and runs
//! 100 ppm fast. `robofish track import --to` must find the offset within 5 ms, and
//! `robofish kinematics` on the copy must give the tail-beat frequency within 1 %, the tail
//! amplitude within 3 %, the wavelength within 5 %, the envelope's c1 and c2 within 10 % and
//! the speed within 2 % of the truth.
//!
//! The truth: the command's frequency; the speed of the simulated centre of mass over the
//! window; the amplitude, wavelength and envelope of the noise-free midline at 200 Hz on the
//! run's own clock (the estimator itself is held to an exact analytic wave in
//! tests/kinematics.rs: what is tested here is the sampling, the noise and the alignment).

mod common;

use common::filmed_run::reported_offset;
use common::filmed_run::{Truth, film, swim};
use common::robofish;
use robofish::config::FishFile;
use robofish::tracks::kinematics::{KinematicsOptions, analyse};
use robofish::tracks::{Track, TrackFrame};
use std::path::Path;
use std::process::Command;

/// `robofish track import CSV --to RUN [EXTRA...]`.
fn import_to(csv: &Path, run: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "track",
        "import",
        csv.to_str().unwrap(),
        "--to",
        run.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    robofish(&args)
}

/// The kinematics CSV's `figure -> (measured, commanded, simulator)`.
fn figures(csv: &Path) -> std::collections::BTreeMap<String, [Option<f64>; 3]> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut out = std::collections::BTreeMap::new();
    for line in text.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let value = |i: usize| cells.get(i).and_then(|c| c.parse::<f64>().ok());
        let key = format!("{} ({})", cells[0], cells.get(4).copied().unwrap_or(""));
        out.insert(key, [value(1), value(2), value(3)]);
    }
    out
}

/// The noise-free midline at 200 Hz on the run's clock over `window`.
fn truth_track(truth: &Truth, window: (f64, f64)) -> Track {
    let n = ((window.1 - window.0) * 200.0) as usize;
    Track {
        point_names: ["nose", "joint1", "joint2", "tail_tip"]
            .map(String::from)
            .to_vec(),
        frames: (0..=n)
            .map(|i| {
                let t = window.0 + i as f64 / 200.0;
                TrackFrame {
                    frame: i as i64,
                    time_s: t,
                    points_m: truth
                        .outline_at(t)
                        .iter()
                        .map(|p| Some([p.x, p.y]))
                        .collect(),
                }
            })
            .collect(),
    }
}

fn within(name: &str, got: f64, want: f64, fraction: f64) {
    let error = (got - want).abs() / want.abs();
    println!(
        "  {name}: {got:.5} against {want:.5} ({:.3} %)",
        100.0 * error
    );
    assert!(
        error <= fraction,
        "{name}: {got} against the truth {want}, {:.2} % off (at most {:.1} %)",
        100.0 * error,
        100.0 * fraction
    );
}

#[test]
fn the_offset_and_the_body_wave_of_a_filmed_run_are_found() {
    let dir = common::temp_dir("track-aligned");
    let rrd = dir.join("run.rrd");
    // From rest at 1 Hz, a step to 1.6 Hz, then 1.2 Hz held: the steps make the tail's
    // history unlike itself one beat later.
    let steps = [(0.0, 1.0), (14.0, 1.6), (26.0, 1.2)];
    let duration_s = 62.0;
    let truth = swim(&rrd, &steps, duration_s);
    let fish = FishFile::prototype().fish;
    let window = (38.0, 60.0);
    let options = KinematicsOptions {
        window_s: Some(window),
        body_length_m: Some(fish.body_length_m()),
        wave_origin_m: fish.links[0].length_m,
        frequency_hz: None,
    };
    let exact = analyse(&truth_track(&truth, window), &options).unwrap();
    let speed_m_s =
        (truth.centre_at(window.1) - truth.centre_at(window.0)).norm() / (window.1 - window.0);
    let cases = [
        (30.0, 1.3721, 100.0, 1),
        (60.0, -1.8437, 100.0, 2),
        (30.0, 0.4170, -100.0, 3),
    ];
    for (fps, offset_s, drift_ppm, seed) in cases {
        println!("{fps} fps, hidden offset {offset_s} s, drift {drift_ppm} ppm:");
        let csv = dir.join(format!("video-{seed}.csv"));
        film(
            &truth,
            &csv,
            fps,
            offset_s,
            drift_ppm,
            (offset_s.max(0.0) + 0.5, duration_s - 0.5),
            1e-3,
            seed,
            false,
        );
        let out = import_to(&csv, &rrd, &[]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let (offset, sigma, drift, drift_sigma) = reported_offset(&stdout);
        println!("  offset {offset:+.4} ± {sigma:.4} s, drift {drift:+} ± {drift_sigma} ppm");
        assert!(
            (offset - offset_s).abs() <= 0.005,
            "offset {offset} s found, {offset_s} s hidden:\n{stdout}"
        );
        assert!(
            (drift - drift_ppm).abs() <= 50.0,
            "drift {drift} ppm found, {drift_ppm} hidden"
        );
        // The standard error allows for a servo lagging 0.6 to 1.5 times the file's (about
        // 6 ms at its 20 ms); the fit's own is far under it.
        assert!(
            sigma > 0.0 && sigma < 0.008,
            "the offset's standard error {sigma} s"
        );
        let copy = stdout
            .lines()
            .find_map(|l| l.split("written to ").nth(1))
            .expect("the copy's path")
            .trim()
            .to_string();
        let figures_csv = dir.join(format!("kinematics-{seed}.csv"));
        let out = robofish(&[
            "kinematics",
            &copy,
            "--window",
            &format!("{},{}", window.0, window.1),
            "--out",
            figures_csv.to_str().unwrap(),
        ]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        println!("{stdout}");
        let f = figures(&figures_csv);
        let get = |key: &str| f.get(key).unwrap_or_else(|| panic!("{key} in {f:?}"));
        within(
            "tail-beat frequency",
            get("tail-beat frequency (Hz)")[0].unwrap(),
            1.2,
            0.01,
        );
        let commanded = get("tail-beat frequency (Hz)")[1].expect("the commanded frequency");
        assert!((commanded - 1.2).abs() < 1e-9, "commanded {commanded} Hz");
        within(
            "tail amplitude",
            get("tail amplitude (BL)")[0].unwrap(),
            exact.tail_amplitude_bl(),
            0.03,
        );
        within(
            "wavelength",
            get("wavelength (m)")[0].unwrap(),
            exact.wavelength_m.unwrap(),
            0.05,
        );
        within("c1", get("envelope c1 ()")[0].unwrap(), exact.c1, 0.10);
        within("c2", get("envelope c2 ()")[0].unwrap(), exact.c2, 0.10);
        within("speed", get("speed (m/s)")[0].unwrap(), speed_m_s, 0.02);
        // The simulator's fish at the same command is this very fish, settled: the prediction
        // must agree with what was measured.
        within(
            "the simulator's speed against the measured",
            get("speed (m/s)")[2].unwrap(),
            get("speed (m/s)")[0].unwrap(),
            0.03,
        );
    }
}

#[test]
fn a_steady_run_filmed_after_its_start_is_ambiguous_and_a_mirrored_track_is_named() {
    let dir = common::temp_dir("track-ambiguous");
    let rrd = dir.join("run.rrd");
    let truth = swim(&rrd, &[(0.0, 1.2)], 40.0);
    // The video starts long after the run: every beat is like the last.
    let csv = dir.join("steady.csv");
    film(&truth, &csv, 30.0, 0.8, 0.0, (12.0, 39.0), 1e-3, 7, false);
    let out = import_to(&csv, &rrd, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("ambiguous"), "{stderr}");
    assert!(stderr.contains("--offset SECONDS"), "{stderr}");
    // Nothing was written beside the run.
    let written: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("measured"))
        .collect();
    assert!(written.is_empty(), "{written:?}");
    // By hand, the same track goes in.
    let out = import_to(&csv, &rrd, &["--offset", "0.8"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A track seen in a mirror (its start in view, so the lag itself is clear).
    let mirrored = dir.join("mirrored.csv");
    film(
        &truth,
        &mirrored,
        30.0,
        -0.5,
        0.0,
        (0.0, 39.0),
        1e-3,
        8,
        true,
    );
    let out = import_to(&mirrored, &rrd, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("mirrored"), "{stderr}");
    // The run's file was only read.
    let data = robofish::recording::reader::RecordingData::read(&rrd).unwrap();
    assert!(data.text_document("measured/track/points").is_none());
}

#[test]
fn a_video_of_the_whole_run_to_its_last_tick_is_aligned() {
    // Any video of a whole run starts before its first tick and ends after its last: the
    // run's samples end inside the track, and the alignment must use what they cover.
    let dir = common::temp_dir("track-whole-run");
    let rrd = dir.join("run.rrd");
    let duration_s = 16.0;
    let truth = swim(&rrd, &[(0.0, 1.0), (6.0, 1.6), (11.0, 1.2)], duration_s);
    for (seed, offset_s, span) in [
        (11, 0.0, (0.0, duration_s)),
        (12, -0.6137, (0.0, duration_s + 1.0)),
        (13, 0.2519, (0.3, duration_s)),
    ] {
        let csv = dir.join(format!("whole-{seed}.csv"));
        film(&truth, &csv, 30.0, offset_s, 0.0, span, 1e-3, seed, false);
        let out = import_to(&csv, &rrd, &[]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "offset {offset_s}, run time {span:?}: {stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let (offset, sigma, _, _) = reported_offset(&stdout);
        assert!(
            (offset - offset_s).abs() <= 0.005
                && (offset - offset_s).abs() <= 3.0 * sigma.max(5e-4),
            "offset {offset} ± {sigma} s found, {offset_s} s hidden:\n{stdout}"
        );
    }
}

#[test]
fn what_cannot_be_aligned_is_refused_naming_the_file_and_the_flag() {
    let dir = common::temp_dir("track-align-refusals");
    let rrd = dir.join("run.rrd");
    let truth = swim(&rrd, &[(0.0, 1.0), (4.0, 1.5)], 9.0);
    let csv = dir.join("video.csv");
    film(&truth, &csv, 30.0, 0.3, 0.0, (0.3, 8.5), 1e-3, 5, false);
    let text = |o: &std::process::Output| {
        format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        )
    };
    let csv_arg = csv.to_str().unwrap();
    // --to a file that is not a recording, a directory, a FIFO, an empty file.
    let fifo = dir.join("fifo.rrd");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let empty = dir.join("empty.rrd");
    std::fs::write(&empty, b"").unwrap();
    for (to, says) in [
        (csv_arg.to_string(), "RRF2"),
        (dir.to_str().unwrap().to_string(), "not a regular file"),
        (fifo.to_str().unwrap().to_string(), "not a regular file"),
        (empty.to_str().unwrap().to_string(), "holds no recording"),
    ] {
        let o = robofish(&["track", "import", csv_arg, "--to", &to]);
        assert_eq!(o.status.code(), Some(2), "--to {to}: {}", text(&o));
        assert!(
            text(&o).contains("--to") && text(&o).contains(says),
            "--to {to}: {}",
            text(&o)
        );
    }
    // A recording with no joints (a camera's own, say) is not a run.
    let camera_only = dir.join("camera-only.rrd");
    let rec = rerun::RecordingStreamBuilder::new("robofish")
        .save(&camera_only)
        .unwrap();
    rec.log("measured/state/x_m", &rerun::Scalars::single(1.0))
        .unwrap();
    rec.flush_blocking().unwrap();
    drop(rec);
    let o = import_to(&csv, &camera_only, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("no joint angles"), "{}", text(&o));
    // --offset: a number or `auto`, and only with --to.
    for bad in ["soon", "nan", "1e9"] {
        let o = import_to(&csv, &rrd, &["--offset", bad]);
        assert_eq!(o.status.code(), Some(2), "--offset {bad}: {}", text(&o));
        assert!(
            text(&o).contains(&format!("--offset {bad}")),
            "{}",
            text(&o)
        );
    }
    let o = robofish(&["track", "import", csv_arg, "--offset", "1"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--to"), "{}", text(&o));
    // A recording cut short (a run killed): what it holds is aligned and copied.
    let bytes = std::fs::read(&rrd).unwrap();
    let cut = dir.join("cut.rrd");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let o = import_to(&csv, &cut, &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("cut.measured.rrd"), "{}", text(&o));
    // kinematics --record never writes over what is there (here: the run itself).
    let before = std::fs::read(&rrd).unwrap();
    let copy = dir.join("cut.measured.rrd");
    let o = robofish(&[
        "kinematics",
        copy.to_str().unwrap(),
        "--record",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("--record") && text(&o).contains("a file is already there"),
        "{}",
        text(&o)
    );
    assert_eq!(std::fs::read(&rrd).unwrap(), before);
    // kinematics on a run without an imported track says how to import one.
    let o = robofish(&["kinematics", rrd.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("track import"), "{}", text(&o));
    // Two imports at once each get their own copy.
    let a = Command::new(env!("CARGO_BIN_EXE_robofish"))
        .args(["track", "import", csv_arg, "--to", rrd.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let b = import_to(&csv, &rrd, &[]);
    let a = a.wait_with_output().unwrap();
    assert!(a.status.success() && b.status.success());
    let copies: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("run.measured"))
        .collect();
    assert_eq!(copies.len(), 2, "{copies:?}");
    // And no temporary file is left behind.
    let leftovers: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".robofish-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// `robofish play PROFILE --headless --record RUN` (extra flags after), checked to succeed.
fn played(dir: &Path, profile: &Path, name: &str, extra: &[&str]) -> std::path::PathBuf {
    let rrd = dir.join(format!("{name}.rrd"));
    let mut args = vec![
        "play",
        profile.to_str().unwrap(),
        "--headless",
        "--record",
        rrd.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = robofish(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    rrd
}

/// The run's recorded commands as identify reads them (no measurement needed).
fn commands_of(rrd: &Path) -> robofish::identify::run_data::RunData {
    let log = robofish::tracks::run_log::RunLog::read(rrd).unwrap();
    let n = log.time_s.len();
    robofish::identify::run_data::RunData {
        name: "run".into(),
        path: None,
        fish: log.fish_file.as_ref().unwrap().fish.clone(),
        fish_file: log.fish_file.clone(),
        tick_time_s: log.time_s.clone(),
        joint_command_rad: log.joint_command_rad.clone(),
        frequency_hz: vec![0.0; n],
        steering_rad: vec![0.0; n],
        tail_amplitude_bl: vec![0.1; n],
        measured: vec![],
    }
}

/// A hidden fish's midline, swum on the run's recorded commands (its servo's time constant
/// `lag_scale` times the file's), filmed at 30 fps with 1 mm of noise on a clock `offset_s`
/// off the run's (`t_run = offset + t_video`), as a tracker's CSV.
fn filmed_hidden(
    commands: &robofish::identify::run_data::RunData,
    lag_scale: f64,
    offset_s: f64,
    csv: &Path,
    seed: u64,
) {
    use robofish::identify::synthetic::{CameraModel, Truth, filmed_with_midline};
    let mut fish = commands.fish.clone();
    fish.servo.time_constant_s *= lag_scale;
    let truth = Truth {
        fish,
        trim_rad: [0.0; 2],
    };
    let camera = CameraModel {
        delay_s: 0.0,
        ..CameraModel::default()
    };
    let (_, midlines) = filmed_with_midline(
        commands,
        &truth,
        &camera,
        (robofish::model::Vec2::zeros(), 0.0),
        seed,
    )
    .unwrap();
    let mut text = String::from("frame,time_s");
    for n in ["nose", "joint1", "joint2", "tail_tip"] {
        text.push_str(&format!(",{n}_x_m,{n}_y_m"));
    }
    text.push('\n');
    for (k, (stamp, outline)) in midlines.iter().enumerate() {
        text.push_str(&format!("{k},{:.6}", stamp - offset_s));
        for p in outline {
            text.push_str(&format!(",{:.6},{:.6}", p.x, p.y));
        }
        text.push('\n');
    }
    std::fs::write(csv, text).unwrap();
}

#[test]
fn the_offset_of_each_shipped_profile_filmed_whole_is_found_whatever_the_servos_lag() {
    // Each shipped profile (and the identify plan) played as `robofish play` records it, then
    // swum again by a hidden fish whose servo lags 0.6 to 1.5 times the file's, its midline
    // filmed whole, from before the run's start to after its end: the offset within 2 ms, its
    // standard error covering its error. The servo's extra lag shifts the tail angle as a later
    // clock would; only the run's changes in frequency (and its start from rest) tell them
    // apart, and a run without them must say so in its standard error.
    let dir = common::temp_dir("track-offset-profiles");
    let profiles = Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles");
    let plan = dir.join("identify-plan.toml");
    let o = robofish(&["identify", "plan", "--out", plan.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let runs = [
        (
            "sprint",
            played(&dir, &profiles.join("sprint.toml"), "sprint", &[]),
        ),
        (
            "turn",
            played(&dir, &profiles.join("turn.toml"), "turn", &[]),
        ),
        (
            "cruise",
            played(&dir, &profiles.join("cruise.toml"), "cruise", &[]),
        ),
        (
            "figure-eight",
            played(
                &dir,
                &profiles.join("figure-eight.toml"),
                "figure-eight",
                &["--loop", "--duration", "60"],
            ),
        ),
        ("identify-plan", played(&dir, &plan, "identify-plan", &[])),
    ];
    let mut failures = vec![];
    for (name, rrd) in &runs {
        let commands = commands_of(rrd);
        for (k, lag_scale) in [0.6, 1.0, 1.5].into_iter().enumerate() {
            let hidden_offset_s = -0.7431 - 0.113 * k as f64;
            let csv = dir.join(format!("{name}-{k}.csv"));
            filmed_hidden(&commands, lag_scale, hidden_offset_s, &csv, 3 + k as u64);
            let out = import_to(&csv, rrd, &[]);
            let stdout = String::from_utf8_lossy(&out.stdout);
            if !out.status.success() {
                failures.push(format!(
                    "{name}, servo lag x{lag_scale}: {}",
                    String::from_utf8_lossy(&out.stderr)
                ));
                continue;
            }
            let (offset, sigma, _, _) = reported_offset(&stdout);
            let error = offset - hidden_offset_s;
            let lag_line = stdout
                .lines()
                .find(|l| l.contains("a servo lagging"))
                .unwrap_or("")
                .trim()
                .to_string();
            println!(
                "{name}, servo lag x{lag_scale}: offset error {:+.2} ms, standard error {:.2} \
                 ms; {lag_line}",
                1e3 * error,
                1e3 * sigma
            );
            // The file's own servo: within 2 ms. Any servo: within two standard errors.
            if (lag_scale == 1.0 && error.abs() > 0.002) || error.abs() > 2.0 * sigma {
                failures.push(format!(
                    "{name}, servo lag x{lag_scale}: offset {offset:.4} ± {sigma:.4} s found, \
                     {hidden_offset_s:.4} s hidden\n{stdout}"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
