//! `robofish profile from-rrd`: the parameter schedule of any past session, recovered from its
//! recording so it can be replayed.

use super::UsageError;
use super::output::{out, outln};
use crate::config::profile::{Interpolation, Keyframe, Profile};
use crate::control::Param;
use crate::model::GaitKind;
use crate::recording::entities;
use crate::recording::reader::RecordingData;
use crate::recording::schema::TIMELINE_TIME;
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Args)]
pub struct ProfileArgs {
    #[command(subcommand)]
    pub command: ProfileCommand,
}

#[derive(Clone, Debug, Subcommand)]
pub enum ProfileCommand {
    /// Recover the operator's parameter schedule from a recording
    FromRrd {
        /// The recording (.rrd)
        file: PathBuf,
        /// Where to write the profile (TOML), a new file
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
        /// Overwrite a file already at --output (never the recording itself)
        #[arg(long)]
        force: bool,
    },
    /// Print the built-in fish file (profiles/fish-74cm.toml), to save a copy to edit or calibrate
    Fish,
}

/// The keyframes of the `/params` series: one at the start with every value, then one at each
/// tick where any target changed, with the values that changed.
pub fn profile_from_recording(data: &RecordingData, name: &str) -> Option<Profile> {
    let series: Vec<(Param, Vec<(i64, f64)>)> = Param::ALL
        .iter()
        .map(|p| {
            (
                *p,
                data.scalars(
                    &entities::param(entities::TARGET_PARAMS, p.key()),
                    TIMELINE_TIME,
                ),
            )
        })
        .collect();
    let gait = data.scalars(
        &entities::param(entities::TARGET_PARAMS, entities::GAIT_KEY),
        TIMELINE_TIME,
    );
    let times: Vec<i64> = series.first()?.1.iter().map(|(t, _)| *t).collect();
    let start = *times.first()?;
    let value_at = |s: &[(i64, f64)], k: usize| s.get(k).map(|(_, v)| *v);
    let gait_of = |v: f64| {
        if v >= 0.5 {
            GaitKind::Sinusoid
        } else {
            GaitKind::Lighthill
        }
    };
    let mut keyframes = vec![];
    for (k, t) in times.iter().enumerate() {
        let mut frame = Keyframe::at(((t - start) as f64 * 1e-3).round() * 1e-6);
        let mut changed = k == 0;
        for (p, s) in &series {
            let v = value_at(s, k)?;
            if k == 0 || value_at(s, k - 1).is_some_and(|prev| (prev - v).abs() > 1e-12) {
                frame.set(*p, v);
                changed = true;
            }
        }
        if let Some(g) = value_at(&gait, k)
            && (k == 0 || value_at(&gait, k - 1) != Some(g))
        {
            frame.gait = Some(gait_of(g));
            changed = true;
        }
        if changed {
            keyframes.push(frame);
        }
    }
    // End where the recording ended, so playback lasts as long.
    let end = ((times.last()? - start) as f64 * 1e-3).round() * 1e-6;
    if keyframes.last().is_some_and(|k| k.time_s < end) {
        keyframes.push(Keyframe::at(end));
    }
    Some(Profile {
        name: name.into(),
        description: format!("recovered from the recording {name}"),
        fish: None,
        interpolation: Interpolation::Hold,
        looped: false,
        keyframes,
        route_m: vec![],
    })
}

pub fn run(args: ProfileArgs) -> anyhow::Result<()> {
    match args.command {
        ProfileCommand::FromRrd {
            file,
            output,
            force,
        } => from_rrd(&file, &output, force),
        ProfileCommand::Fish => {
            out!("{}", crate::config::fish_file::PROTOTYPE_TOML);
            Ok(())
        }
    }
}

fn from_rrd(file: &Path, output: &Path, force: bool) -> anyhow::Result<()> {
    super::file_roles::FileRoles::new()
        .reads("FILE", file)
        .writes("-o", output)
        .check(force)?;
    let data = RecordingData::read(file).map_err(|e| UsageError(e.to_string()))?;
    let name = file
        .file_stem()
        .map_or("recording".into(), |s| s.to_string_lossy().into_owned());
    let profile = profile_from_recording(&data, &name).ok_or_else(|| {
        UsageError(format!(
            "{}: the recording has no /params series to recover",
            file.display()
        ))
    })?;
    let text = profile.to_toml();
    // What is written must be a profile `play` reads back.
    if let Err(e) = toml::from_str::<toml::Table>(&text) {
        anyhow::bail!("internal error: the recovered profile is not valid TOML: {e}");
    }
    if let Some(dir) = output.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| UsageError(format!("cannot create {}: {e}", dir.display())))?;
    }
    crate::config::write::replace_file(output, text.as_bytes())
        .map_err(|e| UsageError(format!("cannot write {}: {e}", output.display())))?;
    outln!(
        "{}: {} keyframes over {:.2} s -> {}",
        file.display(),
        profile.keyframes.len(),
        profile.duration_s(),
        output.display()
    );
    Ok(())
}
