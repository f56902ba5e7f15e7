//! The signals that end a run early, for the commands without the live interface (it has its
//! own, in its event loop): SIGINT (Ctrl-C), SIGTERM (a service manager, `kill`) and SIGHUP (the
//! terminal closed, an ssh session dropped). Each only asks the run to stop: the run then e-stops
//! the fish, writes its closing records and finishes its recording. A second one of them ends the
//! process at once (exit 130), for a run that does not stop soon enough. A run a signal stopped
//! exits with 128 plus the signal's number once its files are finished
//! ([`crate::platform::StoppedBySignal`]).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The signals, and their names for the messages.
const STOPPING: [(i32, &str); 3] = [
    (signal_hook::consts::SIGINT, "SIGINT"),
    (signal_hook::consts::SIGTERM, "SIGTERM"),
    (signal_hook::consts::SIGHUP, "SIGHUP"),
];

/// Whether a stopping signal arrived, and which.
#[derive(Clone)]
pub struct StopSignals {
    flags: Arc<[(Arc<AtomicBool>, &'static str); 3]>,
    any: Arc<AtomicBool>,
}

impl StopSignals {
    /// Installs the handlers (replacing the default action, which kills the process).
    pub fn install() -> std::io::Result<Self> {
        let any = Arc::new(AtomicBool::new(false));
        let flags = STOPPING.map(|(_, name)| (Arc::new(AtomicBool::new(false)), name));
        for ((signal, _), (flag, _)) in STOPPING.iter().zip(&flags) {
            // The order is signal-hook's own pattern: the conditional exit sees the flag as the
            // previous signal left it, so only a second signal ends the process.
            signal_hook::flag::register_conditional_shutdown(*signal, 130, any.clone())?;
            signal_hook::flag::register(*signal, flag.clone())?;
            signal_hook::flag::register(*signal, any.clone())?;
        }
        Ok(Self {
            flags: Arc::new(flags),
            any,
        })
    }

    /// The flag a loop checks (set by any of the signals).
    pub fn flag(&self) -> Arc<AtomicBool> {
        self.any.clone()
    }

    pub fn stopped(&self) -> bool {
        self.any.load(Ordering::Relaxed)
    }

    /// The error a run returns when a signal stopped it (after finishing its files), for the
    /// exit status 128 + the signal's number; `Ok` when none came.
    pub fn exit_status(&self) -> Result<(), crate::platform::StoppedBySignal> {
        match self.which() {
            Some(name) => Err(crate::platform::StoppedBySignal { name }),
            None => Ok(()),
        }
    }

    /// The signal that arrived first among those that did (by name), if any.
    pub fn which(&self) -> Option<&'static str> {
        self.flags
            .iter()
            .find(|(f, _)| f.load(Ordering::Relaxed))
            .map(|(_, name)| *name)
    }
}
