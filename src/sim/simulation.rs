//! The model run over time: the state, the gait for the current parameters (rebuilt only when
//! they change), and a sample of everything worth reporting at each step.

use crate::model::gait::GaitError;
use crate::model::kinematics::Chain;
use crate::model::{FishModel, GaitShape, ShapeParams, State, StepInputs, Vec2};

/// What one step reports, observed at the start of the step.
#[derive(Clone, Copy, Debug)]
pub struct StepSample {
    pub time_s: f64,
    pub phase_rad: f64,
    pub frequency_hz: f64,
    pub heading_rad: f64,
    pub heading_rate_rad_s: f64,
    pub head_velocity_m_s: Vec2,
    /// System centre of mass `C`.
    pub centre_of_mass_m: Vec2,
    /// Tail tip `p_T` in the world frame.
    pub tail_tip_m: Vec2,
    pub bias_rad: f64,
    pub bias_command_rad: f64,
    pub joint_command_rad: [f64; 2],
    pub joint_command_rate_rad_s: [f64; 2],
    pub joint_clamped: [bool; 2],
    pub joint_rad: [f64; 2],
    pub joint_rate_rad_s: [f64; 2],
    pub joint_torque_n_m: [f64; 2],
    /// Which joints the torque-limited servo held at the edge of the motor's torque.
    pub torque_limited: [bool; 2],
    /// `sum tau_j q_j'`.
    pub joint_power_w: f64,
    /// `sum F . v` of the water's forces.
    pub external_power_w: f64,
    pub lighthill_force_n: Vec2,
    pub kinetic_energy_j: f64,
    pub momentum_kg_m_s: Vec2,
    pub angular_momentum_kg_m2_s: f64,
    pub chain: Chain,
}

#[derive(Clone, Debug)]
pub struct Simulation {
    pub model: FishModel,
    shape: GaitShape,
    state: State,
    steps: u64,
    dt_s: f64,
    /// The time and step count when the step last changed (time is counted from there, so a
    /// run at one step has exactly `steps * dt_s`).
    base_time_s: f64,
    base_steps: u64,
}

impl Simulation {
    /// A fish at rest at the origin.
    pub fn new(model: FishModel, params: ShapeParams, dt_s: f64) -> Result<Self, GaitError> {
        let shape = GaitShape::new(&model.fish, params)?.with_soft_start_table();
        Ok(Self {
            model,
            shape,
            state: State::at_rest(),
            steps: 0,
            dt_s,
            base_time_s: 0.0,
            base_steps: 0,
        })
    }

    /// Puts the fish, at rest, with its head link's centre at `head_m` heading
    /// `heading_rad`: a run's start anywhere in the tank.
    pub fn place(&mut self, head_m: Vec2, heading_rad: f64) {
        self.state.head_m = head_m;
        self.state.heading_rad = heading_rad;
    }

    pub fn time_s(&self) -> f64 {
        self.base_time_s + (self.steps - self.base_steps) as f64 * self.dt_s
    }

    /// Changes the integration step from the next step on (RK4 is a one-step method: nothing
    /// else depends on the previous step's length).
    pub fn set_dt_s(&mut self, dt_s: f64) {
        if dt_s != self.dt_s {
            self.base_time_s = self.time_s();
            self.base_steps = self.steps;
            self.dt_s = dt_s;
        }
    }

    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    pub fn shape(&self) -> &GaitShape {
        &self.shape
    }

    /// Switches to new shape parameters; the gait is rebuilt only when they differ. The phase is
    /// kept, so the wave goes on where it was.
    pub fn set_shape(&mut self, params: ShapeParams) -> Result<(), GaitError> {
        if params != self.shape.params {
            let shape = GaitShape::new(&self.model.fish, params)?;
            let starting = self.state.phase_rad < 4.0 * std::f64::consts::PI;
            self.shape = if starting {
                shape.with_soft_start_table()
            } else {
                shape
            };
        }
        Ok(())
    }

    /// Advances one step and returns the sample at its start.
    #[inline]
    pub fn step(&mut self, inputs: &StepInputs) -> StepSample {
        let (next, e) = self.model.step(&self.shape, &self.state, inputs, self.dt_s);
        let sample = self.sample_from(&e, inputs);
        self.state = next;
        self.steps += 1;
        sample
    }

    /// The sample of the current state, without stepping (to close a run).
    pub fn observe(&self, inputs: &StepInputs) -> StepSample {
        let e = self.model.evaluate(&self.shape, &self.state, inputs);
        self.sample_from(&e, inputs)
    }

    fn sample_from(&self, e: &crate::model::Evaluation, inputs: &StepInputs) -> StepSample {
        let torque = self.model.joint_torques_n_m(e);
        let inv = self.model.invariants(e);
        let s = &self.state;
        StepSample {
            time_s: self.time_s(),
            phase_rad: s.phase_rad,
            frequency_hz: inputs.frequency_hz,
            heading_rad: s.heading_rad,
            heading_rate_rad_s: s.heading_rate_rad_s,
            head_velocity_m_s: s.head_velocity_m_s,
            centre_of_mass_m: inv.centre_of_mass_m,
            tail_tip_m: e.chain.tail_tip_world_m(),
            bias_rad: s.bias_rad,
            bias_command_rad: inputs.bias_command_rad,
            joint_command_rad: e.command.angle_rad,
            joint_command_rate_rad_s: e.command.rate_rad_s,
            joint_clamped: e.command.clamped,
            joint_rad: e.joint_rad,
            joint_rate_rad_s: e.joint_rate_rad_s,
            joint_torque_n_m: torque,
            torque_limited: e.torque_limited,
            joint_power_w: torque[0] * e.joint_rate_rad_s[0] + torque[1] * e.joint_rate_rad_s[1],
            external_power_w: e.loads.power_w,
            lighthill_force_n: e.loads.lighthill_force_n,
            kinetic_energy_j: inv.kinetic_energy_j,
            momentum_kg_m_s: inv.momentum_kg_m_s,
            angular_momentum_kg_m2_s: inv.angular_momentum_kg_m2_s,
            chain: e.chain,
        }
    }
}
