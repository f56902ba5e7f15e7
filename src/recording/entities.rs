//! The entity paths of a recording, in one place: the writer logs to them and every reader
//! (`inspect`, `profile from-rrd`, the tests) looks them up from here. Rerun stores them with a
//! leading `/`; the reader accepts either spelling.

/// `TextDocument`s logged once.
pub const META_ABOUT: &str = "meta/robofish";
pub const META_FISH_FILE: &str = "meta/fish_file";
/// The event log (`TextLog`).
pub const EVENTS: &str = "events";
/// The operator's targets, one `Scalars` per parameter key (and `gait`).
pub const TARGET_PARAMS: &str = "params";
/// The parameters applied this tick (ramped toward the targets).
pub const APPLIED_PARAMS: &str = "applied";
/// 0 disarmed, 1 armed, 2 e-stopped.
pub const SAFETY: &str = "state/safety";
pub const SPEED_M_S: &str = "state/speed_m_s";
pub const HEADING_DEG: &str = "state/heading_deg";
pub const CENTRE_X_M: &str = "state/x_m";
pub const CENTRE_Y_M: &str = "state/y_m";
pub const DROPPED_RECORDS: &str = "recording/dropped_records";
/// The gait of a parameter set: 0 Lighthill, 1 sinusoid.
pub const GAIT_KEY: &str = "gait";

/// The top view's entities. `world/fish` is the fish's frame (a translation to its centre of
/// mass, so the view that takes it as origin follows the fish without turning) and holds the
/// links, in that frame; the tail tip and the path are in the world frame, so their history
/// stays where it was swum.
pub const WORLD: &str = "world";
pub const FISH: &str = "world/fish";
pub const TARGET_WAVE: &str = "world/fish/target_wave";
pub const TAIL_TIP: &str = "world/tail_tip";
pub const PATH: &str = "world/path";
/// Where the predicted fish of the tank goes: `predicted/world/fish`, `predicted/state/...`.
pub const PREDICTED: &str = "predicted";

/// The camera: the video (`AssetVideo`, with a `VideoFrameReference` a frame) and the markers
/// found in it, in pixels.
pub const CAMERA: &str = "camera";
pub const CAMERA_VIDEO: &str = "camera/video";
pub const CAMERA_MARKERS: &str = "camera/markers";
/// The measured fish (docs/camera.md), in the tank's frame: `measured/world/...` for the top
/// view, `measured/state/...` for the series.
pub const MEASURED: &str = "measured";
pub const MEASURED_WORLD: &str = "measured/world";
pub const MEASURED_HEAD: &str = "measured/world/head";
pub const MEASURED_TAIL: &str = "measured/world/tail";
pub const MEASURED_BODY: &str = "measured/world/body";
pub const MEASURED_PATH: &str = "measured/world/path";
/// The predicted fish's head on the tank's floor, beside the measured one (a live session).
pub const MEASURED_PREDICTED_HEAD: &str = "measured/world/predicted_head";
pub const MEASURED_PREDICTED_PATH: &str = "measured/world/predicted_path";
pub const MEASURED_X_M: &str = "measured/state/x_m";
pub const MEASURED_Y_M: &str = "measured/state/y_m";
pub const MEASURED_HEADING_DEG: &str = "measured/state/heading_deg";
pub const MEASURED_SPEED_M_S: &str = "measured/state/speed_m_s";
pub const MEASURED_BEND_DEG: &str = "measured/state/bend_deg";
/// The closed loop's (docs/navigation.md): the heading it steers to, whether it steers (1) or
/// the operator does (0), its route's waypoints and next one, and the geofence's margin line.
pub const LOOP_SET_HEADING_DEG: &str = "measured/state/set_heading_deg";
pub const LOOP_STEERS: &str = "measured/state/loop_steers";
pub const LOOP_ROUTE: &str = "measured/world/loop/route";
pub const LOOP_GOAL: &str = "measured/world/loop/goal";
pub const LOOP_FENCE: &str = "measured/world/loop/fence";
/// A track imported into a run's recording (`track import --to`): its points' names (one a
/// line) and where it came from (`TextDocument`s), each point's coordinates
/// (`measured/track/p<i>/x_m`, `.../y_m`) and the source's frame number, on the run's timeline.
pub const MEASURED_TRACK_POINTS: &str = "measured/track/points";
pub const MEASURED_TRACK_ABOUT: &str = "measured/track/about";
pub const MEASURED_TRACK_FRAME: &str = "measured/track/frame";
/// The imported midline, and the body the servos were driven to at the same moment, drawn on
/// the measured head.
pub const MEASURED_MIDLINE: &str = "measured/world/midline";
pub const MEASURED_COMMANDED_MIDLINE: &str = "measured/world/commanded_midline";
/// The same two, close up: about the measured midline's centroid, so the view follows the fish.
pub const MEASURED_CLOSE: &str = "measured/close";
pub const MEASURED_CLOSE_MIDLINE: &str = "measured/close/midline";
pub const MEASURED_CLOSE_COMMANDED_MIDLINE: &str = "measured/close/commanded_midline";
/// The tail's angle in the head's frame: measured, and the run's (joint 1 plus joint 2).
pub const MEASURED_TAIL_ANGLE_DEG: &str = "measured/state/tail_angle_deg";
pub const MEASURED_RUN_TAIL_ANGLE_DEG: &str = "measured/state/run_tail_angle_deg";

/// One coordinate of an imported track's point `index` (`x_m` or `y_m`).
pub fn track_point(index: usize, coordinate: &str) -> String {
    format!("measured/track/p{index}/{coordinate}")
}

/// 1 where a frame was found, 0 where it was lost.
pub const MEASURED_FOUND: &str = "measured/state/found";

/// The closing report, as markdown (`TextDocument`).
pub const REPORT: &str = "report";
/// Joint 1 commanded and actual, joint 2 commanded and actual, in degrees.
pub const JOINT_ANGLES: &str = "joints/angle_deg";
/// The pulses sent to the servos (at the tank; on the simulator they follow from the commands).
pub const PULSES: &str = "joints/pulse_us";
pub const TORQUES: &str = "joints/torque_n_m";

/// The figures over a tail beat (live) and over the report's window (at the end).
pub const METRIC_SPEED_M_S: &str = "metrics/speed_m_s";
pub const METRIC_SPEED_BL_S: &str = "metrics/speed_bl_s";
pub const METRIC_YAW_AMPLITUDE_DEG: &str = "metrics/yaw_amplitude_deg";
pub const METRIC_LIGHTHILL_EFFICIENCY: &str = "metrics/lighthill_efficiency";
pub const METRIC_FROUDE_EFFICIENCY: &str = "metrics/froude_efficiency";
pub const METRIC_JOINT_POWER_W: &str = "metrics/mean_joint_power_w";
pub const METRIC_COST_OF_TRANSPORT_J_M: &str = "metrics/cost_of_transport_j_m";
pub const METRIC_STROUHAL: &str = "metrics/strouhal";
pub const METRIC_PEAK_TORQUE_N_M: &str = "metrics/peak_joint_torque_n_m";

/// The serial link, at the tank.
pub const LINK_RTT_MS: &str = "link/rtt_ms";
/// 0 connecting, 1 OK, 2 stale, 3 lost.
pub const LINK_STATE: &str = "link/state";
pub const LINK_HOST_RX_ERRORS: &str = "link/host_rx_errors";
pub const LINK_BOARD_RX_ERRORS: &str = "link/board_rx_errors";
pub const LINK_UNACKNOWLEDGED: &str = "link/unacknowledged";
pub const LINK_RECONNECTS: &str = "link/reconnects";

/// `entity` under the predicted fish's root (`predicted/...`) when `predicted`, else itself.
pub fn fish_entity(entity: &str, predicted: bool) -> String {
    if predicted {
        format!("{PREDICTED}/{entity}")
    } else {
        entity.to_string()
    }
}

/// `<prefix>/<key>`: a parameter of a parameter set (`params`, `applied`).
pub fn param(prefix: &str, key: &str) -> String {
    format!("{prefix}/{key}")
}
