//! Reading an operator's file from disk: only regular files, and only up to a size no fish file
//! or profile comes near, so that a FIFO, a device (`/dev/urandom`) or a huge file is refused
//! with a message instead of hanging the program or filling its memory.

use super::error::FileError;
use std::io::Read as _;
use std::path::Path;

/// The largest file read: far above any real fish file or profile (a profile of 100 000
/// keyframes is about 6 MB).
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;

/// The text of the regular file at `path`, at most [`MAX_FILE_BYTES`] long, valid UTF-8.
pub fn read_text(path: &Path) -> Result<String, FileError> {
    let refused = |what: String| FileError::io(path, std::io::Error::other(what));
    // The type is checked before opening: opening a FIFO for reading blocks until a writer comes.
    let meta = std::fs::metadata(path).map_err(|e| FileError::io(path, e))?;
    if meta.is_dir() {
        return Err(refused("it is a directory, not a file".into()));
    }
    if !meta.is_file() {
        return Err(refused(
            "it is not a regular file (a pipe, a socket or a device); give a TOML file".into(),
        ));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(refused(format!(
            "it is {} bytes long; the most that is read is {MAX_FILE_BYTES} bytes",
            meta.len()
        )));
    }
    let file = std::fs::File::open(path).map_err(|e| FileError::io(path, e))?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // Bounded even if the file grows while it is read.
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| FileError::io(path, e))?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(refused(format!(
            "it grew past {MAX_FILE_BYTES} bytes while being read"
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let text = String::from_utf8_lossy(&e.as_bytes()[..offset]).into_owned();
        let (line, column) = super::error::line_column(&text, offset);
        FileError::Syntax {
            path: path.to_path_buf(),
            line,
            column,
            message: format!(
                "the file is not UTF-8 text (byte {offset} is not valid UTF-8); a TOML file is expected"
            ),
        }
    })
}
