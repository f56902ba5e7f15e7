//! What `robofish identify` writes: the report (text and JSON), the fitted copy of the fish
//! file, and its plots.

use super::coefficients::Coefficient;
use super::fit::{Fit, StartTried};
use super::held_out::HeldOut;
use super::uncertainty::Uncertainty;
use crate::config::FishFile;
use crate::config::error::FileError;
use std::fmt::Write as _;
use std::path::Path;

/// Everything the report says.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    pub runs: Vec<String>,
    pub held_out_runs: Vec<String>,
    pub window_s: f64,
    pub windows: usize,
    pub residuals: usize,
    pub start_rms_mm: f64,
    pub rms_mm: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub wall_s: f64,
    /// The starts Levenberg-Marquardt descended from, and which one's end is reported.
    pub starts: Vec<StartTried>,
    pub won_start: String,
    pub uncertainty: Uncertainty,
    /// On the held-out runs, or on the fitted runs themselves when none are held out.
    pub held_out: HeldOut,
    pub held_out_is_fit_data: bool,
}

impl Report {
    pub fn new(
        fit: &Fit,
        uncertainty: Uncertainty,
        held_out: HeldOut,
        names: (Vec<String>, Vec<String>),
        window_s: f64,
        windows: usize,
        wall_s: f64,
    ) -> Self {
        let held_out_is_fit_data = names.1.is_empty();
        Self {
            runs: names.0,
            held_out_runs: names.1,
            window_s,
            windows,
            residuals: fit.residual_count,
            start_rms_mm: 1e3 * fit.start_rms_m,
            rms_mm: 1e3 * fit.rms_m,
            iterations: fit.iterations,
            evaluations: fit.evaluations,
            wall_s,
            starts: fit.starts.clone(),
            won_start: fit.starts[fit.won].from.clone(),
            uncertainty,
            held_out,
            held_out_is_fit_data,
        }
    }

    /// The report as text.
    pub fn text(&self) -> String {
        let mut o = String::new();
        let _ = writeln!(
            o,
            "robofish identify: {} run(s), {} windows of {:.1} s, {} residuals",
            self.runs.len(),
            self.windows,
            self.window_s,
            self.residuals
        );
        let _ = writeln!(
            o,
            "  residual RMS {:.2} mm with the fish file's coefficients, {:.2} mm fitted \
             ({} iterations, {} evaluations, {:.1} s)",
            self.start_rms_mm, self.rms_mm, self.iterations, self.evaluations, self.wall_s
        );
        let starts: Vec<String> = self
            .starts
            .iter()
            .map(|s| {
                format!(
                    "{} {:.2} mm{}{}",
                    s.from,
                    1e3 * s.rms_m,
                    if s.flagged { ", flagged" } else { "" },
                    if s.cost_rose { ", its cost rose" } else { "" }
                )
            })
            .collect();
        let _ = writeln!(
            o,
            "  {} start(s) tried ({}); the best from {}",
            self.starts.len(),
            starts.join("; "),
            self.won_start
        );
        let _ = writeln!(
            o,
            "\n  {:<13} {:>10} {:>10} {:>23}  {:>8} {:>8} {:>8}",
            "coefficient", "file", "fitted", "95 % interval", "sd cov", "sd win", "sd l-o-o"
        );
        for e in &self.uncertainty.estimates {
            let unit = if e.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", e.unit)
            };
            let _ = writeln!(
                o,
                "  {:<13} {:>10.4} {:>10.4} [{:>9.4}, {:>9.4}]{unit}  {:>8.3} {:>8.3} {:>8}{}",
                e.name,
                e.nominal,
                e.value,
                e.interval_95.0,
                e.interval_95.1,
                e.sd_covariance,
                e.sd_by_window,
                e.sd_left_out.map_or("-".into(), |s| format!("{s:.3}")),
                if e.at_bound {
                    "  AT A BOUND"
                } else if !e.identified {
                    "  NOT IDENTIFIED"
                } else {
                    ""
                }
            );
        }
        let _ = writeln!(
            o,
            "  (sd in the fit's coordinates: the logarithm of each scale, the delay in s: from \
             the covariance, the covariance robust to residuals correlated within a window, \
             and the leave-one-out spread; the interval uses the largest)"
        );
        for e in &self.uncertainty.estimates {
            if let Some(pin) = e.pin_with {
                let why = if e.at_bound {
                    "is at a bound of its range"
                } else {
                    "is not pinned by these runs"
                };
                let _ = writeln!(o, "  {} {why}; it would be pinned by {pin}", e.name);
            }
        }
        for (a, b, r) in &self.uncertainty.strong_correlations {
            let _ = writeln!(
                o,
                "  {a} and {b} are correlated ({r:+.2}): the runs tell their combination, not \
                 each"
            );
        }
        let m = &self.uncertainty.model_check;
        let _ = writeln!(
            o,
            "\n  model check: chi-square {:.1} on {} degrees of freedom over {} groups of \
             windows, p = {:.2e}",
            m.chi_square, m.degrees_of_freedom, m.groups, m.p_value
        );
        if m.model_error {
            let worst = m.worst.as_ref().map_or(String::new(), |(g, c, b, z)| {
                format!(" (worst: {c} at {g}, {b:+.1} mm or mrad, z {z:+.1})")
            });
            let _ = writeln!(
                o,
                "  THE RESIDUALS ARE NOT NOISE: the windows end with a bias the model does not \
                 explain{worst}. The model lacks an effect this fish has; the intervals above \
                 describe the best fit of a wrong model and are too narrow."
            );
        } else {
            let _ = writeln!(
                o,
                "  the residuals are consistent with noise: no bias common to like windows"
            );
        }
        let h = &self.held_out;
        let _ = writeln!(
            o,
            "\n  {} (fitted against the fish file's coefficients):",
            if self.held_out_is_fit_data {
                "on the fitted runs themselves (no --hold-out given)"
            } else {
                "on the held-out runs"
            }
        );
        for s in &h.speeds {
            let _ = writeln!(
                o,
                "  steady speed {:.2} Hz {:.2} BL: measured {:.3} m/s, fitted {:.3} ({:+.1} %), \
                 file {:.3} ({:+.1} %)",
                s.frequency_hz,
                s.tail_amplitude_bl,
                s.measured_m_s,
                s.fitted_m_s,
                100.0 * (s.fitted_m_s / s.measured_m_s - 1.0),
                s.original_m_s,
                100.0 * (s.original_m_s / s.measured_m_s - 1.0)
            );
        }
        for t in &h.turns {
            let _ = writeln!(
                o,
                "  turning radius {:.2} Hz {:+.0} deg: measured {:.3} m, fitted {:.3} ({:+.1} %), \
                 file {:.3} ({:+.1} %)",
                t.frequency_hz,
                t.steering_deg,
                t.measured_radius_m,
                t.fitted_radius_m,
                100.0 * (t.fitted_radius_m / t.measured_radius_m - 1.0),
                t.original_radius_m,
                100.0 * (t.original_radius_m / t.measured_radius_m - 1.0)
            );
        }
        for c in &h.horizons {
            let _ = writeln!(
                o,
                "  position after {:.0} s open loop from a measured start ({} starts): RMS \
                 {:.1} mm fitted, {:.1} mm file",
                c.horizon_s,
                c.starts,
                1e3 * c.fitted_rms_m,
                1e3 * c.original_rms_m
            );
        }
        o
    }
}

/// The fish file's text with the fitted coefficients in place (comments, order and the rest
/// kept, a key added where the file had none), validated before it is returned.
pub fn fitted_fish_file(file: &FishFile, fit: &Fit, out: &Path) -> Result<String, FileError> {
    let invalid = |message: String| FileError::Invalid {
        path: file.path.clone(),
        line: 1,
        column: 1,
        key: "the file".into(),
        value: String::new(),
        allowed: message,
    };
    let mut doc: toml_edit::DocumentMut = file
        .text
        .parse()
        .map_err(|e: toml_edit::TomlError| invalid(e.to_string()))?;
    for &c in &fit.fitted {
        let Some((table, key)) = c.fish_file_key() else {
            continue;
        };
        let value = c.get(&fit.best);
        let Some(t) = doc.get_mut(table).and_then(toml_edit::Item::as_table_mut) else {
            return Err(invalid(format!("it has no [{table}] table")));
        };
        // Five significant figures: the fit is not better than that.
        let rounded: f64 = format!("{value:.5e}").parse().unwrap_or(value);
        match t.get_mut(key).and_then(toml_edit::Item::as_value_mut) {
            Some(item) => {
                let decor = item.decor().clone();
                *item = toml_edit::Value::from(rounded);
                *item.decor_mut() = decor;
            }
            None => {
                t.insert(key, toml_edit::value(rounded));
            }
        }
    }
    let header = format!(
        "# Fitted by `robofish identify` to the measured fish ({}); the original is {}.\n",
        fit.fitted
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(", "),
        file.path.display(),
    );
    // A fitted fish stiffer than the file's (more drag, a quicker servo) may need a shorter
    // live step than the file's: the step is halved until the file's own rule holds, and the
    // copy says so.
    let mut shortened = false;
    for _ in 0..8 {
        let text = format!("{header}{doc}");
        match FishFile::parse(out, &text) {
            Ok(_) => return Ok(text),
            Err(FileError::Invalid { ref key, .. }) if key == "simulation.dt_s" => {
                let Some(dt) = doc
                    .get("simulation")
                    .and_then(|t| t.get("dt_s"))
                    .and_then(toml_edit::Item::as_float)
                else {
                    return Err(FishFile::parse(out, &text).unwrap_err());
                };
                let half: f64 = format!("{:.3e}", dt / 2.0).parse().unwrap_or(dt / 2.0);
                doc["simulation"]["dt_s"] = toml_edit::value(half);
                if !shortened {
                    doc["simulation"]["dt_s"]
                        .as_value_mut()
                        .expect("just set")
                        .decor_mut()
                        .set_suffix(
                            "  # shortened from the original's for the fitted fish: its step rule \
                             (docs/model.md section 6) asks for it",
                        );
                    shortened = true;
                }
            }
            Err(e) => return Err(e),
        }
    }
    let text = format!("{header}{doc}");
    FishFile::parse(out, &text)?;
    Ok(text)
}

/// The coefficients' fitted values over the file's, with their 95 % intervals, on a log scale:
/// one row each.
pub fn coefficients_svg(report: &Report) -> Result<String, String> {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let estimates = &report.uncertainty.estimates;
        let n = estimates.len().max(1);
        let root =
            SVGBackend::with_string(&mut svg, (800, 120 + 40 * n as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let ratio = |v: f64, e: &super::uncertainty::Estimate| {
            if e.nominal.abs() > 0.0 {
                v / e.nominal
            } else {
                1.0
            }
        };
        let lo = estimates
            .iter()
            .map(|e| ratio(e.interval_95.0, e).max(1e-3))
            .fold(0.5f64, f64::min);
        let hi = estimates
            .iter()
            .map(|e| ratio(e.interval_95.1, e))
            .fold(2.0f64, f64::max)
            .min(1e3);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "fitted / fish file, with 95 % intervals",
                ("sans-serif", 18),
            )
            .margin(15)
            .x_label_area_size(35)
            .y_label_area_size(110)
            .build_cartesian_2d((lo * 0.8..hi * 1.25).log_scale(), -0.5..(n as f64 - 0.5))
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .y_labels(n)
            .y_label_formatter(&|y| {
                let i = y.round();
                if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < estimates.len() {
                    estimates[i as usize].name.to_string()
                } else {
                    String::new()
                }
            })
            .x_desc("ratio to the fish file's value")
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(1.0, -0.5), (1.0, n as f64 - 0.5)],
                BLACK.mix(0.4),
            )))
            .map_err(|e| e.to_string())?;
        for (i, e) in estimates.iter().enumerate() {
            // The delay's file value is 0: drawn as the ratio to 1 ms instead would mislead, so
            // a zero nominal is drawn at 1 with its interval's width alone.
            let y = i as f64;
            let colour = if e.identified { BLUE } else { RED };
            let (a, b) = (
                ratio(e.interval_95.0, e).max(lo * 0.8),
                ratio(e.interval_95.1, e),
            );
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(a, y), (b.min(hi * 1.25), y)],
                    colour.stroke_width(3),
                )))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (ratio(e.value, e).max(lo * 0.8), y),
                    5,
                    colour.filled(),
                )))
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// Which of a speed check's three speeds.
type SpeedOf = fn(&super::held_out::SpeedCheck) -> f64;

/// The held-out steady speeds against TBF: measured, fitted, the fish file's.
pub fn speeds_svg(report: &Report) -> Result<String, String> {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let speeds = &report.held_out.speeds;
        let root = SVGBackend::with_string(&mut svg, (800, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let top_f = speeds.iter().map(|s| s.frequency_hz).fold(1.0, f64::max) * 1.1;
        let top_u = speeds
            .iter()
            .map(|s| s.measured_m_s.max(s.fitted_m_s).max(s.original_m_s))
            .fold(0.1, f64::max)
            * 1.1;
        let mut chart = ChartBuilder::on(&root)
            .caption("steady speed against TBF", ("sans-serif", 18))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..top_f, 0.0..top_u)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("TBF (Hz)")
            .y_desc("speed (m/s)")
            .draw()
            .map_err(|e| e.to_string())?;
        let series: [(&str, RGBColor, SpeedOf); 3] = [
            ("measured", BLACK, |s| s.measured_m_s),
            ("fitted", BLUE, |s| s.fitted_m_s),
            ("fish file", RED, |s| s.original_m_s),
        ];
        for (name, colour, value) in series {
            chart
                .draw_series(
                    speeds
                        .iter()
                        .map(|s| Circle::new((s.frequency_hz, value(s)), 5, colour.filled())),
                )
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| Circle::new((x, y), 5, colour.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The names of every coefficient, for messages.
pub fn coefficient_names() -> String {
    Coefficient::ALL.map(Coefficient::name).join(", ")
}
