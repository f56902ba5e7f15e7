//! The two boards the host is tested against, behind one face: the Rust emulator, and the
//! compiled firmware on a simulated ATmega328P (with the `firmware-sim` feature). What a test
//! reads of the firmware comes from its pins (pulse widths) and its own TELEMETRY frames.

use robofish::config::FishFile;
use robofish::platform::clock::{ManualClock, SharedClock};
use robofish::tank::emulator::Emulator;
use robofish::tank::fish_limits::{board_limits, servo_rate_us_per_s};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoardKind {
    Emulator,
    Firmware,
}

/// The board's state as a test checks it.
#[derive(Clone, Debug, PartialEq)]
pub struct BoardView {
    pub armed: bool,
    pub estop_latched: bool,
    pub watchdog_tripped: bool,
    /// What drives the servos: the emulator's commanded pulses, or the widths at the firmware's
    /// pins rounded to the microsecond.
    pub pulses_us: Vec<u16>,
    /// Valid frames from the host.
    pub frames: u64,
    /// The board's own time (the emulator's clock, the AVR's simulated time), in milliseconds.
    pub time_ms: f64,
    /// The set-point pulses the host sent, before the board's clamp.
    pub min_received_us: u16,
    pub max_received_us: u16,
}

pub enum Board {
    Emulator(Emulator),
    /// The simulated Uno, and its clock's reading when it was powered on (its time zero).
    #[cfg(feature = "firmware-sim")]
    Firmware(robofish::tank::avr::board::FirmwareBoard, Duration),
}

impl Board {
    /// Powers on a board of `kind` (fresh from reset) and publishes its port at `path`, in real
    /// time (for a host that is a separate process).
    pub fn start(kind: BoardKind, file: &FishFile, path: &Path) -> Board {
        Self::start_on(
            kind,
            file,
            path,
            robofish::platform::clock::monotonic(),
            false,
        )
    }

    /// A board on `clock`: the emulator reads its time from it, the simulated Uno runs as far
    /// as it goes.
    pub fn start_with_clock(
        kind: BoardKind,
        file: &FishFile,
        path: &Path,
        clock: SharedClock,
    ) -> Board {
        Self::start_on(kind, file, path, clock, false)
    }

    /// A board whose limits are 1300-1700 us on both joints, narrower than the shipped
    /// calibration: the emulator told so, or the firmware's test build that says so.
    pub fn start_narrow(
        kind: BoardKind,
        file: &FishFile,
        path: &Path,
        clock: SharedClock,
    ) -> Board {
        Self::start_on(kind, file, path, clock, true)
    }

    fn start_on(
        kind: BoardKind,
        file: &FishFile,
        path: &Path,
        clock: SharedClock,
        narrow: bool,
    ) -> Board {
        let narrow_limits = robofish::protocol::JointLimits {
            min_us: 1300,
            max_us: 1700,
            neutral_us: 1500,
        };
        match kind {
            BoardKind::Emulator => {
                let limits = if narrow {
                    vec![narrow_limits; 2]
                } else {
                    board_limits(file)
                };
                Board::Emulator(
                    Emulator::start_with_clock(path, limits, servo_rate_us_per_s(file), clock)
                        .unwrap(),
                )
            }
            #[cfg(feature = "firmware-sim")]
            BoardKind::Firmware => {
                let elf = if narrow {
                    build_firmware("robofish-narrow.elf")
                } else {
                    firmware_elf()
                };
                let origin = clock.now();
                Board::Firmware(
                    robofish::tank::avr::board::FirmwareBoard::start_with_clock(
                        path, &elf, true, clock,
                    )
                    .unwrap(),
                    origin,
                )
            }
            #[cfg(not(feature = "firmware-sim"))]
            BoardKind::Firmware => {
                let _ = (clock, narrow_limits);
                panic!("{NEEDS_FEATURE}")
            }
        }
    }

    /// Moves the shared `clock` on by `by` and waits (on the board's own progress, never on a
    /// time) until the board has run up to it.
    pub fn advance(&self, clock: &ManualClock, by: Duration) {
        use robofish::platform::clock::Clock as _;
        clock.advance(by);
        let target = clock.now();
        let started = Instant::now();
        loop {
            let reached = match self {
                Board::Emulator(e) => u128::from(e.status().now_ms) >= target.as_millis(),
                #[cfg(feature = "firmware-sim")]
                Board::Firmware(f, origin) => {
                    let s = f.status();
                    assert!(s.crashed.is_none(), "{:?}", s.crashed);
                    // Up to the clock, less the rounding to a whole cycle (62.5 ns).
                    let want_s = target.saturating_sub(*origin).as_secs_f64();
                    s.sim_time_s >= want_s - 1e-7
                }
            };
            if reached {
                return;
            }
            assert!(
                started.elapsed() < Duration::from_secs(30),
                "the board never reached {target:?}"
            );
            std::thread::yield_now();
        }
    }

    pub fn view(&self) -> BoardView {
        match self {
            Board::Emulator(e) => {
                let s = e.status();
                BoardView {
                    armed: s.armed,
                    estop_latched: s.estop_latched,
                    watchdog_tripped: s.watchdog_tripped,
                    pulses_us: s.commanded_us,
                    frames: s.frames,
                    time_ms: s.now_ms as f64,
                    min_received_us: s.min_received_us,
                    max_received_us: s.max_received_us,
                }
            }
            #[cfg(feature = "firmware-sim")]
            Board::Firmware(f, _) => {
                let s = f.status();
                assert!(s.crashed.is_none(), "{:?}", s.crashed);
                let t = s.telemetry.clone().expect("the firmware sends TELEMETRY");
                BoardView {
                    armed: t.armed,
                    estop_latched: t.estop_latched,
                    watchdog_tripped: t.watchdog_tripped,
                    pulses_us: s
                        .pulses_us
                        .iter()
                        .map(|p| p.expect("pulses at the pins").round() as u16)
                        .collect(),
                    frames: s.host_frames,
                    time_ms: s.sim_time_s * 1e3,
                    min_received_us: s.min_received_us.unwrap_or(u16::MAX),
                    max_received_us: s.max_received_us.unwrap_or(0),
                }
            }
        }
    }

    /// Raw bytes toward the host (line noise).
    pub fn inject(&self, bytes: Vec<u8>) {
        match self {
            Board::Emulator(e) => e.inject(bytes),
            #[cfg(feature = "firmware-sim")]
            Board::Firmware(f, _) => f.inject(bytes),
        }
    }

    /// The cable is pulled: the port and its published path go away.
    pub fn stop(self) {
        match self {
            Board::Emulator(e) => e.stop(),
            #[cfg(feature = "firmware-sim")]
            Board::Firmware(f, _) => f.stop(),
        }
    }
}

pub const NEEDS_FEATURE: &str = "the firmware tests run the compiled firmware in simavr: \
     apt-get install -y gcc-avr avr-libc arduino-core-avr simavr libsimavr-dev libelf-dev \
     and run the README's test command, cargo test --release --features firmware-sim,test-hooks";

/// Runs every check of a `fn(BoardKind)` against both boards, as two tests.
#[macro_export]
macro_rules! on_both_boards {
    ($($check:ident),* $(,)?) => {
        $(
            mod $check {
                #[test]
                fn emulator() {
                    super::$check($crate::common::boards::BoardKind::Emulator)
                }
                // The compiled firmware in simavr: with the `firmware-sim` feature (the README's
                // test command has it).
                #[cfg(feature = "firmware-sim")]
                #[test]
                fn firmware() {
                    super::$check($crate::common::boards::BoardKind::Firmware)
                }
            }
        )*
    };
}

/// Where this test binary builds the firmware (each binary its own, so two never race).
fn build_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let name = exe.file_stem().unwrap().to_string_lossy().into_owned();
    Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("firmware-{name}"))
}

/// Builds the firmware with `make -C firmware` (once per test binary) and returns the ELF:
/// `robofish.elf`, or a test build: `robofish-hang.elf` (its loop hangs once armed) or
/// `robofish-narrow.elf` (its limits are 1300-1700 us).
pub fn build_firmware(target: &str) -> PathBuf {
    static BUILT: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    let dir = BUILT
        .get_or_init(|| {
            let dir = build_dir();
            let out = Command::new("make")
                .arg("-C")
                .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("firmware"))
                .arg(format!("BUILD={}", dir.display()))
                .args(["all", "tests"])
                .output()
                .map_err(|e| format!("make: {e}; {NEEDS_FEATURE}"))?;
            if !out.status.success() {
                return Err(format!(
                    "make -C firmware failed ({NEEDS_FEATURE}):\n{}{}",
                    String::from_utf8_lossy(&out.stdout),
                    String::from_utf8_lossy(&out.stderr)
                ));
            }
            Ok(dir)
        })
        .as_ref()
        .unwrap_or_else(|e| panic!("{e}"));
    dir.join(target)
}

pub fn firmware_elf() -> PathBuf {
    build_firmware("robofish.elf")
}
