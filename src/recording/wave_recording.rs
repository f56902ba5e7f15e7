//! `robofish kinematics --record FILE.rrd`: the body wave a fish swam, as a recording of its
//! own. The midline over time in the path's frame (so the wave stands still but for its
//! travel) with the sinusoids fitted to each point drawn over it, each point's lateral motion
//! against its fit, and the envelope along the body: measured, fitted, commanded and the
//! simulator's.

use super::blueprint::{Layout, ViewKind, ViewSpec};
use super::schema::TIMELINE_TIME;
use rerun::RecordingStream;

type Result<T = ()> = std::result::Result<T, rerun::RecordingStreamError>;

pub const BODY: &str = "wave/body";
pub const BODY_MEASURED: &str = "wave/body/measured";
pub const BODY_FITTED: &str = "wave/body/fitted";
/// The envelope's plot: its view's origin, and under it the plot turned y up (a 2D view draws
/// +y downward, as in an image).
pub const ENVELOPE: &str = "wave/envelope";
pub const ENVELOPE_PLOT: &str = "wave/envelope/y_up";
pub const ENVELOPE_MEASURED: &str = "wave/envelope/y_up/measured";
pub const ENVELOPE_FITTED: &str = "wave/envelope/y_up/fitted";
pub const ENVELOPE_COMMANDED: &str = "wave/envelope/y_up/commanded";
pub const ENVELOPE_SIMULATOR: &str = "wave/envelope/y_up/simulator";
pub const REPORT: &str = "wave/report";

/// One point's lateral motion, measured and fitted (m).
pub fn lateral(index: usize, which: &str) -> String {
    format!("wave/lateral/p{index}/{which}")
}

/// One frame, in the path's frame (m ahead of the centroid's place on the path, m to its left).
#[derive(Clone, Debug, PartialEq)]
pub struct BodyFrame {
    pub time_s: f64,
    pub measured_m: Vec<[f64; 2]>,
    pub fitted_m: Vec<[f64; 2]>,
}

/// What the recording shows.
#[derive(Clone, Debug, PartialEq)]
pub struct WaveRecording {
    pub point_names: Vec<String>,
    pub frames: Vec<BodyFrame>,
    /// `(s / BL, A / BL)`: the points' amplitudes, the fitted envelope, the commanded one, the
    /// simulator's points.
    pub envelope_measured: Vec<[f64; 2]>,
    pub envelope_fitted: Vec<[f64; 2]>,
    pub envelope_commanded: Option<Vec<[f64; 2]>>,
    pub envelope_simulator: Option<Vec<[f64; 2]>>,
    /// The figures' table (markdown).
    pub report_markdown: String,
    /// The body's half extent in the path's frame (m), for the view's bounds.
    pub half_extent_m: [f64; 2],
}

const MEASURED: u32 = 0x30F030FF;
const FITTED: u32 = 0xFFA040FF;
const COMMANDED: u32 = 0x4C9AFFFF;
const SIMULATOR: u32 = 0xA0A0A0FF;

fn f32s(points: &[[f64; 2]]) -> Vec<[f32; 2]> {
    points.iter().map(|p| [p[0] as f32, p[1] as f32]).collect()
}

/// Logs `w` to `rec`.
pub fn log(rec: &RecordingStream, w: &WaveRecording) -> Result {
    rec.log_static(
        ENVELOPE_PLOT,
        &rerun::Transform3D::from_scale([1.0, -1.0, 1.0]),
    )?;
    // The figures and the envelopes hold for the whole window: logged at its start.
    rec.set_duration_secs(TIMELINE_TIME, w.frames.first().map_or(0.0, |f| f.time_s));
    rec.log(
        REPORT,
        &rerun::TextDocument::from_markdown(w.report_markdown.clone()),
    )?;
    rec.log(
        ENVELOPE_MEASURED,
        &rerun::Points2D::new(f32s(&w.envelope_measured))
            .with_colors([MEASURED])
            .with_radii([0.004])
            // Over the simulator's larger points where they coincide (points draw at 30).
            .with_draw_order(35.0),
    )?;
    rec.log(
        ENVELOPE_FITTED,
        &rerun::LineStrips2D::new([f32s(&w.envelope_fitted)])
            .with_colors([MEASURED])
            .with_radii([0.0015]),
    )?;
    if let Some(c) = &w.envelope_commanded {
        rec.log(
            ENVELOPE_COMMANDED,
            &rerun::LineStrips2D::new([f32s(c)])
                .with_colors([COMMANDED])
                .with_radii([0.0015]),
        )?;
    }
    if let Some(s) = &w.envelope_simulator {
        rec.log(
            ENVELOPE_SIMULATOR,
            &rerun::Points2D::new(f32s(s))
                .with_colors([SIMULATOR])
                .with_radii([0.006]),
        )?;
    }
    rec.log_static(
        BODY_MEASURED,
        &rerun::LineStrips2D::update_fields()
            .with_colors([MEASURED])
            .with_radii([0.006]),
    )?;
    rec.log_static(
        BODY_FITTED,
        &rerun::LineStrips2D::update_fields()
            .with_colors([FITTED])
            .with_radii([0.003])
            .with_draw_order(25.0),
    )?;
    for (i, name) in w.point_names.iter().enumerate() {
        for (which, color) in [("measured", MEASURED), ("fitted", FITTED)] {
            rec.log_static(
                lateral(i, which),
                &rerun::SeriesLines::new()
                    .with_names([format!("{name} {which}")])
                    .with_colors([color]),
            )?;
        }
    }
    for f in &w.frames {
        rec.set_duration_secs(TIMELINE_TIME, f.time_s);
        rec.log(
            BODY_MEASURED,
            &rerun::LineStrips2D::new([f32s(&f.measured_m)]),
        )?;
        rec.log(BODY_FITTED, &rerun::LineStrips2D::new([f32s(&f.fitted_m)]))?;
        for (i, (m, fit)) in f.measured_m.iter().zip(&f.fitted_m).enumerate() {
            rec.log(lateral(i, "measured"), &rerun::Scalars::single(m[1]))?;
            rec.log(lateral(i, "fitted"), &rerun::Scalars::single(fit[1]))?;
        }
    }
    super::blueprint::send(rec, &layout(w), 50.0)
}

/// The body and the envelope on the left, the tail's lateral motion and the figures on the
/// right.
fn layout(w: &WaveRecording) -> Layout {
    let [hx, hy] = w.half_extent_m;
    let body = Layout::View(
        ViewSpec::new(
            ViewKind::Spatial2D,
            "The midline in the path's frame (m): MEASURED (green), the fitted sinusoids (orange)",
            &format!("/{BODY}"),
            &["+ $origin/**"],
        )
        .with_bounds([-hx, hx, -hy, hy]),
    );
    let x_max = w.envelope_measured.iter().map(|p| p[0]).fold(1.0, f64::max);
    let a_max = w
        .envelope_measured
        .iter()
        .chain(w.envelope_commanded.iter().flatten())
        .map(|p| p[1])
        .fold(0.05, f64::max);
    let envelope = Layout::View(
        ViewSpec::new(
            ViewKind::Spatial2D,
            "Envelope (A / BL against s / BL): measured, fitted (green), commanded (blue), simulator (grey)",
            &format!("/{ENVELOPE}"),
            &["+ $origin/**"],
        )
        .with_bounds([-0.05, x_max + 0.05, -a_max * 1.2, 0.01]),
    );
    let tail = w.point_names.len().saturating_sub(1);
    let tail_view = Layout::View(ViewSpec::new(
        ViewKind::TimeSeries,
        "The tail's lateral motion (m): measured and fitted",
        "/",
        &[
            &format!("+ /{}", lateral(tail, "measured")),
            &format!("+ /{}", lateral(tail, "fitted")),
        ],
    ));
    let report = Layout::View(ViewSpec::new(
        ViewKind::TextDocument,
        "The figures",
        &format!("/{REPORT}"),
        &["+ $origin"],
    ));
    Layout::Named(
        "The body wave",
        Box::new(Layout::Horizontal(
            vec![
                Layout::Vertical(vec![body, envelope], vec![1.0, 1.0]),
                Layout::Vertical(vec![tail_view, report], vec![1.0, 1.5]),
            ],
            vec![3.0, 2.0],
        )),
    )
}

/// Writes `w` as a new recording into `out`.
pub fn write(w: &WaveRecording, out: &mut std::fs::File) -> std::result::Result<(), String> {
    super::imported_track::write_new("robofish kinematics", out, |rec| log(rec, w))
}
