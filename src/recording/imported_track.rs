//! A track imported into a run's recording (`robofish track import --to RUN.rrd`): a new file,
//! the run's messages copied as they are and the track added to the same recording under
//! `measured/...`, on the run's timeline. The run's own file is only read.
//!
//! The copy opens on a layout of its own, the measured midline and the body the servos were
//! driven to, drawn on the measured head, in one view, over the tail angle measured against the
//! run's: how well the swim followed its command shows at a glance.

use super::blueprint::{History, Layout, ViewKind, ViewSpec};
use super::entities;
use super::reader::RecordingData;
use super::schema::{TIMELINE_TICK, TIMELINE_TIME};
use rerun::RecordingStream;
use rerun::external::re_log_encoding::{DecoderApp, Encoder};
use rerun::external::re_log_types::{LogMsg, StoreKind};
use std::io::Write as _;
use std::path::Path;

type Result<T = ()> = std::result::Result<T, String>;

/// One frame of the track, on the run's timeline.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedFrame {
    /// The frame's time on the run's timeline (s), after the alignment.
    pub run_time_s: f64,
    /// The run's tick at that time.
    pub tick: i64,
    /// The frame's number in its source.
    pub frame: i64,
    /// Each point's place on the tank's floor (m), head first; `None` where it was not tracked.
    pub points_m: Vec<Option<[f64; 2]>>,
    /// The measured tail angle in the head's frame (rad), when the frame has it.
    pub tail_angle_rad: Option<f64>,
    /// The run's tail angle at that time (rad): joint 1 plus joint 2 as the servo law drove
    /// them.
    pub run_tail_angle_rad: Option<f64>,
    /// Nose, joint 1, joint 2 and tail tip of the body the servos were driven to, placed on the
    /// measured head.
    pub commanded_midline_m: Option<[[f64; 2]; 4]>,
}

/// What is added to the recording.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedTrack {
    pub point_names: Vec<String>,
    /// Where the track came from and how it was aligned (markdown), shown in the viewer.
    pub about_markdown: String,
    pub frames: Vec<ImportedFrame>,
}

const MEASURED_GREEN: u32 = 0x30F030FF;
const COMMANDED_BLUE: u32 = 0x4C9AFFFF;

fn f32_point(p: [f64; 2]) -> [f32; 2] {
    [p[0] as f32, p[1] as f32]
}

/// Logs the track to `rec` (its time set frame by frame).
fn log_track(
    rec: &RecordingStream,
    track: &ImportedTrack,
) -> std::result::Result<(), rerun::RecordingStreamError> {
    rec.log_static(
        entities::MEASURED_TRACK_POINTS,
        &rerun::TextDocument::new(track.point_names.join("\n")),
    )?;
    for (measured, commanded) in [
        (
            entities::MEASURED_MIDLINE,
            entities::MEASURED_COMMANDED_MIDLINE,
        ),
        (
            entities::MEASURED_CLOSE_MIDLINE,
            entities::MEASURED_CLOSE_COMMANDED_MIDLINE,
        ),
    ] {
        rec.log_static(
            measured,
            &rerun::LineStrips2D::update_fields()
                .with_colors([MEASURED_GREEN])
                .with_radii([0.006]),
        )?;
        rec.log_static(
            commanded,
            &rerun::LineStrips2D::update_fields()
                .with_colors([COMMANDED_BLUE])
                .with_radii([0.003])
                // Over the measured one (lines are drawn at 20): where they coincide, both show.
                .with_draw_order(25.0),
        )?;
    }
    // The path's style is the run's own (every recording carries the measured styles).
    for (e, name, color) in [
        (
            entities::MEASURED_TAIL_ANGLE_DEG,
            "measured",
            MEASURED_GREEN,
        ),
        (
            entities::MEASURED_RUN_TAIL_ANGLE_DEG,
            "the run's (joint 1 + joint 2)",
            COMMANDED_BLUE,
        ),
    ] {
        rec.log_static(
            e,
            &rerun::SeriesLines::new()
                .with_names([name])
                .with_colors([color]),
        )?;
    }
    for (i, f) in track.frames.iter().enumerate() {
        rec.set_time_sequence(TIMELINE_TICK, f.tick);
        rec.set_duration_secs(TIMELINE_TIME, f.run_time_s);
        if i == 0 {
            // At the track's start: the viewer shows it from there on.
            rec.log(
                entities::MEASURED_TRACK_ABOUT,
                &rerun::TextDocument::from_markdown(track.about_markdown.clone()),
            )?;
        }
        rec.log(
            entities::MEASURED_TRACK_FRAME,
            &rerun::Scalars::single(f.frame as f64),
        )?;
        for (i, p) in f.points_m.iter().enumerate() {
            if let Some(p) = p {
                rec.log(
                    entities::track_point(i, "x_m"),
                    &rerun::Scalars::single(p[0]),
                )?;
                rec.log(
                    entities::track_point(i, "y_m"),
                    &rerun::Scalars::single(p[1]),
                )?;
            }
        }
        // The midline through the points tracked in this frame, in order; close up, about
        // their centroid.
        let known: Vec<[f64; 2]> = f.points_m.iter().flatten().copied().collect();
        let centre = if known.is_empty() {
            [0.0, 0.0]
        } else {
            let n = known.len() as f64;
            [
                known.iter().map(|p| p[0]).sum::<f64>() / n,
                known.iter().map(|p| p[1]).sum::<f64>() / n,
            ]
        };
        let close = |p: [f64; 2]| f32_point([p[0] - centre[0], p[1] - centre[1]]);
        if known.len() >= 2 {
            let world: Vec<[f32; 2]> = known.iter().map(|p| f32_point(*p)).collect();
            let near: Vec<[f32; 2]> = known.iter().map(|p| close(*p)).collect();
            rec.log(
                entities::MEASURED_MIDLINE,
                &rerun::LineStrips2D::new([world]),
            )?;
            rec.log(
                entities::MEASURED_CLOSE_MIDLINE,
                &rerun::LineStrips2D::new([near]),
            )?;
        } else {
            rec.log(entities::MEASURED_MIDLINE, &rerun::Clear::flat())?;
            rec.log(entities::MEASURED_CLOSE_MIDLINE, &rerun::Clear::flat())?;
        }
        if let Some(Some(head)) = f.points_m.first() {
            rec.log(
                entities::MEASURED_PATH,
                &rerun::Points2D::new([f32_point(*head)]),
            )?;
        }
        match &f.commanded_midline_m {
            Some(c) if known.len() >= 2 => {
                rec.log(
                    entities::MEASURED_COMMANDED_MIDLINE,
                    &rerun::LineStrips2D::new([c.map(f32_point)]),
                )?;
                rec.log(
                    entities::MEASURED_CLOSE_COMMANDED_MIDLINE,
                    &rerun::LineStrips2D::new([c.map(close)]),
                )?;
            }
            _ => {
                rec.log(entities::MEASURED_COMMANDED_MIDLINE, &rerun::Clear::flat())?;
                rec.log(
                    entities::MEASURED_CLOSE_COMMANDED_MIDLINE,
                    &rerun::Clear::flat(),
                )?;
            }
        }
        if let Some(a) = f.tail_angle_rad {
            rec.log(
                entities::MEASURED_TAIL_ANGLE_DEG,
                &rerun::Scalars::single(a.to_degrees()),
            )?;
        }
        if let Some(a) = f.run_tail_angle_rad {
            rec.log(
                entities::MEASURED_RUN_TAIL_ANGLE_DEG,
                &rerun::Scalars::single(a.to_degrees()),
            )?;
        }
    }
    Ok(())
}

/// The layout the copy opens on: the measured midline and the commanded body in one view over
/// the track's extent, beside the tail angles and the run's joints and parameters.
pub fn layout(extent_m: [f64; 4]) -> Layout {
    let series = |name: &str, list: &[&str]| {
        let contents: Vec<String> = list.iter().map(|e| format!("+ /{e}")).collect();
        let contents: Vec<&str> = contents.iter().map(String::as_str).collect();
        Layout::View(ViewSpec::new(ViewKind::TimeSeries, name, "/", &contents))
    };
    let floor = Layout::View(
        ViewSpec::new(
            ViewKind::Spatial2D,
            "Tank floor (m): the MEASURED midline (green), the commanded body on its head (blue)",
            &format!("/{}", entities::MEASURED_WORLD),
            &[
                &format!("+ /{}", entities::MEASURED_MIDLINE),
                &format!("+ /{}", entities::MEASURED_COMMANDED_MIDLINE),
                &format!("+ /{}", entities::MEASURED_PATH),
            ],
        )
        .with_history(entities::MEASURED_PATH, History::All)
        .with_bounds(extent_m),
    );
    let close = Layout::View(
        ViewSpec::new(
            ViewKind::Spatial2D,
            "Close up (m, about the midline's centroid): MEASURED (green), commanded (blue)",
            &format!("/{}", entities::MEASURED_CLOSE),
            &["+ $origin/**"],
        )
        .with_bounds([-0.55, 0.55, -0.3, 0.3]),
    );
    let floor = Layout::Vertical(vec![floor, close], vec![1.0, 1.0]);
    let about = Layout::View(ViewSpec::new(
        ViewKind::TextDocument,
        "The track",
        &format!("/{}", entities::MEASURED_TRACK_ABOUT),
        &["+ $origin"],
    ));
    let column = Layout::Vertical(
        vec![
            series(
                "Tail angle in the head's frame (deg): measured, the run's",
                &[
                    entities::MEASURED_TAIL_ANGLE_DEG,
                    entities::MEASURED_RUN_TAIL_ANGLE_DEG,
                ],
            ),
            series(
                "Joints (deg): commanded and actual",
                &[entities::JOINT_ANGLES],
            ),
            series(
                "Tail-beat frequency (Hz), applied",
                &[&entities::param(entities::APPLIED_PARAMS, "frequency_hz")],
            ),
            about,
        ],
        vec![2.0, 2.0, 1.0, 1.5],
    );
    Layout::Named(
        "Measured against commanded",
        Box::new(Layout::Horizontal(vec![floor, column], vec![3.0, 2.0])),
    )
}

/// Writes `out`: the recording at `original` (read already as `data`) with `track` added to it,
/// opening on [`layout`]. The original's blueprint is left out (the copy's replaces it); every
/// other message is copied as it is.
pub fn write_copy_with_track(
    original: &Path,
    data: &RecordingData,
    track: &ImportedTrack,
    extent_m: [f64; 4],
    tick_rate_hz: f64,
    out: &mut std::fs::File,
) -> Result {
    let store = data.store_id();
    let (rec, storage) = rerun::RecordingStreamBuilder::new(store.application_id().clone())
        .recording_id(store.recording_id().clone())
        .memory()
        .map_err(|e| e.to_string())?;
    log_track(&rec, track).map_err(|e| e.to_string())?;
    super::blueprint::send(&rec, &layout(extent_m), tick_rate_hz).map_err(|e| e.to_string())?;
    let _ = rec.flush_blocking();
    let added: Vec<LogMsg> = storage.take();

    // Only the whole messages of a file cut short: the reader found where they end.
    let file = std::fs::File::open(original).map_err(|e| format!("{}: {e}", original.display()))?;
    let whole = std::io::Read::take(file, data.whole_bytes);
    let decoder =
        DecoderApp::decode_eager(std::io::BufReader::new(whole)).map_err(|e| e.to_string())?;
    // A run cut short: everything before the damage is copied (as the reader reads it).
    let original = decoder.map_while(|m| m.ok()).filter(|m| match m {
        LogMsg::SetStoreInfo(info) => info.info.store_id.kind() == StoreKind::Recording,
        LogMsg::ArrowMsg(id, _) => id.kind() == StoreKind::Recording,
        LogMsg::BlueprintActivationCommand(_) => false,
    });
    let added = added.into_iter().filter(
        |m| !matches!(m, LogMsg::SetStoreInfo(i) if i.info.store_id.kind() == StoreKind::Recording),
    );
    // Streamed: a long run's recording is never held in memory whole.
    encode(original.chain(added), out)
}

/// Writes a new recording named `name` into `out`: what `log` logs, in memory first, then
/// encoded (the recordings `robofish kinematics` and `robofish identify` write whole).
pub fn write_new(
    name: &str,
    out: &mut std::fs::File,
    log: impl FnOnce(&rerun::RecordingStream) -> std::result::Result<(), rerun::RecordingStreamError>,
) -> Result {
    let (rec, storage) = rerun::RecordingStreamBuilder::new("robofish")
        .recording_name(name)
        .memory()
        .map_err(|e| e.to_string())?;
    log(&rec).map_err(|e| e.to_string())?;
    let _ = rec.flush_blocking();
    encode(storage.take().into_iter(), out)
}

/// Writes `messages` to `out` as a recording, with Rerun's encoder, and syncs it.
pub fn encode(messages: impl Iterator<Item = LogMsg>, out: &mut std::fs::File) -> Result {
    let writer =
        std::io::BufWriter::with_capacity(1 << 20, out.try_clone().map_err(|e| e.to_string())?);
    let mut encoder = Encoder::new_eager(
        rerun::external::re_build_info::CrateVersion::LOCAL,
        rerun::external::re_log_encoding::rrd::EncodingOptions::PROTOBUF_COMPRESSED,
        writer,
    )
    .map_err(|e| e.to_string())?;
    for m in messages {
        encoder.append(&m).map_err(|e| e.to_string())?;
    }
    encoder.finish().map_err(|e| e.to_string())?;
    let mut writer = encoder.into_inner().map_err(|e| e.to_string())?;
    writer.flush().map_err(|e| e.to_string())?;
    drop(writer);
    out.sync_all().map_err(|e| e.to_string())
}

/// An imported track read back: the points' names and, per frame, its time on the run's
/// timeline (s) and each point's place (m).
pub type TrackFrames = (Vec<String>, Vec<(f64, Vec<Option<[f64; 2]>>)>);

/// The track a recording holds under `measured/track/...`, if it holds one.
pub fn read_track(data: &RecordingData) -> Option<TrackFrames> {
    let names: Vec<String> = data
        .text_document(entities::MEASURED_TRACK_POINTS)?
        .lines()
        .map(str::to_string)
        .collect();
    let frames = data.scalars(entities::MEASURED_TRACK_FRAME, TIMELINE_TIME);
    let mut by_time: std::collections::BTreeMap<i64, Vec<Option<[f64; 2]>>> = frames
        .iter()
        .map(|(t, _)| (*t, vec![None; names.len()]))
        .collect();
    for i in 0..names.len() {
        let xs = data.scalars(&entities::track_point(i, "x_m"), TIMELINE_TIME);
        let ys: std::collections::BTreeMap<i64, f64> = data
            .scalars(&entities::track_point(i, "y_m"), TIMELINE_TIME)
            .into_iter()
            .collect();
        for (t, x) in xs {
            if let (Some(y), Some(points)) = (ys.get(&t), by_time.get_mut(&t)) {
                points[i] = Some([x, *y]);
            }
        }
    }
    Some((
        names,
        by_time
            .into_iter()
            .map(|(t, p)| (t as f64 * 1e-9, p))
            .collect(),
    ))
}
