//! The dry run an operator does without hardware: `robofish emulate` in one terminal,
//! `robofish tank --port <its path>` in tmux, arm, swim, quit; the board ends e-stopped at
//! neutral.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

fn screen(session: &str) -> String {
    let o = Command::new("tmux")
        .args(["capture-pane", "-p", "-t", session])
        .output()
        .unwrap();
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn wait_for(session: &str, needle: &str) -> String {
    let start = Instant::now();
    loop {
        let s = screen(session);
        if s.contains(needle) {
            return s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "'{needle}' never appeared:\n{s}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn tank_interface_on_the_emulator_arms_swims_and_stops() {
    assert!(
        Command::new("tmux")
            .arg("-V")
            .output()
            .is_ok_and(|o| o.status.success()),
        "needs tmux"
    );
    let dir = std::env::temp_dir().join(format!("robofish-tank-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
    let start = Instant::now();
    while !port.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "the emulator never published its port"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let session = format!("robofish-tank-{}", std::process::id());
    let rrd = dir.join("tank.rrd");
    let ok = Command::new("tmux")
        .args(["new-session", "-d", "-s", &session, "-x", "220", "-y", "40"])
        .arg(format!(
            "{} tank --port {} --record {}; echo EXIT=$?; sleep 30",
            env!("CARGO_BIN_EXE_robofish"),
            port.display(),
            rrd.display()
        ))
        .status()
        .unwrap();
    assert!(ok.success());
    let keys = |k: &[&str]| {
        for key in k {
            Command::new("tmux")
                .args(["send-keys", "-t", &session, key])
                .status()
                .unwrap();
            std::thread::sleep(Duration::from_millis(80));
        }
    };
    let s = wait_for(&session, "link OK");
    assert!(s.contains("robofish tank |"), "{s}");
    // The robot has no pose sensor: the top view and the path are the model's, and say so.
    assert!(
        s.contains("PREDICTED top view") && s.contains("PREDICTED path"),
        "{s}"
    );
    keys(&["a"]);
    wait_for(&session, "Arm the fish?");
    keys(&["y"]);
    wait_for(&session, "board armed");
    std::thread::sleep(Duration::from_secs(2));
    assert!(
        log.lock().unwrap().contains("ARMED pulses"),
        "{}",
        log.lock().unwrap()
    );
    keys(&["q"]);
    wait_for(&session, "E-stop and quit?");
    keys(&["y"]);
    let end = wait_for(&session, "EXIT=");
    assert!(end.contains("EXIT=0"), "{end}");
    std::thread::sleep(Duration::from_millis(500));
    let text = log.lock().unwrap().clone();
    let last = text.lines().last().unwrap_or_default().to_string();
    assert!(
        last.starts_with("E-STOP pulses [1500, 1500]"),
        "the board's last state: {last}\n{text}"
    );
    let _ = Command::new("tmux")
        .args(["kill-session", "-t", &session])
        .status();
    let _ = emulator.kill();
    let _ = emulator.wait();
    let _ = std::fs::remove_dir_all(dir);
}
