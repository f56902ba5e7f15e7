//! What the rest of the program hands the recording thread: plain data, no Rerun types.

use crate::model::Vec2;
use crate::sim::SwimReport;

/// Written once at the start of a recording.
#[derive(Clone, Debug)]
pub struct StaticInfo {
    pub version: String,
    /// `sim` or `tank`.
    pub backend: String,
    pub command_line: String,
    /// The fish file as read, verbatim.
    pub fish_file_text: String,
    pub fish_file_path: String,
    pub body_length_m: f64,
    pub link_lengths_m: [f64; 3],
    pub joint_limit_rad: f64,
}

impl PhysicsRecord {
    pub fn from_sample(s: &crate::sim::StepSample, head_length_m: f64) -> Self {
        Self {
            joint_rate_rad_s: s.joint_rate_rad_s,
            joint_torque_n_m: s.joint_torque_n_m,
            head_m: s.chain.head_m,
            heading_rad: s.heading_rad,
            speed_m_s: s.head_velocity_m_s.norm(),
            centre_of_mass_m: s.centre_of_mass_m,
            tail_tip_m: s.tail_tip_m,
            outline_m: s.chain.outline_world_m(head_length_m),
        }
    }
}

/// The state of one control tick.
#[derive(Clone, Debug)]
pub struct TickRecord {
    pub tick: u64,
    pub time_s: f64,
    pub frequency_hz: f64,
    pub tail_amplitude_bl: f64,
    pub wavelength_m: f64,
    pub envelope_ratio: f64,
    pub steering_command_rad: f64,
    pub joint_command_rad: [f64; 2],
    pub joint_rad: [f64; 2],
    /// Servo pulses driven (commanded at the tank, mapped through the calibration in simulation).
    pub pulse_us: [f64; 2],
    /// What only the simulator knows: the fish's pose and loads.
    pub physics: Option<PhysicsRecord>,
}

/// The simulated fish's state at a tick.
#[derive(Clone, Debug)]
pub struct PhysicsRecord {
    pub joint_rate_rad_s: [f64; 2],
    pub joint_torque_n_m: [f64; 2],
    pub head_m: Vec2,
    pub heading_rad: f64,
    pub speed_m_s: f64,
    pub centre_of_mass_m: Vec2,
    pub tail_tip_m: Vec2,
    /// Nose, joint 1, joint 2, tail tip, in the world frame.
    pub outline_m: [Vec2; 4],
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventLevel {
    Info,
    Warn,
    Error,
}

#[derive(Clone, Debug)]
pub enum Record {
    Tick(Box<TickRecord>),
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
}
