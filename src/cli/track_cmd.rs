//! `robofish track import`: a tracker's file (TRex, idtracker.ai, DeepLabCut, a marker CSV,
//! robofish's own) to a track on the tank's floor, in metres and seconds.

use super::UsageError;
use super::output::outln;
use super::track_args::TrackSourceArgs;
use crate::tracks::track_csv;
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
    #[command(flatten)]
    pub source: TrackSourceArgs,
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

fn import(a: &ImportArgs) -> anyhow::Result<()> {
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
    let read = a.source.read(&a.file)?;
    let text = track_csv::to_csv(&read.track);
    write_out(&a.out, a.force, text.as_bytes())?;
    outln!("{}", read.summary(&a.file));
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
