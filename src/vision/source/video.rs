//! A video file, decoded by the system's FFmpeg in a child process: `ffprobe` reads what the
//! file holds (its size, its frame count when the container gives one), `ffmpeg` decodes it to
//! grey frames on a pipe, and its `showinfo` filter gives each frame's own presentation time.
//! Nothing is downloaded: a missing FFmpeg is an error naming the package.

use super::{FrameSource, SourceError};
use crate::vision::frame::Frame;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};

/// The last lines FFmpeg wrote that were not frame times, kept for the error message.
const KEPT_LINES: usize = 4;

/// A video being decoded.
pub struct VideoFile {
    path: PathBuf,
    width: usize,
    height: usize,
    /// Frames the container says it holds (not every container says).
    declared_frames: Option<u64>,
    child: Child,
    stdout: ChildStdout,
    times: Receiver<f64>,
    /// FFmpeg's last words, filled by the thread that reads its stderr.
    complaints: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
    frames: u64,
    ended: bool,
}

/// FFmpeg's version line, or why it cannot be run.
pub fn ffmpeg_version() -> Result<String, SourceError> {
    let out = run_tool("ffmpeg", &["-hide_banner".as_ref(), "-version".as_ref()])?;
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .next()
        .unwrap_or("ffmpeg")
        .to_string())
}

fn run_tool(
    program: &'static str,
    args: &[&std::ffi::OsStr],
) -> Result<std::process::Output, SourceError> {
    Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => SourceError::FfmpegMissing { program },
            _ => SourceError::Io {
                path: program.to_string(),
                source: e,
            },
        })
}

impl VideoFile {
    /// Opens `path`: refused at once if FFmpeg finds no video stream in it.
    pub fn open(path: &Path) -> Result<Self, SourceError> {
        let shown = path.display().to_string();
        let not_a_video = |why: String| SourceError::NotAVideo {
            path: shown.clone(),
            why,
        };
        // The path goes to FFmpeg as it is (bytes, not text), so a name that is not UTF-8 opens.
        let path_arg = path.as_os_str();
        let probe = run_tool(
            "ffprobe",
            &[
                "-v".as_ref(),
                "error".as_ref(),
                "-select_streams".as_ref(),
                "v:0".as_ref(),
                "-show_entries".as_ref(),
                "stream=width,height,nb_frames".as_ref(),
                "-of".as_ref(),
                "default=noprint_wrappers=1".as_ref(),
                path_arg,
            ],
        )?;
        let said = String::from_utf8_lossy(&probe.stdout).to_string();
        let field = |name: &str| {
            said.lines()
                .find_map(|l| l.strip_prefix(&format!("{name}=")))
                .and_then(|v| v.trim().parse::<u64>().ok())
        };
        let (Some(width), Some(height)) = (field("width"), field("height")) else {
            let why = String::from_utf8_lossy(&probe.stderr).trim().to_string();
            return Err(not_a_video(if why.is_empty() {
                "it holds no video stream".into()
            } else {
                last_line(&why)
            }));
        };
        crate::vision::frame::check_frame_size(width, height).map_err(not_a_video)?;
        let mut child = Command::new("ffmpeg")
            // The frames as stored: a rotation tag (phones write one) would otherwise turn them
            // and swap the size ffprobe read.
            .args([
                "-hide_banner",
                "-nostdin",
                "-loglevel",
                "info",
                "-noautorotate",
                "-i",
            ])
            .arg(path_arg)
            .args([
                "-map",
                "0:v:0",
                "-vf",
                "showinfo",
                "-fps_mode",
                "passthrough",
                "-f",
                "rawvideo",
                "-pix_fmt",
                "gray",
                "pipe:1",
            ])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::NotFound => SourceError::FfmpegMissing { program: "ffmpeg" },
                _ => SourceError::Io {
                    path: "ffmpeg".into(),
                    source: e,
                },
            })?;
        let stdout = child.stdout.take().expect("piped");
        let stderr = child.stderr.take().expect("piped");
        let (send, times) = channel();
        let complaints = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let kept = complaints.clone();
        std::thread::Builder::new()
            .name("ffmpeg-stderr".into())
            .spawn(move || {
                for line in BufReader::new(stderr).split(b'\n') {
                    let Ok(line) = line else { break };
                    let line = String::from_utf8_lossy(&line).trim_end().to_string();
                    match frame_time_s(&line) {
                        // Read to the end even when nobody takes the times any more: FFmpeg
                        // must never block on a full pipe.
                        Some(t) => {
                            let _ = send.send(t);
                        }
                        None if !line.contains("Parsed_showinfo") && !line.is_empty() => {
                            let mut k = kept.lock().unwrap_or_else(|p| p.into_inner());
                            k.push(line);
                            if k.len() > KEPT_LINES {
                                k.remove(0);
                            }
                        }
                        None => {}
                    }
                }
            })
            .map_err(|e| SourceError::Io {
                path: "ffmpeg".into(),
                source: e,
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            width: width as usize,
            height: height as usize,
            declared_frames: field("nb_frames").filter(|&n| n > 0),
            child,
            stdout,
            times,
            complaints,
            frames: 0,
            ended: false,
        })
    }

    fn broken(&self, why: String) -> SourceError {
        SourceError::VideoBroken {
            path: self.path.display().to_string(),
            frames: self.frames,
            why,
        }
    }

    fn last_complaint(&self) -> String {
        let k = self.complaints.lock().unwrap_or_else(|p| p.into_inner());
        k.last().cloned().unwrap_or_default()
    }

    /// The end of the pipe: a clean end only if FFmpeg succeeded and gave every frame the
    /// container declares.
    fn finish(&mut self) -> Result<Option<Frame>, SourceError> {
        self.ended = true;
        let status = self.child.wait().map_err(|e| SourceError::Io {
            path: "ffmpeg".into(),
            source: e,
        })?;
        if !status.success() {
            let why = self.last_complaint();
            return Err(if self.frames == 0 {
                SourceError::NotAVideo {
                    path: self.path.display().to_string(),
                    why,
                }
            } else {
                self.broken(format!("ffmpeg failed ({status}): {why}"))
            });
        }
        if let Some(declared) = self.declared_frames
            && self.frames < declared
        {
            return Err(self.broken(format!(
                "the file declares {declared} frames: it is cut short or damaged ({})",
                self.last_complaint()
            )));
        }
        if self.frames == 0 {
            return Err(SourceError::NotAVideo {
                path: self.path.display().to_string(),
                why: "it decodes to no frames".into(),
            });
        }
        Ok(None)
    }
}

/// The presentation time of a frame from one of `showinfo`'s lines.
fn frame_time_s(line: &str) -> Option<f64> {
    if !line.contains("Parsed_showinfo") || !line.contains(" n:") {
        return None;
    }
    let rest = &line[line.find("pts_time:")? + "pts_time:".len()..];
    rest.split_whitespace().next()?.parse().ok()
}

fn last_line(text: &str) -> String {
    text.lines().last().unwrap_or(text).to_string()
}

impl FrameSource for VideoFile {
    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
        if self.ended {
            return Ok(None);
        }
        let mut pixels = vec![0u8; self.width * self.height];
        let mut filled = 0;
        while filled < pixels.len() {
            match self.stdout.read(&mut pixels[filled..]) {
                Ok(0) => break,
                Ok(n) => filled += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    return Err(SourceError::Io {
                        path: self.path.display().to_string(),
                        source: e,
                    });
                }
            }
        }
        if filled == 0 {
            return self.finish();
        }
        if filled < pixels.len() {
            self.ended = true;
            let _ = self.child.kill();
            return Err(self.broken(format!(
                "the last frame came {filled} of {} bytes",
                pixels.len()
            )));
        }
        // Each frame's time follows (or precedes) it on stderr; a decoder that gives a frame
        // gives its time.
        let time_s = match self.times.recv_timeout(std::time::Duration::from_secs(10)) {
            Ok(t) => t,
            Err(_) => {
                self.ended = true;
                let _ = self.child.kill();
                return Err(self.broken("ffmpeg gave a frame without its time".into()));
            }
        };
        let index = self.frames;
        self.frames += 1;
        Ok(Some(Frame {
            width: self.width,
            height: self.height,
            pixels,
            time_s,
            index,
        }))
    }

    fn size_px(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    fn describe(&self) -> String {
        format!(
            "video {} ({}x{})",
            self.path.display(),
            self.width,
            self.height
        )
    }
}

impl Drop for VideoFile {
    fn drop(&mut self) {
        if !self.ended {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_times_are_read_from_showinfo_lines() {
        let line = "[Parsed_showinfo_0 @ 0x55d0c8a0a5c0] n:  12 pts:  12288 pts_time:0.4     \
                    duration:   1024 duration_time:0.0333333 fmt:yuv420p";
        assert_eq!(frame_time_s(line), Some(0.4));
        assert_eq!(
            frame_time_s(
                "[Parsed_showinfo_0 @ 0x1] config in time_base: 1/30720, frame_rate: 30/1"
            ),
            None
        );
        assert_eq!(
            frame_time_s("frame=   10 fps=0.0 q=-0.0 size=N/A time=00:00:00.33"),
            None
        );
    }
}
