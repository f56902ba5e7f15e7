//! Tracks from the trackers labs use (TRex, idtracker.ai, DeepLabCut, a marker CSV) and from
//! robofish's own camera: read in the tracker's format and units, put on the tank's floor in
//! metres and seconds, written as one plain CSV everything after import reads. Batch work on
//! plain data, beside the studies: no clock, no terminal.

pub mod align;
pub mod error;
pub mod formats;
pub mod into_run;
pub mod kinematics;
pub mod plane;
pub mod prediction;
pub mod run_log;
pub mod track;
pub mod track_csv;
pub mod wave_view;

pub use error::TrackError;
pub use formats::{Choice, Format, ReadOptions};
pub use plane::ToTank;
pub use track::{RawTrack, SourceUnits, Track, TrackFrame};
