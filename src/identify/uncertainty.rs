//! How far a fit can be trusted: each coefficient's interval, the correlations between them,
//! which are at a bound or not pinned by the runs, and whether the residuals are what noise
//! leaves or what a missing effect leaves.

use super::coefficients::Coefficient;
use super::fit::Fit;
use super::run_data::RunData;
use super::shooting::Window;

/// A coefficient's standard deviation in internal coordinates above this (a factor of 1.65 on a
/// scale, 0.5 s of delay) and it is not identified from the runs given.
pub const UNIDENTIFIED_SD: f64 = 0.5;
/// Correlations above this are named.
pub const STRONG_CORRELATION: f64 = 0.9;

/// One coefficient's estimate.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Estimate {
    pub name: &'static str,
    pub unit: &'static str,
    /// The fish file's value, and the fitted one.
    pub nominal: f64,
    pub value: f64,
    /// Standard deviations in internal coordinates: from the covariance (white residuals), from
    /// the covariance robust to residuals correlated within a window, from the leave-one-out
    /// spread, and the largest, which the interval uses.
    pub sd_covariance: f64,
    /// From the covariance robust to residuals correlated within a window.
    pub sd_by_window: f64,
    pub sd_left_out: Option<f64>,
    pub sd: f64,
    /// The 95 % interval in the coefficient's own unit.
    pub interval_95: (f64, f64),
    pub at_bound: bool,
    pub identified: bool,
    /// The experiment that would pin it, when it is at a bound or not identified.
    pub pin_with: Option<&'static str>,
}

/// The fit's uncertainty.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Uncertainty {
    pub estimates: Vec<Estimate>,
    /// The correlation matrix, in the order of `estimates`.
    pub correlation: Vec<Vec<f64>>,
    /// Pairs correlated beyond [`STRONG_CORRELATION`].
    pub strong_correlations: Vec<(&'static str, &'static str, f64)>,
    pub model_check: ModelCheck,
}

/// Are the residuals noise? Each window's error at its end, in the frame the fish had at its
/// start (surge, sway, heading), averaged within groups of like windows (the same TBF and the
/// same sense of steering): a model that lacks an effect leaves a bias there, the same in every
/// window of a group, which noise and a window's start (both random from window to window) do
/// not. The chi-square of the groups' means against the windows' spread.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ModelCheck {
    pub groups: usize,
    pub chi_square: f64,
    pub degrees_of_freedom: usize,
    /// The chance that noise alone gives a chi-square this large.
    pub p_value: f64,
    /// `p_value` under [`MODEL_CHECK_P`]: the residuals are not noise.
    pub model_error: bool,
    /// The largest group bias, as `(group, component, bias in mm or mrad, its z)`.
    pub worst: Option<(String, &'static str, f64, f64)>,
}

/// The model check's threshold.
pub const MODEL_CHECK_P: f64 = 1e-3;

fn to_value(c: Coefficient, x: f64) -> f64 {
    let (lo, hi) = c.bounds();
    c.from_internal(x).clamp(lo, hi)
}

/// The uncertainty of `fit` on `runs` through `windows`.
pub fn assess(fit: &Fit, runs: &[RunData], windows: &[Window]) -> Uncertainty {
    let p = fit.fitted.len();
    let mut estimates = Vec::with_capacity(p);
    for (k, &c) in fit.fitted.iter().enumerate() {
        let sd_covariance = fit.covariance[(k, k)].max(0.0).sqrt();
        let sd_by_window = fit.covariance_by_window[(k, k)].max(0.0).sqrt();
        let sd_left_out = (fit.left_out.len() >= 3).then(|| {
            let n = fit.left_out.len() as f64;
            let mean = fit.left_out.iter().map(|(_, x)| x[k]).sum::<f64>() / n;
            let ss: f64 = fit
                .left_out
                .iter()
                .map(|(_, x)| (x[k] - mean).powi(2))
                .sum();
            ((n - 1.0) / n * ss).sqrt()
        });
        let sd = sd_covariance
            .max(sd_by_window)
            .max(sd_left_out.unwrap_or(0.0));
        let x = fit.x[k];
        let (lo, hi) = super::coefficients::internal_bounds(&[c])[0];
        let at_bound = (x - lo).abs() < 1e-6 || (hi - x).abs() < 1e-6;
        let identified = sd.is_finite() && sd < UNIDENTIFIED_SD && !at_bound;
        estimates.push(Estimate {
            name: c.name(),
            unit: c.unit(),
            nominal: c.get(&fit.nominal),
            value: c.get(&fit.best),
            sd_covariance,
            sd_by_window,
            sd_left_out,
            sd,
            interval_95: (to_value(c, x - 1.96 * sd), to_value(c, x + 1.96 * sd)),
            at_bound,
            identified,
            pin_with: (!identified).then(|| c.pinned_by()),
        });
    }
    let mut correlation = vec![vec![0.0; p]; p];
    let mut strong_correlations = Vec::new();
    for a in 0..p {
        for b in 0..p {
            let d = (fit.covariance[(a, a)] * fit.covariance[(b, b)]).sqrt();
            correlation[a][b] = if d > 0.0 {
                fit.covariance[(a, b)] / d
            } else {
                0.0
            };
            if b > a && correlation[a][b].abs() > STRONG_CORRELATION {
                strong_correlations.push((
                    fit.fitted[a].name(),
                    fit.fitted[b].name(),
                    correlation[a][b],
                ));
            }
        }
    }
    Uncertainty {
        estimates,
        correlation,
        strong_correlations,
        model_check: model_check(&fit.window_residuals, runs, windows),
    }
}

/// See [`ModelCheck`].
pub fn model_check(residuals: &[Vec<f64>], runs: &[RunData], windows: &[Window]) -> ModelCheck {
    use std::collections::BTreeMap;
    const COMPONENTS: [&str; 3] = ["surge", "sway", "heading"];
    // Each window's end error in its start frame: mm, mm, mrad.
    let mut by_group: BTreeMap<String, Vec<[f64; 3]>> = BTreeMap::new();
    for (w, r) in windows.iter().zip(residuals) {
        if r.len() < 3 {
            continue;
        }
        let end = &r[r.len() - 3..];
        let (s, c) = w.start.heading_rad.sin_cos();
        let surge = c * end[0] + s * end[1];
        let sway = -s * end[0] + c * end[1];
        let heading = end[2] / super::shooting::HEADING_LEVER_M;
        let (f, steering) = runs[w.run].setting_at(runs[w.run].measured[w.first].time_s);
        let sense = if steering.abs() < 1e-3 {
            "straight"
        } else if steering > 0.0 {
            "left"
        } else {
            "right"
        };
        by_group
            .entry(format!("{f:.2} Hz {sense}"))
            .or_default()
            .push([1e3 * surge, 1e3 * sway, 1e3 * heading]);
    }
    // The windows' spread about their group's mean, pooled over every group.
    let mut ss = [0.0; 3];
    let mut dof = 0usize;
    let mut means = Vec::new();
    for (name, e) in &by_group {
        if e.len() < 2 {
            continue;
        }
        let n = e.len() as f64;
        let mean = [0, 1, 2].map(|k| e.iter().map(|v| v[k]).sum::<f64>() / n);
        for v in e {
            for k in 0..3 {
                ss[k] += (v[k] - mean[k]).powi(2);
            }
        }
        dof += e.len() - 1;
        means.push((name.clone(), mean, e.len()));
    }
    if dof < 3 || means.is_empty() {
        return ModelCheck {
            groups: means.len(),
            chi_square: 0.0,
            degrees_of_freedom: 0,
            p_value: 1.0,
            model_error: false,
            worst: None,
        };
    }
    let variance = ss.map(|s| s / dof as f64);
    let mut chi_square = 0.0;
    let mut worst: Option<(String, &'static str, f64, f64)> = None;
    for (name, mean, n) in &means {
        for k in 0..3 {
            let z = mean[k] / (variance[k] / *n as f64).sqrt().max(1e-12);
            chi_square += z * z;
            if worst.as_ref().is_none_or(|w| z.abs() > w.3.abs()) {
                worst = Some((name.clone(), COMPONENTS[k], mean[k], z));
            }
        }
    }
    let k = 3 * means.len();
    let p_value = chi_square_survival(chi_square, k);
    ModelCheck {
        groups: means.len(),
        chi_square,
        degrees_of_freedom: k,
        p_value,
        model_error: p_value < MODEL_CHECK_P,
        worst,
    }
}

/// `P(X > x)` for a chi-square of `k` degrees of freedom, by the Wilson-Hilferty cube-root
/// normal approximation (within a few per cent of the exact tail for `k >= 3`).
pub fn chi_square_survival(x: f64, k: usize) -> f64 {
    let k = k as f64;
    let z = ((x / k).cbrt() - (1.0 - 2.0 / (9.0 * k))) / (2.0 / (9.0 * k)).sqrt();
    0.5 * erfc(z / std::f64::consts::SQRT_2)
}

/// The complementary error function (Numerical Recipes' Chebyshev fit, 1.2e-7 relative).
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.265_512_23
            + t * (1.000_023_68
                + t * (0.374_091_96
                    + t * (0.096_784_18
                        + t * (-0.186_288_06
                            + t * (0.278_868_07
                                + t * (-1.135_203_98
                                    + t * (1.488_515_87
                                        + t * (-0.822_152_23 + t * 0.170_872_77)))))))))
            .exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chi_square_tail_matches_its_tabulated_values() {
        // Tables: chi2(0.05, 10) = 18.307, chi2(0.001, 30) = 59.703.
        assert!((chi_square_survival(18.307, 10) - 0.05).abs() < 0.003);
        assert!((chi_square_survival(59.703, 30) - 0.001).abs() < 0.0002);
        assert!((erfc(0.0) - 1.0).abs() < 1e-7);
        assert!((erfc(1.0) - 0.157_299_2).abs() < 1e-6);
    }
}
