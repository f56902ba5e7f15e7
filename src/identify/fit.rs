//! The fit: a particle swarm over the coefficients' bounds for a start (argmin's, on a share of
//! the windows), then Levenberg-Marquardt on all of them in the coefficients' internal
//! coordinates (logarithms of the scales, the delay as is), kept within the bounds; the
//! covariance from the Jacobian at the optimum, and the spread when one run (or, from a single
//! run, one block of its windows) is left out.

use super::coefficients::{Candidate, Coefficient, internal_bounds};
use super::run_data::RunData;
use super::shooting::{Joints, StartProjection, Swimmer, Window, swum};

/// The windows' plain residuals and the joints each started from.
type Swum = (Vec<Vec<f64>>, Vec<Option<Joints>>);
use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::particleswarm::ParticleSwarm;
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rayon::prelude::*;

/// How the fit runs.
#[derive(Clone, Debug)]
pub struct FitSettings {
    /// Candidates the swarm tries before Levenberg-Marquardt (0: start from the fish file).
    pub global_evaluations: usize,
    /// The swarm's seed (the same result for the same seed).
    pub seed: u64,
    /// Levenberg-Marquardt's iterations at most.
    pub max_iterations: usize,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            global_evaluations: 0,
            seed: 1,
            max_iterations: 40,
        }
    }
}

/// What a fit found.
#[derive(Clone, Debug)]
pub struct Fit {
    pub fitted: Vec<Coefficient>,
    /// The fish file's values and the camera delay it started from.
    pub nominal: Candidate,
    /// The best values.
    pub best: Candidate,
    /// Internal coordinates of `best`, and their covariance from the Jacobian, scaled by the
    /// residuals' variance.
    pub x: Vec<f64>,
    pub covariance: DMatrix<f64>,
    /// The same covariance robust to residuals that are correlated within a window (each
    /// window's gradient its own draw: a shooting window's errors grow along it, and a model
    /// that is off by a little is off alike at neighbouring frames), which `covariance`, from
    /// white residuals, understates.
    pub covariance_by_window: DMatrix<f64>,
    /// The internal coordinates with each run (or block) left out in turn, one Gauss-Newton
    /// step from the optimum.
    pub left_out: Vec<(String, Vec<f64>)>,
    /// Residual RMS (m) at the start and at the optimum, and how many residuals.
    pub start_rms_m: f64,
    pub rms_m: f64,
    pub residual_count: usize,
    /// Each window's residuals at the optimum.
    pub window_residuals: Vec<Vec<f64>>,
    pub iterations: usize,
    pub evaluations: usize,
    /// Every start descended from, in order, with its end's residual RMS (m); the one kept is
    /// `starts[won]`.
    pub starts: Vec<StartTried>,
    pub won: usize,
}

/// One start of Levenberg-Marquardt and where it ended.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StartTried {
    /// `the fish file's values`, `the swarm's best`, `perturbed 1`, ...
    pub from: String,
    pub rms_m: f64,
    /// Whether the cost rose on the way (a refreshed projection of the starts raised it).
    pub cost_rose: bool,
    /// Whether the model check flagged its end.
    pub flagged: bool,
}

/// How many perturbed starts a suspect fit tries, and how far they lie from the best so far
/// in the fit's coordinates (the logarithm of each scale: 0.25 is 28 % up or 22 % down; the
/// delay in seconds, scaled to its range).
const RESTARTS: usize = 4;
const RESTART_SPREAD: f64 = 0.25;

/// Why a fit could not run.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    #[error(
        "the runs give no window to fit (each needs {window_s} s measured with frames about its start)"
    )]
    NoWindows { window_s: f64 },
    #[error("the fit has fewer residuals ({residuals}) than coefficients to fit ({fitted})")]
    TooFew { residuals: usize, fitted: usize },
    #[error("the fish's gait: {0}")]
    Gait(#[from] crate::model::gait::GaitError),
    #[error("the particle swarm: {0}")]
    Swarm(String),
}

fn flat(r: &[Vec<f64>]) -> DVector<f64> {
    DVector::from_iterator(r.iter().map(Vec::len).sum(), r.iter().flatten().copied())
}

fn rms(r: &DVector<f64>) -> f64 {
    (r.norm_squared() / r.len().max(1) as f64).sqrt()
}

#[derive(Clone, Copy)]
struct Problem<'a> {
    swimmer: &'a Swimmer,
    nominal: &'a Candidate,
    fitted: &'a [Coefficient],
    runs: &'a [RunData],
    windows: &'a [Window],
    projection: &'a StartProjection,
}

impl Problem<'_> {
    /// The windows' residuals with their starts' part taken out.
    fn residuals(&self, x: &[f64]) -> Vec<Vec<f64>> {
        let mut r = self.plain(x).0;
        self.projection.project(&mut r);
        r
    }

    fn plain(&self, x: &[f64]) -> Swum {
        let candidate = self.nominal.with_internal(self.fitted, x);
        let windows = self.projection.applied(self.windows);
        swum(self.swimmer, &candidate, self.runs, &windows)
    }

    /// The starts' projection at `x`, and the residuals under it.
    fn refreshed(&self, x: &[f64]) -> (StartProjection, Vec<Vec<f64>>) {
        self.refreshed_from(x, self.plain(x))
    }

    /// The same, from the plain residuals at `x` already swum under this problem's
    /// projection: the starts moved and the sensitivities taken there, and the windows swum
    /// again from the new starts.
    fn refreshed_from(&self, x: &[f64], (base, joints): Swum) -> (StartProjection, Vec<Vec<f64>>) {
        let candidate = self.nominal.with_internal(self.fitted, x);
        let windows = self.projection.applied(self.windows);
        let projection = StartProjection::at(
            self.swimmer,
            &candidate,
            self.runs,
            &windows,
            (&base, &joints),
        );
        let mut moved = under(*self, &projection).plain(x).0;
        projection.project(&mut moved);
        (projection, moved)
    }

    /// The Jacobian by central differences (the fit's valleys are long and shallow, and a
    /// forward difference's error in the gradient along them stops Levenberg-Marquardt short of
    /// the minimum), one column per coefficient, the columns in parallel (and each column's
    /// windows in parallel within it). At a bound the difference is one-sided, inwards.
    fn jacobian(&self, x: &[f64], r: &DVector<f64>, bounds: &[(f64, f64)]) -> DMatrix<f64> {
        let columns: Vec<DVector<f64>> = (0..x.len())
            .into_par_iter()
            .map(|k| {
                let step = self.fitted[k].finite_difference_step();
                let at = |h: f64| {
                    let mut xk = x.to_vec();
                    xk[k] += h;
                    flat(&self.residuals(&xk))
                };
                let (up, down) = (x[k] + step <= bounds[k].1, x[k] - step >= bounds[k].0);
                match (up, down) {
                    (true, true) => (at(step) - at(-step)) / (2.0 * step),
                    (true, false) => (at(step) - r) / step,
                    _ => (r - at(-step)) / step,
                }
            })
            .collect();
        DMatrix::from_columns(&columns)
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Vec<f64>) -> Result<f64, ArgminError> {
        Ok(flat(&self.residuals(x)).norm_squared())
    }
}

/// Where a descent ended.
struct Descent {
    x: Vec<f64>,
    r: DVector<f64>,
    projection: StartProjection,
    jacobian: DMatrix<f64>,
    iterations: usize,
    evaluations: usize,
    /// Whether the cost rose from one iteration to the next (the refreshed projection).
    cost_rose: bool,
}

/// `base` with the starts' projection `p`.
fn under<'b>(base: Problem<'b>, p: &'b StartProjection) -> Problem<'b> {
    Problem {
        projection: p,
        ..base
    }
}

/// Levenberg-Marquardt from `x`, within `bounds`, in the fit's internal coordinates.
fn descend(
    unprojected: &Problem,
    x: Vec<f64>,
    bounds: &[(f64, f64)],
    max_iterations: usize,
    progress: &(dyn Fn(&str) + Sync),
) -> Descent {
    let mut x = x;
    let (mut projection, r) = unprojected.refreshed(&x);
    let mut r = flat(&r);
    let mut evaluations = 4;
    let mut lambda = 1e-3;
    let mut iterations = 0;
    // The starts' projection is refreshed after each step while that still lowers the cost by
    // more than 1 % (its sensitivities change with the coefficients); then it is held, so that
    // the last steps minimise one cost and stop at its minimum.
    let mut refreshing = true;
    let mut cost_rose = false;
    let mut stopped = "the iteration limit";
    let mut jacobian = under(*unprojected, &projection).jacobian(&x, &r, bounds);
    evaluations += 2 * x.len();
    while iterations < max_iterations && !x.is_empty() {
        iterations += 1;
        let a = jacobian.transpose() * &jacobian;
        let g = jacobian.transpose() * &r;
        let cost = r.norm_squared();
        let mut improved = None;
        while lambda < 1e8 {
            let mut damped = a.clone();
            for k in 0..x.len() {
                damped[(k, k)] += lambda * a[(k, k)].max(1e-12);
            }
            let Some(step) = damped.cholesky().map(|c| c.solve(&(-&g))) else {
                lambda *= 4.0;
                continue;
            };
            let trial: Vec<f64> = x
                .iter()
                .zip(step.iter())
                .zip(bounds)
                .map(|((xi, d), (lo, hi))| (xi + d).clamp(*lo, *hi))
                .collect();
            let plain = under(*unprojected, &projection).plain(&trial);
            let mut projected = plain.0.clone();
            projection.project(&mut projected);
            let rt = flat(&projected);
            evaluations += 1;
            if rt.norm_squared() < cost {
                improved = Some((trial, rt, plain));
                lambda = (lambda / 3.0).max(1e-9);
                break;
            }
            lambda *= 4.0;
        }
        let Some((trial, rt, plain)) = improved else {
            stopped = "no step lowers the cost";
            break;
        };
        // The gain under the projection the step was judged by.
        let gain = (cost - rt.norm_squared()) / cost;
        let moved = trial
            .iter()
            .zip(&x)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        x = trial;
        if refreshing {
            // The starts' sensitivities at the new point, and the residuals under them.
            let (p, rr) = under(*unprojected, &projection).refreshed_from(&x, plain);
            evaluations += 4;
            projection = p;
            r = flat(&rr);
            cost_rose |= r.norm_squared() > cost;
            refreshing = r.norm_squared() < cost * 0.99;
        } else {
            r = rt;
        }
        progress(&format!(
            "iteration {iterations}: residual RMS {:.3} mm",
            1e3 * rms(&r)
        ));
        jacobian = under(*unprojected, &projection).jacobian(&x, &r, bounds);
        evaluations += 2 * x.len();
        if !refreshing && (gain < 1e-6 || moved < 1e-4) {
            stopped = "converged";
            break;
        }
    }
    progress(&format!("stopped after {iterations} iterations: {stopped}"));
    Descent {
        x,
        r,
        projection,
        jacobian,
        iterations,
        evaluations,
        cost_rose,
    }
}

/// Fits `fitted` of `nominal` to `runs` through `windows`: Levenberg-Marquardt from the fish
/// file's values and, with a global start, from the particle swarm's best as well, keeping
/// the better. `progress` hears each stage.
pub fn fit(
    nominal: &Candidate,
    fitted: &[Coefficient],
    runs: &[RunData],
    windows: &[Window],
    settings: &FitSettings,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Fit, FitError> {
    if windows.is_empty() {
        return Err(FitError::NoWindows { window_s: 0.0 });
    }
    let swimmer = Swimmer::new(nominal, runs)?;
    let bounds = internal_bounds(fitted);
    let x0 = nominal.to_internal(fitted);
    let empty = StartProjection::empty();
    let unprojected = Problem {
        swimmer: &swimmer,
        nominal,
        fitted,
        runs,
        windows,
        projection: &empty,
    };
    let (projection0, r0) = unprojected.refreshed(&x0);
    let r0 = flat(&r0);
    let dimensions = fitted.len() + projection0.dimensions();
    if r0.len() <= dimensions {
        return Err(FitError::TooFew {
            residuals: r0.len(),
            fitted: dimensions,
        });
    }
    let start_rms_m = rms(&r0);
    let mut evaluations = 4;
    let mut starts = vec![x0];
    if settings.global_evaluations > 0 && !fitted.is_empty() {
        progress("global start: particle swarm on every fourth window");
        let share: Vec<usize> = (0..windows.len()).step_by(4).collect();
        let share_windows: Vec<Window> = share.iter().map(|&i| windows[i]).collect();
        let share_projection = projection0.select(&share);
        let coarse = Problem {
            windows: &share_windows,
            projection: &share_projection,
            ..unprojected
        };
        let particles = (settings.global_evaluations / 6).clamp(4, 16);
        let iterations = (settings.global_evaluations / particles).max(1) as u64;
        let solver = ParticleSwarm::new(
            (
                bounds.iter().map(|b| b.0).collect(),
                bounds.iter().map(|b| b.1).collect(),
            ),
            particles,
        )
        .with_rng_generator(StdRng::seed_from_u64(settings.seed));
        let result = Executor::new(coarse, solver)
            .configure(|state| state.max_iters(iterations))
            .run()
            .map_err(|e| FitError::Swarm(e.to_string()))?;
        evaluations += particles * (iterations as usize + 1) / 4;
        if let Some(best) = result.state.best_individual.as_ref() {
            starts.push(best.position.clone());
        }
    }
    let names = ["the fish file's values", "the swarm's best"];
    let mut starts: Vec<(String, Vec<f64>)> = starts
        .into_iter()
        .enumerate()
        .map(|(k, x)| (names[k.min(1)].to_string(), x))
        .collect();
    let mut tried: Vec<StartTried> = Vec::new();
    let mut best: Option<(usize, Descent)> = None;
    let mut restarted = false;
    let mut next = 0;
    while next < starts.len() {
        let (from, x) = starts[next].clone();
        progress(&format!("Levenberg-Marquardt from {from}"));
        let d = descend(&unprojected, x, &bounds, settings.max_iterations, progress);
        evaluations += d.evaluations;
        let flagged = {
            let problem = Problem {
                projection: &d.projection,
                ..unprojected
            };
            evaluations += 1;
            super::uncertainty::model_check(&problem.residuals(&d.x), runs, windows).model_error
        };
        tried.push(StartTried {
            from,
            rms_m: rms(&d.r),
            cost_rose: d.cost_rose,
            flagged,
        });
        // Judged each under its own end's projection (the cost the descent minimised).
        if best
            .as_ref()
            .is_none_or(|(_, b)| d.r.norm_squared() < b.r.norm_squared())
        {
            best = Some((next, d));
        }
        next += 1;
        // The restarts end at the first that leaves the best a fit the model check passes:
        // the others would cost as much again to find the same minimum.
        if restarted
            && best
                .as_ref()
                .is_some_and(|(won, _)| !tried[*won].flagged && !tried[*won].cost_rose)
        {
            break;
        }
        // A fit the model check flags, or whose cost rose on the way, may have stopped in a
        // local minimum: once, it is tried again from starts scattered about the best so far.
        if next == starts.len() && !restarted && !fitted.is_empty() {
            let (won, _) = best.as_ref().expect("a start was descended");
            let suspect = tried[*won].flagged || tried.iter().any(|t| t.cost_rose);
            if suspect {
                restarted = true;
                let centre = best.as_ref().map(|(_, b)| b.x.clone()).unwrap_or_default();
                let mut rng = StdRng::seed_from_u64(settings.seed ^ 0x7e57_a475);
                for k in 0..RESTARTS {
                    let x = centre
                        .iter()
                        .zip(&bounds)
                        .map(|(xi, (lo, hi))| {
                            let width = if hi - lo < 2.0 { hi - lo } else { 1.0 };
                            let u: f64 = rand::Rng::random_range(&mut rng, -1.0..1.0);
                            (xi + RESTART_SPREAD * width * u).clamp(*lo, *hi)
                        })
                        .collect();
                    starts.push((format!("perturbed start {}", k + 1), x));
                }
            }
        }
    }
    let (won, best) = best.expect("at least the fish file's start");
    progress(&format!(
        "{} start(s) tried; the best from {}",
        tried.len(),
        tried[won].from
    ));
    let Descent {
        x,
        r,
        projection,
        jacobian,
        iterations,
        ..
    } = best;
    let problem = Problem {
        projection: &projection,
        ..unprojected
    };
    let window_residuals = problem.residuals(&x);
    evaluations += 1;
    let n = r.len();
    let p = x.len();
    let dof = n.saturating_sub(p + projection.dimensions()).max(1);
    let variance = r.norm_squared() / dof as f64;
    // `(J'J)^-1`, the white covariance's and the sandwich's bread alike.
    let unscaled = (jacobian.transpose() * &jacobian)
        .pseudo_inverse(1e-12)
        .unwrap_or_else(|_| DMatrix::from_element(p, p, f64::INFINITY));
    let covariance = &unscaled * variance;
    let covariance_by_window = by_window(windows, &jacobian, &r, &unscaled);
    let left_out = left_out_steps(runs, windows, &jacobian, &r, &x, &bounds);
    Ok(Fit {
        fitted: fitted.to_vec(),
        nominal: nominal.clone(),
        best: nominal.with_internal(fitted, &x),
        x,
        covariance,
        covariance_by_window,
        left_out,
        start_rms_m,
        rms_m: rms(&r),
        residual_count: n,
        window_residuals,
        iterations,
        evaluations,
        starts: tried,
        won,
    })
}

/// Each window's rows in the stacked residuals: `offsets[w]..offsets[w + 1]`.
fn window_rows(windows: &[Window]) -> Vec<usize> {
    let mut offsets = Vec::with_capacity(windows.len() + 1);
    let mut at = 0;
    for w in windows {
        offsets.push(at);
        at += 3 * (w.last - w.first);
    }
    offsets.push(at);
    offsets
}

/// The cluster-robust ("sandwich") covariance with each window a cluster:
/// `I^-1 (sum_w g_w g_w') I^-1 G / (G - 1)`, `g_w = J_w' r_w` the window's gradient and
/// `I = J'J`, whose inverse `bread` is. It needs no assumption on how a window's residuals are
/// correlated, only that windows are drawn independently.
fn by_window(
    windows: &[Window],
    jacobian: &DMatrix<f64>,
    r: &DVector<f64>,
    bread: &DMatrix<f64>,
) -> DMatrix<f64> {
    let p = jacobian.ncols();
    let offsets = window_rows(windows);
    let g = windows.len();
    if g < 2 || offsets[g] != r.len() {
        return DMatrix::from_element(p, p, f64::INFINITY);
    }
    let mut meat = DMatrix::<f64>::zeros(p, p);
    for w in 0..g {
        let (lo, hi) = (offsets[w], offsets[w + 1]);
        let gradient = jacobian.rows(lo, hi - lo).transpose() * r.rows(lo, hi - lo);
        meat += &gradient * gradient.transpose();
    }
    bread * meat * bread * (g as f64 / (g as f64 - 1.0))
}

/// The groups a leave-one-out spread leaves out: each run, or from fewer than three runs,
/// five blocks of consecutive windows.
fn groups(runs: &[RunData], windows: &[Window]) -> Vec<(String, Vec<usize>)> {
    if runs.len() >= 3 {
        return runs
            .iter()
            .enumerate()
            .map(|(r, run)| {
                (
                    run.name.clone(),
                    (0..windows.len())
                        .filter(|&w| windows[w].run == r)
                        .collect(),
                )
            })
            .filter(|(_, w): &(String, Vec<usize>)| !w.is_empty())
            .collect();
    }
    let blocks = 5.min(windows.len());
    (0..blocks)
        .map(|b| {
            let lo = b * windows.len() / blocks;
            let hi = (b + 1) * windows.len() / blocks;
            (format!("windows {}..{}", lo + 1, hi), (lo..hi).collect())
        })
        .collect()
}

/// The optimum with each group left out, one Gauss-Newton step from the whole fit (its
/// Jacobian restricted to the windows kept): the jackknife's points.
fn left_out_steps(
    runs: &[RunData],
    windows: &[Window],
    jacobian: &DMatrix<f64>,
    r: &DVector<f64>,
    x: &[f64],
    bounds: &[(f64, f64)],
) -> Vec<(String, Vec<f64>)> {
    let offsets = window_rows(windows);
    let p = x.len();
    groups(runs, windows)
        .into_iter()
        .filter_map(|(name, left)| {
            let mut keep = vec![true; r.len()];
            for &w in &left {
                keep[offsets[w]..offsets[w + 1]].fill(false);
            }
            let rows: Vec<usize> = (0..r.len()).filter(|&i| keep[i]).collect();
            if rows.len() <= p {
                return None;
            }
            let j = jacobian.select_rows(&rows);
            let rk = r.select_rows(&rows);
            let step = (j.transpose() * &j)
                .cholesky()?
                .solve(&(-(j.transpose() * rk)));
            Some((
                name,
                x.iter()
                    .zip(step.iter())
                    .zip(bounds)
                    .map(|((xi, d), (lo, hi))| (xi + d).clamp(*lo, *hi))
                    .collect(),
            ))
        })
        .collect()
}
