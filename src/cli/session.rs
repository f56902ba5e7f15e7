//! What the commands share: the recording flags, the recording's static information, and the
//! live interface on the simulated fish (a recording itself is a `recording::RecordingSession`). Commands use this, never each other.

use crate::config::FishFile;
use crate::recording::{
    Existing, RecordingPath, RecordingTarget, StaticInfo, default_recording_path,
};
use clap::Args;
use std::path::PathBuf;

/// `--rate-hz`, for every command with a control loop.
#[derive(Clone, Debug, Args)]
pub struct RateArgs {
    /// Control loop rate in Hz (1 to 1000)
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 50.0,
        allow_negative_numbers = true
    )]
    pub rate_hz: f64,
}

#[derive(Clone, Debug, Args)]
pub struct RecordArgs {
    /// Write the recording here, a new file [default: logs/YYYYmmdd-HHMMSS-BACKEND.rrd]
    #[arg(long, value_name = "PATH", conflicts_with = "no_record")]
    pub record: Option<PathBuf>,
    /// With --record: overwrite a recording already at PATH (a regular file no other run is
    /// writing; never a device, a pipe or a link)
    #[arg(long, requires = "record")]
    pub force: bool,
    /// Do not write a recording
    #[arg(long)]
    pub no_record: bool,
    /// Also stream the recording live to a running Rerun viewer (start one with `rerun`); the
    /// file is written all the same
    #[arg(
        long,
        value_name = "URL",
        num_args = 0..=1,
        default_missing_value = rerun::DEFAULT_CONNECT_URL,
        conflicts_with = "no_record"
    )]
    pub connect: Option<String>,
}

impl RecordArgs {
    /// Refuses a `--record` that is a file the run reads (`roles`: the fish file, a profile,
    /// the tank file, the camera's video), before the run starts: with `--force` it would be
    /// replaced by the recording.
    pub fn refuse_inputs(
        &self,
        roles: super::file_roles::FileRoles,
    ) -> Result<(), super::UsageError> {
        roles
            .writes_if("--record", self.record.as_deref())
            .check_against_inputs()
    }

    pub fn target(&self, backend: &str) -> RecordingTarget {
        if self.no_record {
            return RecordingTarget::None;
        }
        let path = match &self.record {
            Some(path) => RecordingPath::Given {
                path: path.clone(),
                existing: Existing::forced(self.force),
            },
            None => default_recording_path(std::path::Path::new("logs"), backend),
        };
        RecordingTarget::File {
            path,
            viewer_url: self.connect.clone(),
        }
    }
}

/// The files a live or headless session reads: its fish file (unless built in), and the
/// camera's `--tank` and `--camera` source.
pub fn session_reads(
    file: &FishFile,
    camera: &super::camera_args::CameraArgs,
) -> super::file_roles::FileRoles {
    let roles = super::file_roles::FileRoles::new();
    let roles = if file.builtin {
        roles
    } else {
        roles.reads("--fish", &file.path)
    };
    let roles = roles.reads_if("--tank", camera.tank.as_deref());
    match camera.camera.as_deref() {
        Some(source) if source != "synthetic" => {
            roles.reads_source("--camera", std::path::Path::new(source))
        }
        _ => roles,
    }
}

pub fn static_info(file: &FishFile, backend: &str, tick_rate_hz: f64) -> StaticInfo {
    StaticInfo {
        version: env!("CARGO_PKG_VERSION").into(),
        backend: backend.into(),
        command_line: crate::platform::command_line(),
        fish_file_text: file.text.clone(),
        fish_file_path: if file.builtin {
            format!("(built in: {})", file.path.display())
        } else {
            file.path.display().to_string()
        },
        body_length_m: file.fish.body_length_m(),
        link_lengths_m: file.fish.links.map(|l| l.length_m),
        joint_limit_rad: file.fish.joint_limit_rad,
        tick_rate_hz,
        floor_m: None,
        camera_video: false,
    }
}

/// A live session on the simulated fish: what it starts from, how it is recorded, and
/// optionally a profile to play once armed and a camera.
pub struct LiveSim<'a> {
    pub file: &'a FishFile,
    pub start: crate::sim::SwimSettings,
    pub hydro: crate::model::HydroModel,
    pub servo: crate::model::ServoModel,
    pub rate_hz: f64,
    pub recording: RecordingTarget,
    pub profile: Option<(crate::config::profile::Profile, f64, bool)>,
    pub camera: Option<super::camera_args::SessionCamera>,
    /// The closed loop on the camera's poses.
    pub guidance: Option<crate::tui::guidance_state::LiveGuidance>,
}

/// The live interface on the simulated fish.
pub fn live_on_sim(session: LiveSim) -> anyhow::Result<()> {
    let LiveSim {
        file,
        start,
        hydro,
        servo,
        rate_hz,
        recording,
        profile,
        camera,
        guidance,
    } = session;
    let model = crate::model::FishModel::new(file.fish.clone(), hydro, servo);
    let backend =
        crate::backends::sim::SimBackend::new(model, &start, file.dt_s, file.calibration)?
            .with_report_window();
    let mut info = static_info(file, "sim", rate_hz);
    info.floor_m = camera.as_ref().map(|c| c.floor_m);
    info.camera_video = camera.as_ref().is_some_and(|c| c.video);
    crate::tui::runtime::run(crate::tui::runtime::TuiConfig {
        start,
        hydro,
        backend: Box::new(backend),
        control_rate_hz: rate_hz,
        recording,
        info,
        fish: file.clone(),
        profile,
        camera: camera.map(|c| c.setup),
        guidance,
    })
}
