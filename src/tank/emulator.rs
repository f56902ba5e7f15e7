//! A virtual Arduino on a pseudo-terminal: the board's state machine and servo model behind a
//! serial port that `robofish tank --port PATH` opens like the real one. The pty's name changes
//! each time it is created, so the emulator publishes it under a fixed path (a symlink) that
//! survives a restart, as a USB device node comes back when a cable is plugged in again.

use super::board::{BoardStatus, EmulatedBoard};
use super::pty_board::{BoardLine, PtyBoard};
use crate::platform::clock::SharedClock;
use crate::protocol::JointLimits;
use std::io::{Read, Write};
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The board loop's period.
const LOOP: Duration = Duration::from_millis(2);

pub struct Emulator {
    pub status: Arc<Mutex<BoardStatus>>,
    port: PtyBoard,
}

impl Emulator {
    /// Starts a board (fresh from reset) on a new pty published at `path`, on the machine's
    /// monotonic clock.
    pub fn start(
        path: &Path,
        limits: Vec<JointLimits>,
        servo_rate_us_per_s: f64,
    ) -> std::io::Result<Self> {
        Self::start_with_clock(
            path,
            limits,
            servo_rate_us_per_s,
            crate::platform::clock::monotonic(),
        )
    }

    /// [`Self::start`] with the board's time read from `clock` (a test's manual clock, shared
    /// with the host).
    pub fn start_with_clock(
        path: &Path,
        limits: Vec<JointLimits>,
        servo_rate_us_per_s: f64,
        clock: SharedClock,
    ) -> std::io::Result<Self> {
        let board = EmulatedBoard::new(limits, servo_rate_us_per_s);
        let status = Arc::new(Mutex::new(board.status.clone()));
        let shared = status.clone();
        let port = PtyBoard::start(path, "emulated-board", move |line| {
            run(board, line, shared, &clock)
        })?;
        Ok(Self { status, port })
    }

    pub fn status(&self) -> BoardStatus {
        self.status
            .lock()
            .map(|s| s.clone())
            .unwrap_or_else(|e| e.into_inner().clone())
    }

    /// Writes raw bytes toward the host (line noise).
    pub fn inject(&self, bytes: Vec<u8>) {
        self.port.inject(bytes);
    }

    /// Closes the port, as a pulled cable does; the published path disappears.
    pub fn stop(self) {
        self.port.stop();
    }
}

fn run(
    mut board: EmulatedBoard,
    line: BoardLine,
    status: Arc<Mutex<BoardStatus>>,
    clock: &SharedClock,
) {
    let mut master = line.master;
    let mut last = clock.now();
    let mut buf = [0u8; 256];
    while !line.stop.load(std::sync::atomic::Ordering::Relaxed) {
        let now = clock.now();
        let now_ms = now.as_millis() as u32;
        let mut out = vec![];
        match master.read(&mut buf) {
            Ok(n) if n > 0 => out.extend(board.on_bytes(&buf[..n], now_ms)),
            _ => {}
        }
        out.extend(board.tick(now_ms, now.saturating_sub(last).as_secs_f64()));
        last = now;
        while let Ok(noise) = line.injected.try_recv() {
            out.extend(noise);
        }
        if !out.is_empty() {
            let _ = master.write_all(&out);
        }
        board.status.now_ms = u64::from(now_ms);
        if let Ok(mut s) = status.lock() {
            *s = board.status.clone();
        }
        std::thread::sleep(LOOP);
    }
}
