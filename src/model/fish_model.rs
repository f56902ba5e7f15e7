//! The simulated fish as a pure function of its state: the derivative for RK4, one fixed step,
//! and the diagnostics reported at each step (docs/model.md sections 3 to 6).

use super::command::{JointCommand, joint_command};
use super::dynamics::{self, Accelerations, ChainInvariants, MassConstants};
use super::fish::Fish;
use super::gait::GaitShape;
use super::hydro::{self, DragConstants, ExternalLoads, HydroModel};
use super::kinematics::{Chain, Pose};
use super::servo::{ServoModel, lag_response};
use super::state::{State, StateRate};
use std::f64::consts::TAU;

/// What the operator (or navigation) holds constant over one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInputs {
    /// `f`, the tail-beat frequency.
    pub frequency_hz: f64,
    /// `b_cmd`, what the bias follows.
    pub bias_command_rad: f64,
    /// Joint commands from outside instead of the gait's (docs/model.md, "the predicted fish"):
    /// the commands a board acknowledged, for the model to swim beside the robot. The servo model
    /// follows them as it follows the gait's.
    pub prescribed: Option<PrescribedCommand>,
}

impl StepInputs {
    /// The gait's own commands at `frequency_hz`, steered by `bias_command_rad`.
    pub fn gait(frequency_hz: f64, bias_command_rad: f64) -> Self {
        Self {
            frequency_hz,
            bias_command_rad,
            prescribed: None,
        }
    }
}

/// Joint commands held over a step: angles at its start, and the rate they move at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrescribedCommand {
    /// The joint commands `q_jc`.
    pub angle_rad: [f64; 2],
    /// Their rates `q_jc'`.
    pub rate_rad_s: [f64; 2],
}

/// Everything computed in one evaluation of the derivative.
#[derive(Clone, Copy, Debug)]
pub struct Evaluation {
    /// The state's time derivative.
    pub rate: StateRate,
    /// The joint commands at this instant.
    pub command: JointCommand,
    /// Actual joint angles, rates and accelerations (for the ideal servo, the command's).
    pub joint_rad: [f64; 2],
    /// The joints' rates `q'`.
    pub joint_rate_rad_s: [f64; 2],
    /// The joints' accelerations `q''`.
    pub joint_acceleration_rad_s2: [f64; 2],
    /// The links' positions and velocities.
    pub chain: Chain,
    /// The water's forces and moments on the links.
    pub loads: ExternalLoads,
    /// The head's and the joints' accelerations solved for.
    pub accelerations: Accelerations,
}

/// The fish, its fluid model and its servo model, with the constants precomputed.
#[derive(Clone, Debug)]
pub struct FishModel {
    /// The fish described.
    pub fish: Fish,
    /// Which forces the water exerts.
    pub hydro: HydroModel,
    /// How the joints follow their commands.
    pub servo: ServoModel,
    mass: MassConstants,
    drag: DragConstants,
}

impl FishModel {
    /// The model of `fish` with these choices; its constants computed once.
    pub fn new(fish: Fish, hydro: HydroModel, servo: ServoModel) -> Self {
        Self {
            mass: MassConstants::new(&fish),
            drag: DragConstants::new(&fish),
            fish,
            hydro,
            servo,
        }
    }

    /// The mass constants (masses, added masses, inertias).
    pub fn mass_constants(&self) -> &MassConstants {
        &self.mass
    }

    /// The state derivative and everything computed on the way. Inlined into [`Self::step`] so
    /// that the three stages which only need the rate do not build the rest.
    #[inline(always)]
    pub fn evaluate(&self, shape: &GaitShape, s: &State, inputs: &StepInputs) -> Evaluation {
        let tau_b = self.fish.steering.time_constant_s;
        let bias_rate = (inputs.bias_command_rad - s.bias_rad) / tau_b;
        let phase_rate = TAU * inputs.frequency_hz;
        let command = match inputs.prescribed {
            None => joint_command(
                shape,
                s.phase_rad,
                phase_rate,
                [s.bias_rad, bias_rate, -bias_rate / tau_b],
                self.fish.joint_limit_rad,
            ),
            Some(p) => prescribed_command(&p, self.fish.joint_limit_rad),
        };
        let (joint_rad, joint_rate, joint_acc) = match self.servo {
            ServoModel::Ideal => (
                command.angle_rad,
                command.rate_rad_s,
                command.acceleration_rad_s2,
            ),
            ServoModel::Lag => {
                let servo = &self.fish.servo;
                let (r0, a0) = lag_response(
                    servo,
                    s.joint_rad[0],
                    command.angle_rad[0],
                    command.rate_rad_s[0],
                );
                let (r1, a1) = lag_response(
                    servo,
                    s.joint_rad[1],
                    command.angle_rad[1],
                    command.rate_rad_s[1],
                );
                (s.joint_rad, [r0, r1], [a0, a1])
            }
        };
        let pose = Pose {
            head_m: s.head_m,
            heading_rad: s.heading_rad,
            head_velocity_m_s: s.head_velocity_m_s,
            heading_rate_rad_s: s.heading_rate_rad_s,
            joint_rad,
            joint_rate_rad_s: joint_rate,
        };
        let chain = Chain::new(self.mass.lengths_m, &pose);
        let loads = hydro::external_loads(&self.drag, self.hydro, &chain);
        let accelerations = dynamics::solve(&self.mass, &chain, joint_acc, &loads);
        Evaluation {
            rate: StateRate {
                head_velocity_m_s: s.head_velocity_m_s,
                heading_rate_rad_s: s.heading_rate_rad_s,
                head_acceleration_m_s2: accelerations.head_m_s2,
                heading_acceleration_rad_s2: accelerations.heading_rad_s2,
                joint_rate_rad_s: joint_rate,
                phase_rate_rad_s: phase_rate,
                bias_rate_rad_s: bias_rate,
            },
            command,
            joint_rad,
            joint_rate_rad_s: joint_rate,
            joint_acceleration_rad_s2: joint_acc,
            chain,
            loads,
            accelerations,
        }
    }

    /// One classical RK4 step of `dt_s`. Returns the new state and the evaluation at the start of
    /// the step (its first stage), which is what the step's diagnostics report.
    #[inline]
    pub fn step(
        &self,
        shape: &GaitShape,
        s: &State,
        inputs: &StepInputs,
        dt_s: f64,
    ) -> (State, Evaluation) {
        let e1 = self.evaluate(shape, s, inputs);
        let k1 = e1.rate;
        let k2 = self
            .evaluate(shape, &s.advanced(&k1, 0.5 * dt_s), inputs)
            .rate;
        let k3 = self
            .evaluate(shape, &s.advanced(&k2, 0.5 * dt_s), inputs)
            .rate;
        let k4 = self.evaluate(shape, &s.advanced(&k3, dt_s), inputs).rate;
        let mut next = s.advanced(&(k1 + (k2 + k3) * 2.0 + k4), dt_s / 6.0);
        if self.servo == ServoModel::Ideal {
            // The ideal servo's joints are the command: keep the stored angles on it rather than
            // let them drift by the integration error of their rate.
            next.joint_rad = self.evaluate(shape, &next, inputs).joint_rad;
        }
        (next, e1)
    }

    /// Joint torques of an evaluation.
    pub fn joint_torques_n_m(&self, e: &Evaluation) -> [f64; 2] {
        dynamics::joint_torques(&self.mass, &e.chain, &e.accelerations, &e.loads)
    }

    /// Momentum, angular momentum, kinetic energy and centre of mass of an evaluation's chain.
    pub fn invariants(&self, e: &Evaluation) -> ChainInvariants {
        dynamics::invariants(&self.mass, &e.chain)
    }
}

/// An outside command as the joints take it: clamped to the joint limit like the gait's.
fn prescribed_command(p: &PrescribedCommand, joint_limit_rad: f64) -> JointCommand {
    let mut out = JointCommand::default();
    for j in 0..2 {
        let a = p.angle_rad[j];
        out.clamped[j] = a.abs() > joint_limit_rad;
        out.angle_rad[j] = a.clamp(-joint_limit_rad, joint_limit_rad);
        out.rate_rad_s[j] = if out.clamped[j] { 0.0 } else { p.rate_rad_s[j] };
    }
    out
}
