//! A camera above the tank: a pinhole with radial lens distortion, at a position and attitude in
//! the tank's frame (`X`, `Y` on the floor in metres, `Z` up). Used to render the synthetic
//! camera's frames and, when the tank file gives the intrinsics, to take the distortion out of
//! detected points.
//!
//! The camera frame is `x` right, `y` down, `z` along the optical axis; a pixel is
//! `u = fx x_d + cx`, `v = fy y_d + cy` with `(x_d, y_d) = (1 + k1 r^2 + k2 r^4) (x, y)` of the
//! normalised point `(x, y) = (x_c / z_c, y_c / z_c)` (Brown's radial model, as OpenCV's first two
//! coefficients).

use nalgebra::{Matrix3, Vector2, Vector3};

/// Focal lengths, principal point and radial distortion, in pixels: the tank file's lens, one
/// type for the file and the camera model.
pub use crate::config::tank_file::LensSpec as Intrinsics;

impl Intrinsics {
    /// The pixel of the normalised point `(x, y)`, distorted.
    pub fn pixel(&self, normalised: Vector2<f64>) -> Vector2<f64> {
        let r2 = normalised.norm_squared();
        let d = normalised * (1.0 + self.k1 * r2 + self.k2 * r2 * r2);
        Vector2::new(self.fx_px * d.x + self.cx_px, self.fy_px * d.y + self.cy_px)
    }

    /// The normalised point of a pixel, the distortion taken out (fixed-point iteration: the
    /// distortion of a real lens over its image converges in a few steps).
    pub fn normalised(&self, pixel: Vector2<f64>) -> Vector2<f64> {
        let d = Vector2::new(
            (pixel.x - self.cx_px) / self.fx_px,
            (pixel.y - self.cy_px) / self.fy_px,
        );
        let mut p = d;
        for _ in 0..20 {
            let r2 = p.norm_squared();
            let next = d / (1.0 + self.k1 * r2 + self.k2 * r2 * r2);
            if (next - p).norm() < 1e-14 {
                return next;
            }
            p = next;
        }
        p
    }

    /// The same lens without distortion.
    pub fn undistorted(&self) -> Self {
        Self {
            k1: 0.0,
            k2: 0.0,
            ..*self
        }
    }
}

/// A camera: its lens and where it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub intrinsics: Intrinsics,
    /// The optical centre in the tank's frame (m).
    pub centre_m: Vector3<f64>,
    /// Rotation from the tank's frame to the camera's.
    pub rotation: Matrix3<f64>,
}

impl Camera {
    /// A camera `height_m` above the point `(x_m, y_m)` of the floor looking straight down,
    /// image right along `+X` turned by `yaw_rad` (image up along `+Y` at no yaw), tilted by
    /// `tilt_rad` about the image's horizontal axis.
    pub fn overhead(
        intrinsics: Intrinsics,
        x_m: f64,
        y_m: f64,
        height_m: f64,
        yaw_rad: f64,
        tilt_rad: f64,
    ) -> Self {
        // Looking down: x_c = +X, y_c = -Y, z_c = -Z, then the yaw about the vertical and the tilt.
        let down = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
        let (s, c) = yaw_rad.sin_cos();
        let yaw = Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0);
        let (st, ct) = tilt_rad.sin_cos();
        let tilt = Matrix3::new(1.0, 0.0, 0.0, 0.0, ct, -st, 0.0, st, ct);
        Self {
            intrinsics,
            centre_m: Vector3::new(x_m, y_m, height_m),
            rotation: tilt * down * yaw,
        }
    }

    /// The pixel where the point `p` of the tank's frame is seen; `None` behind the camera.
    pub fn project(&self, p: Vector3<f64>) -> Option<Vector2<f64>> {
        let c = self.rotation * (p - self.centre_m);
        (c.z > 1e-9).then(|| self.intrinsics.pixel(Vector2::new(c.x / c.z, c.y / c.z)))
    }

    /// Where the ray through `pixel` meets the horizontal plane at height `z_m`.
    pub fn on_plane(&self, pixel: Vector2<f64>, z_m: f64) -> Option<Vector2<f64>> {
        let n = self.intrinsics.normalised(pixel);
        let ray = self.rotation.transpose() * Vector3::new(n.x, n.y, 1.0);
        if ray.z.abs() < 1e-12 {
            return None;
        }
        let t = (z_m - self.centre_m.z) / ray.z;
        (t > 0.0).then(|| {
            let p = self.centre_m + ray * t;
            Vector2::new(p.x, p.y)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lens() -> Intrinsics {
        Intrinsics {
            fx_px: 1875.0,
            fy_px: 1875.0,
            cx_px: 960.0,
            cy_px: 540.0,
            k1: -0.08,
            k2: 0.01,
        }
    }

    #[test]
    fn a_point_projected_comes_back_from_its_pixel() {
        let cam = Camera::overhead(lens(), 0.3, -0.1, 1.5, 0.2, 0.03);
        for (x, y, z) in [
            (0.0, 0.0, 0.0),
            (0.7, 0.4, 0.0),
            (-0.5, 0.3, 0.05),
            (0.2, -0.35, 0.12),
        ] {
            let px = cam.project(Vector3::new(x, y, z)).unwrap();
            let back = cam.on_plane(px, z).unwrap();
            assert!(
                (back - Vector2::new(x, y)).norm() < 1e-9,
                "{x} {y} {z}: {back:?}"
            );
        }
    }

    #[test]
    fn looking_down_the_image_is_not_mirrored() {
        let cam = Camera::overhead(lens().undistorted(), 0.0, 0.0, 1.5, 0.0, 0.0);
        let centre = cam.project(Vector3::zeros()).unwrap();
        let east = cam.project(Vector3::new(0.1, 0.0, 0.0)).unwrap();
        let north = cam.project(Vector3::new(0.0, 0.1, 0.0)).unwrap();
        assert!((centre - Vector2::new(960.0, 540.0)).norm() < 1e-9);
        assert!(east.x > centre.x && (east.y - centre.y).abs() < 1e-9);
        assert!(north.y < centre.y && (north.x - centre.x).abs() < 1e-9);
        // 0.1 m at 1.5 m with f = 1875 px: 125 px.
        assert!((east.x - centre.x - 125.0).abs() < 1e-9);
    }
}
