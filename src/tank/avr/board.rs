//! The compiled firmware on a simulated Uno behind a pseudo-terminal, in real time: the host's
//! bytes enter UART0 at the line's rate (115 200 baud, 86.8 us a byte), the board's bytes go back
//! out, and the servo pins are measured from their edges. Like the Rust emulator, the pty is
//! published under a fixed path (a symlink) so `robofish tank --port PATH` opens it.
//!
//! Everything measured is stamped in simulated time, which is what the firmware's own clock
//! sees; the simulation is paced to the wall clock and reports how far it ever fell behind.

use super::mcu::{Mcu, McuEvent};
use super::pin_meter::{PinMeter, Pulse};
use super::{CPU_HZ, cycles_to_ns};
use crate::platform::clock::SharedClock;
use crate::protocol::{BAUD, FrameDecoder, Message, Telemetry};
use crate::tank::pty_board::{BoardLine, PtyBoard};
use std::collections::VecDeque;
use std::io::{Read, Write};
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// One 8N1 byte on the line (start, eight data bits, stop), in cycles.
const BYTE_CYCLES: u64 = 10 * CPU_HZ / BAUD as u64;
/// The longest stretch simulated between two looks at the pty when the line is idle.
const IDLE_SLICE_CYCLES: u64 = CPU_HZ / 1000;
/// In real time, the most the simulation catches up in one go after the machine starved it: a
/// third of the firmware's 300 ms receive watchdog.
pub const MAX_CATCH_UP: Duration = Duration::from_millis(100);
/// Events kept for [`FirmwareBoard::timeline`]: enough for minutes of a test at 50 Hz.
const TIMELINE_MAX: usize = 2_000_000;

/// What happened at the board, in simulated time.
#[derive(Clone, Debug, PartialEq)]
pub enum BoardEvent {
    /// A pulse at a servo pin.
    Pulse(Pulse),
    /// A frame from the host whose last byte entered the UART at `end_ns`; `None` if the host's
    /// bytes did not decode (garbage, a bit flip, a truncated frame). `read_at` is when the
    /// bridge took that byte from the pty.
    FromHost {
        end_ns: u64,
        read_at: Instant,
        message: Option<Message>,
    },
    /// A frame the board transmitted, finished at `end_ns`.
    FromBoard {
        end_ns: u64,
        message: Option<Message>,
    },
    /// The core restarted (the AVR watchdog reset it).
    Reset { at_ns: u64 },
}

/// The board as its pins and its own frames show it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FirmwareStatus {
    pub sim_time_s: f64,
    /// The last complete pulse at pin 9 and pin 10.
    pub pulses_us: [Option<f64>; 2],
    /// The last TELEMETRY the board sent.
    pub telemetry: Option<Telemetry>,
    pub hellos: u64,
    /// Valid frames from the host, and the set-point pulses they asked for before any clamp.
    pub host_frames: u64,
    pub min_received_us: Option<u16>,
    pub max_received_us: Option<u16>,
    pub resets: u64,
    /// The top of RAM less the lowest stack pointer seen since power-on.
    pub peak_stack_bytes: u16,
    /// How far the simulation ever trailed its clock (it cannot run ahead of it).
    pub max_behind_ms: f64,
    /// How long the board's time was held because the machine starved the simulation of CPU
    /// for longer than [`MAX_CATCH_UP`] (in real time only; never on a test's clock).
    pub held_ms: f64,
    /// The core stopped: the simulation is over.
    pub crashed: Option<String>,
}

#[derive(Default)]
struct Shared {
    status: FirmwareStatus,
    timeline: Vec<BoardEvent>,
}

pub struct FirmwareBoard {
    shared: Arc<Mutex<Shared>>,
    port: PtyBoard,
}

impl FirmwareBoard {
    /// Powers on a simulated Uno running `elf` and publishes its UART at `path`. With
    /// `keep_timeline`, every pulse and frame is kept for [`Self::timeline`].
    pub fn start(path: &Path, elf: &Path, keep_timeline: bool) -> std::io::Result<Self> {
        Self::start_paced(
            path,
            elf,
            keep_timeline,
            crate::platform::clock::monotonic(),
            Some(MAX_CATCH_UP),
        )
    }

    /// [`Self::start`] with the simulation paced to `clock` instead of the wall clock: on a
    /// test's manual clock the AVR runs exactly as far as the test moves it, in lockstep with
    /// the host.
    pub fn start_with_clock(
        path: &Path,
        elf: &Path,
        keep_timeline: bool,
        clock: SharedClock,
    ) -> std::io::Result<Self> {
        Self::start_paced(path, elf, keep_timeline, clock, None)
    }

    fn start_paced(
        path: &Path,
        elf: &Path,
        keep_timeline: bool,
        clock: SharedClock,
        max_catch_up: Option<Duration>,
    ) -> std::io::Result<Self> {
        let mcu = Mcu::load(elf).map_err(std::io::Error::other)?;
        let shared = Arc::new(Mutex::new(Shared::default()));
        let bridge = Bridge {
            mcu,
            meter: PinMeter::default(),
            from_host: FrameDecoder::default(),
            from_board: FrameDecoder::default(),
            pending: VecDeque::new(),
            next_byte_cycle: 0,
            keep_timeline,
            events: vec![],
            shared: shared.clone(),
            // Time zero is now, before the thread starts: the board's clock never misses a
            // step the caller makes meanwhile.
            origin: clock.now(),
            clock,
            max_catch_up,
        };
        let port = PtyBoard::start(path, "firmware-board", move |line| bridge.run(line))?;
        Ok(Self { shared, port })
    }

    fn lock(&self) -> MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub fn status(&self) -> FirmwareStatus {
        self.lock().status.clone()
    }

    /// Every pulse, frame and reset so far, in order of simulated time.
    pub fn timeline(&self) -> Vec<BoardEvent> {
        let mut t = self.lock().timeline.clone();
        t.sort_by_key(event_ns);
        t
    }

    /// Writes raw bytes toward the host (line noise).
    pub fn inject(&self, bytes: Vec<u8>) {
        self.port.inject(bytes);
    }

    /// Closes the port, as a pulled cable does; the published path disappears.
    pub fn stop(self) {
        self.port.stop();
    }
}

struct Bridge {
    mcu: Mcu,
    meter: PinMeter,
    from_host: FrameDecoder,
    from_board: FrameDecoder,
    /// Host bytes read from the pty, waiting for their turn on the line.
    pending: VecDeque<(u8, Instant)>,
    next_byte_cycle: u64,
    keep_timeline: bool,
    events: Vec<(u64, McuEvent)>,
    shared: Arc<Mutex<Shared>>,
    /// What the simulation is paced to, and its reading at power-on.
    clock: SharedClock,
    origin: Duration,
    /// In real time, how far the simulation may fall behind before the board's time is held.
    max_catch_up: Option<Duration>,
}

impl Bridge {
    fn run(mut self, line: BoardLine) {
        if self.max_catch_up.is_some() {
            // In real time the simulated Uno must keep up as a real one does, whatever else
            // the machine runs (it needs about two thirds of a core).
            let _ = crate::platform::priority::raise_current_thread();
        }
        let mut master = line.master;
        let origin = self.origin;
        let elapsed = |clock: &SharedClock| clock.now().saturating_sub(origin);
        let mut buf = [0u8; 512];
        let mut max_behind_ms: f64 = 0.0;
        let mut skipped = Duration::ZERO;
        while !line.stop.load(std::sync::atomic::Ordering::Relaxed) {
            if let Ok(n) = master.read(&mut buf) {
                let now = Instant::now();
                self.pending.extend(buf[..n].iter().map(|&b| (b, now)));
            }
            let mut ahead = elapsed(&self.clock).saturating_sub(skipped);
            let simulated = Duration::from_nanos(cycles_to_ns(self.mcu.cycle()));
            if let Some(cap) = self.max_catch_up
                && ahead > simulated + cap
            {
                // Starved of CPU: a real Uno never is, so its time is held rather than run
                // through a silence the host never made (its watchdog would trip on it).
                skipped += ahead - simulated - cap;
                ahead = simulated + cap;
            }
            let target = (ahead.as_nanos() as u64) * CPU_HZ / 1_000_000_000;
            let mut new_records = vec![];
            let mut to_host = vec![];
            while self.mcu.cycle() < target {
                if let Err(e) = self.run_slice(target, &mut new_records) {
                    self.lock().status.crashed = Some(e);
                    return;
                }
            }
            let behind_ms = elapsed(&self.clock).saturating_sub(skipped).as_secs_f64() * 1e3
                - self.mcu.cycle() as f64 * 1e3 / CPU_HZ as f64;
            max_behind_ms = max_behind_ms.max(behind_ms);
            self.mcu.drain(&mut self.events);
            let events = std::mem::take(&mut self.events);
            {
                let shared_arc = self.shared.clone();
                let mut shared = shared_arc.lock().unwrap_or_else(|e| e.into_inner());
                for &(cycle, event) in &events {
                    match event {
                        McuEvent::Transmitted(b) => {
                            to_host.push(b);
                            for result in self.from_board.push(&[b]) {
                                let message = result.ok().map(|(_, m)| m);
                                match &message {
                                    Some(Message::Hello(_)) => shared.status.hellos += 1,
                                    Some(Message::Telemetry(t)) => {
                                        shared.status.telemetry = Some(t.clone())
                                    }
                                    _ => {}
                                }
                                new_records.push(BoardEvent::FromBoard {
                                    end_ns: cycles_to_ns(cycle),
                                    message,
                                });
                            }
                        }
                        McuEvent::Pin { pin, high } => {
                            if let Some(p) = self.meter.edge(pin, cycle, high) {
                                shared.status.pulses_us[pin] = Some(p.width_us);
                                new_records.push(BoardEvent::Pulse(p));
                            }
                        }
                        McuEvent::Reset => {
                            self.meter.reset();
                            shared.status.resets += 1;
                            shared.status.pulses_us = [None, None];
                            new_records.push(BoardEvent::Reset {
                                at_ns: cycles_to_ns(cycle),
                            });
                        }
                    }
                }
                shared.status.sim_time_s = self.mcu.cycle() as f64 / CPU_HZ as f64;
                shared.status.peak_stack_bytes = self.mcu.peak_stack_bytes();
                shared.status.max_behind_ms = max_behind_ms;
                shared.status.held_ms = skipped.as_secs_f64() * 1e3;
                for r in &new_records {
                    if let BoardEvent::FromHost {
                        message: Some(m), ..
                    } = r
                    {
                        shared.status.host_frames += 1;
                        if let Message::Setpoint(p) = m {
                            for &v in p {
                                let s = &mut shared.status;
                                s.min_received_us = Some(s.min_received_us.map_or(v, |m| m.min(v)));
                                s.max_received_us = Some(s.max_received_us.map_or(v, |m| m.max(v)));
                            }
                        }
                    }
                }
                if self.keep_timeline {
                    let room = TIMELINE_MAX.saturating_sub(shared.timeline.len());
                    shared.timeline.extend(new_records.into_iter().take(room));
                }
            }
            self.events = events;
            self.events.clear();
            while let Ok(noise) = line.injected.try_recv() {
                to_host.extend(noise);
            }
            if !to_host.is_empty() {
                let _ = master.write_all(&to_host);
            }
        }
    }

    fn lock(&self) -> MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Simulates toward `target`, handing the next host byte to the UART when the line and the
    /// UART's FIFO are ready for it.
    fn run_slice(&mut self, target: u64, records: &mut Vec<BoardEvent>) -> Result<(), String> {
        let now = self.mcu.cycle();
        if !self.pending.is_empty() && now >= self.next_byte_cycle && self.mcu.uart_ready() {
            let (b, read_at) = self.pending.pop_front().expect("pending is not empty");
            self.mcu.uart_push(b);
            self.next_byte_cycle = now + BYTE_CYCLES;
            for result in self.from_host.push(&[b]) {
                records.push(BoardEvent::FromHost {
                    end_ns: cycles_to_ns(now),
                    read_at,
                    message: result.ok().map(|(_, m)| m),
                });
            }
        }
        let end = if self.pending.is_empty() {
            now + IDLE_SLICE_CYCLES
        } else {
            self.next_byte_cycle.max(now + 1)
        };
        self.mcu.run_until(end.min(target.max(now + 1)))
    }
}

fn event_ns(e: &BoardEvent) -> u64 {
    match e {
        BoardEvent::Pulse(p) => p.start_ns,
        BoardEvent::FromHost { end_ns, .. } | BoardEvent::FromBoard { end_ns, .. } => *end_ns,
        BoardEvent::Reset { at_ns } => *at_ns,
    }
}
