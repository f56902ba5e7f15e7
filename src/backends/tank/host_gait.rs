//! The gait on the host, for the robot: the same joint commands as the simulator's
//! (`model::command`, with their rates), from the phase integrated and the bias smoothed at the
//! control rate.

use crate::backends::BackendError;
use crate::model::command::{JointCommand, joint_command};
use crate::model::{Fish, GaitShape, SwimSettings};
use std::f64::consts::TAU;

pub struct HostGait {
    fish: Fish,
    shape: Option<GaitShape>,
    phase_rad: f64,
    bias_rad: f64,
}

impl HostGait {
    pub fn new(fish: Fish) -> Self {
        Self {
            fish,
            shape: None,
            phase_rad: 0.0,
            bias_rad: 0.0,
        }
    }

    /// Advances by `dt_s` under `settings` and returns the joint commands (bias and clamp
    /// applied) with their rates.
    pub fn step(
        &mut self,
        settings: &SwimSettings,
        dt_s: f64,
    ) -> Result<JointCommand, BackendError> {
        let params = settings.shape();
        if self.shape.as_ref().is_none_or(|g| g.params != params) {
            self.shape = Some(GaitShape::new(&self.fish, params)?);
        }
        let omega = TAU * settings.frequency_hz;
        self.phase_rad += omega * dt_s;
        // The bias follows its command with the steering's time constant, exactly over a tick.
        let tau = self.fish.steering.time_constant_s;
        let b_cmd = settings.steering_rad;
        self.bias_rad = b_cmd + (self.bias_rad - b_cmd) * (-dt_s / tau).exp();
        let b_dot = (b_cmd - self.bias_rad) / tau;
        let b_ddot = -b_dot / tau;
        let shape = self.shape.as_ref().expect("built above");
        Ok(joint_command(
            shape,
            self.phase_rad,
            omega,
            [self.bias_rad, b_dot, b_ddot],
            self.fish.joint_limit_rad,
        ))
    }
}
