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

pub fn evaluate(r: &StudyResults) -> Vec<Claim> {
    let mut out = vec![];
    let not_run = |claim| Claim {
        claim,
        verdict: Verdict::NotRun,
        evidence: "study not run".into(),
    };
    let tbf = curve(r, "tbf", true);
    let c = "speed rises with TBF, then falls";
    if tbf.is_empty() {
        out.push(not_run(c));
    } else {
        let pts: Vec<(f64, f64)> = tbf.iter().map(|(x, m)| (*x, m.speed_bl_s)).collect();
        let (verdict, mut evidence) = rises_then_falls(&pts, "speed", "Hz");
        if let Some((_, m)) = tbf.last() {
            evidence += &format!(
                "; at {} Hz the servos run at {:.0} % of their top speed",
                m.gait.frequency_hz,
                100.0 * m.servo_rate_ratio
            );
        }
        out.push(Claim {
            claim: c,
            verdict,
            evidence,
        });
    }
    let amp = curve(r, "amplitude", true);
    let c = "speed against tail amplitude rises, then falls";
    if amp.is_empty() {
        out.push(not_run(c));
    } else {
        let pts: Vec<(f64, f64)> = amp.iter().map(|(x, m)| (*x, m.speed_bl_s)).collect();
        let (verdict, evidence) = rises_then_falls(&pts, "speed", "BL");
        out.push(Claim {
            claim: c,
            verdict,
            evidence,
        });
    }
    let wl = curve(r, "wavelength", true);
    let c = "at the TBF of peak speed, speed falls as the wavelength grows";
    if wl.is_empty() {
        out.push(not_run(c));
    } else {
        let pts: Vec<(f64, f64)> = wl.iter().map(|(x, m)| (*x, m.speed_bl_s)).collect();
        let (x, y, last) = peak(&pts).unwrap_or_default();
        let rho = correlation(&pts);
        let verdict = if rho < -0.5 && x <= pts[0].0 {
            Verdict::Agrees
        } else if last < y {
            Verdict::Partly
        } else {
            Verdict::Disagrees
        };
        out.push(Claim {
            claim: c,
            verdict,
            evidence: format!(
                "at {} Hz: peak {y:.3} BL/s at {x} m, {last:.3} BL/s at {} m; correlation of speed with wavelength {rho:+.2}",
                r.peak_tbf_hz.unwrap_or(0.0),
                pts[pts.len() - 1].0
            ),
        });
    }
    let yaw = curve(r, "yaw", true);
    let c = "yaw grows with TBF";
    if yaw.is_empty() {
        out.push(not_run(c));
        out.push(not_run("speed rises with yaw amplitude"));
    } else {
        let pts: Vec<(f64, f64)> = yaw.iter().map(|(x, m)| (*x, m.yaw_amplitude_deg)).collect();
        let rho = correlation(&pts);
        let (first, last) = (pts[0], pts[pts.len() - 1]);
        let (px, py, _) = peak(&pts).unwrap_or_default();
        out.push(Claim {
            claim: c,
            verdict: if rho > 0.8 { Verdict::Agrees } else if rho > 0.0 { Verdict::Partly } else { Verdict::Disagrees },
            evidence: format!(
                "yaw amplitude {:.2} deg at {} Hz, {py:.2} deg at {px} Hz, {:.2} deg at {} Hz; correlation with TBF {rho:+.2}",
                first.1, first.0, last.1, last.0
            ),
        });
        let sy: Vec<(f64, f64)> = yaw
            .iter()
            .map(|(_, m)| (m.yaw_amplitude_deg, m.speed_bl_s))
            .collect();
        let rho = correlation(&sy);
        out.push(Claim {
            claim: "speed rises with yaw amplitude",
            verdict: if rho > 0.8 {
                Verdict::Agrees
            } else if rho > 0.0 {
                Verdict::Partly
            } else {
                Verdict::Disagrees
            },
            evidence: format!(
                "correlation of speed with yaw amplitude over the TBF sweep {rho:+.2}"
            ),
        });
    }
    let eff = curve(r, "efficiency", true);
    let c = "Lighthill efficiency near 0.68";
    if eff.is_empty() {
        out.push(not_run(c));
    } else {
        let lh: Vec<f64> = eff.iter().map(|(_, m)| m.lighthill_efficiency).collect();
        let at_default = eff
            .iter()
            .min_by(|a, b| (a.0 - 1.0).abs().total_cmp(&(b.0 - 1.0).abs()))
            .map(|(x, m)| (*x, m.lighthill_efficiency, m.froude_efficiency));
        let (lo, hi) = lh
            .iter()
            .fold((f64::MAX, f64::MIN), |a, v| (a.0.min(*v), a.1.max(*v)));
        let (x, eta, froude) = at_default.unwrap_or_default();
        out.push(Claim {
            claim: c,
            verdict: if (eta - 0.68).abs() < 0.05 {
                Verdict::Agrees
            } else if lo <= 0.68 && hi >= 0.68 {
                Verdict::Partly
            } else {
                Verdict::Disagrees
            },
            evidence: format!(
                "eta_LH {eta:.3} at {x} Hz (Froude {}), {lo:.3} to {hi:.3} over the sweep",
                froude.map_or("n/a".into(), |f| format!("{f:.3}"))
            ),
        });
    }
    let c = "the Lighthill gait is ahead of the sinusoid by about 15 %";
    match &r.gaits {
        None => out.push(not_run(c)),
        Some(g) => {
            let pi = g.performance_index.unwrap_or(f64::NAN);
            out.push(Claim {
                claim: c,
                verdict: if (pi - 0.1468).abs() < 0.05 { Verdict::Agrees } else if pi > 0.0 { Verdict::Partly } else { Verdict::Disagrees },
                evidence: format!(
                    "performance index {:+.1} % ({:.2} m against {:.2} m in 30 s); to the goal in {} against {}",
                    100.0 * pi,
                    g.lighthill.displacement_30s_m,
                    g.sinusoid.displacement_30s_m,
                    g.lighthill.time_to_arrive_s.map_or("no arrival".into(), |t| format!("{t:.1} s")),
                    g.sinusoid.time_to_arrive_s.map_or("no arrival".into(), |t| format!("{t:.1} s")),
                ),
            });
        }
    }
    out
}
