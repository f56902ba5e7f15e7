//! Runs of a fish whose coefficients are known, for testing the fit: a profile's joint commands
//! (as the controller ramps them, tick by tick), swum by a hidden "true" fish and seen by a
//! camera with noise and a delay. The true fish swims the commands through the same model at
//! a fine step from rest; the fit sees only the commands and the camera's poses.

use super::run_data::{PoseSample, RunData, unwrap_headings};
use crate::config::profile::{Profile, Schedule};
use crate::model::{
    Fish, FishModel, GaitShape, HydroModel, Param, PrescribedCommand, ServoModel, State,
    StepInputs, SwimSettings, Vec2,
};
use crate::sim::Simulation;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// The control tick of the runs (s).
pub const TICK_S: f64 = 0.02;

/// What the camera adds.
#[derive(Clone, Copy, Debug)]
pub struct CameraModel {
    pub fps: f64,
    /// Standard deviation of each coordinate of the head (m) and of the heading (rad).
    pub position_noise_m: f64,
    pub heading_noise_rad: f64,
    /// How long after the fish was there a frame is stamped (s), at the run's time 0...
    pub delay_s: f64,
    /// ... and how much longer per second of the run after it (ppm): a camera clock that runs
    /// fast against the run's.
    pub drift_ppm: f64,
}

impl Default for CameraModel {
    fn default() -> Self {
        Self {
            fps: 30.0,
            position_noise_m: 1e-3,
            heading_noise_rad: 0.3f64.to_radians(),
            delay_s: 0.05,
            drift_ppm: 0.0,
        }
    }
}

/// The fish that really swims, and what the fitted model lacks of it.
#[derive(Clone, Debug)]
pub struct Truth {
    pub fish: Fish,
    /// A trim on each joint the log does not know (a servo horn a few degrees off): an effect
    /// the fitted model does not have, for the model check.
    pub trim_rad: [f64; 2],
}

/// A profile's commands, tick by tick, for `fish` (the fish file's; the commands follow the
/// gait, which depends on the links only): each parameter ramped toward the profile's value at
/// the controller's rate.
pub fn commands(fish: &Fish, profile: &Profile) -> Result<RunData, crate::model::gait::GaitError> {
    let schedule = Schedule::new(profile);
    let mut current = SwimSettings::defaults(fish);
    current.tail_amplitude_bl = 0.0;
    let model = FishModel::new(fish.clone(), HydroModel::Resistive, ServoModel::Ideal);
    let mut sim = Simulation::new(model, current.shape(), TICK_S / 4.0)?;
    let ticks = (profile.duration_s() / TICK_S).round() as usize + 1;
    let mut run = RunData {
        name: profile.name.clone(),
        path: None,
        fish_file: None,
        fish: fish.clone(),
        tick_time_s: Vec::with_capacity(ticks),
        joint_command_rad: Vec::with_capacity(ticks),
        frequency_hz: Vec::with_capacity(ticks),
        steering_rad: Vec::with_capacity(ticks),
        tail_amplitude_bl: Vec::with_capacity(ticks),
        measured: Vec::new(),
    };
    for tick in 0..ticks {
        let t = tick as f64 * TICK_S;
        let target = schedule.at(t, &current);
        let before = current.shape();
        for p in Param::ALL {
            let (now, goal) = (p.get(&current), p.get(&target));
            let step = p.ramp_rate_per_s() * TICK_S;
            p.set(&mut current, now + (goal - now).clamp(-step, step));
        }
        if current.shape() != before {
            sim.set_shape(current.shape())?;
        }
        let inputs = StepInputs::gait(current.frequency_hz, current.steering_rad);
        let sample = sim.observe(&inputs);
        run.tick_time_s.push(t);
        run.joint_command_rad.push(sample.joint_command_rad);
        run.frequency_hz.push(current.frequency_hz);
        run.steering_rad.push(current.steering_rad);
        run.tail_amplitude_bl.push(current.tail_amplitude_bl);
        for _ in 0..4 {
            sim.step(&inputs);
        }
    }
    Ok(run)
}

fn normal(rng: &mut StdRng) -> f64 {
    // Box-Muller.
    let u: f64 = rng.random_range(f64::EPSILON..1.0);
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// `commands` swum by `truth` from rest at `start` (head, heading), seen by `camera` with its
/// noise from `seed`: the run with its measured frames.
pub fn filmed(
    commands: &RunData,
    truth: &Truth,
    camera: &CameraModel,
    start: (Vec2, f64),
    seed: u64,
) -> Result<RunData, crate::model::gait::GaitError> {
    filmed_with_midline(commands, truth, camera, start, seed).map(|(run, _)| run)
}

/// A frame of the fish's midline as a tracker gives it: its stamp (s, the camera's delay after
/// the fish was there) and the nose, the two joints and the tail's tip (m), each with the
/// camera's position noise.
pub type MidlineFrame = (f64, [Vec2; 4]);

/// [`filmed`], and the same frames' midlines: what a marker tracker would write of the run.
pub fn filmed_with_midline(
    commands: &RunData,
    truth: &Truth,
    camera: &CameraModel,
    start: (Vec2, f64),
    seed: u64,
) -> Result<(RunData, Vec<MidlineFrame>), crate::model::gait::GaitError> {
    let fish = &truth.fish;
    // The servos act on the commands of their dead time ago, looked up there in the stream.
    let mut undelayed = fish.clone();
    undelayed.servo.dead_time_s = 0.0;
    let model = FishModel::new(undelayed, HydroModel::Lighthill, ServoModel::Torque);
    let shape = GaitShape::new(fish, SwimSettings::defaults(fish).shape())?;
    let dt = 1e-3;
    let mut state = State {
        head_m: start.0,
        heading_rad: start.1,
        ..State::at_rest()
    };
    let mut rng = StdRng::seed_from_u64(seed);
    let mut midline_rng = StdRng::seed_from_u64(seed ^ 0x5eed_1d1e);
    let end_s = commands.tick_time_s.last().copied().unwrap_or(0.0);
    let frame_s = 1.0 / camera.fps;
    let mut next_frame_s = 0.0;
    let mut measured = Vec::new();
    let mut midlines = Vec::new();
    let mut t = 0.0;
    let steps = (end_s / dt).round() as usize;
    let inputs_at = |t: f64| {
        let (angle, rate, acceleration) =
            commands.command_over_step(t - fish.servo.dead_time_s, dt);
        StepInputs {
            prescribed: Some(PrescribedCommand {
                angle_rad: [0, 1].map(|j| angle[j] + truth.trim_rad[j]),
                rate_rad_s: rate,
                acceleration_rad_s2: acceleration,
            }),
            ..StepInputs::gait(0.0, 0.0)
        }
    };
    for k in 0..=steps {
        let inputs = inputs_at(t);
        let (next, e) = model.step(&shape, &state, &inputs, dt);
        // A frame whose true time falls in this step, at the state nearest it.
        while next_frame_s <= t + 0.5 * dt {
            let stamp = next_frame_s + camera.delay_s + 1e-6 * camera.drift_ppm * next_frame_s;
            measured.push(PoseSample {
                time_s: stamp,
                head_m: state.head_m
                    + Vec2::new(normal(&mut rng), normal(&mut rng)) * camera.position_noise_m,
                heading_rad: state.heading_rad + normal(&mut rng) * camera.heading_noise_rad,
            });
            let outline = e.chain.outline_world_m();
            midlines.push((
                stamp,
                outline.map(|p| {
                    p + Vec2::new(normal(&mut midline_rng), normal(&mut midline_rng))
                        * camera.position_noise_m
                }),
            ));
            next_frame_s += frame_s;
        }
        if k == steps {
            break;
        }
        state = next;
        t += dt;
    }
    // The camera sees the fish only once its stamp is within the run.
    measured.retain(|p| p.time_s <= end_s);
    midlines.retain(|(stamp, _)| *stamp <= end_s);
    unwrap_headings(&mut measured);
    Ok((
        RunData {
            measured,
            ..commands.clone()
        },
        midlines,
    ))
}
