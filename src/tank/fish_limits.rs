//! What a board is told, and emulates, from the fish file: each joint's pulse limits and neutral
//! from the servo calibration, and the servo's top speed in pulse units.

use crate::config::FishFile;
use crate::protocol::JointLimits;

/// The board's limits from the fish file's calibration.
pub fn board_limits(file: &FishFile) -> Vec<JointLimits> {
    file.calibration
        .iter()
        .map(|c| JointLimits {
            min_us: c.min_us.round() as u16,
            max_us: c.max_us.round() as u16,
            neutral_us: c.center_us.round() as u16,
        })
        .collect()
}

/// The servo's top speed in pulse units.
pub fn servo_rate_us_per_s(file: &FishFile) -> f64 {
    file.fish.servo.max_rate_rad_s * file.calibration[0].us_per_rad.abs()
}
