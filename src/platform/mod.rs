//! What the operating system gives the layers above that is not I/O of the fish's own: time
//! (a clock to inject, so tests can move it), the scheduling of the threads that must keep
//! time (the control loop, the simulated board), and the command line as recordings keep it.

pub mod clock;
pub mod priority;

/// The command line this process was started with, as far as it can be shown: an argument
/// that is not UTF-8 (a path can be any bytes) is kept with its bad bytes replaced, never a
/// panic.
pub fn command_line() -> String {
    std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join(" ")
}
