//! Where frames come from: a video file (decoded by the system's ffmpeg), a folder of numbered
//! images, or the synthetic camera rendering the simulated fish. One interface, so that the
//! tracker, the camera thread and the tests do not care which.

mod folder;
mod synthetic;
pub mod v4l2;
mod video;

pub use folder::ImageFolder;
pub use synthetic::{SyntheticSource, TruthFeed, TruthSample};
pub use v4l2::V4l2Camera;
pub use video::{VideoFile, ffmpeg_version};

use super::frame::Frame;
use std::path::PathBuf;

/// A source of frames, in the order they were taken.
pub trait FrameSource: Send {
    /// The next frame, `Ok(None)` at the source's end. An error ends the source: the camera
    /// thread reports it (camera LOST) and may open the source again.
    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError>;

    /// The frames' size, `(width, height)` in pixels.
    fn size_px(&self) -> (usize, usize);

    /// What it is, for the status bar, the event log and the recording.
    fn describe(&self) -> String;
}

/// Why a source gives no (more) frames.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    #[error(
        "`{program}` was not found: reading video files needs FFmpeg's `{program}` on the PATH \
         (Debian and Ubuntu: `apt-get install ffmpeg`)"
    )]
    FfmpegMissing { program: &'static str },
    #[error("{path}: not a video that ffmpeg can read: {why}")]
    NotAVideo { path: String, why: String },
    #[error("{path}: the video stopped after {frames} frames: {why}")]
    VideoBroken {
        path: String,
        frames: u64,
        why: String,
    },
    #[error("{path}: {why}")]
    Folder { path: String, why: String },
    #[error(
        "{path}: {file} is {got_w}x{got_h} px, the folder's first image {first} is \
         {want_w}x{want_h}: every frame of a camera has one size"
    )]
    MixedSizes {
        path: String,
        first: String,
        file: String,
        got_w: u32,
        got_h: u32,
        want_w: u32,
        want_h: u32,
    },
    #[error("{path}: {why}")]
    NotACamera { path: String, why: String },
    #[error("the synthetic camera: {0}")]
    Synthetic(String),
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
}

/// What `--camera` names.
#[derive(Clone, Debug, PartialEq)]
pub enum CameraSpec {
    /// `synthetic`: the simulated fish rendered.
    Synthetic,
    /// A video file.
    Video(PathBuf),
    /// A folder of numbered images, taken `fps` a second.
    Folder { path: PathBuf, fps: Option<f64> },
    /// A character device (`/dev/video0`): a V4L2 camera.
    Device(PathBuf),
}

impl CameraSpec {
    /// What the operator's `--camera` text names, judged by what is at the path (nothing is
    /// opened yet).
    pub fn parse(text: &str, fps: Option<f64>) -> Result<Self, SourceError> {
        if text == "synthetic" {
            return Ok(Self::Synthetic);
        }
        let path = PathBuf::from(text);
        let shown = path.display().to_string();
        let meta = std::fs::metadata(&path).map_err(|e| SourceError::Io {
            path: shown.clone(),
            source: e,
        })?;
        use std::os::unix::fs::FileTypeExt;
        let kind = meta.file_type();
        if kind.is_dir() {
            Ok(Self::Folder { path, fps })
        } else if kind.is_char_device() {
            Ok(Self::Device(path))
        } else if kind.is_file() {
            Ok(Self::Video(path))
        } else {
            Err(SourceError::NotACamera {
                path: shown,
                why: "neither a video file, a folder of images nor a camera device (expected \
                      `synthetic`, FILE.mp4, a folder, or /dev/videoN)"
                    .into(),
            })
        }
    }
}

/// Opens a source a path names: a video, a folder or a camera device (the synthetic camera is
/// made from the simulator's truth, [`SyntheticSource`]).
pub fn open_file_source(spec: &CameraSpec) -> Result<Box<dyn FrameSource>, SourceError> {
    match spec {
        CameraSpec::Video(path) => Ok(Box::new(VideoFile::open(path)?)),
        CameraSpec::Folder { path, fps } => {
            let fps = fps.ok_or_else(|| SourceError::Folder {
                path: path.display().to_string(),
                why: "a folder of images has no frame times of its own: give --fps".into(),
            })?;
            Ok(Box::new(ImageFolder::open(path, fps)?))
        }
        CameraSpec::Device(path) => Ok(Box::new(V4l2Camera::open(path)?)),
        CameraSpec::Synthetic => Err(SourceError::Synthetic(
            "it renders the simulated fish: it runs with `robofish sim` or `tank --camera \
             synthetic`, not from a file"
                .into(),
        )),
    }
}
