//! Running the studies: every distinct parameter set once, in parallel, then the plots and
//! tables assembled from the results.

use super::grid::{Grid, StudyName};
use crate::model::{Fish, GaitKind, Vec2};
use crate::sim::{RunOutcome, RunSpec, SwimSettings, run};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeSet;

/// The figures of one run that the studies plot.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct PointMetrics {
    pub frequency_hz: f64,
    pub tail_amplitude_bl: f64,
    pub wavelength_m: f64,
    pub envelope_ratio: f64,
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
        frequency_hz: s.frequency_hz,
        tail_amplitude_bl: s.tail_amplitude_bl,
        wavelength_m: s.wavelength_m,
        envelope_ratio: s.envelope_ratio,
        speed_m_s: w.speed_m_s,
        speed_bl_s: w.speed_bl_s,
        yaw_amplitude_deg: w.yaw_amplitude_deg,
        strouhal: w.strouhal,
        lighthill_efficiency: w.lighthill_efficiency,
        froude_efficiency: w.froude_efficiency,
        cost_of_transport_j_m: w.cost_of_transport_j_m,
        servo_rate_ratio: w.servo_rate_to_max_ratio,
        peak_torque_n_m: w.peak_joint_torque_n_m,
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
            let out = run(&spec, &mut |_| {}).map_err(|e| e.to_string());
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

fn gait_run(fish: &Fish, gait: GaitKind, goal: Vec2) -> GaitRun {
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
    .expect("the default gait is valid");
    let mut straight = RunSpec::new(fish.clone());
    straight.settings.gait = gait;
    straight.duration_s = 30.0;
    let fixed = run(&straight, &mut |_| {}).expect("the default gait is valid");
    let nav_report = toward.navigation.expect("a navigation run reports");
    GaitRun {
        gait,
        time_to_arrive_s: nav_report.time_to_arrive_s,
        path_length_m: nav_report.path_length_m,
        path_m: path,
        displacement_30s_m: fixed.displacement_30s_m.unwrap_or(0.0),
        speed_m_s: fixed.swim.as_ref().map(|w| w.speed_m_s),
        cost_of_transport_j_m: fixed.swim.as_ref().and_then(|w| w.cost_of_transport_j_m),
    }
}

fn curve_name(prefix: &str, v: f64, unit: &str) -> String {
    format!("{prefix} {v} {unit}")
}

/// Runs the named studies on `fish` over `grid`.
pub fn run_studies(
    fish: &Fish,
    names: &[StudyName],
    grid: &Grid,
    progress: &(dyn Fn(usize) + Sync),
) -> StudyResults {
    let wants = |n: StudyName| names.contains(&n);
    let base = SwimSettings::defaults(fish);
    let with = |f: f64, a: f64, l: f64, r: f64| SwimSettings {
        frequency_hz: f,
        tail_amplitude_bl: a,
        wavelength_m: l,
        envelope_ratio: r,
        ..base
    };
    let lambda_ref = grid.tbf_wavelengths_m[0];
    let r = base.envelope_ratio;
    let a0 = base.tail_amplitude_bl;
    // The TBF sweep at the reference wavelength serves tbf, yaw, efficiency and wavelength.
    let tbf_lambdas: Vec<f64> = if wants(StudyName::Tbf) {
        grid.tbf_wavelengths_m.clone()
    } else if wants(StudyName::Yaw) || wants(StudyName::Efficiency) || wants(StudyName::Wavelength)
    {
        vec![lambda_ref]
    } else {
        vec![]
    };
    let mut phase1 = vec![];
    for &l in &tbf_lambdas {
        phase1.extend(grid.frequencies_hz.iter().map(|&f| with(f, a0, l, r)));
    }
    // The paper's two envelopes: r = c2/c1 of (0.2, 0.01736) and of (0.002, 0.00835).
    let envelopes = [0.0868, 4.175];
    if wants(StudyName::Amplitude) {
        for &l in &grid.amplitude_wavelengths_m {
            phase1.extend(
                grid.amplitudes_bl
                    .iter()
                    .map(|&a| with(grid.amplitude_frequency_hz, a, l, r)),
            );
        }
        phase1.extend(
            grid.amplitudes_bl
                .iter()
                .map(|&a| with(grid.amplitude_frequency_hz, a, lambda_ref, envelopes[1])),
        );
    }
    let total_guess = phase1.len()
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
    let bl = fish.body_length_m();
    let goal = Vec2::new(10.0 * bl, 3.0 * bl);
    let (mut results, gaits) = rayon::join(
        || run_all(fish, &phase1, &tick),
        || {
            wants(StudyName::Gaits).then(|| {
                let (lighthill, sinusoid) = rayon::join(
                    || gait_run(fish, GaitKind::Lighthill, goal),
                    || gait_run(fish, GaitKind::Sinusoid, goal),
                );
                for _ in 0..4 {
                    tick();
                }
                let pi = (sinusoid.displacement_30s_m > 0.0).then(|| {
                    (lighthill.displacement_30s_m - sinusoid.displacement_30s_m)
                        / sinusoid.displacement_30s_m
                });
                GaitsResult {
                    goal_m: [goal.x, goal.y],
                    lighthill,
                    sinusoid,
                    performance_index: pi,
                }
            })
        },
    );
    // The TBF of peak speed at the reference wavelength.
    let reference: Vec<PointMetrics> = grid
        .frequencies_hz
        .iter()
        .filter_map(|&f| lookup(&results, &with(f, a0, lambda_ref, r)).0)
        .collect();
    let peak_tbf_hz = reference
        .iter()
        .max_by(|a, b| a.speed_m_s.total_cmp(&b.speed_m_s))
        .map(|m| m.frequency_hz);
    if wants(StudyName::Wavelength)
        && let Some(f) = peak_tbf_hz
    {
        let phase2: Vec<SwimSettings> = grid
            .wavelengths_m
            .iter()
            .map(|&l| with(f, a0, l, r))
            .collect();
        results.extend(run_all(fish, &phase2, &tick));
    }

    let mut tables = vec![];
    let mut plots = vec![];
    let table = |curves: Vec<(String, Vec<(f64, SwimSettings)>)>| -> Vec<Row> {
        curves
            .into_iter()
            .flat_map(|(name, pts)| pts.into_iter().map(move |(x, s)| (name.clone(), x, s)))
            .map(|(curve, x, s)| {
                let (metrics, note) = lookup(&results, &s);
                Row {
                    curve,
                    x,
                    metrics,
                    note,
                }
            })
            .collect()
    };
    let plot_of = |rows: &[Row],
                   study: StudyName,
                   stem: &str,
                   title: &str,
                   x: &str,
                   y: &str,
                   f: &dyn Fn(&PointMetrics) -> Option<f64>| {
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
            study: study.name().into(),
            file_stem: stem.into(),
            title: title.into(),
            x_label: x.into(),
            y_label: y.into(),
            curves,
        }
    };
    let tbf_curves = |lambdas: &[f64]| -> Vec<(String, Vec<(f64, SwimSettings)>)> {
        lambdas
            .iter()
            .map(|&l| {
                (
                    curve_name("wavelength", l, "m"),
                    grid.frequencies_hz
                        .iter()
                        .map(|&f| (f, with(f, a0, l, r)))
                        .collect(),
                )
            })
            .collect()
    };
    if wants(StudyName::Tbf) {
        let rows = table(tbf_curves(&grid.tbf_wavelengths_m));
        plots.push(plot_of(
            &rows,
            StudyName::Tbf,
            "tbf",
            "Speed against tail-beat frequency",
            "TBF (Hz)",
            "speed (BL/s)",
            &|m| Some(m.speed_bl_s),
        ));
        tables.push(("tbf".to_string(), rows));
    }
    if wants(StudyName::Amplitude) {
        let mut curves: Vec<(String, Vec<(f64, SwimSettings)>)> = grid
            .amplitude_wavelengths_m
            .iter()
            .map(|&l| {
                (
                    curve_name("wavelength", l, "m"),
                    grid.amplitudes_bl
                        .iter()
                        .map(|&a| (a, with(grid.amplitude_frequency_hz, a, l, r)))
                        .collect(),
                )
            })
            .collect();
        curves.push((
            format!(
                "envelope c2/c1 {} (paper's first), wavelength {lambda_ref} m",
                envelopes[1]
            ),
            grid.amplitudes_bl
                .iter()
                .map(|&a| {
                    (
                        a,
                        with(grid.amplitude_frequency_hz, a, lambda_ref, envelopes[1]),
                    )
                })
                .collect(),
        ));
        let rows = table(curves);
        plots.push(plot_of(
            &rows,
            StudyName::Amplitude,
            "amplitude",
            "Speed against tail amplitude",
            "tail amplitude (BL)",
            "speed (BL/s)",
            &|m| Some(m.speed_bl_s),
        ));
        tables.push(("amplitude".to_string(), rows));
    }
    if wants(StudyName::Yaw) {
        let rows = table(tbf_curves(&[lambda_ref]));
        plots.push(plot_of(
            &rows,
            StudyName::Yaw,
            "yaw_vs_tbf",
            "Yaw amplitude against TBF",
            "TBF (Hz)",
            "yaw amplitude (deg)",
            &|m| Some(m.yaw_amplitude_deg),
        ));
        let mut speed_vs_yaw = plot_of(
            &rows,
            StudyName::Yaw,
            "speed_vs_yaw",
            "Speed against yaw amplitude",
            "yaw amplitude (deg)",
            "speed (BL/s)",
            &|m| Some(m.speed_bl_s),
        );
        for (_, pts) in &mut speed_vs_yaw.curves {
            let by_freq: Vec<(f64, f64)> = pts.clone();
            *pts = by_freq
                .iter()
                .filter_map(|(f, v)| {
                    rows.iter()
                        .find(|r| r.x == *f)
                        .and_then(|r| r.metrics.map(|m| (m.yaw_amplitude_deg, *v)))
                })
                .collect();
        }
        plots.push(speed_vs_yaw);
        tables.push(("yaw".to_string(), rows));
    }
    if wants(StudyName::Wavelength)
        && let Some(f) = peak_tbf_hz
    {
        let rows = table(vec![(
            format!("TBF {f} Hz (peak speed at {lambda_ref} m)"),
            grid.wavelengths_m
                .iter()
                .map(|&l| (l, with(f, a0, l, r)))
                .collect(),
        )]);
        plots.push(plot_of(
            &rows,
            StudyName::Wavelength,
            "wavelength",
            "Speed against wavelength at the TBF of peak speed",
            "wavelength (m)",
            "speed (BL/s)",
            &|m| Some(m.speed_bl_s),
        ));
        tables.push(("wavelength".to_string(), rows));
    }
    if wants(StudyName::Efficiency) {
        let rows = table(tbf_curves(&[lambda_ref]));
        let mut p = plot_of(
            &rows,
            StudyName::Efficiency,
            "efficiency",
            "Efficiency against TBF",
            "TBF (Hz)",
            "efficiency",
            &|m| Some(m.lighthill_efficiency),
        );
        p.curves
            .iter_mut()
            .for_each(|(n, _)| *n = format!("Lighthill, {n}"));
        let froude = plot_of(
            &rows,
            StudyName::Efficiency,
            "efficiency",
            "",
            "",
            "",
            &|m| m.froude_efficiency,
        );
        p.curves.extend(
            froude
                .curves
                .into_iter()
                .map(|(n, c)| (format!("Froude, {n}"), c)),
        );
        plots.push(p);
        tables.push(("efficiency".to_string(), rows));
    }
    let simulated_s = results
        .iter()
        .filter_map(|(_, r)| r.as_ref().ok().map(|o| o.duration_run_s))
        .sum::<f64>()
        + gaits.as_ref().map_or(0.0, |g| {
            [&g.lighthill, &g.sinusoid]
                .iter()
                .map(|r| r.time_to_arrive_s.unwrap_or(120.0) + 35.0)
                .sum()
        });
    StudyResults {
        studies: names.iter().map(|n| n.name().to_string()).collect(),
        runs: results.len() + if gaits.is_some() { 4 } else { 0 },
        tables,
        plots,
        gaits,
        peak_tbf_hz,
        simulated_s,
    }
}
