//! The serial link to the board: the port, the reader thread that decodes what the board says,
//! the link's state (OK, STALE, LOST) and reopening a lost port.

use super::TankError;
use crate::platform::clock::SharedClock;
use crate::protocol::frame::PacketBuffer;
use crate::protocol::message::{SETPOINT_KIND, write_setpoint_body};
use crate::protocol::{BAUD, FrameDecoder, Hello, Message, PROTOCOL_VERSION, encode_frame_bytes};
use crate::tank::link::{LINK_LOST_MS, LinkState, STALE_MS};
use serialport::SerialPort;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long opening a port waits for the board's HELLO (an Uno resets when the port opens).
pub const HELLO_TIMEOUT: Duration = Duration::from_secs(3);
/// Between attempts to reopen a lost port.
pub const RECONNECT_EVERY: Duration = Duration::from_millis(500);

/// What the board last said, as the control loop sees it. The reader thread never touches
/// this: it sends `Update`s, and the loop applies them at the start of its tick, so the loop
/// takes no lock that a thread of normal priority could be holding.
#[derive(Debug, Default)]
pub struct LinkView {
    pub hello: Option<Hello>,
    /// When the last valid frame arrived, on the link's clock.
    pub last_rx: Option<Duration>,
    /// The pulses the board last reported driving, when it reported the fish's two joints.
    pub pulses_us: Option<[u16; 2]>,
    pub rtt_ms: Option<f64>,
    pub errors: u64,
    pub board_errors: u16,
    pub board_armed: bool,
    pub board_estop: bool,
    pub last_acked_seq: u16,
    /// The port failed under the reader (unplugged).
    pub failed: bool,
}

/// What a board's TELEMETRY tells the link (fixed size: it crosses to the loop's thread).
#[derive(Clone, Copy, Debug)]
struct BoardReport {
    pulses_us: Option<[u16; 2]>,
    rtt_ms: Option<f64>,
    rx_errors: u16,
    armed: bool,
    estop_latched: bool,
    last_seq: u16,
}

/// From the reader thread to the loop, as it happens.
#[derive(Debug)]
enum Update {
    /// A valid frame arrived at `at` (the link's clock), saying `news`.
    Received {
        at: Duration,
        news: News,
    },
    /// The decoder's count of rejected frames so far.
    Errors(u64),
    Failed,
}

/// What a valid frame from the board told the link.
#[derive(Debug)]
enum News {
    Hello(Hello),
    Telemetry(BoardReport),
    /// A frame the host takes no news from (it still shows the board is there).
    Nothing,
}

impl LinkView {
    fn apply(&mut self, update: Update) {
        let news = match update {
            Update::Received { at, news } => {
                self.last_rx = Some(at);
                news
            }
            Update::Errors(n) => {
                self.errors = n;
                return;
            }
            Update::Failed => {
                self.failed = true;
                return;
            }
        };
        match news {
            News::Hello(h) => self.hello = Some(h),
            News::Telemetry(t) => {
                if t.rtt_ms.is_some() {
                    self.rtt_ms = t.rtt_ms;
                }
                self.pulses_us = t.pulses_us;
                self.board_errors = t.rx_errors;
                self.board_armed = t.armed;
                self.board_estop = t.estop_latched;
                self.last_acked_seq = t.last_seq;
            }
            News::Nothing => {}
        }
    }
}

/// Updates the reader may queue before it waits for the loop (about a second of a full line's
/// smallest frames; the loop drains them every tick).
const UPDATE_CAPACITY: usize = 1024;

struct Connection {
    port: Box<dyn SerialPort>,
    stop: Arc<AtomicBool>,
    updates: Option<Receiver<Update>>,
    reader: Option<JoinHandle<()>>,
}

impl Drop for Connection {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        // First the queue, so that a reader waiting on a full one wakes and ends.
        self.updates = None;
        if let Some(r) = self.reader.take() {
            let _ = r.join();
        }
    }
}

/// The reader thread: decodes the board's bytes and sends what they say, stamped on `clock`.
fn read_board(
    mut port: Box<dyn SerialPort>,
    stop: &AtomicBool,
    updates: &SyncSender<Update>,
    clock: &SharedClock,
) {
    let mut decoder = FrameDecoder::default();
    let mut buf = [0u8; 256];
    let mut last_echo_ms = 0;
    let mut errors = 0;
    while !stop.load(Ordering::Relaxed) {
        let n = match port.read(&mut buf) {
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => continue,
            Err(_) => {
                let _ = updates.send(Update::Failed);
                return;
            }
        };
        for r in decoder.push(&buf[..n]) {
            let Ok((_, m)) = r else { continue };
            let at = clock.now();
            let news = match m {
                Message::Hello(h) => News::Hello(h),
                Message::Telemetry(t) => {
                    let now_ms = at.as_secs_f64() * 1e3;
                    // The first telemetry that carries a new heartbeat's time measures its
                    // round trip; later ones echo it again.
                    let rtt_ms = (t.echo_ms > 0 && t.echo_ms != last_echo_ms).then(|| {
                        last_echo_ms = t.echo_ms;
                        (now_ms - f64::from(t.echo_ms)).max(0.0)
                    });
                    News::Telemetry(BoardReport {
                        pulses_us: <[u16; 2]>::try_from(t.pulses_us.as_slice()).ok(),
                        rtt_ms,
                        rx_errors: t.rx_errors,
                        armed: t.armed,
                        estop_latched: t.estop_latched,
                        last_seq: t.last_seq,
                    })
                }
                _ => News::Nothing,
            };
            if updates.send(Update::Received { at, news }).is_err() {
                return;
            }
        }
        if decoder.errors != errors {
            errors = decoder.errors;
            if updates.send(Update::Errors(errors)).is_err() {
                return;
            }
        }
    }
}

/// Opens the port and starts its reader. `clock` is the link's, the one heartbeats carry: the
/// same for every connection, so a round trip measured after a reconnect is a true one.
fn open_port(path: &Path, clock: &SharedClock) -> Result<Connection, TankError> {
    let port = serialport::new(path.to_string_lossy(), BAUD)
        .timeout(Duration::from_millis(10))
        .open()
        .map_err(|source| TankError::Open {
            path: path.to_path_buf(),
            source,
        })?;
    let reader_port = port.try_clone().map_err(|source| TankError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    let stop = Arc::new(AtomicBool::new(false));
    let (sender, updates) = sync_channel(UPDATE_CAPACITY);
    let reader_stop = stop.clone();
    let reader_clock = clock.clone();
    let reader = std::thread::Builder::new()
        .name("serial-reader".into())
        .spawn(move || read_board(reader_port, &reader_stop, &sender, &reader_clock))
        .map_err(|e| TankError::Open {
            path: path.to_path_buf(),
            source: serialport::Error::from(e),
        })?;
    Ok(Connection {
        port,
        stop,
        updates: Some(updates),
        reader: Some(reader),
    })
}

/// The port, its reader, and what the board said.
pub struct SerialLink {
    path: PathBuf,
    view: LinkView,
    connection: Option<Connection>,
    /// When to try to reopen a lost port, on the link's clock.
    next_attempt: Duration,
    seq: u16,
    /// The clock heartbeats carry and every timeout is measured on.
    clock: SharedClock,
    pub reconnects: u64,
}

impl SerialLink {
    /// Opens the port and waits for the board's HELLO, checking its protocol and joints. The
    /// wait is for the reader's news, up to [`HELLO_TIMEOUT`] of real time: an Uno's reset on
    /// opening is a physical delay, not one on the link's clock.
    pub fn open(path: &Path, clock: SharedClock) -> Result<Self, TankError> {
        let mut link = Self {
            path: path.to_path_buf(),
            view: LinkView::default(),
            connection: Some(open_port(path, &clock)?),
            next_attempt: clock.now(),
            seq: 0,
            clock,
            reconnects: 0,
        };
        let deadline = Instant::now() + HELLO_TIMEOUT;
        let hello = loop {
            if let Some(h) = link.view.hello.clone() {
                break h;
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() || !link.wait_for_news(left) {
                return Err(TankError::NoHello {
                    path: path.to_path_buf(),
                });
            }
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
        Ok(link)
    }

    /// Waits up to `limit` (real time) for the reader's next update and takes it in; false if
    /// none came, or the connection is gone.
    fn wait_for_news(&mut self, limit: Duration) -> bool {
        let Some(updates) = self.connection.as_ref().and_then(|c| c.updates.as_ref()) else {
            return false;
        };
        match updates.recv_timeout(limit) {
            Ok(update) => {
                self.view.apply(update);
                true
            }
            Err(_) => false,
        }
    }

    /// Waits up to `limit` (real time) until the board has acknowledged the last frame sent
    /// (its TELEMETRY carries that sequence number), taking in what the reader learns meanwhile.
    /// False when it did not, or the connection is gone. For a test that moves the clock
    /// itself: it waits on the board's answer, never on a time.
    pub fn wait_for_ack(&mut self, limit: Duration) -> bool {
        let deadline = Instant::now() + limit;
        loop {
            self.poll();
            if self.view.failed || self.connection.is_none() {
                return false;
            }
            if self.view.last_acked_seq == self.seq {
                return true;
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() || !self.wait_for_news(left) {
                return self.view.last_acked_seq == self.seq;
            }
        }
    }

    /// Takes in what the reader learned since the last call: at the start of every tick.
    pub fn poll(&mut self) {
        let Some(updates) = self.connection.as_ref().and_then(|c| c.updates.as_ref()) else {
            return;
        };
        while let Ok(update) = updates.try_recv() {
            self.view.apply(update);
        }
    }

    /// The time a heartbeat carries: milliseconds on the link's clock, never 0 (0 is what a
    /// board that has not yet heard a heartbeat echoes).
    pub fn host_time_ms(&self) -> u32 {
        (self.clock.now().as_millis() as u32).max(1)
    }

    /// The link's clock.
    pub fn now(&self) -> Duration {
        self.clock.now()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What the board last said, as of the last [`poll`](Self::poll).
    pub fn view(&self) -> &LinkView {
        &self.view
    }

    /// The sequence number of the last frame sent.
    pub fn seq(&self) -> u16 {
        self.seq
    }

    /// Reopens a lost port when it is time to try again; true when it did (the board reset on
    /// opening and waits, disarmed, for a fresh ARM).
    pub fn reconnect_if_lost(&mut self) -> bool {
        let failed = self.view.failed;
        if !((self.connection.is_none() || failed) && self.clock.now() >= self.next_attempt) {
            return false;
        }
        self.connection = None;
        self.view = LinkView::default();
        match open_port(&self.path, &self.clock) {
            Ok(c) => {
                self.connection = Some(c);
                self.reconnects += 1;
                true
            }
            Err(_) => {
                self.next_attempt = self.clock.now() + RECONNECT_EVERY;
                false
            }
        }
    }

    /// Sends one framed message; false when the port failed (it is then reopened later).
    pub fn send(&mut self, message: &Message) -> bool {
        self.send_packet(message.kind(), |b| message.write_body(b))
    }

    /// Sends a SETPOINT of `pulses_us` (without building a [`Message`], which would allocate).
    pub fn send_setpoint(&mut self, pulses_us: &[u16]) -> bool {
        self.send_packet(SETPOINT_KIND, |b| write_setpoint_body(pulses_us, b))
    }

    fn send_packet(&mut self, kind: u8, write_body: impl FnOnce(&mut PacketBuffer)) -> bool {
        self.seq = self.seq.wrapping_add(1);
        let Some(bytes) = encode_frame_bytes(self.seq, kind, write_body) else {
            // Longer than the line allows: never sent (the board would count it an error).
            return false;
        };
        let Some(c) = &mut self.connection else {
            return false;
        };
        let ok = c.port.write_all(&bytes).is_ok();
        if !ok {
            self.connection = None;
            self.next_attempt = self.clock.now() + RECONNECT_EVERY;
        }
        ok
    }

    /// OK, STALE or LOST from how long the board has been quiet.
    pub fn state(&self) -> LinkState {
        let s = &self.view;
        if self.connection.is_none() || s.failed {
            return LinkState::Lost;
        }
        let now = self.clock.now();
        match s.last_rx.map(|t| now.saturating_sub(t).as_millis() as u64) {
            None => LinkState::Connecting,
            Some(ms) if ms > LINK_LOST_MS => LinkState::Lost,
            Some(ms) if ms > STALE_MS => LinkState::Stale,
            Some(_) => LinkState::Ok,
        }
    }
}
