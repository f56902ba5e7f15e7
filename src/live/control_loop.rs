//! The control loop: a thread of its own that wakes at a fixed rate, applies whatever the
//! operator asked since the last tick, steps the controller's ramps, drives the backend, and
//! hands the result to the interface and the recording without ever waiting on either.

use super::stepper::{Snapshot, Stepper};
use super::timing::{Histogram, Percentiles, sleep_until};
use crate::backends::Backend;
use crate::control::{ControlEvent, Controller, OperatorCommand, Safety};
use crate::recording::records::{self, PhysicsRecord};
use crate::recording::{EventLevel, Record, RecorderHandle, TickRecord};
use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long one tick may spend applying queued operator commands (of a 20 ms period at 50 Hz).
pub const COMMAND_BUDGET: Duration = Duration::from_millis(3);

pub enum LoopMessage {
    /// A command, with the instant its key was pressed.
    Command(OperatorCommand, Instant),
    /// A line for the event log and the recording, with the next tick.
    Note { text: String, warning: bool },
    /// E-stop, one last tick so the fish is told, then stop.
    Stop,
}

/// What the loop measured over its life.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct LoopSummary {
    pub ticks: u64,
    pub lateness: Percentiles,
    /// The tick whose start was latest (what to look at first when the maximum is high).
    pub latest_tick: u64,
    /// How long a tick's work took, from its wake-up to its snapshot handed on.
    pub work: Percentiles,
    /// The tick whose work took longest.
    pub longest_tick: u64,
    pub command_latency: Percentiles,
    /// Deadlines missed by more than a whole period (ticks skipped).
    pub overruns: u64,
    pub backend_errors: u64,
}

pub struct LoopHandle {
    pub commands: Sender<LoopMessage>,
    thread: Option<JoinHandle<LoopSummary>>,
    /// The scheduling the loop thread got (real time where the system allows).
    pub priority: super::priority::LoopPriority,
}

impl LoopHandle {
    pub fn send(&self, command: OperatorCommand) {
        let _ = self
            .commands
            .send(LoopMessage::Command(command, Instant::now()));
    }

    /// Puts a warning in the event log and the recording.
    pub fn note(&self, text: impl Into<String>) {
        let _ = self.commands.send(LoopMessage::Note {
            text: text.into(),
            warning: true,
        });
    }

    /// Puts a line (not a warning) in the event log and the recording.
    pub fn tell(&self, text: impl Into<String>, warning: bool) {
        let _ = self.commands.send(LoopMessage::Note {
            text: text.into(),
            warning,
        });
    }

    /// Stops the loop (after an e-stop tick, and its closing report) and returns its statistics.
    pub fn stop(mut self) -> LoopSummary {
        self.halt()
    }

    /// [`Self::stop`] for a handle that stays (its owner goes on): the statistics the first
    /// time, defaults after.
    pub fn halt(&mut self) -> LoopSummary {
        let _ = self.commands.send(LoopMessage::Stop);
        self.thread
            .take()
            .and_then(|t| t.join().ok())
            .unwrap_or_default()
    }
}

impl Drop for LoopHandle {
    /// A handle dropped on an error's way out (or a panic's) still stops the fish and waits
    /// for the loop's last tick, so no process ends with a fish that was never told.
    fn drop(&mut self) {
        if self.thread.is_some() {
            self.halt();
        }
    }
}

/// Where snapshots go: never blocks; a full queue drops the snapshot (the next one follows).
pub trait SnapshotSink: Send + 'static {
    fn offer(&mut self, snapshot: Snapshot);
}

impl SnapshotSink for tokio::sync::mpsc::Sender<Snapshot> {
    fn offer(&mut self, snapshot: Snapshot) {
        let _ = self.try_send(snapshot);
    }
}

impl SnapshotSink for std::sync::mpsc::SyncSender<Snapshot> {
    fn offer(&mut self, snapshot: Snapshot) {
        let _ = self.try_send(snapshot);
    }
}

/// The record of a tick, as the snapshot has it (a run faster than real time records this, and
/// its recordings are then identical run to run).
impl From<&Snapshot> for TickRecord {
    fn from(snapshot: &Snapshot) -> Self {
        let t = &snapshot.telemetry;
        TickRecord {
            tick: snapshot.tick,
            time_s: snapshot.time_s,
            unix_time_s: None,
            target: snapshot.target,
            applied: snapshot.applied,
            safety_code: match snapshot.safety {
                Safety::Disarmed => records::SAFETY_DISARMED,
                Safety::Armed => records::SAFETY_ARMED,
                Safety::EStopped => records::SAFETY_ESTOPPED,
            },
            joint_command_rad: t.joint_command_rad,
            joint_rad: t.joint_rad,
            pulse_us: t.pulse_us,
            physics: t.physics.as_ref().map(|p| PhysicsRecord {
                predicted: t.predicted,
                ..PhysicsRecord::from_sample(p)
            }),
            link: t.link,
        }
    }
}

/// The record of a tick; `real_time` adds the wall clock.
pub fn tick_record(snapshot: &Snapshot, real_time: bool) -> TickRecord {
    let mut record = TickRecord::from(snapshot);
    if real_time {
        record.unix_time_s = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .ok()
            .map(|d| d.as_secs_f64());
    }
    record
}

/// Starts the loop at `rate_hz`.
pub fn spawn(
    controller: Controller,
    backend: Box<dyn Backend>,
    recorder: RecorderHandle,
    rate_hz: f64,
    sink: impl SnapshotSink,
) -> LoopHandle {
    let (sender, receiver) = channel();
    let (priority_tx, priority_rx) = channel();
    let stepper = Stepper::new(controller, backend);
    let thread = std::thread::Builder::new()
        .name("control-loop".into())
        .spawn(move || {
            let _ = priority_tx.send(super::priority::raise_current_thread());
            run(ControlLoop::new(stepper, recorder, rate_hz, sink, receiver))
        })
        .expect("spawn the control loop thread");
    let priority = priority_rx
        .recv()
        .unwrap_or_else(|_| super::priority::LoopPriority::Normal("the loop did not start".into()));
    LoopHandle {
        commands: sender,
        thread: Some(thread),
        priority,
    }
}

/// Writes one tick to the recording: its events, its state, and once a second of ticks
/// (`ticks_per_s`) the live metrics. The real-time loop and headless playback record alike.
pub fn record_snapshot(
    recorder: &RecorderHandle,
    snapshot: &Snapshot,
    real_time: bool,
    ticks_per_s: f64,
) {
    log_events(recorder, snapshot.tick, snapshot.time_s, &snapshot.events);
    recorder.log(Record::Tick(tick_record(snapshot, real_time)));
    let every = ticks_per_s.round().max(1.0) as u64;
    if let Some(values) = snapshot.live
        && snapshot.tick.is_multiple_of(every)
    {
        recorder.log(Record::LiveMetrics {
            tick: snapshot.tick,
            time_s: snapshot.time_s,
            values,
        });
    }
}

pub fn log_events(recorder: &RecorderHandle, tick: u64, time_s: f64, events: &[ControlEvent]) {
    for e in events {
        recorder.log(Record::Event {
            tick,
            time_s,
            level: if e.warning {
                EventLevel::Warn
            } else {
                EventLevel::Info
            },
            text: e.text.clone(),
        });
    }
}

/// The loop's state between ticks: what it owns so that a tick allocates nothing in steady
/// running (the command queue and the statistics have their storage from the start).
pub struct ControlLoop<B: Backend, S: SnapshotSink> {
    stepper: Stepper<B>,
    recorder: RecorderHandle,
    rate_hz: f64,
    sink: S,
    receiver: Receiver<LoopMessage>,
    backlog: VecDeque<(OperatorCommand, Instant)>,
    lateness: Histogram,
    work: Histogram,
    latency: Histogram,
    reported_drops: u64,
    stopping: bool,
    summary: LoopSummary,
}

/// How many queued commands the loop holds without growing its queue.
const BACKLOG_CAPACITY: usize = 4096;

impl<B: Backend, S: SnapshotSink> ControlLoop<B, S> {
    pub fn new(
        stepper: Stepper<B>,
        recorder: RecorderHandle,
        rate_hz: f64,
        sink: S,
        receiver: Receiver<LoopMessage>,
    ) -> Self {
        Self {
            stepper,
            recorder,
            rate_hz,
            sink,
            receiver,
            backlog: VecDeque::with_capacity(BACKLOG_CAPACITY),
            lateness: Histogram::default(),
            work: Histogram::default(),
            latency: Histogram::default(),
            reported_drops: 0,
            stopping: false,
            summary: LoopSummary::default(),
        }
    }

    /// One tick, started `lateness_us` after its deadline: the commands that arrived (an
    /// E-STOP first), the stepper, the recording and the interface. False once stopped.
    pub fn tick(&mut self, lateness_us: f64) -> bool {
        let woke = Instant::now();
        let running = self.tick_work(lateness_us);
        let work_us = woke.elapsed().as_secs_f64() * 1e6;
        let tick = self.stepper.ticks().saturating_sub(1);
        if work_us > self.work.max_us() {
            self.summary.longest_tick = tick;
        }
        if lateness_us > self.lateness.max_us() {
            self.summary.latest_tick = tick;
        }
        self.work.record(work_us);
        self.lateness.record(lateness_us);
        running
    }

    fn tick_work(&mut self, lateness_us: f64) -> bool {
        let dt_s = 1.0 / self.rate_hz;
        let mut pressed = vec![];
        loop {
            match self.receiver.try_recv() {
                Ok(LoopMessage::Command(c, at)) => self.backlog.push_back((c, at)),
                Ok(LoopMessage::Note { text, warning }) => {
                    self.stepper.note(ControlEvent { warning, text })
                }
                Ok(LoopMessage::Stop) | Err(TryRecvError::Disconnected) => {
                    self.stopping = true;
                    break;
                }
                Err(TryRecvError::Empty) => break,
            }
        }
        // An E-STOP goes ahead of everything queued: it is applied this tick, and the commands
        // queued before it are dropped.
        if let Some(last) = self
            .backlog
            .iter()
            .rposition(|(c, _)| *c == OperatorCommand::EStop)
        {
            let queued: Vec<(OperatorCommand, Instant)> = self.backlog.drain(..=last).collect();
            let commands: Vec<OperatorCommand> = queued.iter().map(|(c, _)| c.clone()).collect();
            self.stepper.stop_first(&commands);
            // Only the E-STOP's key press counts toward the latency.
            pressed.push(queued[last].1);
        }
        if self.stopping {
            self.stepper.apply(OperatorCommand::EStop);
            self.backlog.clear();
        }
        // The rest within a budget, so that a storm of commands (each may check the chord fit)
        // never holds up the tick: what is left waits for the next one.
        let budget_start = Instant::now();
        while let Some((c, at)) = self.backlog.pop_front() {
            self.stepper.apply(c);
            pressed.push(at);
            if budget_start.elapsed() >= COMMAND_BUDGET {
                break;
            }
        }
        let tick = self.stepper.ticks();
        let mut snapshot = match self.stepper.step(dt_s) {
            Ok(s) => s,
            Err(e) => {
                self.summary.backend_errors += 1;
                let text = format!("backend: {e}");
                log_events(
                    &self.recorder,
                    tick,
                    0.0,
                    &[ControlEvent {
                        warning: true,
                        text,
                    }],
                );
                return !self.stopping;
            }
        };
        let sent = Instant::now();
        let command_latency_us: Vec<f64> = pressed
            .iter()
            .map(|at| (sent - *at).as_secs_f64() * 1e6)
            .collect();
        let dropped = self.recorder.dropped();
        if dropped > self.reported_drops {
            snapshot.events.push(ControlEvent {
                warning: true,
                text: format!("recording fell behind: {} records dropped so far", dropped),
            });
            self.reported_drops = dropped;
        }
        record_snapshot(&self.recorder, &snapshot, true, self.rate_hz);
        command_latency_us
            .iter()
            .for_each(|&us| self.latency.record(us));
        snapshot.lateness_us = lateness_us;
        snapshot.command_latency_us = command_latency_us;
        snapshot.dropped_records = dropped;
        self.sink.offer(snapshot);
        self.summary.ticks = self.stepper.ticks();
        !self.stopping
    }

    /// Counts ticks skipped because the machine stalled.
    fn overran(&mut self, missed: u32) {
        self.summary.overruns += u64::from(missed);
    }

    /// The statistics, once the loop has stopped; the recording gets the session's closing
    /// report (or why there is none) and how many records it dropped.
    pub fn finish(mut self) -> LoopSummary {
        let ticks = self.summary.ticks;
        let time_s = ticks as f64 / self.rate_hz;
        let applied = *self.stepper.controller().applied();
        if let Some(report) = self.stepper.backend().closing_report(&applied) {
            self.recorder.log(Record::closing(ticks, time_s, &report));
        }
        self.recorder.log(Record::Dropped {
            tick: ticks,
            time_s,
            count: self.recorder.dropped(),
        });
        self.summary.lateness = self.lateness.percentiles();
        self.summary.work = self.work.percentiles();
        self.summary.command_latency = self.latency.percentiles();
        self.summary
    }
}

/// The clock around [`ControlLoop::tick`]: a tick every period, each started at its deadline.
fn run<B: Backend, S: SnapshotSink>(mut control: ControlLoop<B, S>) -> LoopSummary {
    let period = Duration::from_secs_f64(1.0 / control.rate_hz);
    let mut deadline = Instant::now();
    loop {
        sleep_until(deadline);
        let lateness_us = (Instant::now() - deadline).as_secs_f64() * 1e6;
        if !control.tick(lateness_us) {
            break;
        }
        deadline += period;
        let now = Instant::now();
        if now > deadline + period {
            // Far behind (the machine stalled): skip the missed ticks rather than burst.
            let missed = ((now - deadline).as_secs_f64() / period.as_secs_f64()).floor() as u32;
            control.overran(missed);
            deadline += period * missed;
        }
    }
    control.finish()
}
