//! The interactive runtime: the terminal, the control loop thread, the recording, and one event
//! stream merging key presses, control-loop snapshots, redraw ticks and signals.

use super::app::{App, Effect};
use super::keys::action_for;
use super::view;
use crate::backends::Backend;
use crate::config::FishFile;
use crate::control::Controller;
use crate::live::{self, Snapshot};
use crate::model::HydroModel;
use crate::recording::writer::Recorder;
use crate::recording::{Record, RecordingTarget, StaticInfo};
use crate::sim::SwimSettings;
use crossterm::event::{Event, EventStream};
use futures::StreamExt;
use std::time::Duration;

/// Redraws per second.
pub const FRAME_RATE_HZ: f64 = 30.0;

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
    let recorder = Recorder::start(&config.recording, config.info)?;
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
        recorder.handle(),
        config.control_rate_hz,
        config.fish.fish.links[0].length_m,
        snap_tx,
    );
    let log = recorder.handle();
    let mut app = App::new(backend_name, config.fish, recorder.path.clone());
    app.pending_profile = config.profile;
    app.log(
        false,
        "disarmed: press a to arm, Space for E-STOP at any time, ? for help",
    );

    let mut terminal = ratatui::init();
    let mut keys = EventStream::new();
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
            Some(event) = keys.next() => match event {
                Ok(Event::Key(key)) => {
                    if let Some(action) = action_for(app.mode, key) {
                        for effect in app.update(action) {
                            match effect {
                                Effect::Send(c) => control.send(c),
                                Effect::SaveProfile(p) => save_profile(&mut app, &log, &p),
                                Effect::WriteCalibration(c) => write_calibration(&mut app, &log, c),
                                Effect::Quit => {}
                            }
                        }
                    }
                }
                Ok(_) => {}
                Err(e) => break Err(e.into()),
            },
            Some(snapshot) = snap_rx.recv() => app.on_snapshot(snapshot),
            _ = frame.tick() => {
                if let Err(e) = terminal.draw(|f| view::draw(f, &app)) {
                    break Err(e.into());
                }
            }
            _ = size_check.tick() => {
                if let (Some(m), Some(s)) = (app.live.current, app.latest.as_ref()) {
                    log.log(Record::LiveMetrics {
                        tick: s.tick,
                        time_s: s.time_s,
                        values: m,
                    });
                }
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
    let summary = control.stop();
    drop(log);
    let dropped = recorder.finish();
    ratatui::restore();
    if let Some(p) = &app.recording {
        println!("recording: {}", p.display());
    }
    println!(
        "control loop: {} ticks, lateness p50 {:.3} ms, p99 {:.3} ms; {} records dropped",
        summary.ticks,
        summary.lateness.p50_us / 1e3,
        summary.lateness.p99_us / 1e3,
        dropped
    );
    result
}

/// Writes a recorded profile to `profiles/<time>-session.toml` and says so.
fn save_profile(
    app: &mut App,
    log: &crate::recording::RecorderHandle,
    profile: &crate::config::profile::Profile,
) {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() as i64);
    let path = std::path::PathBuf::from("profiles").join(format!(
        "{}-session.toml",
        crate::recording::writer::utc_stamp(now)
    ));
    let result =
        std::fs::create_dir_all("profiles").and_then(|_| std::fs::write(&path, profile.to_toml()));
    let (warning, text) = match result {
        Ok(()) => (
            false,
            format!(
                "profile recorded: {} ({} keyframes)",
                path.display(),
                profile.keyframes.len()
            ),
        ),
        Err(e) => (
            true,
            format!("cannot write the profile {}: {e}", path.display()),
        ),
    };
    tell(app, log, warning, text);
}

/// Writes a calibration found with the jog keys into the fish file, in place.
fn write_calibration(
    app: &mut App,
    log: &crate::recording::RecorderHandle,
    calibration: [crate::config::ServoCalibration; 2],
) {
    let path = app.fish.path.clone();
    let result = std::fs::read_to_string(&path)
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
