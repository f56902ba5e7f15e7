//! From joint commands to the pulses the board is sent: calibrated, never outside the
//! calibration, never faster than the servo's top speed; at once to neutral on an E-STOP; raw
//! pulses while calibrating. Pure: no port, no clock.

use crate::config::ServoCalibration;
use crate::control::Safety;
use crate::protocol::{SERVO_PULSE_MAX_US, SERVO_PULSE_MIN_US};

/// The pulses of the last tick, moved toward each tick's targets.
#[derive(Clone, Debug, PartialEq)]
pub struct PulseShaper {
    calibration: [ServoCalibration; 2],
    /// Servo top speed, rad/s.
    max_rate_rad_s: f64,
    pub pulses_us: [f64; 2],
}

/// One tick's pulses, and whether the rate limit held a joint back from its target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shaped {
    pub pulses_us: [f64; 2],
    pub rate_limited: [bool; 2],
}

impl PulseShaper {
    /// Starts at each joint's neutral.
    pub fn new(calibration: [ServoCalibration; 2], max_rate_rad_s: f64) -> Self {
        Self {
            pulses_us: calibration.map(|c| c.center_us),
            calibration,
            max_rate_rad_s,
        }
    }

    /// The pulses for this tick: joint angles `q_rad` when armed, raw `jog_us` while
    /// calibrating (armed), neutral otherwise.
    pub fn step(
        &mut self,
        q_rad: [f64; 2],
        jog_us: Option<[f64; 2]>,
        safety: Safety,
        dt_s: f64,
    ) -> Shaped {
        let armed = safety == Safety::Armed;
        let mut rate_limited = [false; 2];
        for j in 0..2 {
            let c = self.calibration[j];
            let target = match (armed, jog_us) {
                // Calibration jogs in raw pulses, inside what any hobby servo takes; the board
                // clamps again to its own limits.
                (true, Some(jog)) => jog[j].clamp(SERVO_PULSE_MIN_US, SERVO_PULSE_MAX_US),
                (true, None) => c.pulse_us(q_rad[j]),
                (false, _) => c.center_us,
            };
            let step = if safety == Safety::EStopped {
                f64::INFINITY
            } else {
                self.max_rate_rad_s * c.us_per_rad.abs() * dt_s
            };
            let wanted = target - self.pulses_us[j];
            rate_limited[j] = wanted.abs() > step + 1e-9;
            let next = self.pulses_us[j] + wanted.clamp(-step, step);
            self.pulses_us[j] = if jog_us.is_some() && armed {
                next
            } else {
                next.clamp(c.min_us, c.max_us)
            };
        }
        Shaped {
            pulses_us: self.pulses_us,
            rate_limited,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shaper() -> PulseShaper {
        let c = ServoCalibration {
            center_us: 1500.0,
            us_per_rad: 545.7,
            min_us: 900.0,
            max_us: 2100.0,
        };
        PulseShaper::new([c, c], 5.24)
    }

    #[test]
    fn pulses_move_at_most_the_servo_speed_and_stay_in_the_calibration() {
        let mut s = shaper();
        let per_tick = 5.24 * 545.7 * 0.02;
        let out = s.step([1.5, -1.5], None, Safety::Armed, 0.02);
        assert!(
            (out.pulses_us[0] - (1500.0 + per_tick)).abs() < 1e-9,
            "{out:?}"
        );
        assert_eq!(out.rate_limited, [true, true]);
        for _ in 0..100 {
            s.step([1.5, -1.5], None, Safety::Armed, 0.02);
        }
        assert_eq!(s.pulses_us, [2100.0, 900.0]);
    }

    #[test]
    fn e_stop_is_neutral_at_once_and_disarm_ramps() {
        let mut s = shaper();
        for _ in 0..100 {
            s.step([0.5, 0.5], None, Safety::Armed, 0.02);
        }
        let mut d = s.clone();
        assert_eq!(
            s.step([0.5, 0.5], None, Safety::EStopped, 0.02).pulses_us,
            [1500.0; 2]
        );
        let ramped = d.step([0.5, 0.5], None, Safety::Disarmed, 0.02);
        assert!(
            ramped.pulses_us[0] > 1500.0 && ramped.rate_limited[0],
            "{ramped:?}"
        );
    }

    #[test]
    fn jogs_go_beyond_the_calibration_but_not_the_servo_range() {
        let mut s = shaper();
        for _ in 0..200 {
            s.step([0.0; 2], Some([2400.0, 100.0]), Safety::Armed, 0.02);
        }
        assert_eq!(s.pulses_us, [2400.0, SERVO_PULSE_MIN_US]);
    }
}
