//! What a real machine at the tank does to a run: paths that are not plain files, two runs at
//! once, signals, a viewer that stalls. Each case against the real binary; device nodes only in
//! a temporary directory of the test's own, never the machine's /dev.

mod common;

use common::{
    finish_within, output_text, refused, robofish_in, signal, spawn_robofish, temp_dir, wait_until,
};
use robofish::recording::reader::RecordingData;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How long a run that must not hang may take.
const NO_HANG: Duration = Duration::from_secs(60);

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A whole recording: read by Rerun's decoder to its end, its stream closed properly.
fn assert_complete(path: &Path) -> RecordingData {
    let mut f = std::fs::File::open(path).unwrap();
    let len = f.metadata().unwrap().len();
    let scan = robofish::recording::framing::scan(&mut f, len)
        .unwrap()
        .expect("a recording");
    assert!(
        scan.finished && scan.damage.is_none(),
        "{}: {scan:?}",
        path.display()
    );
    RecordingData::read(path).unwrap()
}

/// A character device node like /dev/null, made in the test's own directory (as root); None
/// where the system does not allow it.
fn null_device(dir: &Path) -> Option<PathBuf> {
    let node = dir.join("null");
    let c = std::ffi::CString::new(path_str(&node)).unwrap();
    // SAFETY: a path in the test's own directory; makedev(1, 3) is /dev/null's number.
    let made = unsafe { libc::mknod(c.as_ptr(), libc::S_IFCHR | 0o666, libc::makedev(1, 3)) };
    (made == 0).then_some(node)
}

/// What is at `path` (without following a link).
fn kind(path: &Path) -> &'static str {
    robofish::platform::file_kind(std::fs::symlink_metadata(path).unwrap().file_type())
}

fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(path_str(path)).unwrap();
    // SAFETY: a path in the test's own directory.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
}

#[test]
fn a_recording_never_replaces_a_device_a_link_or_a_fifo() {
    // Item 1 and 5: /dev/null, /dev/stdout (a symlink), a symlinked path, a FIFO with a reader.
    let dir = temp_dir("not-regular");
    let target = dir.join("target.rrd");
    std::fs::write(&target, b"someone's data").unwrap();
    let link = dir.join("link.rrd");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let stdout_like = dir.join("stdout");
    std::os::unix::fs::symlink("/proc/self/fd/1", &stdout_like).unwrap();
    let fifo = dir.join("fifo.rrd");
    mkfifo(&fifo);
    // A reader on the FIFO: a writer that opened it would not block, and would write into it.
    let reader_path = fifo.clone();
    let reader = std::thread::spawn(move || {
        use std::io::Read as _;
        use std::os::unix::fs::OpenOptionsExt as _;
        let mut f = std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(&reader_path)
            .unwrap();
        let mut got = vec![];
        let start = std::time::Instant::now();
        while start.elapsed() < Duration::from_secs(3) {
            let mut buf = [0u8; 4096];
            if let Ok(n) = f.read(&mut buf) {
                got.extend_from_slice(&buf[..n]);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        got.len()
    });
    let mut cases = vec![
        (link.clone(), "is a symbolic link, not a regular file"),
        (
            stdout_like.clone(),
            "is a symbolic link, not a regular file",
        ),
        (fifo.clone(), "is a FIFO (named pipe), not a regular file"),
    ];
    let null = null_device(&dir);
    match &null {
        Some(n) => cases.push((n.clone(), "is a character device, not a regular file")),
        None => eprintln!("mknod is not allowed here: /dev/null's case is checked with /dev/null"),
    }
    cases.push((PathBuf::from("/dev/null"), "is a character device"));
    for (path, message) in &cases {
        for force in [false, true] {
            let mut args = vec!["sim", "--headless", "--duration", "2", "--record"];
            args.push(path_str(path));
            if force {
                args.push("--force");
            }
            let child = spawn_robofish(&dir, &args);
            let o = finish_within(child, NO_HANG, &format!("{args:?}"));
            refused(&o, &format!("{args:?}"), message);
        }
    }
    assert_eq!(std::fs::read(&target).unwrap(), b"someone's data");
    // Each is still what it was.
    assert_eq!(kind(&link), "a symbolic link");
    assert_eq!(kind(&stdout_like), "a symbolic link");
    assert_eq!(kind(&fifo), "a FIFO (named pipe)");
    if let Some(n) = &null {
        assert_eq!(kind(n), "a character device");
    }
    assert_eq!(kind(Path::new("/dev/null")), "a character device");
    assert_eq!(
        reader.join().unwrap(),
        0,
        "nothing was written into the FIFO"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn emulate_never_removes_what_is_not_its_own_link() {
    // Items 2 and 10.
    let dir = temp_dir("emulate-path");
    let file = dir.join("notes.txt");
    std::fs::write(&file, b"keep me").unwrap();
    let mut cases = vec![
        (file.clone(), "is a file"),
        (dir.clone(), "is a directory"),
        (PathBuf::from("/proc"), "is a directory"),
        (dir.join("missing/port"), "No such file or directory"),
    ];
    let null = null_device(&dir);
    if let Some(n) = &null {
        cases.push((n.clone(), "is a character device"));
    }
    for (path, message) in &cases {
        let o = finish_within(
            spawn_robofish(&dir, &["emulate", "--path", path_str(path)]),
            NO_HANG,
            "emulate",
        );
        refused(&o, &format!("emulate --path {}", path.display()), message);
    }
    assert_eq!(std::fs::read(&file).unwrap(), b"keep me");
    if let Some(n) = &null {
        assert_eq!(kind(n), "a character device");
    }
    // A live board's link is not taken over by a second one; a dead board's is.
    let port = dir.join("port");
    let first = spawn_robofish(&dir, &["emulate", "--path", path_str(&port)]);
    wait_until("the first board's port", NO_HANG, || {
        std::fs::read_link(&port).is_ok()
    });
    let published = std::fs::read_link(&port).unwrap();
    let o = finish_within(
        spawn_robofish(&dir, &["emulate", "--path", path_str(&port)]),
        NO_HANG,
        "a second emulate",
    );
    refused(&o, "a second emulator on a live path", "is in use");
    assert_eq!(std::fs::read_link(&port).unwrap(), published);
    signal(first.id(), "TERM");
    let o = finish_within(first, NO_HANG, "emulate after SIGTERM");
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(
        std::fs::symlink_metadata(&port).is_err(),
        "its own link is removed at the end"
    );
    // A link left by a board that was killed (to a pseudo-terminal that is gone) is taken.
    std::os::unix::fs::symlink("/dev/pts/999999", &port).unwrap();
    let second = spawn_robofish(&dir, &["emulate", "--path", path_str(&port)]);
    wait_until("the second board's port", NO_HANG, || {
        std::fs::read_link(&port).is_ok_and(|p| p != Path::new("/dev/pts/999999"))
    });
    signal(second.id(), "HUP");
    let o = finish_within(second, NO_HANG, "emulate after SIGHUP");
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(std::fs::symlink_metadata(&port).is_err());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn runs_started_together_each_keep_their_own_recording() {
    // Item 3.
    let dir = temp_dir("same-second");
    let children: Vec<_> = (0..3)
        .map(|_| spawn_robofish(&dir, &["sim", "--headless", "--duration", "2"]))
        .collect();
    let mut printed = vec![];
    for c in children {
        let o = finish_within(c, NO_HANG, "sim");
        assert!(o.status.success(), "{}", output_text(&o));
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        let path = text
            .lines()
            .find_map(|l| l.trim().strip_prefix("recording: "))
            .expect("the recording's name")
            .to_string();
        printed.push(path);
    }
    printed.sort();
    printed.dedup();
    assert_eq!(printed.len(), 3, "{printed:?}");
    for p in &printed {
        assert_complete(&dir.join(p));
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// A headless run at the tank, in real time for `seconds`, recording to `rrd`.
fn tank_run(dir: &Path, port: &Path, rrd: &Path, seconds: &str) -> std::process::Child {
    let profile = concat!(env!("CARGO_MANIFEST_DIR"), "/profiles/turn.toml");
    spawn_robofish(
        dir,
        &[
            "play",
            profile,
            "--on",
            "tank",
            "--port",
            path_str(port),
            "--headless",
            "--loop",
            "--duration",
            seconds,
            "--record",
            path_str(rrd),
        ],
    )
}

fn emulator(dir: &Path) -> (robofish::tank::emulator::Emulator, PathBuf) {
    use robofish::tank::fish_limits::{board_limits, servo_rate_us_per_s};
    let file = robofish::config::FishFile::prototype();
    let port = dir.join("port");
    let emu = robofish::tank::emulator::Emulator::start(
        &port,
        board_limits(&file),
        servo_rate_us_per_s(&file),
    )
    .unwrap();
    (emu, port)
}

#[test]
fn a_second_run_on_a_recording_in_use_is_refused_and_the_first_completes() {
    // Items 4 and 11.
    let dir = temp_dir("in-use");
    let (_emu, port) = emulator(&dir);
    let rrd = dir.join("run.rrd");
    let first = tank_run(&dir, &port, &rrd, "4");
    wait_until("the first run's recording", NO_HANG, || {
        std::fs::metadata(&rrd).is_ok_and(|m| m.len() > 0)
    });
    for force in [false, true] {
        let mut args = vec![
            "sim",
            "--headless",
            "--duration",
            "2",
            "--record",
            path_str(&rrd),
        ];
        if force {
            args.push("--force");
        }
        let o = finish_within(spawn_robofish(&dir, &args), NO_HANG, "a second run");
        let message = if force {
            "is being written by another robofish run"
        } else {
            "already exists; give another name, or add --force"
        };
        refused(&o, &format!("{args:?}"), message);
    }
    let o = finish_within(first, NO_HANG, "the first run");
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(!output_text(&o).contains("could not be compacted"));
    let data = assert_complete(&rrd);
    assert!(data.scalars("/joints/angle_deg", "time").len() > 100);
    // Once the first is done, --force overwrites it (and only then).
    let before = std::fs::read(&rrd).unwrap();
    let o = robofish_in(
        &dir,
        &[
            "sim",
            "--headless",
            "--duration",
            "2",
            "--record",
            path_str(&rrd),
            "--force",
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    assert_ne!(std::fs::read(&rrd).unwrap(), before);
    assert_complete(&rrd);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn every_recording_command_finishes_its_file_on_sigint_sigterm_and_sighup() {
    // Item 7, headless: the simulator (as fast as it goes), a profile on the simulator, a
    // profile at the tank (in real time).
    let dir = temp_dir("signals");
    let (_emu, port) = emulator(&dir);
    let profile = concat!(env!("CARGO_MANIFEST_DIR"), "/profiles/turn.toml");
    for sig in ["INT", "TERM", "HUP"] {
        for what in ["sim", "play", "tank"] {
            let rrd = dir.join(format!("{what}-{sig}.rrd"));
            let child = match what {
                "sim" => spawn_robofish(
                    &dir,
                    &[
                        "sim",
                        "--headless",
                        "--duration",
                        "4000",
                        "--record",
                        path_str(&rrd),
                    ],
                ),
                "play" => spawn_robofish(
                    &dir,
                    &[
                        "play",
                        profile,
                        "--headless",
                        "--loop",
                        "--duration",
                        "4000",
                        "--record",
                        path_str(&rrd),
                    ],
                ),
                _ => tank_run(&dir, &port, &rrd, "600"),
            };
            // Once ticks are on disk (read as a file cut short is), the signal.
            wait_until(&format!("{what} recording ticks"), NO_HANG, || {
                RecordingData::read(&rrd)
                    .is_ok_and(|d| d.scalars("/joints/angle_deg", "time").len() > 20)
            });
            signal(child.id(), sig);
            let o = finish_within(child, NO_HANG, &format!("{what} after SIG{sig}"));
            // The files finished, and the exit says a signal stopped the run (128 + its number).
            let code = match sig {
                "INT" => 130,
                "TERM" => 143,
                _ => 129,
            };
            assert_eq!(
                o.status.code(),
                Some(code),
                "{what} SIG{sig}: exit {:?}: {}",
                o.status,
                output_text(&o)
            );
            assert!(
                stderr(&o).contains(&format!("SIG{sig}"))
                    || output_text(&o).contains(&format!("SIG{sig}")),
                "{what}: the signal is said: {}",
                output_text(&o)
            );
            let data = assert_complete(&rrd);
            let ticks = data.scalars("/joints/angle_deg", "time").len();
            assert!(ticks > 10, "{what} SIG{sig}: {ticks} ticks");
            let events: Vec<String> = data
                .text_log("/events", "time")
                .into_iter()
                .map(|(_, t)| t)
                .collect();
            assert!(
                events.iter().any(|e| e.contains(&format!("SIG{sig}"))),
                "{what} SIG{sig}: no event of it in {events:?}"
            );
            // A headless run says when it stopped against what was asked, and inspect shows it.
            if what != "tank" {
                assert!(
                    events
                        .iter()
                        .any(|e| e.starts_with(&format!("stopped by SIG{sig} at "))
                            && e.contains("of the 4000 s asked")),
                    "{what} SIG{sig}: {events:?}"
                );
                let inspect = robofish_in(&dir, &["inspect", path_str(&rrd)]);
                assert!(
                    output_text(&inspect).contains(&format!("stopped by SIG{sig} at ")),
                    "{}",
                    output_text(&inspect)
                );
            }
            if what == "tank" {
                assert!(
                    events.iter().any(|e| e.starts_with("E-STOP")),
                    "{what} SIG{sig}: the fish was e-stopped: {events:?}"
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_viewer_that_never_answers_never_holds_up_the_run_or_its_file() {
    // Item 6: a listener that accepts and never reads, and a real viewer frozen with SIGSTOP.
    let dir = temp_dir("stalled-viewer");
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let held = std::thread::spawn(move || {
        // Accept, and keep every connection open, unread.
        let mut kept = vec![];
        for s in listener.incoming().take(8).flatten() {
            kept.push(s);
        }
        std::thread::sleep(Duration::from_secs(120));
        drop(kept);
    });
    let _ = held;
    let rrd = dir.join("silent.rrd");
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let started = std::time::Instant::now();
    let o = finish_within(
        spawn_robofish(
            &dir,
            &[
                "sim",
                "--headless",
                "--duration",
                "300",
                "--record",
                path_str(&rrd),
                "--connect",
                &url,
            ],
        ),
        NO_HANG,
        "a run streaming to a silent listener",
    );
    assert!(o.status.success(), "{}", output_text(&o));
    eprintln!(
        "300 s streamed to a silent listener in {:?}",
        started.elapsed()
    );
    let data = assert_complete(&rrd);
    // Every tick of the 300 s is in the file.
    assert_eq!(
        data.scalars("/joints/angle_deg", "time").len(),
        300 * 50 + 1
    );

    // A real viewer (Rerun's own receiver), frozen with SIGSTOP while the run streams to it.
    let version = std::process::Command::new("rerun")
        .arg("--version")
        .output();
    assert!(
        version.is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("0.36.3")),
        "this test needs the Rerun viewer 0.36.3: pip install rerun-sdk==0.36.3 (.ci/test-deps)"
    );
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    // Python's wrapper and the viewer's binary in a group of their own: SIGSTOP freezes the
    // viewer itself.
    let mut viewer = std::process::Command::new("rerun");
    common::own_group_default_signals(&mut viewer);
    let mut viewer = viewer
        .args(["--port", &port.to_string(), "--save"])
        .arg(dir.join("received.rrd"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let group = format!("-{}", viewer.id());
    wait_until("the viewer listening", NO_HANG, || {
        std::net::TcpStream::connect(("127.0.0.1", port)).is_ok()
    });
    group_signal(&group, "STOP");
    let frozen = dir.join("frozen.rrd");
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let o = finish_within(
        spawn_robofish(
            &dir,
            &[
                "sim",
                "--headless",
                "--duration",
                "300",
                "--record",
                path_str(&frozen),
                "--connect",
                &url,
            ],
        ),
        NO_HANG,
        "a run streaming to a frozen viewer",
    );
    group_signal(&group, "CONT");
    group_signal(&group, "KILL");
    let _ = viewer.wait();
    assert!(o.status.success(), "{}", output_text(&o));
    let data = assert_complete(&frozen);
    assert_eq!(
        data.scalars("/joints/angle_deg", "time").len(),
        300 * 50 + 1
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// `kill -SIGNAL -- -PGID`.
fn group_signal(group: &str, signal: &str) {
    let ok = std::process::Command::new("kill")
        .args([&format!("-{signal}"), "--", group])
        .status()
        .unwrap();
    assert!(ok.success(), "kill -{signal} {group}");
}

#[test]
fn a_path_that_is_not_utf8_is_recorded_as_it_can_be_shown() {
    // Item 8.
    use std::os::unix::ffi::OsStrExt as _;
    let dir = temp_dir("not-utf8");
    let name = std::ffi::OsStr::from_bytes(b"run-\xff\xfe.rrd");
    let path = dir.join(name);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_robofish"))
        .current_dir(&dir)
        .args(["sim", "--headless", "--duration", "2", "--record"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", output_text(&o));
    let data = assert_complete(&path);
    let about = data.text_document("/meta/robofish").unwrap();
    assert!(about.contains("run-\u{fffd}\u{fffd}.rrd"), "{about}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn an_unusable_out_folder_is_refused_before_the_search_and_nothing_is_overwritten() {
    // Items 9 and 11.
    let dir = temp_dir("optimize-out");
    let a_file = dir.join("a-file");
    std::fs::write(&a_file, b"x").unwrap();
    for (out, message) in [
        (a_file.clone(), "it is not a directory"),
        (PathBuf::from("/proc/robofish-out"), "cannot create it"),
        (a_file.join("under"), "cannot create it"),
    ] {
        let started = std::time::Instant::now();
        let o = robofish_in(
            &dir,
            &["optimize", "--budget", "40", "--out", path_str(&out)],
        );
        refused(&o, &format!("--out {}", out.display()), message);
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "refused only after {:?}: the search ran first",
            started.elapsed()
        );
    }
    let out = dir.join("results");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("points.csv"), b"an earlier run's").unwrap();
    let o = robofish_in(
        &dir,
        &["optimize", "--budget", "40", "--out", path_str(&out)],
    );
    refused(
        &o,
        "an earlier run's folder",
        "holds an earlier run's points.csv",
    );
    assert_eq!(
        std::fs::read(out.join("points.csv")).unwrap(),
        b"an earlier run's"
    );
    let o = robofish_in(
        &dir,
        &[
            "optimize",
            "--budget",
            "40",
            "--out",
            path_str(&out),
            "--force",
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    assert_ne!(
        std::fs::read(out.join("points.csv")).unwrap(),
        b"an earlier run's"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn from_rrd_never_writes_over_its_input_or_an_existing_file() {
    // Item 11.
    let dir = temp_dir("from-rrd");
    let rrd = dir.join("run.rrd");
    let o = robofish_in(
        &dir,
        &[
            "sim",
            "--headless",
            "--duration",
            "2",
            "--record",
            path_str(&rrd),
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    let before = std::fs::read(&rrd).unwrap();
    let same = dir.join("same.rrd");
    std::fs::hard_link(&rrd, &same).unwrap();
    for output in [rrd.clone(), same.clone(), dir.join(".").join("run.rrd")] {
        for force in [false, true] {
            let mut args = vec![
                "profile",
                "from-rrd",
                path_str(&rrd),
                "-o",
                path_str(&output),
            ];
            if force {
                args.push("--force");
            }
            let o = robofish_in(&dir, &args);
            refused(&o, &format!("{args:?}"), "which this command reads");
        }
    }
    assert_eq!(std::fs::read(&rrd).unwrap(), before);
    let existing = dir.join("profile.toml");
    std::fs::write(&existing, b"# mine").unwrap();
    let o = robofish_in(
        &dir,
        &[
            "profile",
            "from-rrd",
            path_str(&rrd),
            "-o",
            path_str(&existing),
        ],
    );
    refused(&o, "-o onto a file", "a file is already there");
    assert_eq!(std::fs::read(&existing).unwrap(), b"# mine");
    let o = robofish_in(
        &dir,
        &[
            "profile",
            "from-rrd",
            path_str(&rrd),
            "-o",
            path_str(&existing),
            "--force",
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(
        std::fs::read_to_string(&existing)
            .unwrap()
            .contains("[[keyframe]]")
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn leftovers_of_an_interrupted_compaction_are_cleaned_and_long_names_compact() {
    // Item 12.
    let dir = temp_dir("leftovers");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    // A compaction's temporary file of a process that is gone.
    let stale = logs.join(format!(".robofish-{}.compacting", i32::MAX - 7));
    std::fs::write(&stale, vec![0u8; 1 << 20]).unwrap();
    let o = robofish_in(&dir, &["sim", "--headless", "--duration", "2"]);
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(!stale.exists(), "the stale temporary file is removed");
    assert!(
        output_text(&o).contains("interrupted compactions left"),
        "and the run says so: {}",
        output_text(&o)
    );
    // A name as long as the filesystem allows (255 bytes) still compacts.
    let name = format!("{}.rrd", "x".repeat(251));
    let long = dir.join(&name);
    let o = robofish_in(
        &dir,
        &[
            "sim",
            "--headless",
            "--duration",
            "2",
            "--record",
            path_str(&long),
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(
        !output_text(&o).contains("could not be compacted"),
        "{}",
        output_text(&o)
    );
    assert_complete(&long);
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".compacting"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn flags_are_checked_where_they_are_not_used_and_goals_read_as_points() {
    // Item 13.
    let dir = temp_dir("flags");
    for rate in ["nan", "0", "-5", "inf"] {
        let o = robofish_in(
            &dir,
            &["sim", "--headless", "--no-record", "--rate-hz", rate],
        );
        refused(&o, &format!("--rate-hz {rate}"), "--rate-hz");
    }
    let o = robofish_in(
        &dir,
        &[
            "sim",
            "--headless",
            "--no-record",
            "--duration",
            "5",
            "--goal",
            "-3,2",
        ],
    );
    assert!(o.status.success(), "--goal -3,2: {}", output_text(&o));
    let o = robofish_in(
        &dir,
        &["sim", "--headless", "--no-record", "--goal", "1e308,1e308"],
    );
    refused(&o, "--goal 1e308,1e308", "more than 1000 m away");
    assert!(
        stderr(&o).len() < 300,
        "a short message, not a 300-digit number: {}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(dir);
}
