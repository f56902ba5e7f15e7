//! The simulated fish as a pure function of its state: the derivative for RK4, one fixed step,
//! and the diagnostics reported at each step (docs/model.md sections 3 to 6).

use super::command::{JointCommand, joint_command};
use super::dynamics::{self, Accelerations, ChainInvariants, MassConstants};
use super::fish::Fish;
use super::gait::GaitShape;
use super::hydro::{self, DragConstants, ExternalLoads, HydroModel};
use super::kinematics::{Chain, Pose};
use super::servo::{
    ServoModel, lag_response, torque_band_n_m, torque_limited_accelerations, torque_servo_demand,
};
use super::state::{State, StateRate};
use std::f64::consts::TAU;

/// The substeps a step is taken again as when the torque-limited servo holds or releases a joint
/// within it ([`FishModel::step`]).
pub const KINK_SUBSTEPS: usize = 8;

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

/// Joint commands over a step, as a quadratic in the time since its start: the angles at its
/// start, their rates and accelerations there. Each stage of the step (and each substep) takes
/// the command at its own time, as a gait's phase advances through them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrescribedCommand {
    /// The joint commands `q_jc` at the step's start.
    pub angle_rad: [f64; 2],
    /// Their rates `q_jc'`.
    pub rate_rad_s: [f64; 2],
    /// Their accelerations `q_jc''`.
    pub acceleration_rad_s2: [f64; 2],
}

impl PrescribedCommand {
    /// A command held still at `angle_rad`.
    pub fn held(angle_rad: [f64; 2]) -> Self {
        Self {
            angle_rad,
            rate_rad_s: [0.0; 2],
            acceleration_rad_s2: [0.0; 2],
        }
    }

    /// The command `elapsed_s` after the step's start (before it where negative).
    fn at(&self, elapsed_s: f64) -> Self {
        let e = elapsed_s;
        Self {
            angle_rad: [0, 1].map(|j| {
                self.angle_rad[j] + e * (self.rate_rad_s[j] + 0.5 * e * self.acceleration_rad_s2[j])
            }),
            rate_rad_s: [0, 1].map(|j| self.rate_rad_s[j] + e * self.acceleration_rad_s2[j]),
            acceleration_rad_s2: self.acceleration_rad_s2,
        }
    }
}

/// Everything computed in one evaluation of the derivative.
#[derive(Clone, Copy, Debug)]
pub struct Evaluation {
    /// The state's time derivative.
    pub rate: StateRate,
    /// The joint commands at this instant (what is sent; the servos act on those of their dead
    /// time ago).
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
    /// Which joints the torque-limited servo held at the edge of its torque (never for the lag
    /// and ideal servos).
    pub torque_limited: [bool; 2],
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

    /// The joint commands at state `s` as they were `ago_s` earlier: the servos act on the
    /// commands of their dead time `T_d` ago. A steady gait's is its phase `theta - 2 pi f T_d`;
    /// the bias goes back along its rate (first order in `T_d`, a hundredth of the steering's
    /// time constant at the prototype), and a prescribed command along its quadratic, taken
    /// `elapsed_s` into the step (a recorded command stream is better delayed where it is
    /// looked up, as identify does, than extrapolated here).
    #[inline(always)]
    fn command_ago(
        &self,
        shape: &GaitShape,
        s: &State,
        inputs: &StepInputs,
        bias_rate: f64,
        ago_s: f64,
        elapsed_s: f64,
    ) -> JointCommand {
        let tau_b = self.fish.steering.time_constant_s;
        let phase_rate = TAU * inputs.frequency_hz;
        match inputs.prescribed {
            None => joint_command(
                shape,
                s.phase_rad - phase_rate * ago_s,
                phase_rate,
                [
                    s.bias_rad - bias_rate * ago_s,
                    bias_rate * (1.0 + ago_s / tau_b),
                    -bias_rate / tau_b,
                ],
                self.fish.joint_limit_rad,
            ),
            Some(p) => prescribed_command(&p.at(elapsed_s - ago_s), self.fish.joint_limit_rad),
        }
    }

    /// The state derivative and everything computed on the way. Inlined into [`Self::step`] so
    /// that the three stages which only need the rate do not build the rest.
    #[inline(always)]
    pub fn evaluate(&self, shape: &GaitShape, s: &State, inputs: &StepInputs) -> Evaluation {
        self.evaluate_stage(shape, s, inputs, true, 0.0)
    }

    /// [`Self::evaluate`]; with `report_command` false (RK4's later stages, which only need the
    /// rate) the command reported is the one the servos act on, and the present one is not
    /// computed.
    #[inline(always)]
    fn evaluate_stage(
        &self,
        shape: &GaitShape,
        s: &State,
        inputs: &StepInputs,
        report_command: bool,
        elapsed_s: f64,
    ) -> Evaluation {
        let tau_b = self.fish.steering.time_constant_s;
        let bias_rate = (inputs.bias_command_rad - s.bias_rad) / tau_b;
        let phase_rate = TAU * inputs.frequency_hz;
        let servo = &self.fish.servo;
        // The ideal servo follows its command exactly: no lag, no torque limit, no delay.
        let delayed = servo.dead_time_s > 0.0 && self.servo != ServoModel::Ideal;
        let acted_on = self.command_ago(
            shape,
            s,
            inputs,
            bias_rate,
            if delayed { servo.dead_time_s } else { 0.0 },
            elapsed_s,
        );
        let command = if delayed && report_command {
            self.command_ago(shape, s, inputs, bias_rate, 0.0, elapsed_s)
        } else {
            acted_on
        };
        let (joint_rad, joint_rate, demand) = match self.servo {
            ServoModel::Ideal => (
                acted_on.angle_rad,
                acted_on.rate_rad_s,
                acted_on.acceleration_rad_s2,
            ),
            ServoModel::Lag => {
                let [(r0, a0), (r1, a1)] = [0, 1].map(|j| {
                    lag_response(
                        servo,
                        s.joint_rad[j],
                        acted_on.angle_rad[j],
                        acted_on.rate_rad_s[j],
                    )
                });
                (s.joint_rad, [r0, r1], [a0, a1])
            }
            ServoModel::Torque => {
                let demand = [0, 1].map(|j| {
                    torque_servo_demand(
                        servo,
                        s.joint_rad[j],
                        s.joint_rate_rad_s[j],
                        acted_on.angle_rad[j],
                        acted_on.rate_rad_s[j],
                    )
                    .1
                });
                (s.joint_rad, s.joint_rate_rad_s, demand)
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
        let mut joint_acc = demand;
        let mut accelerations = dynamics::solve(&self.mass, &chain, joint_acc, &loads);
        let mut torque_limited = [false; 2];
        if self.servo == ServoModel::Torque {
            let tau = dynamics::joint_torques(&self.mass, &chain, &accelerations, &loads);
            let band = joint_rate.map(|w| torque_band_n_m(servo, w));
            let inside = |j: usize| tau[j] >= band[j].0 && tau[j] <= band[j].1;
            if !(inside(0) && inside(1)) {
                // The torques are affine in the joint accelerations: two more solves give the
                // joint-space inertia, column by column.
                let column = |j: usize| {
                    let mut a = demand;
                    a[j] += 1.0;
                    let acc = dynamics::solve(&self.mass, &chain, a, &loads);
                    let t = dynamics::joint_torques(&self.mass, &chain, &acc, &loads);
                    (acc, [t[0] - tau[0], t[1] - tau[1]])
                };
                let ((a0, c0), (a1, c1)) = (column(0), column(1));
                let b = [[c0[0], c1[0]], [c0[1], c1[1]]];
                let (acc, limited) = torque_limited_accelerations(demand, tau, b, band);
                let delta = [acc[0] - demand[0], acc[1] - demand[1]];
                accelerations = accelerations.shifted(&a0, &a1, delta);
                joint_acc = acc;
                torque_limited = limited;
            }
        }
        Evaluation {
            rate: StateRate {
                head_velocity_m_s: s.head_velocity_m_s,
                heading_rate_rad_s: s.heading_rate_rad_s,
                head_acceleration_m_s2: accelerations.head_m_s2,
                heading_acceleration_rad_s2: accelerations.heading_rad_s2,
                joint_rate_rad_s: joint_rate,
                joint_acceleration_rad_s2: joint_acc,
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
            torque_limited,
        }
    }

    /// One classical RK4 step of `dt_s`. Returns the new state and the evaluation at the start of
    /// the step (its first stage), which is what the step's diagnostics report.
    ///
    /// Where the torque-limited servo holds or releases a joint within the step (its stages
    /// disagree on which joints are held), the joint's acceleration has a kink there, and RK4
    /// across a kink is only second order: the step is then taken again as
    /// [`KINK_SUBSTEPS`] steps. Kinks come a few times a tail beat, so this costs little and
    /// keeps the batch step's accuracy (docs/model.md section 6).
    #[inline]
    pub fn step(
        &self,
        shape: &GaitShape,
        s: &State,
        inputs: &StepInputs,
        dt_s: f64,
    ) -> (State, Evaluation) {
        let (next, e1, held_changed) = self.rk4(shape, s, inputs, dt_s, true, 0.0);
        if !held_changed {
            return (next, e1);
        }
        let h = dt_s / KINK_SUBSTEPS as f64;
        let mut sub = *s;
        for k in 0..KINK_SUBSTEPS {
            // Only the state is kept: no stage reports the present command.
            sub = self.rk4(shape, &sub, inputs, h, false, k as f64 * h).0;
        }
        (sub, e1)
    }

    /// The RK4 step itself, and whether its stages disagree on which joints are held at their
    /// torque limit. With `report_command` its first stage also computes the present command
    /// for the step's diagnostics.
    #[inline(always)]
    fn rk4(
        &self,
        shape: &GaitShape,
        s: &State,
        inputs: &StepInputs,
        dt_s: f64,
        report_command: bool,
        elapsed_s: f64,
    ) -> (State, Evaluation, bool) {
        let half = elapsed_s + 0.5 * dt_s;
        let e1 = self.evaluate_stage(shape, s, inputs, report_command, elapsed_s);
        let k1 = e1.rate;
        let e2 = self.evaluate_stage(shape, &s.advanced(&k1, 0.5 * dt_s), inputs, false, half);
        let k2 = e2.rate;
        let e3 = self.evaluate_stage(shape, &s.advanced(&k2, 0.5 * dt_s), inputs, false, half);
        let k3 = e3.rate;
        let e4 = self.evaluate_stage(
            shape,
            &s.advanced(&k3, dt_s),
            inputs,
            false,
            elapsed_s + dt_s,
        );
        let k4 = e4.rate;
        let mut next = s.advanced(&(k1 + (k2 + k3) * 2.0 + k4), dt_s / 6.0);
        if self.servo == ServoModel::Ideal {
            // The ideal servo's joints are the command: keep the stored angles on it rather than
            // let them drift by the integration error of their rate.
            let on_command = self.evaluate(shape, &next, inputs);
            next.joint_rad = on_command.joint_rad;
            next.joint_rate_rad_s = on_command.joint_rate_rad_s;
        }
        let held_changed = [&e2, &e3, &e4]
            .iter()
            .any(|e| e.torque_limited != e1.torque_limited);
        (next, e1, held_changed)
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
        out.acceleration_rad_s2[j] = if out.clamped[j] {
            0.0
        } else {
            p.acceleration_rad_s2[j]
        };
    }
    out
}
