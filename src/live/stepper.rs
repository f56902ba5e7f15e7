//! One control tick, the same everywhere: the real-time loop, headless playback and the tests
//! all advance a fish through a [`Stepper`] (the controller and a backend, and the tick count),
//! so a rule about ticks (E-STOP first, a lost link e-stops) is written once.
//!
//! The clock is not here: the caller decides when a tick happens and how long it is.

use crate::backends::{Backend, BackendError, Telemetry};
use crate::control::controller::PlaybackStatus;
use crate::control::{ControlEvent, Controller, OperatorCommand, Safety};
use crate::model::HydroModel;
use crate::sim::SwimSettings;
use crate::sim::live_metrics::{LiveMetrics, LiveValues};

/// What one tick produced: the state the interface draws and the recording keeps.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub tick: u64,
    /// Time since the start (the backend's clock: simulated time in simulation).
    pub time_s: f64,
    pub target: SwimSettings,
    pub applied: SwimSettings,
    pub safety: Safety,
    pub hydro: HydroModel,
    pub telemetry: Telemetry,
    /// What the commands applied since the last tick, and this tick itself, had to say.
    pub events: Vec<ControlEvent>,
    /// How late this tick started against its deadline (real time only).
    pub lateness_us: f64,
    /// From the key press to the tick that carried its command (real time only).
    pub command_latency_us: Vec<f64>,
    pub dropped_records: u64,
    /// The profile being played, if any.
    pub playback: Option<PlaybackStatus>,
    /// Speed, Strouhal number, efficiencies over the last tail beat (simulator only).
    pub live: Option<LiveValues>,
}

/// The controller and the backend it drives, a tick at a time.
pub struct Stepper<B: Backend> {
    controller: Controller,
    backend: B,
    tick: u64,
    /// The live metrics, computed here once for the interface and the recording alike.
    metrics: LiveMetrics,
    /// Events of the commands applied since the last tick.
    events: Vec<ControlEvent>,
}

impl<B: Backend> Stepper<B> {
    pub fn new(controller: Controller, backend: B) -> Self {
        Self {
            controller,
            backend,
            tick: 0,
            metrics: LiveMetrics::default(),
            events: vec![],
        }
    }

    /// Applies an operator command now; what it says goes out with the next snapshot.
    pub fn apply(&mut self, command: OperatorCommand) {
        let events = self.controller.apply(command);
        self.events.extend(events);
    }

    /// Applies a batch of commands that arrived together. An E-STOP among them goes first and
    /// the commands queued before it are dropped (the stop supersedes them); returns how many.
    pub fn apply_batch(&mut self, commands: impl IntoIterator<Item = OperatorCommand>) -> usize {
        let commands: Vec<OperatorCommand> = commands.into_iter().collect();
        let (dropped, rest) = self.stop_first(&commands);
        for c in rest {
            self.apply(c.clone());
        }
        dropped
    }

    /// If `commands` hold an E-STOP: applies it, says how many commands before it were dropped,
    /// and returns that count with the commands after it. Otherwise: `(0, commands)`.
    pub fn stop_first<'c>(
        &mut self,
        commands: &'c [OperatorCommand],
    ) -> (usize, &'c [OperatorCommand]) {
        let Some(last) = commands.iter().rposition(|c| *c == OperatorCommand::EStop) else {
            return (0, commands);
        };
        self.apply(OperatorCommand::EStop);
        let dropped = commands[..last]
            .iter()
            .filter(|c| **c != OperatorCommand::EStop)
            .count();
        if dropped > 0 {
            self.events.push(ControlEvent {
                warning: true,
                text: format!("E-STOP first: {dropped} queued commands before it dropped"),
            });
        }
        (dropped, &commands[last + 1..])
    }

    /// Adds an event to the next snapshot.
    pub fn note(&mut self, event: ControlEvent) {
        self.events.push(event);
    }

    /// One tick of `dt_s`: the controller's ramps and playback, the backend, and the snapshot
    /// (without timing figures). A backend that loses control of the fish e-stops it.
    pub fn step(&mut self, dt_s: f64) -> Result<Snapshot, BackendError> {
        let mut events = std::mem::take(&mut self.events);
        let (command, ramp_events) = self.controller.tick(dt_s);
        events.extend(ramp_events);
        let telemetry = self.backend.tick(&command, dt_s)?;
        if let Some(text) = &telemetry.notice {
            events.push(ControlEvent {
                warning: true,
                text: text.clone(),
            });
        }
        if telemetry.request_estop && self.controller.safety() != Safety::EStopped {
            events.extend(self.controller.apply(OperatorCommand::EStop));
        }
        if let Some(p) = &telemetry.physics {
            let body_length_m = self.controller.fish().body_length_m();
            self.metrics
                .push(p, body_length_m, command.settings.wavelength_m);
        }
        let snapshot = Snapshot {
            tick: self.tick,
            time_s: telemetry.time_s,
            target: *self.controller.target(),
            applied: command.settings,
            safety: command.safety,
            hydro: command.hydro,
            telemetry,
            events,
            lateness_us: 0.0,
            command_latency_us: vec![],
            dropped_records: 0,
            playback: self.controller.playback(),
            live: self.metrics.current,
        };
        self.tick += 1;
        Ok(snapshot)
    }

    /// Ticks taken so far.
    pub fn ticks(&self) -> u64 {
        self.tick
    }

    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    pub fn backend(&self) -> &B {
        &self.backend
    }

    pub fn backend_mut(&mut self) -> &mut B {
        &mut self.backend
    }
}
