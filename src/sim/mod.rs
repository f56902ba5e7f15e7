//! Running the model over time: stepping, the report window, and whole headless runs.

pub mod closed_loop;
pub mod live_metrics;
pub mod manoeuvre;
pub mod pose_camera;
pub mod report;
pub mod run;
pub mod simulation;
pub mod window;

pub use report::{ClosingReport, SwimReport};
pub use run::{RunOutcome, RunSpec, SimReport, SwimSettings, batch_dt_s, run, simulate};
pub use simulation::{Simulation, StepSample};
