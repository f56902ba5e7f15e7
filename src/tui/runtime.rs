//! The interactive runtime: the terminal, the control loop thread, the recording, and one event
//! stream merging key presses, control-loop snapshots, redraw ticks and signals.

use super::app::{App, Effect};
use super::view;
use crate::backends::Backend;
use crate::config::FishFile;
use crate::control::Controller;
use crate::live::camera::{CameraHandle, CameraSetup, FeedingTheCamera, PredictedSlot};
use crate::live::control_loop::LoopHandle;
use crate::live::{self, Snapshot};
use crate::model::HydroModel;
use crate::recording::{
    Pace, Record, RecorderHandle, RecordingSession, RecordingTarget, StaticInfo,
};
use crate::sim::SwimSettings;
use crossterm::event::Event;
use std::time::Duration;

/// Redraws per second.
pub const FRAME_RATE_HZ: f64 = 30.0;

/// Input events taken in one turn of the event loop: enough for any paste, few enough that a
/// frame is never held up for long.
const MAX_EVENTS_PER_TURN: usize = 100_000;

pub struct TuiConfig {
    pub fish: FishFile,
    pub start: SwimSettings,
    pub hydro: HydroModel,
    pub backend: Box<dyn Backend>,
    pub control_rate_hz: f64,
    pub recording: RecordingTarget,
    pub info: StaticInfo,
    /// A profile to play once the operator arms: `(profile, speed, loop)`.
    pub profile: Option<(crate::config::profile::Profile, f64, bool)>,
    /// An overhead camera measuring the fish, on its own thread.
    pub camera: Option<CameraSetup>,
    /// The closed loop on the camera's poses (with a camera).
    pub guidance: Option<super::guidance_state::LiveGuidance>,
}

/// Runs the interface until the operator quits (or a signal: SIGINT, SIGTERM, SIGHUP), then
/// stops the fish, finalizes the recording and restores the terminal.
pub fn run(config: TuiConfig) -> anyhow::Result<()> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    runtime.block_on(run_async(config))
}

/// Why the event loop ended.
enum Ending {
    Quit,
    /// A signal (by name): the operator's terminal may be gone.
    Signal(&'static str),
    Failed(anyhow::Error),
}

/// The running session: what [`run_async`] sets up before it takes the terminal, so that
/// nothing that can fail is left for after.
struct Session {
    app: App,
    control: LoopHandle,
    log: RecorderHandle,
    recording: RecordingSession,
    snapshots: tokio::sync::mpsc::Receiver<Snapshot>,
    signals: Signals,
    /// The camera thread (its slot of the predicted fish is the control loop's to fill).
    camera: Option<CameraHandle>,
}

/// The signals that end the interface: each e-stops the fish and ends the session properly.
struct Signals {
    #[cfg(unix)]
    streams: [(tokio::signal::unix::Signal, &'static str); 3],
}

impl Signals {
    fn install() -> std::io::Result<Self> {
        #[cfg(unix)]
        {
            use tokio::signal::unix::{SignalKind, signal};
            Ok(Self {
                streams: [
                    (signal(SignalKind::interrupt())?, "SIGINT"),
                    (signal(SignalKind::terminate())?, "SIGTERM"),
                    (signal(SignalKind::hangup())?, "SIGHUP"),
                ],
            })
        }
        #[cfg(not(unix))]
        Ok(Self {})
    }

    /// The next signal, by name.
    async fn next(&mut self) -> &'static str {
        #[cfg(unix)]
        {
            let [(int, a), (term, b), (hup, c)] = &mut self.streams;
            tokio::select! {
                _ = int.recv() => a,
                _ = term.recv() => b,
                _ = hup.recv() => c,
            }
        }
        #[cfg(not(unix))]
        std::future::pending().await
    }
}

/// Set for a test (in a build with the `test-hooks` feature) to make one early step after the
/// terminal is taken fail (`input`: the keyboard reader cannot start; `draw`: the first frame
/// cannot be drawn; `panic`: the event loop panics), so that the test can see the terminal
/// restored on every way out; or (`hold-up`) to hold the interface's thread for [`HOLD_UP`]
/// after every key, as a busy machine can, so that the test can see the control loop and the
/// camera go on without it.
pub const FAULT_ENV: &str = "ROBOFISH_TEST_FAULT";

/// How long the `hold-up` fault holds the interface's thread: longer than the loop's loss time.
const HOLD_UP: Duration = Duration::from_millis(800);

/// Whether the test has set `point`; only a build with the `test-hooks` feature (the tests')
/// looks: the operator's binary reads no such variable.
#[cfg(feature = "test-hooks")]
fn fault(point: &str) -> bool {
    std::env::var(FAULT_ENV).is_ok_and(|v| v == point)
}

#[cfg(not(feature = "test-hooks"))]
fn fault(_point: &str) -> bool {
    false
}

/// The terminal in the interface's modes (raw, the alternate screen, bracketed paste) for as
/// long as this lives: dropped on any way out (an error's `?`, a return, a panic's unwinding),
/// it puts the terminal back. ratatui's panic hook restores it too, before the message prints.
struct TerminalGuard {
    terminal: std::mem::ManuallyDrop<ratatui::DefaultTerminal>,
}

impl TerminalGuard {
    fn take() -> std::io::Result<Self> {
        let terminal = ratatui::try_init()?;
        // A paste arrives as one event (ignored) instead of a key per character.
        let _ = crossterm::execute!(std::io::stdout(), crossterm::event::EnableBracketedPaste);
        Ok(Self {
            terminal: std::mem::ManuallyDrop::new(terminal),
        })
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        // After SIGHUP there is no terminal to write to: the errors say nothing worth telling.
        let _ = crossterm::execute!(std::io::stdout(), crossterm::event::DisableBracketedPaste);
        let cursor = self.terminal.show_cursor();
        let _ = ratatui::try_restore();
        if cursor.is_ok() {
            // SAFETY: dropped once, here; the field is not used after.
            unsafe { std::mem::ManuallyDrop::drop(&mut self.terminal) };
        }
        // Otherwise the terminal is gone: ratatui's own drop would try the cursor again and
        // panic printing that it failed (to a terminal that is not there); it is left to the
        // process's end.
    }
}

async fn run_async(config: TuiConfig) -> anyhow::Result<()> {
    let mut session = Session::start(config)?;
    let ending = match TerminalGuard::take() {
        Ok(mut terminal) => {
            let ending = session.event_loop(&mut terminal).await;
            session.say_why(&ending);
            let summary = session.control_stop();
            // The terminal is the operator's again before the recording is compacted.
            drop(terminal);
            session.finish(summary);
            ending
        }
        Err(e) => {
            let summary = session.control_stop();
            session.finish(summary);
            Ending::Failed(anyhow::anyhow!("cannot take the terminal: {e}"))
        }
    };
    match ending {
        Ending::Failed(e) => Err(e),
        Ending::Quit => Ok(()),
        // Everything is finished; the exit status says a signal ended the session.
        Ending::Signal(name) => Err(crate::platform::StoppedBySignal { name }.into()),
    }
}

/// Writes a line to standard output, never failing: after SIGHUP nobody reads it, and that is no
/// reason to stop finishing the recording.
fn say(text: &str) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stdout(), "{text}");
}

impl Session {
    /// The recording, the signals and the control loop: everything that can fail, before the
    /// terminal is taken.
    fn start(config: TuiConfig) -> anyhow::Result<Self> {
        let recording = RecordingSession::start(&config.recording, config.info, Pace::RealTime)?;
        let signals = Signals::install()?;
        let controller = Controller::new(
            config.fish.fish.clone(),
            config.fish.limits,
            config.start,
            config.hydro,
        );
        let backend_name = config.backend.name();
        let (snap_tx, snapshots) = tokio::sync::mpsc::channel::<Snapshot>(256);
        let slot = config.camera.as_ref().map(|_| PredictedSlot::default());
        let control = live::spawn(
            controller,
            config.backend,
            recording.handle(),
            config.control_rate_hz,
            FeedingTheCamera {
                sink: snap_tx,
                slot: slot.clone(),
            },
        );
        let log = recording.handle();
        let mut app = App::new(backend_name, config.fish, recording.path());
        let camera = match (config.camera, slot) {
            (Some(setup), Some(slot)) => {
                app.camera = Some(super::camera_state::CameraState::new(
                    setup.describe.clone(),
                ));
                let handle = crate::live::camera::spawn(setup, slot, recording.handle())?;
                Some(handle)
            }
            _ => None,
        };
        app.pending_profile = config.profile;
        if let Some(g) = config.guidance {
            match g.fence() {
                Some(f) => app.log(
                    false,
                    format!(
                        "closed loop: H holds the heading, G swims to the goal; geofence {:.2} m \
                         inside the {:.2} x {:.2} m floor",
                        f.margin_m, f.floor_max_m[0], f.floor_max_m[1]
                    ),
                ),
                None => app.log(
                    false,
                    "closed loop: H holds the heading, G swims to the goal; no geofence (the \
                     dry-run floor wraps around)",
                ),
            }
            app.guidance = Some(g);
        }
        app.log(
            false,
            "disarmed: press a to arm, Space for E-STOP at any time, ? for help",
        );
        match &control.priority {
            crate::live::priority::LoopPriority::Normal(why) => {
                app.log(true, format!("control loop at normal priority: {why}"))
            }
            p => app.log(false, format!("control loop priority: {}", p.label())),
        }
        app.loop_priority = Some(control.priority.clone());
        Ok(Self {
            app,
            control,
            log,
            recording,
            snapshots,
            signals,
            camera,
        })
    }

    /// One event stream merging key presses, control-loop snapshots, redraw ticks, the
    /// recording's notices and signals, until the operator quits, a signal comes or the
    /// terminal fails.
    async fn event_loop(&mut self, terminal: &mut TerminalGuard) -> Ending {
        let mut input = match super::input::Input::start() {
            Ok(i) if !fault("input") => i,
            Ok(_) => return Ending::Failed(anyhow::anyhow!("{FAULT_ENV}=input")),
            Err(e) => return Ending::Failed(e.into()),
        };
        let mut frame = tokio::time::interval(Duration::from_secs_f64(1.0 / FRAME_RATE_HZ));
        frame.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        let mut slow = tokio::time::interval(Duration::from_secs(1));
        let mut drawn = false;
        loop {
            tokio::select! {
                Some(first) = input.events.recv() => {
                    // Everything already waiting is taken in this one turn, so a Space behind a
                    // storm of keys (or a paste into a terminal without bracketed paste) is
                    // acted on now, not after the storm.
                    let batch = input.drain(first, MAX_EVENTS_PER_TURN);
                    if let Err(e) = self.on_input(batch) {
                        return Ending::Failed(e);
                    }
                }
                Some(snapshot) = self.snapshots.recv() => {
                    // The frames already filmed go in before the tick is judged, so an
                    // interface thread that fell behind (a busy machine) and now catches up on
                    // queued ticks never calls the fish lost for poses still queued.
                    self.take_queued_frames();
                    let effects = self.app.on_snapshot(snapshot);
                    self.apply(effects);
                }
                Some(event) = camera_event(&mut self.camera) => self.app.on_camera(event),
                _ = frame.tick() => {
                    let result = if fault("draw") {
                        Err(std::io::Error::other(format!("{FAULT_ENV}=draw")))
                    } else {
                        terminal.terminal.draw(|f| view::draw(f, &self.app)).map(|_| ())
                    };
                    if let Err(e) = result {
                        return Ending::Failed(e.into());
                    }
                    if !drawn && fault("panic") {
                        panic!("{FAULT_ENV}=panic");
                    }
                    drawn = true;
                }
                _ = slow.tick() => self.once_a_second(),
                signal = self.signals.next() => return Ending::Signal(signal),
            }
            if self.app.should_quit {
                return Ending::Quit;
            }
        }
    }

    /// Every camera event already waiting, in the order filmed.
    fn take_queued_frames(&mut self) {
        while let Some(event) = self
            .camera
            .as_mut()
            .and_then(|handle| handle.events.try_recv().ok())
        {
            self.app.on_camera(event);
        }
    }

    /// Does what the interface asked.
    fn apply(&mut self, effects: Vec<Effect>) {
        for effect in effects {
            match effect {
                Effect::Send(c) => self.control.send(c),
                Effect::SaveProfile(p) => save_profile(&mut self.app, &self.log, &p),
                Effect::WriteCalibration(c) => write_calibration(&mut self.app, &self.log, c),
                Effect::Note(warning, text) => self.control.tell(text, warning),
                Effect::Record(r) => self.log.log(crate::recording::Record::Guidance(r)),
                Effect::Quit => {}
            }
        }
    }

    /// One turn's input: the keys handled as one batch, pastes ignored, the first error kept.
    fn on_input(&mut self, batch: Vec<std::io::Result<Event>>) -> anyhow::Result<()> {
        let mut pressed = Vec::with_capacity(batch.len());
        let mut failure = None;
        for event in batch {
            match event {
                Ok(Event::Key(key)) => pressed.push(key),
                Ok(Event::Paste(text)) => self.app.on_paste(text.chars().count()),
                Ok(_) => {}
                Err(e) => failure = Some(e),
            }
        }
        let effects = self.app.on_keys(&pressed);
        self.apply(effects);
        if fault("hold-up") && !pressed.is_empty() {
            std::thread::sleep(HOLD_UP);
        }
        match failure {
            Some(e) => Err(anyhow::anyhow!("the terminal's input failed: {e}")),
            None => Ok(()),
        }
    }

    /// The recording's size and what it had to say.
    fn once_a_second(&mut self) {
        self.app.recording_bytes = self
            .app
            .recording
            .as_ref()
            .and_then(|p| std::fs::metadata(p).ok())
            .map(|m| m.len());
        for notice in self.log.take_notices() {
            self.app.log(true, notice);
        }
    }

    /// Puts the reason the session is ending in the event log and the recording.
    fn say_why(&mut self, ending: &Ending) {
        let why = match ending {
            Ending::Quit => return,
            Ending::Signal("SIGHUP") => {
                "SIGHUP: the terminal closed; E-STOP and the session ends".to_string()
            }
            Ending::Signal(name) => format!("{name}: E-STOP and the session ends"),
            Ending::Failed(e) => format!("{e:#}: E-STOP and the session ends"),
        };
        self.app.log(true, why.clone());
        self.control.note(why);
    }

    /// Stops the control loop: its last tick e-stops the fish and writes the closing report.
    fn control_stop(&mut self) -> crate::live::control_loop::LoopSummary {
        self.control.halt()
    }

    /// Finishes the recording and says how the session went (to a terminal that may be gone).
    fn finish(self, summary: crate::live::control_loop::LoopSummary) {
        // The camera's last records go in before the recording closes.
        let camera = self.camera.and_then(|handle| handle.stop());
        drop(self.log);
        let finished = self.recording.finish(None);
        if let Some(p) = &finished.path {
            say(&format!("recording: {}", p.display()));
        }
        say(&format!(
            "control loop: {} ticks, lateness p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms; {} records dropped",
            summary.ticks,
            summary.lateness.p50_us / 1e3,
            summary.lateness.p99_us / 1e3,
            summary.lateness.max_us / 1e3,
            finished.dropped
        ));
        if let Some(c) = camera {
            say(&format!(
                "camera: {} frames, the fish found in {} ({:.1} %), the source lost {} time{}; \
                 frame to pose p50 {:.1} ms, max {:.1} ms",
                c.frames,
                c.found,
                100.0 * c.found as f64 / c.frames.max(1) as f64,
                c.lost,
                if c.lost == 1 { "" } else { "s" },
                c.latency_p50_s * 1e3,
                c.latency_max_s * 1e3
            ));
            if c.video_frames > 0 {
                say(&format!(
                    "camera video: {} frames ({} left out), {:.1} MB over {:.1} s: {:.2} GB an hour",
                    c.video_frames,
                    c.video_skipped,
                    c.video_bytes as f64 / 1e6,
                    c.video_span_s,
                    c.video_bytes as f64 / c.video_span_s.max(1e-9) * 3600.0 / 1e9
                ));
            }
        }
        finished.print_warnings();
    }
}

/// The camera thread's next event; never, without a camera.
async fn camera_event(
    camera: &mut Option<CameraHandle>,
) -> Option<crate::live::camera::CameraEvent> {
    match camera {
        Some(handle) => handle.events.recv().await,
        None => std::future::pending().await,
    }
}

/// Writes a recorded profile to `profiles/<time>-session.toml` (a new name every time: two
/// recorded within one second get `-2`, `-3`, ...) and says so.
fn save_profile(app: &mut App, log: &RecorderHandle, profile: &crate::config::profile::Profile) {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() as i64);
    let stem = format!("{}-session", crate::recording::writer::utc_stamp(now));
    let dir = std::path::Path::new("profiles");
    let mut profile = profile.clone();
    // The profile names its fish file relative to its own directory (or absolutely), so it plays
    // from anywhere; the built-in file is named by nothing.
    profile.fish = (!app.fish.builtin)
        .then(|| std::fs::canonicalize(&app.fish.path).ok())
        .flatten();
    let result = std::fs::create_dir_all(dir).and_then(|_| {
        crate::config::write::write_new_file(dir, &stem, "toml", profile.to_toml().as_bytes())
    });
    let (warning, text) = match result {
        Ok(path) => (
            false,
            format!(
                "profile recorded: {} ({} keyframes)",
                path.display(),
                profile.keyframes.len()
            ),
        ),
        Err(e) => (
            true,
            format!("cannot write the profile in {}: {e}", dir.display()),
        ),
    };
    tell(app, log, warning, text);
}

/// Writes a calibration found with the jog keys into the fish file that was loaded, in place,
/// and nowhere else: with the built-in file there is none, and the operator is told how to save
/// a copy to calibrate.
fn write_calibration(
    app: &mut App,
    log: &RecorderHandle,
    calibration: [crate::config::ServoCalibration; 2],
) {
    if app.fish.builtin {
        let text = format!(
            "calibration not written: this session uses the built-in fish file; save a copy \
             (`robofish profile fish > my-fish.toml`), start again with `--fish my-fish.toml` \
             and calibrate there (marked: joint 1 {}, joint 2 {})",
            calibration_summary(&calibration[0]),
            calibration_summary(&calibration[1])
        );
        tell(app, log, true, text);
        return;
    }
    let path = std::fs::canonicalize(&app.fish.path).unwrap_or_else(|_| app.fish.path.clone());
    let result = crate::config::read::read_text(&path)
        .map_err(|e| e.to_string())
        .and_then(|text| {
            crate::config::fish_file::with_calibration(&path, &text, &calibration)
                .map_err(|e| e.to_string())
        })
        .and_then(|text| std::fs::write(&path, text).map_err(|e| e.to_string()));
    let (warning, text) = match result {
        Ok(()) => {
            app.fish.calibration = calibration;
            (false, format!("calibration written to {}", path.display()))
        }
        Err(e) => (
            true,
            format!("calibration not written to {}: {e}", path.display()),
        ),
    };
    tell(app, log, warning, text);
}

fn calibration_summary(c: &crate::config::ServoCalibration) -> String {
    format!(
        "centre {:.0} us, {:.0}-{:.0} us",
        c.center_us, c.min_us, c.max_us
    )
}

/// Puts a line in the interface's event log and in the recording.
fn tell(app: &mut App, log: &RecorderHandle, warning: bool, text: String) {
    let (tick, time_s) = app.latest.as_ref().map_or((0, 0.0), |s| (s.tick, s.time_s));
    log.log(Record::Event {
        tick,
        time_s,
        level: if warning {
            crate::recording::EventLevel::Warn
        } else {
            crate::recording::EventLevel::Info
        },
        text: text.clone(),
    });
    app.log(warning, text);
}
