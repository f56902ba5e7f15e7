//! The fish the control loop talks to: one trait, a simulated fish here and the Arduino at the
//! tank. The rest of the program cannot tell which one it has.

pub mod sim;
pub mod tank;

use crate::control::TickCommand;
use crate::sim::{ClosingReport, StepSample};

/// What a backend reports each control tick.
#[derive(Clone, Debug)]
pub struct Telemetry {
    /// Backend time since start.
    pub time_s: f64,
    pub joint_command_rad: [f64; 2],
    pub joint_command_rate_rad_s: [f64; 2],
    pub joint_clamped: [bool; 2],
    /// Joint angles: simulated, or reported by the servos' driver.
    pub joint_rad: [f64; 2],
    /// Servo pulses driven.
    pub pulse_us: [f64; 2],
    /// The host's rate limiter held a joint back this tick (at the tank: the pulses asked for
    /// would move the servo faster than its top speed). The simulator has no host limiter.
    pub rate_limited: [bool; 2],
    /// The simulator's full physical state (pose, torques, forces). At the tank, the predicted
    /// fish's (see `predicted`).
    pub physics: Option<StepSample>,
    /// `physics` is a model's prediction beside the robot, not the fish itself: at the tank,
    /// where the robot has no pose sensor.
    pub predicted: bool,
    /// The serial link's health, at the tank.
    pub link: Option<crate::tank::link::LinkHealth>,
    /// Something the operator must know (link lost, link back).
    pub notice: Option<String>,
    /// The backend cannot keep the fish under control (link lost): the controller e-stops.
    pub request_estop: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    #[error("the gait cannot be built: {0}")]
    Gait(#[from] crate::model::gait::GaitError),
}

/// A fish that takes one tick's command and reports back.
pub trait Backend: Send {
    /// `sim` or `tank`: names recordings and the status bar.
    fn name(&self) -> &'static str;
    /// Drives the fish for one control tick of `dt_s` seconds.
    fn tick(&mut self, command: &TickCommand, dt_s: f64) -> Result<Telemetry, BackendError>;
    /// The report of the run so far (docs/model.md section 6, over its last full periods: the
    /// simulated fish's, or at the tank the predicted fish's), for the end of a session; `None`
    /// for a backend with no model of the fish.
    fn closing_report(&self, _settings: &crate::sim::SwimSettings) -> Option<ClosingReport> {
        None
    }
}

/// A boxed backend is a backend: the real-time loop takes whichever the command line chose.
impl<T: Backend + ?Sized> Backend for Box<T> {
    fn name(&self) -> &'static str {
        (**self).name()
    }

    fn tick(&mut self, command: &TickCommand, dt_s: f64) -> Result<Telemetry, BackendError> {
        (**self).tick(command, dt_s)
    }

    fn closing_report(&self, settings: &crate::sim::SwimSettings) -> Option<ClosingReport> {
        (**self).closing_report(settings)
    }
}
