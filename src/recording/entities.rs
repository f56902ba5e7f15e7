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

/// `<prefix>/<key>`: a parameter of a parameter set (`params`, `applied`).
pub fn param(prefix: &str, key: &str) -> String {
    format!("{prefix}/{key}")
}
