//! `--camera`, `--tank` and `--camera-fps` of the live commands (`sim`, `tank`): the overhead
//! camera that measures the fish during the session, checked before the interface starts.

use super::UsageError;
use crate::config::tank_file::TankFile;
use crate::config::{FishFile, FishMarkers};
use crate::control::geofence::Geofence;
use crate::live::camera::{CameraSetup, LiveSource};
use crate::vision::dry_run::{DryRunFloor, DryRunTank};
use crate::vision::floor::FloorMap;
use crate::vision::source::{CameraSpec, open_file_source};
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Args)]
pub struct CameraArgs {
    /// Measure the fish with an overhead camera: `synthetic` (a dry run: the model filmed by a
    /// virtual camera over its own tank), a video file, a folder of numbered images, or a
    /// camera device
    #[arg(long, value_name = "SOURCE")]
    pub camera: Option<String>,
    /// The tank file the camera is calibrated in (`robofish camera calibrate`); with
    /// `synthetic`, the dry run films this tank's floor, with its walls and the loop's fence;
    /// with `sim --headless --goal`, the tank navigated in, its fence kept
    #[arg(long, value_name = "FILE")]
    pub tank: Option<PathBuf>,
    /// The frame rate of a folder of images
    #[arg(
        long,
        value_name = "FPS",
        requires = "camera",
        allow_negative_numbers = true
    )]
    pub camera_fps: Option<f64>,
    /// The camera's video in the recording, H.264 at this many Mbit/s (2: 0.9 GB an hour); 0
    /// leaves it out (the measured fish is recorded all the same)
    #[arg(
        long,
        value_name = "MBIT_S",
        default_value_t = crate::vision::encode::DEFAULT_MBIT_S,
        requires = "camera",
        allow_negative_numbers = true
    )]
    pub camera_video_mbps: f64,
    /// The closed loop's geofence: how far inside the tank's walls the fish's nose is kept
    /// (m; with a tank file; the synthetic camera's own dry-run floor wraps around and has
    /// none)
    #[arg(
        long,
        value_name = "METRES",
        default_value_t = 0.15,
        allow_negative_numbers = true
    )]
    pub fence_margin: f64,
    /// What the fish does once the loop's route ends (arrived, or given up): `circle` holds
    /// station where it arrived, the tail beating, `stop` stops the tail (the fish then
    /// glides about 4 m) [default: circle where a tank file gives walls, stop where not]
    #[arg(long, value_enum, value_name = "WHAT", requires = "camera")]
    pub on_arrival: Option<crate::control::guidance::OnArrival>,
    /// Where the simulated fish starts on the tank's floor: its head's centre (m, in the tank
    /// file's frame) and its heading (degrees counter-clockwise from +X); for the dry run of
    /// a tank file (`--camera synthetic --tank`) and headless navigation (`sim --headless
    /// --goal --tank`) [default: 40 % along the floor, in the middle across, heading along it]
    #[arg(
        long,
        value_name = "X,Y,DEG",
        requires = "tank",
        allow_hyphen_values = true
    )]
    pub start: Option<String>,
}

/// `--start X,Y,DEG` for `fish` on a floor of `floor_m` whose fence is `fence`: the head's
/// centre (m) and heading (rad), the fish inside the fence from its nose to its tail's tip,
/// straight (a nose beyond the fence would be stopped at once; a tail through the wall is out
/// of the camera's sight and out of the water), or an error naming the value and what is
/// allowed.
fn parse_start(
    text: &str,
    floor_m: (f64, f64),
    fence: &Geofence,
    fish: &crate::model::Fish,
) -> Result<(crate::model::Vec2, f64), UsageError> {
    let numbers: Vec<Option<f64>> = text
        .split(',')
        .map(|v| v.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect();
    let [Some(x), Some(y), Some(deg)] = numbers[..] else {
        return Err(UsageError(format!(
            "--start {text:?}: give X,Y,DEG, three numbers (the head's centre in metres on the \
             tank's floor and its heading in degrees), e.g. --start 1.2,1.5,90"
        )));
    };
    let (length, width) = floor_m;
    let head = crate::model::Vec2::new(x, y);
    if !fence.inside(head) {
        return Err(UsageError(format!(
            "--start {text}: the head at ({x}, {y}) m is outside the fence, {} m inside the \
             {length} x {width} m floor's walls: from {m} to {} m along X and {m} to {} m along Y",
            fence.margin_m,
            length - fence.margin_m,
            width - fence.margin_m,
            m = fence.margin_m,
        )));
    }
    if !(-360.0..=360.0).contains(&deg) {
        return Err(UsageError(format!(
            "--start {text}: the heading {deg} degrees must be from -360 to 360"
        )));
    }
    let [head_m, body_m, tail_m] = fish.links.each_ref().map(|l| l.length_m);
    let along = crate::model::Vec2::new(deg.to_radians().cos(), deg.to_radians().sin());
    let nose = head + along * (0.5 * head_m);
    let tail_tip = head - along * (0.5 * head_m + body_m + tail_m);
    for (end, p) in [("nose", nose), ("tail's tip", tail_tip)] {
        if !fence.inside(p) {
            return Err(UsageError(format!(
                "--start {text}: the fish's {end} would be at ({:.2}, {:.2}) m, outside the \
                 fence, {} m inside the {length} x {width} m floor's walls (from {m} to {} m \
                 along X and {m} to {} m along Y): the fish, {:.2} m long, lies straight behind \
                 its head's centre",
                p.x,
                p.y,
                fence.margin_m,
                length - fence.margin_m,
                width - fence.margin_m,
                head_m + body_m + tail_m,
                m = fence.margin_m,
            )));
        }
    }
    Ok((head, deg.to_radians()))
}

/// The camera of a session, the floor it measures on (m), and whether its video is recorded.
pub struct SessionCamera {
    pub setup: CameraSetup,
    pub floor_m: (f64, f64),
    pub video: bool,
    /// The closed loop's geofence: the tank's walls less the margin (none on the dry run's
    /// floor, which wraps around).
    pub fence: Option<crate::control::geofence::Geofence>,
    /// `--on-arrival`, if given.
    pub on_arrival: Option<crate::control::guidance::OnArrival>,
}

impl SessionCamera {
    /// Every waypoint of `profile`'s route on the camera's floor (tank metres).
    pub fn check_route(
        &self,
        profile: &std::path::Path,
        route: &[[f64; 2]],
    ) -> Result<(), UsageError> {
        let (x, y) = self.floor_m;
        for (i, w) in route.iter().enumerate() {
            if !(0.0..=x).contains(&w[0]) || !(0.0..=y).contains(&w[1]) {
                return Err(UsageError(format!(
                    "{}: route.waypoints_m[{i}] = [{}, {}] is off the camera's floor: 0 to {x} m \
                     along X and 0 to {y} m along Y",
                    profile.display(),
                    w[0],
                    w[1]
                )));
            }
        }
        Ok(())
    }

    /// The closed loop on this camera's poses for `file`'s fish, `goal` the command line's
    /// (tank metres).
    pub fn guidance(
        &self,
        file: &FishFile,
        goal: Option<crate::model::Vec2>,
    ) -> Result<crate::tui::guidance_state::LiveGuidance, UsageError> {
        let route = goal.map(|g| vec![[g.x, g.y]]).unwrap_or_default();
        if let Some(g) = goal {
            let (x, y) = self.floor_m;
            if !(0.0..=x).contains(&g.x) || !(0.0..=y).contains(&g.y) {
                return Err(UsageError(format!(
                    "--goal {},{}: the camera's floor is 0 to {x} m along X and 0 to {y} m along Y",
                    g.x, g.y
                )));
            }
        }
        let mut live = crate::tui::guidance_state::LiveGuidance::new(&file.fish, self.fence, route)
            .map_err(UsageError)?;
        if let Some(on_arrival) = self.on_arrival {
            live.set_on_arrival(on_arrival);
        }
        Ok(live)
    }
}

impl CameraArgs {
    /// `--fence-margin`, checked.
    pub fn checked_fence_margin(&self) -> Result<f64, UsageError> {
        let margin_m = self.fence_margin;
        if !(margin_m.is_finite() && (0.0..=1.0).contains(&margin_m)) {
            return Err(UsageError(format!(
                "--fence-margin {margin_m}: must be from 0 to 1 m"
            )));
        }
        Ok(margin_m)
    }

    /// The tank of a headless navigation run (`sim --headless --goal X,Y --tank FILE`): where
    /// the fish starts on its floor (40 % along it, in the middle across, heading along it, as
    /// in a dry run of it) and its fence. `None` without `--tank`.
    pub fn headless_tank(
        &self,
        goal: Option<crate::model::Vec2>,
        fish: &crate::model::Fish,
    ) -> Result<Option<crate::sim::run::InTank>, UsageError> {
        let Some(path) = &self.tank else {
            return Ok(None);
        };
        if goal.is_none() {
            return Err(UsageError(format!(
                "--tank {}: headless, the tank is for navigation (--goal X,Y in its metres); a \
                 straight run has no walls to keep to",
                path.display()
            )));
        }
        let margin_m = self.checked_fence_margin()?;
        let tank = load_tank(path)?;
        let (length, width) = tank.floor_m;
        if let Some(g) = goal
            && !(g.x >= 0.0 && g.x <= length && g.y >= 0.0 && g.y <= width)
        {
            return Err(UsageError(format!(
                "--goal {},{}: the tank's floor ({}) is 0 to {length} m along X and 0 to {width} \
                 m along Y",
                g.x,
                g.y,
                path.display()
            )));
        }
        let fence = Geofence::of_floor(tank.floor_m, margin_m);
        let (start_m, start_heading_rad) = match &self.start {
            Some(text) => parse_start(text, tank.floor_m, &fence, fish)?,
            None => (crate::model::Vec2::new(0.4 * length, 0.5 * width), 0.0),
        };
        Ok(Some(crate::sim::run::InTank {
            start_m,
            start_heading_rad,
            fence,
        }))
    }
}

/// The highest video bit rate taken, Mbit/s (a 1080p30 camera's raw grey frames are 500).
pub const MAX_VIDEO_MBIT_S: f64 = 100.0;

impl CameraArgs {
    /// The camera the flags name, its source opened once to check it (and closed again: the
    /// camera thread opens it), or none.
    pub fn session_camera(&self, file: &FishFile) -> Result<Option<SessionCamera>, UsageError> {
        let Some(text) = &self.camera else {
            if let Some(tank) = &self.tank {
                return Err(UsageError(format!(
                    "--tank {}: goes with --camera (the tank the camera is calibrated in), or \
                     with `sim --headless --goal X,Y` (the tank navigated in)",
                    tank.display()
                )));
            }
            return Ok(None);
        };
        if let Some(fps) = self.camera_fps
            && !(fps.is_finite() && fps > 0.0 && fps <= 1000.0)
        {
            return Err(UsageError(format!(
                "--camera-fps {fps}: must be more than 0 and at most 1000 frames a second"
            )));
        }
        let margin_m = self.checked_fence_margin()?;
        let mbit_s = self.camera_video_mbps;
        if !(mbit_s.is_finite() && (0.0..=MAX_VIDEO_MBIT_S).contains(&mbit_s)) {
            return Err(UsageError(format!(
                "--camera-video-mbps {mbit_s}: must be from 0 (no video) to {MAX_VIDEO_MBIT_S} \
                 Mbit/s"
            )));
        }
        let video = mbit_s > 0.0;
        if let Some(start) = &self.start
            && text != "synthetic"
        {
            return Err(UsageError(format!(
                "--start {start}: places the simulated fish of a dry run (--camera synthetic \
                 --tank FILE) or of headless navigation; --camera {text} films a real one"
            )));
        }
        let spec = CameraSpec::parse(text, self.camera_fps)
            .map_err(|e| UsageError(format!("--camera {text}: {e}")))?;
        if spec == CameraSpec::Synthetic {
            // With a tank file, the dry run films that tank's floor, walls and fence included;
            // without, its own floor, which wraps around and has no walls.
            let (tank, fence) = match &self.tank {
                Some(path) => {
                    let real = load_tank(path)?;
                    let mut place = DryRunFloor::walled(real.floor_m)
                        .map_err(|e| UsageError(format!("--tank {}: {e}", path.display())))?;
                    let fence = Geofence::of_floor(real.floor_m, margin_m);
                    if let Some(text) = &self.start {
                        let (head, heading) = parse_start(text, real.floor_m, &fence, &file.fish)?;
                        place = place.starting_at(head, heading);
                    }
                    let tank =
                        DryRunTank::on(file, place).map_err(|e| UsageError(e.to_string()))?;
                    (tank, Some(fence))
                }
                None => (
                    DryRunTank::new(file).map_err(|e| UsageError(e.to_string()))?,
                    None,
                ),
            };
            let floor_m = tank.tank.floor_m;
            let mut setup = CameraSetup::synthetic(tank, file.fish.clone());
            setup.video_mbit_s = video.then_some(mbit_s);
            return Ok(Some(SessionCamera {
                setup,
                floor_m,
                video,
                fence,
                on_arrival: self.on_arrival,
            }));
        }
        let tank_path = self.tank.as_deref().ok_or_else(|| {
            UsageError(format!(
                "--camera {text}: give the tank file it is calibrated in (--tank FILE; \
                 `robofish camera calibrate` makes one)"
            ))
        })?;
        let tank = load_tank(tank_path)?;
        let floor = FloorMap::from_tank(&tank).map_err(|e| UsageError(e.to_string()))?;
        let markers = fish_markers(file, &tank)?;
        let source = open_file_source(&spec).map_err(|e| UsageError(e.to_string()))?;
        let (w, h) = source.size_px();
        floor
            .check_image_size(w, h)
            .map_err(|e| UsageError(format!("--camera {text}: {e}")))?;
        let describe = source.describe();
        drop(source);
        Ok(Some(SessionCamera {
            setup: CameraSetup {
                source: LiveSource::Spec(spec),
                describe,
                floor,
                markers,
                marker_height_m: tank.marker_height_m,
                fish: file.fish.clone(),
                video_mbit_s: video.then_some(mbit_s),
            },
            floor_m: tank.floor_m,
            video,
            fence: Some(Geofence::of_floor(tank.floor_m, margin_m)),
            on_arrival: self.on_arrival,
        }))
    }
}

/// The fish's markers, which must not be among the tank's floor tags.
pub fn fish_markers(file: &FishFile, tank: &TankFile) -> Result<FishMarkers, UsageError> {
    let markers = file.markers.ok_or_else(|| {
        UsageError(format!(
            "{}: it has no [camera] section naming the fish's marker tags",
            shown(&file.path, file.builtin)
        ))
    })?;
    if let Some(t) = tank
        .corner_tags
        .iter()
        .find(|t| t.id == markers.head_tag || t.id == markers.tail_tag)
    {
        return Err(UsageError(format!(
            "{}: the floor's tag {} is also one of the fish's markers (head {}, tail {}): each \
             tag in view must be another",
            tank.path.display(),
            t.id,
            markers.head_tag,
            markers.tail_tag
        )));
    }
    Ok(markers)
}

fn shown(path: &Path, builtin: bool) -> String {
    if builtin {
        format!("the built-in fish file {}", path.display())
    } else {
        path.display().to_string()
    }
}

/// The tank file at `path`, read and checked.
pub fn load_tank(path: &Path) -> Result<TankFile, UsageError> {
    TankFile::load(path).map_err(|e| UsageError(e.to_string()))
}
