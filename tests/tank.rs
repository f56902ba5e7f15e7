//! The host backend against the emulated board on a pseudo-terminal, in real time: arm, stream
//! set-points, e-stop; the host goes silent and the board is neutral within 300 ms; the port
//! closes and the host reports LOST, then reconnects; garbage on the line is counted and
//! survived; set-points never leave the calibrated limits.

use robofish::backends::tank::TankBackend;
use robofish::config::FishFile;
use robofish::control::{Controller, OperatorCommand, Param, Safety};
use robofish::live::{Snapshot, Stepper};
use robofish::model::HydroModel;
use robofish::sim::SwimSettings;
use robofish::tank::emulator::Emulator;
use robofish::tank::fish_limits::{board_limits, servo_rate_us_per_s};
use robofish::tank::link::LinkState;
use std::path::PathBuf;
use std::time::{Duration, Instant};

struct Rig {
    file: FishFile,
    path: PathBuf,
    stepper: Stepper<TankBackend>,
}

impl Rig {
    fn drive(&mut self, ticks: usize) -> Snapshot {
        let mut last = None;
        for _ in 0..ticks {
            let t = Instant::now();
            let s = self.stepper.step(0.02).unwrap();
            last = Some(s);
            std::thread::sleep(Duration::from_millis(20).saturating_sub(t.elapsed()));
        }
        last.unwrap()
    }

    fn link(&mut self) -> LinkState {
        self.drive(1).telemetry.link.unwrap().state
    }
}

fn start_emulator(file: &FishFile, path: &std::path::Path) -> Emulator {
    Emulator::start(path, board_limits(file), servo_rate_us_per_s(file)).unwrap()
}

fn rig(name: &str) -> (Rig, Emulator) {
    rig_with(name, |_| {})
}

/// A rig whose host calibration is edited (the board keeps the shipped limits).
fn rig_with(name: &str, edit: impl FnOnce(&mut FishFile)) -> (Rig, Emulator) {
    let mut file = FishFile::prototype();
    let path = std::env::temp_dir().join(format!("robofish-tank-{}-{name}", std::process::id()));
    let emulator = start_emulator(&file, &path);
    edit(&mut file);
    let backend = TankBackend::connect(&path, file.fish.clone(), file.calibration).unwrap();
    let start = SwimSettings::defaults(&file.fish);
    let controller = Controller::new(file.fish.clone(), file.limits, start, HydroModel::Lighthill);
    (
        Rig {
            file,
            path,
            stepper: Stepper::new(controller, backend),
        },
        emulator,
    )
}

#[test]
fn arm_stream_and_estop_through_the_emulated_board() {
    let (mut rig, emu) = rig("arm");
    assert_eq!(rig.stepper.backend().hello().unwrap().joints.len(), 2);
    rig.drive(10);
    assert!(!emu.status().armed, "boots disarmed");
    rig.stepper.apply(OperatorCommand::Arm);
    let s = rig.drive(75);
    let link = s.telemetry.link.unwrap();
    assert_eq!(link.state, LinkState::Ok);
    assert!(link.board_armed);
    let rtt = link.rtt_ms.unwrap();
    assert!(rtt < 100.0, "round trip {rtt} ms");
    let st = emu.status();
    assert!(st.armed);
    assert!(
        st.commanded_us.iter().any(|&p| p != 1500),
        "the board moves: {:?}",
        st.commanded_us
    );
    // The reported pulses come back as joint angles near the commands.
    assert!(s.telemetry.joint_rad.iter().any(|q| q.abs() > 0.01));
    rig.stepper.apply(OperatorCommand::EStop);
    rig.drive(5);
    let st = emu.status();
    assert!(st.estop_latched && !st.armed);
    assert_eq!(st.commanded_us, vec![1500, 1500]);
    // Latched: set-points do nothing until an explicit ARM.
    rig.drive(10);
    assert_eq!(emu.status().commanded_us, vec![1500, 1500]);
}

#[test]
fn a_silent_host_leaves_the_board_neutral_within_300_ms() {
    let (mut rig, emu) = rig("silent");
    rig.stepper.apply(OperatorCommand::Arm);
    rig.drive(60);
    assert!(emu.status().armed);
    let silent_from = Instant::now();
    let mut neutral_after = None;
    while silent_from.elapsed() < Duration::from_millis(600) {
        let st = emu.status();
        if !st.armed && st.commanded_us == vec![1500, 1500] {
            neutral_after = Some(silent_from.elapsed());
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let after = neutral_after.expect("the board went neutral");
    assert!(
        after <= Duration::from_millis(300 + 40),
        "neutral after {after:?}"
    );
    assert!(emu.status().watchdog_tripped);
}

#[test]
fn a_closed_port_is_lost_then_reconnected_and_garbage_is_survived() {
    let (mut rig, emu) = rig("lost");
    rig.stepper.apply(OperatorCommand::Arm);
    rig.drive(30);
    // Line noise toward the host: counted, and the link stays up.
    emu.inject(vec![0x42, 0x13, 0x00, 0xFF, 0xFF, 0x07, 0x00, 0x99]);
    let s = rig.drive(10);
    let link = s.telemetry.link.unwrap();
    assert!(link.host_rx_errors >= 1, "{link:?}");
    assert_eq!(link.state, LinkState::Ok);
    // The cable is pulled.
    emu.stop();
    let mut lost = false;
    for _ in 0..75 {
        if rig.link() == LinkState::Lost {
            lost = true;
            break;
        }
    }
    assert!(lost, "the host never reported LOST");
    assert_eq!(
        rig.stepper.controller().safety(),
        Safety::EStopped,
        "a lost link e-stops"
    );
    // It comes back at the same path.
    let emu = start_emulator(&rig.file, &rig.path);
    let mut back = false;
    for _ in 0..150 {
        if rig.link() == LinkState::Ok {
            back = true;
            break;
        }
    }
    assert!(back, "the host never reconnected");
    assert!(
        !emu.status().armed,
        "a reconnected board stays disarmed until armed again"
    );
    rig.stepper.apply(OperatorCommand::Arm);
    rig.drive(30);
    assert!(emu.status().armed);
}

#[test]
fn set_points_never_leave_the_calibrated_limits() {
    // A calibration tighter than the joint limit, so the host's clamp is what holds.
    let (mut rig, emu) = rig_with("limits", |f| {
        for c in &mut f.calibration {
            c.min_us = 1250.0;
            c.max_us = 1750.0;
        }
    });
    rig.stepper.apply(OperatorCommand::Arm);
    for (param, value) in [
        (Param::Frequency, 3.0),
        (Param::Amplitude, 0.25),
        (Param::Steering, 20.0),
    ] {
        rig.stepper.apply(OperatorCommand::Set { param, value });
    }
    rig.drive(150);
    let st = emu.status();
    let c = rig.file.calibration;
    assert!(st.frames > 100);
    assert!(
        f64::from(st.min_received_us) >= c[0].min_us.min(c[1].min_us),
        "{st:?}"
    );
    assert!(
        f64::from(st.max_received_us) <= c[0].max_us.max(c[1].max_us),
        "{st:?}"
    );
    assert!(
        st.max_received_us == 1750 || st.min_received_us == 1250,
        "the test pushes the servos to the limit: {st:?}"
    );
}

#[test]
fn calibration_jogs_reach_the_board_rate_limited() {
    let (mut rig, emu) = rig("jog");
    rig.stepper.apply(OperatorCommand::Arm);
    rig.drive(5);
    rig.stepper
        .apply(OperatorCommand::Jog(Some([1700.0, 1300.0])));
    let s = rig.drive(2);
    // The first ticks move at most the servo's top speed (about 2860 us/s, 57 us a tick).
    assert!(
        (s.telemetry.pulse_us[0] - 1500.0).abs() <= 2.0 * 58.0,
        "{:?}",
        s.telemetry.pulse_us
    );
    rig.drive(40);
    assert_eq!(emu.status().commanded_us, vec![1700, 1300]);
    rig.stepper.apply(OperatorCommand::Jog(None));
    rig.drive(40);
    // Back to the gait: amplitude ramps back up from zero.
    assert!(emu.status().armed);
}

#[test]
fn a_profile_plays_headless_on_the_tank_and_ends_stopped() {
    let file = FishFile::prototype();
    let path = std::env::temp_dir().join(format!("robofish-tank-{}-play", std::process::id()));
    let emu = start_emulator(&file, &path);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_robofish"))
        .args([
            "play",
            "profiles/turn.toml",
            "--on",
            "tank",
            "--port",
            path.to_str().unwrap(),
        ])
        .args(["--headless", "--speed", "15", "--no-record"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for needle in [
        "armed",
        "profile 'turn' started",
        "profile 'turn' finished",
        "link OK",
        "stopped with E-STOP",
    ] {
        assert!(out.contains(needle), "no '{needle}' in\n{out}");
    }
    let st = emu.status();
    assert!(
        st.frames > 100 && st.estop_latched && st.commanded_us == vec![1500, 1500],
        "{st:?}"
    );
    // --on tank without a port is refused.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_robofish"))
        .args(["play", "profiles/turn.toml", "--on", "tank"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn the_tank_reports_the_commanded_joint_rates_of_the_shared_gait() {
    let (mut rig, _emu) = rig("rates");
    rig.stepper.apply(OperatorCommand::Arm);
    let mut peak = [0.0f64; 2];
    for _ in 0..60 {
        let s = rig.drive(1);
        for j in 0..2 {
            peak[j] = peak[j].max(s.telemetry.joint_command_rate_rad_s[j].abs());
        }
    }
    // At 1 Hz and 0.10 BL (ramping up from zero over the first second) the joints move at
    // several tenths of a radian per second: the feasibility panel has rates to check.
    assert!(peak.iter().all(|p| *p > 0.1), "{peak:?}");
}
