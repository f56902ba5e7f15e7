//! `robofish replay` and `robofish inspect`: looking at a recording after the run.

use super::UsageError;
use super::output::{out, outln};
use crate::recording::inspect::Inspection;
use clap::Args;
use std::path::PathBuf;

#[derive(Clone, Debug, Args)]
pub struct ReplayArgs {
    /// The recording (.rrd)
    pub file: PathBuf,
}

#[derive(Clone, Debug, Args)]
pub struct InspectArgs {
    /// The recording (.rrd)
    pub file: PathBuf,
    /// Print the summary as one JSON object
    #[arg(long)]
    pub json: bool,
}

/// Opens the recording in the Rerun viewer (the `rerun` binary on PATH).
pub fn replay(args: ReplayArgs) -> anyhow::Result<()> {
    if !args.file.is_file() {
        return Err(UsageError(format!("{}: no such recording", args.file.display())).into());
    }
    match std::process::Command::new("rerun").arg(&args.file).status() {
        Ok(status) if status.success() => Ok(()),
        Ok(status) => anyhow::bail!("the Rerun viewer exited with {status}"),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => anyhow::bail!(
            "the Rerun viewer is not on PATH: install it with `pip install rerun-sdk==0.36.3`, \
             then run `robofish replay {}` again (or `rerun {}`)",
            args.file.display(),
            args.file.display()
        ),
        Err(e) => anyhow::bail!("cannot start the Rerun viewer: {e}"),
    }
}

pub fn inspect(args: InspectArgs) -> anyhow::Result<()> {
    let inspection = Inspection::of(&args.file).map_err(|e| UsageError(e.to_string()))?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&inspection)?);
    } else {
        out!("{}", inspection.render());
    }
    Ok(())
}
