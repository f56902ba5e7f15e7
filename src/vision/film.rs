//! Filming the simulator: a scene (straight, turning, stopping) swum by the model, sampled at
//! a camera's frame rate and placed in the tank so that the filmed part stays in the camera's
//! view. What the synthetic camera renders, and the truth the tracker is measured against.

use super::source::TruthSample;
use super::synthetic::FishTruth;
use crate::model::{Fish, FishModel, HydroModel, ServoModel, StepInputs, SwimSettings, Vec2};
use crate::sim::run::batch_dt_within_tick_s;
use crate::sim::simulation::Simulation;

/// What the fish does while it is filmed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Manoeuvre {
    /// Its default gait, straight.
    Straight,
    /// Its default gait with this steering bias (rad) from the start.
    Turning { steering_rad: f64 },
    /// Its default gait, then the tail stopped (the frequency set to zero) as filming starts:
    /// the fish glides to a halt.
    Stopping,
}

/// A filmed scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scene {
    pub manoeuvre: Manoeuvre,
    /// Swum before filming starts (the fish is up to speed), s.
    pub warm_up_s: f64,
    /// Filmed, s.
    pub duration_s: f64,
    /// Frames a second.
    pub fps: f64,
    /// Where the middle of the filmed path is put, in the tank (m).
    pub centre_m: Vec2,
    /// The direction the fish swims at the middle of the filming, counter-clockwise from `+X`.
    pub heading_rad: f64,
}

/// The fish's true pose at every frame of `scene`, in the tank's frame.
pub fn film(fish: &Fish, scene: &Scene) -> Result<Vec<TruthSample>, crate::model::gait::GaitError> {
    let settings = SwimSettings::defaults(fish);
    let frame_s = 1.0 / scene.fps;
    let dt = batch_dt_within_tick_s(fish, &settings, frame_s);
    let steps_per_frame = (frame_s / dt).round().max(1.0) as u64;
    let model = FishModel::new(fish.clone(), HydroModel::Lighthill, ServoModel::default());
    let mut sim = Simulation::new(model, settings.shape(), dt)?;
    let steering = match scene.manoeuvre {
        Manoeuvre::Turning { steering_rad } => steering_rad,
        _ => 0.0,
    };
    let warm_frames = (scene.warm_up_s * scene.fps).round() as u64;
    let filmed_frames = (scene.duration_s * scene.fps).round() as u64;
    let mut chains = Vec::with_capacity(filmed_frames as usize);
    for frame in 0..warm_frames + filmed_frames {
        let frequency = match scene.manoeuvre {
            Manoeuvre::Stopping if frame >= warm_frames => 0.0,
            _ => settings.frequency_hz,
        };
        let inputs = StepInputs::gait(frequency, steering);
        if frame >= warm_frames {
            chains.push(sim.observe(&inputs).chain);
        }
        for _ in 0..steps_per_frame {
            sim.step(&inputs);
        }
    }
    // Turn and move the filmed part so that its middle is where the scene wants it.
    let (lo, hi) = chains.iter().fold(
        (Vec2::repeat(f64::MAX), Vec2::repeat(f64::MIN)),
        |(lo, hi), c| {
            let ends = [c.head_m, c.link_centre_world_m(2)];
            (
                ends.iter().fold(lo, |a, p| a.inf(p)),
                ends.iter().fold(hi, |a, p| a.sup(p)),
            )
        },
    );
    let middle = chains
        .get(chains.len() / 2)
        .map_or(0.0, |c| c.links[0].angle_rad);
    let yaw = scene.heading_rad - middle;
    let (s, c) = yaw.sin_cos();
    let turn = |v: Vec2| Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y);
    let origin = scene.centre_m - turn((lo + hi) / 2.0);
    Ok(chains
        .iter()
        .enumerate()
        .map(|(i, chain)| TruthSample {
            time_s: i as f64 * frame_s,
            truth: FishTruth::from_chain(chain, origin, yaw),
            disturbance: None,
        })
        .collect())
}
