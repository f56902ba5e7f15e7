//! The control loop: a thread of its own that wakes at a fixed rate, applies whatever the
//! operator asked since the last tick, steps the controller's ramps, drives the backend, and
//! hands the result to the interface and the recording without ever waiting on either.

use super::stepper::{Snapshot, Stepper};
use super::timing::{Percentiles, sleep_until};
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
    /// E-stop, one last tick so the fish is told, then stop.
    Stop,
}

/// What the loop measured over its life.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct LoopSummary {
    pub ticks: u64,
    pub lateness: Percentiles,
    pub command_latency: Percentiles,
    /// Deadlines missed by more than a whole period (ticks skipped).
    pub overruns: u64,
    pub backend_errors: u64,
}

pub struct LoopHandle {
    pub commands: Sender<LoopMessage>,
    pub thread: JoinHandle<LoopSummary>,
    /// The scheduling the loop thread got (real time where the system allows).
    pub priority: super::priority::LoopPriority,
}

impl LoopHandle {
    pub fn send(&self, command: OperatorCommand) {
        let _ = self
            .commands
            .send(LoopMessage::Command(command, Instant::now()));
    }

    /// Stops the loop (after an e-stop tick) and returns its statistics.
    pub fn stop(self) -> LoopSummary {
        let _ = self.commands.send(LoopMessage::Stop);
        self.thread.join().unwrap_or_default()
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

/// The record of a tick; `real_time` adds the wall clock (not for runs faster than real time,
/// whose recordings are then identical run to run).
pub fn tick_record(snapshot: &Snapshot, head_length_m: f64, real_time: bool) -> TickRecord {
    let t = &snapshot.telemetry;
    TickRecord {
        tick: snapshot.tick,
        time_s: snapshot.time_s,
        unix_time_s: real_time
            .then(|| {
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .ok()
            })
            .flatten()
            .map(|d| d.as_secs_f64()),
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
            ..PhysicsRecord::from_sample(p, head_length_m)
        }),
        link: t.link,
    }
}

/// Starts the loop at `rate_hz`.
pub fn spawn(
    controller: Controller,
    backend: Box<dyn Backend>,
    recorder: RecorderHandle,
    rate_hz: f64,
    head_length_m: f64,
    mut sink: impl SnapshotSink,
) -> LoopHandle {
    let (sender, receiver) = channel();
    let (priority_tx, priority_rx) = channel();
    let mut stepper = Stepper::new(controller, backend);
    let thread = std::thread::Builder::new()
        .name("control-loop".into())
        .spawn(move || {
            let _ = priority_tx.send(super::priority::raise_current_thread());
            run(
                &mut stepper,
                &recorder,
                rate_hz,
                head_length_m,
                &mut sink,
                receiver,
            )
        })
        .expect("spawn the control loop thread");
    let priority = priority_rx
        .recv()
        .unwrap_or_else(|_| super::priority::LoopPriority::Normal("the loop did not start".into()));
    LoopHandle {
        commands: sender,
        thread,
        priority,
    }
}

/// Writes one tick to the recording: its events, its state, and once a second of ticks
/// (`ticks_per_s`) the live metrics. The real-time loop and headless playback record alike.
pub fn record_snapshot(
    recorder: &RecorderHandle,
    snapshot: &Snapshot,
    head_length_m: f64,
    real_time: bool,
    ticks_per_s: f64,
) {
    log_events(recorder, snapshot.tick, snapshot.time_s, &snapshot.events);
    recorder.log(Record::Tick(Box::new(tick_record(
        snapshot,
        head_length_m,
        real_time,
    ))));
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

fn run(
    stepper: &mut Stepper<Box<dyn Backend>>,
    recorder: &RecorderHandle,
    rate_hz: f64,
    head_length_m: f64,
    sink: &mut dyn SnapshotSink,
    receiver: Receiver<LoopMessage>,
) -> LoopSummary {
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let dt_s = period.as_secs_f64();
    let start = Instant::now();
    let mut deadline = start;
    let mut summary = LoopSummary::default();
    let mut lateness_all = Vec::new();
    let mut latency_all = Vec::new();
    let mut reported_drops = 0;
    let mut stopping = false;
    let mut backlog: VecDeque<(OperatorCommand, Instant)> = VecDeque::new();
    loop {
        sleep_until(deadline);
        let woke = Instant::now();
        let lateness_us = (woke - deadline).as_secs_f64() * 1e6;
        let mut pressed = vec![];
        loop {
            match receiver.try_recv() {
                Ok(LoopMessage::Command(c, at)) => backlog.push_back((c, at)),
                Ok(LoopMessage::Stop) | Err(TryRecvError::Disconnected) => {
                    stopping = true;
                    break;
                }
                Err(TryRecvError::Empty) => break,
            }
        }
        // An E-STOP goes ahead of everything queued: it is applied this tick, and the commands
        // queued before it are dropped.
        if let Some(last) = backlog
            .iter()
            .rposition(|(c, _)| *c == OperatorCommand::EStop)
        {
            let queued: Vec<(OperatorCommand, Instant)> = backlog.drain(..=last).collect();
            let commands: Vec<OperatorCommand> = queued.iter().map(|(c, _)| c.clone()).collect();
            stepper.stop_first(&commands);
            // Only the E-STOP's key press counts toward the latency.
            pressed.push(queued[last].1);
        }
        if stopping {
            stepper.apply(OperatorCommand::EStop);
            backlog.clear();
        }
        // The rest within a budget, so that a storm of commands (each may check the chord fit)
        // never holds up the tick: what is left waits for the next one.
        let budget_start = Instant::now();
        while let Some((c, at)) = backlog.pop_front() {
            stepper.apply(c);
            pressed.push(at);
            if budget_start.elapsed() >= COMMAND_BUDGET {
                break;
            }
        }
        let tick = stepper.ticks();
        let mut snapshot = match stepper.step(dt_s) {
            Ok(s) => s,
            Err(e) => {
                summary.backend_errors += 1;
                let text = format!("backend: {e}");
                log_events(
                    recorder,
                    tick,
                    0.0,
                    &[ControlEvent {
                        warning: true,
                        text,
                    }],
                );
                deadline += period;
                continue;
            }
        };
        let sent = Instant::now();
        let command_latency_us: Vec<f64> = pressed
            .iter()
            .map(|at| (sent - *at).as_secs_f64() * 1e6)
            .collect();
        let dropped = recorder.dropped();
        if dropped > reported_drops {
            snapshot.events.push(ControlEvent {
                warning: true,
                text: format!("recording fell behind: {} records dropped so far", dropped),
            });
            reported_drops = dropped;
        }
        record_snapshot(recorder, &snapshot, head_length_m, true, rate_hz);
        lateness_all.push(lateness_us);
        latency_all.extend_from_slice(&command_latency_us);
        snapshot.lateness_us = lateness_us;
        snapshot.command_latency_us = command_latency_us;
        snapshot.dropped_records = dropped;
        sink.offer(snapshot);
        summary.ticks = stepper.ticks();
        if stopping {
            break;
        }
        deadline += period;
        let now = Instant::now();
        if now > deadline + period {
            // Far behind (the machine stalled): skip the missed ticks rather than burst.
            let missed = ((now - deadline).as_secs_f64() / dt_s).floor() as u32;
            summary.overruns += u64::from(missed);
            deadline += period * missed;
        }
    }
    recorder.log(Record::Dropped {
        tick: summary.ticks,
        time_s: summary.ticks as f64 * dt_s,
        count: recorder.dropped(),
    });
    summary.lateness = Percentiles::of(&lateness_all);
    summary.command_latency = Percentiles::of(&latency_all);
    summary
}
