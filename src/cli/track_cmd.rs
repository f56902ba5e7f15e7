//! `robofish track import`: a tracker's file (TRex, idtracker.ai, DeepLabCut, a marker CSV,
//! robofish's own) to a track on the tank's floor, in metres and seconds.

use super::UsageError;
use super::output::outln;
use crate::tracks::formats::{self, Choice, Format, ReadOptions};
use crate::tracks::{ToTank, Track, track_csv};
use crate::vision::floor::FloorMap;
use clap::{Args, Subcommand};
use std::io::Write as _;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Args)]
pub struct TrackArgs {
    #[command(subcommand)]
    pub command: TrackCommand,
}

#[derive(Clone, Debug, Subcommand)]
pub enum TrackCommand {
    /// Read a tracker's file and write the track on the tank's floor (metres, seconds; gaps
    /// left empty) as robofish's track CSV
    Import(ImportArgs),
}

#[derive(Clone, Debug, Args)]
pub struct ImportArgs {
    /// The tracker's file
    pub file: PathBuf,
    /// Its format [default: detected from its header]
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    /// The calibrated tank file: pixels to metres through its homography
    #[arg(long, value_name = "FILE", conflicts_with = "scale")]
    pub tank: Option<PathBuf>,
    /// A plain scale instead of a calibration, metres a pixel (image y turned up)
    #[arg(long, value_name = "M_PER_PX")]
    pub scale: Option<f64>,
    /// The tracked points' height above the calibrated floor, metres (with --tank)
    #[arg(long, value_name = "M", default_value_t = 0.0, requires = "tank")]
    pub height: f64,
    /// TRex's cm_per_pixel, to put a TRex track through --tank
    #[arg(long, value_name = "CM")]
    pub cm_per_pixel: Option<f64>,
    /// Frames a second, for a file without times
    #[arg(long)]
    pub fps: Option<f64>,
    /// DeepLabCut: points under this likelihood are gaps
    #[arg(long, value_name = "P", default_value_t = 0.6)]
    pub min_likelihood: f64,
    /// Which individual, in a file of several (a name, or idtracker.ai's number) [default:
    /// the one tracked in the most frames]
    #[arg(long, value_name = "NAME")]
    pub individual: Option<String>,
    /// The midline's points, head first, by the file's names (comma-separated) [default: all,
    /// in the file's order]
    #[arg(long, value_name = "A,B,C", value_delimiter = ',')]
    pub points: Vec<String>,
    /// The track CSV to write (a new file)
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
    /// Overwrite a file already at --out
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: TrackArgs) -> anyhow::Result<()> {
    match args.command {
        TrackCommand::Import(a) => import(&a),
    }
}

/// The plane the track is put on.
fn plane(a: &ImportArgs) -> Result<ToTank, UsageError> {
    if let Some(c) = a.cm_per_pixel
        && !(c.is_finite() && c > 0.0)
    {
        return Err(UsageError(format!(
            "--cm-per-pixel {c}: it must be a number above 0"
        )));
    }
    if let Some(path) = &a.tank {
        if !(a.height.is_finite() && (0.0..10.0).contains(&a.height)) {
            return Err(UsageError(format!(
                "--height {}: the points' height above the floor is from 0 to 10 m",
                a.height
            )));
        }
        let tank = super::camera_args::load_tank(path)?;
        let map = FloorMap::from_tank(&tank)
            .map_err(|e| UsageError(format!("--tank {}: {e}", path.display())))?;
        return Ok(ToTank::Floor {
            map: Box::new(map),
            height_m: a.height,
            cm_per_px: a.cm_per_pixel,
        });
    }
    match a.scale {
        Some(s) if s.is_finite() && s > 0.0 && s < 1.0 => Ok(ToTank::Scale { m_per_px: s }),
        Some(s) => Err(UsageError(format!(
            "--scale {s}: metres a pixel is above 0 and under 1 (0.001 is a millimetre a pixel)"
        ))),
        None => Ok(ToTank::Unscaled),
    }
}

fn import(a: &ImportArgs) -> anyhow::Result<()> {
    if let Some(f) = a.fps
        && !(f.is_finite() && f > 0.0 && f <= 10_000.0)
    {
        return Err(UsageError(format!("--fps {f}: it must be above 0 and at most 10000")).into());
    }
    if a.out == a.file {
        return Err(UsageError(format!(
            "--out {}: it is the file read; give another",
            a.out.display()
        ))
        .into());
    }
    if !a.force && std::fs::symlink_metadata(&a.out).is_ok() {
        return Err(UsageError(format!(
            "--out {}: a file is already there (--force replaces it)",
            a.out.display()
        ))
        .into());
    }
    let plane = plane(a)?;
    let options = ReadOptions {
        min_likelihood: a.min_likelihood,
        individual: a
            .individual
            .clone()
            .map_or(Choice::MostTracked, Choice::Named),
        points: a.points.clone(),
    };
    let (format, raw) =
        formats::read(&a.file, a.format, &options).map_err(|e| UsageError(e.to_string()))?;
    let track = raw
        .to_tank(&a.file, &plane, a.fps)
        .map_err(|e| UsageError(e.to_string()))?;
    let text = track_csv::to_csv(&track);
    write_out(&a.out, a.force, text.as_bytes())?;
    outln!("{}", summary(&a.file, format, &raw, &track));
    outln!("written to {}", a.out.display());
    Ok(())
}

fn write_out(out: &Path, force: bool, bytes: &[u8]) -> Result<(), UsageError> {
    if force {
        crate::config::write::replace_file(out, bytes)
    } else {
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(out)
            .and_then(|mut f| f.write_all(bytes))
    }
    .map_err(|e| UsageError(format!("--out {}: {e}", out.display())))
}

/// What was read: the format, the individual, the points and their gaps, the span and rate.
fn summary(file: &Path, format: Format, raw: &crate::tracks::RawTrack, track: &Track) -> String {
    let n = track.frames.len();
    let span = match (track.frames.first(), track.frames.last()) {
        (Some(a), Some(b)) => b.time_s - a.time_s,
        _ => 0.0,
    };
    let found = track.found_per_point();
    let points: Vec<String> = track
        .point_names
        .iter()
        .zip(&found)
        .map(|(name, k)| format!("{name} {:.1} %", 100.0 * *k as f64 / n.max(1) as f64))
        .collect();
    let mut text = format!(
        "{} ({}): {n} frames over {span:.2} s ({} frames a second), frames {} to {}",
        file.display(),
        format.name(),
        track
            .median_fps_hz()
            .map_or("one frame".to_string(), |f| format!("{f:.2}")),
        track.frames.first().map_or(0, |f| f.frame),
        track.frames.last().map_or(0, |f| f.frame),
    );
    if let Some(i) = &raw.individual {
        text.push_str(&format!("\nindividual {i}"));
        if !raw.others.is_empty() {
            text.push_str(&format!(
                " (also in the file: {}; --individual chooses)",
                raw.others.join(", ")
            ));
        }
    }
    text.push_str(&format!(
        "\npoints, head first, found in: {}",
        points.join(", ")
    ));
    text
}
