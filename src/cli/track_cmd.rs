//! `robofish track import`: a tracker's file (TRex, idtracker.ai, DeepLabCut, a marker CSV,
//! robofish's own) to a track on the tank's floor, in metres and seconds; with `--to RUN.rrd`,
//! put on the run's timeline (the offset found from the data) and written into a copy of the
//! run's recording.

use super::UsageError;
use super::output::outln;
use super::output::write_out;
use super::track_args::TrackSourceArgs;
use crate::recording::imported_track;
use crate::recording::output_file::create_temp;
use crate::tracks::align::{AlignOptions, Alignment, align};
use crate::tracks::into_run;
use crate::tracks::run_log::RunLog;
use crate::tracks::track_csv;
use clap::{Args, Subcommand};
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
    #[arg(short, long, value_name = "FILE", required_unless_present = "to")]
    pub out: Option<PathBuf>,
    /// Overwrite a file already at --out
    #[arg(long)]
    pub force: bool,
    /// The run the video was filmed of: the track is put on its timeline and written into a
    /// copy of its recording (RUN.measured.rrd beside it; the run's file is only read)
    #[arg(long, value_name = "RUN.rrd")]
    pub to: Option<PathBuf>,
    /// The video's time on the run's timeline: `auto` finds it (and the clocks' drift) by
    /// correlating the measured tail angle with the run's; a number of seconds sets it (a run's
    /// time = video time + SECONDS)
    #[arg(
        long,
        value_name = "auto|SECONDS",
        default_value = "auto",
        requires = "to"
    )]
    pub offset: String,
}

pub fn run(args: TrackArgs) -> anyhow::Result<()> {
    match args.command {
        TrackCommand::Import(a) => import(&a),
    }
}

/// `--offset`: found, or given.
enum OffsetChoice {
    Auto,
    Seconds(f64),
}

fn offset_choice(text: &str) -> Result<OffsetChoice, UsageError> {
    if text.trim() == "auto" {
        return Ok(OffsetChoice::Auto);
    }
    match text.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && s.abs() <= 86_400.0 => Ok(OffsetChoice::Seconds(s)),
        _ => Err(UsageError(format!(
            "--offset {text}: `auto`, or seconds (a run's time = the video's + SECONDS, within \
             a day either way)"
        ))),
    }
}

fn import(a: &ImportArgs) -> anyhow::Result<()> {
    super::file_roles::FileRoles::new()
        .reads("FILE", &a.file)
        .reads_if("--tank", a.source.tank.as_deref())
        .reads_if("--to", a.to.as_deref())
        .writes_if("--out", a.out.as_deref())
        .check(a.force)?;
    let offset = offset_choice(&a.offset)?;
    // The run first: a wrong --to is said before the track is read.
    let run = match &a.to {
        Some(path) => Some(RunLog::read(path).map_err(|e| UsageError(format!("--to {e}")))?),
        None => None,
    };
    let read = a.source.read(&a.file)?;
    outln!("{}", read.summary(&a.file));
    read.check_found(&a.file)?;
    if let Some(out) = &a.out {
        let text = track_csv::to_csv(&read.track);
        write_out(out, a.force, text.as_bytes(), "--out")?;
        outln!("written to {}", out.display());
    }
    if let Some(run) = run {
        into_run(a, &read, &run, offset)?;
    }
    Ok(())
}

/// The alignment, the report of it, and the copy of the run's recording with the track.
fn into_run(
    a: &ImportArgs,
    read: &super::track_args::ReadTrack,
    run: &RunLog,
    offset: OffsetChoice,
) -> anyhow::Result<()> {
    let alignment = match offset {
        OffsetChoice::Seconds(s) => Alignment::by_hand(s),
        OffsetChoice::Auto => align(&run.signals(), &read.track, &AlignOptions::default())
            .map_err(|e| {
                UsageError(format!(
                    "{} against {}: {e}",
                    a.file.display(),
                    run.path.display()
                ))
            })?,
    };
    let report = alignment_report(&alignment);
    outln!("{report}");
    let about = format!(
        "**{}** ({}), on the timeline of **{}**\n\n{}\n",
        a.file.display(),
        read.format.name(),
        run.path.display(),
        report.replace('\n', "  \n")
    );
    let imported = into_run::on_run(&read.track, run, &alignment, about);
    let extent = into_run::extent_m(&read.track);
    let dir = match run.path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let stem = run
        .path
        .file_stem()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned());
    let written = write_new_recording(&dir, &format!("{stem}.measured"), |file| {
        imported_track::write_copy_with_track(
            &run.path,
            &run.data,
            &imported,
            extent,
            run.tick_rate_hz(),
            file,
        )
    })
    .map_err(|e| {
        UsageError(format!(
            "writing the copy of {} beside it: {e}",
            run.path.display()
        ))
    })?;
    let inside = imported
        .frames
        .iter()
        .filter(|f| f.run_tail_angle_rad.is_some())
        .count();
    outln!(
        "{} of {} frames fall within the run; written to {}",
        inside,
        imported.frames.len(),
        written.display()
    );
    Ok(())
}

/// The alignment in words: what was found, how sure, and on what it rests.
fn alignment_report(al: &Alignment) -> String {
    if al.frames_used == 0 {
        return format!(
            "offset {:+.4} s, given by hand (a run's time = the video's + offset); no drift",
            al.offset_s
        );
    }
    let mut text = format!(
        "offset {:+.4} s ± {:.4} s (a run's time = the video's + offset), drift {:+.0} ± {:.0} \
         ppm\n  from {} frames: correlation {:.3} of the measured tail angle with the run's, \
         gain {:.3}, residual {:.2} deg RMS",
        al.offset_s,
        al.offset_sigma_s,
        al.drift_ppm,
        al.drift_sigma_ppm,
        al.frames_used,
        al.correlation,
        al.gain,
        al.residual_rms_rad.to_degrees()
    );
    if let Some((r, s)) = al.runner_up {
        text.push_str(&format!(
            "\n  the next best offset, {s:+.3} s, correlates {r:.3}"
        ));
        if let Some((best, other)) = al.worst_blocks_misfit {
            text.push_str(&format!(
                " (its worst two-second blocks misfit {other:.3}, the best's {best:.3})"
            ));
        }
    }
    if let (Some((lo, hi)), Some(file)) = (al.servo_lag_shift_s, al.file_servo_lag_s) {
        let (a, b) = crate::tracks::align::SERVO_LAG_ALLOWED;
        text.push_str(&format!(
            "\n  a servo lagging {a} to {b} times the file's {:.0} ms would put it {:+.1} to \
             {:+.1} ms off, which the tail angle cannot tell from the clock: allowed for in the \
             standard error (the fit's alone {:.1} ms); identify's camera delay takes up the \
             rest",
            1e3 * file,
            1e3 * lo,
            1e3 * hi,
            1e3 * al.fit_sigma_s
        ));
    }
    match al.steering_correlation {
        Some(r) => text.push_str(&format!(
            "\n  the measured turning rate correlates {r:.2} with the steering command"
        )),
        None => text.push_str("\n  (the steering did not change: nothing to check it against)"),
    }
    text
}

/// Writes a new file `dir/stem.rrd` (`stem-2.rrd`... when taken) through `write`: into a
/// temporary file first, linked to its name only once whole, so that an interrupted write
/// never leaves a half recording under the name.
fn write_new_recording(
    dir: &Path,
    stem: &str,
    write: impl FnOnce(&mut std::fs::File) -> Result<(), String>,
) -> Result<PathBuf, String> {
    let mut temp = create_temp(dir).map_err(|e| e.to_string())?;
    if let Err(e) = write(temp.file()) {
        temp.remove();
        return Err(e);
    }
    for n in 1u32..10_000 {
        let name = if n == 1 {
            format!("{stem}.rrd")
        } else {
            format!("{stem}-{n}.rrd")
        };
        let path = dir.join(name);
        match std::fs::hard_link(&temp.path, &path) {
            Ok(()) => {
                temp.remove();
                return Ok(path);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => {
                temp.remove();
                return Err(format!("{}: {e}", path.display()));
            }
        }
    }
    temp.remove();
    Err(format!("{}: no free name", dir.join(stem).display()))
}
