//! How a track file is read, for `track import` and `kinematics`: its format, the plane its
//! pixels lie on, its frame rate, the individual and the points.

use super::UsageError;
use crate::tracks::formats::{self, Choice, Format, ReadOptions};
use crate::tracks::{RawTrack, ToTank, Track};
use crate::vision::floor::FloorMap;
use clap::Args;
use std::path::Path;
use std::path::PathBuf;

#[derive(Clone, Debug, Args)]
pub struct TrackSourceArgs {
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
}

/// A track read: its format, as the file holds it, and on the tank's floor.
pub struct ReadTrack {
    pub format: Format,
    pub raw: RawTrack,
    pub track: Track,
}

impl TrackSourceArgs {
    /// The plane the track is put on.
    fn plane(&self) -> Result<ToTank, UsageError> {
        if let Some(c) = self.cm_per_pixel
            && !(c.is_finite() && (1e-4..=1e4).contains(&c))
        {
            return Err(UsageError(format!(
                "--cm-per-pixel {}: TRex's centimetres a pixel, from 0.0001 to 10000",
                crate::config::error::number(c)
            )));
        }
        if !(self.min_likelihood.is_finite() && (0.0..=1.0).contains(&self.min_likelihood)) {
            return Err(UsageError(format!(
                "--min-likelihood {}: a likelihood is from 0 to 1",
                crate::config::error::number(self.min_likelihood)
            )));
        }
        if let Some(path) = &self.tank {
            if !(self.height.is_finite() && (0.0..10.0).contains(&self.height)) {
                return Err(UsageError(format!(
                    "--height {}: the points' height above the floor is from 0 to 10 m",
                    self.height
                )));
            }
            let tank = super::camera_args::load_tank(path)?;
            let map = FloorMap::from_tank(&tank)
                .map_err(|e| UsageError(format!("--tank {}: {e}", path.display())))?;
            return Ok(ToTank::Floor {
                map: Box::new(map),
                height_m: self.height,
                cm_per_px: self.cm_per_pixel,
            });
        }
        match self.scale {
            Some(s) if s.is_finite() && (1e-9..1.0).contains(&s) => {
                Ok(ToTank::Scale { m_per_px: s })
            }
            Some(s) => Err(UsageError(format!(
                "--scale {}: metres a pixel, from 1e-9 to under 1 (0.001 is a millimetre a \
                 pixel)",
                crate::config::error::number(s)
            ))),
            None => Ok(ToTank::Unscaled),
        }
    }

    /// The track in `file`, on the tank's floor.
    pub fn read(&self, file: &Path) -> Result<ReadTrack, UsageError> {
        if let Some(f) = self.fps
            && let Err(why) = crate::vision::frame::check_fps(f)
        {
            return Err(UsageError(format!(
                "--fps {}: {why}",
                crate::config::error::number(f)
            )));
        }
        let plane = self.plane()?;
        let options = ReadOptions {
            min_likelihood: self.min_likelihood,
            individual: self
                .individual
                .clone()
                .map_or(Choice::MostTracked, Choice::Named),
            points: self.points.clone(),
        };
        let (format, raw) =
            formats::read(file, self.format, &options).map_err(|e| UsageError(e.to_string()))?;
        let track = raw
            .to_tank(file, &plane, self.fps)
            .map_err(|e| UsageError(e.to_string()))?;
        Ok(ReadTrack { format, raw, track })
    }
}

impl ReadTrack {
    /// What was read: the format, the individual, the points and their gaps, the span and
    /// rate.
    pub fn summary(&self, file: &Path) -> String {
        let track = &self.track;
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
        let first = track.frames.first().map_or(0, |f| f.frame);
        let mut text = match track.median_fps_hz() {
            Some(fps) => format!(
                "{} ({}): {n} frames over {span:.2} s ({fps:.2} frames a second), frames {first} \
                 to {}",
                file.display(),
                self.format.name(),
                track.frames.last().map_or(0, |f| f.frame),
            ),
            None => format!(
                "{} ({}): one frame, frame {first}",
                file.display(),
                self.format.name()
            ),
        };
        if let Some(i) = &self.raw.individual {
            text.push_str(&format!("\nindividual {i}"));
            if let Some(why) = &self.raw.chosen_because {
                text.push_str(&format!(": {why}"));
            }
            if !self.raw.others.is_empty() {
                let others = &self.raw.others;
                let shown = others
                    .iter()
                    .take(10)
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ");
                let more = match others.len() {
                    n if n > 10 => format!(" and {} more", n - 10),
                    _ => String::new(),
                };
                text.push_str(&format!(
                    " (also in the file: {shown}{more}; --individual chooses)"
                ));
            }
        }
        text.push_str(&format!(
            "\npoints, head first, found in: {}",
            points.join(", ")
        ));
        if let Some((share, k)) = track.out_of_order()
            && share > 0.5
        {
            let names = &track.point_names;
            text.push_str(&format!(
                "\nwarning: the points are out of order along the body in {:.0} % of the frames \
                 that have them all ({} is no farther from {} than {} is): the midline's \
                 figures (kinematics, the alignment) take them head first; give them in that \
                 order with --points",
                100.0 * share,
                names[k],
                names[0],
                names[k - 1]
            ));
        }
        text
    }

    /// A track in which no point was found in any frame is refused: there is nothing to
    /// import, and an empty track written out would pass for one.
    pub fn check_found(&self, file: &Path) -> Result<(), UsageError> {
        if self.track.found_per_point().iter().any(|&k| k > 0) {
            return Ok(());
        }
        Err(UsageError(format!(
            "{}: no point of {} was found in any of its {} frames{}: nothing to import",
            file.display(),
            self.track.point_names.join(", "),
            self.track.frames.len(),
            match &self.raw.individual {
                Some(i) => format!(" (individual {i}; --individual chooses another)"),
                None => String::new(),
            }
        )))
    }
}
