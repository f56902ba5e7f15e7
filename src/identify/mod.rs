//! `robofish identify`: the simulator fitted to this fish from its tank runs (docs/identify.md).
//! Batch work on plain data, beside the studies: no clock, no terminal; the runs' windows are
//! swum in parallel.

pub mod coefficients;
pub mod fit;
pub mod held_out;
pub mod plan;
pub mod predicted;
pub mod report;
pub mod run_data;
pub mod shooting;
pub mod synthetic;
pub mod uncertainty;

pub use coefficients::{Candidate, Coefficient, DEFAULT_FIT};
pub use fit::{Fit, FitError, FitSettings, fit};
pub use run_data::{PoseSample, RunData, RunDataError};
