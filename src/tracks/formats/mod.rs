//! The trackers' files, each read by its own module to a [`RawTrack`]: the format is detected
//! from the file's name and first bytes, or given.

pub mod csv_rows;
pub mod dlc;
pub mod h5;
pub mod idtracker;
pub mod markers;
pub mod npz;
pub mod robofish;
pub mod sleap;
pub mod trex;

use super::error::{TrackError, read_track_file};
use super::track::RawTrack;
use std::path::Path;

/// The formats `track import` reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// TRex's per-individual CSV export (`frame`, `time`, `X`, `Y`, `missing`, ...; cm).
    Trex,
    /// TRex's per-individual NPZ export (the same fields, an array each).
    TrexNpz,
    /// idtracker.ai's `trajectories.csv` (`seconds`, then `x1, y1, x2, y2, ...`; pixels).
    Idtracker,
    /// idtracker.ai's `trajectories.h5` (`trajectories`: frames x animals x 2; pixels).
    IdtrackerH5,
    /// DeepLabCut's CSV (3 header rows, or 4 for a multi-animal project; pixels).
    Dlc,
    /// SLEAP's analysis HDF5 (`tracks`, `node_names`, `track_occupancy`; pixels).
    Sleap,
    /// A plain marker CSV: a row a frame, `x0, y0, x1, y1, ...` in pixels, head first.
    Markers,
    /// robofish's own tracks: `camera track`'s CSV, or `track import`'s.
    Robofish,
}

impl Format {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Format::Trex => "trex",
            Format::TrexNpz => "trex-npz",
            Format::Idtracker => "idtracker",
            Format::IdtrackerH5 => "idtracker-h5",
            Format::Sleap => "sleap",
            Format::Dlc => "dlc",
            Format::Markers => "markers",
            Format::Robofish => "robofish",
        }
    }
}

/// An individual chosen in a file that holds several.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Choice {
    /// The one tracked in the most frames.
    #[default]
    MostTracked,
    /// By its name in the file (DeepLabCut's `individuals`) or its number (idtracker.ai's
    /// 1, 2, ...).
    Named(String),
}

/// What a reader needs beyond the file.
#[derive(Clone, Debug)]
pub struct ReadOptions {
    /// DeepLabCut: points under this likelihood are gaps.
    pub min_likelihood: f64,
    /// Which individual, in a file of several.
    pub individual: Choice,
    /// The midline's points, head first, by name (all the file's, in its order, when empty).
    pub points: Vec<String>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            min_likelihood: 0.6,
            individual: Choice::MostTracked,
            points: Vec::new(),
        }
    }
}

/// Reads a track file, in `format` or the one detected.
pub fn read(
    path: &Path,
    format: Option<Format>,
    options: &ReadOptions,
) -> Result<(Format, RawTrack), TrackError> {
    let bytes = read_track_file(path)?;
    let format = match format {
        Some(f) => f,
        None => detect(path, &bytes)?,
    };
    let track = match format {
        Format::Trex => trex::read(path, &bytes, options)?,
        Format::TrexNpz => trex::read_npz(path, &bytes, options)?,
        Format::Idtracker => idtracker::read(path, &bytes, options)?,
        Format::IdtrackerH5 => idtracker::read_h5(path, &bytes, options)?,
        Format::Sleap => sleap::read(path, &bytes, options)?,
        Format::Dlc => dlc::read(path, &bytes, options)?,
        Format::Markers => markers::read(path, &bytes, options)?,
        Format::Robofish => robofish::read(path, &bytes, options)?,
    };
    if track.frames.is_empty() {
        return Err(TrackError::file(path, "it has a header but no frames"));
    }
    Ok((format, track))
}

/// The format of a file from its first line.
pub fn detect(path: &Path, bytes: &[u8]) -> Result<Format, TrackError> {
    if bytes.is_empty() {
        return Err(TrackError::file(path, "it is empty"));
    }
    let head = &bytes[..bytes.len().min(64 * 1024)];
    if head.starts_with(b"PK\x03\x04") || head.starts_with(b"PK\x05\x06") {
        // A ZIP: NumPy's NPZ, as TRex exports it.
        return Ok(Format::TrexNpz);
    }
    if head.starts_with(b"\x89HDF\r\n\x1a\n") {
        let h5 = h5::H5::open(path, bytes)?;
        if sleap::looks_like(&h5) {
            return Ok(Format::Sleap);
        }
        if idtracker::looks_like_h5(&h5) {
            return Ok(Format::IdtrackerH5);
        }
        if let Some(group) = h5.pandas_table() {
            return Err(TrackError::file(
                path,
                format!(
                    "a pandas table (`{group}/table`, written by DataFrame.to_hdf through \
                     PyTables), as DeepLabCut's .h5 output is; robofish reads DeepLabCut's CSV: \
                     analyse with deeplabcut.analyze_videos(..., save_as_csv=True), or convert \
                     this file with python3 -c \"import pandas as pd; \
                     pd.read_hdf('{name}').to_csv('{stem}.csv')\"",
                    name = path.file_name().unwrap_or_default().to_string_lossy(),
                    stem = path.file_stem().unwrap_or_default().to_string_lossy(),
                ),
            ));
        }
        let held = h5.contents(12);
        return Err(TrackError::file(
            path,
            format!(
                "an HDF5 file that is neither SLEAP's analysis export (`tracks`, \
                 `node_names`) nor idtracker.ai's (`trajectories`); it holds {}",
                if held.is_empty() {
                    "no dataset".to_string()
                } else {
                    held.join(", ")
                }
            ),
        ));
    }
    // The first line that is not empty or a comment, however long (a marker CSV of many
    // points has lines of more than 64 KB).
    let first_line = bytes
        .split(|b| *b == b'\n')
        .take(1000)
        .map(|l| l.strip_suffix(b"\r").unwrap_or(l))
        .find(|l| !l.iter().all(u8::is_ascii_whitespace) && !l.starts_with(b"#"))
        .unwrap_or(b"");
    let text = String::from_utf8_lossy(first_line);
    let first: &str = &text;
    let cells: Vec<String> = first.split(',').map(|c| c.trim().to_string()).collect();
    if dlc::looks_like(&cells) {
        return Ok(Format::Dlc);
    }
    if robofish::looks_like(&cells) {
        return Ok(Format::Robofish);
    }
    if trex::looks_like(&cells) {
        return Ok(Format::Trex);
    }
    if idtracker::looks_like(&cells) {
        return Ok(Format::Idtracker);
    }
    if markers::looks_like(&cells) {
        return Ok(Format::Markers);
    }
    Err(TrackError::line(
        path,
        1,
        None,
        format!(
            "`{}` is not a header robofish knows (TRex, idtracker.ai, DeepLabCut, a marker \
             CSV, robofish's own): give --format",
            first.chars().take(80).collect::<String>()
        ),
    ))
}

/// The individual to read: the one asked for, or the one tracked in the most frames.
pub fn choose_individual(
    path: &Path,
    counts: &[(String, usize)],
    choice: &Choice,
) -> Result<(String, String), TrackError> {
    let names = || {
        counts
            .iter()
            .map(|(n, _)| n.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    match choice {
        Choice::Named(name) => counts
            .iter()
            .find(|(n, _)| n == name)
            .map(|(n, k)| (n.clone(), format!("named by --individual (tracked {k})")))
            .ok_or_else(|| {
                TrackError::file(
                    path,
                    format!("--individual {name}: the file holds {}", names()),
                )
            }),
        Choice::MostTracked => {
            // The first of the most tracked, in the file's order: a tie is said, not hidden.
            let most = counts
                .iter()
                .map(|(_, k)| *k)
                .max()
                .ok_or_else(|| TrackError::file(path, "it holds no individual"))?;
            let tied: Vec<&str> = counts
                .iter()
                .filter(|(_, k)| *k == most)
                .map(|(n, _)| n.as_str())
                .collect();
            let why = if tied.len() > 1 {
                format!(
                    "tracked as often as {} ({most}): the first in the file taken",
                    tied[1..].join(", ")
                )
            } else {
                let next = counts
                    .iter()
                    .filter(|(n, _)| n != tied[0])
                    .map(|(_, k)| *k)
                    .max();
                match next {
                    Some(k) => format!("tracked the most ({most} against {k})"),
                    None => format!("tracked {most}"),
                }
            };
            Ok((tied[0].to_string(), why))
        }
    }
}

/// The indices of the points to read, head first: those named by `--points`, in its order, or
/// all of them.
pub fn point_order(
    path: &Path,
    names: &[String],
    wanted: &[String],
) -> Result<Vec<usize>, TrackError> {
    if wanted.is_empty() {
        return Ok((0..names.len()).collect());
    }
    wanted
        .iter()
        .map(|w| {
            names.iter().position(|n| n == w).ok_or_else(|| {
                TrackError::file(
                    path,
                    format!(
                        "--points: no point `{w}`; the file has {}",
                        names.join(", ")
                    ),
                )
            })
        })
        .collect()
}
