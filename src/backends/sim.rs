//! The simulated fish as a backend: the model stepped at its own `dt` through each control tick,
//! with the gait parameters held for the tick, as the servos would hold a set-point.

use super::{Backend, BackendError, Telemetry};
use crate::config::ServoCalibration;
use crate::control::TickCommand;
use crate::model::{FishModel, StepInputs};
use crate::sim::window::{WindowSample, WindowTracker};
use crate::sim::{ClosingReport, Simulation, SwimReport, SwimSettings};

pub struct SimBackend {
    sim: Simulation,
    calibration: [ServoCalibration; 2],
    /// Every step's sample feeds the section-6 window when a report is wanted.
    window: Option<WindowTracker>,
    /// Each tick at the batch step for its parameters (runs faster than real time), instead of
    /// the fish file's step.
    batch_step: bool,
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
            batch_step: false,
        })
    }

    /// Steps each tick at the batch step of docs/model.md section 6 for that tick's parameters
    /// (made to divide the tick): as accurate as the live step, several times fewer steps.
    pub fn with_batch_step(mut self) -> Self {
        self.batch_step = true;
        self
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
        if self.batch_step {
            let fish = &self.sim.model.fish;
            let dt = crate::sim::run::batch_dt_within_tick_s(fish, &command.settings, dt_s);
            self.sim.set_dt_s(dt);
        }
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

    fn closing_report(&self, settings: &SwimSettings) -> Option<ClosingReport> {
        let window = self.window.as_ref()?;
        Some(ClosingReport::of(
            window,
            &self.sim.model.fish,
            settings.wavelength_m,
            self.sim.time_s(),
            settings.frequency_hz,
        ))
    }
}
