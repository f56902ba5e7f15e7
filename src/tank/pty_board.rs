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
    /// The pty the published symlink points at: the link is removed only while it still does.
    published: PathBuf,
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
        claim_path(path)?;
        std::os::unix::fs::symlink(&pts, path).map_err(|e| {
            std::io::Error::new(
                e.kind(),
                format!("cannot publish the port at {}: {e}", path.display()),
            )
        })?;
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
            published: PathBuf::from(pts),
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
        if std::fs::read_link(&self.path).is_ok_and(|t| t == self.published) {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Whether `target` names a pseudo-terminal (what a virtual board publishes).
fn is_pty_path(target: &Path) -> bool {
    target.starts_with("/dev/pts/")
        && target
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.bytes().all(|b| b.is_ascii_digit()))
}

/// Makes `path` free for a new symlink, touching nothing that is not a virtual board's: a
/// symlink to a pseudo-terminal that no longer exists (left by a board that was killed) is
/// removed; a live board's link, a device node, a file, a directory or anyone else's link is
/// refused, and stays as it is.
fn claim_path(path: &Path) -> std::io::Result<()> {
    use std::io::{Error, ErrorKind};
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == ErrorKind::NotFound => return Ok(()),
        Err(e) => {
            return Err(Error::new(
                e.kind(),
                format!("cannot publish the port at {}: {e}", path.display()),
            ));
        }
    };
    if !meta.file_type().is_symlink() {
        let kind = crate::platform::file_kind(meta.file_type());
        let hint = if kind == "a character device" {
            " (a real serial port?)"
        } else {
            ""
        };
        return Err(Error::new(
            ErrorKind::AlreadyExists,
            format!(
                "{} is {kind}{hint}: a virtual board publishes its port only where nothing is \
                 (or where a board that stopped left its link); give another --path",
                path.display()
            ),
        ));
    }
    let target = std::fs::read_link(path)?;
    if !is_pty_path(&target) {
        return Err(Error::new(
            ErrorKind::AlreadyExists,
            format!(
                "{} is a symbolic link to {}, not one a virtual board published; give another \
                 --path",
                path.display(),
                target.display()
            ),
        ));
    }
    if target.exists() {
        return Err(Error::new(
            ErrorKind::AddrInUse,
            format!(
                "{} is in use: another virtual board publishes {} there; stop it, or give \
                 another --path",
                path.display(),
                target.display()
            ),
        ));
    }
    std::fs::remove_file(path)
}

impl Drop for PtyBoard {
    fn drop(&mut self) {
        self.shutdown();
    }
}
