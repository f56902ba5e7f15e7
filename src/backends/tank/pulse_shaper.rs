//! From joint commands to the pulses the board is sent: calibrated, never outside the
//! calibration nor the limits the board announced, never faster than the servo's top speed; at
//! once to neutral on an E-STOP; raw pulses while calibrating. Pure: no port, no clock.

use crate::config::ServoCalibration;
use crate::control::Safety;
use crate::protocol::{JointLimits, SERVO_PULSE_MAX_US, SERVO_PULSE_MIN_US};

/// The pulses of the last tick, moved toward each tick's targets.
#[derive(Clone, Debug, PartialEq)]
pub struct PulseShaper {
    calibration: [ServoCalibration; 2],
    /// Servo top speed, rad/s.
    max_rate_rad_s: f64,
    /// The pulses the board takes, from its HELLO. The board clamps to them itself; holding the
    /// host inside them too means the host never believes in a pulse the servo did not get.
    board_us: [(f64, f64); 2],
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
            board_us: [(SERVO_PULSE_MIN_US, SERVO_PULSE_MAX_US); 2],
        }
    }

    /// Holds every pulse inside the board's announced limits as well as the calibration. Returns
    /// a warning per joint whose calibration reaches outside the board's limits; an error when
    /// the two do not overlap at all (no pulse would be right).
    pub fn hold_to_board(&mut self, board: &[JointLimits]) -> Result<Vec<String>, String> {
        let mut warnings = vec![];
        for (j, (c, b)) in self.calibration.iter().zip(board).enumerate() {
            let (b_min, b_max) = (f64::from(b.min_us), f64::from(b.max_us));
            let (lo, hi) = (c.min_us.max(b_min), c.max_us.min(b_max));
            if lo > hi {
                return Err(format!(
                    "joint {}: the fish file's calibration ({:.0}-{:.0} us) and the board's limits ({}-{} us) do not overlap",
                    j + 1,
                    c.min_us,
                    c.max_us,
                    b.min_us,
                    b.max_us
                ));
            }
            if c.min_us < b_min || c.max_us > b_max {
                warnings.push(format!(
                    "joint {}: the calibration allows {:.0}-{:.0} us, the board only {}-{} us: pulses held to {lo:.0}-{hi:.0} us",
                    j + 1,
                    c.min_us,
                    c.max_us,
                    b.min_us,
                    b.max_us
                ));
            }
            self.board_us[j] = (b_min, b_max);
        }
        Ok(warnings)
    }

    /// Every joint's pulse is at its calibrated neutral.
    pub fn at_neutral(&self) -> bool {
        (0..2).all(|j| {
            let (c, (b_min, b_max)) = (self.calibration[j], self.board_us[j]);
            let neutral = c.center_us.clamp(c.min_us.max(b_min), c.max_us.min(b_max));
            (self.pulses_us[j] - neutral).abs() < 1e-6
        })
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
            let (b_min, b_max) = self.board_us[j];
            let target = match (armed, jog_us) {
                // Calibration jogs in raw pulses, inside what any hobby servo takes and the
                // board accepts.
                (true, Some(jog)) => jog[j]
                    .clamp(SERVO_PULSE_MIN_US, SERVO_PULSE_MAX_US)
                    .clamp(b_min, b_max),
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
                next.clamp(b_min, b_max)
            } else {
                next.clamp(c.min_us.max(b_min), c.max_us.min(b_max))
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

    fn board(min_us: u16, max_us: u16) -> Vec<JointLimits> {
        vec![
            JointLimits {
                min_us,
                max_us,
                neutral_us: 1500,
            };
            2
        ]
    }

    #[test]
    fn pulses_stay_inside_the_board_limits_and_the_calibration_both() {
        let mut s = shaper();
        let warnings = s.hold_to_board(&board(1300, 1700)).unwrap();
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert!(warnings[0].contains("1300-1700"), "{warnings:?}");
        for _ in 0..100 {
            s.step([1.5, -1.5], None, Safety::Armed, 0.02);
        }
        assert_eq!(s.pulses_us, [1700.0, 1300.0]);
        for _ in 0..100 {
            s.step([0.0; 2], Some([2400.0, 100.0]), Safety::Armed, 0.02);
        }
        assert_eq!(s.pulses_us, [1700.0, 1300.0], "jogs too");
        // A board wider than the calibration: no warning, the calibration holds.
        let mut s = shaper();
        assert!(s.hold_to_board(&board(500, 2500)).unwrap().is_empty());
        for _ in 0..100 {
            s.step([1.5, -1.5], None, Safety::Armed, 0.02);
        }
        assert_eq!(s.pulses_us, [2100.0, 900.0]);
        // No overlap at all is refused.
        let err = shaper().hold_to_board(&board(2200, 2400)).unwrap_err();
        assert!(err.contains("do not overlap"), "{err}");
    }
}
