//! The camera in a live session (`robofish sim --camera`, `robofish tank --camera`): its own
//! thread opens the source, tracks every frame, logs the measured fish to the recording and
//! hands the interface the latest measurement. Nothing here is waited on by the control loop:
//! the interface offers the thread the predicted fish (a slot it overwrites), and takes what
//! the thread sends when it comes (a queue that drops when full).
//!
//! A source that fails (a camera unplugged, ffmpeg killed) is "camera LOST": said once, then
//! the source is opened again every second until it comes back. A video or a folder that ends
//! is said to have ended, and is not played again.

use crate::config::FishMarkers;
use crate::model::Fish;
use crate::model::kinematics::Chain;
use crate::recording::records::{MeasuredPoseRecord, MeasuredRecord};
use crate::recording::{EventLevel, Record, RecorderHandle};
use crate::vision::anchor::{Anchor, HeadPose};
use crate::vision::dry_run::{DryRunFloor, DryRunTank};
use crate::vision::encode::{EncodedFrame, H264Encoder};
use crate::vision::floor::FloorMap;
use crate::vision::frame::Frame;
use crate::vision::pose::Measurement;
use crate::vision::source::{
    CameraSpec, FrameSource, SourceError, SyntheticSource, TruthSample, open_file_source,
};
use crate::vision::speed::SpeedOverFrames;
use crate::vision::synthetic::SyntheticCamera;
use crate::vision::tracker::Tracker;
use nalgebra::Vector2;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long a failed source waits before it is opened again.
pub const REOPEN_EVERY: Duration = Duration::from_secs(1);
/// After the fish was lost this long, the prediction is placed on the fish again when it is
/// found: a long gap (the fish out of view, the camera gone) leaves nothing to compare across.
pub const REANCHOR_AFTER_LOST_S: f64 = 1.0;
/// The synthetic camera's frame rate.
pub const SYNTHETIC_FPS: f64 = 30.0;
/// Measurements the interface has not taken yet, at most (the oldest are then dropped).
const QUEUE: usize = 64;

/// The predicted fish at the control loop's last tick: written by the control loop's thread as
/// it hands the tick on ([`FeedingTheCamera`]), read by the camera thread (to place the
/// prediction on the tank's floor, and for the synthetic camera, to film it). It is written
/// there, not by the interface, so that an interface thread held up on a busy machine never
/// leaves the camera filming, and stamping, a fish of half a second ago.
#[derive(Clone, Default)]
pub struct PredictedSlot {
    inner: Arc<Mutex<Option<PredictedFish>>>,
}

/// One tick's predicted fish.
#[derive(Clone, Copy, Debug)]
pub struct PredictedFish {
    pub tick: u64,
    /// On the session's clock (s).
    pub time_s: f64,
    /// When the control loop handed it on.
    pub received: Instant,
    pub chain: Chain,
}

impl PredictedSlot {
    pub fn set(&self, fish: PredictedFish) {
        if let Ok(mut slot) = self.inner.lock() {
            *slot = Some(fish);
        }
    }

    pub fn get(&self) -> Option<PredictedFish> {
        self.inner.lock().ok().and_then(|slot| *slot)
    }
}

impl PredictedFish {
    /// Its head link on its own world's plane.
    pub fn head(&self) -> HeadPose {
        HeadPose {
            centre_m: self.chain.head_m + self.chain.links[0].centre_m,
            heading_rad: self.chain.links[0].angle_rad,
        }
    }
}

/// A snapshot sink that first puts the tick's predicted fish in the camera's slot (where the
/// session has a camera), then hands the snapshot on.
pub struct FeedingTheCamera<S> {
    pub sink: S,
    pub slot: Option<PredictedSlot>,
}

impl<S: crate::live::control_loop::SnapshotSink> crate::live::control_loop::SnapshotSink
    for FeedingTheCamera<S>
{
    fn offer(&mut self, snapshot: crate::live::Snapshot) {
        if let (Some(slot), Some(p)) = (&self.slot, &snapshot.telemetry.physics) {
            slot.set(PredictedFish {
                tick: snapshot.tick,
                time_s: snapshot.time_s,
                received: Instant::now(),
                chain: p.chain,
            });
        }
        self.sink.offer(snapshot);
    }
}

/// Where the frames come from.
pub enum LiveSource {
    /// The dry run's synthetic camera filming the predicted fish (taken when it is opened),
    /// on its floor.
    Synthetic(Option<Box<SyntheticCamera>>, DryRunFloor),
    /// A video, a folder, a camera device.
    Spec(CameraSpec),
}

/// Everything the camera thread needs.
pub struct CameraSetup {
    pub source: LiveSource,
    /// What it is, for the interface and the event log.
    pub describe: String,
    pub floor: FloorMap,
    pub markers: FishMarkers,
    pub marker_height_m: f64,
    pub fish: Fish,
    /// The frames encoded into the recording at this bit rate (Mbit/s), or not at all.
    pub video_mbit_s: Option<f64>,
}

impl CameraSetup {
    /// The dry run's synthetic camera over its own tank.
    pub fn synthetic(tank: DryRunTank, fish: Fish) -> Self {
        let describe = format!(
            "synthetic camera ({}x{}, dry-run tank {:.2} x {:.2} m, {})",
            tank.camera.width,
            tank.camera.height,
            tank.tank.floor_m.0,
            tank.tank.floor_m.1,
            if tank.place.walled {
                "walled"
            } else {
                "wrapping around"
            }
        );
        Self {
            describe,
            floor: tank.floor,
            markers: tank.markers,
            marker_height_m: tank.tank.marker_height_m,
            fish,
            source: LiveSource::Synthetic(Some(Box::new(tank.camera)), tank.place),
            video_mbit_s: Some(crate::vision::encode::DEFAULT_MBIT_S),
        }
    }
}

/// What the camera thread tells the interface.
#[derive(Clone, Debug)]
pub enum CameraEvent {
    /// The source is open (again).
    Opened { describe: String },
    /// One frame tracked.
    Frame(Box<CameraFrame>),
    /// The source failed: no frames until it is opened again.
    Lost { why: String },
    /// A video or a folder came to its end.
    Ended { why: String },
}

/// One tracked frame, as the interface shows it.
#[derive(Clone, Debug)]
pub struct CameraFrame {
    pub measurement: Measurement,
    pub speed_m_s: Option<f64>,
    /// Frames tracked over the last second.
    pub frames_per_s: f64,
    /// How the prediction is placed on the floor, once the fish was found.
    pub anchor: Option<Anchor>,
    /// From the frame in hand to its pose, s.
    pub latency_s: f64,
}

/// What the camera did over the session.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CameraSummary {
    pub frames: u64,
    pub found: u64,
    /// Times the source failed.
    pub lost: u64,
    /// Frame-to-pose latency, median and worst (s).
    pub latency_p50_s: f64,
    pub latency_max_s: f64,
    /// Frames in the recording's video, and left out of it (the encoder behind).
    pub video_frames: u64,
    pub video_skipped: u64,
    pub video_bytes: u64,
    /// From the first to the last frame in the video, s.
    pub video_span_s: f64,
}

/// The running camera thread.
pub struct CameraHandle {
    stop: Arc<AtomicBool>,
    done: std::sync::mpsc::Receiver<CameraSummary>,
    pub events: tokio::sync::mpsc::Receiver<CameraEvent>,
}

impl CameraHandle {
    /// Stops the thread and says what it did; a thread held in a source's read for more than
    /// two seconds is left to end on its own (the process ends after it).
    pub fn stop(self) -> Option<CameraSummary> {
        self.stop.store(true, Ordering::Relaxed);
        self.done.recv_timeout(Duration::from_secs(2)).ok()
    }
}

/// Starts the camera thread.
pub fn spawn(
    setup: CameraSetup,
    slot: PredictedSlot,
    recorder: RecorderHandle,
) -> std::io::Result<CameraHandle> {
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, events) = tokio::sync::mpsc::channel(QUEUE);
    let (done_tx, done) = std::sync::mpsc::channel();
    let flag = stop.clone();
    std::thread::Builder::new()
        .name("camera".into())
        .spawn(move || {
            let mut camera = CameraThread::new(setup, slot, recorder, tx, flag);
            let _ = done_tx.send(camera.run());
        })?;
    Ok(CameraHandle { stop, done, events })
}

/// The camera thread's state.
struct CameraThread {
    source: LiveSource,
    tracker: Tracker,
    slot: PredictedSlot,
    recorder: RecorderHandle,
    tx: tokio::sync::mpsc::Sender<CameraEvent>,
    stop: Arc<AtomicBool>,
    started: Instant,
    speed: SpeedOverFrames,
    anchor: Option<Anchor>,
    /// The session time the fish was last found.
    last_found_s: Option<f64>,
    /// When the last second's frames were tracked.
    recent: VecDeque<Instant>,
    latencies_s: Vec<f64>,
    summary: CameraSummary,
    video: Video,
    video_first_s: Option<f64>,
}

/// The recording's video of the camera.
enum Video {
    /// Not recorded.
    Off,
    /// To be started at the first frame, at this bit rate.
    Due { mbit_s: f64 },
    /// Being encoded, frames of this size.
    On {
        encoder: H264Encoder<(u64, f64)>,
        size_px: (usize, usize),
    },
}

/// How one opening of the source ended.
enum Closed {
    Stopped,
    Ended(String),
    Failed(String),
}

impl CameraThread {
    fn new(
        setup: CameraSetup,
        slot: PredictedSlot,
        recorder: RecorderHandle,
        tx: tokio::sync::mpsc::Sender<CameraEvent>,
        stop: Arc<AtomicBool>,
    ) -> Self {
        Self {
            tracker: Tracker::new(
                setup.floor,
                setup.markers,
                setup.marker_height_m,
                setup.fish,
            ),
            source: setup.source,
            slot,
            recorder,
            tx,
            stop,
            started: Instant::now(),
            speed: SpeedOverFrames::default(),
            anchor: None,
            last_found_s: None,
            recent: VecDeque::new(),
            latencies_s: vec![],
            summary: CameraSummary::default(),
            video: match setup.video_mbit_s {
                Some(mbit_s) if mbit_s > 0.0 => Video::Due { mbit_s },
                _ => Video::Off,
            },
            video_first_s: None,
        }
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// The session's clock now: the last tick's time and how long ago it came.
    fn now_s(&self) -> f64 {
        match self.slot.get() {
            Some(p) => p.time_s + p.received.elapsed().as_secs_f64(),
            None => self.started.elapsed().as_secs_f64(),
        }
    }

    fn tick(&self) -> u64 {
        self.slot.get().map_or(0, |p| p.tick)
    }

    fn run(&mut self) -> CameraSummary {
        let mut lost_said = false;
        while !self.stopped() {
            let source = match self.open() {
                Ok(s) => s,
                Err(e) => {
                    if !lost_said {
                        self.say_lost(e.to_string());
                        lost_said = true;
                    }
                    self.sleep(REOPEN_EVERY);
                    continue;
                }
            };
            lost_said = false;
            let describe = source.describe();
            self.tell(
                EventLevel::Info,
                format!("camera: {describe}"),
                CameraEvent::Opened { describe },
            );
            match self.follow(source) {
                Closed::Stopped => break,
                Closed::Ended(why) => {
                    self.tell(
                        EventLevel::Warn,
                        format!("camera ended: {why}"),
                        CameraEvent::Ended { why },
                    );
                    while !self.stopped() {
                        self.sleep(Duration::from_millis(100));
                    }
                }
                Closed::Failed(why) => {
                    self.say_lost(why);
                    lost_said = true;
                    self.sleep(REOPEN_EVERY);
                }
            }
        }
        if let Video::On { encoder, .. } = std::mem::replace(&mut self.video, Video::Off) {
            self.summary.video_skipped += encoder.skipped;
            let last = encoder.finish();
            self.record_video(last);
        }
        self.summary.latency_p50_s = median(&mut self.latencies_s);
        self.summary
    }

    /// The frame into the recording's video (the encoder started at the first), and what the
    /// encoder has finished into the recording.
    fn encode(&mut self, frame: Frame, tick: u64) -> bool {
        let size = (frame.width, frame.height);
        if let Video::Due { mbit_s } = self.video {
            self.video = match H264Encoder::start(size.0, size.1, SYNTHETIC_FPS, mbit_s) {
                Ok(encoder) => {
                    self.recorder.log(Record::VideoStreamStart {
                        width_px: size.0 as u32,
                        height_px: size.1 as u32,
                    });
                    Video::On {
                        encoder,
                        size_px: size,
                    }
                }
                Err(e) => {
                    self.tell_recording(
                        EventLevel::Warn,
                        format!("the camera's video is not recorded: {e}"),
                    );
                    Video::Off
                }
            };
        }
        let Video::On { encoder, size_px } = &mut self.video else {
            return false;
        };
        if *size_px != size {
            // A source opened again at another size: one stream has one size.
            self.summary.video_skipped += 1;
            return false;
        }
        encoder.push(frame.pixels, (tick, frame.time_s));
        let done = encoder.take();
        self.record_video(done);
        true
    }

    fn record_video(&mut self, frames: Vec<EncodedFrame<(u64, f64)>>) {
        for f in frames {
            self.summary.video_frames += 1;
            self.summary.video_bytes += f.bytes.len() as u64;
            let first = *self.video_first_s.get_or_insert(f.stamp.1);
            self.summary.video_span_s = f.stamp.1 - first;
            self.recorder.log(Record::VideoSample {
                tick: f.stamp.0,
                time_s: f.stamp.1,
                bytes: f.bytes,
                keyframe: f.keyframe,
            });
        }
    }

    fn say_lost(&mut self, why: String) {
        self.summary.lost += 1;
        self.tell(
            EventLevel::Warn,
            format!("camera LOST: {why}; opened again when it comes back"),
            CameraEvent::Lost { why },
        );
    }

    /// Says `text` in the recording and sends `event` to the interface.
    fn tell(&self, level: EventLevel, text: String, event: CameraEvent) {
        self.tell_recording(level, text);
        let _ = self.tx.try_send(event);
    }

    fn tell_recording(&self, level: EventLevel, text: String) {
        self.recorder.log(Record::Event {
            tick: self.tick(),
            time_s: self.now_s(),
            level,
            text,
        });
    }

    /// Sleeps `d`, waking early to stop.
    fn sleep(&self, d: Duration) {
        let until = Instant::now() + d;
        while !self.stopped() {
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return;
            }
            std::thread::sleep(left.min(Duration::from_millis(50)));
        }
    }

    fn open(&mut self) -> Result<Box<dyn FrameSource>, SourceError> {
        match &mut self.source {
            LiveSource::Spec(spec) => open_file_source(spec),
            LiveSource::Synthetic(camera, place) => {
                let camera = camera.take().ok_or_else(|| {
                    SourceError::Synthetic("the synthetic camera was opened once already".into())
                })?;
                Ok(Box::new(SyntheticSource::live(
                    *camera,
                    synthetic_feed(self.slot.clone(), self.stop.clone(), SYNTHETIC_FPS, *place),
                )))
            }
        }
    }

    /// Tracks the source's frames until it ends, fails, or the session stops. A file's frames
    /// are taken at their own pace (a video plays in real time, as a camera would give it).
    fn follow(&mut self, mut source: Box<dyn FrameSource>) -> Closed {
        let paced = matches!(self.source, LiveSource::Spec(_));
        let opened = Instant::now();
        let mut first_pts_s = None;
        loop {
            if self.stopped() {
                return Closed::Stopped;
            }
            let mut frame = match source.next_frame() {
                Ok(Some(f)) => f,
                Ok(None) if self.stopped() => return Closed::Stopped,
                Ok(None) => {
                    return Closed::Ended(format!(
                        "{}: no more frames after {}",
                        source.describe(),
                        self.summary.frames
                    ));
                }
                Err(e) => return Closed::Failed(e.to_string()),
            };
            if paced {
                let first = *first_pts_s.get_or_insert(frame.time_s);
                self.sleep(
                    (opened + Duration::from_secs_f64((frame.time_s - first).max(0.0)))
                        .saturating_duration_since(Instant::now()),
                );
                frame.time_s = self.now_s();
            }
            self.track(frame);
        }
    }

    /// One frame: the pose, its speed, the prediction placed beside it; recorded (with the
    /// frame itself in the video) and sent.
    fn track(&mut self, frame: Frame) {
        let in_hand = Instant::now();
        let m = self.tracker.track(&frame);
        let latency_s = in_hand.elapsed().as_secs_f64();
        self.latencies_s.push(latency_s);
        self.summary.latency_max_s = self.summary.latency_max_s.max(latency_s);
        if self.latencies_s.len() > 100_000 {
            self.latencies_s.drain(..50_000);
        }
        self.summary.frames += 1;
        let now = Instant::now();
        self.recent.push_back(now);
        while self
            .recent
            .front()
            .is_some_and(|t| now.duration_since(*t) > Duration::from_secs(1))
        {
            self.recent.pop_front();
        }
        let predicted = self.slot.get();
        if let Some(pose) = m.pose() {
            self.summary.found += 1;
            let long_gap = self
                .last_found_s
                .is_none_or(|t| frame.time_s - t >= REANCHOR_AFTER_LOST_S);
            if let (true, Some(p)) = (long_gap || self.anchor.is_none(), predicted) {
                self.anchor = Some(Anchor::aligning(
                    p.head(),
                    HeadPose {
                        centre_m: Vector2::from(pose.head_m),
                        heading_rad: pose.heading_rad,
                    },
                ));
            }
            self.last_found_s = Some(frame.time_s);
        }
        let speed_m_s = self.speed.push(frame.time_s, m.pose().map(|p| p.head_m));
        let predicted_head_m = match (self.anchor, predicted) {
            (Some(a), Some(p)) => {
                let h = a.to_floor(p.head().centre_m);
                Some([h.x, h.y])
            }
            _ => None,
        };
        let tick = predicted.map_or(0, |p| p.tick);
        let (index, time_s) = (frame.index, frame.time_s);
        let in_video_stream = self.encode(frame, tick);
        self.recorder.log(Record::Measured(Box::new(MeasuredRecord {
            frame: index,
            tick,
            time_s,
            video_time_s: None,
            pose: pose_record(&m),
            markers_px: self.tracker.last_markers_px(),
            speed_m_s,
            predicted_head_m,
            in_video_stream,
        })));
        let _ = self.tx.try_send(CameraEvent::Frame(Box::new(CameraFrame {
            measurement: m,
            speed_m_s,
            frames_per_s: self.recent.len() as f64,
            anchor: self.anchor,
            latency_s,
        })));
    }
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The synthetic camera's feed: the predicted fish at each frame's time, `fps` a second (a
/// frame that took longer than its period is followed at once, never by a burst to catch up).
fn synthetic_feed(
    slot: PredictedSlot,
    stop: Arc<AtomicBool>,
    fps: f64,
    place: DryRunFloor,
) -> crate::vision::source::TruthFeed {
    let period = Duration::from_secs_f64(1.0 / fps);
    let mut next_due = Instant::now();
    Box::new(move |_| {
        let now = Instant::now();
        if next_due > now {
            std::thread::sleep(next_due - now);
        } else if now - next_due > period {
            next_due = now;
        }
        next_due += period;
        loop {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            if let Some(p) = slot.get() {
                return Some(TruthSample {
                    time_s: p.time_s,
                    truth: place.truth(&p.chain),
                    disturbance: None,
                });
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    })
}

/// A frame's measurement as the recording holds it: the pose, or why the frame was lost.
pub fn pose_record(m: &Measurement) -> Result<MeasuredPoseRecord, String> {
    match m {
        Measurement::Found(p) => Ok(MeasuredPoseRecord {
            head_m: p.head_m,
            heading_rad: p.heading_rad,
            tail_m: p.tail_m,
            bend_rad: p.bend_rad,
        }),
        Measurement::Lost { why, .. } => Err(format!("{why:?}")),
    }
}
