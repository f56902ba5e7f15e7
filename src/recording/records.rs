//! What the rest of the program hands the recording thread: plain data, no Rerun types.

use crate::model::Vec2;
use crate::sim::live_metrics::LiveValues;
use crate::sim::{StepSample, SwimReport, SwimSettings};

/// Written once at the start of a recording.
#[derive(Clone, Debug)]
pub struct StaticInfo {
    pub version: String,
    /// `sim` or `tank`.
    pub backend: String,
    pub command_line: String,
    /// The fish file as read, verbatim (it holds the servo calibration too).
    pub fish_file_text: String,
    pub fish_file_path: String,
    pub body_length_m: f64,
    pub link_lengths_m: [f64; 3],
    pub joint_limit_rad: f64,
    /// Control ticks per second (the rate of the per-tick entities).
    pub tick_rate_hz: f64,
    /// The tank's floor (m), for a recording of the camera: the top view's extent.
    pub floor_m: Option<(f64, f64)>,
    /// A live session's camera video is in the recording (a `VideoStream`).
    pub camera_video: bool,
}

/// The state of one control tick.
#[derive(Clone, Debug)]
pub struct TickRecord {
    pub tick: u64,
    /// Since the start of the run (simulated time in simulation).
    pub time_s: f64,
    /// Wall-clock time, for runs in real time.
    pub unix_time_s: Option<f64>,
    /// What the operator (or profile) asked for.
    pub target: SwimSettings,
    /// What was applied this tick (ramped; amplitude zero unless armed).
    pub applied: SwimSettings,
    /// 0 disarmed, 1 armed, 2 e-stopped.
    pub safety_code: u8,
    pub joint_command_rad: [f64; 2],
    pub joint_rad: [f64; 2],
    /// Servo pulses driven (commanded at the tank, mapped through the calibration in simulation).
    pub pulse_us: [f64; 2],
    /// What only the simulator knows: the fish's pose and loads.
    pub physics: Option<PhysicsRecord>,
    /// The serial link's health, at the tank.
    pub link: Option<crate::tank::link::LinkHealth>,
}

/// The simulated fish's state at a tick.
#[derive(Clone, Debug)]
pub struct PhysicsRecord {
    /// A model's prediction beside the robot (at the tank), recorded under `predicted/`.
    pub predicted: bool,
    pub phase_rad: f64,
    pub joint_rate_rad_s: [f64; 2],
    pub joint_torque_n_m: [f64; 2],
    pub head_m: Vec2,
    pub heading_rad: f64,
    pub head_velocity_m_s: Vec2,
    pub centre_of_mass_m: Vec2,
    pub tail_tip_m: Vec2,
    /// Nose, joint 1, joint 2, tail tip, in the world frame.
    pub outline_m: [Vec2; 4],
    /// Joint 1 and the head's forward and left unit vectors, to draw the target wave.
    pub joint1_m: Vec2,
    pub head_forward: Vec2,
    pub head_left: Vec2,
}

impl TickRecord {
    /// The recorded state of one step of a headless run (`sim --headless`): no controller, so
    /// the fish is armed throughout and the steering is the bias command of the step.
    pub fn from_headless_step(
        tick: u64,
        s: &StepSample,
        settings: &SwimSettings,
        calibration: &[crate::config::ServoCalibration; 2],
    ) -> Self {
        let mut params = *settings;
        params.steering_rad = s.bias_command_rad;
        Self {
            tick,
            time_s: s.time_s,
            unix_time_s: None,
            target: params,
            applied: params,
            safety_code: SAFETY_ARMED,
            joint_command_rad: s.joint_command_rad,
            joint_rad: s.joint_rad,
            pulse_us: [0, 1].map(|j| calibration[j].pulse_us(s.joint_command_rad[j])),
            physics: Some(PhysicsRecord::from_sample(s)),
            link: None,
        }
    }
}

/// `state/safety` in a recording: 0 disarmed, 1 armed, 2 e-stopped.
pub const SAFETY_DISARMED: u8 = 0;
pub const SAFETY_ARMED: u8 = 1;
pub const SAFETY_ESTOPPED: u8 = 2;

impl PhysicsRecord {
    pub fn from_sample(s: &StepSample) -> Self {
        Self {
            predicted: false,
            phase_rad: s.phase_rad,
            joint_rate_rad_s: s.joint_rate_rad_s,
            joint_torque_n_m: s.joint_torque_n_m,
            head_m: s.chain.head_m,
            heading_rad: s.heading_rad,
            head_velocity_m_s: s.head_velocity_m_s,
            centre_of_mass_m: s.centre_of_mass_m,
            tail_tip_m: s.tail_tip_m,
            outline_m: s.chain.outline_world_m(),
            joint1_m: s.chain.head_m + s.chain.joints_m[0],
            head_forward: s.chain.links[0].forward,
            head_left: s.chain.links[0].left,
        }
    }
}

/// What the camera measured in one frame (docs/camera.md): plain numbers, in the tank's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredRecord {
    /// The frame's number in its source.
    pub frame: u64,
    /// The control tick it goes with (a live session's latest; the frame's number when the
    /// camera is tracked alone).
    pub tick: u64,
    /// On the recording's timeline (s).
    pub time_s: f64,
    /// The frame's own time in its video, when the video is in the recording.
    pub video_time_s: Option<f64>,
    /// The pose, or why the frame was lost.
    pub pose: Result<MeasuredPoseRecord, String>,
    /// The fish's markers' centres in the frame (pixels), to draw over the video.
    pub markers_px: Vec<[f64; 2]>,
    /// The head's speed over the last frames (m/s), once there are two found close together.
    pub speed_m_s: Option<f64>,
    /// The predicted (or in simulation, simulated) fish's head link on the tank's floor at
    /// this frame's time, placed by the anchor (`vision::anchor`), in a live session.
    pub predicted_head_m: Option<[f64; 2]>,
    /// The frame is in the recording's video stream (a live session's): its markers are drawn
    /// over it at this time.
    pub in_video_stream: bool,
}

/// The closed loop at one control tick (docs/navigation.md), on the tank's floor.
#[derive(Clone, Debug, PartialEq)]
pub struct GuidanceRecord {
    pub tick: u64,
    pub time_s: f64,
    /// `MANUAL`, `HOLD 40 deg`, `ROUTE 1/2`, `TRACKING LOST`, `FENCE STOP`, `ARRIVED`.
    pub mode: String,
    /// The heading steered to (rad), while the loop steers one.
    pub set_heading_rad: Option<f64>,
    /// The route's waypoints (m) and the one swum to, while on a route.
    pub route_m: Vec<[f64; 2]>,
    pub next: Option<usize>,
    /// The geofence's margin line `[x_min, x_max, y_min, y_max]` (m), if there is one.
    pub fence_m: Option<[f64; 4]>,
}

/// A measured pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredPoseRecord {
    pub head_m: [f64; 2],
    pub heading_rad: f64,
    pub tail_m: Option<[f64; 2]>,
    /// `q1 + q2` from the two markers.
    pub bend_rad: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventLevel {
    Info,
    Warn,
    Error,
}

#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum Record {
    /// Not boxed: a tick is nearly every record sent, and boxing it would allocate on the
    /// control loop's path every tick (the writer's queue holds the records inline instead).
    Tick(TickRecord),
    /// A section-6 report as it updates.
    Metrics {
        tick: u64,
        time_s: f64,
        report: Box<SwimReport>,
    },
    Event {
        tick: u64,
        time_s: f64,
        level: EventLevel,
        text: String,
    },
    /// The live interface's figures over the last tail beat (once a second).
    LiveMetrics {
        tick: u64,
        time_s: f64,
        values: LiveValues,
    },
    /// Records dropped so far because the writer fell behind (written at the end of a run).
    Dropped { tick: u64, time_s: f64, count: u64 },
    /// One camera frame's measurement.
    Measured(Box<MeasuredRecord>),
    /// The closed loop's mode, set heading, route and fence at a tick.
    Guidance(Box<GuidanceRecord>),
    /// The video the measurements were made from (an MP4), logged once so that the viewer plays
    /// it under the markers: its bytes and its frame size.
    Video {
        bytes: Vec<u8>,
        width_px: u32,
        height_px: u32,
    },
    /// A live session's camera video starts: its frames follow as H.264 samples (Rerun's
    /// `VideoStream`), each at its frame's time.
    VideoStreamStart { width_px: u32, height_px: u32 },
    /// One frame of it: an Annex B access unit.
    VideoSample {
        tick: u64,
        time_s: f64,
        bytes: Vec<u8>,
        keyframe: bool,
    },
    /// The end of a run too short for a section-6 report: how long it ran, and how long it
    /// would have needed at the frequency it ended at.
    NoReport {
        tick: u64,
        time_s: f64,
        ran_s: f64,
        needed_s: f64,
        frequency_hz: f64,
    },
}

impl Record {
    /// The record of a run's closing report: the report, or why there is none.
    pub fn closing(tick: u64, time_s: f64, report: &crate::sim::ClosingReport) -> Self {
        match report {
            crate::sim::ClosingReport::Ready(r) => Record::Metrics {
                tick,
                time_s,
                report: r.clone(),
            },
            crate::sim::ClosingReport::TooShort {
                ran_s,
                needed_s,
                frequency_hz,
            } => Record::NoReport {
                tick,
                time_s,
                ran_s: *ran_s,
                needed_s: *needed_s,
                frequency_hz: *frequency_hz,
            },
        }
    }
}
