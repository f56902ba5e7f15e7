//! The clock of the tank's side (and of whatever else stamps time from outside: the camera): the
//! host's link (heartbeats, round trips, STALE and LOST, when
//! to reconnect), the emulated board and the simulated Uno all read time from a [`Clock`] given
//! to them, never from `Instant::now()` directly. At the tank it is the monotonic clock; a test
//! gives them one [`ManualClock`] and moves it itself, so the host, the board and the AVR run in
//! lockstep on the same time whatever the machine's load (as copper-rs gives its tasks a
//! `RobotClock` with a mock for tests).

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Time since an origin of the clock's own.
pub trait Clock: Send + Sync {
    fn now(&self) -> Duration;
}

/// A clock the tank's parts can share.
pub type SharedClock = Arc<dyn Clock>;

/// The machine's monotonic clock, from when this value was made.
#[derive(Clone, Copy, Debug)]
pub struct MonotonicClock {
    origin: Instant,
}

impl Default for MonotonicClock {
    fn default() -> Self {
        Self {
            origin: Instant::now(),
        }
    }
}

impl Clock for MonotonicClock {
    fn now(&self) -> Duration {
        self.origin.elapsed()
    }
}

/// The monotonic clock, shared.
pub fn monotonic() -> SharedClock {
    Arc::new(MonotonicClock::default())
}

/// A clock that moves only when told to.
#[derive(Debug, Default)]
pub struct ManualClock {
    nanos: AtomicU64,
}

impl ManualClock {
    /// A clock that reads `start`.
    pub fn starting_at(start: Duration) -> Arc<Self> {
        Arc::new(Self {
            nanos: AtomicU64::new(start.as_nanos() as u64),
        })
    }

    /// What it reads, in whole milliseconds.
    pub fn now_ms(&self) -> u64 {
        self.nanos.load(Ordering::SeqCst) / 1_000_000
    }

    /// Moves the clock forward by `by`.
    pub fn advance(&self, by: Duration) {
        self.nanos.fetch_add(by.as_nanos() as u64, Ordering::SeqCst);
    }
}

impl Clock for ManualClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(self.nanos.load(Ordering::SeqCst))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_manual_clock_moves_only_when_told() {
        let c = ManualClock::starting_at(Duration::from_secs(1));
        let shared: SharedClock = c.clone();
        assert_eq!(shared.now(), Duration::from_secs(1));
        std::thread::yield_now();
        assert_eq!(shared.now(), Duration::from_secs(1));
        c.advance(Duration::from_millis(20));
        assert_eq!(shared.now(), Duration::from_millis(1020));
    }
}
