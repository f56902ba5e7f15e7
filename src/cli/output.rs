//! Standard output for the commands. `println!` panics when the reader has gone away
//! (`robofish inspect FILE | head -1`); these return the error instead, and `main` ends quietly
//! on a broken pipe.

use std::io::Write as _;

/// Writes `text` and a newline to standard output.
pub fn print_line(text: &str) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.write_all(b"\n")?;
    out.flush()
}

/// Writes `text` as it is to standard output.
pub fn print(text: &str) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.flush()
}

/// Writes `text` and a newline to standard error, never failing: after SIGHUP the terminal is
/// gone, and a message nobody can read is no reason to stop finishing a recording (`eprintln!`
/// would panic there).
pub fn warn_line(text: &str) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(text.as_bytes());
    let _ = err.write_all(b"\n");
    let _ = err.flush();
}

/// Whether an error is (or was caused by) writing to a pipe whose reader has gone.
pub fn is_broken_pipe(error: &anyhow::Error) -> bool {
    error.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// `println!` that returns a broken pipe as an error (use in functions returning a `Result`).
macro_rules! outln {
    () => {
        $crate::cli::output::print_line("")?
    };
    ($($arg:tt)*) => {
        $crate::cli::output::print_line(&format!($($arg)*))?
    };
}

/// `print!` that returns a broken pipe as an error.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::output::print(&format!($($arg)*))?
    };
}

pub(crate) use {out, outln};

/// Writes `bytes` to `out` (given with `flag`): a new file, or with `force` in place of a
/// regular file there.
pub fn write_out(
    out: &std::path::Path,
    force: bool,
    bytes: &[u8],
    flag: &str,
) -> Result<(), super::UsageError> {
    if force {
        crate::config::write::replace_file(out, bytes)
    } else {
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(out)
            .and_then(|mut f| f.write_all(bytes))
    }
    .map_err(|e| super::UsageError(format!("{flag} {}: {e}", out.display())))
}
