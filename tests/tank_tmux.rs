//! The dry run an operator does without hardware: `robofish emulate` in one terminal,
//! `robofish tank --port <its path>` in tmux, arm, swim, quit; the board ends e-stopped at
//! neutral, and the session's recording ends with the predicted fish's closing report.

mod common;

use common::tmux::Tmux;
use common::wait_until;
use robofish::recording::reader::RecordingData;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(30);

#[test]
fn tank_interface_on_the_emulator_arms_swims_and_stops() {
    let dir = common::temp_dir("tank-e2e");
    let port = dir.join("board");
    let mut emulator = Command::new(env!("CARGO_BIN_EXE_robofish"))
        .args(["emulate", "--path", port.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let log = Arc::new(Mutex::new(String::new()));
    let stderr = emulator.stderr.take().unwrap();
    let log2 = log.clone();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            log2.lock().unwrap().push_str(&(line + "\n"));
        }
    });
    wait_until("the emulator's port", LIMIT, || port.exists());
    let rrd = dir.join("tank.rrd");
    let tmux = Tmux::start_sized(
        "tank",
        &format!(
            "{} tank --port {} --record {}",
            env!("CARGO_BIN_EXE_robofish"),
            port.display(),
            rrd.display()
        ),
        220,
        40,
    );
    let s = tmux.wait_for("link OK");
    assert!(s.contains("robofish tank |"), "{s}");
    // The robot has no pose sensor: the top view and the path are the model's, and say so.
    assert!(
        s.contains("PREDICTED top view") && s.contains("PREDICTED path"),
        "{s}"
    );
    tmux.keys(&["a"]);
    tmux.wait_for("Arm the fish?");
    tmux.keys(&["y"]);
    tmux.wait_for("board armed");
    // The board moves its servos (what it prints when its pulses change).
    wait_until("the board armed and moving", LIMIT, || {
        log.lock().unwrap().contains("ARMED pulses")
    });
    tmux.keys(&["q"]);
    tmux.wait_for("E-stop and quit?");
    tmux.keys(&["y"]);
    let end = tmux.wait_for("EXIT=");
    assert!(end.contains("EXIT=0"), "{end}");
    wait_until("the board's E-STOP", LIMIT, || {
        let text = log.lock().unwrap();
        text.lines()
            .last()
            .is_some_and(|l| l.starts_with("E-STOP pulses [1500, 1500]"))
    });
    let _ = emulator.kill();
    let _ = emulator.wait();
    // The session quit normally: its closing report is the predicted fish's (or says why
    // there is none: this one is a few seconds long).
    let data = RecordingData::read(&rrd).unwrap();
    let report = data
        .text_documents("/report", "time")
        .pop()
        .expect("a closing report")
        .1;
    assert!(
        report.starts_with("## No report") && report.contains("a report needs"),
        "{report}"
    );
    let _ = std::fs::remove_dir_all(dir);
}
