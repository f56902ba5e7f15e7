//! The tank of a dry run (`robofish sim --camera synthetic`, `tank --camera synthetic` without
//! a tank file): a virtual camera 2.4 m over a 2.46 x 1.38 m floor (1080p, 1.3 mm a pixel,
//! the fish's 40 mm markers about 31 pixels across), calibrated the way a real one is: from its
//! corner tags, found in a frame it renders. The simulated fish starts in the middle of the
//! floor, heading along it; the tank wraps around: a fish that swims out of one side (and out
//! of the camera's view: those frames are lost, as they would be) comes back in at the other.

use super::camera::{Camera, Intrinsics};
use super::detect::TagDetector;
use super::floor::{self, FloorMap};
use super::synthetic::{Effects, FishTruth, SyntheticCamera};
use crate::config::tank_file::TankFile;
use crate::config::{FishFile, FishMarkers};
use crate::model::kinematics::Chain;
use nalgebra::Vector2;

pub const WIDTH_PX: usize = 1920;
pub const HEIGHT_PX: usize = 1080;
/// The camera's height over the floor, m.
pub const CAMERA_HEIGHT_M: f64 = 2.4;
/// The floor the camera sees, m.
pub const FLOOR_M: (f64, f64) = (2.46, 1.38);
/// The markers' height on the fish's back, m.
pub const MARKER_HEIGHT_M: f64 = 0.05;
/// How far past the floor's edge the fish's head swims before it comes back at the other side:
/// far enough that its marker has left the view.
pub const WRAP_MARGIN_M: f64 = 0.3;
/// The links' widths seen from above (the fish file has no widths), m.
pub const LINK_WIDTHS_M: [f64; 3] = [0.09, 0.07, 0.05];
/// Where the simulated fish's world origin is put on the floor at the start, m.
pub const START_M: (f64, f64) = (1.0, 0.69);

/// The tank file of the dry run, as an operator would write it.
pub fn tank_text() -> String {
    let l = lens();
    let tags: String = [
        (20, 0.16, 0.14),
        (21, 2.30, 0.14),
        (22, 2.30, 1.24),
        (23, 0.16, 1.24),
    ]
    .iter()
    .map(|(id, x, y)| format!("[[corner_tag]]\nid = {id}\nx_m = {x}\ny_m = {y}\nsize_m = 0.08\n"))
    .collect();
    format!(
        "name = \"dry-run tank (synthetic camera)\"\n[floor]\nlength_m = {}\nwidth_m = {}\n\
         [markers]\nheight_m = {MARKER_HEIGHT_M}\n[camera]\nfx_px = {}\nfy_px = {}\ncx_px = {}\n\
         cy_px = {}\nk1 = {}\nk2 = {}\n{tags}",
        FLOOR_M.0, FLOOR_M.1, l.fx_px, l.fy_px, l.cx_px, l.cy_px, l.k1, l.k2
    )
}

fn lens() -> Intrinsics {
    Intrinsics {
        fx_px: 1875.0,
        fy_px: 1875.0,
        cx_px: 960.0,
        cy_px: 540.0,
        k1: -0.05,
        k2: 0.0,
    }
}

/// Why the dry run's camera cannot be set up.
#[derive(Debug, thiserror::Error)]
pub enum DryRunError {
    #[error(
        "{0}: it has no [camera] section naming the fish's marker tags, which the synthetic \
         camera draws and tracks (`robofish profile fish` shows one)"
    )]
    NoMarkers(String),
    #[error("the fish's marker tag {0} is not a tag36h11 tag (0 to 586)")]
    BadTag(u32),
    #[error("the dry-run tank: {0}")]
    Calibration(String),
}

/// The dry run's camera and what it is calibrated to.
pub struct DryRunTank {
    pub tank: TankFile,
    pub floor: FloorMap,
    pub camera: SyntheticCamera,
    pub markers: FishMarkers,
}

impl DryRunTank {
    /// The tank for `file`'s fish, its camera calibrated from its own corner tags.
    pub fn new(file: &FishFile) -> Result<Self, DryRunError> {
        let markers = file
            .markers
            .ok_or_else(|| DryRunError::NoMarkers(file.path.display().to_string()))?;
        let mut tank = TankFile::parse(std::path::Path::new("dry-run-tank.toml"), &tank_text())
            .map_err(|e| DryRunError::Calibration(e.to_string()))?;
        let centre = (FLOOR_M.0 / 2.0, FLOOR_M.1 / 2.0);
        let view = Camera::overhead(lens(), centre.0, centre.1, CAMERA_HEIGHT_M, 0.0, 0.01);
        let camera = SyntheticCamera::new(
            view,
            WIDTH_PX,
            HEIGHT_PX,
            &tank.corner_tags,
            MARKER_HEIGHT_M,
            markers,
            file.fish.links.map(|l| l.length_m),
            LINK_WIDTHS_M,
            Effects {
                noise_sigma: 3.0,
                blur_px: 1.0,
                jpeg_quality: None,
                seed: 7,
            },
        )
        .ok_or(DryRunError::BadTag(markers.head_tag.max(markers.tail_tag)))?;
        // Calibrated as at a real tank: the corner tags found in an empty frame.
        let away = FishTruth {
            centres_m: [Vector2::new(-50.0, -50.0); 3],
            angles_rad: [0.0; 3],
        };
        let empty = camera.render_live(&away, 0.0, 0);
        let seen = TagDetector::new().detect(&empty, (0, 0), 1.0);
        let pairs = floor::corner_tag_points(&tank, &seen)
            .map_err(|e| DryRunError::Calibration(e.to_string()))?;
        let calibration = floor::calibrate(&tank, &pairs, (WIDTH_PX as u32, HEIGHT_PX as u32))
            .map_err(|e| DryRunError::Calibration(e.to_string()))?;
        tank.calibration = Some(calibration);
        let floor =
            FloorMap::from_tank(&tank).map_err(|e| DryRunError::Calibration(e.to_string()))?;
        Ok(Self {
            tank,
            floor,
            camera,
            markers,
        })
    }

    /// The simulated fish (its chain in the simulator's world) on this tank's floor: its world
    /// moved to [`START_M`], then by whole laps of the wrapped floor so that its head is on it.
    pub fn truth(chain: &Chain) -> FishTruth {
        let head = chain.head_m + chain.links[0].centre_m;
        let start = Vector2::new(START_M.0, START_M.1);
        let on_floor = start + head;
        let wrap = |v: f64, len: f64| {
            let lo = -WRAP_MARGIN_M;
            lo + (v - lo).rem_euclid(len + 2.0 * WRAP_MARGIN_M)
        };
        let wrapped = Vector2::new(wrap(on_floor.x, FLOOR_M.0), wrap(on_floor.y, FLOOR_M.1));
        FishTruth::from_chain(chain, start + (wrapped - on_floor), 0.0)
    }
}
