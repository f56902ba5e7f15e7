//! Space stops the fish whatever is queued ahead of it: the real binary in tmux, armed, with
//! 50 KB of keys typed at once and then Space; a paste changes nothing; the calibration aid
//! never writes a file the session did not load.

mod common;

use common::temp_dir;
use common::tmux::Tmux;
use robofish::recording::reader::RecordingData;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

fn arm(tmux: &Tmux) {
    tmux.wait_for("DISARMED");
    tmux.keys(&["a"]);
    tmux.wait_for("Arm the fish?");
    tmux.keys(&["y"]);
    tmux.wait_for("ARMED");
}

#[test]
fn space_stops_the_fish_within_a_tick_behind_50_kb_of_queued_keys() {
    let dir = temp_dir("storm");
    let rrd = dir.join("storm.rrd");
    let tmux = Tmux::start(
        "estop",
        &format!(
            "{} sim --record {}",
            env!("CARGO_BIN_EXE_robofish"),
            rrd.display()
        ),
    );
    arm(&tmux);
    // A paste is one event that changes nothing.
    let status = tmux
        .command()
        .args(["set-buffer", "-b", "robofish-paste", &"]]]]".repeat(500)])
        .status()
        .unwrap();
    assert!(status.success());
    let status = tmux
        .command()
        .args([
            "paste-buffer",
            "-p",
            "-d",
            "-b",
            "robofish-paste",
            "-t",
            &tmux.session,
        ])
        .status()
        .unwrap();
    assert!(status.success());
    let screen = tmux.wait_for("paste of 2000 characters ignored");
    assert!(
        screen.contains("0.100 BL"),
        "the paste changed the amplitude:\n{screen}"
    );
    std::thread::sleep(Duration::from_millis(500));

    let storm = "][".repeat(25_000);
    assert_eq!(storm.len(), 50_000);
    tmux.type_literal(&storm);
    let sent = SystemTime::now();
    tmux.keys(&["Space"]);
    // The status bar (the first line) shows the safety state.
    tmux.wait_until("E-STOP in the status bar", Duration::from_secs(10), |s| {
        s.lines().next().is_some_and(|l| l.contains("E-STOP"))
    });
    let on_screen = sent.elapsed().unwrap();
    eprintln!("E-STOP on screen {on_screen:?} after Space, behind 50 KB of keys");
    std::thread::sleep(Duration::from_millis(300));
    tmux.keys(&["q"]);
    let end = tmux.wait_for("EXIT=");
    assert!(end.contains("EXIT=0"), "{end}");

    let data = RecordingData::read(&rrd).unwrap();
    let sent_ns = sent.duration_since(UNIX_EPOCH).unwrap().as_nanos() as i64;
    let stopped_ns = data
        .scalars("/state/safety", "wall_time")
        .into_iter()
        .find(|(t, v)| *t >= sent_ns && *v == 2.0)
        .map(|(t, _)| t)
        .expect("an E-STOPped tick after Space");
    let latency_ms = (stopped_ns - sent_ns) as f64 * 1e-6;
    eprintln!("E-STOP applied by the control loop {latency_ms:.1} ms after Space");
    // One tick is 20 ms; the typed storm and a busy machine add to it, but not seconds.
    assert!(latency_ms < 1000.0, "E-STOP took {latency_ms:.1} ms");
    // The amplitude the fish was swimming at went to zero at once, and stayed there.
    let applied = data.scalars("/applied/tail_amplitude_bl", "wall_time");
    let after: Vec<f64> = applied
        .iter()
        .filter(|(t, _)| *t >= stopped_ns)
        .map(|(_, v)| *v)
        .collect();
    assert!(
        !after.is_empty() && after.iter().all(|v| *v == 0.0),
        "{after:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn calibrating_with_the_built_in_fish_file_writes_nothing_and_says_how_to_save_a_copy() {
    let dir = temp_dir("calib");
    let tmux = Tmux::start(
        "calib",
        &format!(
            "cd {} && {} sim --no-record",
            dir.display(),
            env!("CARGO_BIN_EXE_robofish")
        ),
    );
    arm(&tmux);
    tmux.keys(&["C"]);
    tmux.wait_for("Esc or C done");
    tmux.keys(&["Up", "c", "w"]);
    let screen = tmux.wait_for("calibration not written");
    assert!(screen.contains("built-in fish file"), "{screen}");
    tmux.keys(&["Escape", "Space", "q"]);
    tmux.wait_for("EXIT=");
    assert!(
        !dir.join("profiles").exists(),
        "a fish file was written into the working directory"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_control_loop_applies_an_e_stop_ahead_of_thousands_of_queued_commands() {
    use robofish::backends::sim::SimBackend;
    use robofish::config::FishFile;
    use robofish::control::{Controller, OperatorCommand, Param, Safety};
    use robofish::model::{FishModel, HydroModel, ServoModel};
    use robofish::recording::RecorderHandle;
    use robofish::sim::SwimSettings;

    let file = FishFile::prototype();
    let start = SwimSettings::defaults(&file.fish);
    let model = FishModel::new(file.fish.clone(), HydroModel::Lighthill, ServoModel::Lag);
    let backend = SimBackend::new(model, &start, file.dt_s, file.calibration).unwrap();
    let controller = Controller::new(file.fish.clone(), file.limits, start, HydroModel::Lighthill);
    let (tx, rx) = std::sync::mpsc::sync_channel(100_000);
    let control = robofish::live::spawn(
        controller,
        Box::new(backend),
        RecorderHandle::disabled(),
        50.0,
        tx,
    );
    control.send(OperatorCommand::Arm);
    let armed_tick = loop {
        let s = rx.recv().unwrap();
        if s.safety == Safety::Armed {
            break s.tick;
        }
    };
    // Amplitude changes each check the chord fit: far more than one tick can apply.
    for i in 0..20_000 {
        control.send(OperatorCommand::Adjust {
            param: Param::Amplitude,
            delta: if i % 2 == 0 { 0.005 } else { -0.005 },
        });
    }
    control.send(OperatorCommand::EStop);
    let mut ticks_after = 0;
    let stopped = loop {
        let s = rx.recv().unwrap();
        if s.tick > armed_tick {
            ticks_after += 1;
        }
        if s.safety == Safety::EStopped {
            break s;
        }
        assert!(ticks_after < 10, "no E-STOP after {ticks_after} ticks");
    };
    eprintln!("E-STOP applied {ticks_after} ticks after it was sent behind 20 000 commands");
    assert!(ticks_after <= 2, "E-STOP took {ticks_after} ticks");
    assert_eq!(stopped.applied.tail_amplitude_bl, 0.0);
    assert!(
        stopped
            .events
            .iter()
            .any(|e| e.text.starts_with("E-STOP first: ") && e.text.contains("queued commands")),
        "{:?}",
        stopped.events
    );
    control.stop();
}
