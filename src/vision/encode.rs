//! The camera's frames encoded to H.264 by the system's FFmpeg, for a live session's recording
//! (Rerun's `VideoStream`, docs/recording.md): grey frames in on FFmpeg's standard input, an
//! Annex B stream out of its standard output, cut into one access unit a frame at the access
//! unit delimiters x264 is asked to write. No B-frames, so the units come out in the order the
//! frames went in; the encoder never holds the camera thread up (a frame it has no room for is
//! left out of the video, and counted).

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};

/// The bit rate by default: 2 Mbit/s is 0.9 GB an hour, whatever the frame size.
pub const DEFAULT_MBIT_S: f64 = 2.0;
/// A keyframe at least this often (frames): where the viewer can start decoding.
pub const KEYFRAME_EVERY: u32 = 30;
/// Frames waiting for the encoder, at most.
const QUEUE_FRAMES: usize = 4;

/// One frame's access unit.
#[derive(Clone, Debug, PartialEq)]
pub struct EncodedFrame<T> {
    /// What the caller gave with the frame (its time).
    pub stamp: T,
    /// The Annex B bytes.
    pub bytes: Vec<u8>,
    /// An IDR frame: decoding can start here.
    pub keyframe: bool,
}

/// Why there is no encoder.
#[derive(Debug, thiserror::Error)]
pub enum EncoderError {
    #[error(
        "`ffmpeg` was not found: recording the camera's video needs FFmpeg (Debian and Ubuntu: \
         `apt-get install ffmpeg`)"
    )]
    FfmpegMissing,
    #[error("ffmpeg could not be started: {0}")]
    Spawn(std::io::Error),
}

/// An FFmpeg child encoding frames of one size.
pub struct H264Encoder<T> {
    frames: Option<SyncSender<Vec<u8>>>,
    units: Receiver<(Vec<u8>, bool)>,
    /// The stamps of the frames sent, in order, waiting for their access units.
    pending: VecDeque<T>,
    child: Child,
    /// Frames left out because the encoder was behind.
    pub skipped: u64,
}

impl<T> H264Encoder<T> {
    /// An encoder of `width` x `height` grey frames at about `fps`, `mbit_s` a second.
    pub fn start(width: usize, height: usize, fps: f64, mbit_s: f64) -> Result<Self, EncoderError> {
        let rate = format!("{:.0}k", mbit_s * 1000.0);
        let buffer = format!("{:.0}k", mbit_s * 2000.0);
        let mut child = Command::new("ffmpeg")
            .args(["-hide_banner", "-loglevel", "error", "-nostdin"])
            .args(["-f", "rawvideo", "-pix_fmt", "gray"])
            .args(["-s", &format!("{width}x{height}")])
            .args(["-r", &format!("{fps}")])
            .args(["-i", "pipe:0"])
            .args([
                "-c:v",
                "libx264",
                "-preset",
                "ultrafast",
                "-tune",
                "zerolatency",
            ])
            .args([
                "-threads",
                "1",
                "-bf",
                "0",
                "-g",
                &KEYFRAME_EVERY.to_string(),
            ])
            .args(["-x264-params", "aud=1:repeat-headers=1"])
            .args(["-b:v", &rate, "-maxrate", &rate, "-bufsize", &buffer])
            .args(["-pix_fmt", "yuv420p", "-f", "h264", "pipe:1"])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::NotFound => EncoderError::FfmpegMissing,
                _ => EncoderError::Spawn(e),
            })?;
        let mut stdin = child.stdin.take().expect("piped");
        let mut stdout = child.stdout.take().expect("piped");
        let (frames, to_encode) = std::sync::mpsc::sync_channel::<Vec<u8>>(QUEUE_FRAMES);
        std::thread::Builder::new()
            .name("video-in".into())
            .spawn(move || {
                for frame in to_encode {
                    if stdin.write_all(&frame).is_err() {
                        return;
                    }
                }
            })
            .map_err(EncoderError::Spawn)?;
        let (units_tx, units) = std::sync::mpsc::channel();
        std::thread::Builder::new()
            .name("video-out".into())
            .spawn(move || {
                let mut splitter = AccessUnits::default();
                let mut buf = vec![0u8; 1 << 16];
                loop {
                    match stdout.read(&mut buf) {
                        Ok(0) | Err(_) => break,
                        Ok(n) => {
                            for unit in splitter.push(&buf[..n]) {
                                if units_tx.send(unit).is_err() {
                                    return;
                                }
                            }
                        }
                    }
                }
                if let Some(unit) = splitter.finish() {
                    let _ = units_tx.send(unit);
                }
            })
            .map_err(EncoderError::Spawn)?;
        Ok(Self {
            frames: Some(frames),
            units,
            pending: VecDeque::new(),
            child,
            skipped: 0,
        })
    }

    /// Offers a frame; left out (and counted) when the encoder is behind or gone.
    pub fn push(&mut self, pixels: Vec<u8>, stamp: T) {
        let Some(frames) = &self.frames else {
            self.skipped += 1;
            return;
        };
        match frames.try_send(pixels) {
            Ok(()) => self.pending.push_back(stamp),
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => self.skipped += 1,
        }
    }

    /// The frames encoded since the last call, each with its stamp.
    pub fn take(&mut self) -> Vec<EncodedFrame<T>> {
        let mut out = vec![];
        while let Ok((bytes, keyframe)) = self.units.try_recv() {
            let Some(stamp) = self.pending.pop_front() else {
                break;
            };
            out.push(EncodedFrame {
                stamp,
                bytes,
                keyframe,
            });
        }
        out
    }

    /// Ends the stream and returns its last frames (waiting for FFmpeg to flush them).
    pub fn finish(mut self) -> Vec<EncodedFrame<T>> {
        self.frames = None;
        let mut out = vec![];
        while let Some(stamp) = self.pending.pop_front() {
            match self.units.recv_timeout(std::time::Duration::from_secs(5)) {
                Ok((bytes, keyframe)) => out.push(EncodedFrame {
                    stamp,
                    bytes,
                    keyframe,
                }),
                Err(_) => break,
            }
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        out
    }
}

impl<T> Drop for H264Encoder<T> {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// NAL unit types of H.264 that matter here.
const NAL_IDR: u8 = 5;
const NAL_AUD: u8 = 9;

/// Cuts an Annex B byte stream into access units at its access unit delimiters.
#[derive(Default)]
pub struct AccessUnits {
    buf: Vec<u8>,
    /// Where in `buf` the unit being gathered starts (its delimiter's start code), once one
    /// has been seen.
    unit_start: Option<usize>,
    /// How far `buf` has been searched for start codes.
    searched: usize,
}

impl AccessUnits {
    /// More of the stream; the units it completes, each with whether it holds an IDR slice.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<(Vec<u8>, bool)> {
        self.buf.extend_from_slice(bytes);
        let mut out = vec![];
        let mut i = self.searched;
        while i + 3 < self.buf.len() {
            if self.buf[i] == 0 && self.buf[i + 1] == 0 && self.buf[i + 2] == 1 {
                let nal = self.buf[i + 3] & 0x1F;
                // A four-byte start code begins one byte before.
                let code = if i > 0 && self.buf[i - 1] == 0 {
                    i - 1
                } else {
                    i
                };
                if nal == NAL_AUD {
                    if let Some(start) = self.unit_start
                        && code > start
                    {
                        let unit = self.buf[start..code].to_vec();
                        let key = has_idr(&unit);
                        out.push((unit, key));
                    }
                    self.unit_start = Some(code);
                }
                i += 3;
            } else {
                i += 1;
            }
        }
        self.searched = i;
        // Drop what is already handed on.
        if let Some(start) = self.unit_start
            && start > 0
        {
            self.buf.drain(..start);
            self.searched -= start;
            self.unit_start = Some(0);
        }
        out
    }

    /// The last unit, at the stream's end.
    pub fn finish(self) -> Option<(Vec<u8>, bool)> {
        let start = self.unit_start?;
        let unit = self.buf[start..].to_vec();
        (unit.len() > 5).then(|| {
            let key = has_idr(&unit);
            (unit, key)
        })
    }
}

/// Whether an access unit holds an IDR slice.
fn has_idr(unit: &[u8]) -> bool {
    unit.windows(4)
        .any(|w| w[0] == 0 && w[1] == 0 && w[2] == 1 && w[3] & 0x1F == NAL_IDR)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nal(kind: u8, body: &[u8]) -> Vec<u8> {
        let mut v = vec![0, 0, 0, 1, kind];
        v.extend_from_slice(body);
        v
    }

    #[test]
    fn a_stream_is_cut_at_its_delimiters_however_it_arrives() {
        let aud = nal(0x09, &[0xF0]);
        let unit1 = [aud.clone(), nal(0x67, &[1, 2]), nal(0x65, &[3, 4, 5])].concat();
        let unit2 = [aud.clone(), nal(0x41, &[6, 7])].concat();
        let unit3 = [aud, nal(0x41, &[8])].concat();
        let stream = [unit1.clone(), unit2.clone(), unit3.clone()].concat();
        for piece in [1, 2, 3, 7, stream.len()] {
            let mut s = AccessUnits::default();
            let mut got = vec![];
            for chunk in stream.chunks(piece) {
                got.extend(s.push(chunk));
            }
            got.extend(s.finish());
            assert_eq!(
                got,
                vec![
                    (unit1.clone(), true),
                    (unit2.clone(), false),
                    (unit3.clone(), false)
                ],
                "in pieces of {piece}"
            );
        }
    }
}
