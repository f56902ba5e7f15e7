//! What the interface knows of the camera: whether it gives frames, the measured fish and its
//! path on the tank's floor, and how the prediction is placed beside it. Updated from the
//! camera thread's events; no I/O.

use crate::live::camera::{CameraEvent, CameraFrame};
use crate::model::Vec2;
use crate::vision::MeasuredPose;
use crate::vision::anchor::Anchor;
use crate::vision::pose::Measurement;
use std::collections::VecDeque;

/// Points of the measured path kept (decimated to one every [`PATH_STEP_M`]).
const PATH_POINTS: usize = 4000;
/// The measured path's spacing, m: a still fish adds nothing to it.
const PATH_STEP_M: f64 = 0.005;

/// The camera's state, for the status bar.
#[derive(Clone, Debug, PartialEq)]
pub enum CameraStatus {
    /// Being opened, no frame yet.
    Opening,
    /// Frames coming.
    Following,
    /// The source failed; it is opened again every second.
    Lost { why: String },
    /// A video or a folder came to its end.
    Ended { why: String },
}

#[derive(Clone, Debug)]
pub struct CameraState {
    /// What the camera is.
    pub source: String,
    pub status: CameraStatus,
    pub frames_per_s: f64,
    /// The last frame found the fish.
    pub found: bool,
    /// The last pose found.
    pub pose: Option<MeasuredPose>,
    pub speed_m_s: Option<f64>,
    pub anchor: Option<Anchor>,
    /// The measured head's path on the floor.
    pub path_m: VecDeque<Vec2>,
    pub latency_s: f64,
}

impl CameraState {
    pub fn new(source: String) -> Self {
        Self {
            source,
            status: CameraStatus::Opening,
            frames_per_s: 0.0,
            found: false,
            pose: None,
            speed_m_s: None,
            anchor: None,
            path_m: VecDeque::new(),
            latency_s: 0.0,
        }
    }

    /// Takes in one event; returns a line for the event log, if it is one to tell.
    pub fn on_event(&mut self, event: CameraEvent) -> Option<(bool, String)> {
        match event {
            CameraEvent::Opened { describe } => {
                let back = matches!(self.status, CameraStatus::Lost { .. });
                self.status = CameraStatus::Following;
                self.source = describe;
                Some((
                    false,
                    if back {
                        format!("camera back: {}", self.source)
                    } else {
                        format!("camera: {}", self.source)
                    },
                ))
            }
            CameraEvent::Frame(f) => {
                self.on_frame(*f);
                None
            }
            CameraEvent::Lost { why } => {
                let text = format!("camera LOST: {why}; opened again when it comes back");
                self.lose(CameraStatus::Lost { why });
                Some((true, text))
            }
            CameraEvent::Ended { why } => {
                let text = format!("camera ended: {why}");
                self.lose(CameraStatus::Ended { why });
                Some((true, text))
            }
        }
    }

    /// No frames: nothing measured is shown as if it were still true.
    fn lose(&mut self, status: CameraStatus) {
        self.status = status;
        self.found = false;
        self.frames_per_s = 0.0;
        self.speed_m_s = None;
    }

    fn on_frame(&mut self, f: CameraFrame) {
        self.status = CameraStatus::Following;
        self.frames_per_s = f.frames_per_s;
        self.anchor = f.anchor;
        self.latency_s = f.latency_s;
        self.speed_m_s = f.speed_m_s;
        match f.measurement {
            Measurement::Found(p) => {
                self.found = true;
                let head = Vec2::new(p.head_m[0], p.head_m[1]);
                if self
                    .path_m
                    .back()
                    .is_none_or(|last| (head - last).norm() >= PATH_STEP_M)
                {
                    self.path_m.push_back(head);
                    if self.path_m.len() > PATH_POINTS {
                        self.path_m.pop_front();
                    }
                }
                self.pose = Some(p);
            }
            Measurement::Lost { .. } => self.found = false,
        }
    }

    /// The pose to draw: the last found, while the fish is found.
    pub fn current_pose(&self) -> Option<&MeasuredPose> {
        self.pose.as_ref().filter(|_| self.found)
    }

    /// The source gives no frames.
    pub fn is_lost(&self) -> bool {
        matches!(
            self.status,
            CameraStatus::Lost { .. } | CameraStatus::Ended { .. }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::pose::{FloorTag, Lost};

    fn found(x: f64) -> CameraEvent {
        let tag = FloorTag {
            centre_m: [x, 0.5],
            angle_rad: 0.0,
            side_m: 0.04,
            decision_margin: 80.0,
        };
        CameraEvent::Frame(Box::new(CameraFrame {
            measurement: Measurement::Found(MeasuredPose {
                time_s: x,
                head_m: [x, 0.5],
                heading_rad: 0.0,
                tail_m: None,
                tail_heading_rad: None,
                bend_rad: None,
                head_tag: tag,
                tail_tag: None,
            }),
            speed_m_s: Some(0.4),
            frames_per_s: 30.0,
            anchor: None,
            latency_s: 0.01,
        }))
    }

    #[test]
    fn a_lost_camera_shows_no_fish_and_says_so_once_then_comes_back() {
        let mut c = CameraState::new("video".into());
        assert_eq!(c.status, CameraStatus::Opening);
        assert!(c.on_event(found(0.1)).is_none());
        assert!(c.current_pose().is_some());
        let (warning, text) = c
            .on_event(CameraEvent::Lost {
                why: "ffmpeg was killed".into(),
            })
            .unwrap();
        assert!(
            warning && text.contains("camera LOST: ffmpeg was killed"),
            "{text}"
        );
        assert!(c.is_lost());
        assert!(c.current_pose().is_none(), "a lost camera shows no pose");
        assert_eq!(c.speed_m_s, None);
        let (_, text) = c
            .on_event(CameraEvent::Opened {
                describe: "video again".into(),
            })
            .unwrap();
        assert!(text.starts_with("camera back"), "{text}");
        assert!(!c.is_lost());
    }

    #[test]
    fn a_frame_without_the_fish_hides_it_and_the_path_only_grows_as_it_moves() {
        let mut c = CameraState::new("synthetic".into());
        c.on_event(found(0.1));
        c.on_event(found(0.1001));
        c.on_event(found(0.2));
        assert_eq!(c.path_m.len(), 2, "a step under 5 mm adds no point");
        c.on_event(CameraEvent::Frame(Box::new(CameraFrame {
            measurement: Measurement::Lost {
                time_s: 1.0,
                why: Lost::NoHeadTag,
            },
            speed_m_s: None,
            frames_per_s: 29.0,
            anchor: None,
            latency_s: 0.01,
        })));
        assert!(c.current_pose().is_none());
        assert_eq!(c.status, CameraStatus::Following);
    }
}
