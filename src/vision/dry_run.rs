//! The tank of a dry run (`robofish sim --camera synthetic`, `tank --camera synthetic`): a
//! virtual camera over the floor, calibrated the way a real one is: from its corner tags,
//! found in a frame it renders. The simulated fish starts near the middle of the floor,
//! heading along it.
//!
//! Without a tank file the floor is 2.46 x 1.38 m under a camera 2.4 m up (1080p, 1.3 mm a
//! pixel, the fish's 40 mm markers about 31 pixels across), and it wraps around: a fish that
//! swims out of one side (and out of the camera's view: those frames are lost, as they would
//! be) comes back in at the other. With a tank file (`--tank`) the floor is that tank's, seen
//! at the same 1.3 mm a pixel in an image large enough to hold it, and it has walls: it does not wrap, so the closed
//! loop's geofence keeps the fish in as it would at the tank (the simulated fish itself swims
//! through a wall it meets, out of the view).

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

/// The largest image a walled floor's camera may take (12.6 megapixels): a floor of up to
/// 5.1 x 3.8 m at the dry run's 1.3 mm a pixel.
pub const MAX_IMAGE_PX: (usize, usize) = (4096, 3072);

/// The dry run's floor: its size, where the fish starts on it, whether it wraps around, and
/// the camera over it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DryRunFloor {
    pub floor_m: (f64, f64),
    /// Where the simulated fish's world origin is put on the floor at the start, m, and how
    /// far its world is turned there (counter-clockwise, rad; on a walled floor only).
    pub start_m: (f64, f64),
    pub start_heading_rad: f64,
    /// A floor with walls does not wrap; the fish's truth is its place in the world.
    pub walled: bool,
    /// The camera's image, pixels: a floor larger than the dry run's own is seen at the same
    /// 1.3 mm a pixel, in a larger image, so that the fish's markers stay 31 pixels across.
    pub image_px: (usize, usize),
}

impl DryRunFloor {
    /// The dry run's own floor, which wraps around.
    pub const WRAPPED: DryRunFloor = DryRunFloor {
        floor_m: FLOOR_M,
        start_m: START_M,
        start_heading_rad: 0.0,
        walled: false,
        image_px: (WIDTH_PX, HEIGHT_PX),
    };

    /// A floor of `floor_m` with walls, seen whole from the dry run's camera height: in an
    /// image of the dry run's own size, or a larger one (refused beyond [`MAX_IMAGE_PX`]).
    pub fn walled(floor_m: (f64, f64)) -> Result<Self, DryRunError> {
        let metres_per_px = CAMERA_HEIGHT_M / FOCAL_PX;
        // The floor within 98 % of the image, the size rounded up to whole 16-pixel blocks
        // (the video encoder's).
        let px = |m: f64, least: usize| {
            let n = (m / (0.98 * metres_per_px) / 16.0).ceil() as usize * 16;
            n.max(least)
        };
        if floor_m.0 < MIN_FLOOR_SIDE_M || floor_m.1 < MIN_FLOOR_SIDE_M {
            return Err(DryRunError::FloorTooSmall { floor_m });
        }
        let image_px = (px(floor_m.0, WIDTH_PX), px(floor_m.1, HEIGHT_PX));
        if image_px.0 > MAX_IMAGE_PX.0 || image_px.1 > MAX_IMAGE_PX.1 {
            return Err(DryRunError::FloorTooLarge { floor_m, image_px });
        }
        Ok(DryRunFloor {
            floor_m,
            start_m: (0.4 * floor_m.0, 0.5 * floor_m.1),
            start_heading_rad: 0.0,
            walled: true,
            image_px,
        })
    }

    /// This walled floor with the fish started with its head's centre at `head_m` (the
    /// simulator's world starts with it at the origin), heading `heading_rad`
    /// (counter-clockwise from the floor's +X).
    pub fn starting_at(self, head_m: crate::model::Vec2, heading_rad: f64) -> Self {
        Self {
            start_m: (head_m.x, head_m.y),
            start_heading_rad: heading_rad,
            ..self
        }
    }

    /// The camera's lens: the dry run's, centred on this floor's image.
    fn lens(&self) -> Intrinsics {
        Intrinsics {
            fx_px: FOCAL_PX,
            fy_px: FOCAL_PX,
            cx_px: self.image_px.0 as f64 / 2.0,
            cy_px: self.image_px.1 as f64 / 2.0,
            k1: -0.05,
            k2: 0.0,
        }
    }

    /// The simulated fish (its chain in the simulator's world) on this floor: its world moved
    /// to the start, and on a floor that wraps, by whole laps of it so that its head is on it.
    pub fn truth(&self, chain: &Chain) -> FishTruth {
        let start = Vector2::new(self.start_m.0, self.start_m.1);
        if self.walled {
            return FishTruth::from_chain(chain, start, self.start_heading_rad);
        }
        let head = chain.head_m + chain.links[0].centre_m;
        let on_floor = start + head;
        let wrap = |v: f64, len: f64| {
            let lo = -WRAP_MARGIN_M;
            lo + (v - lo).rem_euclid(len + 2.0 * WRAP_MARGIN_M)
        };
        let (length, width) = self.floor_m;
        let wrapped = Vector2::new(wrap(on_floor.x, length), wrap(on_floor.y, width));
        FishTruth::from_chain(chain, start + (wrapped - on_floor), 0.0)
    }
}

/// The tank file of the dry run on `floor`, as an operator would write it.
pub fn tank_text(floor: &DryRunFloor) -> String {
    let l = floor.lens();
    let (length, width) = floor.floor_m;
    let tags: String = [
        (20, 0.16, 0.14),
        (21, length - 0.16, 0.14),
        (22, length - 0.16, width - 0.14),
        (23, 0.16, width - 0.14),
    ]
    .iter()
    .map(|(id, x, y)| format!("[[corner_tag]]\nid = {id}\nx_m = {x}\ny_m = {y}\nsize_m = 0.08\n"))
    .collect();
    format!(
        "name = \"dry-run tank (synthetic camera)\"\n[floor]\nlength_m = {}\nwidth_m = {}\n\
         [markers]\nheight_m = {MARKER_HEIGHT_M}\n[camera]\nfx_px = {}\nfy_px = {}\ncx_px = {}\n\
         cy_px = {}\nk1 = {}\nk2 = {}\n{tags}",
        length, width, l.fx_px, l.fy_px, l.cx_px, l.cy_px, l.k1, l.k2
    )
}

/// The shortest side of a dry run's walled floor: its four 8 cm corner tags stand 0.12 to 0.2 m
/// in from the walls, and must not overlap.
pub const MIN_FLOOR_SIDE_M: f64 = 0.5;

/// The lens's focal length, pixels.
const FOCAL_PX: f64 = 1875.0;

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
    #[error(
        "a {:.2} x {:.2} m floor is too large for the synthetic camera: seen whole at the dry \
         run's 1.3 mm a pixel it takes {} x {} pixels, and at most {} x {} are drawn",
        floor_m.0,
        floor_m.1,
        image_px.0,
        image_px.1,
        MAX_IMAGE_PX.0,
        MAX_IMAGE_PX.1
    )]
    FloorTooLarge {
        floor_m: (f64, f64),
        image_px: (usize, usize),
    },
    #[error(
        "a {:.2} x {:.2} m floor is too small for the synthetic camera: its corner tags (8 cm, \
         about 0.15 m in from the walls) would overlap; a dry run's floor is at least \
         {MIN_FLOOR_SIDE_M} m a side",
        floor_m.0,
        floor_m.1
    )]
    FloorTooSmall { floor_m: (f64, f64) },
}

/// The dry run's camera and what it is calibrated to.
pub struct DryRunTank {
    pub tank: TankFile,
    pub floor: FloorMap,
    pub camera: SyntheticCamera,
    pub markers: FishMarkers,
    pub place: DryRunFloor,
}

impl DryRunTank {
    /// The dry run's own tank for `file`'s fish (its floor wraps around), its camera
    /// calibrated from its own corner tags.
    pub fn new(file: &FishFile) -> Result<Self, DryRunError> {
        Self::on(file, DryRunFloor::WRAPPED)
    }

    /// A tank of `floor` for `file`'s fish, its camera calibrated from its own corner tags.
    pub fn on(file: &FishFile, place: DryRunFloor) -> Result<Self, DryRunError> {
        let markers = file
            .markers
            .ok_or_else(|| DryRunError::NoMarkers(file.path.display().to_string()))?;
        let mut tank = TankFile::parse(
            std::path::Path::new("dry-run-tank.toml"),
            &tank_text(&place),
        )
        .map_err(|e| DryRunError::Calibration(e.to_string()))?;
        let centre = (place.floor_m.0 / 2.0, place.floor_m.1 / 2.0);
        let view = Camera::overhead(place.lens(), centre.0, centre.1, CAMERA_HEIGHT_M, 0.0, 0.01);
        let camera = SyntheticCamera::new(
            view,
            place.image_px.0,
            place.image_px.1,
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
        let size_px = (place.image_px.0 as u32, place.image_px.1 as u32);
        let calibration = floor::calibrate(&tank, &pairs, size_px)
            .map_err(|e| DryRunError::Calibration(e.to_string()))?;
        tank.calibration = Some(calibration);
        let floor =
            FloorMap::from_tank(&tank).map_err(|e| DryRunError::Calibration(e.to_string()))?;
        Ok(Self {
            tank,
            floor,
            camera,
            markers,
            place,
        })
    }
}
