//! The Arduino at the tank behind the backend trait, in three parts: the [`serial_link`] (the
//! port, its reader thread, the link's health), the [`host_gait`] (the simulator's joint commands,
//! run on the host at the control rate) and the [`pulse_shaper`] (calibrated, rate-limited
//! pulses). This file ties them into a tick: pulses and a heartbeat out, telemetry back.

pub mod host_gait;
pub mod predictor;
pub mod pulse_shaper;
pub mod serial_link;

use super::{Backend, BackendError, Telemetry};
use crate::config::ServoCalibration;
use crate::control::{Safety, TickCommand};
use crate::model::Fish;
use crate::protocol::{Hello, Message, PROTOCOL_VERSION};
use crate::sim::ClosingReport;
use crate::tank::link::{LinkHealth, LinkState};
use host_gait::HostGait;
use predictor::Predictor;
use pulse_shaper::PulseShaper;
use serial_link::SerialLink;
pub use serial_link::{HELLO_TIMEOUT, RECONNECT_EVERY};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum TankError {
    #[error("cannot open {}: {source}", path.display())]
    Open {
        path: PathBuf,
        source: serialport::Error,
    },
    #[error("{}: no HELLO from the board within {} s (is it a robofish board, at 115200 baud?)", path.display(), HELLO_TIMEOUT.as_secs())]
    NoHello { path: PathBuf },
    #[error("{}: the board speaks protocol {found}, this host speaks {PROTOCOL_VERSION}: update the firmware or robofish", path.display())]
    Version { path: PathBuf, found: u8 },
    #[error("{}: the board drives {found} joints, the fish has 2", path.display())]
    Joints { path: PathBuf, found: usize },
    #[error("{}: {message}: fix the calibration in the fish file, or the board's LIMITS", path.display())]
    Limits { path: PathBuf, message: String },
}

pub struct TankBackend {
    link: SerialLink,
    gait: HostGait,
    shaper: PulseShaper,
    joint_limit_rad: f64,
    calibration: [ServoCalibration; 2],
    /// When the backend connected, on the link's clock.
    started: std::time::Duration,
    last_safety: Option<Safety>,
    was_lost: bool,
    /// The HELLO whose limits the shaper holds to (a reconnected board may announce others).
    board_hello: Hello,
    /// For the operator, one a tick.
    notices: VecDeque<String>,
    /// The board's limits and the calibration do not overlap: nothing may move.
    limits_refused: bool,
    /// The model swimming beside the robot, on the commands the board acknowledges.
    predictor: Predictor,
}

impl TankBackend {
    /// Opens the port and waits for the board's HELLO, checking its protocol version; on the
    /// machine's monotonic clock.
    pub fn connect(
        path: &Path,
        fish: Fish,
        calibration: [ServoCalibration; 2],
    ) -> Result<Self, TankError> {
        Self::connect_with_clock(path, fish, calibration, crate::platform::clock::monotonic())
    }

    /// [`Self::connect`] with the link's timing on `clock` (a test's manual clock).
    pub fn connect_with_clock(
        path: &Path,
        fish: Fish,
        calibration: [ServoCalibration; 2],
        clock: crate::platform::clock::SharedClock,
    ) -> Result<Self, TankError> {
        let link = SerialLink::open(path, clock)?;
        let link_now = link.now();
        let hello = link
            .view()
            .hello
            .clone()
            .expect("SerialLink::open waits for the HELLO");
        let mut shaper = PulseShaper::new(calibration, fish.servo.max_rate_rad_s);
        let predictor = Predictor::new(fish.clone(), &crate::sim::SwimSettings::defaults(&fish))
            .expect("the fish's default gait is swimmable");
        let warnings =
            shaper
                .hold_to_board(&hello.joints)
                .map_err(|message| TankError::Limits {
                    path: path.to_path_buf(),
                    message,
                })?;
        Ok(Self {
            link,
            shaper,
            joint_limit_rad: fish.joint_limit_rad,
            gait: HostGait::new(fish),
            calibration,
            started: link_now,
            last_safety: None,
            was_lost: false,
            board_hello: hello,
            notices: warnings.into(),
            limits_refused: false,
            predictor,
        })
    }

    /// A reconnected board announced other limits: hold to the new ones, and say so.
    fn follow_board_limits(&mut self) {
        let Some(hello) = &self.link.view().hello else {
            return;
        };
        if *hello == self.board_hello {
            return;
        }
        let hello = hello.clone();
        match self.shaper.hold_to_board(&hello.joints) {
            Ok(warnings) => {
                self.limits_refused = false;
                self.notices
                    .push_back("the board announced new limits".to_string());
                self.notices.extend(warnings);
            }
            Err(e) => {
                self.limits_refused = true;
                self.notices.push_back(format!("{e}: e-stop"));
            }
        }
        self.board_hello = hello;
    }

    pub fn hello(&self) -> Option<Hello> {
        self.link.view().hello.clone()
    }

    /// Waits (up to `limit` of real time) for the board to acknowledge the last frame sent: see
    /// [`SerialLink::wait_for_ack`].
    pub fn wait_for_ack(&mut self, limit: std::time::Duration) -> bool {
        self.link.wait_for_ack(limit)
    }
}

impl Backend for TankBackend {
    fn name(&self) -> &'static str {
        "tank"
    }

    fn tick(&mut self, command: &TickCommand, dt_s: f64) -> Result<Telemetry, BackendError> {
        self.link.poll();
        if self.link.reconnect_if_lost() {
            self.last_safety = None;
        }
        self.follow_board_limits();
        let q = self.gait.step(&command.settings, dt_s)?;
        let armed = command.safety == Safety::Armed;
        // A jog is rate-limited by design; only the gait's saturation is worth a warning.
        let jogging = command.jog_pulses_us.is_some();
        let shaped = self
            .shaper
            .step(q.angle_rad, command.jog_pulses_us, command.safety, dt_s);
        // DISARM puts the board's pulses at neutral at once; so the board stays armed while the
        // host ramps its pulses to neutral, and is disarmed once they are there. An E-STOP goes
        // at once. Nothing here ever arms a board the operator has not armed.
        let ramping_down = command.safety == Safety::Disarmed
            && self.last_safety == Some(Safety::Armed)
            && !self.shaper.at_neutral();
        if self.last_safety != Some(command.safety) && !ramping_down {
            let m = match command.safety {
                Safety::Armed => Message::Arm,
                Safety::Disarmed => Message::Disarm,
                Safety::EStopped => Message::EStop,
            };
            if self.link.send(&m) {
                self.last_safety = Some(command.safety);
            }
        }
        let pulses = shaped.pulses_us.map(|p| p.round() as u16);
        self.link.send_setpoint(&pulses);
        let host_time_ms = self.link.host_time_ms();
        self.link.send(&Message::Heartbeat { host_time_ms });

        let state = self.link.state();
        let s = self.link.view();
        let acknowledged = s
            .pulses_us
            .map(|p| [0, 1].map(|j| self.calibration[j].angle_rad(f64::from(p[j]))));
        let joint_rad = acknowledged.unwrap_or([0.0; 2]);
        let link = LinkHealth {
            state,
            rtt_ms: s.rtt_ms,
            host_rx_errors: s.errors,
            board_rx_errors: s.board_errors,
            unacknowledged: u64::from(self.link.seq().wrapping_sub(s.last_acked_seq)),
            board_armed: s.board_armed,
            board_estop: s.board_estop,
            reconnects: self.link.reconnects,
        };
        let predicted = self
            .predictor
            .step(acknowledged, &command.settings, command.hydro, dt_s);
        let lost_now = state == LinkState::Lost;
        let path = self.link.path().display();
        let notice = match (self.was_lost, lost_now) {
            (false, true) => Some(format!("link LOST on {path}: e-stop; recording goes on")),
            (true, false) => Some(format!("link back on {path}: arm again to move")),
            _ => self.notices.pop_front(),
        };
        self.was_lost = lost_now;
        Ok(Telemetry {
            time_s: self.link.now().saturating_sub(self.started).as_secs_f64(),
            joint_command_rad: if armed { q.angle_rad } else { [0.0; 2] },
            joint_command_rate_rad_s: if armed { q.rate_rad_s } else { [0.0; 2] },
            joint_clamped: [0, 1].map(|j| q.angle_rad[j].abs() >= self.joint_limit_rad),
            joint_rad,
            pulse_us: shaped.pulses_us,
            rate_limited: if jogging {
                [false; 2]
            } else {
                shaped.rate_limited
            },
            physics: Some(predicted),
            predicted: true,
            link: Some(link),
            notice,
            request_estop: lost_now || self.limits_refused,
        })
    }

    fn closing_report(&self, settings: &crate::sim::SwimSettings) -> Option<ClosingReport> {
        Some(self.predictor.closing_report(settings))
    }
}
