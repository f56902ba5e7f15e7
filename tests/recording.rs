//! Recordings read back through Rerun's own decoder and store: the schema's entities and
//! timelines are there, the rows match the ticks run, the values come back equal; a process
//! killed with SIGKILL leaves a readable file; `inspect` finds the parameter changes.

mod common;

use robofish::backends::sim::SimBackend;
use robofish::cli::session::static_info;
use robofish::config::FishFile;
use robofish::control::{Controller, OperatorCommand, Param};
use robofish::live::Stepper;
use robofish::model::{FishModel, HydroModel, ServoModel};
use robofish::recording::TickRecord;
use robofish::recording::reader::RecordingData;
use robofish::recording::writer::Recorder;
use robofish::recording::{Record, RecordingTarget};
use robofish::sim::{RunSpec, SwimSettings, run};
use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("robofish-rec-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(format!("{name}.rrd"))
}

#[test]
fn a_headless_run_reads_back_with_its_schema_rows_and_values() {
    let file = FishFile::prototype();
    let mut spec = RunSpec::new(file.fish.clone());
    spec.duration_s = 35.0;
    let path = temp("headless");
    let recorder = Recorder::start(
        &RecordingTarget::file(path.clone()),
        static_info(&file, "sim", 50.0),
    )
    .unwrap();
    let log = recorder.handle();
    let mut xs = vec![];
    let mut step = 0u64;
    run(&spec, &mut |s| {
        if step.is_multiple_of(20) {
            let r = TickRecord::from_headless_step(step / 20, s, &spec.settings, &file.calibration);
            xs.push(r.joint_rad[0].to_degrees());
            log.log(Record::Tick(r));
        }
        step += 1;
    })
    .unwrap();
    drop(log);
    assert_eq!(recorder.finish().0, 0);

    let data = RecordingData::read(&path).unwrap();
    assert!(data.damage.is_none());
    let entities = data.entities();
    for e in [
        "/params/frequency_hz",
        "/params/tail_amplitude_bl",
        "/params/wavelength_m",
        "/params/steering_deg",
        "/applied/frequency_hz",
        "/joints/angle_deg",
        "/joints/torque_n_m",
        "/state/speed_m_s",
        "/state/heading_deg",
        "/state/x_m",
        "/world/fish",
        "/world/fish/target_wave",
        "/world/tail_tip",
        "/world/path",
        "/events",
        "/meta/robofish",
        "/meta/fish_file",
    ] {
        assert!(entities.contains(e), "no {e} in {entities:?}");
    }
    let timelines = data.timelines();
    assert!(
        timelines.contains("time") && timelines.contains("tick"),
        "{timelines:?}"
    );
    // The joints every tick (the first value is joint 1's actual angle... after its command).
    let recorded = data.scalars("/joints/angle_deg", "tick");
    assert_eq!(recorded.len(), xs.len(), "one row per recorded tick");
    let actual = data.scalars_at("/joints/angle_deg", 1, "tick");
    for (k, ((tick, q), expected)) in actual.iter().zip(&xs).enumerate() {
        assert_eq!(*tick, k as i64);
        assert_eq!(q, expected, "joint 1 at tick {k}");
    }
    assert_eq!(
        recorded.iter().map(|r| r.0).collect::<Vec<_>>(),
        actual.iter().map(|r| r.0).collect::<Vec<_>>()
    );
    let f = data.scalars("/params/frequency_hz", "time");
    assert_eq!(
        f.last().unwrap().0,
        35_000_000_000,
        "the time timeline is in nanoseconds"
    );
    assert!(
        data.text_document("/meta/fish_file")
            .unwrap()
            .contains("[[servo_calibration]]")
    );
    let _ = std::fs::remove_file(path);
}

/// A 60 s simulated session with parameter changes, driven through the controller as the
/// interface drives it.
fn session_with_changes(path: &std::path::Path) {
    let file = FishFile::prototype();
    let start = SwimSettings::defaults(&file.fish);
    let model = FishModel::new(file.fish.clone(), HydroModel::Lighthill, ServoModel::Lag);
    let backend = SimBackend::new(model, &start, file.dt_s, file.calibration).unwrap();
    let controller = Controller::new(file.fish.clone(), file.limits, start, HydroModel::Lighthill);
    let recorder = Recorder::start(
        &RecordingTarget::file(path.to_path_buf()),
        static_info(&file, "sim", 50.0),
    )
    .unwrap();
    let log = recorder.handle();
    let changes: &[(u64, OperatorCommand)] = &[
        (1, OperatorCommand::Arm),
        (
            500,
            OperatorCommand::Adjust {
                param: Param::Frequency,
                delta: 0.25,
            },
        ),
        (
            1500,
            OperatorCommand::Set {
                param: Param::Amplitude,
                value: 0.12,
            },
        ),
        (
            2500,
            OperatorCommand::Set {
                param: Param::Steering,
                value: 5.0,
            },
        ),
    ];
    let mut stepper = Stepper::new(controller, backend);
    for tick in 0..3000u64 {
        for (_, c) in changes.iter().filter(|(t, _)| *t == tick) {
            stepper.apply(c.clone());
        }
        let s = stepper.step(0.02).unwrap();
        for e in &s.events {
            log.log(Record::Event {
                tick,
                time_s: s.time_s,
                level: robofish::recording::EventLevel::Info,
                text: e.text.clone(),
            });
        }
        log.log(Record::Tick(TickRecord::from(&s)));
    }
    drop(log);
    recorder.finish();
}

#[test]
fn inspect_lists_the_parameter_changes_of_a_60_s_run() {
    let path = temp("inspect");
    session_with_changes(&path);
    let o = Command::new(env!("CARGO_BIN_EXE_robofish"))
        .args(["inspect", path.to_str().unwrap()])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("duration 60.00 s, 3000 ticks"), "{out}");
    assert!(out.contains("parameter changes (3):"), "{out}");
    for line in [
        "10.02 s  frequency_hz       1 -> 1.25",
        "30.02 s  tail_amplitude_bl  0.1 -> 0.12",
        "50.02 s  steering_deg       0 -> 5",
    ] {
        assert!(out.contains(line), "no '{line}' in\n{out}");
    }
    assert!(out.contains("TBF 1.000 -> 1.250 Hz"), "{out}");
    assert!(out.contains("head speed: mean"), "{out}");
    let _ = std::fs::remove_file(path);
}

#[test]
fn inspect_refuses_what_is_not_a_recording() {
    let path = temp("garbage");
    std::fs::write(&path, b"this is not a recording at all").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_robofish"))
        .args(["inspect", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("not a readable Rerun recording"), "{err}");
}

#[test]
fn a_recording_killed_with_sigkill_is_readable_up_to_its_last_second() {
    let path = temp("sigkill");
    let tmux = common::tmux::Tmux::start(
        "sigkill",
        &format!(
            "exec {} sim --record {}",
            env!("CARGO_BIN_EXE_robofish"),
            path.display()
        ),
    );
    let pid = tmux.pane_pid();
    // Three seconds of ticks on disk (read as a file cut short is), then the kill.
    common::wait_until("three seconds on disk", Duration::from_secs(30), || {
        RecordingData::read(&path).is_ok_and(|d| d.scalars("/joints/angle_deg", "tick").len() > 150)
    });
    let killed_at = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64();
    common::signal(pid, "KILL");
    drop(tmux);

    let data = RecordingData::read(&path).expect("readable after SIGKILL");
    let wall = data.scalars("/joints/angle_deg", "wall_time");
    let last = wall.last().expect("some ticks were written").0 as f64 * 1e-9;
    eprintln!(
        "after SIGKILL the newest tick on disk is {:.3} s old",
        killed_at - last
    );
    // The writer flushes every 0.8 s: what the kill loses is less than a flush interval (and
    // the time the kill took to arrive).
    assert!(
        killed_at - last <= 1.0,
        "the newest tick on disk is {:.3} s older than the kill",
        killed_at - last
    );
    assert!(wall.len() > 150, "only {} ticks recorded", wall.len());
    let _ = std::fs::remove_file(path);
}

/// A live session as the real-time loop runs it (its ticks driven here, without the clock) for
/// `ticks`, armed, on `backend`; finished as quitting finishes it. Returns the recording's path.
fn live_session(
    name: &str,
    backend: Box<dyn robofish::backends::Backend>,
    ticks: usize,
    between: &mut dyn FnMut(),
) -> PathBuf {
    use robofish::live::control_loop::ControlLoop;
    let file = FishFile::prototype();
    let start = SwimSettings::defaults(&file.fish);
    let mut controller =
        Controller::new(file.fish.clone(), file.limits, start, HydroModel::Lighthill);
    controller.apply(OperatorCommand::Arm);
    let path = temp(name);
    let backend_name = backend.name();
    let recorder = Recorder::start(
        &RecordingTarget::file(path.clone()),
        static_info(&file, backend_name, 50.0),
    )
    .unwrap();
    let (snapshots, interface) = std::sync::mpsc::sync_channel(8);
    let drain = std::thread::spawn(move || interface.iter().count());
    let (commands, receiver) = std::sync::mpsc::channel();
    let mut control = ControlLoop::new(
        Stepper::new(controller, backend),
        recorder.handle(),
        50.0,
        snapshots,
        receiver,
    );
    for _ in 0..ticks {
        assert!(control.tick(0.0));
        between();
    }
    commands.send(robofish::live::LoopMessage::Stop).unwrap();
    assert!(!control.tick(0.0), "the stop tick ends the loop");
    control.finish();
    let _ = recorder.finish();
    drain.join().unwrap();
    path
}

#[test]
fn a_live_session_quit_normally_ends_with_its_closing_report() {
    let file = FishFile::prototype();
    let start = SwimSettings::defaults(&file.fish);
    let sim = || {
        let model = FishModel::new(file.fish.clone(), HydroModel::Lighthill, ServoModel::Lag);
        Box::new(
            SimBackend::new(model, &start, file.dt_s, file.calibration)
                .unwrap()
                .with_report_window(),
        )
    };
    // 45 s on the simulator: the report of its last five tail beats.
    let long = live_session("live-report", sim(), 45 * 50, &mut || {});
    let inspection = robofish::recording::inspect::Inspection::of(&long).unwrap();
    let report = inspection.report.clone().expect("a closing report");
    assert!(
        report.starts_with("## Report at") && report.contains("| speed |"),
        "{report}"
    );
    assert!(inspection.render().contains("closing report:"));
    // 5 s: too short, and it says how long a report needs.
    let short = live_session("live-short", sim(), 5 * 50, &mut || {});
    let report = robofish::recording::inspect::Inspection::of(&short)
        .unwrap()
        .report
        .expect("the reason there is none");
    assert!(
        report.contains("no report: the run lasted 5.0 s") && report.contains("35.0 s in all"),
        "{report}"
    );

    // At the tank, on a board and host in lockstep: the predicted fish's report (its report
    // over a long run is the predictor's own test), here a short session that says why it has
    // none.
    use robofish::platform::clock::ManualClock;
    use robofish::tank::fish_limits::{board_limits, servo_rate_us_per_s};
    let clock = ManualClock::starting_at(Duration::from_secs(1));
    let port = temp("live-tank-port").with_extension("tty");
    let emulator = robofish::tank::emulator::Emulator::start_with_clock(
        &port,
        board_limits(&file),
        servo_rate_us_per_s(&file),
        clock.clone(),
    )
    .unwrap();
    let backend = robofish::backends::tank::TankBackend::connect_with_clock(
        &port,
        file.fish.clone(),
        file.calibration,
        clock.clone(),
    )
    .unwrap();
    let tank = live_session("live-tank", Box::new(backend), 5 * 50, &mut || {
        // The board's turn: the emulator answers, the clock moves on by the tick.
        let target = clock.now_ms() + 20;
        clock.advance(Duration::from_millis(20));
        common::wait_until("the board at the tick", Duration::from_secs(5), || {
            emulator.status().now_ms >= target
        });
    });
    let report = robofish::recording::inspect::Inspection::of(&tank)
        .unwrap()
        .report
        .expect("the predicted fish's closing report");
    assert!(
        report.starts_with("## No report") && report.contains("a report needs"),
        "{report}"
    );
    let _ = std::fs::remove_file(long);
    let _ = std::fs::remove_file(short);
    let _ = std::fs::remove_file(tank);
}
