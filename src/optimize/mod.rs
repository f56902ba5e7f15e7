//! `robofish optimize`: the gait that does best under the servos' limits, found on the simulator
//! (docs/optimize.md). The paper ends on the need for "a compromise / optimization" of TBF,
//! amplitude and wavelength; this searches those and the envelope ratio within the fish file's
//! operator limits, for the fastest swimming, the cheapest at a speed, or the front between.

pub mod evaluate;
pub mod output;
pub mod search;

use crate::model::{Fish, GaitShape, SwimSettings};
use crate::study::{Grid, study_points};
pub use evaluate::{Binding, Constraints, Evaluated, Figures, SearchSpace};
pub use search::Goal;
use search::{Archive, Search, ranked};
use serde::Serialize;

/// What `robofish optimize` looks for.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Objective {
    /// The fastest steady swimming.
    Speed,
    /// The lowest cost of transport at a speed (m/s) or faster.
    Cot { speed_m_s: f64 },
    /// The front of speed against cost of transport: the fastest gait and the cheapest at
    /// four speeds below it.
    SpeedAtCot,
}

/// A search, as asked for.
#[derive(Clone, Debug)]
pub struct OptimizeSpec {
    pub fish: Fish,
    pub space: SearchSpace,
    pub objective: Objective,
    pub constraints: Constraints,
    /// Candidates to swim, in all.
    pub budget: usize,
    pub seed: u64,
    /// The live simulator's step: each winner is swum again at it before it is returned.
    pub live_dt_s: f64,
}

/// A gait the search returns.
#[derive(Clone, Debug, Serialize)]
pub struct Winner {
    /// What it won: "fastest", or "cheapest at 0.40 m/s".
    pub label: String,
    pub goal: Goal,
    /// Its figures at the live step (the batch step's are in the archive).
    pub evaluated: Evaluated,
    pub binding: Vec<Binding>,
    /// When the best candidates all failed at the live step by a hair (a constraint binds),
    /// how the best was moved into what passes there: said beside the winner.
    pub moved: Option<String>,
}

/// The best point of `robofish study`'s grid under the same constraints, for comparison.
#[derive(Clone, Debug, Serialize)]
pub struct GridBest {
    pub label: String,
    pub evaluated: Evaluated,
    /// Grid points inside the search box that were swum.
    pub points: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct OptimizeOutcome {
    pub winners: Vec<Winner>,
    /// Every candidate swum, with the phase of the search that asked for it.
    pub archive: Vec<(String, Evaluated)>,
    /// The feasible candidates no other beats in both speed and cost of transport, by speed.
    pub front: Vec<Evaluated>,
    pub grid: Vec<GridBest>,
    pub objective: Objective,
    pub constraints: Constraints,
    pub space: SearchSpace,
    pub seed: u64,
    pub budget: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    #[error(
        "nothing feasible: none of the {swum} gaits swum within the operator's limits keeps {what}; \
         the closest was TBF {:.2} Hz, amplitude {:.3} BL, wavelength {:.2} m, envelope {:.3} \
         ({}); relax the limits in the fish file, or try --constraints none",
        closest.settings.frequency_hz,
        closest.settings.tail_amplitude_bl,
        closest.settings.wavelength_m,
        closest.settings.envelope_ratio,
        describe(closest)
    )]
    NothingFeasible {
        swum: usize,
        what: String,
        closest: Box<Evaluated>,
    },
    #[error(
        "the best {tried} candidates all failed when swum again at the live step, and so did \
         the first moved along its frequency by up to 20 %: the first at TBF {:.3} Hz, \
         amplitude {:.4} BL, wavelength {:.3} m ({})",
        first.settings.frequency_hz,
        first.settings.tail_amplitude_bl,
        first.settings.wavelength_m,
        describe(first)
    )]
    Unverified { tried: usize, first: Box<Evaluated> },
    #[error("the search itself failed: {0}")]
    Search(String),
}

fn describe(e: &Evaluated) -> String {
    match (&e.figures, &e.refused) {
        (Some(f), _) => format!(
            "{:.3} m/s, commanded rate {:.0} % of the servo's top speed, at the motor's torque \
             limit {:.0} % of the time",
            f.speed_m_s,
            100.0 * f.command_rate_ratio,
            100.0 * f.torque_limited_share
        ),
        (None, Some(why)) => why.clone(),
        (None, None) => "not swum".into(),
    }
}

impl OptimizeSpec {
    fn what(&self, goal: Goal) -> String {
        let limits = match self.constraints {
            Constraints::Servo => {
                "the commanded joint rate within the servo's top speed, the torque limited by the motor"
            }
            Constraints::None => "a wave the chord fit can follow",
        };
        match goal {
            Goal::Fastest => limits.to_string(),
            Goal::Cheapest { speed_m_s } => format!("{limits} at {speed_m_s} m/s or faster"),
        }
    }

    /// The winner for `goal` among what `archive` holds: the best acceptable point that stays
    /// acceptable when swum again at the live step.
    fn winner(
        &self,
        archive: &Archive,
        goal: Goal,
        label: String,
    ) -> Result<Winner, OptimizeError> {
        let all = archive.sorted();
        let candidates = ranked(goal, self.constraints, all.iter().map(|(_, e)| e));
        let speed = match goal {
            Goal::Cheapest { speed_m_s } => Some(speed_m_s),
            Goal::Fastest => None,
        };
        let won = |live: Evaluated, moved: Option<String>| Winner {
            label: label.clone(),
            goal,
            binding: evaluate::binding(&self.fish, &self.space, &live, self.constraints, speed),
            evaluated: live,
            moved,
        };
        let mut failed = None;
        for candidate in candidates.iter().take(VERIFIED_CANDIDATES) {
            let settings = evaluate::rounded(candidate.settings);
            let live = evaluate::evaluate(&self.fish, settings, Some(self.live_dt_s));
            if search::acceptable(goal, &live, self.constraints) {
                return Ok(won(live, None));
            }
            failed.get_or_insert(live);
        }
        if let Some(first) = failed {
            if let Some((live, moved)) = self.moved_to_pass(goal, &first) {
                return Ok(won(live, Some(moved)));
            }
            return Err(OptimizeError::Unverified {
                tried: candidates.len().min(VERIFIED_CANDIDATES),
                first: Box::new(first),
            });
        }
        // Nothing acceptable: the candidate that came closest (the lowest penalised cost).
        let closest = all
            .iter()
            .map(|(_, e)| e)
            .min_by(|a, b| {
                search::cost(goal, a, self.constraints).total_cmp(&search::cost(
                    goal,
                    b,
                    self.constraints,
                ))
            })
            .cloned()
            .ok_or_else(|| OptimizeError::Search("nothing was swum".into()))?;
        Err(OptimizeError::NothingFeasible {
            swum: all.len(),
            what: self.what(goal),
            closest: Box::new(closest),
        })
    }
}

impl OptimizeSpec {
    /// The best candidate `first`, which failed at the live step, moved along its frequency
    /// into what passes there: lowered while the servo's rate is what it misses (the fastest
    /// gait of a fish whose servo binds sits on that edge), raised while it is the speed asked
    /// for. The gait found and what was done, or None if no step within the limits passes.
    fn moved_to_pass(&self, goal: Goal, first: &Evaluated) -> Option<(Evaluated, String)> {
        let f0 = first.settings.frequency_hz;
        let (lo, hi) = (self.space.lower[0], self.space.upper[0]);
        let misses_speed = |e: &Evaluated| match goal {
            Goal::Cheapest { speed_m_s } => e.figures.is_some_and(|f| f.speed_m_s < speed_m_s),
            Goal::Fastest => false,
        };
        let direction = if first.feasible(self.constraints) && misses_speed(first) {
            1.0
        } else {
            -1.0
        };
        for k in 1..=MOVE_STEPS {
            let mut settings = first.settings;
            settings.frequency_hz = (f0 * (1.0 + direction * MOVE_STEP * k as f64)).clamp(lo, hi);
            let settings = evaluate::rounded(settings);
            let live = evaluate::evaluate(&self.fish, settings, Some(self.live_dt_s));
            if search::acceptable(goal, &live, self.constraints) {
                let why = match first.figures {
                    Some(f) if !first.feasible(self.constraints) => format!(
                        "asked {:.1} % of the servo's top speed",
                        100.0 * f.command_rate_ratio
                    ),
                    Some(f) => format!("swam {:.4} m/s", f.speed_m_s),
                    None => first.refused.clone().unwrap_or_default(),
                };
                let moved = format!(
                    "the search's best, swum again at the live step, {why}: its TBF moved from \
                     {f0:.3} to {:.3} Hz ({:+.1} %) to pass",
                    settings.frequency_hz,
                    100.0 * (settings.frequency_hz / f0 - 1.0)
                );
                return Some((live, moved));
            }
            if settings.frequency_hz <= lo || settings.frequency_hz >= hi {
                break;
            }
        }
        None
    }
}

/// How far a winner that fails at the live step is moved along its frequency, a step at a
/// time: 0.5 % a step, up to 20 %.
const MOVE_STEP: f64 = 0.005;
const MOVE_STEPS: usize = 40;

/// How many of the best candidates are swum again at the live step before giving up.
pub const VERIFIED_CANDIDATES: usize = 32;

/// The cheapest-at-speed targets of the front, as fractions of the fastest feasible speed.
pub const FRONT_FRACTIONS: [f64; 4] = [0.3, 0.5, 0.7, 0.9];

/// Runs the search; `progress` is called after each candidate.
pub fn optimize(
    spec: &OptimizeSpec,
    progress: &(dyn Fn() + Sync),
) -> Result<OptimizeOutcome, OptimizeError> {
    let archive = Archive::default();
    let search = Search {
        fish: &spec.fish,
        space: spec.space,
        constraints: spec.constraints,
        seed: spec.seed,
        archive: &archive,
        progress,
    };
    let failed = |e: argmin::core::Error| OptimizeError::Search(e.to_string());
    let mut winners = vec![];
    match spec.objective {
        Objective::Speed => {
            search
                .run(Goal::Fastest, spec.budget, "fastest")
                .map_err(failed)?;
            winners.push(spec.winner(&archive, Goal::Fastest, "fastest".into())?);
        }
        Objective::Cot { speed_m_s } => {
            let goal = Goal::Cheapest { speed_m_s };
            search.run(goal, spec.budget, "cheapest").map_err(failed)?;
            winners.push(spec.winner(&archive, goal, format!("cheapest at {speed_m_s} m/s"))?);
        }
        Objective::SpeedAtCot => {
            let share = spec.budget / (1 + FRONT_FRACTIONS.len());
            search
                .run(Goal::Fastest, share, "a fastest")
                .map_err(failed)?;
            let fastest = spec.winner(&archive, Goal::Fastest, "fastest".into())?;
            let top = fastest.evaluated.figures.map_or(0.0, |f| f.speed_m_s);
            winners.push(fastest);
            for (i, fraction) in FRONT_FRACTIONS.into_iter().enumerate() {
                let speed_m_s = round_to(fraction * top, 0.01);
                let goal = Goal::Cheapest { speed_m_s };
                let phase = format!(
                    "{} cheapest at {speed_m_s:.2} m/s",
                    (b'b' + i as u8) as char
                );
                search.run(goal, share, &phase).map_err(failed)?;
                winners.push(spec.winner(
                    &archive,
                    goal,
                    format!("cheapest at {speed_m_s:.2} m/s"),
                )?);
            }
        }
    }
    let all = archive.sorted();
    let front = pareto_front(all.iter().map(|(_, e)| e), spec.constraints);
    let grid = grid_best(spec, &winners);
    Ok(OptimizeOutcome {
        winners,
        archive: all,
        front,
        grid,
        objective: spec.objective,
        constraints: spec.constraints,
        space: spec.space,
        seed: spec.seed,
        budget: spec.budget,
    })
}

fn round_to(x: f64, step: f64) -> f64 {
    (x / step).round() * step
}

/// The feasible points that no other feasible point beats in both speed (higher) and cost of
/// transport (lower), fastest last.
pub fn pareto_front<'e>(
    points: impl IntoIterator<Item = &'e Evaluated>,
    constraints: Constraints,
) -> Vec<Evaluated> {
    let mut ok: Vec<&Evaluated> = points
        .into_iter()
        .filter(|e| e.feasible(constraints))
        .collect();
    // By cost of transport; a point is on the front if it is faster than every cheaper one.
    ok.sort_by(|a, b| {
        let (fa, fb) = (a.figures.unwrap(), b.figures.unwrap());
        fa.cost_of_transport_j_m
            .total_cmp(&fb.cost_of_transport_j_m)
            .then(fb.speed_m_s.total_cmp(&fa.speed_m_s))
    });
    let mut front = vec![];
    let mut fastest = f64::NEG_INFINITY;
    for e in ok {
        let u = e.figures.unwrap().speed_m_s;
        if u > fastest {
            fastest = u;
            front.push(e.clone());
        }
    }
    front
}

/// The points `robofish study` runs (its wavelength sweep at the default TBF), those inside the
/// search box that the chord fit can follow.
pub fn study_grid(fish: &Fish, space: &SearchSpace) -> Vec<SwimSettings> {
    let mut out = study_points(fish, &Grid::full(), fish.default_gait.frequency_hz);
    out.retain(|s| {
        let x = SearchSpace::point(s);
        (0..evaluate::DIMENSIONS).all(|i| x[i] >= space.lower[i] && x[i] <= space.upper[i])
            && GaitShape::new(fish, s.shape()).is_ok()
    });
    out
}

/// The study grid's best point for each winner's goal, swum at the live step.
fn grid_best(spec: &OptimizeSpec, winners: &[Winner]) -> Vec<GridBest> {
    use rayon::prelude::*;
    let points = study_grid(&spec.fish, &spec.space);
    let swum: Vec<Evaluated> = points
        .par_iter()
        .map(|&s| evaluate::evaluate(&spec.fish, s, Some(spec.live_dt_s)))
        .collect();
    winners
        .iter()
        .filter_map(|w| {
            let best = ranked(w.goal, spec.constraints, &swum)
                .first()
                .copied()?
                .clone();
            Some(GridBest {
                label: w.label.clone(),
                evaluated: best,
                points: swum.len(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::FishFile;

    #[test]
    fn a_winner_short_of_the_speed_asked_is_moved_up_its_frequency_until_it_passes() {
        // The batch step's best for "cheapest at U", a hair too slow at the live step: moved
        // up its TBF, in 0.5 % steps, to the first that swims U.
        let file = FishFile::prototype();
        let spec = OptimizeSpec {
            space: SearchSpace::from_limits(&file.limits),
            fish: file.fish.clone(),
            objective: Objective::Cot { speed_m_s: 0.3 },
            constraints: Constraints::Servo,
            budget: 20,
            seed: 1,
            live_dt_s: file.dt_s,
        };
        let settings = crate::model::SwimSettings::defaults(&file.fish);
        let here = evaluate::evaluate(&spec.fish, settings, Some(spec.live_dt_s));
        let speed = here.figures.unwrap().speed_m_s;
        // Asked 1 % faster than it swims.
        let goal = Goal::Cheapest {
            speed_m_s: speed * 1.01,
        };
        assert!(!search::acceptable(goal, &here, spec.constraints));
        let (moved, why) = spec.moved_to_pass(goal, &here).expect("moved");
        assert!(search::acceptable(goal, &moved, spec.constraints));
        let f = moved.settings.frequency_hz;
        assert!(
            f > settings.frequency_hz && f < settings.frequency_hz * 1.05,
            "{f} Hz"
        );
        assert!(why.contains("its TBF moved from 1.000"), "{why}");
    }
}
