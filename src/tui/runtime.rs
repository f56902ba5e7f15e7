//! The interactive runtime: the terminal, the control loop thread, the recording, and one event
//! stream merging key presses, control-loop snapshots, redraw ticks and signals.

use super::app::{App, Effect};
use super::view;
use crate::backends::Backend;
use crate::config::FishFile;
use crate::control::Controller;
use crate::live::{self, Snapshot};
use crate::model::HydroModel;
use crate::recording::{Pace, Record, RecordingSession, RecordingTarget, StaticInfo};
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
}

/// Runs the interface until the operator quits (or SIGTERM), then stops the fish, finalizes the
/// recording and restores the terminal.
pub fn run(config: TuiConfig) -> anyhow::Result<()> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    runtime.block_on(run_async(config))
}

async fn run_async(config: TuiConfig) -> anyhow::Result<()> {
    let recording = RecordingSession::start(&config.recording, config.info, Pace::RealTime)?;
    let controller = Controller::new(
        config.fish.fish.clone(),
        config.fish.limits,
        config.start,
        config.hydro,
    );
    let backend_name = config.backend.name();
    let (snap_tx, mut snap_rx) = tokio::sync::mpsc::channel::<Snapshot>(256);
    let control = live::spawn(
        controller,
        config.backend,
        recording.handle(),
        config.control_rate_hz,
        snap_tx,
    );
    let log = recording.handle();
    let mut app = App::new(backend_name, config.fish, recording.path());
    app.pending_profile = config.profile;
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

    let mut terminal = ratatui::init();
    // A paste arrives as one event (ignored) instead of a key per character.
    let _ = crossterm::execute!(std::io::stdout(), crossterm::event::EnableBracketedPaste);
    let mut input = super::input::Input::start()?;
    let mut frame = tokio::time::interval(Duration::from_secs_f64(1.0 / FRAME_RATE_HZ));
    frame.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut size_check = tokio::time::interval(Duration::from_secs(1));
    #[cfg(unix)]
    let mut sigterm = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())?;
    let result: anyhow::Result<()> = loop {
        #[cfg(unix)]
        let terminate = sigterm.recv();
        #[cfg(not(unix))]
        let terminate = std::future::pending::<Option<()>>();
        tokio::select! {
            Some(first) = input.events.recv() => {
                // Everything already waiting is taken in this one turn, so a Space behind a
                // storm of keys (or a paste into a terminal without bracketed paste) is acted
                // on now, not after the storm.
                let batch = input.drain(first, MAX_EVENTS_PER_TURN);
                let mut pressed = Vec::with_capacity(batch.len());
                let mut failure = None;
                for event in batch {
                    match event {
                        Ok(Event::Key(key)) => pressed.push(key),
                        Ok(Event::Paste(text)) => app.on_paste(text.chars().count()),
                        Ok(_) => {}
                        Err(e) => failure = Some(e),
                    }
                }
                for effect in app.on_keys(&pressed) {
                    match effect {
                        Effect::Send(c) => control.send(c),
                        Effect::SaveProfile(p) => save_profile(&mut app, &log, &p),
                        Effect::WriteCalibration(c) => write_calibration(&mut app, &log, c),
                        Effect::Quit => {}
                    }
                }
                if let Some(e) = failure {
                    break Err(e.into());
                }
            }
            Some(snapshot) = snap_rx.recv() => app.on_snapshot(snapshot),
            _ = frame.tick() => {
                if let Err(e) = terminal.draw(|f| view::draw(f, &app)) {
                    break Err(e.into());
                }
            }
            _ = size_check.tick() => {
                app.recording_bytes = app
                    .recording
                    .as_ref()
                    .and_then(|p| std::fs::metadata(p).ok())
                    .map(|m| m.len());
            }
            _ = terminate => {
                app.log(true, "SIGTERM: stopping");
                app.should_quit = true;
            }
        }
        if app.should_quit {
            break Ok(());
        }
    };
    drop(input);
    let summary = control.stop();
    drop(log);
    let dropped = recording.finish(None).dropped;
    let _ = crossterm::execute!(std::io::stdout(), crossterm::event::DisableBracketedPaste);
    ratatui::restore();
    if let Some(p) = &app.recording {
        println!("recording: {}", p.display());
    }
    println!(
        "control loop: {} ticks, lateness p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms; {} records dropped",
        summary.ticks,
        summary.lateness.p50_us / 1e3,
        summary.lateness.p99_us / 1e3,
        summary.lateness.max_us / 1e3,
        dropped
    );
    result
}

/// Writes a recorded profile to `profiles/<time>-session.toml` (a new name every time: two
/// recorded within one second get `-2`, `-3`, ...) and says so.
fn save_profile(
    app: &mut App,
    log: &crate::recording::RecorderHandle,
    profile: &crate::config::profile::Profile,
) {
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
    log: &crate::recording::RecorderHandle,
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
fn tell(app: &mut App, log: &crate::recording::RecorderHandle, warning: bool, text: String) {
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
