//! The Arduino at the tank behind the backend trait. The gait runs here, on the host, at the
//! control rate (phase integrated, bias smoothed, commands clamped to the joint limit), and the
//! set-points go out as calibrated pulses, rate-limited to the servo's top speed, with a
//! heartbeat each tick. A reader thread decodes telemetry; the link is OK, STALE or LOST, and a
//! lost port is reopened every half second until it comes back.

use super::{Backend, BackendError, Telemetry};
use crate::config::ServoCalibration;
use crate::control::{Safety, TickCommand};
use crate::model::{Fish, GaitShape, ShapeParams};
use crate::protocol::{BAUD, FrameDecoder, Hello, Message, PROTOCOL_VERSION, encode_frame};
use crate::tank::link::{LINK_LOST_MS, LinkHealth, LinkState, STALE_MS};
use serialport::SerialPort;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long opening a port waits for the board's HELLO (an Uno resets when the port opens).
pub const HELLO_TIMEOUT: Duration = Duration::from_secs(3);
/// The raw pulse range calibration may jog through (the calibration is what is being found).
pub const JOG_MIN_US: f64 = 500.0;
pub const JOG_MAX_US: f64 = 2500.0;
/// Between attempts to reopen a lost port.
pub const RECONNECT_EVERY: Duration = Duration::from_millis(500);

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
}

/// What the reader thread learns.
#[derive(Debug, Default)]
struct Shared {
    hello: Option<Hello>,
    last_rx: Option<Instant>,
    pulses_us: Vec<u16>,
    rtt_ms: Option<f64>,
    errors: u64,
    board_errors: u16,
    board_armed: bool,
    board_estop: bool,
    last_acked_seq: u16,
    last_echo_ms: u32,
    /// The port failed under the reader (unplugged).
    failed: bool,
}

struct Connection {
    port: Box<dyn SerialPort>,
    stop: Arc<AtomicBool>,
    reader: Option<JoinHandle<()>>,
}

impl Drop for Connection {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(r) = self.reader.take() {
            let _ = r.join();
        }
    }
}

pub struct TankBackend {
    path: PathBuf,
    fish: Fish,
    calibration: [ServoCalibration; 2],
    shared: Arc<Mutex<Shared>>,
    connection: Option<Connection>,
    next_attempt: Instant,
    started: Instant,
    shape: Option<GaitShape>,
    phase_rad: f64,
    bias_rad: f64,
    pulses_us: [f64; 2],
    seq: u16,
    last_safety: Option<Safety>,
    reconnects: u64,
    was_lost: bool,
    sent: u64,
}

fn open_port(path: &Path, shared: &Arc<Mutex<Shared>>) -> Result<Connection, TankError> {
    let port = serialport::new(path.to_string_lossy(), BAUD)
        .timeout(Duration::from_millis(10))
        .open()
        .map_err(|source| TankError::Open {
            path: path.to_path_buf(),
            source,
        })?;
    let mut reader_port = port.try_clone().map_err(|source| TankError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    let stop = Arc::new(AtomicBool::new(false));
    let (stop2, shared2) = (stop.clone(), shared.clone());
    let started = Instant::now();
    let reader = std::thread::Builder::new()
        .name("serial-reader".into())
        .spawn(move || {
            let mut decoder = FrameDecoder::default();
            let mut buf = [0u8; 256];
            while !stop2.load(Ordering::Relaxed) {
                match reader_port.read(&mut buf) {
                    Ok(0) => {}
                    Ok(n) => {
                        let results = decoder.push(&buf[..n]);
                        let mut s = shared2.lock().unwrap_or_else(|e| e.into_inner());
                        s.errors = decoder.errors;
                        for r in results {
                            let Ok((_, m)) = r else { continue };
                            s.last_rx = Some(Instant::now());
                            match m {
                                Message::Hello(h) => s.hello = Some(h),
                                Message::Telemetry(t) => {
                                    let now_ms = started.elapsed().as_secs_f64() * 1e3;
                                    // The first telemetry that carries a new heartbeat's time
                                    // measures its round trip; later ones echo it again.
                                    if t.echo_ms > 0 && t.echo_ms != s.last_echo_ms {
                                        s.rtt_ms = Some((now_ms - f64::from(t.echo_ms)).max(0.0));
                                        s.last_echo_ms = t.echo_ms;
                                    }
                                    s.pulses_us = t.pulses_us;
                                    s.board_errors = t.rx_errors;
                                    s.board_armed = t.armed;
                                    s.board_estop = t.estop_latched;
                                    s.last_acked_seq = t.last_seq;
                                }
                                _ => {}
                            }
                        }
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                    Err(_) => {
                        shared2.lock().unwrap_or_else(|e| e.into_inner()).failed = true;
                        return;
                    }
                }
            }
        })
        .map_err(|e| TankError::Open {
            path: path.to_path_buf(),
            source: serialport::Error::from(e),
        })?;
    Ok(Connection {
        port,
        stop,
        reader: Some(reader),
    })
}

impl TankBackend {
    /// Opens the port and waits for the board's HELLO, checking its protocol version.
    pub fn connect(
        path: &Path,
        fish: Fish,
        calibration: [ServoCalibration; 2],
    ) -> Result<Self, TankError> {
        let shared = Arc::new(Mutex::new(Shared::default()));
        let connection = open_port(path, &shared)?;
        let deadline = Instant::now() + HELLO_TIMEOUT;
        let hello = loop {
            if let Some(h) = shared
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .hello
                .clone()
            {
                break h;
            }
            if Instant::now() > deadline {
                return Err(TankError::NoHello {
                    path: path.to_path_buf(),
                });
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        if hello.protocol != PROTOCOL_VERSION {
            return Err(TankError::Version {
                path: path.to_path_buf(),
                found: hello.protocol,
            });
        }
        if hello.joints.len() != 2 {
            return Err(TankError::Joints {
                path: path.to_path_buf(),
                found: hello.joints.len(),
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            pulses_us: calibration.map(|c| c.center_us),
            fish,
            calibration,
            shared,
            connection: Some(connection),
            next_attempt: Instant::now(),
            started: Instant::now(),
            shape: None,
            phase_rad: 0.0,
            bias_rad: 0.0,
            seq: 0,
            last_safety: None,
            reconnects: 0,
            was_lost: false,
            sent: 0,
        })
    }

    pub fn hello(&self) -> Option<Hello> {
        self.shared.lock().ok().and_then(|s| s.hello.clone())
    }

    fn send(&mut self, message: &Message) -> bool {
        self.seq = self.seq.wrapping_add(1);
        let bytes = encode_frame(self.seq, message);
        let Some(c) = &mut self.connection else {
            return false;
        };
        let ok = c.port.write_all(&bytes).is_ok();
        if !ok {
            self.connection = None;
            self.next_attempt = Instant::now() + RECONNECT_EVERY;
        }
        ok
    }

    fn link_state(&self, s: &Shared) -> LinkState {
        if self.connection.is_none() || s.failed {
            return LinkState::Lost;
        }
        match s.last_rx.map(|t| t.elapsed().as_millis() as u64) {
            None => LinkState::Connecting,
            Some(ms) if ms > LINK_LOST_MS => LinkState::Lost,
            Some(ms) if ms > STALE_MS => LinkState::Stale,
            Some(_) => LinkState::Ok,
        }
    }

    /// The gait on the host: joint commands at this tick (radians, bias and clamp applied).
    fn commands(&mut self, command: &TickCommand, dt_s: f64) -> Result<[f64; 2], BackendError> {
        let s = &command.settings;
        let params: ShapeParams = s.shape();
        if self.shape.as_ref().is_none_or(|g| g.params != params) {
            self.shape = Some(GaitShape::new(&self.fish, params)?);
        }
        self.phase_rad += TAU * s.frequency_hz * dt_s;
        let tau = self.fish.steering.time_constant_s;
        self.bias_rad = s.steering_rad + (self.bias_rad - s.steering_rad) * (-dt_s / tau).exp();
        let q = self
            .shape
            .as_ref()
            .map_or([crate::model::jet::Jet::constant(0.0); 2], |g| {
                g.joint_angles(self.phase_rad)
            });
        let limit = self.fish.joint_limit_rad;
        Ok([0, 1].map(|j| (q[j].v - self.bias_rad).clamp(-limit, limit)))
    }
}

impl Backend for TankBackend {
    fn name(&self) -> &'static str {
        "tank"
    }

    fn tick(&mut self, command: &TickCommand, dt_s: f64) -> Result<Telemetry, BackendError> {
        // Reopen a lost port; the board resets on opening and will want a fresh ARM.
        let failed = self.shared.lock().map(|s| s.failed).unwrap_or(true);
        if (self.connection.is_none() || failed) && Instant::now() >= self.next_attempt {
            self.connection = None;
            *self.shared.lock().unwrap_or_else(|e| e.into_inner()) = Shared::default();
            match open_port(&self.path, &self.shared) {
                Ok(c) => {
                    self.connection = Some(c);
                    self.reconnects += 1;
                    self.last_safety = None;
                }
                Err(_) => self.next_attempt = Instant::now() + RECONNECT_EVERY,
            }
        }
        let q = self.commands(command, dt_s)?;
        let armed = command.safety == Safety::Armed;
        if self.last_safety != Some(command.safety) {
            let m = match command.safety {
                Safety::Armed => Message::Arm,
                Safety::Disarmed => Message::Disarm,
                Safety::EStopped => Message::EStop,
            };
            if self.send(&m) {
                self.last_safety = Some(command.safety);
            }
        }
        // Calibrated pulses, never outside the calibration, never faster than the servo.
        let rate_step =
            |c: &ServoCalibration| self.fish.servo.max_rate_rad_s * c.us_per_rad.abs() * dt_s;
        for j in 0..2 {
            let c = self.calibration[j];
            let target = match (armed, command.jog_pulses_us) {
                // Calibration jogs in raw pulses, inside what any hobby servo takes; the board
                // clamps again to its own limits.
                (true, Some(jog)) => jog[j].clamp(JOG_MIN_US, JOG_MAX_US),
                (true, None) => c.pulse_us(q[j]),
                (false, _) => c.center_us,
            };
            let step = if command.safety == Safety::EStopped {
                f64::INFINITY
            } else {
                rate_step(&c)
            };
            let next = self.pulses_us[j] + (target - self.pulses_us[j]).clamp(-step, step);
            self.pulses_us[j] = if command.jog_pulses_us.is_some() && armed {
                next
            } else {
                next.clamp(c.min_us, c.max_us)
            };
        }
        let pulses = self.pulses_us.map(|p| p.round() as u16);
        self.send(&Message::Setpoint(pulses.to_vec()));
        let host_ms = (self.started.elapsed().as_millis() as u32).max(1);
        self.send(&Message::Heartbeat {
            host_time_ms: host_ms,
        });
        self.sent += 1;

        let s = self.shared.lock().unwrap_or_else(|e| e.into_inner());
        let state = self.link_state(&s);
        let reported: Vec<f64> = s.pulses_us.iter().map(|&p| f64::from(p)).collect();
        let joint_rad = [0, 1].map(|j| {
            reported
                .get(j)
                .map_or(0.0, |&p| self.calibration[j].angle_rad(p))
        });
        let unacknowledged = u64::from(self.seq.wrapping_sub(s.last_acked_seq));
        let link = LinkHealth {
            state,
            rtt_ms: s.rtt_ms,
            host_rx_errors: s.errors,
            board_rx_errors: s.board_errors,
            unacknowledged,
            board_armed: s.board_armed,
            board_estop: s.board_estop,
            reconnects: self.reconnects,
        };
        drop(s);
        let lost_now = state == LinkState::Lost;
        let notice = match (self.was_lost, lost_now) {
            (false, true) => Some(format!(
                "link LOST on {}: e-stop; recording goes on",
                self.path.display()
            )),
            (true, false) => Some(format!(
                "link back on {}: arm again to move",
                self.path.display()
            )),
            _ => None,
        };
        self.was_lost = lost_now;
        Ok(Telemetry {
            time_s: self.started.elapsed().as_secs_f64(),
            joint_command_rad: if armed { q } else { [0.0; 2] },
            joint_command_rate_rad_s: [0.0; 2],
            joint_clamped: [0, 1].map(|j| q[j].abs() >= self.fish.joint_limit_rad),
            joint_rad,
            pulse_us: self.pulses_us,
            physics: None,
            link: Some(link),
            notice,
            request_estop: lost_now,
        })
    }
}
