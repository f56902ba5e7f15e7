//! The synthetic camera in the loop, at the level of the pose it measures
//! (docs/navigation.md): frames at a rate, each the head's true centre and heading with noise,
//! delivered some frames late, a share of them lost, and none at all while the tracking is
//! cut. What the controllers at the tank see of a real camera, for the dry runs and the
//! tests. Seeded: the same run for the same seed.

use crate::control::guidance::Fix;
use crate::model::Vec2;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::collections::VecDeque;

/// The camera's figures.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PoseCameraSpec {
    pub fps: f64,
    /// Per coordinate (m) and on the heading (rad), standard deviations.
    pub noise_m: f64,
    pub heading_noise_rad: f64,
    /// Frames between a frame's exposure and its pose reaching the controller.
    pub latency_frames: u32,
    /// The share of frames lost (0 to 1).
    pub lost_fraction: f64,
    /// No pose at all over `[from, to)` (s): the tracking cut.
    pub cut_s: Option<(f64, f64)>,
    pub seed: u64,
}

impl Default for PoseCameraSpec {
    /// The tank camera: 30 fps, 1 mm and 0.3 degrees of noise, two frames of
    /// latency, 5 % of frames lost.
    fn default() -> Self {
        Self {
            fps: 30.0,
            noise_m: 1e-3,
            heading_noise_rad: 0.3f64.to_radians(),
            latency_frames: 2,
            lost_fraction: 0.05,
            cut_s: None,
            seed: 1,
        }
    }
}

impl PoseCameraSpec {
    /// How old a pose is when it arrives (s).
    pub fn latency_s(&self) -> f64 {
        self.latency_frames as f64 / self.fps
    }
}

/// The camera's state.
pub struct PoseCamera {
    pub spec: PoseCameraSpec,
    rng: StdRng,
    next_frame_s: f64,
    /// Poses exposed and not yet delivered: `(delivered at (s), pose)`.
    pending: VecDeque<(f64, Fix)>,
}

fn normal(rng: &mut StdRng) -> f64 {
    // Box-Muller.
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl PoseCamera {
    pub fn new(spec: PoseCameraSpec) -> Self {
        Self {
            rng: StdRng::seed_from_u64(spec.seed),
            spec,
            next_frame_s: 0.0,
            pending: VecDeque::new(),
        }
    }

    /// At `time_s` the fish's head is at `head_m` heading `heading_rad`: a frame is exposed
    /// if one is due, and the newest pose delivered by now (if any) is returned, stamped with
    /// its exposure's time.
    pub fn observe(&mut self, time_s: f64, head_m: Vec2, heading_rad: f64) -> Option<Fix> {
        let frame_s = 1.0 / self.spec.fps;
        while self.next_frame_s <= time_s + 1e-9 {
            let t = self.next_frame_s;
            self.next_frame_s += frame_s;
            let cut = self.spec.cut_s.is_some_and(|(a, b)| t >= a && t < b);
            let lost = self.rng.random::<f64>() < self.spec.lost_fraction;
            let noise = [
                normal(&mut self.rng),
                normal(&mut self.rng),
                normal(&mut self.rng),
            ];
            if cut || lost {
                continue;
            }
            self.pending.push_back((
                t + self.spec.latency_s(),
                Fix {
                    time_s: t,
                    head_m: head_m + Vec2::new(noise[0], noise[1]) * self.spec.noise_m,
                    // Wrapped to (-180, 180] degrees, as a camera measures it.
                    heading_rad: crate::model::angle::wrap_angle(
                        heading_rad + noise[2] * self.spec.heading_noise_rad,
                    ),
                },
            ));
        }
        let mut newest = None;
        while self
            .pending
            .front()
            .is_some_and(|(at, _)| *at <= time_s + 1e-9)
        {
            newest = self.pending.pop_front().map(|(_, f)| f);
        }
        newest
    }
}
