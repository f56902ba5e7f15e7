//! `robofish sim`: the simulated fish. Headless, it runs faster than real time, at the batch step
//! of docs/model.md section 6 (`--dt` forces another), and prints the section-6 report.

use super::UsageError;
use super::args::{GaitArgs, check_rate_hz, parse_point};
use super::output::{out, outln};
use super::report_table;
use super::session::{LiveSim, RateArgs, RecordArgs, live_on_sim, static_info};
use super::signals::StopSignals;
use crate::config::error::number;
use crate::model::Vec2;
use crate::recording::{Pace, Record, RecordingSession, RunEnd, TickRecord};
use crate::sim::run::batch_dt_within_tick_s;
use crate::sim::window::run_needed_for_report_s;
use crate::sim::{ClosingReport, RunSpec, StepSample, simulate};
use clap::Args;

/// Rate at which a headless run writes its state to the recording.
pub const RECORD_RATE_HZ: f64 = 50.0;

#[derive(Clone, Debug, Args)]
pub struct SimArgs {
    /// Run without the terminal interface, as fast as possible, and print the report
    #[arg(long)]
    pub headless: bool,
    /// Simulated seconds to run (lengthened until the report window exists)
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 40.0,
        allow_negative_numbers = true
    )]
    pub duration: f64,
    /// Navigate toward this point (metres, X,Y) instead of swimming straight
    #[arg(long, value_name = "X,Y", value_parser = parse_point, allow_hyphen_values = true)]
    pub goal: Option<Vec2>,
    /// Print the report as one JSON object
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub rate: RateArgs,
    #[command(flatten)]
    pub gait: GaitArgs,
    #[command(flatten)]
    pub record: RecordArgs,
    #[command(flatten)]
    pub camera: super::camera_args::CameraArgs,
}

pub fn run(args: SimArgs) -> anyhow::Result<()> {
    // A flag given is checked wherever it is used or not.
    check_rate_hz(args.rate.rate_hz)?;
    if !args.headless {
        return run_interactive(args);
    }
    if args.camera.camera.is_some() {
        return Err(UsageError(
            "--camera goes with the live interface (without --headless): `robofish camera \
             track` measures a video on its own"
                .into(),
        )
        .into());
    }
    let file = args.gait.fish_file()?;
    let in_tank = args.camera.headless_tank(args.goal, &file.fish)?;
    args.record
        .refuse_inputs(super::session::session_reads(&file, &args.camera))?;
    let settings = args.gait.settings(&file)?;
    if !(args.duration > 0.0 && args.duration <= crate::sim::run::MAX_RUN_S) {
        return Err(UsageError(format!(
            "--duration {}: must be more than 0 and at most {} simulated seconds",
            number(args.duration),
            crate::sim::run::MAX_RUN_S
        ))
        .into());
    }
    // A signal ends the run early; the report covers what was run and the recording is
    // finalized.
    let signals = StopSignals::install()?;
    let tick_s = 1.0 / RECORD_RATE_HZ;
    // The batch step, unless --dt forces one (docs/model.md section 6).
    let dt_s = match args.gait.headless_dt_s(&file)? {
        Some(dt) => dt,
        None => batch_dt_within_tick_s(&file.fish, &settings, tick_s),
    };
    let spec = RunSpec {
        fish: file.fish.clone(),
        settings,
        hydro: args.gait.hydro.into(),
        servo: args.gait.servo.into(),
        dt_s,
        duration_s: args.duration,
        goal_m: args.goal,
        in_tank,
        cancel: Some(signals.flag()),
    };
    let recording = RecordingSession::start(
        &args.record.target("sim"),
        static_info(&file, "sim", RECORD_RATE_HZ),
        Pace::FasterThanRealTime,
    )?;
    let every = (tick_s / spec.dt_s).round().max(1.0) as u64;
    let mut step = 0u64;
    let mut observer = |s: &StepSample| {
        if step.is_multiple_of(every) {
            recording.log(Record::Tick(TickRecord::from_headless_step(
                step / every,
                s,
                &spec.settings,
                &file.calibration,
            )));
        }
        step += 1;
    };
    let report = simulate(&spec, &mut observer)?;
    if let Some(signal) = signals.which() {
        let text = format!(
            "stopped by {signal} at {:.1} s of the {} s asked",
            report.duration_run_s,
            number(args.duration)
        );
        recording.log(Record::Event {
            tick: step / every,
            time_s: report.duration_run_s,
            level: crate::recording::EventLevel::Warn,
            text: text.clone(),
        });
        super::output::warn_line(&format!("robofish: {text}"));
    }
    let closing = match &report.swim {
        Some(r) => ClosingReport::Ready(Box::new(r.clone())),
        None => ClosingReport::TooShort {
            ran_s: report.duration_run_s,
            needed_s: run_needed_for_report_s(spec.settings.frequency_hz),
            frequency_hz: spec.settings.frequency_hz,
        },
    };
    let finished = recording.finish(Some(RunEnd {
        tick: step / every,
        time_s: report.duration_run_s,
        report: &closing,
    }));
    finished.print_warnings();
    let path = finished.path;
    if args.json {
        let mut value = serde_json::to_value(&report)?;
        value["recording"] = serde_json::json!(path.as_ref().map(|p| p.display().to_string()));
        outln!("{}", serde_json::to_string_pretty(&value)?);
    } else {
        let p = path.as_ref().map(|p| p.display().to_string());
        out!("{}", report_table::render(&report, p.as_deref()));
    }
    Ok(signals.exit_status()?)
}

/// The live view on the simulated fish, in real time.
fn run_interactive(args: SimArgs) -> anyhow::Result<()> {
    // Every flag is checked before the terminal is asked for: a wrong one says so anywhere.
    let file = args.gait.fish_file()?;
    args.record
        .refuse_inputs(super::session::session_reads(&file, &args.camera))?;
    let start = args.gait.settings(&file)?;
    if args.json {
        return Err(UsageError("--json goes with --headless".into()).into());
    }
    let mut file = file;
    file.dt_s = args.gait.dt_s(&file)?;
    let camera = args.camera.session_camera(&file)?;
    // Live, a goal is steered to from the camera's poses, on its floor.
    let guidance = match &camera {
        Some(c) => Some(c.guidance(&file, args.goal)?),
        None if args.goal.is_some() => {
            return Err(UsageError(
                "--goal in the live interface goes with --camera (the loop steers from the \
                 camera's poses, in tank metres); without a camera, --headless navigates the \
                 simulated fish"
                    .into(),
            )
            .into());
        }
        None => None,
    };
    super::args::require_terminal()?;
    live_on_sim(LiveSim {
        file: &file,
        start,
        hydro: args.gait.hydro.into(),
        servo: args.gait.servo.into(),
        rate_hz: args.rate.rate_hz,
        recording: args.record.target("sim"),
        profile: None,
        camera,
        guidance,
    })
}
