//! The command line: one subcommand per thing an operator or researcher does.

pub mod args;
pub mod camera_args;
pub mod camera_cmd;
pub mod file_roles;
pub mod identify_cmd;
pub mod kinematics_cmd;
pub mod optimize_cmd;
pub mod output;
pub mod output_dir;
pub mod play_cmd;
pub mod profile_cmd;
pub mod progress;
pub mod recording_cmds;
pub mod report_table;
pub mod session;
pub mod signals;
pub mod sim_cmd;
pub mod study_cmd;
pub mod tank_cmd;
pub mod track_args;
pub mod track_cmd;

use clap::{Parser, Subcommand};

/// Teleoperate, simulate and study a three-link carangiform robotic fish.
#[derive(Debug, Parser)]
#[command(name = "robofish", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Swim the simulated fish (the default command).
    Sim(sim_cmd::SimArgs),
    /// The robot at the tank, over its serial port, in the live interface.
    Tank(tank_cmd::TankArgs),
    /// A virtual robofish board on a pseudo-terminal, for dry runs of the serial path.
    Emulate(tank_cmd::EmulateArgs),
    /// The serial ports, Arduino boards marked.
    Ports,
    /// Open a recording in the Rerun viewer.
    Replay(recording_cmds::ReplayArgs),
    /// Summarise a recording without a viewer.
    Inspect(recording_cmds::InspectArgs),
    /// Play a gait profile on the simulated fish.
    Play(play_cmd::PlayArgs),
    /// Work with gait profiles.
    Profile(profile_cmd::ProfileArgs),
    /// The paper's kinematic studies on the simulator.
    Study(study_cmd::StudyArgs),
    /// The best gait under the servos' limits: fastest, cheapest at a speed, or the front.
    Optimize(optimize_cmd::OptimizeArgs),
    /// The overhead camera: calibrate the tank's floor, track the fish in a video.
    Camera(camera_cmd::CameraArgs),
    /// Tracks from the trackers labs use (TRex, idtracker.ai, DeepLabCut, a marker CSV).
    Track(track_cmd::TrackArgs),
    /// The body wave a fish swam, from a track of three or more points along its midline.
    Kinematics(kinematics_cmd::KinematicsArgs),
    /// Fit the simulator's coefficients to this fish from its measured runs, with their
    /// uncertainty; `identify plan` writes the profile that pins them.
    Identify(identify_cmd::IdentifyArgs),
}

/// An error in what the user asked for: reported with exit code 2, like clap's own.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Some(Command::Sim(args)) => sim_cmd::run(args),
        Some(Command::Replay(args)) => recording_cmds::replay(args),
        Some(Command::Tank(args)) => tank_cmd::tank(args),
        Some(Command::Emulate(args)) => tank_cmd::emulate(args),
        Some(Command::Ports) => tank_cmd::ports(),
        Some(Command::Inspect(args)) => recording_cmds::inspect(args),
        Some(Command::Study(args)) => study_cmd::run(args),
        Some(Command::Optimize(args)) => optimize_cmd::run(args),
        Some(Command::Play(args)) => play_cmd::run(args),
        Some(Command::Profile(args)) => profile_cmd::run(args),
        Some(Command::Camera(args)) => camera_cmd::run(args),
        Some(Command::Track(args)) => track_cmd::run(args),
        Some(Command::Kinematics(args)) => kinematics_cmd::run(args),
        Some(Command::Identify(args)) => identify_cmd::run(args),
        None => run(Cli::parse_from(["robofish", "sim"])),
    }
}
