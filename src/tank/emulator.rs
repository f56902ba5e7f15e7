//! A virtual Arduino on a pseudo-terminal: the board's state machine and servo model behind a
//! serial port that `robofish tank --port PATH` opens like the real one. The pty's name changes
//! each time it is created, so the emulator publishes it under a fixed path (a symlink) that
//! survives a restart, as a USB device node comes back when a cable is plugged in again.

use super::board::{BoardStatus, EmulatedBoard};
use crate::protocol::JointLimits;
use serialport::{SerialPort, TTYPort};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The board loop's period.
const LOOP: Duration = Duration::from_millis(2);

pub struct Emulator {
    pub path: PathBuf,
    pub status: Arc<Mutex<BoardStatus>>,
    inject: Sender<Vec<u8>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Emulator {
    /// Starts a board (fresh from reset) on a new pty published at `path`.
    pub fn start(
        path: &Path,
        limits: Vec<JointLimits>,
        servo_rate_us_per_s: f64,
    ) -> std::io::Result<Self> {
        let (mut master, slave) = TTYPort::pair().map_err(std::io::Error::other)?;
        master
            .set_timeout(Duration::from_millis(1))
            .map_err(std::io::Error::other)?;
        let pts = slave
            .name()
            .ok_or_else(|| std::io::Error::other("the pty has no name"))?;
        let _ = std::fs::remove_file(path);
        std::os::unix::fs::symlink(&pts, path)?;
        let board = EmulatedBoard::new(limits, servo_rate_us_per_s);
        let status = Arc::new(Mutex::new(board.status.clone()));
        let stop = Arc::new(AtomicBool::new(false));
        let (inject, injected) = channel();
        let thread = {
            let (status, stop) = (status.clone(), stop.clone());
            std::thread::Builder::new()
                .name("emulated-board".into())
                .spawn(move || run(board, master, slave, status, stop, injected))?
        };
        Ok(Self {
            path: path.to_path_buf(),
            status,
            inject,
            stop,
            thread: Some(thread),
        })
    }

    pub fn status(&self) -> BoardStatus {
        self.status
            .lock()
            .map(|s| s.clone())
            .unwrap_or_else(|e| e.into_inner().clone())
    }

    /// Writes raw bytes toward the host (line noise).
    pub fn inject(&self, bytes: Vec<u8>) {
        let _ = self.inject.send(bytes);
    }

    /// Closes the port, as a pulled cable does; the published path disappears.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        let _ = std::fs::remove_file(&self.path);
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.shutdown();
    }
}

fn run(
    mut board: EmulatedBoard,
    mut master: TTYPort,
    slave: TTYPort,
    status: Arc<Mutex<BoardStatus>>,
    stop: Arc<AtomicBool>,
    injected: Receiver<Vec<u8>>,
) {
    // Keeping the slave open means the master never sees a hang-up between host connections.
    let _slave = slave;
    let start = Instant::now();
    let mut last = start;
    let mut buf = [0u8; 256];
    while !stop.load(Ordering::Relaxed) {
        let now = Instant::now();
        let now_ms = (now - start).as_millis() as u32;
        let mut out = vec![];
        match master.read(&mut buf) {
            Ok(n) if n > 0 => out.extend(board.on_bytes(&buf[..n], now_ms)),
            _ => {}
        }
        out.extend(board.tick(now_ms, (now - last).as_secs_f64()));
        last = now;
        while let Ok(noise) = injected.try_recv() {
            out.extend(noise);
        }
        if !out.is_empty() {
            let _ = master.write_all(&out);
        }
        if let Ok(mut s) = status.lock() {
            *s = board.status.clone();
        }
        std::thread::sleep(LOOP);
    }
}
