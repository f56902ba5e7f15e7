//! Where each record goes in the Rerun data model: entity paths, timelines and the blueprint.
//! Documented for users in `docs/recording.md`; change both together.

use super::blueprint::{History, Layout, ViewKind, ViewSpec};
use super::entities;
use super::records::{EventLevel, PhysicsRecord, Record, StaticInfo, TickRecord};
use crate::model::Vec2;
use crate::model::wave::{BodyWave, WaveFrame};
use crate::sim::SwimSettings;
use rerun::RecordingStream;
use rerun::components::InterpolationMode;

/// Time since the start of the run (simulated time in simulation).
pub const TIMELINE_TIME: &str = "time";
/// Control tick number.
pub const TIMELINE_TICK: &str = "tick";
/// Wall-clock time, for runs in real time.
pub const TIMELINE_WALL: &str = "wall_time";

pub use super::entities::EVENTS;
/// Seconds of tail-tip trail drawn behind the fish.
pub const TRAIL_S: f64 = 2.0;

type Result = std::result::Result<(), rerun::RecordingStreamError>;

fn point(v: Vec2) -> [f32; 2] {
    [v.x as f32, v.y as f32]
}

fn scalar(rec: &RecordingStream, path: &str, value: f64) -> Result {
    rec.log(path, &rerun::Scalars::single(value))
}

fn set_time(rec: &RecordingStream, tick: u64, time_s: f64) {
    rec.set_time_sequence(TIMELINE_TICK, tick as i64);
    rec.set_duration_secs(TIMELINE_TIME, time_s);
}

/// How often values that change rarely (the parameters, the safety state, the link's counters)
/// are logged again when they have not changed, so a live viewer's plots keep up with the time.
const UNCHANGED_EVERY_S: f64 = 1.0;
/// How often each part of the simulated fish is logged. The joints go every tick; the pose at
/// 25 Hz (smooth enough to watch), the speed and heading at 20 Hz (above twice the fastest
/// oscillation, the speed's at twice a 3 Hz tail beat), the trail's points at 12.5 Hz; the
/// torque, the target wave and the path less often, and the centre of mass as numbers once a
/// second (for `inspect`; the path has it drawn). A file of a live session on the simulator
/// stays under 30 MB an hour.
const POSE_EVERY_S: f64 = 0.04;
const MOTION_EVERY_S: f64 = 0.05;
const TRAIL_EVERY_S: f64 = 0.08;
const TORQUE_EVERY_S: f64 = 0.1;
const WAVE_EVERY_S: f64 = 0.2;
const PATH_EVERY_S: f64 = 0.2;
const CENTRE_EVERY_S: f64 = 1.0;
/// The link's round trip, at the tank.
const RTT_EVERY_S: f64 = 0.1;
/// Points along the target wave.
const WAVE_POINTS: u32 = 16;

use super::entities::{FISH, PATH, TAIL_TIP, TARGET_WAVE, WORLD};
pub use super::entities::{JOINT_ANGLES, PREDICTED, PULSES, REPORT, TORQUES};

fn series_view(name: &str, entities: &[&str]) -> Layout {
    let contents: Vec<String> = entities.iter().map(|e| format!("+ /{e}")).collect();
    let contents: Vec<&str> = contents.iter().map(String::as_str).collect();
    Layout::View(ViewSpec::new(ViewKind::TimeSeries, name, "/", &contents))
}

/// The operator parameters, one view per quantity: the target and the applied value.
fn gait_views() -> Vec<Layout> {
    crate::model::Param::ALL
        .into_iter()
        .map(|p| {
            let target = entities::param(entities::TARGET_PARAMS, p.key());
            let applied = entities::param(entities::APPLIED_PARAMS, p.key());
            let name = match p.unit() {
                "" => p.long_name().to_string(),
                unit => format!("{} ({unit})", p.long_name()),
            };
            series_view(&name, &[&target, &applied])
        })
        .collect()
}

/// The layout the viewer opens on, with only views that have data with this backend. At the
/// tank the robot has no pose sensor: the top view and the motion are the predicted fish's,
/// and named so.
pub fn layout(info: &StaticInfo) -> Layout {
    if info.backend == "camera" {
        super::measured::camera_layout(info.floor_m.unwrap_or((2.0, 1.0)))
    } else if info.backend == "tank" {
        tank_layout(info.floor_m, info.camera_video)
    } else {
        sim_layout(info.floor_m, info.camera_video)
    }
}

/// The joints, commanded and actual, beside the pulses (at the tank) or the torques.
fn joints_row(tank: bool) -> Layout {
    let beside = if tank {
        series_view("Servo pulses (us)", &[PULSES])
    } else {
        series_view("Joint torque (N m)", &[TORQUES])
    };
    Layout::Horizontal(
        vec![
            series_view("Joints (deg): commanded and actual", &[JOINT_ANGLES]),
            beside,
        ],
        vec![2.0, 1.0],
    )
}

fn events_view() -> Layout {
    Layout::View(ViewSpec::new(
        ViewKind::TextLog,
        "Events",
        &format!("/{}", entities::EVENTS),
        &["+ $origin"],
    ))
}

fn report_view(name: &str) -> Layout {
    Layout::View(ViewSpec::new(
        ViewKind::TextDocument,
        name,
        &format!("/{REPORT}"),
        &["+ $origin"],
    ))
}

fn gait_tab() -> Layout {
    Layout::Named(
        "Gait parameters",
        Box::new(Layout::Horizontal(gait_views(), vec![])),
    )
}

/// The top view of the fish under `root` (`""`, or `predicted/`): it follows the fish, with the
/// tail's trail and the path as time ranges of their entities.
fn top_view(root: &str, name: &str) -> Layout {
    let at = |e: &str| format!("{root}{e}");
    Layout::View(
        ViewSpec::new(
            ViewKind::Spatial2D,
            name,
            &format!("/{}", at(FISH)),
            &[&format!("+ /{}/**", at(WORLD))],
        )
        .with_history(&at(TAIL_TIP), History::Seconds(TRAIL_S))
        .with_history(&at(PATH), History::All)
        .with_bounds([-0.75, 0.75, -0.45, 0.45]),
    )
}

/// Speed over heading, of the fish under `root`.
fn motion(root: &str, speed: &str, heading: &str) -> Layout {
    Layout::Vertical(
        vec![
            series_view(speed, &[&format!("{root}{}", entities::SPEED_M_S)]),
            series_view(heading, &[&format!("{root}{}", entities::HEADING_DEG)]),
        ],
        vec![],
    )
}

/// The three rows every layout has: the fish on top, the joints, the tabs beside the events.
fn rows(top: Layout, tabs: Vec<Layout>, tank: bool) -> Layout {
    Layout::Vertical(
        vec![
            top,
            joints_row(tank),
            Layout::Horizontal(vec![Layout::Tabs(tabs), events_view()], vec![3.0, 2.0]),
        ],
        vec![4.0, 2.0, 3.0],
    )
}

fn tank_layout(camera_floor_m: Option<(f64, f64)>, video: bool) -> Layout {
    let link = Layout::Horizontal(
        vec![
            series_view("Link round trip (ms)", &[entities::LINK_RTT_MS]),
            series_view(
                "Link errors and reconnects",
                &[
                    entities::LINK_HOST_RX_ERRORS,
                    entities::LINK_BOARD_RX_ERRORS,
                    entities::LINK_RECONNECTS,
                ],
            ),
        ],
        vec![],
    );
    // The robot has no pose sensor: what the top view shows is the model's prediction.
    let root = format!("{PREDICTED}/");
    let predicted = Layout::Horizontal(
        vec![
            top_view(
                &root,
                "PREDICTED top view (a model on the acknowledged commands, not a measurement)",
            ),
            motion(&root, "Predicted speed (m/s)", "Predicted heading (deg)"),
        ],
        vec![3.0, 2.0],
    );
    let mut tabs = vec![
        gait_tab(),
        Layout::Named("Link", Box::new(link)),
        Layout::Named(
            "Report (predicted)",
            Box::new(report_view("Report (the predicted fish)")),
        ),
    ];
    if let Some(floor) = camera_floor_m {
        tabs.insert(
            0,
            super::measured::against_model_tab(floor, "PREDICTED", &root, video),
        );
    }
    rows(predicted, tabs, true)
}

fn sim_layout(camera_floor_m: Option<(f64, f64)>, video: bool) -> Layout {
    let top = top_view(
        "",
        "Top view (follows the fish): links, target wave, 2 s of tail trail, path",
    );
    let motion = motion("", "Speed (m/s)", "Heading (deg)");
    let per_beat = Layout::Named(
        "Per tail beat",
        Box::new(Layout::Horizontal(
            vec![
                series_view("Per tail beat: speed (m/s)", &[entities::METRIC_SPEED_M_S]),
                series_view(
                    "Per tail beat: Strouhal number and efficiencies",
                    &[
                        entities::METRIC_STROUHAL,
                        entities::METRIC_LIGHTHILL_EFFICIENCY,
                        entities::METRIC_FROUDE_EFFICIENCY,
                    ],
                ),
                series_view(
                    "Per tail beat: joint power (W)",
                    &[entities::METRIC_JOINT_POWER_W],
                ),
                report_view("Report"),
            ],
            vec![],
        )),
    );
    let mut tabs = vec![gait_tab(), per_beat];
    if let Some(floor) = camera_floor_m {
        tabs.insert(
            0,
            super::measured::against_model_tab(floor, "SIMULATED", "", video),
        );
    }
    rows(
        Layout::Horizontal(vec![top, motion], vec![3.0, 2.0]),
        tabs,
        false,
    )
}

/// What was last logged of a value that is logged only when it changes (and every
/// [`UNCHANGED_EVERY_S`]): the value and its time.
#[derive(Default)]
struct OnChange {
    last: Option<(Vec<f64>, f64)>,
}

impl OnChange {
    fn due(&mut self, value: Vec<f64>, time_s: f64) -> bool {
        let due = match &self.last {
            Some((v, t)) => *v != value || time_s - t >= UNCHANGED_EVERY_S,
            None => true,
        };
        if due {
            self.last = Some((value, time_s));
        }
        due
    }
}

/// When a decimated value was last logged.
#[derive(Default)]
struct Every {
    last_s: Option<f64>,
}

impl Every {
    fn due(&mut self, time_s: f64, every_s: f64) -> bool {
        let due = self
            .last_s
            .is_none_or(|t| time_s - t >= every_s - 1e-9 || time_s < t);
        if due {
            self.last_s = Some(time_s);
        }
        due
    }
}

/// The last tick's parameters, and whether they were logged at it.
#[derive(Clone, Copy)]
struct LastSettings {
    tick: u64,
    time_s: f64,
    unix_time_s: Option<f64>,
    target: SwimSettings,
    applied: SwimSettings,
    safety_code: u8,
    logged: bool,
}

/// Turns records into Rerun calls. What never changes is logged once as static (names, colours,
/// the layout); what changes rarely is logged when it changes; the per-tick set is what a user
/// plots, and the top view's trail and path come from the view's time ranges, not from
/// re-logging them.
pub struct SchemaWriter {
    info: StaticInfo,
    params: OnChange,
    /// The last tick's parameters, and whether they were logged: the last values are logged at
    /// the end, so every parameter's series reaches the recording's end.
    last_params: Option<LastSettings>,
    link_counters: OnChange,
    rtt: Every,
    pose: Every,
    motion: Every,
    trail: Every,
    centre: Every,
    torque: Every,
    wave: Every,
    path: Every,
}

impl SchemaWriter {
    pub fn new(info: StaticInfo) -> Self {
        Self {
            info,
            params: OnChange::default(),
            last_params: None,
            link_counters: OnChange::default(),
            rtt: Every::default(),
            pose: Every::default(),
            motion: Every::default(),
            trail: Every::default(),
            centre: Every::default(),
            torque: Every::default(),
            wave: Every::default(),
            path: Every::default(),
        }
    }

    pub fn log_static(&self, rec: &RecordingStream) -> Result {
        let info = &self.info;
        super::blueprint::send(rec, &layout(info), info.tick_rate_hz)?;
        rec.log_static(
            entities::META_ABOUT,
            &rerun::TextDocument::new(format!(
                "robofish {}\nbackend: {}\ncommand line: {}\nfish file: {}\ntick rate: {} Hz",
                info.version,
                info.backend,
                info.command_line,
                info.fish_file_path,
                info.tick_rate_hz
            )),
        )?;
        rec.log_static(
            entities::META_FISH_FILE,
            &rerun::TextDocument::from_markdown(format!("```toml\n{}\n```", info.fish_file_text)),
        )?;
        let root = if info.backend == "tank" {
            format!("{PREDICTED}/")
        } else {
            String::new()
        };
        Self::log_styles(rec, &root)?;
        super::measured::log_styles(rec)?;
        set_time(rec, 0, 0.0);
        rec.log(
            EVENTS,
            &rerun::TextLog::new(format!(
                "started: robofish {} on the {} backend at {} Hz; fish file {}; {}",
                info.version,
                info.backend,
                info.tick_rate_hz,
                info.fish_file_path,
                info.command_line
            ))
            .with_level(rerun::TextLogLevel::INFO),
        )
    }

    /// Series names, colours and line styles, once for the whole recording; the fish's under
    /// `root` (`predicted/` for the predicted fish at the tank).
    fn log_styles(rec: &RecordingStream, root: &str) -> Result {
        let at = |e: &str| format!("{root}{e}");
        const COMMANDED: u32 = 0x4C9AFFFF;
        const ACTUAL: u32 = 0xFFA040FF;
        const JOINT_1: u32 = 0x40C0E0FF;
        const JOINT_2: u32 = 0x40E080FF;
        rec.log_static(
            JOINT_ANGLES,
            &rerun::SeriesLines::new()
                .with_names([
                    "joint 1 commanded",
                    "joint 1 actual",
                    "joint 2 commanded",
                    "joint 2 actual",
                ])
                .with_colors([COMMANDED, ACTUAL, 0x40E0C0FF, 0xFF60A0FF]),
        )?;
        for e in [PULSES, TORQUES] {
            rec.log_static(
                e,
                &rerun::SeriesLines::new()
                    .with_names(["joint 1", "joint 2"])
                    .with_colors([JOINT_1, JOINT_2]),
            )?;
        }
        // Logged when they change: drawn as steps.
        for p in crate::model::Param::ALL {
            for (prefix, name, color) in [
                (entities::TARGET_PARAMS, "target", COMMANDED),
                (entities::APPLIED_PARAMS, "applied", ACTUAL),
            ] {
                rec.log_static(
                    entities::param(prefix, p.key()),
                    &rerun::SeriesLines::new()
                        .with_names([name])
                        .with_colors([color])
                        .with_interpolation_mode(InterpolationMode::StepAfter),
                )?;
            }
        }
        for (e, name) in [
            (entities::LINK_HOST_RX_ERRORS, "rejected by the host"),
            (entities::LINK_BOARD_RX_ERRORS, "rejected by the board"),
            (entities::LINK_RECONNECTS, "reconnects"),
        ] {
            rec.log_static(
                e,
                &rerun::SeriesLines::new()
                    .with_names([name])
                    .with_interpolation_mode(InterpolationMode::StepAfter),
            )?;
        }
        rec.log_static(
            at(FISH),
            &rerun::LineStrips2D::update_fields()
                .with_colors([0xE0E0E0FF, JOINT_1, JOINT_2])
                .with_labels(["head", "body", "tail"])
                .with_radii([0.004]),
        )?;
        rec.log_static(
            at(TARGET_WAVE),
            &rerun::LineStrips2D::update_fields()
                .with_colors([0x4060FFFF])
                .with_radii([0.002]),
        )?;
        rec.log_static(
            at(TAIL_TIP),
            &rerun::Points2D::update_fields()
                .with_colors([0xB0B0B0FF])
                .with_radii([0.005]),
        )?;
        rec.log_static(
            at(PATH),
            &rerun::Points2D::update_fields()
                .with_colors([0xF0C040FF])
                .with_radii([0.008]),
        )?;
        Ok(())
    }

    pub fn log(&mut self, rec: &RecordingStream, record: &Record) -> Result {
        match record {
            Record::Tick(t) => self.log_tick(rec, t),
            Record::Metrics {
                tick,
                time_s,
                report,
            } => {
                set_time(rec, *tick, *time_s);
                self.log_report(rec, report, *time_s)
            }
            Record::Event {
                tick,
                time_s,
                level,
                text,
            } => {
                set_time(rec, *tick, *time_s);
                log_event(rec, text, *level)
            }
            Record::LiveMetrics {
                tick,
                time_s,
                values,
            } => {
                set_time(rec, *tick, *time_s);
                log_figures(rec, &Figures::live(values))
            }
            Record::Dropped {
                tick,
                time_s,
                count,
            } => {
                set_time(rec, *tick, *time_s);
                scalar(rec, entities::DROPPED_RECORDS, *count as f64)
            }
            Record::Measured(m) => {
                set_time(rec, m.tick, m.time_s);
                super::measured::log_measured(rec, m)
            }
            Record::Guidance(g) => {
                set_time(rec, g.tick, g.time_s);
                super::measured::log_guidance(rec, g)
            }
            Record::Video { bytes, .. } => super::measured::log_video(rec, bytes),
            Record::VideoStreamStart { .. } => super::measured::log_video_stream_start(rec),
            Record::VideoSample {
                tick,
                time_s,
                bytes,
                keyframe,
            } => {
                set_time(rec, *tick, *time_s);
                super::measured::log_video_sample(rec, bytes, *keyframe)
            }
            Record::NoReport {
                tick,
                time_s,
                ran_s,
                needed_s,
                frequency_hz,
            } => {
                set_time(rec, *tick, *time_s);
                let text =
                    crate::sim::ClosingReport::too_short_text(*ran_s, *needed_s, *frequency_hz);
                rec.log(
                    REPORT,
                    &rerun::TextDocument::from_markdown(format!(
                        "## No report at {time_s:.1} s\n\n{text}\n"
                    )),
                )?;
                log_event(rec, &text, EventLevel::Info)
            }
        }
    }

    /// The closing report: its figures beside the live ones, the table, an event, and what the
    /// real servos would not do as warnings.
    fn log_report(&self, rec: &RecordingStream, r: &crate::sim::SwimReport, time_s: f64) -> Result {
        log_figures(rec, &Figures::report(r))?;
        scalar(
            rec,
            entities::METRIC_PEAK_TORQUE_N_M,
            r.peak_joint_torque_n_m,
        )?;
        let predicted = self.info.backend == "tank";
        rec.log(
            REPORT,
            &rerun::TextDocument::from_markdown(report_markdown(r, time_s, predicted)),
        )?;
        log_event(
            rec,
            &format!(
                "report{}: {:.3} m/s ({:.2} BL/s) over the last {} tail beats",
                if predicted {
                    " (the predicted fish)"
                } else {
                    ""
                },
                r.speed_m_s,
                r.speed_bl_s,
                r.window_periods
            ),
            EventLevel::Info,
        )?;
        for (ratio, what) in [
            (r.torque_to_stall_ratio, "peak joint torque"),
            (r.servo_rate_to_max_ratio, "peak servo rate"),
        ] {
            if ratio > 1.0 {
                log_event(
                    rec,
                    &format!(
                        "warning: the {what} is {:.0} % of what the servo can do",
                        100.0 * ratio
                    ),
                    EventLevel::Warn,
                )?;
            }
        }
        Ok(())
    }

    /// A parameter set, one scalar per parameter of the table (in its operator unit) and the
    /// gait (0 Lighthill, 1 sinusoid).
    fn log_params(rec: &RecordingStream, prefix: &str, p: &SwimSettings) -> Result {
        for param in crate::model::Param::ALL {
            scalar(rec, &entities::param(prefix, param.key()), param.get(p))?;
        }
        scalar(
            rec,
            &entities::param(prefix, entities::GAIT_KEY),
            f64::from(p.gait as u8),
        )
    }

    fn log_settings(rec: &RecordingStream, t: &LastSettings) -> Result {
        Self::log_params(rec, entities::TARGET_PARAMS, &t.target)?;
        Self::log_params(rec, entities::APPLIED_PARAMS, &t.applied)?;
        scalar(rec, entities::SAFETY, f64::from(t.safety_code))
    }

    /// The end of the recording: the parameters as they were at the last tick.
    pub fn finish(&mut self, rec: &RecordingStream) -> Result {
        if let Some(t) = self.last_params.take().filter(|t| !t.logged) {
            set_time(rec, t.tick, t.time_s);
            if let Some(wall) = t.unix_time_s {
                rec.set_timestamp_secs_since_epoch(TIMELINE_WALL, wall);
            }
            Self::log_settings(rec, &t)?;
        }
        Ok(())
    }

    fn log_tick(&mut self, rec: &RecordingStream, t: &TickRecord) -> Result {
        set_time(rec, t.tick, t.time_s);
        if let Some(wall) = t.unix_time_s {
            rec.set_timestamp_secs_since_epoch(TIMELINE_WALL, wall);
        }
        let settings: Vec<f64> = [&t.target, &t.applied]
            .into_iter()
            .flat_map(|p| {
                crate::model::Param::ALL
                    .into_iter()
                    .map(|param| param.get(p))
                    .chain([f64::from(p.gait as u8)])
            })
            .chain([f64::from(t.safety_code)])
            .collect();
        let last = LastSettings {
            tick: t.tick,
            time_s: t.time_s,
            unix_time_s: t.unix_time_s,
            target: t.target,
            applied: t.applied,
            safety_code: t.safety_code,
            logged: self.params.due(settings, t.time_s),
        };
        if last.logged {
            Self::log_settings(rec, &last)?;
        }
        self.last_params = Some(last);
        rec.log(
            JOINT_ANGLES,
            &rerun::Scalars::new([
                t.joint_command_rad[0].to_degrees(),
                t.joint_rad[0].to_degrees(),
                t.joint_command_rad[1].to_degrees(),
                t.joint_rad[1].to_degrees(),
            ]),
        )?;
        if let Some(l) = &t.link {
            rec.log(PULSES, &rerun::Scalars::new(t.pulse_us))?;
            if let Some(rtt) = l.rtt_ms
                && self.rtt.due(t.time_s, RTT_EVERY_S)
            {
                scalar(rec, entities::LINK_RTT_MS, rtt)?;
            }
            // The frames in flight change every tick; they are sampled with the rest.
            let counters = vec![
                f64::from(l.state as u8),
                l.host_rx_errors as f64,
                f64::from(l.board_rx_errors),
                l.reconnects as f64,
            ];
            if self.link_counters.due(counters, t.time_s) {
                // 0 connecting, 1 OK, 2 stale, 3 lost.
                scalar(rec, entities::LINK_STATE, f64::from(l.state as u8))?;
                scalar(rec, entities::LINK_HOST_RX_ERRORS, l.host_rx_errors as f64)?;
                scalar(
                    rec,
                    entities::LINK_BOARD_RX_ERRORS,
                    f64::from(l.board_rx_errors),
                )?;
                scalar(rec, entities::LINK_UNACKNOWLEDGED, l.unacknowledged as f64)?;
                scalar(rec, entities::LINK_RECONNECTS, l.reconnects as f64)?;
            }
        }
        match &t.physics {
            Some(p) => self.log_physics(rec, t, p),
            None => Ok(()),
        }
    }

    fn log_physics(&mut self, rec: &RecordingStream, t: &TickRecord, p: &PhysicsRecord) -> Result {
        // A prediction goes under its own root, so it is never taken for the fish itself.
        let at = |path: &str| entities::fish_entity(path, p.predicted);
        if self.torque.due(t.time_s, TORQUE_EVERY_S) {
            rec.log(at(TORQUES), &rerun::Scalars::new(p.joint_torque_n_m))?;
        }
        let c = p.centre_of_mass_m;
        if self.motion.due(t.time_s, MOTION_EVERY_S) {
            scalar(rec, &at(entities::SPEED_M_S), p.head_velocity_m_s.norm())?;
            scalar(rec, &at(entities::HEADING_DEG), p.heading_rad.to_degrees())?;
        }
        if self.trail.due(t.time_s, TRAIL_EVERY_S) {
            rec.log(at(TAIL_TIP), &rerun::Points2D::new([point(p.tail_tip_m)]))?;
        }
        if self.centre.due(t.time_s, CENTRE_EVERY_S) {
            scalar(rec, &at(entities::CENTRE_X_M), c.x)?;
            scalar(rec, &at(entities::CENTRE_Y_M), c.y)?;
        }
        if self.pose.due(t.time_s, POSE_EVERY_S) {
            let local = |v: Vec2| point(v - c);
            let o = p.outline_m;
            // The fish's frame and its links in it: one row.
            let frame = rerun::Transform3D::from_translation([c.x as f32, c.y as f32, 0.0]);
            let links = rerun::LineStrips2D::new([
                [local(o[0]), local(o[1])],
                [local(o[1]), local(o[2])],
                [local(o[2]), local(o[3])],
            ]);
            rec.log(at(FISH), &[&frame as &dyn rerun::AsComponents, &links])?;
        }
        if self.path.due(t.time_s, PATH_EVERY_S) {
            rec.log(at(PATH), &rerun::Points2D::new([point(c)]))?;
        }
        if self.wave.due(t.time_s, WAVE_EVERY_S) {
            let info = &self.info;
            let [_, l1, l2] = info.link_lengths_m;
            let frame = WaveFrame {
                joint1_m: p.joint1_m,
                forward: p.head_forward,
                left: p.head_left,
                theta_rad: p.phase_rad,
            };
            let strip: Vec<[f32; 2]> =
                BodyWave::of_settings(info.body_length_m, l1 + l2, &t.applied)
                    .world_line(l1 + l2, &frame, WAVE_POINTS)
                    .into_iter()
                    .map(|v| point(v - c))
                    .collect();
            rec.log(at(TARGET_WAVE), &rerun::LineStrips2D::new([strip]))?;
        }
        Ok(())
    }
}

fn log_event(rec: &RecordingStream, text: &str, level: EventLevel) -> Result {
    let level = match level {
        EventLevel::Info => rerun::TextLogLevel::INFO,
        EventLevel::Warn => rerun::TextLogLevel::WARN,
        EventLevel::Error => rerun::TextLogLevel::ERROR,
    };
    rec.log(EVENTS, &rerun::TextLog::new(text).with_level(level))
}

/// What the live metrics (over the last tail beat) and the closing report (over its window)
/// both give, logged to the same series.
struct Figures {
    speed_m_s: f64,
    speed_bl_s: f64,
    yaw_amplitude_deg: f64,
    mean_joint_power_w: f64,
    strouhal: Option<f64>,
    lighthill_efficiency: Option<f64>,
    froude_efficiency: Option<f64>,
    cost_of_transport_j_m: Option<f64>,
}

impl Figures {
    fn live(v: &crate::sim::live_metrics::LiveValues) -> Self {
        Self {
            speed_m_s: v.speed_m_s,
            speed_bl_s: v.speed_bl_s,
            yaw_amplitude_deg: v.yaw_amplitude_deg,
            mean_joint_power_w: v.mean_power_w,
            strouhal: v.strouhal,
            lighthill_efficiency: v.lighthill_efficiency,
            froude_efficiency: v.froude_efficiency,
            cost_of_transport_j_m: v.cost_of_transport_j_m,
        }
    }

    fn report(r: &crate::sim::SwimReport) -> Self {
        Self {
            speed_m_s: r.speed_m_s,
            speed_bl_s: r.speed_bl_s,
            yaw_amplitude_deg: r.yaw_amplitude_deg,
            mean_joint_power_w: r.mean_joint_power_w,
            strouhal: r.strouhal,
            lighthill_efficiency: Some(r.lighthill_efficiency),
            froude_efficiency: r.froude_efficiency,
            cost_of_transport_j_m: r.cost_of_transport_j_m,
        }
    }
}

fn log_figures(rec: &RecordingStream, f: &Figures) -> Result {
    scalar(rec, entities::METRIC_SPEED_M_S, f.speed_m_s)?;
    scalar(rec, entities::METRIC_SPEED_BL_S, f.speed_bl_s)?;
    scalar(rec, entities::METRIC_YAW_AMPLITUDE_DEG, f.yaw_amplitude_deg)?;
    scalar(rec, entities::METRIC_JOINT_POWER_W, f.mean_joint_power_w)?;
    for (path, value) in [
        (entities::METRIC_STROUHAL, f.strouhal),
        (
            entities::METRIC_LIGHTHILL_EFFICIENCY,
            f.lighthill_efficiency,
        ),
        (entities::METRIC_FROUDE_EFFICIENCY, f.froude_efficiency),
        (
            entities::METRIC_COST_OF_TRANSPORT_J_M,
            f.cost_of_transport_j_m,
        ),
    ] {
        if let Some(v) = value {
            scalar(rec, path, v)?;
        }
    }
    Ok(())
}

/// The closing report as a markdown table (of the predicted fish, at the tank).
fn report_markdown(r: &crate::sim::SwimReport, time_s: f64, predicted: bool) -> String {
    let opt =
        |v: Option<f64>, digits: usize| v.map_or("n/a".to_string(), |x| format!("{x:.digits$}"));
    let whose = if predicted {
        "\n\nThe predicted fish: the model swum on the commands the board acknowledged, not \
         a measurement."
    } else {
        ""
    };
    format!(
        "## Report at {time_s:.1} s{whose}\n\nOver {} tail beats ({:.1} to {:.1} s)\n\n\
         | quantity | value |\n|---|---|\n\
         | tail-beat frequency | {:.2} Hz |\n\
         | speed | {:.3} m/s ({:.2} BL/s) |\n\
         | Strouhal number | {} |\n\
         | yaw amplitude | {:.2} deg |\n\
         | Lighthill efficiency | {:.3} |\n\
         | Froude efficiency | {} |\n\
         | mean joint power | {:.3} W |\n\
         | cost of transport | {} J/m |\n\
         | peak joint torque | {:.3} N m ({:.0} % of stall) |\n\
         | peak servo rate | {:.2} rad/s ({:.0} % of top speed) |\n",
        r.window_periods,
        r.window_start_s,
        r.window_end_s,
        r.frequency_hz,
        r.speed_m_s,
        r.speed_bl_s,
        opt(r.strouhal, 3),
        r.yaw_amplitude_deg,
        r.lighthill_efficiency,
        opt(r.froude_efficiency, 3),
        r.mean_joint_power_w,
        opt(r.cost_of_transport_j_m, 2),
        r.peak_joint_torque_n_m,
        100.0 * r.torque_to_stall_ratio,
        r.peak_servo_rate_rad_s,
        100.0 * r.servo_rate_to_max_ratio,
    )
}
