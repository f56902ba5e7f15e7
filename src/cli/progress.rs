//! A spinner for work that is usually quick: shown on standard error only once the work has
//! taken more than a second (and only on a terminal), so that a short analysis prints nothing
//! extra and a long one says it is alive.

use std::sync::mpsc::{RecvTimeoutError, channel};
use std::time::Duration;

/// How long work runs before its spinner appears.
const SHOWN_AFTER: Duration = Duration::from_secs(1);

/// Runs `work`, with a spinner saying `message` once it has taken more than a second.
pub fn spinner_after_a_second<T>(message: &str, work: impl FnOnce() -> T) -> T {
    let (done, finished) = channel::<()>();
    let message = message.to_string();
    std::thread::scope(|scope| {
        scope.spawn(move || {
            // The work's end (the sender dropped) before the second is up: nothing to show.
            if finished.recv_timeout(SHOWN_AFTER) != Err(RecvTimeoutError::Timeout) {
                return;
            }
            let bar = indicatif::ProgressBar::new_spinner();
            bar.set_style(
                indicatif::ProgressStyle::with_template("{spinner} {msg}  {elapsed_precise}")
                    .expect("a valid template"),
            );
            bar.set_message(message);
            while finished.recv_timeout(Duration::from_millis(100))
                == Err(RecvTimeoutError::Timeout)
            {
                bar.tick();
            }
            bar.finish_and_clear();
        });
        let out = work();
        drop(done);
        out
    })
}
