//! What both virtual boards share: a pseudo-terminal published under a fixed path (a symlink,
//! since the pty's own name changes each time, as a USB device node comes back when a cable is
//! plugged in again), the thread that runs the board behind it, line noise injected toward the
//! host, and closing it all as a pulled cable does.

use serialport::{SerialPort, TTYPort};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;
use std::time::Duration;

/// What the board's thread is given: its end of the pty, the host's end to keep open (so the
/// master never sees a hang-up between host connections), when to stop, and the noise to send.
pub struct BoardLine {
    pub master: TTYPort,
    pub slave: TTYPort,
    pub stop: Arc<AtomicBool>,
    pub injected: Receiver<Vec<u8>>,
}

pub struct PtyBoard {
    path: PathBuf,
    inject: Sender<Vec<u8>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl PtyBoard {
    /// Opens a pty, publishes it at `path` and runs `board` on it in a thread named `name`.
    pub fn start(
        path: &Path,
        name: &str,
        board: impl FnOnce(BoardLine) + Send + 'static,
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
        let stop = Arc::new(AtomicBool::new(false));
        let (inject, injected) = channel();
        let line = BoardLine {
            master,
            slave,
            stop: stop.clone(),
            injected,
        };
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || board(line))?;
        Ok(Self {
            path: path.to_path_buf(),
            inject,
            stop,
            thread: Some(thread),
        })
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

impl Drop for PtyBoard {
    fn drop(&mut self) {
        self.shutdown();
    }
}
