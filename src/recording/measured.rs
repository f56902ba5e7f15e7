//! The camera's part of a recording: the video (an `AssetVideo`, one `VideoFrameReference` a
//! frame, so the viewer plays it in step with the timeline) with the markers drawn over it, and
//! the measured fish in the tank's frame beside whatever else the recording holds. Its own
//! layout for a recording of the camera alone (`robofish camera track --record`).

use super::blueprint::{History, Layout, ViewKind, ViewSpec};
use super::entities::{self, EVENTS};
use super::records::{GuidanceRecord, MeasuredRecord};
use rerun::RecordingStream;

type Result = std::result::Result<(), rerun::RecordingStreamError>;

/// The video, once: its bytes as an MP4 asset.
pub fn log_video(rec: &RecordingStream, bytes: &[u8]) -> Result {
    rec.log_static(
        entities::CAMERA_VIDEO,
        &rerun::AssetVideo::from_file_contents(bytes.to_vec(), Some(rerun::MediaType::mp4())),
    )?;
    log_marker_style(rec)?;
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
    // The prediction dim, the measurement solid (as in the interface's top view).
    rec.log_static(
        entities::MEASURED_PREDICTED_HEAD,
        &rerun::Points2D::update_fields()
            .with_colors([0x8090A0FF])
            .with_radii([0.010]),
    )?;
    rec.log_static(
        entities::MEASURED_PREDICTED_PATH,
        &rerun::Points2D::update_fields()
            .with_colors([0x607080FF])
            .with_radii([0.003]),
    )?;
    Ok(())
}

/// A live session's video: H.264 samples follow, one a frame.
pub fn log_video_stream_start(rec: &RecordingStream) -> Result {
    rec.log_static(
        entities::CAMERA_VIDEO,
        &rerun::VideoStream::new(rerun::components::VideoCodec::H264),
    )?;
    log_marker_style(rec)
}

/// One frame of a live session's video (the caller has set the time).
pub fn log_video_sample(rec: &RecordingStream, bytes: &[u8], keyframe: bool) -> Result {
    rec.log(
        entities::CAMERA_VIDEO,
        &rerun::VideoStream::update_fields()
            .with_sample(bytes.to_vec())
            .with_is_keyframe(keyframe),
    )
}

fn log_marker_style(rec: &RecordingStream) -> Result {
    rec.log_static(
        entities::CAMERA_MARKERS,
        &rerun::Points2D::update_fields()
            .with_colors([0x30F030FF])
            .with_radii([6.0]),
    )
}

/// One frame's measurement (the caller has set the time).
pub fn log_measured(rec: &RecordingStream, m: &MeasuredRecord) -> Result {
    if let Some(t) = m.video_time_s {
        rec.log(
            entities::CAMERA_VIDEO,
            &rerun::VideoFrameReference::new(rerun::components::VideoTimestamp::from_secs(t)),
        )?;
    }
    if m.video_time_s.is_some() || m.in_video_stream {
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
            log_predicted(rec, m)?;
            scalar(entities::MEASURED_FOUND, 1.0)
        }
        Err(_) => {
            // Lost: nothing is drawn where the fish is not known.
            rec.log(entities::MEASURED_HEAD, &rerun::Clear::flat())?;
            rec.log(entities::MEASURED_BODY, &rerun::Clear::flat())?;
            log_predicted(rec, m)?;
            scalar(entities::MEASURED_FOUND, 0.0)
        }
    }
}

/// The closed loop at a tick (the caller has set the time): whether it steers, the heading it
/// steers to, the route with its next waypoint, and the fence's margin line, on the floor.
pub fn log_guidance(rec: &RecordingStream, g: &GuidanceRecord) -> Result {
    let steers = g.set_heading_rad.is_some();
    rec.log(
        entities::LOOP_STEERS,
        &rerun::Scalars::single(if steers { 1.0 } else { 0.0 }),
    )?;
    match g.set_heading_rad {
        Some(h) => rec.log(
            entities::LOOP_SET_HEADING_DEG,
            &rerun::Scalars::single(h.to_degrees()),
        )?,
        None => rec.log(entities::LOOP_SET_HEADING_DEG, &rerun::Clear::flat())?,
    }
    let f32s = |p: &[f64; 2]| [p[0] as f32, p[1] as f32];
    if g.route_m.is_empty() {
        rec.log(entities::LOOP_ROUTE, &rerun::Clear::flat())?;
        rec.log(entities::LOOP_GOAL, &rerun::Clear::flat())?;
    } else {
        let route: Vec<[f32; 2]> = g.route_m.iter().map(f32s).collect();
        rec.log(
            entities::LOOP_ROUTE,
            &rerun::Points2D::new(route)
                .with_colors([0xE0C030FF])
                .with_radii([0.02]),
        )?;
        match g.next.and_then(|k| g.route_m.get(k)) {
            Some(w) => rec.log(
                entities::LOOP_GOAL,
                &rerun::Points2D::new([f32s(w)])
                    .with_colors([0xFFD020FF])
                    .with_radii([0.04])
                    .with_labels([g.mode.clone()]),
            )?,
            None => rec.log(entities::LOOP_GOAL, &rerun::Clear::flat())?,
        }
    }
    if let Some([x0, x1, y0, y1]) = g.fence_m {
        let (x0, x1, y0, y1) = (x0 as f32, x1 as f32, y0 as f32, y1 as f32);
        rec.log(
            entities::LOOP_FENCE,
            &rerun::LineStrips2D::new([[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]])
                .with_colors([0xE04040FF])
                .with_radii([0.005]),
        )?;
    }
    Ok(())
}

/// The predicted head where the anchor puts it on the floor, with its path.
fn log_predicted(rec: &RecordingStream, m: &MeasuredRecord) -> Result {
    if let Some(p) = m.predicted_head_m {
        let head = [p[0] as f32, p[1] as f32];
        rec.log(
            entities::MEASURED_PREDICTED_HEAD,
            &rerun::Points2D::new([head]),
        )?;
        rec.log(
            entities::MEASURED_PREDICTED_PATH,
            &rerun::Points2D::new([head]),
        )?;
    }
    Ok(())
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
                &[
                    entities::MEASURED_HEADING_DEG,
                    entities::MEASURED_BEND_DEG,
                    entities::LOOP_SET_HEADING_DEG,
                ],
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

/// A live session's camera tab: the camera's video with the markers over it (`video`: when it is
/// recorded), the measured fish beside the model's (`model`: PREDICTED or SIMULATED, its
/// entities under `root`) on the tank's floor, their speeds and headings, and whether the fish
/// was found.
pub fn against_model_tab(floor_m: (f64, f64), model: &str, root: &str, video: bool) -> Layout {
    let floor = Layout::View(
        ViewSpec::new(
            ViewKind::Spatial2D,
            &format!("Tank floor (m): MEASURED (green) beside {model} (grey), placed on it"),
            &format!("/{}", entities::MEASURED_WORLD),
            &["+ $origin/**"],
        )
        .with_history(entities::MEASURED_PATH, History::All)
        .with_history(entities::MEASURED_PREDICTED_PATH, History::All)
        .with_bounds([0.0, floor_m.0, 0.0, floor_m.1]),
    );
    let speed = format!("{root}{}", entities::SPEED_M_S);
    let heading = format!("{root}{}", entities::HEADING_DEG);
    let series_column = Layout::Vertical(
        vec![
            series(
                &format!("Speed (m/s): measured, {}", model.to_lowercase()),
                &[entities::MEASURED_SPEED_M_S, &speed],
            ),
            series(
                &format!(
                    "Heading (deg): measured on the floor, {} in its own world",
                    model.to_lowercase()
                ),
                &[
                    entities::MEASURED_HEADING_DEG,
                    &heading,
                    entities::LOOP_SET_HEADING_DEG,
                ],
            ),
            series(
                "Found (1) or lost (0); the loop steering (1)",
                &[entities::MEASURED_FOUND, entities::LOOP_STEERS],
            ),
        ],
        vec![],
    );
    let mut columns = vec![floor, series_column];
    let mut shares = vec![3.0, 2.0];
    if video {
        columns.insert(
            0,
            Layout::View(ViewSpec::new(
                ViewKind::Spatial2D,
                "Camera: the video, the markers found in it",
                &format!("/{}", entities::CAMERA),
                &["+ $origin/**"],
            )),
        );
        shares.insert(0, 3.0);
    }
    Layout::Named(
        "Camera: measured against the model",
        Box::new(Layout::Horizontal(columns, shares)),
    )
}
