//! The host backend against both boards on a pseudo-terminal: the Rust emulator and the compiled
//! firmware on a simulated ATmega328P (measured at its pins). Arm, stream set-points, e-stop;
//! the host goes silent and the board is neutral within 300 ms; the port closes and the host
//! reports LOST, then reconnects; garbage on the line is counted and survived; set-points never
//! leave the calibrated limits nor the board's own.
//!
//! Host and board run on one injected clock that the test moves itself, a tick at a time: the
//! host's heartbeats, round trips, STALE and LOST, the emulator's watchdog and the AVR's
//! simulated time all read it. Each step waits for the board's answer (its acknowledgement of
//! the host's frames, or its having run up to the clock), never for a time, so the checks hold
//! on a machine as loaded as it gets.

mod common;

use common::boards::{Board, BoardKind};

use robofish::backends::tank::TankBackend;
use robofish::config::FishFile;
use robofish::control::{Controller, OperatorCommand, Param, Safety};
use robofish::live::{Snapshot, Stepper};
use robofish::model::HydroModel;
use robofish::platform::clock::{Clock as _, ManualClock};
use robofish::sim::SwimSettings;
use robofish::tank::link::LinkState;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// The control tick.
const TICK: Duration = Duration::from_millis(20);
/// How long (real time) the test waits for the board's answer before it calls it missing: long
/// enough for any load; a board that answers is waited for only as long as it takes.
const ANSWER_WAIT: Duration = Duration::from_secs(5);

struct Rig {
    file: FishFile,
    path: PathBuf,
    kind: BoardKind,
    clock: Arc<ManualClock>,
    /// None while the cable is pulled.
    board: Option<Board>,
    stepper: Stepper<TankBackend>,
}

impl Rig {
    /// `ticks` control ticks, each followed by the board's turn up to the next.
    fn drive(&mut self, ticks: usize) -> Snapshot {
        let mut last = None;
        for _ in 0..ticks {
            last = Some(self.stepper.step(TICK.as_secs_f64()).unwrap());
            self.settle(TICK);
        }
        last.unwrap()
    }

    /// The board's turn: it takes what the host sent and the clock moves on by `by`. The
    /// emulator answers at once, at the time the host sent; the simulated Uno only as its
    /// simulated time runs (the bytes cross its UART at the line's rate).
    fn settle(&mut self, by: Duration) {
        match (&self.board, self.kind) {
            (Some(board), BoardKind::Emulator) => {
                self.stepper.backend_mut().wait_for_ack(ANSWER_WAIT);
                board.advance(&self.clock, by);
            }
            (Some(board), BoardKind::Firmware) => {
                board.advance(&self.clock, by);
                self.stepper.backend_mut().wait_for_ack(ANSWER_WAIT);
            }
            (None, _) => self.clock.advance(by),
        }
    }

    /// Only the board's time moves, by `by` (the host sends nothing).
    fn wait_board(&self, by: Duration) {
        match &self.board {
            Some(board) => board.advance(&self.clock, by),
            None => self.clock.advance(by),
        }
    }

    fn board(&self) -> &Board {
        self.board.as_ref().expect("the board is plugged in")
    }

    fn link(&mut self) -> LinkState {
        self.drive(1).telemetry.link.unwrap().state
    }

    /// Plugs a fresh board in at the rig's path, on the rig's clock.
    fn plug_in(&mut self) {
        self.board = Some(Board::start_with_clock(
            self.kind,
            &self.file,
            &self.path,
            self.clock.clone(),
        ));
    }
}

fn port_path(kind: BoardKind, name: &str) -> PathBuf {
    std::env::temp_dir().join(format!(
        "robofish-tank-{}-{kind:?}-{name}",
        std::process::id()
    ))
}

/// The host connects to `board` on `clock`; the clock moves on meanwhile, since the simulated
/// Uno only boots (and says HELLO) as its time runs.
fn connect(
    board: &Board,
    path: &std::path::Path,
    file: &FishFile,
    clock: &Arc<ManualClock>,
) -> TankBackend {
    let (path, fish, calibration) = (path.to_path_buf(), file.fish.clone(), file.calibration);
    let host_clock: robofish::platform::clock::SharedClock = clock.clone();
    let connecting = std::thread::spawn(move || {
        TankBackend::connect_with_clock(&path, fish, calibration, host_clock)
    });
    while !connecting.is_finished() {
        board.advance(clock, Duration::from_millis(5));
    }
    connecting.join().unwrap().unwrap()
}

fn rig(kind: BoardKind, name: &str) -> Rig {
    rig_with(kind, name, |_| {})
}

/// A rig whose host calibration is edited (the board keeps the shipped limits).
fn rig_with(kind: BoardKind, name: &str, edit: impl FnOnce(&mut FishFile)) -> Rig {
    let file = FishFile::prototype();
    let path = port_path(kind, name);
    let clock = ManualClock::starting_at(Duration::from_secs(1));
    let board = Board::start_with_clock(kind, &file, &path, clock.clone());
    rig_on(kind, file, path, clock, board, edit)
}

fn rig_on(
    kind: BoardKind,
    mut file: FishFile,
    path: PathBuf,
    clock: Arc<ManualClock>,
    board: Board,
    edit: impl FnOnce(&mut FishFile),
) -> Rig {
    edit(&mut file);
    let backend = connect(&board, &path, &file, &clock);
    let start = SwimSettings::defaults(&file.fish);
    let controller = Controller::new(file.fish.clone(), file.limits, start, HydroModel::Lighthill);
    Rig {
        file,
        path,
        kind,
        clock,
        board: Some(board),
        stepper: Stepper::new(controller, backend),
    }
}

on_both_boards!(
    arm_stream_and_estop,
    disarm_ramps_the_servos_to_neutral_before_the_board_lets_go,
    a_silent_host_leaves_the_board_neutral_within_300_ms,
    a_closed_port_is_lost_then_reconnected_and_garbage_is_survived,
    set_points_never_leave_the_calibrated_limits,
    calibration_jogs_reach_the_board_rate_limited,
    a_profile_plays_headless_on_the_tank_and_ends_stopped,
    the_tank_reports_the_commanded_joint_rates_of_the_shared_gait,
    the_host_holds_to_the_limits_the_board_announces_and_warns,
);

#[test]
fn a_board_whose_limits_miss_the_calibration_is_refused_by_name() {
    use robofish::protocol::JointLimits;
    use robofish::tank::emulator::Emulator;
    let path = port_path(BoardKind::Emulator, "disjoint");
    let off = JointLimits {
        min_us: 2200,
        max_us: 2400,
        neutral_us: 2300,
    };
    let _emu = Emulator::start(&path, vec![off; 2], 2860.0).unwrap();
    let file = FishFile::prototype();
    let err = TankBackend::connect(&path, file.fish.clone(), file.calibration)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        err.contains("do not overlap") && err.contains("2200-2400"),
        "{err}"
    );
}

fn arm_stream_and_estop(kind: BoardKind) {
    let mut rig = rig(kind, "arm");
    assert_eq!(rig.stepper.backend().hello().unwrap().joints.len(), 2);
    rig.drive(10);
    assert!(!rig.board().view().armed, "boots disarmed");
    rig.stepper.apply(OperatorCommand::Arm);
    let s = rig.drive(75);
    let link = s.telemetry.link.unwrap();
    assert_eq!(link.state, LinkState::Ok);
    assert!(link.board_armed);
    // On the shared clock the emulator answers within the tick it was sent in, the simulated
    // Uno within the next (a tick's frames take about 3 ms of line at 115 200 baud).
    let rtt = link.rtt_ms.unwrap();
    assert!(rtt <= 20.0, "round trip {rtt} ms");
    let st = rig.board().view();
    assert!(st.armed);
    assert!(
        st.pulses_us.iter().any(|&p| p != 1500),
        "the board moves: {:?}",
        st.pulses_us
    );
    // The reported pulses come back as joint angles near the commands.
    assert!(s.telemetry.joint_rad.iter().any(|q| q.abs() > 0.01));
    rig.stepper.apply(OperatorCommand::EStop);
    rig.drive(5);
    let st = rig.board().view();
    assert!(st.estop_latched && !st.armed);
    assert_eq!(st.pulses_us, vec![1500, 1500]);
    // Latched: set-points do nothing until an explicit ARM.
    rig.drive(10);
    assert_eq!(rig.board().view().pulses_us, vec![1500, 1500]);
}

fn disarm_ramps_the_servos_to_neutral_before_the_board_lets_go(kind: BoardKind) {
    let mut rig = rig(kind, "disarm");
    rig.stepper.apply(OperatorCommand::Arm);
    for (param, value) in [(Param::Amplitude, 0.2), (Param::Steering, 15.0)] {
        rig.stepper.apply(OperatorCommand::Set { param, value });
    }
    rig.drive(100);
    let swimming = rig.board().view().pulses_us;
    assert!(
        swimming.iter().any(|&p| p.abs_diff(1500) > 50),
        "{swimming:?}"
    );
    rig.stepper.apply(OperatorCommand::Disarm);
    // The servo's top speed is about 2860 us/s: 57 us a tick; the firmware's pins lag the host
    // by up to a servo frame, so two ticks' worth between two looks.
    let mut last = swimming;
    let mut disarmed_after = None;
    for tick in 0..50 {
        rig.drive(1);
        let v = rig.board().view();
        for j in 0..2 {
            let step = v.pulses_us[j].abs_diff(last[j]);
            assert!(
                step <= 2 * 58,
                "joint {j} jumped {step} us at tick {tick}: {v:?}"
            );
        }
        last = v.pulses_us.clone();
        if !v.armed {
            disarmed_after = Some(tick);
            break;
        }
    }
    assert!(disarmed_after.is_some(), "the board was never disarmed");
    // The firmware's pins show it from its next servo frames on.
    rig.wait_board(Duration::from_millis(60));
    let v = rig.board().view();
    assert!(!v.armed && !v.estop_latched, "{v:?}");
    assert_eq!(v.pulses_us, vec![1500, 1500]);
}

fn a_silent_host_leaves_the_board_neutral_within_300_ms(kind: BoardKind) {
    let mut rig = rig(kind, "silent");
    rig.stepper.apply(OperatorCommand::Arm);
    rig.drive(60);
    assert!(rig.board().view().armed);
    // The host's last frames went out at the last tick, one tick ago on the shared clock.
    let last_sent = rig.clock.now() - TICK;
    let step = Duration::from_millis(5);
    let mut neutral_after = None;
    while rig.clock.now() - last_sent < Duration::from_millis(600) {
        rig.wait_board(step);
        let st = rig.board().view();
        if !st.armed && st.pulses_us == vec![1500, 1500] {
            neutral_after = Some(rig.clock.now() - last_sent);
            break;
        }
    }
    let after = neutral_after.expect("the board went neutral");
    // Not before its 300 ms (the host is allowed that long), and at once after it: the
    // firmware's pins show it at the next servo frame (20 ms), measured in 5 ms steps.
    assert!(
        after > Duration::from_millis(300) && after <= Duration::from_millis(300 + 20 + 5 + 5),
        "neutral after {after:?} of silence"
    );
    assert!(rig.board().view().watchdog_tripped);
}

fn a_closed_port_is_lost_then_reconnected_and_garbage_is_survived(kind: BoardKind) {
    let mut rig = rig(kind, "lost");
    rig.stepper.apply(OperatorCommand::Arm);
    rig.drive(30);
    // Line noise toward the host: counted, and the link stays up.
    rig.board()
        .inject(vec![0x42, 0x13, 0x00, 0xFF, 0xFF, 0x07, 0x00, 0x99]);
    let s = rig.drive(10);
    let link = s.telemetry.link.unwrap();
    assert!(link.host_rx_errors >= 1, "{link:?}");
    assert_eq!(link.state, LinkState::Ok);
    // The cable is pulled.
    rig.board.take().unwrap().stop();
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
    rig.plug_in();
    let mut back = false;
    for _ in 0..150 {
        if rig.link() == LinkState::Ok {
            back = true;
            break;
        }
    }
    assert!(back, "the host never reconnected");
    assert!(
        !rig.board().view().armed,
        "a reconnected board stays disarmed until armed again"
    );
    rig.stepper.apply(OperatorCommand::Arm);
    let s = rig.drive(30);
    assert!(rig.board().view().armed);
    // The round trip is measured again on the new connection (its view starts empty), on the
    // same clock as before the reconnect (it once read 0.0 ms forever).
    let rtt = s
        .telemetry
        .link
        .unwrap()
        .rtt_ms
        .expect("a round trip after the reconnect");
    assert!(rtt <= 20.0, "round trip {rtt} ms after the reconnect");
}

fn set_points_never_leave_the_calibrated_limits(kind: BoardKind) {
    // A calibration tighter than the joint limit, so the host's clamp is what holds.
    let mut rig = rig_with(kind, "limits", |f| {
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
    let st = rig.board().view();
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

fn calibration_jogs_reach_the_board_rate_limited(kind: BoardKind) {
    let mut rig = rig(kind, "jog");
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
    assert_eq!(rig.board().view().pulses_us, vec![1700, 1300]);
    rig.stepper.apply(OperatorCommand::Jog(None));
    rig.drive(40);
    // Back to the gait: amplitude ramps back up from zero.
    assert!(rig.board().view().armed);
}

fn a_profile_plays_headless_on_the_tank_and_ends_stopped(kind: BoardKind) {
    let file = FishFile::prototype();
    let path = port_path(kind, "play");
    let emu = Board::start(kind, &file, &path);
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
    // The board takes the host's last frames as its line carries them (the simulated Uno may
    // trail the host under load), and its pins show the E-STOP from the next servo frame on:
    // wait for that.
    let shown = std::time::Instant::now();
    let st = loop {
        let st = emu.view();
        let stopped = st.estop_latched && st.pulses_us == vec![1500, 1500];
        if stopped || shown.elapsed() > ANSWER_WAIT {
            break st;
        }
        std::thread::yield_now();
    };
    assert!(
        st.frames > 100 && st.estop_latched && st.pulses_us == vec![1500, 1500],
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

fn the_tank_reports_the_commanded_joint_rates_of_the_shared_gait(kind: BoardKind) {
    let mut rig = rig(kind, "rates");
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
    // A gait faster than the servos: the host's rate limiter holds them, and says so.
    for (param, value) in [(Param::Frequency, 3.0), (Param::Amplitude, 0.25)] {
        rig.stepper.apply(OperatorCommand::Set { param, value });
    }
    let limited = (0..150).any(|_| rig.drive(1).telemetry.rate_limited.iter().any(|&l| l));
    assert!(limited, "the rate limiter never reported saturating");
}

fn the_host_holds_to_the_limits_the_board_announces_and_warns(kind: BoardKind) {
    let file = FishFile::prototype();
    let path = port_path(kind, "narrow");
    let clock = ManualClock::starting_at(Duration::from_secs(1));
    let board = Board::start_narrow(kind, &file, &path, clock.clone());
    let mut rig = rig_on(kind, file, path, clock, board, |_| {});
    rig.stepper.apply(OperatorCommand::Arm);
    for (param, value) in [
        (Param::Frequency, 2.0),
        (Param::Amplitude, 0.25),
        (Param::Steering, 20.0),
    ] {
        rig.stepper.apply(OperatorCommand::Set { param, value });
    }
    let mut notices = vec![];
    for _ in 0..150 {
        if let Some(n) = rig.drive(1).telemetry.notice {
            notices.push(n);
        }
    }
    let st = rig.board().view();
    assert!(
        st.min_received_us >= 1300 && st.max_received_us <= 1700,
        "the host sent {}-{} us to a board of 1300-1700 us",
        st.min_received_us,
        st.max_received_us
    );
    assert!(
        st.max_received_us == 1700 || st.min_received_us == 1300,
        "{st:?}"
    );
    assert!(
        notices
            .iter()
            .any(|n| n.contains("the board only 1300-1700 us")),
        "no warning in {notices:?}"
    );
}
