//! The synthetic camera as a frame source: each frame rendered from the fish's true pose at
//! that frame's time, which a feed gives (a simulated run filmed afterwards, or the live
//! simulator's latest state).

use super::{FrameSource, SourceError};
use crate::vision::frame::Frame;
use crate::vision::synthetic::{Disturbance, FishTruth, SyntheticCamera};

/// The fish at one frame, and what spoils the frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruthSample {
    pub time_s: f64,
    pub truth: FishTruth,
    pub disturbance: Option<Disturbance>,
}

/// Gives the truth for frame `index`, or `None` when there is no more.
pub type TruthFeed = Box<dyn FnMut(u64) -> Option<TruthSample> + Send>;

/// Frames rendered from a feed of true poses.
pub struct SyntheticSource {
    camera: SyntheticCamera,
    feed: TruthFeed,
    next: u64,
    /// Frames drawn for a live dry run ([`SyntheticCamera::render_live`]), not for a test of
    /// accuracy.
    live: bool,
}

impl SyntheticSource {
    /// The camera filming what `feed` gives.
    pub fn new(camera: SyntheticCamera, feed: TruthFeed) -> Self {
        Self {
            camera,
            feed,
            next: 0,
            live: false,
        }
    }

    /// The camera filming what `feed` gives, its frames drawn fast enough for a live dry run
    /// (the floor's noise drawn once; the fish's box each frame; no JPEG).
    pub fn live(camera: SyntheticCamera, feed: TruthFeed) -> Self {
        Self {
            live: true,
            ..Self::new(camera, feed)
        }
    }

    /// The frames of a list of samples, in order.
    pub fn of_samples(camera: SyntheticCamera, samples: Vec<TruthSample>) -> Self {
        Self::new(
            camera,
            Box::new(move |i| {
                usize::try_from(i)
                    .ok()
                    .and_then(|i| samples.get(i).copied())
            }),
        )
    }
}

impl FrameSource for SyntheticSource {
    fn next_frame(&mut self) -> Result<Option<Frame>, SourceError> {
        let Some(s) = (self.feed)(self.next) else {
            return Ok(None);
        };
        let frame = if self.live {
            self.camera.render_live(&s.truth, s.time_s, self.next)
        } else {
            self.camera
                .render(&s.truth, s.disturbance, s.time_s, self.next)
        };
        self.next += 1;
        Ok(Some(frame))
    }

    fn size_px(&self) -> (usize, usize) {
        (self.camera.width, self.camera.height)
    }

    fn describe(&self) -> String {
        format!(
            "synthetic camera ({}x{})",
            self.camera.width, self.camera.height
        )
    }
}
