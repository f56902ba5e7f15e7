//! What the operating system gives the layers above that is not I/O of the fish's own: time
//! (a clock to inject, so tests can move it) and the scheduling of the threads that must keep
//! time (the control loop, the simulated board).

pub mod clock;
pub mod priority;
