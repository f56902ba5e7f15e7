//! The real-time side: the control loop thread that drives a backend at a fixed rate, fed by
//! operator commands and feeding the interface and the recording.

pub mod camera;
pub mod control_loop;
pub mod escape_planner;
pub use crate::platform::priority;
pub mod stepper;
pub mod timing;

pub use control_loop::{LoopHandle, LoopMessage, LoopSummary, spawn};
pub use stepper::{Snapshot, Stepper};
