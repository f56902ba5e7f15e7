//! Rerun recordings. One thread owns the `RecordingStream`; everything else hands it records
//! over a bounded channel and never waits: when the writer falls behind, records are dropped and
//! counted instead of delaying the control loop.

pub mod blueprint;
pub mod compact;
pub mod entities;
pub mod fit_recording;
pub mod framing;
pub mod imported_track;
pub mod inspect;
pub mod measured;
pub mod output_file;
pub mod reader;
pub mod records;
pub mod schema;
pub mod session;
pub mod viewer_stream;
pub mod wave_recording;
pub mod writer;

pub use output_file::Existing;
pub use records::{EventLevel, Record, StaticInfo, TickRecord};
pub use session::{Pace, RecordingSession, RunEnd};
pub use writer::{
    RecorderHandle, RecordingError, RecordingPath, RecordingTarget, default_recording_path,
};
