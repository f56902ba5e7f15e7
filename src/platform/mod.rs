//! What the operating system gives the layers above that is not I/O of the fish's own: time
//! (a clock to inject, so tests can move it), the scheduling of the threads that must keep
//! time (the control loop, the simulated board), and the command line as recordings keep it.

pub mod clock;
pub mod contained;
pub mod priority;

/// A run that a signal stopped before it was done: its files are finished and what it did is
/// said, and the process then exits as shells expect of a process a signal ended, with 128 plus
/// the signal's number (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP), so that a script can
/// tell a 60 s run from one stopped at 5 s.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("stopped by {name}")]
pub struct StoppedBySignal {
    /// The signal's name: `SIGINT`, `SIGTERM` or `SIGHUP`.
    pub name: &'static str,
}

impl StoppedBySignal {
    /// The exit status: 128 plus the signal's number.
    pub fn exit_code(&self) -> u8 {
        let number = match self.name {
            "SIGHUP" => libc::SIGHUP,
            "SIGINT" => libc::SIGINT,
            "SIGTERM" => libc::SIGTERM,
            _ => 0,
        };
        (128 + number) as u8
    }
}

/// What kind of thing a file is, for a message that refuses it: `a symbolic link`,
/// `a directory`, `a character device`, `a FIFO (named pipe)`, ... (`a file` for a regular one).
pub fn file_kind(file_type: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if file_type.is_symlink() {
        "a symbolic link"
    } else if file_type.is_dir() {
        "a directory"
    } else if file_type.is_char_device() {
        "a character device"
    } else if file_type.is_block_device() {
        "a block device"
    } else if file_type.is_fifo() {
        "a FIFO (named pipe)"
    } else if file_type.is_socket() {
        "a socket"
    } else {
        "a file"
    }
}

/// The command line this process was started with, as far as it can be shown: an argument
/// that is not UTF-8 (a path can be any bytes) is kept with its bad bytes replaced, never a
/// panic.
pub fn command_line() -> String {
    std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join(" ")
}
