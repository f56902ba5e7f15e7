//! The serial link to the board: the port, the reader thread that decodes what the board says,
//! the link's state (OK, STALE, LOST) and reopening a lost port.

use super::TankError;
use crate::protocol::{BAUD, FrameDecoder, Hello, Message, PROTOCOL_VERSION, encode_frame};
use crate::tank::link::{LINK_LOST_MS, LinkState, STALE_MS};
use serialport::SerialPort;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long opening a port waits for the board's HELLO (an Uno resets when the port opens).
pub const HELLO_TIMEOUT: Duration = Duration::from_secs(3);
/// Between attempts to reopen a lost port.
pub const RECONNECT_EVERY: Duration = Duration::from_millis(500);

/// What the reader thread learns.
#[derive(Debug, Default)]
pub struct Shared {
    pub hello: Option<Hello>,
    pub last_rx: Option<Instant>,
    pub pulses_us: Vec<u16>,
    pub rtt_ms: Option<f64>,
    pub errors: u64,
    pub board_errors: u16,
    pub board_armed: bool,
    pub board_estop: bool,
    pub last_acked_seq: u16,
    pub last_echo_ms: u32,
    /// The port failed under the reader (unplugged).
    pub failed: bool,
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

/// Opens the port and starts its reader. `epoch` is the link's clock, the one heartbeats carry:
/// the same for every connection, so a round trip measured after a reconnect is a true one.
fn open_port(
    path: &Path,
    shared: &Arc<Mutex<Shared>>,
    epoch: Instant,
) -> Result<Connection, TankError> {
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
                                    let now_ms = epoch.elapsed().as_secs_f64() * 1e3;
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

/// The port, its reader, and what the board said.
pub struct SerialLink {
    path: PathBuf,
    shared: Arc<Mutex<Shared>>,
    connection: Option<Connection>,
    next_attempt: Instant,
    seq: u16,
    /// The clock heartbeats carry, from the first open.
    epoch: Instant,
    pub reconnects: u64,
}

impl SerialLink {
    /// Opens the port and waits for the board's HELLO, checking its protocol and joints.
    pub fn open(path: &Path) -> Result<Self, TankError> {
        let shared = Arc::new(Mutex::new(Shared::default()));
        let epoch = Instant::now();
        let connection = open_port(path, &shared, epoch)?;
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
            shared,
            connection: Some(connection),
            next_attempt: Instant::now(),
            seq: 0,
            epoch,
            reconnects: 0,
        })
    }

    /// The time a heartbeat carries: milliseconds on the link's clock, never 0 (0 is what a
    /// board that has not yet heard a heartbeat echoes).
    pub fn host_time_ms(&self) -> u32 {
        (self.epoch.elapsed().as_millis() as u32).max(1)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What the board last said.
    pub fn shared(&self) -> MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The sequence number of the last frame sent.
    pub fn seq(&self) -> u16 {
        self.seq
    }

    /// Reopens a lost port when it is time to try again; true when it did (the board reset on
    /// opening and waits, disarmed, for a fresh ARM).
    pub fn reconnect_if_lost(&mut self) -> bool {
        let failed = self.shared().failed;
        if !((self.connection.is_none() || failed) && Instant::now() >= self.next_attempt) {
            return false;
        }
        self.connection = None;
        *self.shared() = Shared::default();
        match open_port(&self.path, &self.shared, self.epoch) {
            Ok(c) => {
                self.connection = Some(c);
                self.reconnects += 1;
                true
            }
            Err(_) => {
                self.next_attempt = Instant::now() + RECONNECT_EVERY;
                false
            }
        }
    }

    /// Sends one framed message; false when the port failed (it is then reopened later).
    pub fn send(&mut self, message: &Message) -> bool {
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

    /// OK, STALE or LOST from how long the board has been quiet.
    pub fn state(&self, s: &Shared) -> LinkState {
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
}
