//! The simulated fish as a backend: the model stepped at its own `dt` through each control tick,
//! with the gait parameters held for the tick, as the servos would hold a set-point.

use super::{Backend, BackendError, Telemetry};
use crate::config::ServoCalibration;
use crate::control::TickCommand;
use crate::model::{FishModel, StepInputs};
use crate::sim::{Simulation, SwimSettings};

pub struct SimBackend {
    sim: Simulation,
    calibration: [ServoCalibration; 2],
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
        })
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
        let inputs = StepInputs {
            frequency_hz: command.settings.frequency_hz,
            bias_command_rad: command.settings.steering_rad,
        };
        let steps = (dt_s / self.sim.dt_s()).round().max(1.0) as usize;
        for _ in 0..steps {
            self.sim.step(&inputs);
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
        })
    }
}
