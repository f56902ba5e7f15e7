//! The link's health as the host sees it.

/// OK: telemetry is arriving. STALE: none for a while. LOST: none for long, or the port is gone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum LinkState {
    Connecting,
    Ok,
    Stale,
    Lost,
}

impl LinkState {
    pub fn label(self) -> &'static str {
        match self {
            LinkState::Connecting => "CONNECTING",
            LinkState::Ok => "OK",
            LinkState::Stale => "STALE",
            LinkState::Lost => "LOST",
        }
    }
}

/// No telemetry for this long: STALE.
pub const STALE_MS: u64 = 250;
/// No telemetry for this long, or the port gone: LOST.
pub const LINK_LOST_MS: u64 = 1000;

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LinkHealth {
    pub state: LinkState,
    /// Heartbeat round trip, from the board's echo.
    pub rtt_ms: Option<f64>,
    /// Frames the host could not decode.
    pub host_rx_errors: u64,
    /// Frames the board rejected (its own count).
    pub board_rx_errors: u16,
    /// Set-points sent that the board never acknowledged (by sequence number).
    pub unacknowledged: u64,
    pub board_armed: bool,
    pub board_estop: bool,
    pub reconnects: u64,
}
