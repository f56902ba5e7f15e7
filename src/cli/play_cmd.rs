//! `robofish play`: a gait profile replayed on the simulated fish, headless (as fast as the
//! machine goes, with the section-6 report at the end) or in the live interface.

use super::UsageError;
use super::args::{HydroArg, ServoArg, check_rate_hz, load_fish};
use super::camera_args::{CameraArgs, SessionCamera};
use super::output::outln;
use super::report_table::swim_rows;
use super::session::{RateArgs, RecordArgs, static_info};
use super::signals::StopSignals;
use crate::backends::Backend as _;
use crate::backends::sim::SimBackend;
use crate::config::FishFile;
use crate::config::profile::Profile;
use crate::control::{Controller, OperatorCommand};
use crate::live::Stepper;
use crate::live::control_loop::record_snapshot;
use crate::model::FishModel;
use crate::recording::{Pace, RecordingSession, RunEnd};
use crate::sim::run::MAX_RUN_S;
use crate::sim::{ClosingReport, SwimSettings};
use clap::Args;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OnArg {
    /// The simulated fish
    Sim,
    /// The robot, over its serial port (--port)
    Tank,
}

#[derive(Clone, Debug, Args)]
pub struct PlayArgs {
    /// The gait profile (TOML)
    pub file: PathBuf,
    /// Where to play it
    #[arg(long, value_enum, default_value_t = OnArg::Sim)]
    pub on: OnArg,
    /// The Arduino's serial port, with --on tank
    #[arg(long, value_name = "PATH", required_if_eq("on", "tank"))]
    pub port: Option<PathBuf>,
    /// Play as fast as possible without the interface and print the report
    #[arg(long)]
    pub headless: bool,
    /// Profile time per real second
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub speed: f64,
    /// Start again at the end
    #[arg(long = "loop")]
    pub looped: bool,
    /// Headless: stop after this many seconds (needed with --loop)
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Fish description file [default: the profile's, else the built-in one]
    #[arg(long, value_name = "FILE")]
    pub fish: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = HydroArg::Lighthill)]
    pub hydro: HydroArg,
    /// Servo model: torque-limited lag, lag, or ideal (as `sim --servo`)
    #[arg(long, value_enum, default_value_t = ServoArg::Torque)]
    pub servo: ServoArg,
    #[command(flatten)]
    pub rate: RateArgs,
    #[command(flatten)]
    pub record: RecordArgs,
    /// The overhead camera, for a profile that hands the steering to the closed loop
    /// (`heading_deg`, `guidance`, `[route]`; docs/navigation.md), in the live interface
    #[command(flatten)]
    pub camera: CameraArgs,
}

/// The fish file: `--fish`, else the one the profile names (relative to the profile's own
/// directory), else the built-in one.
fn fish_for(args: &PlayArgs) -> anyhow::Result<FishFile> {
    if let Some(f) = &args.fish {
        return Ok(load_fish(Some(f))?);
    }
    // Only the `fish` key is looked at here; the whole profile is validated against the fish
    // once it is known, with every error located.
    let named = crate::config::read::read_text(&args.file)
        .ok()
        .and_then(|t| toml::from_str::<toml::Table>(&t).ok())
        .and_then(|t| t.get("fish").and_then(|f| f.as_str()).map(PathBuf::from));
    match named {
        None => Ok(load_fish(None)?),
        Some(named) => {
            let path = Profile::fish_path_from(&args.file, &named);
            FishFile::load(&path).map_err(|e| {
                UsageError(format!(
                    "{}: its fish = \"{}\" names {}, which cannot be used: {e}",
                    args.file.display(),
                    named.display(),
                    path.display()
                ))
                .into()
            })
        }
    }
}

/// The longest session at the tank, in real time: a week.
pub const MAX_TANK_RUN_S: f64 = 7.0 * 86_400.0;

/// `--duration`, where given: a positive, finite number of seconds within one run's limit
/// (a simulated run's, or at the tank, where it is real time, a week).
fn check_duration(duration: Option<f64>, on: OnArg) -> Result<(), UsageError> {
    let (limit, what) = match on {
        OnArg::Sim => (MAX_RUN_S, "simulated seconds"),
        OnArg::Tank => (MAX_TANK_RUN_S, "seconds (a week) at the tank"),
    };
    match duration {
        Some(d) if !(d > 0.0 && d <= limit) => Err(UsageError(format!(
            "--duration {}: must be more than 0 and at most {limit} {what}",
            crate::config::error::number(d)
        ))),
        _ => Ok(()),
    }
}

pub fn load(args: &PlayArgs) -> anyhow::Result<(FishFile, Profile)> {
    if !(args.speed > 0.0 && args.speed <= 100.0) {
        return Err(UsageError(format!(
            "--speed {}: must be more than 0 and at most 100",
            args.speed
        ))
        .into());
    }
    check_rate_hz(args.rate.rate_hz)?;
    check_duration(args.duration, args.on)?;
    let file = fish_for(args)?;
    let profile = Profile::load(&args.file, &file.fish, &file.limits)
        .map_err(|e| UsageError(e.to_string()))?;
    Ok((file, profile))
}

/// The camera and the closed loop for a live playback: a profile that hands the steering to
/// the loop needs the camera, and its route must lie on the camera's floor.
fn camera_for(
    args: &PlayArgs,
    file: &FishFile,
    profile: &Profile,
) -> Result<
    (
        Option<SessionCamera>,
        Option<crate::tui::guidance_state::LiveGuidance>,
    ),
    UsageError,
> {
    if args.headless && args.camera.camera.is_some() {
        return Err(UsageError(
            "--camera goes with the live interface (leave out --headless): the closed loop \
             steers from the camera's poses in real time"
                .into(),
        ));
    }
    let camera = args.camera.session_camera(file)?;
    let Some(camera) = camera else {
        if let Some(i) = profile.uses_the_loop() {
            return Err(UsageError(format!(
                "{}: keyframe[{i}] hands the steering to the closed loop, which steers from \
                 the camera's poses: play it in the live interface with --camera (synthetic, \
                 or a video or device with --tank)",
                args.file.display()
            )));
        }
        return Ok((None, None));
    };
    camera.check_route(&args.file, &profile.route_m)?;
    let mut guidance = camera.guidance(file, None)?;
    // On the floor's view from the start, before the profile swims it.
    guidance.route = profile.route_m.clone();
    Ok((Some(camera), Some(guidance)))
}

pub fn run(mut args: PlayArgs) -> anyhow::Result<()> {
    // Every flag and the profile are checked before the terminal is asked for: a wrong one
    // says so from a script too.
    let (file, profile) = load(&args)?;
    args.record.refuse_inputs(
        super::session::session_reads(&file, &args.camera).reads("PROFILE", &args.file),
    )?;
    let (camera, guidance) = camera_for(&args, &file, &profile)?;
    if !args.headless {
        super::args::require_terminal()?;
    }
    // `loop = true` in the file loops as `--loop` does.
    args.looped |= profile.looped;
    if args.on == OnArg::Tank {
        return play_on_tank(&args, &file, profile, camera, guidance);
    }
    if !args.headless {
        return super::session::live_on_sim(super::session::LiveSim {
            file: &file,
            start: SwimSettings::defaults(&file.fish),
            hydro: args.hydro.into(),
            servo: args.servo.into(),
            rate_hz: args.rate.rate_hz,
            recording: args.record.target("sim"),
            profile: Some((profile, args.speed, args.looped)),
            camera,
            guidance,
        });
    }
    if args.looped && args.duration.is_none() {
        return Err(UsageError(
            "a looping profile (--loop, or loop = true in the file) with --headless needs --duration SECONDS".into(),
        )
        .into());
    }
    play_headless_on_sim(&args, &file, profile)
}

/// A profile on the simulated fish, as fast as the machine goes: every control tick recorded,
/// the fish stepped at the batch step for the parameters of each tick (docs/model.md section 6).
fn play_headless_on_sim(args: &PlayArgs, file: &FishFile, profile: Profile) -> anyhow::Result<()> {
    let signals = StopSignals::install()?;
    let dt_tick = 1.0 / args.rate.rate_hz;
    let model = FishModel::new(file.fish.clone(), args.hydro.into(), args.servo.into());
    let start = SwimSettings::defaults(&file.fish);
    let backend = SimBackend::new(model, &start, file.dt_s, file.calibration)?
        .with_report_window()
        .with_batch_step();
    let controller = Controller::new(file.fish.clone(), file.limits, start, args.hydro.into());
    let mut stepper = Stepper::new(controller, backend);
    let recording = RecordingSession::start(
        &args.record.target("sim"),
        static_info(file, "sim", args.rate.rate_hz),
        Pace::FasterThanRealTime,
    )?;
    let log = recording.handle();
    stepper.apply(OperatorCommand::Arm);
    stepper.apply(OperatorCommand::Play {
        profile: Box::new(profile.clone()),
        speed: args.speed,
        looped: args.looped,
    });
    let mut printed = vec![];
    let mut last;
    loop {
        // Read once: a signal between two looks would stop the run without a word.
        let signal = signals.which();
        if let Some(signal) = signal {
            let ran_s = stepper.ticks() as f64 * dt_tick;
            let asked = match args.duration {
                Some(d) => format!("the {} s asked", crate::config::error::number(d)),
                None => format!("the profile's {:.1} s", profile.duration_s() / args.speed),
            };
            stepper.note(crate::control::ControlEvent {
                warning: true,
                text: format!("stopped by {signal} at {ran_s:.1} s of {asked}"),
            });
            stepper.apply(OperatorCommand::EStop);
        }
        let s = stepper.step(dt_tick)?;
        record_snapshot(&log, &s, false, args.rate.rate_hz);
        printed.extend(
            s.events
                .iter()
                .map(|e| format!("{:9.2} s  {}", s.time_s, e.text)),
        );
        let done = signal.is_some()
            || match args.duration {
                Some(d) => s.time_s >= d,
                None => {
                    stepper.controller().playback().is_none() && stepper.backend().report_ready()
                }
            };
        let time = s.time_s;
        last = s;
        if done || time >= MAX_RUN_S {
            break;
        }
    }
    let report = stepper
        .backend()
        .closing_report(&last.applied)
        .expect("the playback keeps its report window");
    let tick = stepper.ticks();
    drop(log);
    let finished = recording.finish(Some(RunEnd {
        tick,
        time_s: last.time_s,
        report: &report,
    }));
    finished.print_warnings();
    let path = finished.path;
    outln!(
        "robofish play: profile '{}' ({}), {:.2} s of profile at speed x{}; ran {:.2} simulated s",
        profile.name,
        args.file.display(),
        profile.duration_s(),
        args.speed,
        last.time_s
    );
    for line in printed {
        outln!("  {line}");
    }
    outln!();
    match &report {
        ClosingReport::Ready(r) => {
            for (k, v) in swim_rows(r) {
                outln!("  {k:<24}{v}");
            }
        }
        ClosingReport::TooShort {
            ran_s,
            needed_s,
            frequency_hz,
        } => outln!(
            "  {}",
            ClosingReport::too_short_text(*ran_s, *needed_s, *frequency_hz)
        ),
    }
    if let Some(p) = path {
        outln!("\n  recording: {}", p.display());
    }
    Ok(signals.exit_status()?)
}

/// A profile on the robot: in the live interface (it starts once the operator arms), or headless
/// in real time (armed at once, stopped with E-STOP then neutral at the end or on Ctrl-C).
fn play_on_tank(
    args: &PlayArgs,
    file: &FishFile,
    profile: Profile,
    camera: Option<SessionCamera>,
    guidance: Option<crate::tui::guidance_state::LiveGuidance>,
) -> anyhow::Result<()> {
    let port = args
        .port
        .clone()
        .ok_or_else(|| UsageError("--on tank needs --port PATH".into()))?;
    let backend =
        crate::backends::tank::TankBackend::connect(&port, file.fish.clone(), file.calibration)
            .map_err(|e| UsageError(e.to_string()))?;
    let start = SwimSettings::defaults(&file.fish);
    let hydro = args.hydro.into();
    if !args.headless {
        let mut info = static_info(file, "tank", args.rate.rate_hz);
        info.floor_m = camera.as_ref().map(|c| c.floor_m);
        info.camera_video = camera.as_ref().is_some_and(|c| c.video);
        return crate::tui::runtime::run(crate::tui::runtime::TuiConfig {
            start,
            hydro,
            backend: Box::new(backend),
            control_rate_hz: args.rate.rate_hz,
            recording: args.record.target("tank"),
            info,
            fish: file.clone(),
            profile: Some((profile, args.speed, args.looped)),
            camera: camera.map(|c| c.setup),
            guidance,
        });
    }
    if args.looped && args.duration.is_none() {
        return Err(UsageError(
            "a looping profile (--loop, or loop = true in the file) with --headless needs --duration SECONDS".into(),
        )
        .into());
    }
    let signals = StopSignals::install()?;
    let recording = RecordingSession::start(
        &args.record.target("tank"),
        static_info(file, "tank", args.rate.rate_hz),
        Pace::RealTime,
    )?;
    let controller = Controller::new(file.fish.clone(), file.limits, start, hydro);
    let (tx, rx) = std::sync::mpsc::sync_channel(1024);
    let control = crate::live::spawn(
        controller,
        Box::new(backend),
        recording.handle(),
        args.rate.rate_hz,
        tx,
    );
    outln!(
        "robofish play: arming the fish at {} and playing '{}'",
        port.display(),
        profile.name
    );
    control.send(OperatorCommand::Arm);
    control.send(OperatorCommand::Play {
        profile: Box::new(profile.clone()),
        speed: args.speed,
        looped: args.looped,
    });
    let started = std::time::Instant::now();
    let mut seen_playing = false;
    let mut last = None;
    while !signals.stopped() {
        for notice in recording.handle().take_notices() {
            let _ = super::output::print_line(&format!("  {notice}"));
        }
        let Ok(s) = rx.recv_timeout(std::time::Duration::from_millis(200)) else {
            continue;
        };
        for e in &s.events {
            let _ = super::output::print_line(&format!("  {:9.2} s  {}", s.time_s, e.text));
        }
        seen_playing |= s.playback.is_some();
        let done = match args.duration {
            Some(d) => started.elapsed().as_secs_f64() >= d,
            None => seen_playing && s.playback.is_none(),
        };
        last = Some(s);
        if done {
            break;
        }
    }
    if let Some(signal) = signals.which() {
        let asked = match args.duration {
            Some(d) => format!("the {} s asked", crate::config::error::number(d)),
            None => "the profile".into(),
        };
        let text = format!(
            "stopped by {signal} at {:.1} s of {asked}",
            started.elapsed().as_secs_f64()
        );
        let _ = super::output::print_line(&format!("  {text}"));
        control.note(text);
    }
    let summary = control.stop();
    recording.finish(None).print_warnings();
    if let Some(link) = last.as_ref().and_then(|s| s.telemetry.link) {
        outln!(
            "  link {} at the end, round trip {}, {} frames rejected by the host, {} by the board",
            link.state.label(),
            link.rtt_ms.map_or("n/a".into(), |r| format!("{r:.1} ms")),
            link.host_rx_errors,
            link.board_rx_errors
        );
    }
    outln!(
        "  {} ticks, lateness p50 {:.3} ms, p99 {:.3} ms; stopped with E-STOP, servos neutral",
        summary.ticks,
        summary.lateness.p50_us / 1e3,
        summary.lateness.p99_us / 1e3
    );
    Ok(signals.exit_status()?)
}
