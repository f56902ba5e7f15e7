//! Every flag and file a user can get wrong, tried on the real binary: each gets a clear message
//! with exit code 2, never a panic, a hang or a report of nonsense.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

mod common;
use common::{refused, robofish, robofish_in, stderr, temp_dir, toml_with};

/// `robofish sim --headless --no-record --fish PATH`.
fn sim_with_fish(path: &std::path::Path) -> Output {
    robofish(&[
        "sim",
        "--headless",
        "--no-record",
        "--fish",
        path.to_str().unwrap(),
    ])
}

const PROTOTYPE: &str = include_str!("../profiles/fish-74cm.toml");

/// The prototype's fish file with `key = old` in `[table]` replaced by `key = new`.
fn fish_with(table: &str, key: &str, new: &str) -> String {
    toml_with(PROTOTYPE, table, key, new)
}

#[test]
fn sim_flags_beyond_the_operator_limits_are_refused_with_the_limit() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["--steering", "45"],
            "--steering 45: the steering bias must be from -20 to 20 degrees",
        ),
        (
            &["--tbf", "10"],
            "--tbf 10: the tail-beat frequency must be from 0.05 to 3 Hz",
        ),
        (
            &["--tbf", "-1"],
            "--tbf -1: the tail-beat frequency must be from 0.05 to 3 Hz",
        ),
        (
            &["--wavelength", "1e308"],
            "the wavelength must be from 0.3 to 5 m",
        ),
        (&["--amplitude", "nan"], "the tail amplitude must be from 0"),
        (&["--goal", "1e308,1e308"], "a goal must be within 1000 m"),
        (
            &["--dt", "1e-7"],
            "--dt 1e-7: the integration step must be from 0.0001",
        ),
        // Headless runs step at the batch step (half the fastest time constant at most).
        (&["--dt", "0.011"], "at most half the servo's"),
        (
            &["--tbf", "30", "--unlimited"],
            "must be from 0.05 to 20 Hz (--unlimited)",
        ),
    ];
    for (flags, message) in cases {
        let mut args = vec!["sim", "--headless", "--no-record"];
        args.extend_from_slice(flags);
        refused(&robofish(&args), &format!("{flags:?}"), message);
    }
}

#[test]
fn the_live_loop_s_flags_are_refused_naming_the_flag_and_what_is_allowed() {
    // Refused before the terminal is asked for: each says so from a script too.
    let cases: &[(&[&str], &str)] = &[
        (
            &["sim", "--goal", "1,1"],
            "--goal in the live interface goes with --camera",
        ),
        (
            &["sim", "--camera", "synthetic", "--goal", "5,0.5"],
            "--goal 5,0.5: the camera's floor is 0 to 2.46 m along X and 0 to 1.38 m along Y",
        ),
        (
            &["sim", "--camera", "synthetic", "--goal", "1,-0.1"],
            "the camera's floor is 0 to",
        ),
        (
            &["sim", "--camera", "synthetic", "--fence-margin", "-0.1"],
            "--fence-margin -0.1: must be from 0 to 1 m",
        ),
        (
            &["sim", "--camera", "synthetic", "--fence-margin", "nan"],
            "--fence-margin NaN: must be from 0 to 1 m",
        ),
        (
            &["tank", "--port", "/dev/null", "--goal", "1,1"],
            "--camera",
        ),
        (
            &["sim", "--tank", "tank.toml"],
            "--tank tank.toml: goes with --camera (the tank the camera is calibrated in), or with \
             `sim --headless --goal X,Y`",
        ),
        (
            &["sim", "--headless", "--tank", "tank.toml"],
            "--tank tank.toml: headless, the tank is for navigation (--goal X,Y in its metres)",
        ),
    ];
    for (args, message) in cases {
        refused(&robofish(args), &format!("{args:?}"), message);
    }
    // A profile that hands the steering to the loop: refused without a camera (naming its
    // keyframe), headless with one, and with a waypoint off the camera's floor.
    let route = concat!(env!("CARGO_MANIFEST_DIR"), "/profiles/camera-route.toml");
    let dir = common::temp_dir("loop-profile-flags");
    let off = dir.join("off.toml");
    std::fs::write(
        &off,
        "name = \"off\"\n[route]\nwaypoints_m = [[1, 1], [5, 1]]\n[[keyframe]]\ntime_s = 0\n\
         guidance = \"route\"\n[[keyframe]]\ntime_s = 5\n",
    )
    .unwrap();
    let off = off.to_str().unwrap();
    let cases: &[(&[&str], String)] = &[
        (
            &["play", route],
            format!("{route}: keyframe[1] hands the steering to the closed loop"),
        ),
        (
            &["play", route, "--headless", "--no-record"],
            "play it in the live interface with --camera".into(),
        ),
        (
            &["play", route, "--camera", "synthetic", "--headless"],
            "--camera goes with the live interface (leave out --headless)".into(),
        ),
        (
            &["play", off, "--camera", "synthetic"],
            format!(
                "{off}: route.waypoints_m[1] = [5, 1] is off the camera's floor: 0 to 2.46 m \
                 along X and 0 to 1.38 m along Y"
            ),
        ),
    ];
    for (args, message) in cases {
        refused(&robofish(args), &format!("{args:?}"), message);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn unlimited_lets_a_study_go_beyond_the_operator_limits() {
    let o = robofish(&[
        "sim",
        "--headless",
        "--no-record",
        "--json",
        "--tbf",
        "4",
        "--unlimited",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["settings"]["frequency_hz"].as_f64(), Some(4.0));
}

#[test]
fn play_refuses_the_durations_sim_refuses() {
    for d in ["0", "NaN", "1e9", "-3", "inf"] {
        let o = robofish(&[
            "play",
            concat!(env!("CARGO_MANIFEST_DIR"), "/profiles/turn.toml"),
            "--headless",
            "--no-record",
            "--duration",
            d,
        ]);
        refused(&o, &format!("--duration {d}"), "--duration");
        assert!(stderr(&o).contains("must be more than 0"), "{}", stderr(&o));
    }
}

#[test]
fn physics_that_cannot_be_right_is_refused_with_file_and_key() {
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "servo",
            "time_constant_s",
            "0.0001",
            "servo.time_constant_s = 0.0001 is not allowed: it must be from 0.001 to 1 seconds",
        ),
        (
            "servo",
            "time_constant_s",
            "0.005",
            "simulation.dt_s = 0.001 is not allowed: it must be from 0.0001 to 0.01 seconds, and at most a tenth",
        ),
        ("head", "mass_kg", "0", "head.mass_kg = 0 is not allowed"),
        (
            "body",
            "mass_kg",
            "1e300",
            "body.mass_kg = 1e300 is not allowed",
        ),
        (
            "tail",
            "length_m",
            "1e-9",
            "tail.length_m = 1e-9 is not allowed",
        ),
        ("water", "density_kg_m3", "1e300", "water.density_kg_m3"),
        (
            "steering",
            "heading_gain",
            "1e6",
            "steering.heading_gain = 1e6 is not allowed",
        ),
        (
            "gait",
            "frequency_hz",
            "100",
            "gait.frequency_hz = 100 is not allowed: it must be from 0.05 to limits.max_frequency_hz = 3 hertz",
        ),
        (
            "gait",
            "tail_amplitude_bl",
            "0.3",
            "gait.tail_amplitude_bl = 0.3 is not allowed: it must be from 0 to limits.max_tail_amplitude_bl = 0.25 BL",
        ),
        (
            "simulation",
            "dt_s",
            "1e-7",
            "simulation.dt_s = 1e-7 is not allowed",
        ),
    ];
    let dir = temp_dir("physics");
    for (table, key, value, message) in cases {
        let path = dir.join(format!("{table}-{key}.toml"));
        std::fs::write(&path, fish_with(table, key, value)).unwrap();
        let o = robofish(&[
            "sim",
            "--headless",
            "--no-record",
            "--fish",
            path.to_str().unwrap(),
        ]);
        let what = format!("{table}.{key} = {value}");
        refused(&o, &what, message);
        assert!(
            stderr(&o).contains(path.to_str().unwrap()),
            "{what}: {}",
            stderr(&o)
        );
        assert!(
            !stderr(&o).contains("--tbf"),
            "{what} blames a flag: {}",
            stderr(&o)
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_light_link_in_dense_water_that_the_step_cannot_follow_is_refused() {
    // Each value is within its own range; together they make a stiff fish: a tail of 10 g in
    // water twice as dense, with ten times the drag. Its servo is weak enough (20 mN m) that
    // the motor's own time scale (14 ms) is not what refuses it.
    let mut text = PROTOTYPE.to_string();
    for (table, key, value) in [
        ("tail", "mass_kg", "0.01"),
        ("tail", "depth_m", "0.005"),
        ("water", "density_kg_m3", "2000.0"),
        ("water", "normal_drag_coefficient", "10.0"),
        ("servo", "stall_torque_n_m", "0.02"),
    ] {
        text = toml_with(&text, table, key, value);
    }
    let dir = temp_dir("stiff");
    let path = dir.join("stiff.toml");
    std::fs::write(&path, &text).unwrap();
    refused(
        &sim_with_fish(&path),
        "a stiff fish",
        "simulation.dt_s = 0.001 is not allowed: the tail link's sideways motion has a time scale",
    );
    // The same tail on the prototype's servo: its motor would whip the 10 g tail round faster
    // than the step follows.
    std::fs::write(&path, toml_with(&text, "servo", "stall_torque_n_m", "1.11")).unwrap();
    refused(
        &sim_with_fish(&path),
        "a strong motor on a light tail",
        "and of the motor's (joint inertia times no-load speed over stall torque)",
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn presets_beyond_the_limits_or_the_keys_are_refused() {
    let dir = temp_dir("presets");
    let beyond = PROTOTYPE.replacen("frequency_hz = 0.5", "frequency_hz = 5.0", 1);
    assert_ne!(beyond, PROTOTYPE, "the prototype has a preset at 0.5 Hz");
    let path = dir.join("beyond.toml");
    std::fs::write(&path, beyond).unwrap();
    refused(
        &sim_with_fish(&path),
        "a preset at 5 Hz",
        "frequency_hz = 5 is not allowed: it must be from 0.05 to limits.max_frequency_hz = 3",
    );
    // 80 000 presets: refused at once (only nine keys reach a preset), not validated for minutes.
    let mut many = PROTOTYPE.to_string();
    for i in 0..80_000 {
        many.push_str(&format!(
            "\n[[presets]]\nname = \"p{i}\"\nfrequency_hz = 1.0\ntail_amplitude_bl = 0.1\nwavelength_m = 1.0\nenvelope_ratio = 0.0868\n"
        ));
    }
    let path = dir.join("many.toml");
    std::fs::write(&path, many).unwrap();
    let started = std::time::Instant::now();
    refused(
        &sim_with_fish(&path),
        "80 000 presets",
        "a fish file holds at most 9 presets",
    );
    eprintln!("80 000 presets refused in {:?}", started.elapsed());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn pipes_devices_directories_and_binary_files_are_not_read_as_fish_files() {
    let dir = temp_dir("special");
    let fifo = dir.join("fifo.toml");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success(),
        "mkfifo"
    );
    let binary = dir.join("binary.toml");
    std::fs::write(&binary, [0xff, 0xfe, 0x00, 0x9f, 0x92, 0x96]).unwrap();
    let empty = dir.join("empty.toml");
    std::fs::write(&empty, "").unwrap();
    let cases: Vec<(PathBuf, &str)> = vec![
        (fifo, "not a regular file"),
        (PathBuf::from("/dev/urandom"), "not a regular file"),
        (dir.clone(), "it is a directory"),
        (binary, "not UTF-8 text"),
        (empty, "missing field"),
    ];
    for (path, message) in cases {
        for command in [
            &["sim", "--headless", "--no-record"][..],
            &["emulate", "--path", "/nonexistent/x"][..],
        ] {
            let mut args = command.to_vec();
            args.extend(["--fish", path.to_str().unwrap()]);
            refused(
                &robofish(&args),
                &format!("{command:?} --fish {}", path.display()),
                message,
            );
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_recording_that_cannot_be_written_is_one_clear_message() {
    let dir = temp_dir("record");
    let cases: Vec<(PathBuf, &str)> = vec![
        (dir.clone(), "it is a directory"),
        // A device is never written to (nor replaced by a file), whatever it is.
        (
            PathBuf::from("/dev/full"),
            "is a character device, not a regular file",
        ),
        (
            PathBuf::from("/proc/robofish.rrd"),
            "cannot write the recording /proc/robofish.rrd",
        ),
    ];
    for (path, cause) in cases {
        let o = robofish(&["sim", "--headless", "--record", path.to_str().unwrap()]);
        let what = format!("--record {}", path.display());
        refused(&o, &what, cause);
        assert_eq!(
            stderr(&o).matches(cause).count(),
            1,
            "{what}: said more than once: {}",
            stderr(&o)
        );
        assert_eq!(stderr(&o).lines().count(), 1, "{what}: {}", stderr(&o));
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn without_a_terminal_the_interface_says_so_and_leaves_no_recording() {
    let dir = temp_dir("noterm");
    for args in [
        &[][..],
        &["sim"][..],
        &[
            "play",
            concat!(env!("CARGO_MANIFEST_DIR"), "/profiles/turn.toml"),
        ][..],
    ] {
        let o = robofish_in(&dir, args);
        refused(
            &o,
            &format!("{args:?}"),
            "the live interface needs a terminal",
        );
    }
    assert!(!dir.join("logs").exists(), "a recording was left behind");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    let dir = temp_dir("pipe");
    let rrd = dir.join("run.rrd");
    let o = robofish(&["sim", "--headless", "--record", rrd.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for args in [
        vec!["inspect", rrd.to_str().unwrap()],
        vec!["profile", "fish"],
        vec!["sim", "--headless", "--no-record"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_robofish"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Like `| head -c 1`: read one byte, then close the pipe.
        let mut stdout = child.stdout.take().unwrap();
        let mut one = [0u8; 1];
        std::io::Read::read_exact(&mut stdout, &mut one).unwrap();
        drop(stdout);
        let out = child.wait_with_output().unwrap();
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!e.contains("panicked"), "{args:?}: {e}");
        assert!(out.status.success(), "{args:?}: {:?} {e}", out.status);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn headless_navigation_in_a_tank_file_keeps_its_fence_and_refuses_a_goal_off_its_floor() {
    let dir = common::temp_dir("headless-tank");
    let tank = dir.join("tank.toml");
    let walled = common::camera_rig::tank_text(true)
        .replace("length_m = 1.54", "length_m = 4.0")
        .replace("width_m = 0.86", "width_m = 3.0");
    std::fs::write(&tank, walled).unwrap();
    let t = tank.to_str().unwrap();
    // The fish starts 40 % along the floor, in the middle across (1.6, 1.5), heading along X:
    // a goal near the far wall, behind and to the side, takes it round inside the fence.
    let o = robofish(&[
        "sim",
        "--headless",
        "--no-record",
        "--goal",
        "0.6,2.4",
        "--tank",
        t,
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}{out}", stderr(&o));
    assert!(
        out.contains("navigation to (0.60, 2.40) m: arrived after"),
        "{out}"
    );
    assert!(out.contains("the nose came"), "{out}");
    let o = robofish(&[
        "sim",
        "--headless",
        "--no-record",
        "--goal",
        "4.5,1",
        "--tank",
        t,
    ]);
    refused(
        &o,
        "a goal off the tank's floor",
        &format!("--goal 4.5,1: the tank's floor ({t}) is 0 to 4 m along X and 0 to 3 m along Y"),
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_start_off_the_fence_or_badly_written_is_refused_naming_what_is_allowed() {
    let dir = temp_dir("start-flags");
    let tank = dir.join("tank.toml");
    std::fs::write(
        &tank,
        common::camera_rig::tank_text(true)
            .replace("length_m = 1.54", "length_m = 4.0")
            .replace("width_m = 0.86", "width_m = 3.0"),
    )
    .unwrap();
    let tank = tank.to_str().unwrap();
    let headless = [
        "sim",
        "--headless",
        "--no-record",
        "--goal",
        "2,1",
        "--tank",
        tank,
    ];
    let live = ["sim", "--camera", "synthetic", "--tank", tank];
    let cases: &[(&[&str], &str, &str)] = &[
        (
            &headless,
            "1,2",
            "--start \"1,2\": give X,Y,DEG, three numbers",
        ),
        (&headless, "1,1,nan", "--start \"1,1,nan\": give X,Y,DEG"),
        (&headless, "a,b,c", "give X,Y,DEG"),
        (
            &headless,
            "0.05,1,0",
            "--start 0.05,1,0: the head at (0.05, 1) m is outside the fence, 0.15 m inside the \
             4 x 3 m floor's walls: from 0.15 to 3.85 m along X and 0.15 to 2.85 m along Y",
        ),
        (
            &headless,
            "1,1,720",
            "--start 1,1,720: the heading 720 degrees must be from -360 to 360",
        ),
        (&live, "3.9,2.9,0", "is outside the fence"),
        // The head inside, the tail through the wall behind it.
        (
            &live,
            "3.802,1.5,180",
            "--start 3.802,1.5,180: the fish's tail's tip would be at (4.41, 1.50) m, outside the \
             fence, 0.15 m inside the 4 x 3 m floor's walls (from 0.15 to 3.85 m along X and \
             0.15 to 2.85 m along Y): the fish, 0.74 m long, lies straight behind its head's \
             centre",
        ),
        (
            &headless,
            "1,0.4,90",
            "the fish's tail's tip would be at (1.00, -0.",
        ),
        (
            &live,
            "-1,1,0",
            "--start -1,1,0: the head at (-1, 1) m is outside the fence",
        ),
    ];
    for (args, start, message) in cases {
        let mut args = args.to_vec();
        args.extend_from_slice(&["--start", start]);
        refused(&robofish(&args), &format!("{args:?}"), message);
    }
    // A real camera films a real fish: there is none to place.
    let o = robofish(&[
        "sim",
        "--camera",
        "video.mp4",
        "--tank",
        tank,
        "--start",
        "1,1,0",
    ]);
    refused(
        &o,
        "--start with a video",
        "--start 1,1,0: places the simulated fish",
    );
    // Without a tank there is no floor to place it on.
    let o = robofish(&["sim", "--camera", "synthetic", "--start", "1,1,0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--tank"), "{}", stderr(&o));
}
