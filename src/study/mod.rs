//! The paper's kinematic studies on the simulator (docs/model.md section 6 for every quantity):
//! speed against tail-beat frequency, amplitude and wavelength, yaw, efficiency, and the
//! Lighthill gait against the plain sinusoid. Every run is independent, so they run in parallel.

pub mod claims;
pub mod grid;
pub mod output;
pub mod runner;

pub use grid::{Grid, StudyName};
pub use runner::{GaitsStudyError, StudyResults, run_studies, study_points};
