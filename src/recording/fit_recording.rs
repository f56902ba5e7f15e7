//! `robofish identify`'s recording (`identify.rrd` in its folder): each run's measured head
//! path on the tank floor, with where the refitted and the original coefficients swim each of
//! its windows from the window's measured start, the two predictions' distance from the
//! measurement over time, and the report.

use super::blueprint::{Layout, ViewKind, ViewSpec};
use super::schema::TIMELINE_TIME;
use rerun::RecordingStream;

type Result<T = ()> = std::result::Result<T, rerun::RecordingStreamError>;

pub const FLOOR: &str = "identify/floor";
pub const ERROR: &str = "identify/error";
pub const REPORT: &str = "identify/report";

/// One run, as the recording shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct FitRun {
    pub name: String,
    pub held_out: bool,
    /// The head as measured: `(time (s), [x, y] (m))`.
    pub measured_m: Vec<(f64, [f64; 2])>,
    /// Per window, the head swum by the refitted and by the original coefficients (m).
    pub refitted_m: Vec<Vec<[f64; 2]>>,
    pub original_m: Vec<Vec<[f64; 2]>>,
    /// Each prediction's distance from the measured head: `(time (s), m)`.
    pub refitted_error_m: Vec<(f64, f64)>,
    pub original_error_m: Vec<(f64, f64)>,
}

/// What the recording shows.
#[derive(Clone, Debug, PartialEq)]
pub struct FitRecording {
    pub runs: Vec<FitRun>,
    /// The report (markdown).
    pub report_markdown: String,
    /// `[x_min, x_max, y_min, y_max]` of the measured paths (m).
    pub extent_m: [f64; 4],
}

const MEASURED: u32 = 0x30F030FF;
const REFITTED: u32 = 0xFFA040FF;
const ORIGINAL: u32 = 0xA0A0A0FF;

/// A run's part of an entity path: its place in the list (so that two runs of one name stay
/// apart) and its name with anything but letters, digits, `-` and `_` made `_`.
pub fn run_part(index: usize, name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{:02}_{clean}", index + 1)
}

fn f32s(points: &[[f64; 2]]) -> Vec<[f32; 2]> {
    points.iter().map(|p| [p[0] as f32, p[1] as f32]).collect()
}

/// Logs `w` to `rec`.
pub fn log(rec: &RecordingStream, w: &FitRecording) -> Result {
    // The report and each run's paths hold for the whole run: logged at its first frame (on
    // the timeline, as the rest of robofish's recordings log what views show).
    let first_s = |run: &FitRun| run.measured_m.first().map_or(0.0, |(t, _)| *t);
    let earliest_s = w.runs.iter().map(first_s).fold(f64::INFINITY, f64::min);
    rec.set_duration_secs(
        TIMELINE_TIME,
        if earliest_s.is_finite() {
            earliest_s
        } else {
            0.0
        },
    );
    rec.log(
        REPORT,
        &rerun::TextDocument::from_markdown(w.report_markdown.clone()),
    )?;
    for (k, run) in w.runs.iter().enumerate() {
        let part = run_part(k, &run.name);
        let label = if run.held_out {
            format!("{} (held out)", run.name)
        } else {
            run.name.clone()
        };
        let measured: Vec<[f64; 2]> = run.measured_m.iter().map(|(_, p)| *p).collect();
        rec.set_duration_secs(TIMELINE_TIME, first_s(run));
        rec.log(
            format!("{FLOOR}/{part}/measured"),
            &rerun::LineStrips2D::new([f32s(&measured)])
                .with_colors([MEASURED])
                .with_radii([0.004])
                .with_labels([label.clone()]),
        )?;
        for (which, strips, color, radius) in [
            ("original", &run.original_m, ORIGINAL, 0.002),
            ("refitted", &run.refitted_m, REFITTED, 0.0025),
        ] {
            rec.log(
                format!("{FLOOR}/{part}/{which}"),
                &rerun::LineStrips2D::new(strips.iter().map(|s| f32s(s)))
                    .with_colors([color])
                    .with_radii([radius])
                    .with_draw_order(if which == "refitted" { 32.0 } else { 31.0 }),
            )?;
        }
        for (which, series, color) in [
            ("refitted", &run.refitted_error_m, REFITTED),
            ("original", &run.original_error_m, ORIGINAL),
        ] {
            let entity = format!("{ERROR}/{part}/{which}");
            rec.log_static(
                entity.as_str(),
                &rerun::SeriesLines::new()
                    .with_names([format!("{label}: {which} (mm)")])
                    .with_colors([color]),
            )?;
            for (t, e) in series {
                rec.set_duration_secs(TIMELINE_TIME, *t);
                rec.log(entity.as_str(), &rerun::Scalars::single(1e3 * e))?;
            }
        }
    }
    super::blueprint::send(rec, &layout(w), 30.0)
}

/// The floor on the left; the errors over time and the report on the right.
fn layout(w: &FitRecording) -> Layout {
    let [x0, x1, y0, y1] = w.extent_m;
    let pad = 0.1 * (x1 - x0).max(y1 - y0).max(0.5);
    let floor = Layout::View(
        ViewSpec::new(
            ViewKind::Spatial2D,
            "Tank floor (m): the head MEASURED (green), each window swum refitted (orange) and \
             original (grey)",
            &format!("/{FLOOR}"),
            &["+ $origin/**"],
        )
        .with_bounds([x0 - pad, x1 + pad, y0 - pad, y1 + pad]),
    );
    let errors = Layout::View(ViewSpec::new(
        ViewKind::TimeSeries,
        "The head's distance from the measurement through each window (mm): refitted, original",
        &format!("/{ERROR}"),
        &["+ $origin/**"],
    ));
    let report = Layout::View(ViewSpec::new(
        ViewKind::TextDocument,
        "The report",
        &format!("/{REPORT}"),
        &["+ $origin"],
    ));
    Layout::Named(
        "Measured, refitted and original",
        Box::new(Layout::Horizontal(
            vec![
                floor,
                Layout::Vertical(vec![errors, report], vec![1.0, 1.5]),
            ],
            vec![3.0, 2.0],
        )),
    )
}

/// Writes `w` as a new recording into `out`.
pub fn write(w: &FitRecording, out: &mut std::fs::File) -> std::result::Result<(), String> {
    super::imported_track::write_new("robofish identify", out, |rec| log(rec, w))
}
