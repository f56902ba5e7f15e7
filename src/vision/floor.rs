//! From the image to the tank's floor: the calibration's homography, the lens's distortion taken
//! out when the lens is known, and the parallax of a point above the floor corrected.
//!
//! A marker on the fish's back rides `h` above the floor the homography maps. Seen from the
//! camera's centre `C` (height `H` above the floor), the ray through it meets the floor at `A`,
//! farther from the point under the camera than the marker itself; the marker is at
//! `C_xy + (A - C_xy)(1 - h / H)`. At 0.7 m from the point under a camera 1.5 m up, a marker 5 cm
//! above the floor would be placed 24 mm too far out without this.

use super::camera::Intrinsics;
use super::detect::TagSighting;
use super::homography::{Homography, HomographyError};
use crate::config::tank_file::{StoredCalibration, TankFile};
use nalgebra::{Vector2, Vector3};

/// Why a tank file gives no map from the image to the floor.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FloorError {
    #[error(
        "{0}: it has no [calibration] yet; make one with `robofish camera calibrate --tank {0} \
         --from SOURCE`"
    )]
    NotCalibrated(String),
    #[error(
        "{0}: the markers ride {1} m above the floor, and correcting their parallax needs the \
         camera's lens ([camera] fx_px, fy_px, cx_px, cy_px) or its height ([camera] height_m)"
    )]
    NoParallax(String, f64),
    #[error("{0}: its calibration is not invertible (a degenerate homography)")]
    Degenerate(String),
    #[error("{0}")]
    Fit(#[from] HomographyError),
    #[error(
        "the frames are {got_w}x{got_h} px and the calibration was made for {want_w}x{want_h}: \
         calibrate again for this camera"
    )]
    ImageSize {
        got_w: usize,
        got_h: usize,
        want_w: u32,
        want_h: u32,
    },
}

/// The image to the floor, for one camera.
#[derive(Clone, Debug, PartialEq)]
pub struct FloorMap {
    /// From the image side (pixels, or the lens's normalised coordinates) to floor metres.
    to_floor: Homography,
    lens: Option<Intrinsics>,
    /// The camera's optical centre in the tank's frame, when it is known.
    camera_centre_m: Option<Vector3<f64>>,
    /// The image size the calibration is for.
    pub image_size_px: (u32, u32),
}

impl FloorMap {
    /// The map of a calibrated tank file.
    pub fn from_tank(tank: &TankFile) -> Result<Self, FloorError> {
        let name = tank.path.display().to_string();
        let cal = tank
            .calibration
            .ok_or_else(|| FloorError::NotCalibrated(name.clone()))?;
        Self::from_calibration(tank, &cal)
    }

    /// The map of `calibration` with the rest of `tank` (its lens, its camera's height).
    pub fn from_calibration(
        tank: &TankFile,
        calibration: &StoredCalibration,
    ) -> Result<Self, FloorError> {
        let name = tank.path.display().to_string();
        let h = calibration.homography;
        let to_floor = Homography(nalgebra::Matrix3::new(
            h[0][0], h[0][1], h[0][2], h[1][0], h[1][1], h[1][2], h[2][0], h[2][1], h[2][2],
        ));
        let from_floor = to_floor
            .inverse()
            .ok_or_else(|| FloorError::Degenerate(name.clone()))?;
        let lens = if calibration.normalised {
            tank.lens
        } else {
            None
        };
        let camera_centre_m = match (&lens, tank.camera_height_m) {
            // A calibrated lens: the camera's pose from the homography itself.
            (Some(_), _) => from_floor.camera_centre_from_floor_to_normalised(),
            // Its height measured: the point under it taken at the image's centre.
            (None, Some(height)) => {
                let (w, hgt) = calibration.image_size_px;
                let nadir = to_floor.apply(Vector2::new(f64::from(w) / 2.0, f64::from(hgt) / 2.0));
                Some(Vector3::new(nadir.x, nadir.y, height))
            }
            (None, None) => None,
        };
        if camera_centre_m.is_none() && tank.marker_height_m > 0.0 {
            return Err(FloorError::NoParallax(name, tank.marker_height_m));
        }
        Ok(Self {
            to_floor,
            lens,
            camera_centre_m,
            image_size_px: calibration.image_size_px,
        })
    }

    /// The image side of the homography for a pixel: the pixel, or its normalised coordinates
    /// with the distortion taken out.
    pub fn image_side(&self, pixel: Vector2<f64>) -> Vector2<f64> {
        match &self.lens {
            Some(l) => l.normalised(pixel),
            None => pixel,
        }
    }

    /// Where on the floor a pixel is seen, for a point `height_m` above the floor (0: on it).
    pub fn floor_point(&self, pixel: Vector2<f64>, height_m: f64) -> Vector2<f64> {
        let on_floor = self.to_floor.apply(self.image_side(pixel));
        match self.camera_centre_m {
            Some(c) if height_m > 0.0 => {
                let under = Vector2::new(c.x, c.y);
                under + (on_floor - under) * (1.0 - height_m / c.z)
            }
            _ => on_floor,
        }
    }

    /// The camera's optical centre, when known.
    pub fn camera_centre_m(&self) -> Option<Vector3<f64>> {
        self.camera_centre_m
    }

    /// The frame size must be the calibration's.
    pub fn check_image_size(&self, width: usize, height: usize) -> Result<(), FloorError> {
        let (w, h) = self.image_size_px;
        if (width, height) == (w as usize, h as usize) {
            Ok(())
        } else {
            Err(FloorError::ImageSize {
                got_w: width,
                got_h: height,
                want_w: w,
                want_h: h,
            })
        }
    }
}

/// A point in the image (pixels) and where it is on the floor (m).
pub type ImagePointOnFloor = (Vector2<f64>, Vector2<f64>);

/// Fewer than four of the tank file's corner tags were seen.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "{seen} of the tank file's corner tags are seen ({} missing: {}); tags seen: {}. Four are \
     needed: check the light and that they are in view, or give the points by hand",
    missing.len(),
    list(missing),
    list(found)
)]
pub struct TooFewCornerTags {
    pub seen: usize,
    pub missing: Vec<u32>,
    /// Every tag id in the frame.
    pub found: Vec<u32>,
}

fn list(ids: &[u32]) -> String {
    if ids.is_empty() {
        "none".into()
    } else {
        ids.iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The tank file's corner tags among `seen`, each with where it lies on the floor.
pub fn corner_tag_points(
    tank: &TankFile,
    seen: &[TagSighting],
) -> Result<Vec<ImagePointOnFloor>, TooFewCornerTags> {
    let mut pairs = vec![];
    let mut missing = vec![];
    for t in &tank.corner_tags {
        match seen.iter().find(|s| s.id == t.id) {
            Some(s) => pairs.push((s.centre_px, Vector2::new(t.x_m, t.y_m))),
            None => missing.push(t.id),
        }
    }
    if pairs.len() < 4 {
        return Err(TooFewCornerTags {
            seen: pairs.len(),
            missing,
            found: seen.iter().map(|s| s.id).collect(),
        });
    }
    Ok(pairs)
}

/// The calibration from image points seen on the floor and where they are on it: the homography
/// (of normalised coordinates with a lens) and its residual over the points.
pub fn calibrate(
    tank: &TankFile,
    pairs_px_m: &[ImagePointOnFloor],
    image_size_px: (u32, u32),
) -> Result<StoredCalibration, FloorError> {
    let lens = tank.lens;
    let image_side = |p: Vector2<f64>| match &lens {
        Some(l) => l.normalised(p),
        None => p,
    };
    let pairs: Vec<(Vector2<f64>, Vector2<f64>)> = pairs_px_m
        .iter()
        .map(|(px, m)| (image_side(*px), *m))
        .collect();
    let h = Homography::fit(&pairs)?;
    let rms = (pairs
        .iter()
        .map(|(i, m)| (h.apply(*i) - m).norm_squared())
        .sum::<f64>()
        / pairs.len() as f64)
        .sqrt();
    let m = h.0;
    Ok(StoredCalibration {
        homography: [
            [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
            [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
            [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
        ],
        normalised: lens.is_some(),
        image_size_px,
        rms_error_mm: Some(rms * 1e3),
    })
}
