//! The paper's claims, checked against this model's results.

use super::runner::{PointMetrics, Row, StudyResults};
use serde::Serialize;

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub enum Verdict {
    Agrees,
    Partly,
    Disagrees,
    NotRun,
}

impl Verdict {
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Partly => "partly",
            Verdict::Disagrees => "disagrees",
            Verdict::NotRun => "not run",
        }
    }
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Claim {
    pub claim: &'static str,
    pub verdict: Verdict,
    /// The numbers behind the verdict.
    pub evidence: String,
}

fn curve<'a>(
    results: &'a StudyResults,
    table: &str,
    first_curve_only: bool,
) -> Vec<(f64, &'a PointMetrics)> {
    let Some((_, rows)) = results.tables.iter().find(|(n, _)| n == table) else {
        return vec![];
    };
    let first = rows.first().map(|r| r.curve.clone());
    rows.iter()
        .filter(|r: &&Row| !first_curve_only || Some(&r.curve) == first.as_ref())
        .filter_map(|r| r.metrics.as_ref().map(|m| (r.x, m)))
        .collect()
}

/// Where a curve peaks and how far it falls after: `(x at peak, peak, last value)`.
fn peak(points: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let (x, y) = points.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1))?;
    Some((x, y, points.last()?.1))
}

fn rises_then_falls(points: &[(f64, f64)], what: &str, unit: &str) -> (Verdict, String) {
    let Some((x, y, last)) = peak(points) else {
        return (Verdict::NotRun, String::new());
    };
    let first = points[0];
    let end = points[points.len() - 1].0;
    let rises = y > first.1 * 1.05;
    let falls = last < 0.97 * y && x < end;
    let verdict = match (rises, falls) {
        (true, true) => Verdict::Agrees,
        (true, false) => Verdict::Partly,
        _ => Verdict::Disagrees,
    };
    (
        verdict,
        format!(
            "{what} {:.3} BL/s at {} {unit} rises to a peak of {y:.3} BL/s at {x} {unit}, then {:.3} BL/s at {end} {unit}",
            first.1, first.0, last
        ),
    )
}

fn correlation(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (x, y) in points {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx).powi(2);
        syy += (y - my).powi(2);
    }
    sxy / (sxx * syy).sqrt()
}

/// A verdict from a correlation: strong and positive agrees, positive is partly, else not.
fn by_correlation(rho: f64) -> Verdict {
    if rho > 0.8 {
        Verdict::Agrees
    } else if rho > 0.0 {
        Verdict::Partly
    } else {
        Verdict::Disagrees
    }
}

/// A study table's first curve: `(x, the metrics there)`.
type Points<'a> = [(f64, &'a PointMetrics)];

/// One claim's check: the claim, the study table it reads (`None`: the gait comparison), and
/// the verdict with its evidence from that table's first curve.
struct Check {
    claim: &'static str,
    table: Option<&'static str>,
    judge: fn(&StudyResults, &Points) -> (Verdict, String),
}

/// The claims in the order they are reported.
const CHECKS: [Check; 7] = [
    Check {
        claim: "speed rises with TBF, then falls",
        table: Some("tbf"),
        judge: speed_against_tbf,
    },
    Check {
        claim: "speed against tail amplitude rises, then falls",
        table: Some("amplitude"),
        judge: |_, points| rises_then_falls(&speeds(points), "speed", "BL"),
    },
    Check {
        claim: "at the TBF of peak speed, speed falls as the wavelength grows",
        table: Some("wavelength"),
        judge: speed_against_wavelength,
    },
    Check {
        claim: "yaw grows with TBF",
        table: Some("yaw"),
        judge: yaw_against_tbf,
    },
    Check {
        claim: "speed rises with yaw amplitude",
        table: Some("yaw"),
        judge: |_, points| {
            let sy: Vec<(f64, f64)> = points
                .iter()
                .map(|(_, m)| (m.yaw_amplitude_deg, m.speed_bl_s))
                .collect();
            let rho = correlation(&sy);
            (
                by_correlation(rho),
                format!("correlation of speed with yaw amplitude over the TBF sweep {rho:+.2}"),
            )
        },
    },
    Check {
        claim: "Lighthill efficiency near 0.68",
        table: Some("efficiency"),
        judge: lighthill_efficiency,
    },
    Check {
        claim: "the Lighthill gait is ahead of the sinusoid by about 15 %",
        table: None,
        judge: gaits,
    },
];

/// Every claim of `CHECKS`, judged on what was run (a study not run says so).
pub fn evaluate(r: &StudyResults) -> Vec<Claim> {
    CHECKS
        .iter()
        .map(|check| {
            let points = check.table.map(|t| curve(r, t, true)).unwrap_or_default();
            let ran = match check.table {
                Some(_) => !points.is_empty(),
                None => r.gaits.is_some(),
            };
            let (verdict, evidence) = if ran {
                (check.judge)(r, &points)
            } else {
                (Verdict::NotRun, "study not run".into())
            };
            Claim {
                claim: check.claim,
                verdict,
                evidence,
            }
        })
        .collect()
}

fn speeds(points: &Points) -> Vec<(f64, f64)> {
    points.iter().map(|(x, m)| (*x, m.speed_bl_s)).collect()
}

fn speed_against_tbf(_: &StudyResults, points: &Points) -> (Verdict, String) {
    let (verdict, mut evidence) = rises_then_falls(&speeds(points), "speed", "Hz");
    let peak = points
        .iter()
        .max_by(|a, b| a.1.speed_bl_s.total_cmp(&b.1.speed_bl_s));
    if let (Some((_, p)), Some((_, m))) = (peak, points.last()) {
        evidence += &format!(
            "; the motors are at their torque limit {:.0} % of the time at the peak and {:.0} % at \
             {} Hz, where the servos run at {:.0} % of their top speed",
            100.0 * p.torque_limited_share,
            100.0 * m.torque_limited_share,
            m.gait.frequency_hz,
            100.0 * m.servo_rate_ratio
        );
    }
    (verdict, evidence)
}

fn speed_against_wavelength(r: &StudyResults, points: &Points) -> (Verdict, String) {
    let pts = speeds(points);
    let (x, y, last) = peak(&pts).unwrap_or_default();
    let rho = correlation(&pts);
    let verdict = if rho < -0.5 && x <= pts[0].0 {
        Verdict::Agrees
    } else if last < y {
        Verdict::Partly
    } else {
        Verdict::Disagrees
    };
    (
        verdict,
        format!(
            "at {} Hz: peak {y:.3} BL/s at {x} m, {last:.3} BL/s at {} m; correlation of speed with wavelength {rho:+.2}",
            r.peak_tbf_hz.unwrap_or(0.0),
            pts[pts.len() - 1].0
        ),
    )
}

fn yaw_against_tbf(_: &StudyResults, points: &Points) -> (Verdict, String) {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .map(|(x, m)| (*x, m.yaw_amplitude_deg))
        .collect();
    let rho = correlation(&pts);
    let (first, last) = (pts[0], pts[pts.len() - 1]);
    let (px, py, _) = peak(&pts).unwrap_or_default();
    let (mx, my) = pts
        .iter()
        .copied()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or_default();
    (
        by_correlation(rho),
        format!(
            "yaw amplitude {:.2} deg at {} Hz and {:.2} deg at {} Hz; largest {py:.2} deg at {px} Hz, \
             smallest {my:.2} deg at {mx} Hz; correlation with TBF {rho:+.2}",
            first.1, first.0, last.1, last.0
        ),
    )
}

fn lighthill_efficiency(_: &StudyResults, points: &Points) -> (Verdict, String) {
    let lh: Vec<f64> = points.iter().map(|(_, m)| m.lighthill_efficiency).collect();
    let at_default = points
        .iter()
        .min_by(|a, b| (a.0 - 1.0).abs().total_cmp(&(b.0 - 1.0).abs()))
        .map(|(x, m)| (*x, m.lighthill_efficiency, m.froude_efficiency));
    let (lo, hi) = lh
        .iter()
        .fold((f64::MAX, f64::MIN), |a, v| (a.0.min(*v), a.1.max(*v)));
    let (x, eta, froude) = at_default.unwrap_or_default();
    let verdict = if (eta - 0.68).abs() < 0.05 {
        Verdict::Agrees
    } else if lo <= 0.68 && hi >= 0.68 {
        Verdict::Partly
    } else {
        Verdict::Disagrees
    };
    (
        verdict,
        format!(
            "eta_LH {eta:.3} at {x} Hz (Froude {}), {lo:.3} to {hi:.3} over the sweep",
            froude.map_or("n/a".into(), |f| format!("{f:.3}"))
        ),
    )
}

fn gaits(r: &StudyResults, _: &Points) -> (Verdict, String) {
    let Some(g) = &r.gaits else {
        return (Verdict::NotRun, "study not run".into());
    };
    let pi = g.performance_index.unwrap_or(f64::NAN);
    let verdict = if (pi - 0.1468).abs() < 0.05 {
        Verdict::Agrees
    } else if pi > 0.0 {
        Verdict::Partly
    } else {
        Verdict::Disagrees
    };
    let arrival = |t: Option<f64>| t.map_or("no arrival".into(), |t| format!("{t:.1} s"));
    (
        verdict,
        format!(
            "performance index {:+.1} % ({:.2} m against {:.2} m in 30 s); to the goal in {} against {}",
            100.0 * pi,
            g.lighthill.displacement_30s_m,
            g.sinusoid.displacement_30s_m,
            arrival(g.lighthill.time_to_arrive_s),
            arrival(g.sinusoid.time_to_arrive_s),
        ),
    )
}
