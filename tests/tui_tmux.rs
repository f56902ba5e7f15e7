//! The real binary in a real terminal: tmux runs `robofish sim`, keys are typed, the screen is
//! read, the operator quits, and the recording is read back to find what was typed.

use robofish::recording::reader::RecordingData;
use std::process::Command;
use std::time::{Duration, Instant};

struct Tmux {
    session: String,
}

impl Tmux {
    fn start(command: &str) -> Self {
        let version = Command::new("tmux").arg("-V").output();
        assert!(
            version.is_ok_and(|o| o.status.success()),
            "this test needs tmux (apt-get install tmux)"
        );
        let session = format!("robofish-e2e-{}", std::process::id());
        let status = Command::new("tmux")
            .args(["new-session", "-d", "-s", &session, "-x", "120", "-y", "40"])
            .arg(format!("{command}; echo EXIT=$?; sleep 30"))
            .status()
            .unwrap();
        assert!(status.success());
        Self { session }
    }

    fn keys(&self, keys: &[&str]) {
        for k in keys {
            let ok = Command::new("tmux")
                .args(["send-keys", "-t", &self.session, k])
                .status()
                .unwrap();
            assert!(ok.success());
            std::thread::sleep(Duration::from_millis(60));
        }
    }

    fn screen(&self) -> String {
        let o = Command::new("tmux")
            .args(["capture-pane", "-p", "-t", &self.session])
            .output()
            .unwrap();
        String::from_utf8_lossy(&o.stdout).into_owned()
    }

    fn wait_for(&self, needle: &str) -> String {
        let start = Instant::now();
        loop {
            let s = self.screen();
            if s.contains(needle) {
                return s;
            }
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "'{needle}' never appeared; the screen:\n{s}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux")
            .args(["kill-session", "-t", &self.session])
            .status();
    }
}

#[test]
fn operator_session_in_tmux_is_recorded() {
    let dir = std::env::temp_dir().join(format!("robofish-tmux-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("session.rrd");
    let tmux = Tmux::start(&format!(
        "{} sim --record {}",
        env!("CARGO_BIN_EXE_robofish"),
        rrd.display()
    ));
    tmux.wait_for("DISARMED");
    tmux.keys(&["a"]);
    tmux.wait_for("Arm the fish?");
    tmux.keys(&["y"]);
    tmux.wait_for("ARMED");
    tmux.keys(&["Up", "Up", "]", "Left"]);
    let screen = tmux.wait_for("1.100 Hz");
    assert!(screen.contains("0.105 BL"), "{screen}");
    assert!(screen.contains("1.000 deg"), "{screen}");
    // Let the fish swim a little, then quit: armed, so it asks.
    std::thread::sleep(Duration::from_secs(2));
    tmux.keys(&["q"]);
    tmux.wait_for("E-stop and quit?");
    tmux.keys(&["y"]);
    let end = tmux.wait_for("EXIT=");
    assert!(end.contains("EXIT=0"), "{end}");
    assert!(end.contains("control loop:"), "{end}");

    let data = RecordingData::read(&rrd).expect("the recording is readable");
    let events: Vec<String> = data
        .text_log("/events", "time")
        .into_iter()
        .map(|(_, t)| t)
        .collect();
    for expected in [
        "armed",
        "TBF 1.000 -> 1.050 Hz",
        "TBF 1.050 -> 1.100 Hz",
        "tail amplitude 0.100 -> 0.105 BL",
        "steering 0.000 -> 1.000 deg",
    ] {
        assert!(
            events.iter().any(|e| e == expected),
            "no '{expected}' in {events:?}"
        );
    }
    assert!(events.last().unwrap().starts_with("E-STOP"), "{events:?}");
    // The applied frequency ramps to the typed value.
    let f = data.scalars("/params/frequency_hz", "tick");
    assert!(f.len() > 100, "{} ticks recorded", f.len());
    assert!(
        f.iter().any(|(_, v)| (v - 1.1).abs() < 1e-9),
        "frequency never reached 1.1 Hz"
    );
    // The live metrics are recorded as they update.
    assert!(
        !data.scalars("/metrics/speed_m_s", "time").is_empty(),
        "no live metrics recorded"
    );
    let _ = std::fs::remove_dir_all(dir);
}
