//! `robofish camera`: calibrate the tank's floor from what the camera sees, and track the fish
//! in a video or a folder of images to a CSV of measured poses.

use super::UsageError;
use super::args::load_fish;
use super::camera_args::load_tank;
use super::output::outln;
use crate::config::tank_file::{TankFile, with_calibration};
use crate::vision::detect::TagDetector;
use crate::vision::floor::{FloorMap, ImagePointOnFloor, calibrate};
use crate::vision::pose::Measurement;
use crate::vision::source::{CameraSpec, FrameSource, open_file_source};
use crate::vision::tracker::Tracker;
use crate::vision::{Frame, MeasuredPose};
use clap::{Args, Subcommand};
use nalgebra::Vector2;
use std::io::Write as _;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Args)]
pub struct CameraArgs {
    #[command(subcommand)]
    pub command: CameraCommand,
}

#[derive(Clone, Debug, Subcommand)]
pub enum CameraCommand {
    /// Map the image to the tank's floor (a homography from pixels to metres), from the tank
    /// file's corner tags seen in a frame, or from four or more points given by hand; written
    /// into the tank file's [calibration]
    Calibrate {
        /// The tank file (tank.toml): the corner tags, the markers' height, the lens if known
        #[arg(long, value_name = "FILE")]
        tank: PathBuf,
        /// What the camera sees: an image (PNG or JPEG), a video, or a folder of images (its
        /// first frame is used)
        #[arg(long, value_name = "SOURCE")]
        from: PathBuf,
        /// Points by hand instead of the corner tags: `PX,PY=X,Y;...`, pixels to tank metres,
        /// at least four, no three on a line
        #[arg(long, value_name = "POINTS")]
        points: Option<String>,
        /// Write the calibrated tank file here (a new file) instead of into --tank
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Only report the calibration; write nothing
        #[arg(long)]
        dry_run: bool,
    },
    /// Track the fish in a video or a folder of images: one CSV row a frame, lost frames
    /// marked, never guessed
    Track {
        /// A video file, or a folder of numbered images (with --fps)
        source: PathBuf,
        /// The calibrated tank file
        #[arg(long, value_name = "FILE")]
        tank: PathBuf,
        /// The fish file with its [camera] markers [default: the built-in prototype]
        #[arg(long, value_name = "FILE")]
        fish: Option<PathBuf>,
        /// Frames a second of a folder of images
        #[arg(long)]
        fps: Option<f64>,
        /// The CSV to write (a new file)
        #[arg(short, long, value_name = "FILE")]
        out: PathBuf,
        /// Overwrite a file already at --out (and at --record)
        #[arg(long)]
        force: bool,
        /// Also write a Rerun recording of the track: the video with the markers over it (an
        /// MP4 is embedded whole) and the measured fish on the tank's floor
        #[arg(long, value_name = "FILE.rrd")]
        record: Option<PathBuf>,
    },
}

pub fn run(args: CameraArgs) -> anyhow::Result<()> {
    match args.command {
        CameraCommand::Calibrate {
            tank,
            from,
            points,
            out,
            dry_run,
        } => calibrate_cmd(&tank, &from, points.as_deref(), out.as_deref(), dry_run),
        CameraCommand::Track {
            source,
            tank,
            fish,
            fps,
            out,
            force,
            record,
        } => track_cmd(&TrackArgs {
            source: &source,
            tank_path: &tank,
            fish: fish.as_deref(),
            fps,
            out: &out,
            force,
            record: record.as_deref(),
        }),
    }
}

/// The first frame of an image, a video or a folder.
fn first_frame(source: &Path) -> anyhow::Result<Frame> {
    let is_image = source
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "png" | "jpg" | "jpeg"));
    if is_image && source.is_file() {
        return crate::vision::image_file::read_grey(source)
            .map_err(|e| UsageError(format!("{}: {e}", source.display())).into());
    }
    let spec = CameraSpec::parse(&source.to_string_lossy(), Some(1.0))
        .map_err(|e| UsageError(e.to_string()))?;
    let mut frames = open_file_source(&spec).map_err(|e| UsageError(e.to_string()))?;
    frames
        .next_frame()
        .map_err(|e| UsageError(e.to_string()))?
        .ok_or_else(|| UsageError(format!("{}: it has no frames", source.display())).into())
}

/// `PX,PY=X,Y;...`.
fn parse_points(text: &str) -> Result<Vec<ImagePointOnFloor>, UsageError> {
    let pair = |s: &str| -> Option<Vector2<f64>> {
        let (a, b) = s.split_once(',')?;
        let (a, b) = (a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?);
        (a.is_finite() && b.is_finite()).then(|| Vector2::new(a, b))
    };
    let points: Vec<_> = text
        .split(';')
        .filter(|p| !p.trim().is_empty())
        .map(|p| {
            let (px, m) = p.split_once('=').ok_or_else(|| {
                UsageError(format!(
                    "--points: `{p}` is not PX,PY=X,Y (pixels = tank metres)"
                ))
            })?;
            match (pair(px), pair(m)) {
                (Some(px), Some(m)) => Ok((px, m)),
                _ => Err(UsageError(format!(
                    "--points: `{p}` is not PX,PY=X,Y with four finite numbers"
                ))),
            }
        })
        .collect::<Result<_, _>>()?;
    if points.len() < 4 {
        return Err(UsageError(format!(
            "--points: {} given; a homography needs at least four",
            points.len()
        )));
    }
    Ok(points)
}

/// The corner tags of `tank` found in `frame`, paired with where they lie.
fn corner_tag_points(tank: &TankFile, frame: &Frame) -> Result<Vec<ImagePointOnFloor>, UsageError> {
    if tank.corner_tags.is_empty() {
        return Err(UsageError(format!(
            "{}: it lists no [[corner_tag]]; give --points PX,PY=X,Y;... instead",
            tank.path.display()
        )));
    }
    let seen = TagDetector::new().detect(frame, (0, 0), 1.0);
    crate::vision::floor::corner_tag_points(tank, &seen)
        .map_err(|e| UsageError(format!("{e} (--points)")))
}

fn calibrate_cmd(
    tank_path: &Path,
    from: &Path,
    points: Option<&str>,
    out: Option<&Path>,
    dry_run: bool,
) -> anyhow::Result<()> {
    // --out is a new file, never one read (without it the calibration goes into --tank).
    super::file_roles::FileRoles::new()
        .reads("--tank", tank_path)
        .reads_source("--from", from)
        .writes_if("--out", out)
        .check(false)?;
    let tank = load_tank(tank_path)?;
    let given = points.map(parse_points).transpose()?;
    let frame = first_frame(from)?;
    let pairs = match given {
        Some(p) => p,
        None => corner_tag_points(&tank, &frame)?,
    };
    let size = (frame.width as u32, frame.height as u32);
    let calibration = calibrate(&tank, &pairs, size).map_err(|e| UsageError(e.to_string()))?;
    let floor =
        FloorMap::from_calibration(&tank, &calibration).map_err(|e| UsageError(e.to_string()))?;
    outln!(
        "calibrated from {} points in a {}x{} frame of {}",
        pairs.len(),
        frame.width,
        frame.height,
        from.display()
    );
    for (px, m) in &pairs {
        let back = floor.floor_point(*px, 0.0);
        outln!(
            "  ({:8.2}, {:8.2}) px -> ({:.4}, {:.4}) m, given ({:.4}, {:.4}) m: {:.2} mm off",
            px.x,
            px.y,
            back.x,
            back.y,
            m.x,
            m.y,
            (back - m).norm() * 1e3
        );
    }
    let centre = Vector2::new(frame.width as f64 / 2.0, frame.height as f64 / 2.0);
    let pixel_mm = (floor.floor_point(centre + Vector2::new(1.0, 0.0), 0.0)
        - floor.floor_point(centre, 0.0))
    .norm()
        * 1e3;
    outln!(
        "residual {:.2} mm RMS; {pixel_mm:.3} mm a pixel at the image's centre",
        calibration.rms_error_mm.unwrap_or(0.0)
    );
    if let Some(c) = floor.camera_centre_m() {
        outln!(
            "camera centre ({:.3}, {:.3}) m, {:.3} m above the floor",
            c.x,
            c.y,
            c.z
        );
    }
    let text = with_calibration(&tank, &calibration).map_err(|e| UsageError(e.to_string()))?;
    if dry_run {
        outln!("--dry-run: nothing written");
        return Ok(());
    }
    match out {
        Some(out) => {
            let mut file = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(out)
                .map_err(|e| UsageError(format!("--out {}: {e}", out.display())))?;
            file.write_all(text.as_bytes())?;
            outln!("written to {}", out.display());
        }
        None => {
            crate::config::write::rewrite_in_place(tank_path, text.as_bytes())
                .map_err(|e| UsageError(format!("{}: {e}", tank_path.display())))?;
            outln!("[calibration] written into {}", tank_path.display());
        }
    }
    Ok(())
}

/// The CSV's columns.
/// Frames lost where the joints cannot put the tail before the markers are doubted aloud.
const MARKER_DOUBT_FRAMES: u64 = 3;

const TRACK_HEADER: &str = "frame,time_s,found,head_x_m,head_y_m,heading_rad,tail_x_m,tail_y_m,\
                            tail_heading_rad,bend_rad,head_tag_margin,tail_tag_margin,lost";

fn track_row(frame: u64, m: &Measurement) -> String {
    let opt = |v: Option<f64>| v.map(|x| format!("{x:.6}")).unwrap_or_default();
    match m {
        Measurement::Found(p) => {
            let MeasuredPose {
                time_s,
                head_m,
                heading_rad,
                tail_m,
                tail_heading_rad,
                bend_rad,
                head_tag,
                tail_tag,
            } = p;
            format!(
                "{frame},{time_s:.6},1,{:.6},{:.6},{heading_rad:.6},{},{},{},{},{:.1},{},",
                head_m[0],
                head_m[1],
                opt(tail_m.map(|t| t[0])),
                opt(tail_m.map(|t| t[1])),
                opt(*tail_heading_rad),
                opt(*bend_rad),
                head_tag.decision_margin,
                tail_tag
                    .map(|t| format!("{:.1}", t.decision_margin))
                    .unwrap_or_default()
            )
        }
        Measurement::Lost { time_s, why } => {
            format!("{frame},{time_s:.6},0,,,,,,,,,,{why:?}")
        }
    }
}

/// What `camera track` was given.
struct TrackArgs<'a> {
    source: &'a Path,
    tank_path: &'a Path,
    fish: Option<&'a Path>,
    fps: Option<f64>,
    out: &'a Path,
    force: bool,
    record: Option<&'a Path>,
}

/// The recording of a track: the video (an MP4) embedded, then a record a frame.
fn start_track_recording(
    a: &TrackArgs,
    file: &crate::config::FishFile,
    tank: &TankFile,
    size: (usize, usize),
) -> anyhow::Result<Option<(crate::recording::RecordingSession, bool)>> {
    use crate::recording::{Existing, Pace, RecordingPath, RecordingSession, RecordingTarget};
    let Some(path) = a.record else {
        return Ok(None);
    };
    let mut info = super::session::static_info(file, "camera", 30.0);
    info.floor_m = Some(tank.floor_m);
    let target = RecordingTarget::File {
        path: RecordingPath::Given {
            path: path.to_path_buf(),
            existing: Existing::forced(a.force),
        },
        viewer_url: None,
    };
    let recording = RecordingSession::start(&target, info, Pace::FasterThanRealTime)?;
    // The viewer plays MP4 (H.264, AV1, H.265); another container is tracked, not embedded.
    let mp4 = a.source.is_file()
        && a.source
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "mp4" | "m4v" | "mov"));
    if mp4 {
        let bytes = std::fs::read(a.source)
            .map_err(|e| UsageError(format!("{}: {e}", a.source.display())))?;
        recording.log(crate::recording::Record::Video {
            bytes,
            width_px: size.0 as u32,
            height_px: size.1 as u32,
        });
    }
    Ok(Some((recording, mp4)))
}

/// One frame for the recording.
fn measured_record(
    frame: &Frame,
    m: &Measurement,
    markers_px: Vec<[f64; 2]>,
    video: bool,
    speed_m_s: Option<f64>,
) -> crate::recording::records::MeasuredRecord {
    use crate::recording::records::MeasuredRecord;
    MeasuredRecord {
        frame: frame.index,
        tick: frame.index,
        time_s: frame.time_s,
        video_time_s: video.then_some(frame.time_s),
        pose: crate::live::camera::pose_record(m),
        markers_px,
        speed_m_s,
        predicted_head_m: None,
        in_video_stream: false,
    }
}

fn track_cmd(a: &TrackArgs) -> anyhow::Result<()> {
    let (source, tank_path, fish, fps, out, force) =
        (a.source, a.tank_path, a.fish, a.fps, a.out, a.force);
    // Every output against every input, before anything is read or written.
    super::file_roles::FileRoles::new()
        .reads_source("SOURCE", source)
        .reads("--tank", tank_path)
        .reads_if("--fish", fish)
        .writes("--out", out)
        .writes_if("--record", a.record)
        .check(force)?;
    let tank = load_tank(tank_path)?;
    let floor = FloorMap::from_tank(&tank).map_err(|e| UsageError(e.to_string()))?;
    let file = load_fish(fish)?;
    let markers = super::camera_args::fish_markers(&file, &tank)?;
    let spec =
        CameraSpec::parse(&source.to_string_lossy(), fps).map_err(|e| UsageError(e.to_string()))?;
    let mut frames: Box<dyn FrameSource> =
        open_file_source(&spec).map_err(|e| UsageError(e.to_string()))?;
    let (w, h) = frames.size_px();
    floor
        .check_image_size(w, h)
        .map_err(|e| UsageError(format!("{}: {e}", source.display())))?;
    let recording = start_track_recording(a, &file, &tank, (w, h))?;
    // A camera never ends: Ctrl-C (or SIGTERM, SIGHUP) stops the tracking and keeps what was
    // tracked; so it does for a file, whose track then stops where it was asked to.
    let signals = super::signals::StopSignals::install()?;
    // Tracked into memory first: a source that fails half-way writes no CSV (and its recording
    // says where it stopped).
    let mut speed = crate::vision::speed::SpeedOverFrames::default();
    let mut tracker = Tracker::new(floor, markers, tank.marker_height_m, file.fish.clone());
    let started = std::time::Instant::now();
    let mut rows = vec![TRACK_HEADER.to_string()];
    let (mut frames_n, mut found) = (0u64, 0u64);
    let mut lost_by_why: std::collections::BTreeMap<&'static str, (u64, Option<&'static str>)> =
        Default::default();
    loop {
        let frame = match frames.next_frame() {
            Ok(Some(f)) => f,
            Ok(None) => break,
            // A Ctrl-C at the terminal reaches FFmpeg too, which then stops: the user's stop,
            // not a broken source.
            Err(_) if signals.stopped() => break,
            Err(e) => {
                if let Some((r, _)) = recording {
                    r.log(crate::recording::Record::Event {
                        tick: frames_n,
                        time_s: 0.0,
                        level: crate::recording::EventLevel::Error,
                        text: e.to_string(),
                    });
                    r.finish(None).print_warnings();
                }
                return Err(UsageError(e.to_string()).into());
            }
        };
        let m = tracker.track(&frame);
        found += u64::from(m.pose().is_some());
        if let crate::vision::pose::Measurement::Lost { why, .. } = &m {
            lost_by_why
                .entry(why.describe())
                .or_insert((0, why.likely_cause()))
                .0 += 1;
        }
        rows.push(track_row(frame.index, &m));
        frames_n += 1;
        if let Some((r, embedded)) = &recording {
            r.log(crate::recording::Record::Measured(Box::new(
                measured_record(
                    &frame,
                    &m,
                    tracker.last_markers_px(),
                    *embedded,
                    speed.push(frame.time_s, m.pose().map(|p| p.head_m)),
                ),
            )));
        }
        if signals.stopped() {
            break;
        }
    }
    if let Some(signal) = signals.which() {
        outln!("stopped by {signal} after {frames_n} frames: the track so far is written");
    }
    let elapsed = started.elapsed().as_secs_f64();
    let recorded = recording.map(|(r, _)| {
        let finished = r.finish(None);
        finished.print_warnings();
        finished.path
    });
    let mut text = rows.join("\n");
    text.push('\n');
    super::output::write_out(out, force, text.as_bytes(), "--out")?;
    outln!(
        "{}: {frames_n} frames, the fish found in {found} ({:.1} %), {:.1} frames a second; \
         written to {}",
        frames.describe(),
        100.0 * found as f64 / frames_n.max(1) as f64,
        frames_n as f64 / elapsed.max(1e-9),
        out.display()
    );
    for (why, (n, cause)) in &lost_by_why {
        outln!("lost in {n} frames: {why}");
        // A few frames so lost say more of the markers than of the frames.
        if let Some(cause) = cause.filter(|_| *n >= MARKER_DOUBT_FRAMES) {
            outln!("  {cause}");
        }
    }
    if let Some(Some(path)) = recorded {
        outln!("recording: {}", path.display());
    }
    // A camera device streams until it is stopped: a signal is its end. A video or a folder
    // stopped part way exits as a run a signal stopped.
    if matches!(spec, CameraSpec::Device(_)) {
        return Ok(());
    }
    Ok(signals.exit_status()?)
}
