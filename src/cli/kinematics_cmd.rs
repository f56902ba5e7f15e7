//! `robofish kinematics`: the body wave a fish swam, from a track of three or more points
//! along its midline (any format `track import` reads), as a table and a CSV.

use super::UsageError;
use super::output::outln;
use super::track_args::TrackSourceArgs;
use crate::tracks::kinematics::{Kinematics, KinematicsOptions, analyse};
use clap::Args;
use std::path::PathBuf;

#[derive(Clone, Debug, Args)]
pub struct KinematicsArgs {
    /// The track: robofish's track CSV, or a tracker's file (as `track import` reads it)
    pub file: PathBuf,
    #[command(flatten)]
    pub source: TrackSourceArgs,
    /// The part of the track analysed, seconds: `T0,T1` [default: all of it]
    #[arg(long, value_name = "T0,T1")]
    pub window: Option<String>,
    /// The body length BL, metres [default: the tracked midline's length]
    #[arg(long, value_name = "M")]
    pub body_length: Option<f64>,
    /// Where the wave's envelope starts, metres behind the first point (robofish's robot: its
    /// joint 1, 0.27 m behind the nose)
    #[arg(long, value_name = "M", default_value_t = 0.0)]
    pub wave_origin: f64,
    /// Also write the figures and each point's wave to this CSV (a new file)
    #[arg(short, long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Overwrite a file already at --out
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: KinematicsArgs) -> anyhow::Result<()> {
    let window_s = match a.window.as_deref() {
        None => None,
        Some(text) => {
            let times: Vec<Option<f64>> = text
                .split(',')
                .map(|t| t.trim().parse::<f64>().ok().filter(|t| t.is_finite()))
                .collect();
            match times.as_slice() {
                [Some(t0), Some(t1)] if t1 > t0 => Some((*t0, *t1)),
                _ => {
                    return Err(UsageError(format!(
                        "--window {text}: two times in seconds, T0,T1, the first before the \
                         second"
                    ))
                    .into());
                }
            }
        }
    };
    if let Some(b) = a.body_length
        && !(b.is_finite() && b > 0.0 && b < 100.0)
    {
        return Err(UsageError(format!(
            "--body-length {b}: a body length in metres, above 0 and under 100"
        ))
        .into());
    }
    if !(a.wave_origin.is_finite() && a.wave_origin >= 0.0) {
        return Err(UsageError(format!(
            "--wave-origin {}: metres behind the first point, 0 or more",
            a.wave_origin
        ))
        .into());
    }
    if let Some(out) = &a.out
        && !a.force
        && std::fs::symlink_metadata(out).is_ok()
    {
        return Err(UsageError(format!(
            "--out {}: a file is already there (--force replaces it)",
            out.display()
        ))
        .into());
    }
    let read = a.source.read(&a.file)?;
    outln!("{}", read.summary(&a.file));
    let options = KinematicsOptions {
        window_s,
        body_length_m: a.body_length,
        wave_origin_m: a.wave_origin,
    };
    let k = analyse(&read.track, &options)
        .map_err(|e| UsageError(format!("{}: {e}", a.file.display())))?;
    outln!("{}", table(&k));
    if let Some(out) = &a.out {
        let text = csv(&k);
        if a.force {
            crate::config::write::replace_file(out, text.as_bytes())
        } else {
            std::fs::write(out, text.as_bytes())
        }
        .map_err(|e| UsageError(format!("--out {}: {e}", out.display())))?;
        outln!("written to {}", out.display());
    }
    Ok(())
}

/// The figures, each with its unit (absent ones as `-`).
fn figures(k: &Kinematics) -> Vec<(&'static str, Option<f64>, &'static str)> {
    vec![
        ("tail-beat frequency", Some(k.frequency_hz), "Hz"),
        (
            "  its resolution 1/T",
            Some(k.frequency_resolution_hz),
            "Hz",
        ),
        ("  its standard error", Some(k.frequency_sigma_hz), "Hz"),
        ("tail beats", Some(k.beats), ""),
        ("speed", Some(k.speed_m_s), "m/s"),
        ("speed", Some(k.speed_bl_s()), "BL/s"),
        ("tail amplitude", Some(k.tail_amplitude_bl()), "BL"),
        ("envelope c1", Some(k.c1), ""),
        ("envelope c2", Some(k.c2), ""),
        ("  envelope residual", Some(k.envelope_residual_bl), "BL"),
        ("wavelength", k.wavelength_m, "m"),
        ("wave speed c", k.wave_speed_m_s(), "m/s"),
        ("slip U/c", k.slip(), ""),
        ("Strouhal", k.strouhal(), ""),
        ("stride", Some(k.stride_bl()), "BL"),
        (
            "head yaw amplitude",
            Some(k.head_yaw_amplitude_rad.to_degrees()),
            "deg",
        ),
        ("Lighthill efficiency", k.lighthill_efficiency(), ""),
        ("body length", Some(k.body_length_m), "m"),
    ]
}

fn table(k: &Kinematics) -> String {
    let mut out = format!(
        "window {:.2} to {:.2} s, {} frames ({} with a point missing, left out)\n",
        k.window_s.0, k.window_s.1, k.frames_used, k.frames_incomplete
    );
    for (name, value, unit) in figures(k) {
        let v = value.map_or("-".to_string(), |v| format!("{v:.4}"));
        out.push_str(&format!("  {name:<24} {v:>10} {unit}\n"));
    }
    if k.lighthill_efficiency().is_some_and(|e| e > 1.0) {
        out.push_str("  (U > c: Lighthill's efficiency is outside the theory)\n");
    }
    out.push_str("  point            s (m)   amplitude (m)   phase (rad)   residual (m)\n");
    for p in &k.points {
        out.push_str(&format!(
            "  {:<14} {:>7.3} {:>15.4} {:>13.3} {:>14.4}\n",
            p.name, p.s_m, p.amplitude_m, p.phase_rad, p.residual_m
        ));
    }
    for w in &k.warnings {
        out.push_str(&format!("note: {w}\n"));
    }
    out.trim_end().to_string()
}

fn csv(k: &Kinematics) -> String {
    let mut out = String::from("figure,value,unit\n");
    for (name, value, unit) in figures(k) {
        out.push_str(&format!(
            "{},{},{unit}\n",
            name.trim(),
            value.map_or(String::new(), |v| format!("{v}"))
        ));
    }
    for p in &k.points {
        out.push_str(&format!("{} s,{},m\n", p.name, p.s_m));
        out.push_str(&format!("{} amplitude,{},m\n", p.name, p.amplitude_m));
        out.push_str(&format!("{} phase,{},rad\n", p.name, p.phase_rad));
    }
    out
}
