#![warn(missing_docs)]
//! Files the operator edits: the fish description. Parsing is pure (text in, values or a precise
//! error out); reading from disk is a thin wrapper.

mod checker;
pub mod error;
pub mod fish_file;
pub mod profile;
pub mod read;
pub mod tank_file;
pub mod write;

pub use error::FileError;
pub use fish_file::{FishFile, FishMarkers, PresetParams, ServoCalibration};
