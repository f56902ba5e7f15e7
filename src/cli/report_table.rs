//! The `sim` report as a table for people.

use crate::sim::{SimReport, SwimReport};
use std::fmt::Write;

fn opt(v: Option<f64>, digits: usize, unit: &str) -> String {
    match v {
        Some(x) => format!("{x:.digits$}{unit}"),
        None => "n/a".into(),
    }
}

/// The section-6 figures as `(label, value)` rows.
pub fn swim_rows(w: &SwimReport) -> Vec<(&'static str, String)> {
    vec![
        (
            "report window",
            format!(
                "{:.2} to {:.2} s ({} periods, {:.3} Hz)",
                w.window_start_s, w.window_end_s, w.window_periods, w.frequency_hz
            ),
        ),
        (
            "swimming speed U",
            format!("{:.4} m/s ({:.3} BL/s)", w.speed_m_s, w.speed_bl_s),
        ),
        ("direction of travel", format!("{:.2} deg", w.direction_deg)),
        ("yaw amplitude", format!("{:.2} deg", w.yaw_amplitude_deg)),
        (
            "mean yaw rate",
            format!("{:.3} deg/s", w.mean_yaw_rate_deg_s),
        ),
        ("Strouhal number", opt(w.strouhal, 3, "")),
        ("stride", format!("{:.3} BL per beat", w.stride_bl)),
        (
            "tail-tip amplitude",
            format!("{:.4} m", w.tail_tip_amplitude_m),
        ),
        ("thrust T (Lighthill)", format!("{:.4} N", w.thrust_n)),
        (
            "mean joint power P",
            format!("{:.4} W", w.mean_joint_power_w),
        ),
        (
            "cost of transport P/U",
            opt(w.cost_of_transport_j_m, 3, " J/m"),
        ),
        (
            "Lighthill efficiency",
            format!(
                "{:.3} (wave speed {:.3} m/s){}",
                w.lighthill_efficiency,
                w.wave_speed_m_s,
                if w.lighthill_efficiency_outside_theory {
                    "  OUTSIDE THEORY: U > c"
                } else {
                    ""
                }
            ),
        ),
        ("Froude efficiency", opt(w.froude_efficiency, 3, "")),
        (
            "peak joint torque",
            if w.torque_limited_share > 0.0 {
                format!(
                    "{:.3} N m ({:.0} % of stall), at the motor's limit {:.0} % of the time",
                    w.peak_joint_torque_n_m,
                    100.0 * w.torque_to_stall_ratio,
                    100.0 * w.torque_limited_share
                )
            } else {
                format!(
                    "{:.3} N m ({:.0} % of stall)",
                    w.peak_joint_torque_n_m,
                    100.0 * w.torque_to_stall_ratio
                )
            },
        ),
        (
            "peak servo rate",
            format!(
                "{:.2} rad/s ({:.0} % of the servo's top speed)",
                w.peak_servo_rate_rad_s,
                100.0 * w.servo_rate_to_max_ratio
            ),
        ),
    ]
}

pub fn render(r: &SimReport, recording: Option<&str>) -> String {
    let mut out = String::new();
    let s = &r.settings;
    let _ = writeln!(
        out,
        "robofish sim: {} gait, {} hydro, {} servo, dt {} ms",
        s.gait,
        r.hydro.name(),
        r.servo.name(),
        r.dt_s * 1e3
    );
    let _ = writeln!(
        out,
        "  TBF {:.3} Hz   tail amplitude {:.3} BL   wavelength {:.3} m   envelope c2/c1 {}   steering {:.1} deg",
        s.frequency_hz,
        s.tail_amplitude_bl,
        s.wavelength_m,
        s.envelope_ratio,
        s.steering_rad.to_degrees()
    );
    let _ = writeln!(
        out,
        "  ran {:.2} s of simulated time (asked {:.2} s); body length {:.2} m",
        r.duration_run_s, r.duration_requested_s, r.body_length_m
    );
    let _ = writeln!(out);
    match &r.swim {
        None => {
            let _ = writeln!(
                out,
                "  no report window: the run ended before 20 periods and 30 s plus 5 periods"
            );
        }
        Some(w) => {
            let rows = swim_rows(w);
            for (k, v) in rows {
                let _ = writeln!(out, "  {k:<24}{v}");
            }
        }
    }
    let g = &r.gaits;
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "  gaits compared (30 s from rest, same hydro and servo)"
    );
    let _ = writeln!(out, "  {:<24}{:<16}{:<16}", "", "lighthill", "sinusoid");
    let both = [
        (
            "displacement",
            format!("{:.3} m", g.lighthill_displacement_30s_m),
            format!("{:.3} m", g.sinusoid_displacement_30s_m),
        ),
        (
            "speed U",
            opt(g.lighthill_speed_m_s, 4, " m/s"),
            opt(g.sinusoid_speed_m_s, 4, " m/s"),
        ),
        (
            "cost of transport",
            opt(g.lighthill_cost_of_transport_j_m, 3, " J/m"),
            opt(g.sinusoid_cost_of_transport_j_m, 3, " J/m"),
        ),
    ];
    for (label, lighthill, sinusoid) in both {
        let _ = writeln!(out, "  {label:<24}{lighthill:<16}{sinusoid:<16}");
    }
    let _ = writeln!(
        out,
        "  {:<24}{}",
        "performance index",
        g.performance_index
            .map_or("n/a".into(), |p| format!("{:+.1} %", 100.0 * p))
    );
    if let Some(n) = &r.navigation {
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "  navigation to ({:.2}, {:.2}) m: {}",
            n.goal_m[0],
            n.goal_m[1],
            match (
                n.time_to_arrive_s,
                n.fence.as_ref().and_then(|f| f.stopped_s)
            ) {
                (Some(t), _) => format!("arrived after {t:.2} s"),
                (None, Some(t)) => format!(
                    "stopped by the fence at {t:.2} s, {:.2} m short",
                    n.final_distance_m
                ),
                (None, None) => format!("gave up, {:.2} m short", n.final_distance_m),
            }
        );
        let _ = writeln!(
            out,
            "  {:<24}{:.3} m (net {:.3} m)",
            "path length", n.path_length_m, n.net_displacement_m
        );
        if let Some(f) = &n.fence {
            let _ = writeln!(
                out,
                "  {:<24}{:.3} m from a wall at the closest (margin line x {:.2} to {:.2}, y \
                 {:.2} to {:.2} m)",
                "the nose came",
                f.closest_to_wall_m,
                f.inner_m[0],
                f.inner_m[1],
                f.inner_m[2],
                f.inner_m[3]
            );
            // The fence's first doings, and how many more (`--json` has them all).
            const SHOWN: usize = 12;
            for (t, e) in f.events.iter().take(SHOWN) {
                let _ = writeln!(out, "  {t:>8.2} s  {e}");
            }
            if f.events.len() > SHOWN {
                let _ = writeln!(
                    out,
                    "  ... and {} more of the fence's (--json lists them all)",
                    f.events.len() - SHOWN
                );
            }
        }
    }
    if let Some(p) = recording {
        let _ = writeln!(out);
        let _ = writeln!(out, "  recording: {p}");
    }
    out
}
