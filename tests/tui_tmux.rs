//! The real binary in a real terminal: tmux runs `robofish sim`, keys are typed, the screen is
//! read, the operator quits, and the recording is read back to find what was typed.

mod common;

use common::tmux::Tmux;
use robofish::recording::reader::RecordingData;
use std::time::Duration;

#[test]
fn operator_session_in_tmux_is_recorded() {
    let dir = std::env::temp_dir().join(format!("robofish-tmux-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("session.rrd");
    let tmux = Tmux::start(
        "e2e",
        &format!(
            "{} sim --record {}",
            env!("CARGO_BIN_EXE_robofish"),
            rrd.display()
        ),
    );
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
    // The session ends with its E-STOP, then its closing report (too short for one here).
    let n = events.len();
    assert!(events[n - 2].starts_with("E-STOP"), "{events:?}");
    assert!(
        events[n - 1].starts_with("no report: the run lasted"),
        "{events:?}"
    );
    // The applied frequency ramps to the typed value.
    let ticks = data.scalars("/joints/angle_deg", "tick");
    assert!(ticks.len() > 100, "{} ticks recorded", ticks.len());
    let f = data.scalars("/params/frequency_hz", "tick");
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
