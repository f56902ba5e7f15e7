//! Joint commands in time: the gait's angles minus the steering bias, clamped to the joint limit,
//! with their first and second time derivatives.

use super::gait::GaitShape;

/// Commanded joint angles `q_jc` and their time derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointCommand {
    /// `q_jc`, each joint's commanded angle.
    pub angle_rad: [f64; 2],
    /// `q_jc'`.
    pub rate_rad_s: [f64; 2],
    /// `q_jc''`.
    pub acceleration_rad_s2: [f64; 2],
    /// Whether the joint limit cut the command.
    pub clamped: [bool; 2],
}

/// The commands at phase `theta_rad` advancing at `theta_rate_rad_s` (`2 pi f`), with the bias and
/// its first two derivatives. `theta'' = 0`: the frequency is held within a step.
#[inline]
pub fn joint_command(
    shape: &GaitShape,
    theta_rad: f64,
    theta_rate_rad_s: f64,
    bias: [f64; 3],
    joint_limit_rad: f64,
) -> JointCommand {
    let q = shape.joint_angles(theta_rad);
    let [b, b_dot, b_ddot] = bias;
    let mut out = JointCommand::default();
    for j in 0..2 {
        let angle = q[j].v - b;
        if angle.abs() > joint_limit_rad {
            out.angle_rad[j] = joint_limit_rad.copysign(angle);
            out.clamped[j] = true;
        } else {
            out.angle_rad[j] = angle;
            out.rate_rad_s[j] = q[j].d * theta_rate_rad_s - b_dot;
            out.acceleration_rad_s2[j] = q[j].dd * theta_rate_rad_s * theta_rate_rad_s - b_ddot;
        }
    }
    out
}
