//! A folder of numbered images (`frame_000123.png`, `0042.jpg`, ...), one frame each, taken
//! `fps` a second: frame `n`'s time is `(n - first) / fps`, so a gap in the numbering (a frame
//! the capture dropped) keeps the times true. Files that are not PNG or JPEG are passed over.

use super::{FrameSource, SourceError};
use crate::vision::frame::Frame;
use std::path::{Path, PathBuf};

/// The image files read, by extension.
const EXTENSIONS: [&str; 3] = ["png", "jpg", "jpeg"];

/// The frames of a folder.
pub struct ImageFolder {
    path: PathBuf,
    fps: f64,
    /// The images, by number.
    files: Vec<(u64, PathBuf)>,
    next: usize,
    size: (u32, u32),
}

/// The number in a file's name: its last run of digits.
fn number_in(name: &str) -> Option<u64> {
    let stem = name.rsplit_once('.').map_or(name, |(s, _)| s);
    let digits: String = stem
        .chars()
        .rev()
        .skip_while(|c| !c.is_ascii_digit())
        .take_while(char::is_ascii_digit)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    digits.parse().ok()
}

impl ImageFolder {
    /// The numbered images in `path`, at `fps`.
    pub fn open(path: &Path, fps: f64) -> Result<Self, SourceError> {
        let shown = path.display().to_string();
        let fail = |why: String| SourceError::Folder {
            path: shown.clone(),
            why,
        };
        if let Err(why) = crate::vision::frame::check_fps(fps) {
            return Err(fail(format!(
                "--fps {}: {why}",
                crate::config::error::number(fps)
            )));
        }
        let entries = std::fs::read_dir(path).map_err(|e| SourceError::Io {
            path: shown.clone(),
            source: e,
        })?;
        let mut files = vec![];
        for entry in entries {
            let entry = entry.map_err(|e| SourceError::Io {
                path: shown.clone(),
                source: e,
            })?;
            let file = entry.path();
            let name = entry.file_name().to_string_lossy().to_string();
            let image = file
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()));
            if !image || !file.is_file() {
                continue;
            }
            let Some(n) = number_in(&name) else {
                return Err(fail(format!(
                    "{name} has no frame number in its name (frames are numbered: frame_0001.png)"
                )));
            };
            files.push((n, file));
        }
        files.sort();
        if let Some(w) = files.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(fail(format!(
                "{} and {} have the same frame number {}",
                w[0].1.display(),
                w[1].1.display(),
                w[0].0
            )));
        }
        let Some((_, first)) = files.first() else {
            return Err(fail("no PNG or JPEG images in it".into()));
        };
        let size = crate::vision::image_file::dimensions(first)
            .map_err(|e| fail(format!("{}: {e}", first.display())))?;
        Ok(Self {
            path: path.to_path_buf(),
            fps,
            files,
            next: 0,
            size,
        })
    }
}

impl FrameSource for ImageFolder {
    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
        let Some((n, file)) = self.files.get(self.next).cloned() else {
            return Ok(None);
        };
        self.next += 1;
        let shown = self.path.display().to_string();
        // The declared size first: a later image too large to decode is refused unread.
        let declared = crate::vision::image_file::dimensions(&file);
        let (w, h) = declared.as_ref().copied().unwrap_or(self.size);
        if (w, h) != self.size {
            return Err(SourceError::MixedSizes {
                path: shown,
                first: self.files[0].1.display().to_string(),
                file: file.display().to_string(),
                got_w: w,
                got_h: h,
                want_w: self.size.0,
                want_h: self.size.1,
            });
        }
        let mut frame = declared
            .and_then(|_| crate::vision::image_file::read_grey(&file))
            .map_err(|why| SourceError::Folder {
                path: shown.clone(),
                why: format!("{}: {why}", file.display()),
            })?;
        let first = self.files[0].0;
        frame.time_s = (n - first) as f64 / self.fps;
        frame.index = n - first;
        Ok(Some(frame))
    }

    fn size_px(&self) -> (usize, usize) {
        (self.size.0 as usize, self.size.1 as usize)
    }

    fn describe(&self) -> String {
        format!(
            "{} images in {} at {} fps",
            self.files.len(),
            self.path.display(),
            self.fps
        )
    }
}

#[cfg(test)]
mod tests {
    use super::number_in;

    #[test]
    fn the_frame_number_is_the_names_last_digits() {
        assert_eq!(number_in("frame_000123.png"), Some(123));
        assert_eq!(number_in("cam2_0042.jpg"), Some(42));
        assert_eq!(number_in("7.png"), Some(7));
        assert_eq!(number_in("still.png"), None);
    }
}
