//! The firmware the robot runs, compiled for the ATmega328P by `make -C firmware` and run in
//! simavr at 16 MHz, checked at its pins in simulated time: boot, set-points, E-STOP, a host
//! killed with SIGKILL, line noise, the AVR watchdog, telemetry and loop time, and its flash and
//! RAM budget (the RAM with the stack's measured peak). `tests/tank.rs` runs the host against
//! this board as well as against the Rust emulator.

//!
//! Built only with the `firmware-sim` feature (Cargo.toml's `required-features`): the README's
//! test command has it.

mod common;

mod simulated {
    use super::common::boards::{build_firmware, firmware_elf};
    use robofish::protocol::{Message, Telemetry, encode_frame};
    use robofish::tank::avr::board::{BoardEvent, FirmwareBoard};
    use robofish::tank::avr::pin_meter::Pulse;
    use serialport::SerialPort;
    use std::io::Write;
    use std::path::{Path, PathBuf};
    use std::process::Command;
    use std::time::{Duration, Instant};

    const NEUTRAL_US: f64 = 1500.0;
    const LIMITS_US: (f64, f64) = (900.0, 2100.0);
    /// Pulse accuracy the issue of record asks of the pins.
    const TOLERANCE_US: f64 = 2.0;
    const FRAME_NS: u64 = 20_000_000;
    const MS: u64 = 1_000_000;
    /// The firmware's receive watchdog (robofish_protocol.h): no valid frame for this long
    /// and the pins go neutral, disarmed.
    const WATCHDOG_NS: u64 = 300 * MS;

    fn port_path(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("robofish-fw-{}-{name}", std::process::id()))
    }

    /// A host that writes raw frames, to place each one exactly.
    struct RawHost {
        port: Box<dyn SerialPort>,
        seq: u16,
    }

    impl RawHost {
        fn open(path: &Path) -> Self {
            let port = serialport::new(path.to_string_lossy(), 115_200)
                .timeout(Duration::from_millis(10))
                .open()
                .unwrap();
            Self { port, seq: 0 }
        }

        fn send(&mut self, message: &Message) {
            self.seq = self.seq.wrapping_add(1);
            self.port
                .write_all(&encode_frame(self.seq, message))
                .unwrap();
        }

        fn send_raw(&mut self, bytes: &[u8]) {
            self.port.write_all(bytes).unwrap();
        }

        fn heartbeat(&mut self) {
            self.send(&Message::Heartbeat { host_time_ms: 1 });
        }
    }

    fn start(name: &str, elf: &Path) -> (FirmwareBoard, PathBuf) {
        let path = port_path(name);
        (FirmwareBoard::start(&path, elf, true).unwrap(), path)
    }

    /// Waits until the simulation has run `seconds` past power-on.
    fn until_sim(board: &FirmwareBoard, seconds: f64) {
        let deadline = Instant::now() + Duration::from_secs_f64(seconds * 4.0 + 5.0);
        while board.status().sim_time_s < seconds {
            assert!(Instant::now() < deadline, "the simulation stalled");
            assert_eq!(board.status().crashed, None);
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn sim_ns(board: &FirmwareBoard) -> u64 {
        (board.status().sim_time_s * 1e9) as u64
    }

    fn pulses(timeline: &[BoardEvent], pin: usize) -> Vec<Pulse> {
        timeline
            .iter()
            .filter_map(|e| match e {
                BoardEvent::Pulse(p) if p.pin == pin => Some(*p),
                _ => None,
            })
            .collect()
    }

    /// Valid frames from the host, with the simulated time their last byte reached the UART.
    fn host_frames(timeline: &[BoardEvent]) -> Vec<(u64, Message)> {
        timeline
            .iter()
            .filter_map(|e| match e {
                BoardEvent::FromHost {
                    end_ns,
                    message: Some(m),
                    ..
                } => Some((*end_ns, m.clone())),
                _ => None,
            })
            .collect()
    }

    fn board_frames(timeline: &[BoardEvent]) -> Vec<(u64, Message)> {
        timeline
            .iter()
            .filter_map(|e| match e {
                BoardEvent::FromBoard {
                    end_ns,
                    message: Some(m),
                } => Some((*end_ns, m.clone())),
                _ => None,
            })
            .collect()
    }

    fn telemetry(timeline: &[BoardEvent]) -> Vec<(u64, Telemetry)> {
        board_frames(timeline)
            .into_iter()
            .filter_map(|(t, m)| match m {
                Message::Telemetry(t2) => Some((t, t2)),
                _ => None,
            })
            .collect()
    }

    fn is_neutral(p: &Pulse) -> bool {
        (p.width_us - NEUTRAL_US).abs() <= TOLERANCE_US
    }

    #[test]
    fn boots_at_neutral_in_50_hz_frames_and_says_hello_until_a_host_speaks() {
        let (board, path) = start("boot", &firmware_elf());
        until_sim(&board, 1.6);
        let mut host = RawHost::open(&path);
        let spoke_at = sim_ns(&board);
        // A host that goes on speaking (one that falls silent for 300 ms is gone, and the board
        // says HELLO again for the next).
        while board.status().sim_time_s < 3.0 {
            host.heartbeat();
            std::thread::sleep(Duration::from_millis(50));
        }
        let timeline = board.timeline();
        for pin in 0..2 {
            let p = pulses(&timeline, pin);
            assert!(p.len() >= 145, "pin {pin}: {} pulses in 3 s", p.len());
            assert!(
                p[0].start_ns < 2 * MS,
                "pin {pin} first pulse at {} ns",
                p[0].start_ns
            );
            for q in &p {
                assert!(is_neutral(q), "pin {pin}: {q:?}");
                if let Some(period) = q.period_us {
                    assert!((period - 20_000.0).abs() <= 1.0, "pin {pin}: {q:?}");
                }
            }
        }
        let hellos: Vec<u64> = board_frames(&timeline)
            .into_iter()
            .filter(|(_, m)| matches!(m, Message::Hello(_)))
            .map(|(t, _)| t)
            .collect();
        let before: Vec<u64> = hellos.iter().copied().filter(|&t| t < spoke_at).collect();
        assert!(before.len() >= 3, "HELLO at {hellos:?}");
        for w in before.windows(2) {
            let gap_ms = (w[1] - w[0]) as f64 / 1e6;
            assert!((gap_ms - 500.0).abs() < 5.0, "HELLO every {gap_ms} ms");
        }
        // Once a host has spoken, no more HELLO (the heartbeat's frame ends within 2 ms).
        assert!(
            hellos.iter().all(|&t| t < spoke_at + 5 * MS),
            "HELLO after the host spoke: {hellos:?}, spoke at {spoke_at}"
        );
        let (_, t) = telemetry(&timeline).last().cloned().unwrap();
        assert!(
            !t.armed && !t.estop_latched && !t.watchdog_tripped && !t.watchdog_reset,
            "{t:?}"
        );
    }

    /// The clamped set-point in force at `t`: the last one whose frame ended before `t`.
    fn in_force(setpoints: &[(u64, [f64; 2])], t: u64) -> Option<[f64; 2]> {
        setpoints
            .iter()
            .take_while(|(at, _)| *at < t)
            .last()
            .map(|(_, v)| *v)
    }

    #[test]
    fn armed_set_points_reach_the_pins_within_one_frame_and_never_leave_the_limits() {
        let (board, path) = start("setpoints", &firmware_elf());
        until_sim(&board, 0.2);
        let mut host = RawHost::open(&path);
        host.send(&Message::Arm);
        let asked: Vec<[u16; 2]> = (0..24u32)
            .map(|i| match i % 6 {
                0 => [1700, 1300],
                1 => [2500, 500],
                2 => [1234 + i as u16, 1766 - i as u16],
                3 => [1501, 1499],
                4 => [900, 2100],
                _ => [1500 + 20 * i as u16, 1500 - 20 * i as u16],
            })
            .collect();
        for v in &asked {
            // ARM again with each set-point (it changes nothing while armed): should this
            // test's thread be held up past the board's watchdog on a busy machine, the board
            // goes neutral and disarms, as it must, and the next set-point arms it again.
            let sent_ns = sim_ns(&board);
            host.send(&Message::Arm);
            host.send(&Message::Setpoint(v.to_vec()));
            host.heartbeat();
            // Paced on the board's clock, which may run behind the wall clock.
            let deadline = Instant::now() + Duration::from_secs(5);
            while sim_ns(&board) < sent_ns + 70 * MS && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(2));
            }
        }
        std::thread::sleep(Duration::from_millis(60));
        let timeline = board.timeline();
        let clamp = |v: u16| f64::from(v).clamp(LIMITS_US.0, LIMITS_US.1);
        let frames = host_frames(&timeline);
        let setpoints: Vec<(u64, [f64; 2])> = frames
            .iter()
            .filter_map(|(t, m)| match m {
                Message::Setpoint(p) => Some((*t, [clamp(p[0]), clamp(p[1])])),
                _ => None,
            })
            .collect();
        assert_eq!(setpoints.len(), asked.len());
        // Where the host was quiet past the watchdog (in the board's time), neutral is in
        // force from the moment it tripped until the next set-point.
        let last_pulse_ns = timeline
            .iter()
            .filter_map(|e| match e {
                BoardEvent::Pulse(p) => Some(p.start_ns),
                _ => None,
            })
            .max()
            .unwrap_or(0);
        let ends: Vec<u64> = frames.iter().map(|(t, _)| *t).collect();
        let trips: Vec<u64> = ends
            .iter()
            .zip(ends.iter().skip(1).chain([&last_pulse_ns]))
            .filter(|(a, b)| **b > **a + WATCHDOG_NS)
            .map(|(a, _)| a + WATCHDOG_NS)
            .collect();
        let mut in_force_list: Vec<(u64, [f64; 2])> = setpoints.clone();
        in_force_list.extend(trips.iter().map(|&t| (t, [NEUTRAL_US; 2])));
        in_force_list.sort_by_key(|(t, _)| *t);
        let (mut worst_us, mut worst_latency_ns, mut checked) = (0.0f64, 0u64, 0);
        for pin in 0..2 {
            let p = pulses(&timeline, pin);
            for q in &p {
                assert!(
                    q.width_us >= LIMITS_US.0 - TOLERANCE_US
                        && q.width_us <= LIMITS_US.1 + TOLERANCE_US,
                    "pin {pin} left the limits: {q:?}"
                );
                // A set-point that ended just before a frame's start may miss it: the UART hands
                // its last byte over a byte time later (87 us) and the loop then reads it. So
                // the pulse is the one in force now, or 1 ms earlier.
                let now = in_force(&in_force_list, q.start_ns);
                let just_before = in_force(&in_force_list, q.start_ns.saturating_sub(MS));
                let candidates: Vec<f64> = [now, just_before]
                    .into_iter()
                    .flatten()
                    .map(|v| v[pin])
                    .collect();
                if candidates.is_empty() {
                    continue;
                }
                let err = candidates
                    .iter()
                    .map(|c| (q.width_us - c).abs())
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    err <= TOLERANCE_US,
                    "pin {pin}: {q:?}, in force {candidates:?}"
                );
                worst_us = worst_us.max(err);
                checked += 1;
            }
            // Each new value is at the pin from the first frame that starts after it arrived.
            for (i, (at, v)) in setpoints.iter().enumerate() {
                let changes = i == 0 || setpoints[i - 1].1[pin] != v[pin];
                if !changes {
                    continue;
                }
                let first = p
                    .iter()
                    .find(|q| q.start_ns > *at && (q.width_us - v[pin]).abs() <= TOLERANCE_US)
                    .unwrap_or_else(|| panic!("pin {pin}: {v:?} never reached the pin"));
                let latency = first.start_ns - at;
                assert!(
                    latency <= FRAME_NS + MS / 2,
                    "pin {pin}: {v:?} arrived at {at} ns, first at the pin {latency} ns later"
                );
                worst_latency_ns = worst_latency_ns.max(latency);
            }
        }
        assert!(checked > 150, "{checked} pulses checked");
        println!(
            "pulse accuracy at the pins: worst error {worst_us:.3} us over {checked} pulses; \
             a new set-point at the pin within {:.2} ms of its frame's arrival; the host quiet \
             past the watchdog {} times (neutral in force then)",
            worst_latency_ns as f64 / 1e6,
            trips.len()
        );
    }

    #[test]
    fn e_stop_drives_the_pins_neutral_within_one_frame_and_latches_until_arm() {
        let (board, path) = start("estop", &firmware_elf());
        until_sim(&board, 0.2);
        let mut host = RawHost::open(&path);
        host.send(&Message::Arm);
        for _ in 0..10 {
            host.send(&Message::Setpoint(vec![1800, 1200]));
            std::thread::sleep(Duration::from_millis(20));
        }
        host.send(&Message::EStop);
        // Set-points after an E-STOP are ignored until an explicit ARM.
        for _ in 0..15 {
            host.send(&Message::Setpoint(vec![1800, 1200]));
            std::thread::sleep(Duration::from_millis(20));
        }
        host.send(&Message::Arm);
        for _ in 0..5 {
            host.send(&Message::Setpoint(vec![1800, 1200]));
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(60));
        let timeline = board.timeline();
        let frames = host_frames(&timeline);
        let estop_at = frames.iter().find(|(_, m)| *m == Message::EStop).unwrap().0;
        let rearm_at = frames
            .iter()
            .rev()
            .find(|(_, m)| *m == Message::Arm)
            .unwrap()
            .0;
        let mut worst = 0u64;
        for (pin, moved) in [(0, 1800.0), (1, 1200.0)] {
            let p = pulses(&timeline, pin);
            assert!(
                p.iter()
                    .any(|q| q.start_ns < estop_at && (q.width_us - moved).abs() <= 2.0),
                "pin {pin} moved before the E-STOP"
            );
            let first_neutral = p
                .iter()
                .find(|q| q.start_ns > estop_at && is_neutral(q))
                .unwrap();
            let latency = first_neutral.start_ns - estop_at;
            assert!(
                latency <= FRAME_NS + MS / 2,
                "pin {pin}: neutral {latency} ns after"
            );
            worst = worst.max(latency + (first_neutral.width_us * 1e3) as u64);
            for q in p
                .iter()
                .filter(|q| q.start_ns >= first_neutral.start_ns && q.start_ns < rearm_at)
            {
                assert!(is_neutral(q), "pin {pin} moved while latched: {q:?}");
            }
            assert!(
                p.iter()
                    .any(|q| q.start_ns > rearm_at && (q.width_us - moved).abs() <= 2.0),
                "pin {pin} moves again after ARM"
            );
        }
        let latched = telemetry(&timeline)
            .into_iter()
            .find(|(t, _)| *t > estop_at)
            .unwrap()
            .1;
        assert!(latched.estop_latched && !latched.armed, "{latched:?}");
        println!(
            "E-STOP frame to both pins' neutral pulse complete: at most {:.2} ms (simulated)",
            worst as f64 / 1e6
        );
    }

    #[test]
    fn the_host_e_stop_reaches_the_pins_within_a_frame_and_a_tick() {
        use robofish::backends::tank::TankBackend;
        use robofish::config::FishFile;
        use robofish::control::{Controller, OperatorCommand};
        use robofish::live::Stepper;
        use robofish::model::HydroModel;
        use robofish::sim::SwimSettings;
        let (board, path) = start("host-estop", &firmware_elf());
        let file = FishFile::prototype();
        let backend = TankBackend::connect(&path, file.fish.clone(), file.calibration).unwrap();
        let start = SwimSettings::defaults(&file.fish);
        let controller =
            Controller::new(file.fish.clone(), file.limits, start, HydroModel::Lighthill);
        let mut stepper = Stepper::new(controller, backend);
        let tick = |stepper: &mut Stepper<TankBackend>| {
            let t = Instant::now();
            stepper.step(0.02).unwrap();
            std::thread::sleep(Duration::from_millis(20).saturating_sub(t.elapsed()));
        };
        stepper.apply(OperatorCommand::Arm);
        for _ in 0..100 {
            tick(&mut stepper);
        }
        // The key press: the control loop applies an E-STOP ahead of everything and sends it
        // with the tick it lands in.
        // The host's part ends when the tick has written the frame to the port; what the
        // simulated board takes to read it from the pseudo-terminal is simavr keeping pace with
        // the wall clock on a busy machine (a real UART has no such lag), so the board's part
        // is counted in its own simulated time, from the frame's last bit.
        let pressed = Instant::now();
        stepper.apply(OperatorCommand::EStop);
        stepper.step(0.02).unwrap();
        let host_to_line = pressed.elapsed();
        std::thread::sleep(Duration::from_millis(20).saturating_sub(host_to_line));
        for _ in 0..4 {
            tick(&mut stepper);
        }
        std::thread::sleep(Duration::from_millis(60));
        let timeline = board.timeline();
        let end_ns = timeline
            .iter()
            .find_map(|e| match e {
                BoardEvent::FromHost {
                    end_ns,
                    message: Some(Message::EStop),
                    ..
                } => Some(*end_ns),
                _ => None,
            })
            .expect("the E-STOP frame reached the board");
        let mut at_pins = 0u64;
        for pin in 0..2 {
            let p = pulses(&timeline, pin);
            assert!(
                p.iter().any(|q| q.start_ns < end_ns && !is_neutral(q)),
                "pin {pin} swam"
            );
            let first = p
                .iter()
                .find(|q| q.start_ns > end_ns && is_neutral(q))
                .unwrap();
            at_pins = at_pins.max(first.start_ns + (first.width_us * 1e3) as u64 - end_ns);
        }
        // The E-STOP frame is 8 bytes on the line: 0.7 ms from its first byte to its last.
        let line_ns = 8 * 86_806;
        let total_ms = host_to_line.as_secs_f64() * 1e3 + (line_ns + at_pins) as f64 / 1e6;
        println!(
            "E-STOP from the host's key press to both pins' neutral pulse complete: {total_ms:.2} ms \
             (host to the port {:.2} ms, on the line {:.2} ms, board to the pins {:.2} ms)",
            host_to_line.as_secs_f64() * 1e3,
            line_ns as f64 / 1e6,
            at_pins as f64 / 1e6
        );
        // Within a tick and a frame: the host writes the E-STOP within the tick it was pressed
        // in (20 ms), and the board's next 20 ms frame after the frame's last bit carries the
        // neutral pulse (1.5 ms) on both pins.
        assert!(
            host_to_line < Duration::from_millis(20),
            "the host took {host_to_line:?} to write the E-STOP"
        );
        assert!(
            at_pins <= 20_000_000 + 1_500_000,
            "the board took {} ms from the frame to both pins' neutral pulse",
            at_pins as f64 / 1e6
        );
        assert!(total_ms <= 20.0 + 0.7 + 21.5, "{total_ms} ms");
    }

    #[test]
    fn a_host_killed_with_sigkill_leaves_the_pins_neutral_300_ms_after_its_last_frame() {
        let (board, path) = start("sigkill", &firmware_elf());
        until_sim(&board, 0.2);
        let mut host = Command::new(env!("CARGO_BIN_EXE_robofish"))
            .args(["play", "profiles/turn.toml", "--on", "tank", "--port"])
            .arg(&path)
            .args(["--headless", "--no-record"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(15);
        loop {
            let s = board.status();
            let swimming = s
                .pulses_us
                .iter()
                .flatten()
                .any(|p| (p - NEUTRAL_US).abs() > 30.0);
            if swimming {
                break;
            }
            assert!(
                Instant::now() < deadline,
                "the host never moved the fish: {s:?}"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        std::thread::sleep(Duration::from_millis(300));
        host.kill().unwrap(); // SIGKILL: no goodbye, no E-STOP frame
        host.wait().unwrap();
        let killed_at = sim_ns(&board);
        until_sim(&board, killed_at as f64 / 1e9 + 0.8);
        let timeline = board.timeline();
        let last_valid = host_frames(&timeline).last().unwrap().0;
        // From the first pulse at neutral after which both pins stay neutral.
        let mut went_neutral = 0u64;
        for pin in 0..2 {
            let p = pulses(&timeline, pin);
            let last_moving = p.iter().rposition(|q| !is_neutral(q)).unwrap();
            went_neutral = went_neutral.max(p[last_moving + 1].start_ns);
        }
        let after_ms = (went_neutral as f64 - last_valid as f64) / 1e6;
        println!("pins neutral {after_ms:.2} ms after the killed host's last frame (simulated)");
        assert!(
            (300.0 - 25.0..=300.0 + 25.0).contains(&after_ms),
            "neutral {after_ms} ms after the last valid frame"
        );
        let t = telemetry(&timeline).last().cloned().unwrap().1;
        assert!(t.watchdog_tripped && !t.armed, "{t:?}");
    }

    #[test]
    fn garbage_bit_flips_and_truncated_frames_are_counted_and_survived() {
        let (board, path) = start("noise", &firmware_elf());
        until_sim(&board, 0.2);
        let mut host = RawHost::open(&path);
        host.send(&Message::Arm);
        let good = encode_frame(500, &Message::Setpoint(vec![1650, 1350]));
        let mut flipped = good.clone();
        flipped[5] ^= 0x10;
        let truncated = [&good[..good.len() / 2], &[0u8][..]].concat();
        let mut wrong_version = encode_frame(501, &Message::Heartbeat { host_time_ms: 9 });
        wrong_version[1] ^= 0x02; // the version byte, right after the COBS code
        let over_long = [vec![0x55u8; 300], vec![0]].concat();
        let bad: [&[u8]; 5] = [
            &[0x13, 0x37, 0xFF, 0x02, 0x00],
            &flipped,
            &truncated,
            &wrong_version,
            &over_long,
        ];
        for b in bad {
            host.send_raw(b);
            std::thread::sleep(Duration::from_millis(20));
        }
        // Frames still get through afterwards.
        host.send_raw(&good);
        std::thread::sleep(Duration::from_millis(80));
        let s = board.status();
        let t = s.telemetry.clone().unwrap();
        assert_eq!(t.rx_errors, 5, "{t:?}");
        assert!(t.armed, "{t:?}");
        assert_eq!(s.pulses_us.map(|p| p.unwrap().round()), [1650.0, 1350.0]);
    }

    /// `avr-size -A` of an ELF: (flash, static RAM) in bytes.
    fn sizes(elf: &Path) -> (u64, u64) {
        let out = Command::new("avr-size")
            .arg("-A")
            .arg(elf)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        let size = |name: &str| -> u64 {
            text.lines()
                .find_map(|l| {
                    let mut f = l.split_whitespace();
                    (f.next() == Some(name)).then(|| f.next().unwrap().parse().unwrap())
                })
                .unwrap_or(0)
        };
        (
            size(".text") + size(".data"),
            size(".data") + size(".bss") + size(".noinit"),
        )
    }

    #[test]
    fn telemetry_keeps_100_ms_the_loop_time_under_a_full_line_and_the_budget() {
        let elf = firmware_elf();
        let (board, path) = start("loop", &elf);
        // Quiet: nobody speaks; then heard at a heartbeat every 50 ms; then a full line.
        until_sim(&board, 1.0);
        let mut host = RawHost::open(&path);
        let heard_from = sim_ns(&board);
        for _ in 0..20 {
            host.heartbeat();
            std::thread::sleep(Duration::from_millis(50));
        }
        let full_from = sim_ns(&board);
        // 1.5 s of back-to-back set-points and heartbeats: more than the line carries, so the
        // bytes queue at the line's rate, 11 520 a second. Every frame asks for a TELEMETRY
        // twice its size, which the board's 115 200 baud cannot all send.
        host.send(&Message::Arm);
        let burst: Vec<u8> = (0..720u16)
            .flat_map(|i| {
                let mut f = encode_frame(i, &Message::Setpoint(vec![1500 + i % 200, 1500]));
                f.extend(encode_frame(i, &Message::Heartbeat { host_time_ms: 7 }));
                f
            })
            .collect();
        host.send_raw(&burst);
        let line_s = burst.len() as f64 / 11_520.0;
        until_sim(&board, full_from as f64 / 1e9 + line_s + 0.2);
        let full_until = sim_ns(&board);
        let timeline = board.timeline();
        let tel = telemetry(&timeline);
        let worst_gap_ms = tel
            .windows(2)
            .map(|w| (w[1].0 - w[0].0) as f64 / 1e6)
            .fold(0.0, f64::max);
        assert!(
            worst_gap_ms <= 100.0,
            "a TELEMETRY gap of {worst_gap_ms} ms"
        );
        let loop_us = |from: u64, to: u64| -> (u16, u16) {
            let mut v: Vec<u16> = tel
                .iter()
                .filter(|(t, _)| *t > from && *t <= to)
                .map(|(_, t)| t.loop_time_us)
                .collect();
            v.sort();
            (v[v.len() / 2], *v.last().unwrap())
        };
        let quiet = loop_us(0, heard_from);
        let heard = loop_us(heard_from, full_from);
        let full = loop_us(full_from, full_until);
        let s = board.status();
        let t = s.telemetry.clone().unwrap();
        println!(
            "loop time (median / max): quiet {} / {} us, heartbeats {} / {} us, full line {} / {} us; \
             {} frames lost to the full line; worst TELEMETRY gap {worst_gap_ms:.1} ms",
            quiet.0, quiet.1, heard.0, heard.1, full.0, full.1, t.rx_errors
        );
        assert!(full.1 > heard.1, "a full line costs the loop time");
        // It survived: armed, not tripped, still answering.
        assert!(t.armed && !t.watchdog_tripped, "{t:?}");
        assert_eq!(s.resets, 0);

        let (flash, static_ram) = sizes(&elf);
        let stack = u64::from(s.peak_stack_bytes);
        let ram = static_ram + stack;
        println!(
            "flash {flash} of 32256 bytes ({:.1} %); RAM {ram} of 2048 bytes ({:.1} %): \
             {static_ram} static + {stack} peak stack, measured",
            100.0 * flash as f64 / 32256.0,
            100.0 * ram as f64 / 2048.0
        );
        assert!(
            stack > 32,
            "a peak stack of {stack} bytes is not a measurement"
        );
        assert!(
            flash <= 16 * 1024,
            "flash {flash} bytes: over half the Uno's"
        );
        assert!(
            ram <= 1536,
            "RAM {ram} bytes: over three quarters of the Uno's"
        );
    }

    #[test]
    fn the_avr_watchdog_resets_a_hung_loop_and_the_board_comes_back_disarmed_at_neutral() {
        let (board, path) = start("hang", &build_firmware("robofish-hang.elf"));
        until_sim(&board, 0.2);
        let mut host = RawHost::open(&path);
        host.send(&Message::Arm); // the test build hangs once armed
        std::thread::sleep(Duration::from_millis(900));
        let timeline = board.timeline();
        let arm_at = host_frames(&timeline)
            .iter()
            .find(|(_, m)| *m == Message::Arm)
            .unwrap()
            .0;
        let reset_at = timeline
            .iter()
            .find_map(|e| match e {
                BoardEvent::Reset { at_ns } if *at_ns > arm_at => Some(*at_ns),
                _ => None,
            })
            .expect("the watchdog reset the board");
        let after_ms = (reset_at - arm_at) as f64 / 1e6;
        // WDTO_250MS is 32 768 cycles of the 128 kHz watchdog oscillator: 256 ms nominal.
        assert!(
            (240.0..=280.0).contains(&after_ms),
            "reset {after_ms} ms after ARM"
        );
        // Back at neutral, disarmed, saying HELLO, and saying why it rebooted.
        let p0 = pulses(&timeline, 0);
        let back = p0.iter().find(|q| q.start_ns > reset_at).unwrap();
        assert!(is_neutral(back), "{back:?}");
        let back_ms = (back.start_ns - reset_at) as f64 / 1e6;
        let after: Vec<Message> = board_frames(&timeline)
            .into_iter()
            .filter(|(t, _)| *t > reset_at)
            .map(|(_, m)| m)
            .collect();
        assert!(
            matches!(after.first(), Some(Message::Hello(_))),
            "{after:?}"
        );
        let t = after
            .iter()
            .find_map(|m| match m {
                Message::Telemetry(t) => Some(t.clone()),
                _ => None,
            })
            .unwrap();
        assert!(t.watchdog_reset && !t.armed, "{t:?}");
        println!(
            "the AVR watchdog reset the hung board {after_ms:.1} ms after ARM (simulated); \
             pulses at neutral {back_ms:.2} ms after the reset"
        );
    }

    #[test]
    fn emulate_runs_the_real_firmware_and_refuses_what_is_not_an_avr_elf() {
        use super::common::{output_text, robofish_in, temp_dir};
        let dir = temp_dir("emulate-firmware");
        std::fs::write(dir.join("robofish.hex"), ":00000001FF\n").unwrap();
        std::fs::write(dir.join("empty.elf"), "").unwrap();
        let cases: [(&str, &str); 5] = [
            ("missing.elf", "No such file"),
            ("robofish.hex", "not an ELF file"),
            ("empty.elf", "not an ELF file"),
            ("/bin/true", "not for the AVR"),
            ("/dev/urandom", "not a regular file"),
        ];
        for (elf, says) in cases {
            let o = robofish_in(&dir, &["emulate", "--firmware", elf, "--path", "p"]);
            let text = output_text(&o);
            assert_eq!(o.status.code(), Some(2), "{elf}: {text}");
            assert!(text.contains(says) && text.contains(elf), "{elf}: {text}");
        }
        // The real one: the port appears, a host connects and sees the firmware's HELLO.
        let path = port_path("emulate");
        let mut child = Command::new(env!("CARGO_BIN_EXE_robofish"))
            .args(["emulate", "--firmware"])
            .arg(firmware_elf())
            .arg("--path")
            .arg(&path)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(10);
        while !path.exists() {
            assert!(Instant::now() < deadline, "no port at {}", path.display());
            std::thread::sleep(Duration::from_millis(10));
        }
        let link = robofish::backends::tank::TankBackend::connect(
            &path,
            robofish::config::FishFile::prototype().fish,
            robofish::config::FishFile::prototype().calibration,
        )
        .unwrap();
        let hello = link.hello().unwrap();
        assert_eq!(
            (hello.firmware_major, hello.joints.len()),
            (1, 2),
            "{hello:?}"
        );
        drop(link);
        let ok = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .unwrap();
        assert!(ok.success());
        assert!(child.wait().unwrap().success());
        assert!(!path.exists(), "the port is removed on exit");
    }
}
