//! The integrated state of docs/model.md section 6 and its time derivative.

use super::kinematics::Vec2;
use std::ops::{Add, Mul};

/// `(x, y, psi, x', y', psi', q_1, q_2, q_1', q_2', theta, b)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// Head centre of mass `c_0 = (x, y)`.
    pub head_m: Vec2,
    /// `psi`.
    pub heading_rad: f64,
    /// The head's centre-of-mass velocity.
    pub head_velocity_m_s: Vec2,
    /// `psi'`.
    pub heading_rate_rad_s: f64,
    /// Actual joint angles (the servos' outputs).
    pub joint_rad: [f64; 2],
    /// The joints' rates: a state of the torque-limited servo. The lag and ideal servos set the
    /// rate from the command alone; for them this integrates alongside and is not read.
    pub joint_rate_rad_s: [f64; 2],
    /// Gait phase, integrated from `2 pi f`.
    pub phase_rad: f64,
    /// Steering bias `b`, following its command with `tau_b`.
    pub bias_rad: f64,
}

impl State {
    /// At rest at the origin, heading +X, straight, phase 0, no bias.
    pub fn at_rest() -> Self {
        Self {
            head_m: Vec2::zeros(),
            heading_rad: 0.0,
            head_velocity_m_s: Vec2::zeros(),
            heading_rate_rad_s: 0.0,
            joint_rad: [0.0; 2],
            joint_rate_rad_s: [0.0; 2],
            phase_rad: 0.0,
            bias_rad: 0.0,
        }
    }

    /// `self + h * rate`.
    #[inline]
    pub fn advanced(&self, rate: &StateRate, h: f64) -> Self {
        Self {
            head_m: self.head_m + h * rate.head_velocity_m_s,
            heading_rad: self.heading_rad + h * rate.heading_rate_rad_s,
            head_velocity_m_s: self.head_velocity_m_s + h * rate.head_acceleration_m_s2,
            heading_rate_rad_s: self.heading_rate_rad_s + h * rate.heading_acceleration_rad_s2,
            joint_rad: [
                self.joint_rad[0] + h * rate.joint_rate_rad_s[0],
                self.joint_rad[1] + h * rate.joint_rate_rad_s[1],
            ],
            joint_rate_rad_s: [
                self.joint_rate_rad_s[0] + h * rate.joint_acceleration_rad_s2[0],
                self.joint_rate_rad_s[1] + h * rate.joint_acceleration_rad_s2[1],
            ],
            phase_rad: self.phase_rad + h * rate.phase_rate_rad_s,
            bias_rad: self.bias_rad + h * rate.bias_rate_rad_s,
        }
    }
}

/// The time derivative of [`State`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StateRate {
    /// `x', y'`.
    pub head_velocity_m_s: Vec2,
    /// `psi'`.
    pub heading_rate_rad_s: f64,
    /// `x'', y''`.
    pub head_acceleration_m_s2: Vec2,
    /// `psi''`.
    pub heading_acceleration_rad_s2: f64,
    /// `q_1', q_2'`.
    pub joint_rate_rad_s: [f64; 2],
    /// `q_1'', q_2''`.
    pub joint_acceleration_rad_s2: [f64; 2],
    /// `theta' = 2 pi f`.
    pub phase_rate_rad_s: f64,
    /// `b' = (b_cmd - b) / tau_b`.
    pub bias_rate_rad_s: f64,
}

impl Add for StateRate {
    type Output = StateRate;
    #[inline]
    fn add(self, o: StateRate) -> StateRate {
        StateRate {
            head_velocity_m_s: self.head_velocity_m_s + o.head_velocity_m_s,
            heading_rate_rad_s: self.heading_rate_rad_s + o.heading_rate_rad_s,
            head_acceleration_m_s2: self.head_acceleration_m_s2 + o.head_acceleration_m_s2,
            heading_acceleration_rad_s2: self.heading_acceleration_rad_s2
                + o.heading_acceleration_rad_s2,
            joint_rate_rad_s: [
                self.joint_rate_rad_s[0] + o.joint_rate_rad_s[0],
                self.joint_rate_rad_s[1] + o.joint_rate_rad_s[1],
            ],
            joint_acceleration_rad_s2: [
                self.joint_acceleration_rad_s2[0] + o.joint_acceleration_rad_s2[0],
                self.joint_acceleration_rad_s2[1] + o.joint_acceleration_rad_s2[1],
            ],
            phase_rate_rad_s: self.phase_rate_rad_s + o.phase_rate_rad_s,
            bias_rate_rad_s: self.bias_rate_rad_s + o.bias_rate_rad_s,
        }
    }
}

impl Mul<f64> for StateRate {
    type Output = StateRate;
    #[inline]
    fn mul(self, k: f64) -> StateRate {
        StateRate {
            head_velocity_m_s: self.head_velocity_m_s * k,
            heading_rate_rad_s: self.heading_rate_rad_s * k,
            head_acceleration_m_s2: self.head_acceleration_m_s2 * k,
            heading_acceleration_rad_s2: self.heading_acceleration_rad_s2 * k,
            joint_rate_rad_s: self.joint_rate_rad_s.map(|x| x * k),
            joint_acceleration_rad_s2: self.joint_acceleration_rad_s2.map(|x| x * k),
            phase_rate_rad_s: self.phase_rate_rad_s * k,
            bias_rate_rad_s: self.bias_rate_rad_s * k,
        }
    }
}
