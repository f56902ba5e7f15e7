//! What the fish can still do at a speed, from the model (docs/navigation.md, "the geofence"):
//! how far a glide carries it once the tail stops (the servos brought to neutral, as E-STOP
//! does), and the radius of its tightest turn. Swum once for a gait, before a run; the
//! geofence then reads them at the measured speed.

use crate::control::geofence::Manoeuvre;
use crate::model::gait::GaitError;
use crate::model::{
    Fish, FishModel, HydroModel, PrescribedCommand, ServoModel, StepInputs, SwimSettings,
};
use crate::sim::simulation::Simulation;

/// The glide ends below this speed (m/s): a fish drifting slower is stopped for the fence.
pub const GLIDE_STOPPED_M_S: f64 = 0.02;
/// How long the swims last (s): the straight and the turn to settle, the glide to end.
const SETTLE_S: f64 = 24.0;
const GLIDE_MAX_S: f64 = 40.0;

/// The glide's distance against the speed it starts from, and the tightest turn.
#[derive(Clone, Debug, PartialEq)]
pub struct ManoeuvreTable {
    /// `(speed (m/s), distance to a stop (m))`, speed falling.
    glide: Vec<(f64, f64)>,
    /// The steady speed the gait swims at (m/s).
    pub cruise_m_s: f64,
    /// The steady turn's radius at the largest bias (m).
    pub turn_radius_m: f64,
    /// The steering's time constant (s).
    pub steering_time_constant_s: f64,
}

impl ManoeuvreTable {
    /// Swims `settings` straight until steady, then glides with the joints commanded to
    /// neutral; and swims it again at `max_bias_rad` until the turn is steady.
    pub fn swim(
        fish: &Fish,
        settings: &SwimSettings,
        hydro: HydroModel,
        servo: ServoModel,
        max_bias_rad: f64,
    ) -> Result<Self, GaitError> {
        let dt = crate::sim::run::batch_dt_s(fish, settings);
        let model = FishModel::new(fish.clone(), hydro, servo);
        let mut sim = Simulation::new(model.clone(), settings.shape(), dt)?;
        let straight = StepInputs::gait(settings.frequency_hz, 0.0);
        let mut last = sim.step(&straight);
        while sim.time_s() < SETTLE_S {
            last = sim.step(&straight);
        }
        // The cruise speed over the last beat: the centre of mass's mean speed.
        let beat_s = 1.0 / settings.frequency_hz.max(0.1);
        let from = last.centre_of_mass_m;
        let t0 = sim.time_s();
        while sim.time_s() < t0 + beat_s {
            last = sim.step(&straight);
        }
        let cruise = (last.centre_of_mass_m - from).norm() / (sim.time_s() - t0);
        // The glide.
        let neutral = StepInputs {
            prescribed: Some(PrescribedCommand {
                angle_rad: [0.0; 2],
                rate_rad_s: [0.0; 2],
            }),
            ..StepInputs::gait(settings.frequency_hz, 0.0)
        };
        let mut path: Vec<(f64, f64)> = Vec::new();
        let mut travelled = 0.0;
        let mut previous = last.centre_of_mass_m;
        let glide_start = sim.time_s();
        // The speed over a sliding tenth of a second (the joints' settling shakes the body).
        let mut history: std::collections::VecDeque<(f64, crate::model::Vec2)> =
            std::collections::VecDeque::new();
        while sim.time_s() < glide_start + GLIDE_MAX_S {
            let s = sim.step(&neutral);
            travelled += (s.centre_of_mass_m - previous).norm();
            previous = s.centre_of_mass_m;
            history.push_back((s.time_s, s.centre_of_mass_m));
            while history.len() > 2 && history[0].0 < s.time_s - 0.1 {
                history.pop_front();
            }
            let (ta, pa) = history[0];
            let speed = if s.time_s > ta {
                (s.centre_of_mass_m - pa).norm() / (s.time_s - ta)
            } else {
                cruise
            };
            path.push((speed.max(0.0), travelled));
            if speed < GLIDE_STOPPED_M_S && s.time_s > glide_start + 0.5 {
                break;
            }
        }
        let total = travelled;
        // Distance left from the first moment at each speed, speed falling.
        let mut glide: Vec<(f64, f64)> = Vec::new();
        let mut lowest = f64::INFINITY;
        for (speed, at) in path {
            if speed < lowest {
                lowest = speed;
                glide.push((speed, total - at));
            }
        }
        glide.insert(0, (cruise.max(glide.first().map_or(0.0, |g| g.0)), total));
        // The turn.
        let mut sim = Simulation::new(model, settings.shape(), dt)?;
        let turning = StepInputs::gait(settings.frequency_hz, max_bias_rad);
        while sim.time_s() < SETTLE_S {
            sim.step(&turning);
        }
        let a = sim.step(&turning);
        let mut distance = 0.0;
        let mut p = a.centre_of_mass_m;
        let mut b = a;
        while sim.time_s() < SETTLE_S + 4.0 * beat_s.max(2.0) {
            b = sim.step(&turning);
            distance += (b.centre_of_mass_m - p).norm();
            p = b.centre_of_mass_m;
        }
        let turned = (b.heading_rad - a.heading_rad).abs();
        let turn_radius_m = if turned > 1e-6 {
            distance / turned
        } else {
            f64::INFINITY
        };
        Ok(Self {
            glide,
            cruise_m_s: cruise,
            turn_radius_m,
            steering_time_constant_s: fish.steering.time_constant_s,
        })
    }

    /// The glide's distance from `speed_m_s` (m): read off the swum glide, and beyond its
    /// start (a fish faster than the gait's cruise) grown in proportion to the speed.
    pub fn stopping_m(&self, speed_m_s: f64) -> f64 {
        let Some(&(top, top_d)) = self.glide.first() else {
            return 0.0;
        };
        if speed_m_s <= GLIDE_STOPPED_M_S {
            return 0.0;
        }
        if speed_m_s >= top {
            return top_d * speed_m_s / top.max(1e-9);
        }
        // The glide's speeds fall: find the pair about the speed.
        let i = self.glide.partition_point(|(s, _)| *s > speed_m_s);
        let (s0, d0) = self.glide[i.saturating_sub(1)];
        let (s1, d1) = self.glide[i.min(self.glide.len() - 1)];
        if (s0 - s1).abs() < 1e-12 {
            return d0;
        }
        d1 + (d0 - d1) * (speed_m_s - s1) / (s0 - s1)
    }

    /// What the fish can do at `speed_m_s` with the measurement `latency_s` old.
    pub fn at(&self, speed_m_s: f64, latency_s: f64) -> Manoeuvre {
        Manoeuvre {
            reaction_m: speed_m_s * (self.steering_time_constant_s + latency_s),
            turn_radius_m: self.turn_radius_m,
        }
    }
}
