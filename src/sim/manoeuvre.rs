//! What the fish can still do at a speed, from the model (docs/navigation.md, "the geofence"):
//! how far a glide carries it once the tail stops (the servos brought to neutral, as E-STOP
//! does), the radius of its tightest turn, and the geofence's escape turns (that turn
//! commanded from rest and from the swims at several biases, each summed up as the circle it
//! settles on and how far the nose strays from its centre on the way). Swum once for a gait,
//! before a run; the geofence then reads them at the measured speed and bias.

use crate::control::geofence::{Escape, EscapeRow, EscapeTable};
use crate::model::gait::GaitError;
use crate::model::{
    Fish, FishModel, HydroModel, PrescribedCommand, ServoModel, StepInputs, SwimSettings,
};
use crate::sim::simulation::Simulation;

use crate::control::geofence::GLIDE_STOPPED_M_S;
/// The biases the escapes are swum from, as shares of the fence's bias (positive toward the
/// escape's side).
const ESCAPE_START_BIASES: [f64; 5] = [-1.0, -0.5, 0.0, 0.5, 1.0];
/// When the escapes are commanded in each swim from rest (s): the standing start, the
/// acceleration, and the steady swim.
const ESCAPE_START_TIMES_S: &[f64] = &[0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 9.0, SETTLE_S];
/// How long the swims last (s): the straight and the turn to settle, the glide to end.
const SETTLE_S: f64 = 24.0;
const GLIDE_MAX_S: f64 = 40.0;

/// The glide's distance against the speed it starts from, and the tightest turn.
#[derive(Clone, Debug, PartialEq)]
pub struct ManoeuvreTable {
    /// The steady speed the gait swims at (m/s).
    pub cruise_m_s: f64,
    /// The steady turn's radius at the largest bias (m).
    pub turn_radius_m: f64,
    /// The escape turns at the fence's bias and the glide, for the geofence.
    pub escapes: EscapeTable,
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
            prescribed: Some(PrescribedCommand::held([0.0; 2])),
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
        let mut sim = Simulation::new(model.clone(), settings.shape(), dt)?;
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
        let rows = ESCAPE_START_BIASES
            .iter()
            .map(|share| {
                let mut sim = Simulation::new(model.clone(), settings.shape(), dt)?;
                escape_row(&mut sim, settings, share * max_bias_rad, max_bias_rad)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            cruise_m_s: cruise,
            turn_radius_m,
            escapes: EscapeTable {
                rows,
                steering_time_constant_s: fish.steering.time_constant_s,
                glide,
            },
        })
    }

    /// The glide's distance from `speed_m_s` (m): see [`EscapeTable::stopping_m`].
    pub fn stopping_m(&self, speed_m_s: f64) -> f64 {
        self.escapes.stopping_m(speed_m_s)
    }
}

/// The escapes from the swims at `bias_rad`: the fish started from rest at that bias, and
/// the escape (`escape_bias_rad`, to the left) commanded after each of
/// [`ESCAPE_START_TIMES_S`], each from a copy of the one swim.
fn escape_row(
    sim: &mut Simulation,
    settings: &SwimSettings,
    bias_rad: f64,
    escape_bias_rad: f64,
) -> Result<EscapeRow, GaitError> {
    let beat_s = 1.0 / settings.frequency_hz.max(0.1);
    let swim = StepInputs::gait(settings.frequency_hz, bias_rad);
    let mut heads: std::collections::VecDeque<(f64, crate::model::Vec2)> = Default::default();
    heads.push_back((sim.time_s(), sim.state().head_m));
    let mut by_speed = Vec::new();
    for &start_s in ESCAPE_START_TIMES_S {
        while sim.time_s() < start_s - 1e-9 {
            sim.step(&swim);
            heads.push_back((sim.time_s(), sim.state().head_m));
            while heads.len() > 2 && heads[1].0 <= sim.time_s() - beat_s {
                heads.pop_front();
            }
        }
        // The speed as the guidance measures it: the chord over the last beat.
        let speed = match (heads.front(), heads.back()) {
            (Some(&(t0, p0)), Some(&(t1, p1))) if t1 > t0 + 1e-9 => (p1 - p0).norm() / (t1 - t0),
            _ => 0.0,
        };
        by_speed.push((
            speed,
            swim_escape(&mut sim.clone(), settings, escape_bias_rad),
        ));
    }
    by_speed.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(EscapeRow { bias_rad, by_speed })
}

/// Commands `escape_bias_rad` (to the left) from the fish as `sim` has it and holds it until
/// the turn is steady, then round one more whole turn. The circle's centre is fitted to the
/// head's path over that last turn; the reach is the nose's farthest from it over the whole
/// swim from the command on.
fn swim_escape(sim: &mut Simulation, settings: &SwimSettings, escape_bias_rad: f64) -> Escape {
    let nose_ahead_m = 0.5 * sim.model.fish.links[0].length_m;
    let s0 = *sim.state();
    let turning = StepInputs::gait(settings.frequency_hz, escape_bias_rad);
    let nose = |s: &crate::model::State| {
        s.head_m + crate::model::Vec2::new(s.heading_rad.cos(), s.heading_rad.sin()) * nose_ahead_m
    };
    let mut noses = vec![nose(&s0)];
    // Until the turn is steady: eight steering time constants, at least a quarter turn.
    let t_start = sim.time_s();
    let settle_until = t_start + 8.0 * sim.model.fish.steering.time_constant_s;
    while sim.time_s() < settle_until
        || (sim.state().heading_rad - s0.heading_rad) < std::f64::consts::FRAC_PI_2
    {
        sim.step(&turning);
        noses.push(nose(sim.state()));
        if sim.time_s() > t_start + GLIDE_MAX_S {
            break;
        }
    }
    let h1 = sim.state().heading_rad;
    let mut heads = Vec::new();
    while sim.state().heading_rad - h1 < std::f64::consts::TAU
        && sim.time_s() < t_start + 2.0 * GLIDE_MAX_S
    {
        sim.step(&turning);
        heads.push(sim.state().head_m);
        noses.push(nose(sim.state()));
    }
    let centre = fit_circle_centre(&heads);
    let d = centre - s0.head_m;
    let dir = crate::model::Vec2::new(s0.heading_rad.cos(), s0.heading_rad.sin());
    let left = crate::model::Vec2::new(-dir.y, dir.x);
    let reach = noses
        .iter()
        .map(|n| (n - centre).norm())
        .fold(0.0, f64::max);
    Escape {
        centre_ahead_m: d.dot(&dir),
        centre_aside_m: d.dot(&left),
        reach_m: reach,
    }
}

/// The centre of the circle through `points` in least squares (the algebraic fit:
/// `x^2 + y^2 + D x + E y + F = 0`, linear in `D, E, F`).
fn fit_circle_centre(points: &[crate::model::Vec2]) -> crate::model::Vec2 {
    let mut a = nalgebra::Matrix3::<f64>::zeros();
    let mut b = nalgebra::Vector3::<f64>::zeros();
    for p in points {
        let row = nalgebra::Vector3::new(p.x, p.y, 1.0);
        a += row * row.transpose();
        b -= row * (p.x * p.x + p.y * p.y);
    }
    match a.lu().solve(&b) {
        Some(x) => crate::model::Vec2::new(-0.5 * x[0], -0.5 * x[1]),
        None => points
            .first()
            .copied()
            .unwrap_or_else(crate::model::Vec2::zeros),
    }
}
