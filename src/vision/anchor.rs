//! Where the predicted fish is on the tank's floor. The simulator's (or at the tank, the
//! prediction's) world starts wherever the model started; the camera measures in the tank's
//! frame. An anchor is the rigid move of the one onto the other that puts the predicted head
//! on the measured head, pointing the same way, at one moment: from there on, the gap between
//! them is the model's error.

use nalgebra::Vector2;

/// A rotation and a shift from the predicted world to the tank's floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    /// Where the predicted world's origin is on the floor (m).
    pub origin_m: Vector2<f64>,
    /// How far the predicted world is turned on the floor, counter-clockwise (rad).
    pub yaw_rad: f64,
}

/// A fish's head link on a plane: its centre (m) and heading (rad, counter-clockwise from +X).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadPose {
    pub centre_m: Vector2<f64>,
    pub heading_rad: f64,
}

impl Anchor {
    /// The move that puts `predicted` on `measured`.
    pub fn aligning(predicted: HeadPose, measured: HeadPose) -> Self {
        let yaw_rad = measured.heading_rad - predicted.heading_rad;
        let origin_m = measured.centre_m - rotate(predicted.centre_m, yaw_rad);
        Self { origin_m, yaw_rad }
    }

    /// A point of the predicted world on the floor.
    pub fn to_floor(&self, world_m: Vector2<f64>) -> Vector2<f64> {
        self.origin_m + rotate(world_m, self.yaw_rad)
    }

    /// A heading of the predicted world on the floor.
    pub fn heading_on_floor(&self, world_rad: f64) -> f64 {
        crate::model::angle::wrap_angle(world_rad + self.yaw_rad)
    }
}

fn rotate(v: Vector2<f64>, angle_rad: f64) -> Vector2<f64> {
    let (s, c) = angle_rad.sin_cos();
    Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_predicted_head_lands_on_the_measured_one_and_the_rest_follows_rigidly() {
        let predicted = HeadPose {
            centre_m: Vector2::new(2.0, -1.0),
            heading_rad: 0.3,
        };
        let measured = HeadPose {
            centre_m: Vector2::new(0.5, 0.4),
            heading_rad: 1.9,
        };
        let a = Anchor::aligning(predicted, measured);
        assert!((a.to_floor(predicted.centre_m) - measured.centre_m).norm() < 1e-12);
        assert!((a.heading_on_floor(0.3) - 1.9).abs() < 1e-12);
        // A point 1 m ahead of the predicted head is 1 m ahead of the measured one.
        let ahead = predicted.centre_m + Vector2::new(0.3f64.cos(), 0.3f64.sin());
        let expected = measured.centre_m + Vector2::new(1.9f64.cos(), 1.9f64.sin());
        assert!((a.to_floor(ahead) - expected).norm() < 1e-12);
    }
}
