//! The search: argmin's particle swarm over the operator's box, the candidates swum in parallel
//! (rayon, through argmin's bulk evaluation), deterministic for a seed. Each objective is a
//! global swarm over the whole box followed by a local swarm in a box a fifth that size around
//! the best point found; constraints enter as penalties, and the winner is the best *feasible*
//! point swum, checked again at the live step before it is returned.

use super::evaluate::{Constraints, DIMENSIONS, Evaluated, SearchSpace, evaluate};
use crate::model::{Fish, SwimSettings};
use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::particleswarm::ParticleSwarm;
use rand::SeedableRng;
use rand::rngs::StdRng;
use serde::Serialize;
use std::collections::HashMap;
use std::sync::Mutex;

/// What to look for.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Goal {
    /// The fastest steady swimming.
    Fastest,
    /// The lowest cost of transport at `speed_m_s` or faster.
    Cheapest { speed_m_s: f64 },
}

/// A candidate that cannot be swum costs more than any that can.
const CANNOT_SWIM: f64 = 1e3;
/// Penalty per unit of constraint violation, in BL/s (speed) and J/m (cost of transport).
const SPEED_PENALTY: f64 = 10.0;
const COT_PENALTY: f64 = 50.0;

/// The penalised cost the swarm minimises.
pub fn cost(goal: Goal, e: &Evaluated, constraints: Constraints) -> f64 {
    let (Some(v), Some(f)) = (e.violation(constraints), e.figures) else {
        return CANNOT_SWIM;
    };
    match goal {
        Goal::Fastest => -f.speed_bl_s + SPEED_PENALTY * v,
        Goal::Cheapest { speed_m_s } => {
            let short = (1.0 - f.speed_m_s / speed_m_s).max(0.0);
            f.cost_of_transport_j_m + COT_PENALTY * (v + short)
        }
    }
}

/// Whether `e` is an acceptable answer to `goal`.
pub fn acceptable(goal: Goal, e: &Evaluated, constraints: Constraints) -> bool {
    e.feasible(constraints)
        && match goal {
            Goal::Fastest => true,
            Goal::Cheapest { speed_m_s } => e.figures.is_some_and(|f| f.speed_m_s >= speed_m_s),
        }
}

/// The archive's contents: each candidate's place by its parameters' bits, and the candidates
/// with the phase that first asked for them.
#[derive(Default)]
struct Swum {
    index: HashMap<[u64; DIMENSIONS], usize>,
    points: Vec<(String, Evaluated)>,
}

/// Every candidate swum so far, once each, with the search phase that first asked for it.
#[derive(Default)]
pub struct Archive {
    points: Mutex<Swum>,
}

impl Archive {
    fn key(s: &SwimSettings) -> [u64; DIMENSIONS] {
        SearchSpace::point(s).map(f64::to_bits)
    }

    /// The evaluation of `s`, swum now unless it was before.
    fn get_or_swim(&self, fish: &Fish, s: SwimSettings, phase: &str) -> Evaluated {
        let key = Self::key(&s);
        {
            let guard = self.points.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(&i) = guard.index.get(&key) {
                return guard.points[i].1.clone();
            }
        }
        let e = evaluate(fish, s, None);
        let mut guard = self.points.lock().unwrap_or_else(|e| e.into_inner());
        if !guard.index.contains_key(&key) {
            let i = guard.points.len();
            guard.index.insert(key, i);
            guard.points.push((phase.to_string(), e.clone()));
        }
        e
    }

    /// Everything swum, sorted (the order of parallel runs is not): by phase, then parameters.
    pub fn sorted(&self) -> Vec<(String, Evaluated)> {
        let guard = self.points.lock().unwrap_or_else(|e| e.into_inner());
        let mut all = guard.points.clone();
        all.sort_by(|a, b| {
            a.0.cmp(&b.0).then_with(|| {
                let (x, y) = (
                    SearchSpace::point(&a.1.settings),
                    SearchSpace::point(&b.1.settings),
                );
                x.iter()
                    .zip(&y)
                    .map(|(p, q)| p.total_cmp(q))
                    .find(|o| o.is_ne())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
        });
        all
    }

    pub fn len(&self) -> usize {
        self.points
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .points
            .len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One objective as argmin sees it.
struct Problem<'a> {
    fish: &'a Fish,
    space: SearchSpace,
    goal: Goal,
    constraints: Constraints,
    archive: &'a Archive,
    phase: String,
    progress: &'a (dyn Fn() + Sync),
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Vec<f64>) -> Result<f64, ArgminError> {
        let s = self.space.settings(x);
        let e = self.archive.get_or_swim(self.fish, s, &self.phase);
        (self.progress)();
        Ok(cost(self.goal, &e, self.constraints))
    }
}

/// Everything one search needs.
pub struct Search<'a> {
    pub fish: &'a Fish,
    pub space: SearchSpace,
    pub constraints: Constraints,
    pub seed: u64,
    pub archive: &'a Archive,
    /// Called after each candidate.
    pub progress: &'a (dyn Fn() + Sync),
}

/// A swarm of `particles` over `space` for `evaluations` candidates in all.
fn swarm(
    search: &Search,
    goal: Goal,
    space: SearchSpace,
    evaluations: usize,
    seed: u64,
    phase: &str,
) -> Result<(), ArgminError> {
    let particles = (evaluations / 8).clamp(6, 24);
    let iterations = (evaluations / particles).saturating_sub(1).max(1) as u64;
    let problem = Problem {
        fish: search.fish,
        space,
        goal,
        constraints: search.constraints,
        archive: search.archive,
        phase: phase.to_string(),
        progress: search.progress,
    };
    let solver = ParticleSwarm::new((space.lower.to_vec(), space.upper.to_vec()), particles)
        .with_rng_generator(StdRng::seed_from_u64(seed));
    Executor::new(problem, solver)
        .configure(|state| state.max_iters(iterations))
        .run()?;
    Ok(())
}

/// The best acceptable point among `points` for `goal`, best first.
pub fn ranked<'e>(
    goal: Goal,
    constraints: Constraints,
    points: impl IntoIterator<Item = &'e Evaluated>,
) -> Vec<&'e Evaluated> {
    let mut ok: Vec<&Evaluated> = points
        .into_iter()
        .filter(|e| acceptable(goal, e, constraints))
        .collect();
    ok.sort_by(|a, b| cost(goal, a, constraints).total_cmp(&cost(goal, b, constraints)));
    ok
}

impl Search<'_> {
    /// Searches for `goal` with `evaluations` candidates (a global swarm, then a local one),
    /// and returns the acceptable points swum so far, best first.
    pub fn run(&self, goal: Goal, evaluations: usize, phase: &str) -> Result<(), ArgminError> {
        let global = evaluations * 3 / 5;
        swarm(
            self,
            goal,
            self.space,
            global,
            self.seed,
            &format!("{phase} 1 global"),
        )?;
        let all = self.archive.sorted();
        let Some(best) = ranked(goal, self.constraints, all.iter().map(|(_, e)| e))
            .first()
            .map(|e| SearchSpace::point(&e.settings))
        else {
            // Nothing acceptable yet: the rest of the budget goes to a second global swarm.
            return swarm(
                self,
                goal,
                self.space,
                evaluations - global,
                self.seed.wrapping_add(1),
                &format!("{phase} 2 global"),
            );
        };
        let mut local = self.space;
        for i in 0..DIMENSIONS {
            let half = 0.1 * (self.space.upper[i] - self.space.lower[i]);
            local.lower[i] = (best[i] - half).max(self.space.lower[i]);
            local.upper[i] = (best[i] + half).min(self.space.upper[i]);
        }
        swarm(
            self,
            goal,
            local,
            evaluations - global,
            self.seed.wrapping_add(1),
            &format!("{phase} 2 local"),
        )
    }
}
