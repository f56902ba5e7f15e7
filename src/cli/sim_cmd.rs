//! `robofish sim`: the simulated fish. Headless, it runs faster than real time and prints the
//! section-6 report.

use super::UsageError;
use super::args::{GaitArgs, check_rate_hz, parse_point};
use super::output::{out, outln};
use super::report_table;
use super::session::{RateArgs, RecordArgs, live_on_sim, static_info};
use crate::model::Vec2;
use crate::recording::{Pace, Record, RecordingSession, RunEnd, TickRecord};
use crate::sim::{RunSpec, StepSample, simulate};
use clap::Args;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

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
    #[arg(long, value_name = "X,Y", value_parser = parse_point, allow_negative_numbers = true)]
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
}

pub fn run(args: SimArgs) -> anyhow::Result<()> {
    if !args.headless {
        return run_interactive(args);
    }
    let file = args.gait.fish_file()?;
    let settings = args.gait.settings(&file)?;
    if !(args.duration > 0.0 && args.duration <= crate::sim::run::MAX_RUN_S) {
        return Err(UsageError(format!(
            "--duration {}: must be more than 0 and at most {} simulated seconds",
            args.duration,
            crate::sim::run::MAX_RUN_S
        ))
        .into());
    }
    // Ctrl-C or SIGTERM ends the run early; the report covers what was run and the recording is
    // finalized.
    let interrupted = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, interrupted.clone())?;
    }
    let spec = RunSpec {
        fish: file.fish.clone(),
        settings,
        hydro: args.gait.hydro.into(),
        servo: args.gait.servo.into(),
        dt_s: args.gait.dt_s(&file)?,
        duration_s: args.duration,
        goal_m: args.goal,
        cancel: Some(interrupted.clone()),
    };
    let recording = RecordingSession::start(
        &args.record.target("sim"),
        static_info(&file, "sim", RECORD_RATE_HZ),
        Pace::FasterThanRealTime,
    )?;
    let every = ((1.0 / RECORD_RATE_HZ) / spec.dt_s).round().max(1.0) as u64;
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
    if interrupted.load(Ordering::Relaxed) {
        recording.log(Record::Event {
            tick: step / every,
            time_s: report.duration_run_s,
            level: crate::recording::EventLevel::Warn,
            text: "interrupted: the run ended early".into(),
        });
        eprintln!(
            "robofish: interrupted after {:.2} simulated seconds",
            report.duration_run_s
        );
    }
    let finished = recording.finish(Some(RunEnd {
        tick: step / every,
        time_s: report.duration_run_s,
        report: report.swim.as_ref(),
    }));
    if let Some(w) = finished.dropped_warning() {
        eprintln!("{w}");
    }
    let path = finished.path;
    if args.json {
        let mut value = serde_json::to_value(&report)?;
        value["recording"] = serde_json::json!(path.as_ref().map(|p| p.display().to_string()));
        outln!("{}", serde_json::to_string_pretty(&value)?);
    } else {
        let p = path.as_ref().map(|p| p.display().to_string());
        out!("{}", report_table::render(&report, p.as_deref()));
    }
    Ok(())
}

/// The live view on the simulated fish, in real time.
fn run_interactive(args: SimArgs) -> anyhow::Result<()> {
    super::args::require_terminal()?;
    let file = args.gait.fish_file()?;
    let start = args.gait.settings(&file)?;
    check_rate_hz(args.rate.rate_hz)?;
    if args.goal.is_some() || args.json {
        return Err(UsageError("--goal and --json go with --headless".into()).into());
    }
    let mut file = file;
    file.dt_s = args.gait.dt_s(&file)?;
    live_on_sim(
        &file,
        start,
        args.gait.hydro.into(),
        args.gait.servo.into(),
        args.rate.rate_hz,
        args.record.target("sim"),
        None,
    )
}
