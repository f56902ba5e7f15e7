//! What is wrong with a track file, located: the file, the line (or the dataset), the field and
//! the value, and what would be right.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a track file something is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Place {
    /// The file as a whole.
    File,
    /// A line of a text file, from 1.
    Line(usize),
    /// A dataset or array of a container (an HDF5 file, an NPZ archive).
    Dataset(String),
}

/// A track file that cannot be read as what it says it is.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct TrackError {
    /// The file.
    pub path: PathBuf,
    /// Where in it.
    pub place: Place,
    /// The field (a column, a bodypart, an attribute), when one is to blame.
    pub field: Option<String>,
    /// What is wrong and what is allowed.
    pub why: String,
}

impl TrackError {
    /// An error about the file as a whole.
    pub fn file(path: &Path, why: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            place: Place::File,
            field: None,
            why: why.into(),
        }
    }

    /// An error at a line of a text file.
    pub fn line(path: &Path, line: usize, field: Option<&str>, why: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            place: Place::Line(line),
            field: field.map(str::to_string),
            why: why.into(),
        }
    }

    /// An error in a dataset of a container.
    pub fn dataset(path: &Path, dataset: &str, why: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            place: Place::Dataset(dataset.to_string()),
            field: None,
            why: why.into(),
        }
    }
}

impl fmt::Display for TrackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        match &self.place {
            Place::File => {}
            Place::Line(l) => write!(f, ":{l}")?,
            Place::Dataset(d) => write!(f, ": dataset `{d}`")?,
        }
        if let Some(field) = &self.field {
            write!(f, ": {field}")?;
        }
        write!(f, ": {}", self.why)
    }
}

/// The largest track file read (a DeepLabCut CSV of an hour at 60 fps with 30 bodyparts is
/// about 400 MB).
pub const MAX_TRACK_BYTES: u64 = 2 * 1024 * 1024 * 1024;

/// The most numbers one array of a track file may declare: 64 million (512 MB as doubles; an
/// hour at 60 fps of 30 points in x and y is 13 million). A declared size is checked against
/// this, and against what the file's bytes can hold, before anything is allocated for it.
pub const MAX_TRACK_VALUES: u64 = 64 * 1024 * 1024;

/// The most a compressed array can inflate: deflate's limit is 1032 to 1 (HDF5's gzip chunks
/// and NPZ's entries are deflate), rounded up.
pub const MAX_INFLATION: u64 = 1100;

/// Whether an array that declares `values` numbers of `item_bytes` each can be in a file of
/// `file_bytes` (compressed at most [`MAX_INFLATION`] to 1) and is within
/// [`MAX_TRACK_VALUES`]; the error says what is declared and what is allowed.
pub fn check_declared_values(values: u64, item_bytes: u64, file_bytes: u64) -> Result<(), String> {
    let bytes = values.saturating_mul(item_bytes.max(1));
    if values > MAX_TRACK_VALUES {
        return Err(format!(
            "it declares {values} values; a track's array holds at most {MAX_TRACK_VALUES} \
             (docs/tracking.md)"
        ));
    }
    if bytes > file_bytes.saturating_mul(MAX_INFLATION) {
        return Err(format!(
            "it declares {values} values ({bytes} bytes), more than a file of {file_bytes} \
             bytes can hold even compressed ({MAX_INFLATION} to 1 at most): the file is \
             damaged or its data is missing"
        ));
    }
    Ok(())
}

/// The bytes of the regular file at `path`: a directory, a FIFO, a device or a file above
/// [`MAX_TRACK_BYTES`] is refused before it is opened (a FIFO would block, a device never end).
pub fn read_track_file(path: &Path) -> Result<Vec<u8>, TrackError> {
    let meta = std::fs::metadata(path).map_err(|e| TrackError::file(path, e.to_string()))?;
    if meta.is_dir() {
        return Err(TrackError::file(
            path,
            "it is a directory; give the tracker's file (a CSV, an NPZ or an HDF5 file)",
        ));
    }
    if !meta.is_file() {
        return Err(TrackError::file(
            path,
            "it is not a regular file (a pipe, a socket or a device); give the tracker's file",
        ));
    }
    if meta.len() > MAX_TRACK_BYTES {
        return Err(TrackError::file(
            path,
            format!(
                "it is {} bytes long; the most read is {MAX_TRACK_BYTES} bytes",
                meta.len()
            ),
        ));
    }
    std::fs::read(path).map_err(|e| TrackError::file(path, e.to_string()))
}
