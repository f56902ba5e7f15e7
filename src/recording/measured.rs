//! The camera's part of a recording: the video (an `AssetVideo`, one `VideoFrameReference` a
//! frame, so the viewer plays it in step with the timeline) with the markers drawn over it, and
//! the measured fish in the tank's frame beside whatever else the recording holds. Its own
//! layout for a recording of the camera alone (`robofish camera track --record`).

use super::blueprint::{History, Layout, ViewKind, ViewSpec};
use super::entities::{self, EVENTS};
use super::records::MeasuredRecord;
use rerun::RecordingStream;

type Result = std::result::Result<(), rerun::RecordingStreamError>;

/// The video, once: its bytes as an MP4 asset.
pub fn log_video(rec: &RecordingStream, bytes: &[u8]) -> Result {
    rec.log_static(
        entities::CAMERA_VIDEO,
        &rerun::AssetVideo::from_file_contents(bytes.to_vec(), Some(rerun::MediaType::mp4())),
    )?;
    rec.log_static(
        entities::CAMERA_MARKERS,
        &rerun::Points2D::update_fields()
            .with_colors([0x30F030FF])
            .with_radii([6.0]),
    )?;
    log_styles(rec)
}

/// The measured entities' colours: the measured fish is drawn solid green, apart from the
/// predicted fish's.
pub fn log_styles(rec: &RecordingStream) -> Result {
    rec.log_static(
        entities::MEASURED_PATH,
        &rerun::Points2D::update_fields()
            .with_colors([0x30C060FF])
            .with_radii([0.004]),
    )?;
    rec.log_static(
        entities::MEASURED_BODY,
        &rerun::LineStrips2D::update_fields()
            .with_colors([0x30F030FF])
            .with_radii([0.004]),
    )?;
    rec.log_static(
        entities::MEASURED_HEAD,
        &rerun::Points2D::update_fields()
            .with_colors([0x30F030FF])
            .with_radii([0.012]),
    )?;
    Ok(())
}

/// One frame's measurement (the caller has set the time).
pub fn log_measured(rec: &RecordingStream, m: &MeasuredRecord) -> Result {
    if let Some(t) = m.video_time_s {
        rec.log(
            entities::CAMERA_VIDEO,
            &rerun::VideoFrameReference::new(rerun::components::VideoTimestamp::from_secs(t)),
        )?;
        let px: Vec<[f32; 2]> = m
            .markers_px
            .iter()
            .map(|p| [p[0] as f32, p[1] as f32])
            .collect();
        rec.log(entities::CAMERA_MARKERS, &rerun::Points2D::new(px))?;
    }
    let scalar = |path: &str, v: f64| rec.log(path, &rerun::Scalars::single(v));
    match &m.pose {
        Ok(p) => {
            let head = [p.head_m[0] as f32, p.head_m[1] as f32];
            rec.log(entities::MEASURED_HEAD, &rerun::Points2D::new([head]))?;
            rec.log(entities::MEASURED_PATH, &rerun::Points2D::new([head]))?;
            match p.tail_m {
                Some(t) => {
                    let tail = [t[0] as f32, t[1] as f32];
                    rec.log(entities::MEASURED_TAIL, &rerun::Points2D::new([tail]))?;
                    rec.log(
                        entities::MEASURED_BODY,
                        &rerun::LineStrips2D::new([[head, tail]]),
                    )?;
                }
                None => rec.log(entities::MEASURED_BODY, &rerun::Clear::flat())?,
            }
            scalar(entities::MEASURED_X_M, p.head_m[0])?;
            scalar(entities::MEASURED_Y_M, p.head_m[1])?;
            scalar(entities::MEASURED_HEADING_DEG, p.heading_rad.to_degrees())?;
            if let Some(b) = p.bend_rad {
                scalar(entities::MEASURED_BEND_DEG, b.to_degrees())?;
            }
            if let Some(v) = m.speed_m_s {
                scalar(entities::MEASURED_SPEED_M_S, v)?;
            }
            scalar(entities::MEASURED_FOUND, 1.0)
        }
        Err(_) => {
            // Lost: nothing is drawn where the fish is not known.
            rec.log(entities::MEASURED_HEAD, &rerun::Clear::flat())?;
            rec.log(entities::MEASURED_BODY, &rerun::Clear::flat())?;
            scalar(entities::MEASURED_FOUND, 0.0)
        }
    }
}

fn series(name: &str, entities: &[&str]) -> Layout {
    let contents: Vec<String> = entities.iter().map(|e| format!("+ /{e}")).collect();
    let contents: Vec<&str> = contents.iter().map(String::as_str).collect();
    Layout::View(ViewSpec::new(ViewKind::TimeSeries, name, "/", &contents))
}

/// The camera with the markers over it beside the measured fish on the tank's floor; the
/// series and the events below.
pub fn camera_layout(floor_m: (f64, f64)) -> Layout {
    let camera = Layout::View(ViewSpec::new(
        ViewKind::Spatial2D,
        "Camera: the video, the markers found in it",
        &format!("/{}", entities::CAMERA),
        &["+ $origin/**"],
    ));
    let top = Layout::View(
        ViewSpec::new(
            ViewKind::Spatial2D,
            "MEASURED on the tank's floor (m): head, head to tail, path",
            &format!("/{}", entities::MEASURED_WORLD),
            &["+ $origin/**"],
        )
        .with_history(entities::MEASURED_PATH, History::All)
        .with_bounds([0.0, floor_m.0, 0.0, floor_m.1]),
    );
    let series_row = Layout::Horizontal(
        vec![
            series("Measured speed (m/s)", &[entities::MEASURED_SPEED_M_S]),
            series(
                "Measured heading and bend (deg)",
                &[entities::MEASURED_HEADING_DEG, entities::MEASURED_BEND_DEG],
            ),
            series("Found (1) or lost (0)", &[entities::MEASURED_FOUND]),
        ],
        vec![],
    );
    let events = Layout::View(ViewSpec::new(
        ViewKind::TextLog,
        "Events",
        &format!("/{EVENTS}"),
        &["+ $origin"],
    ));
    Layout::Vertical(
        vec![
            Layout::Horizontal(vec![camera, top], vec![3.0, 2.0]),
            series_row,
            events,
        ],
        vec![5.0, 2.0, 1.5],
    )
}
