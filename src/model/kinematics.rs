//! Positions and velocities of the three links (docs/model.md section 1), relative to the head's
//! centre of mass `c_0` so that moments stay well conditioned however far the fish swims.

use nalgebra::Vector2;

/// A point or a vector in the plane, in metres (or its time derivative).
pub type Vec2 = Vector2<f64>;

/// 2D cross product `a x b = a_x b_y - a_y b_x`.
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// `a` rotated by +90 degrees.
#[inline]
pub fn perp(a: Vec2) -> Vec2 {
    Vec2::new(-a.y, a.x)
}

/// The rigid-body configuration and velocity: head pose, joint angles and their rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Head centre of mass `c_0` in the world.
    pub head_m: Vec2,
    /// `psi`.
    pub heading_rad: f64,
    /// The head's centre-of-mass velocity.
    pub head_velocity_m_s: Vec2,
    /// `psi'`.
    pub heading_rate_rad_s: f64,
    /// `q_1, q_2`.
    pub joint_rad: [f64; 2],
    /// `q_1', q_2'`.
    pub joint_rate_rad_s: [f64; 2],
}

/// One link's frame and motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkMotion {
    /// Absolute angle `phi_i`.
    pub angle_rad: f64,
    /// `w_i = phi_i'`.
    pub angular_rate_rad_s: f64,
    /// Forward unit vector `e_i` (toward the head).
    pub forward: Vec2,
    /// Left unit vector `n_i`.
    pub left: Vec2,
    /// Centre of mass relative to `c_0`.
    pub centre_m: Vec2,
    /// Velocity of the centre of mass.
    pub velocity_m_s: Vec2,
}

/// The whole chain at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chain {
    /// The head's centre of mass.
    pub head_m: Vec2,
    /// Each link's motion.
    pub links: [LinkMotion; 3],
    /// Joints 1 and 2 relative to `c_0`.
    pub joints_m: [Vec2; 2],
    /// Tail tip `p_T` relative to `c_0`.
    pub tail_tip_m: Vec2,
    /// `p_T'`.
    pub tail_tip_velocity_m_s: Vec2,
}

impl Chain {
    /// The chain of links of `lengths_m` in `pose`.
    pub fn new(lengths_m: [f64; 3], pose: &Pose) -> Self {
        let [l0, l1, l2] = lengths_m;
        let [q1, q2] = pose.joint_rad;
        let [dq1, dq2] = pose.joint_rate_rad_s;
        let angles = [
            pose.heading_rad,
            pose.heading_rad + q1,
            pose.heading_rad + q1 + q2,
        ];
        let rates = [
            pose.heading_rate_rad_s,
            pose.heading_rate_rad_s + dq1,
            pose.heading_rate_rad_s + dq1 + dq2,
        ];
        let frame = |i: usize| {
            let (s, c) = angles[i].sin_cos();
            (Vec2::new(c, s), Vec2::new(-s, c))
        };
        let (e0, n0) = frame(0);
        let (e1, n1) = frame(1);
        let (e2, n2) = frame(2);
        let v0 = pose.head_velocity_m_s;
        // Each point behind c0 is c0 - sum(d_k e_k); its velocity is v0 - sum(d_k w_k n_k).
        let j1 = -0.5 * l0 * e0;
        let vj1 = v0 - 0.5 * l0 * rates[0] * n0;
        let c1 = j1 - 0.5 * l1 * e1;
        let v1 = vj1 - 0.5 * l1 * rates[1] * n1;
        let j2 = j1 - l1 * e1;
        let vj2 = vj1 - l1 * rates[1] * n1;
        let c2 = j2 - 0.5 * l2 * e2;
        let v2 = vj2 - 0.5 * l2 * rates[2] * n2;
        let tip = j2 - l2 * e2;
        let v_tip = vj2 - l2 * rates[2] * n2;
        let link = |i: usize, forward, left, centre_m, velocity_m_s| LinkMotion {
            angle_rad: angles[i],
            angular_rate_rad_s: rates[i],
            forward,
            left,
            centre_m,
            velocity_m_s,
        };
        Self {
            head_m: pose.head_m,
            links: [
                link(0, e0, n0, Vec2::zeros(), v0),
                link(1, e1, n1, c1, v1),
                link(2, e2, n2, c2, v2),
            ],
            joints_m: [j1, j2],
            tail_tip_m: tip,
            tail_tip_velocity_m_s: v_tip,
        }
    }

    /// A link's centre of mass in the world frame.
    pub fn link_centre_world_m(&self, i: usize) -> Vec2 {
        self.head_m + self.links[i].centre_m
    }

    /// `p_T` in the world frame.
    pub fn tail_tip_world_m(&self) -> Vec2 {
        self.head_m + self.tail_tip_m
    }

    /// The polyline head tip, joint 1, joint 2, tail tip in the world frame.
    pub fn outline_world_m(&self) -> [Vec2; 4] {
        // Joint 1 is half the head's length behind `c_0`; the nose as far ahead.
        let nose = self.head_m - self.joints_m[0];
        [
            nose,
            self.head_m + self.joints_m[0],
            self.head_m + self.joints_m[1],
            self.tail_tip_world_m(),
        ]
    }
}
