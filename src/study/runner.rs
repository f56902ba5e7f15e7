//! Running the studies: every distinct parameter set once, in parallel, then the plots and
//! tables assembled from the results.

use super::grid::{Grid, StudyName};
use crate::model::{Fish, GaitKind, GaitParams, Vec2};
use crate::sim::run::RunError;
use crate::sim::{RunOutcome, RunSpec, SwimSettings, run};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeSet;

/// The figures of one run that the studies plot.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct PointMetrics {
    /// The run's gait (flattened: the same four columns in the JSON).
    #[serde(flatten)]
    pub gait: GaitParams,
    pub speed_m_s: f64,
    pub speed_bl_s: f64,
    pub yaw_amplitude_deg: f64,
    pub strouhal: Option<f64>,
    pub lighthill_efficiency: f64,
    pub froude_efficiency: Option<f64>,
    pub cost_of_transport_j_m: Option<f64>,
    /// Peak servo rate over the servo's top speed (1 = saturated).
    pub servo_rate_ratio: f64,
    pub peak_torque_n_m: f64,
    /// The share of the window a joint is held at its motor's torque limit.
    pub torque_limited_share: f64,
}

/// One row of a study's table.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Row {
    pub curve: String,
    pub x: f64,
    pub metrics: Option<PointMetrics>,
    /// Why there is no result (a wave the chord fit cannot follow, for instance).
    pub note: Option<String>,
}

/// A figure: named curves of `(x, y)`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Plot {
    pub study: String,
    pub file_stem: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<(String, Vec<(f64, f64)>)>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct GaitRun {
    pub gait: GaitKind,
    pub time_to_arrive_s: Option<f64>,
    pub path_length_m: f64,
    /// Centre of mass every 0.1 s toward the goal.
    pub path_m: Vec<[f64; 2]>,
    pub displacement_30s_m: f64,
    pub speed_m_s: Option<f64>,
    pub cost_of_transport_j_m: Option<f64>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct GaitsResult {
    pub goal_m: [f64; 2],
    pub lighthill: GaitRun,
    pub sinusoid: GaitRun,
    /// `(D_LH - D_sin) / D_sin` over 30 s from rest.
    pub performance_index: Option<f64>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StudyResults {
    pub studies: Vec<String>,
    pub tables: Vec<(String, Vec<Row>)>,
    pub plots: Vec<Plot>,
    pub gaits: Option<GaitsResult>,
    /// TBF of peak speed at the reference wavelength (the wavelength study's TBF).
    pub peak_tbf_hz: Option<f64>,
    pub runs: usize,
    pub simulated_s: f64,
}

fn metrics(s: &SwimSettings, out: &RunOutcome) -> Option<PointMetrics> {
    let w = out.swim.as_ref()?;
    Some(PointMetrics {
        gait: s.gait_params(),
        speed_m_s: w.speed_m_s,
        speed_bl_s: w.speed_bl_s,
        yaw_amplitude_deg: w.yaw_amplitude_deg,
        strouhal: w.strouhal,
        lighthill_efficiency: w.lighthill_efficiency,
        froude_efficiency: w.froude_efficiency,
        cost_of_transport_j_m: w.cost_of_transport_j_m,
        servo_rate_ratio: w.servo_rate_to_max_ratio,
        peak_torque_n_m: w.peak_joint_torque_n_m,
        torque_limited_share: w.torque_limited_share,
    })
}

/// A run's settings, for de-duplication (bitwise: every grid value is a literal).
fn key(s: &SwimSettings) -> [u64; 4] {
    [
        s.frequency_hz.to_bits(),
        s.tail_amplitude_bl.to_bits(),
        s.wavelength_m.to_bits(),
        s.envelope_ratio.to_bits(),
    ]
}

/// Runs each distinct settings once, in parallel, calling `progress` after each.
fn run_all(
    fish: &Fish,
    settings: &[SwimSettings],
    progress: &(dyn Fn() + Sync),
) -> Vec<(SwimSettings, Result<RunOutcome, String>)> {
    let mut seen = BTreeSet::new();
    let unique: Vec<SwimSettings> = settings
        .iter()
        .filter(|s| seen.insert(key(s)))
        .copied()
        .collect();
    unique
        .into_par_iter()
        .map(|s| {
            let mut spec = RunSpec::new(fish.clone());
            spec.settings = s;
            spec.duration_s = 1.0; // lengthened to the minimum window
            let out = run(&spec.at_batch_step(), &mut |_| {}).map_err(|e| e.to_string());
            progress();
            (s, out)
        })
        .collect()
}

fn lookup(
    results: &[(SwimSettings, Result<RunOutcome, String>)],
    s: &SwimSettings,
) -> (Option<PointMetrics>, Option<String>) {
    match results.iter().find(|(r, _)| key(r) == key(s)) {
        Some((_, Ok(out))) => (metrics(s, out), None),
        Some((_, Err(e))) => (None, Some(e.clone())),
        None => (None, Some("not run".into())),
    }
}

/// Why the gaits study could not run: which gait, which of its two runs, and what the
/// simulator said (a fish whose default gait one of the two kinds cannot swim, or whose
/// constants the step cannot follow).
#[derive(Debug, thiserror::Error)]
#[error("the gaits study's {gait} gait, {run}: {source}")]
pub struct GaitsStudyError {
    pub gait: &'static str,
    pub run: &'static str,
    #[source]
    pub source: RunError,
}

fn gait_run(fish: &Fish, gait: GaitKind, goal: Vec2) -> Result<GaitRun, GaitsStudyError> {
    let failed = |run: &'static str| {
        move |source| GaitsStudyError {
            gait: gait.name(),
            run,
            source,
        }
    };
    let mut nav = RunSpec::new(fish.clone());
    nav.settings.gait = gait;
    nav.goal_m = Some(goal);
    let mut path = vec![];
    let mut step = 0u64;
    let toward = run(&nav, &mut |s| {
        if step.is_multiple_of(100) {
            path.push([s.centre_of_mass_m.x, s.centre_of_mass_m.y]);
        }
        step += 1;
    })
    .map_err(failed("toward the goal"))?;
    let mut straight = RunSpec::new(fish.clone());
    straight.settings.gait = gait;
    straight.duration_s = 30.0;
    let fixed = run(&straight, &mut |_| {}).map_err(failed("30 s straight"))?;
    let nav_report = toward
        .navigation
        .expect("a run given a goal reports its navigation");
    Ok(GaitRun {
        gait,
        time_to_arrive_s: nav_report.time_to_arrive_s,
        path_length_m: nav_report.path_length_m,
        path_m: path,
        displacement_30s_m: fixed.displacement_30s_m.unwrap_or(0.0),
        speed_m_s: fixed.swim.as_ref().map(|w| w.speed_m_s),
        cost_of_transport_j_m: fixed.swim.as_ref().and_then(|w| w.cost_of_transport_j_m),
    })
}

fn curve_name(prefix: &str, v: f64, unit: &str) -> String {
    format!("{prefix} {v} {unit}")
}

/// The paper's two envelopes: `r = c2/c1` of (0.2, 0.01736) and of (0.002, 0.00835).
const ENVELOPES: [f64; 2] = [0.0868, 4.175];

/// A curve of a table: its name and `(x, settings)` points.
type Curve = (String, Vec<(f64, SwimSettings)>);

/// The grid's parameter sets, built from the fish's defaults.
struct Plan<'a> {
    grid: &'a Grid,
    base: SwimSettings,
    /// The reference wavelength (the TBF sweep's first).
    lambda_ref: f64,
}

impl Plan<'_> {
    fn at(&self, f: f64, a: f64, l: f64, r: f64) -> SwimSettings {
        SwimSettings {
            frequency_hz: f,
            tail_amplitude_bl: a,
            wavelength_m: l,
            envelope_ratio: r,
            ..self.base
        }
    }

    /// Speed against TBF, one curve per wavelength, at the default amplitude and envelope.
    fn tbf_curves(&self, lambdas: &[f64]) -> Vec<Curve> {
        let (a0, r) = (self.base.tail_amplitude_bl, self.base.envelope_ratio);
        lambdas
            .iter()
            .map(|&l| {
                (
                    curve_name("wavelength", l, "m"),
                    self.grid
                        .frequencies_hz
                        .iter()
                        .map(|&f| (f, self.at(f, a0, l, r)))
                        .collect(),
                )
            })
            .collect()
    }

    /// Speed against amplitude, one curve per wavelength, and the paper's first envelope.
    fn amplitude_curves(&self) -> Vec<Curve> {
        let g = self.grid;
        let r = self.base.envelope_ratio;
        let sweep = |l: f64, r: f64| -> Vec<(f64, SwimSettings)> {
            g.amplitudes_bl
                .iter()
                .map(|&a| (a, self.at(g.amplitude_frequency_hz, a, l, r)))
                .collect()
        };
        let mut curves: Vec<Curve> = g
            .amplitude_wavelengths_m
            .iter()
            .map(|&l| (curve_name("wavelength", l, "m"), sweep(l, r)))
            .collect();
        curves.push((
            format!(
                "envelope c2/c1 {} (paper's first), wavelength {} m",
                ENVELOPES[1], self.lambda_ref
            ),
            sweep(self.lambda_ref, ENVELOPES[1]),
        ));
        curves
    }

    /// Speed against wavelength at a TBF.
    fn wavelength_curve(&self, f: f64) -> Vec<Curve> {
        let (a0, r) = (self.base.tail_amplitude_bl, self.base.envelope_ratio);
        vec![(
            format!("TBF {f} Hz (peak speed at {} m)", self.lambda_ref),
            self.grid
                .wavelengths_m
                .iter()
                .map(|&l| (l, self.at(f, a0, l, r)))
                .collect(),
        )]
    }

    /// Everything that can run before the TBF of peak speed is known.
    fn first_runs(&self, wants: &dyn Fn(StudyName) -> bool) -> Vec<SwimSettings> {
        // The TBF sweep at the reference wavelength serves tbf, yaw, efficiency and wavelength.
        let lambdas: Vec<f64> = if wants(StudyName::Tbf) {
            self.grid.tbf_wavelengths_m.clone()
        } else if wants(StudyName::Yaw)
            || wants(StudyName::Efficiency)
            || wants(StudyName::Wavelength)
        {
            vec![self.lambda_ref]
        } else {
            vec![]
        };
        let mut runs: Vec<SwimSettings> = self
            .tbf_curves(&lambdas)
            .into_iter()
            .flat_map(|(_, pts)| pts.into_iter().map(|(_, s)| s))
            .collect();
        if wants(StudyName::Amplitude) {
            runs.extend(
                self.amplitude_curves()
                    .into_iter()
                    .flat_map(|(_, pts)| pts.into_iter().map(|(_, s)| s)),
            );
        }
        runs
    }
}

/// The runs done, and the tables and plots made from them.
struct Assembly<'a> {
    plan: Plan<'a>,
    results: Vec<(SwimSettings, Result<RunOutcome, String>)>,
    peak_tbf_hz: Option<f64>,
}

/// What one study contributes: its table (named) and its plots.
type StudyOutput = (String, Vec<Row>, Vec<Plot>);

impl Assembly<'_> {
    fn table(&self, curves: Vec<Curve>) -> Vec<Row> {
        curves
            .into_iter()
            .flat_map(|(name, pts)| pts.into_iter().map(move |(x, s)| (name.clone(), x, s)))
            .map(|(curve, x, s)| {
                let (metrics, note) = lookup(&self.results, &s);
                Row {
                    curve,
                    x,
                    metrics,
                    note,
                }
            })
            .collect()
    }
}

/// How a figure is titled and what it plots.
struct Figure<'a> {
    study: StudyName,
    stem: &'a str,
    title: &'a str,
    x: &'a str,
    y: &'a str,
}

fn plot(rows: &[Row], fig: Figure<'_>, f: &dyn Fn(&PointMetrics) -> Option<f64>) -> Plot {
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = vec![];
    for row in rows {
        let Some(v) = row.metrics.as_ref().and_then(f) else {
            continue;
        };
        match curves.iter_mut().find(|(n, _)| *n == row.curve) {
            Some((_, pts)) => pts.push((row.x, v)),
            None => curves.push((row.curve.clone(), vec![(row.x, v)])),
        }
    }
    Plot {
        study: fig.study.name().into(),
        file_stem: fig.stem.into(),
        title: fig.title.into(),
        x_label: fig.x.into(),
        y_label: fig.y.into(),
        curves,
    }
}

fn tbf_study(a: &Assembly) -> Option<StudyOutput> {
    let rows = a.table(a.plan.tbf_curves(&a.plan.grid.tbf_wavelengths_m));
    let p = plot(
        &rows,
        Figure {
            study: StudyName::Tbf,
            stem: "tbf",
            title: "Speed against tail-beat frequency",
            x: "TBF (Hz)",
            y: "speed (BL/s)",
        },
        &|m| Some(m.speed_bl_s),
    );
    Some(("tbf".into(), rows, vec![p]))
}

fn amplitude_study(a: &Assembly) -> Option<StudyOutput> {
    let rows = a.table(a.plan.amplitude_curves());
    let p = plot(
        &rows,
        Figure {
            study: StudyName::Amplitude,
            stem: "amplitude",
            title: "Speed against tail amplitude",
            x: "tail amplitude (BL)",
            y: "speed (BL/s)",
        },
        &|m| Some(m.speed_bl_s),
    );
    Some(("amplitude".into(), rows, vec![p]))
}

fn yaw_study(a: &Assembly) -> Option<StudyOutput> {
    let rows = a.table(a.plan.tbf_curves(&[a.plan.lambda_ref]));
    let yaw = plot(
        &rows,
        Figure {
            study: StudyName::Yaw,
            stem: "yaw_vs_tbf",
            title: "Yaw amplitude against TBF",
            x: "TBF (Hz)",
            y: "yaw amplitude (deg)",
        },
        &|m| Some(m.yaw_amplitude_deg),
    );
    // Speed against yaw: the same runs, with the yaw amplitude as x.
    let mut speed_vs_yaw = plot(
        &rows,
        Figure {
            study: StudyName::Yaw,
            stem: "speed_vs_yaw",
            title: "Speed against yaw amplitude",
            x: "yaw amplitude (deg)",
            y: "speed (BL/s)",
        },
        &|m| Some(m.speed_bl_s),
    );
    for (_, pts) in &mut speed_vs_yaw.curves {
        *pts = pts
            .iter()
            .filter_map(|(f, v)| {
                rows.iter()
                    .find(|r| r.x == *f)
                    .and_then(|r| r.metrics.map(|m| (m.yaw_amplitude_deg, *v)))
            })
            .collect();
    }
    Some(("yaw".into(), rows, vec![yaw, speed_vs_yaw]))
}

fn wavelength_study(a: &Assembly) -> Option<StudyOutput> {
    let f = a.peak_tbf_hz?;
    let rows = a.table(a.plan.wavelength_curve(f));
    let p = plot(
        &rows,
        Figure {
            study: StudyName::Wavelength,
            stem: "wavelength",
            title: "Speed against wavelength at the TBF of peak speed",
            x: "wavelength (m)",
            y: "speed (BL/s)",
        },
        &|m| Some(m.speed_bl_s),
    );
    Some(("wavelength".into(), rows, vec![p]))
}

fn efficiency_study(a: &Assembly) -> Option<StudyOutput> {
    let rows = a.table(a.plan.tbf_curves(&[a.plan.lambda_ref]));
    let figure = |title| Figure {
        study: StudyName::Efficiency,
        stem: "efficiency",
        title,
        x: "TBF (Hz)",
        y: "efficiency",
    };
    let mut p = plot(&rows, figure("Efficiency against TBF"), &|m| {
        Some(m.lighthill_efficiency)
    });
    p.curves
        .iter_mut()
        .for_each(|(n, _)| *n = format!("Lighthill, {n}"));
    let froude = plot(&rows, figure(""), &|m| m.froude_efficiency);
    p.curves.extend(
        froude
            .curves
            .into_iter()
            .map(|(n, c)| (format!("Froude, {n}"), c)),
    );
    Some(("efficiency".into(), rows, vec![p]))
}

/// A study's table and plots, made from the runs (`None`: nothing to show).
type StudyFn = fn(&Assembly) -> Option<StudyOutput>;

/// The studies made from the grid's runs, in the order they are written.
const STUDY_TABLES: &[(StudyName, StudyFn)] = &[
    (StudyName::Tbf, tbf_study),
    (StudyName::Amplitude, amplitude_study),
    (StudyName::Yaw, yaw_study),
    (StudyName::Wavelength, wavelength_study),
    (StudyName::Efficiency, efficiency_study),
];

/// The gaits study: toward a goal 10 BL ahead and 3 BL aside with each gait, and 30 s straight.
fn gaits_study(fish: &Fish) -> Result<GaitsResult, GaitsStudyError> {
    let bl = fish.body_length_m();
    let goal = Vec2::new(10.0 * bl, 3.0 * bl);
    let (lighthill, sinusoid) = rayon::join(
        || gait_run(fish, GaitKind::Lighthill, goal),
        || gait_run(fish, GaitKind::Sinusoid, goal),
    );
    let (lighthill, sinusoid) = (lighthill?, sinusoid?);
    let pi = (sinusoid.displacement_30s_m > 0.0).then(|| {
        (lighthill.displacement_30s_m - sinusoid.displacement_30s_m) / sinusoid.displacement_30s_m
    });
    Ok(GaitsResult {
        goal_m: [goal.x, goal.y],
        lighthill,
        sinusoid,
        performance_index: pi,
    })
}

/// Runs the named studies on `fish` over `grid`: every distinct parameter set once, in
/// parallel, then the wavelength study at the TBF of peak speed, then the tables and plots.
/// Every parameter set `robofish study` runs on `grid` (the straight runs, not the gaits
/// study's navigation), its wavelength sweep at `wavelength_tbf_hz`: the study itself takes the
/// TBF of peak speed there, which is known only once the TBF sweep has run.
pub fn study_points(fish: &Fish, grid: &Grid, wavelength_tbf_hz: f64) -> Vec<SwimSettings> {
    let plan = Plan {
        grid,
        base: SwimSettings::defaults(fish),
        lambda_ref: grid.tbf_wavelengths_m[0],
    };
    let mut points = plan.first_runs(&|_| true);
    points.extend(
        plan.wavelength_curve(wavelength_tbf_hz)
            .into_iter()
            .flat_map(|(_, pts)| pts.into_iter().map(|(_, s)| s)),
    );
    points
}

/// Runs the studies. The grid's runs that fail are reported in their tables (as a point that
/// could not be swum); the gaits study, a comparison of two runs, fails as a whole.
pub fn run_studies(
    fish: &Fish,
    names: &[StudyName],
    grid: &Grid,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<StudyResults, GaitsStudyError> {
    let wants = |n: StudyName| names.contains(&n);
    let plan = Plan {
        grid,
        base: SwimSettings::defaults(fish),
        lambda_ref: grid.tbf_wavelengths_m[0],
    };
    let first = plan.first_runs(&wants);
    let total_guess = first.len()
        + if wants(StudyName::Wavelength) {
            grid.wavelengths_m.len()
        } else {
            0
        }
        + if wants(StudyName::Gaits) { 4 } else { 0 };
    let done = std::sync::atomic::AtomicUsize::new(0);
    let tick = || {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress(n.min(total_guess));
    };
    let (mut results, gaits) = rayon::join(
        || run_all(fish, &first, &tick),
        || {
            wants(StudyName::Gaits).then(|| {
                let g = gaits_study(fish);
                for _ in 0..4 {
                    tick();
                }
                g
            })
        },
    );
    let gaits = gaits.transpose()?;
    // The TBF of peak speed at the reference wavelength.
    let peak_tbf_hz = plan
        .tbf_curves(&[plan.lambda_ref])
        .into_iter()
        .flat_map(|(_, pts)| pts)
        .filter_map(|(_, s)| lookup(&results, &s).0)
        .max_by(|a, b| a.speed_m_s.total_cmp(&b.speed_m_s))
        .map(|m| m.gait.frequency_hz);
    if wants(StudyName::Wavelength)
        && let Some(f) = peak_tbf_hz
    {
        let second: Vec<SwimSettings> = plan
            .wavelength_curve(f)
            .into_iter()
            .flat_map(|(_, pts)| pts.into_iter().map(|(_, s)| s))
            .collect();
        results.extend(run_all(fish, &second, &tick));
    }
    let assembly = Assembly {
        plan,
        results,
        peak_tbf_hz,
    };
    let mut tables = vec![];
    let mut plots = vec![];
    for (name, study) in STUDY_TABLES {
        if let Some((table, rows, figures)) = wants(*name).then(|| study(&assembly)).flatten() {
            plots.extend(figures);
            tables.push((table, rows));
        }
    }
    let results = &assembly.results;
    let simulated_s = results
        .iter()
        .filter_map(|(_, r)| r.as_ref().ok().map(|o| o.duration_run_s))
        .sum::<f64>()
        + gaits.as_ref().map_or(0.0, |g| {
            [&g.lighthill, &g.sinusoid]
                .iter()
                .map(|r| {
                    r.time_to_arrive_s
                        .unwrap_or(crate::control::approach::GIVE_UP_AFTER_S)
                        + 35.0
                })
                .sum()
        });
    Ok(StudyResults {
        studies: names.iter().map(|n| n.name().to_string()).collect(),
        runs: results.len() + if gaits.is_some() { 4 } else { 0 },
        tables,
        plots,
        gaits,
        peak_tbf_hz,
        simulated_s,
    })
}
