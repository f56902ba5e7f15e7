//! The simulated fish as a backend: the model stepped at its own `dt` through each control tick,
//! with the gait parameters held for the tick, as the servos would hold a set-point.

use super::{Backend, BackendError, Telemetry};
use crate::config::ServoCalibration;
use crate::control::TickCommand;
use crate::model::{FishModel, StepInputs};
use crate::sim::window::{WindowSample, WindowTracker};
use crate::sim::{Simulation, SwimReport, SwimSettings};

pub struct SimBackend {
    sim: Simulation,
    calibration: [ServoCalibration; 2],
    /// Every step's sample feeds the section-6 window when a report is wanted (headless runs).
    window: Option<WindowTracker>,
}

impl SimBackend {
    pub fn new(
        model: FishModel,
        start: &SwimSettings,
        dt_s: f64,
        calibration: [ServoCalibration; 2],
    ) -> Result<Self, BackendError> {
        let mut shape = start.shape();
        shape.tail_amplitude_bl = 0.0;
        Ok(Self {
            sim: Simulation::new(model, shape, dt_s)?,
            calibration,
            window: None,
        })
    }

    /// Keeps the section-6 report window over every step from now on.
    pub fn with_report_window(mut self) -> Self {
        self.window = Some(WindowTracker::default());
        self
    }

    /// Whether the window has its minimum length.
    pub fn report_ready(&self) -> bool {
        self.window.as_ref().is_some_and(WindowTracker::ready)
    }

    /// The section-6 report over the last full periods, if the window exists.
    pub fn report(&self, wavelength_m: f64) -> Option<SwimReport> {
        let w = self.window.as_ref()?.window()?;
        Some(SwimReport::from_window(
            &w,
            &self.sim.model.fish,
            wavelength_m,
        ))
    }

    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }
}

impl Backend for SimBackend {
    fn name(&self) -> &'static str {
        "sim"
    }

    fn tick(&mut self, command: &TickCommand, dt_s: f64) -> Result<Telemetry, BackendError> {
        self.sim.model.hydro = command.hydro;
        self.sim.set_shape(command.settings.shape())?;
        let inputs = StepInputs::gait(command.settings.frequency_hz, command.settings.steering_rad);
        let steps = (dt_s / self.sim.dt_s()).round().max(1.0) as usize;
        for _ in 0..steps {
            let sample = self.sim.step(&inputs);
            if let Some(w) = &mut self.window {
                w.push(WindowSample::from(&sample));
            }
        }
        let s = self.sim.observe(&inputs);
        Ok(Telemetry {
            time_s: s.time_s,
            joint_command_rad: s.joint_command_rad,
            joint_command_rate_rad_s: s.joint_command_rate_rad_s,
            joint_clamped: s.joint_clamped,
            joint_rad: s.joint_rad,
            pulse_us: [0, 1].map(|j| self.calibration[j].pulse_us(s.joint_command_rad[j])),
            physics: Some(s),
            predicted: false,
            link: None,
            notice: None,
            rate_limited: [false; 2],
            request_estop: false,
        })
    }
}
