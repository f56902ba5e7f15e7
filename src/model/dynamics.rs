//! Chain dynamics with added mass (docs/model.md section 4): the head's accelerations from the
//! momentum balance of the whole chain, and the joint torques from the links behind each joint.
//!
//! The moment balance is written about the head's centre of mass `c_0` rather than the world
//! origin. The two are the same equations (the origin form minus `c_0 x` the force balance), but
//! about `c_0` no term grows with the distance swum, so nothing cancels catastrophically far from
//! the start.

use super::fish::Fish;
use super::hydro::ExternalLoads;
use super::kinematics::{Chain, Vec2, cross, perp};
use nalgebra::{Matrix3, Vector3};

/// Mass properties per link, computed once from the fish.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassConstants {
    /// Each link's mass `m_i`.
    pub mass_kg: [f64; 3],
    /// Sideways added mass `mu_i`.
    pub added_mass_kg: [f64; 3],
    /// `J_i + mu_i l_i^2 / 12`.
    pub inertia_kg_m2: [f64; 3],
    /// Each link's length `l_i`.
    pub lengths_m: [f64; 3],
}

impl MassConstants {
    /// The constants of `fish` (added masses, augmented inertias).
    pub fn new(fish: &Fish) -> Self {
        Self {
            mass_kg: fish.links.map(|l| l.mass_kg),
            added_mass_kg: [0, 1, 2].map(|i| fish.added_mass_kg(i)),
            inertia_kg_m2: [0, 1, 2].map(|i| fish.augmented_inertia_kg_m2(i)),
            lengths_m: fish.links.map(|l| l.length_m),
        }
    }

    /// `M_i w = m_i w + mu_i (n_i . w) n_i`: the fluid-augmented mass applied to a vector.
    #[inline]
    fn apply_mass(&self, i: usize, left: Vec2, w: Vec2) -> Vec2 {
        self.mass_kg[i] * w + self.added_mass_kg[i] * left.dot(&w) * left
    }

    /// Fluid-augmented momentum `P_i = m_i v_i + mu_i (v_i . n_i) n_i`.
    #[inline]
    pub fn momentum(&self, i: usize, chain: &Chain) -> Vec2 {
        let link = &chain.links[i];
        self.apply_mass(i, link.left, link.velocity_m_s)
    }
}

/// The solved accelerations, and everything the torques need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accelerations {
    /// `c_0''`.
    pub head_m_s2: Vec2,
    /// `psi''`.
    pub heading_rad_s2: f64,
    /// `P_i'` for each link.
    pub momentum_rate_n: [Vec2; 3],
    /// `w_i'` for each link.
    pub angular_rad_s2: [f64; 3],
}

impl Accelerations {
    /// The accelerations with the joints' accelerations moved by `delta`, from these (solved at
    /// joint accelerations `d`) and those solved at `d + e_1` and `d + e_2`: every field is
    /// affine in the joint accelerations, so no further solve is needed.
    pub fn shifted(&self, at_e1: &Self, at_e2: &Self, delta: [f64; 2]) -> Self {
        let v = |b: Vec2, x: Vec2, y: Vec2| b + delta[0] * (x - b) + delta[1] * (y - b);
        let f = |b: f64, x: f64, y: f64| b + delta[0] * (x - b) + delta[1] * (y - b);
        Self {
            head_m_s2: v(self.head_m_s2, at_e1.head_m_s2, at_e2.head_m_s2),
            heading_rad_s2: f(
                self.heading_rad_s2,
                at_e1.heading_rad_s2,
                at_e2.heading_rad_s2,
            ),
            momentum_rate_n: [0, 1, 2].map(|i| {
                v(
                    self.momentum_rate_n[i],
                    at_e1.momentum_rate_n[i],
                    at_e2.momentum_rate_n[i],
                )
            }),
            angular_rad_s2: [0, 1, 2].map(|i| {
                f(
                    self.angular_rad_s2[i],
                    at_e1.angular_rad_s2[i],
                    at_e2.angular_rad_s2[i],
                )
            }),
        }
    }
}

/// Solves the three balance equations for `(x'', y'', psi'')` given the joint accelerations.
#[inline]
pub fn solve(
    mass: &MassConstants,
    chain: &Chain,
    joint_acceleration_rad_s2: [f64; 2],
    loads: &ExternalLoads,
) -> Accelerations {
    let [l0, l1, l2] = mass.lengths_m;
    let [q1dd, q2dd] = joint_acceleration_rad_s2;
    // Relative angular accelerations of the links (alpha_i = psi'' + rel_i).
    let rel = [0.0, q1dd, q1dd + q2dd];
    // a_i = a_0 + psi'' perp(r_i) + known_i; known_i collects the joint accelerations and the
    // centripetal terms along the chain: a point c0 - sum d_k e_k has acceleration
    // a_0 - sum d_k (alpha_k n_k - w_k^2 e_k).
    let term = |k: usize, d: f64| {
        let link = &chain.links[k];
        -d * (rel[k] * link.left - link.angular_rate_rad_s * link.angular_rate_rad_s * link.forward)
    };
    let known_j1 = term(0, 0.5 * l0);
    let known_j2 = known_j1 + term(1, l1);
    let known = [
        Vec2::zeros(),
        known_j1 + term(1, 0.5 * l1),
        known_j2 + term(2, 0.5 * l2),
    ];

    // The balance matrix is symmetric: with g_i = perp(r_i), the moment row of link i is
    // r_i x (M_i w) = g_i . (M_i w) = (M_i g_i) . w, the transpose of its force column.
    let total_mass: f64 = mass.mass_kg.iter().sum();
    let (mut sxx, mut sxy, mut syy) = (total_mass, 0.0, total_mass);
    let mut coupling = Vec2::zeros();
    let mut rotational = 0.0;
    let force = loads.total_force_n();
    let mut rhs = Vector3::new(force.x, force.y, loads.total_moment_n_m());
    let mut fixed_part = [Vec2::zeros(); 3];
    for i in 0..3 {
        let link = &chain.links[i];
        let (n, e, w, v, r) = (
            link.left,
            link.forward,
            link.angular_rate_rad_s,
            link.velocity_m_s,
            link.centre_m,
        );
        let mu = mass.added_mass_kg[i];
        sxx += mu * n.x * n.x;
        sxy += mu * n.x * n.y;
        syy += mu * n.y * n.y;
        let g = perp(r);
        let mg = mass.apply_mass(i, n, g);
        coupling += mg;
        rotational += g.dot(&mg) + mass.inertia_kg_m2[i];
        // The part of P_i' that does not depend on the unknowns: M_i known_i plus
        // mu_i [(v . n') n + (v . n) n'] with n' = -w e.
        let vn = v.dot(&n);
        let fixed = mass.apply_mass(i, n, known[i]) - mu * w * (v.dot(&e) * n + vn * e);
        fixed_part[i] = fixed;
        // v x P = v x (m v + mu (v . n) n) = mu (v . n) (v x n).
        let munk = mu * vn * cross(v, n);
        rhs.x -= fixed.x;
        rhs.y -= fixed.y;
        rhs.z -= cross(r, fixed) + munk + mass.inertia_kg_m2[i] * rel[i];
    }
    let a = Matrix3::new(
        sxx, sxy, coupling.x, //
        sxy, syy, coupling.y, //
        coupling.x, coupling.y, rotational,
    );
    let u = solve3(&a, &rhs);
    let head = Vec2::new(u.x, u.y);
    let psi_dd = u.z;
    let mut momentum_rate_n = fixed_part;
    for (i, p) in momentum_rate_n.iter_mut().enumerate() {
        let link = &chain.links[i];
        *p += mass.apply_mass(i, link.left, head + psi_dd * perp(link.centre_m));
    }
    Accelerations {
        head_m_s2: head,
        heading_rad_s2: psi_dd,
        momentum_rate_n,
        angular_rad_s2: [psi_dd, psi_dd + rel[1], psi_dd + rel[2]],
    }
}

/// `a u = rhs` by Cramer's rule: the matrix is the chain's fluid-augmented mass matrix,
/// symmetric positive definite and well conditioned, so no pivoting is needed, and the closed
/// form is several times cheaper than a general LU on the hot path.
#[inline]
fn solve3(a: &Matrix3<f64>, rhs: &Vector3<f64>) -> Vector3<f64> {
    let c0 = a.column(1).cross(&a.column(2));
    let c1 = a.column(2).cross(&a.column(0));
    let c2 = a.column(0).cross(&a.column(1));
    let det = a.column(0).dot(&c0);
    Vector3::new(c0.dot(rhs), c1.dot(rhs), c2.dot(rhs)) / det
}

/// Joint torques `tau_1, tau_2` (front link on rear link, counter-clockwise positive): the rate of
/// change of the angular momentum of the links behind each joint about it, less the external
/// moments on them about it.
pub fn joint_torques(
    mass: &MassConstants,
    chain: &Chain,
    acc: &Accelerations,
    loads: &ExternalLoads,
) -> [f64; 2] {
    let per_link = |i: usize, about: Vec2| {
        let link = &chain.links[i];
        let p = mass.momentum(i, chain);
        let inertial = cross(link.centre_m - about, acc.momentum_rate_n[i])
            + cross(link.velocity_m_s, p)
            + mass.inertia_kg_m2[i] * acc.angular_rad_s2[i];
        // Moment about `about` = moment about c0 - (about - c0) x F.
        let external = loads.moment_n_m[i] - cross(about, loads.force_n[i]);
        inertial - external
    };
    let j1 = chain.joints_m[0];
    let j2 = chain.joints_m[1];
    [per_link(1, j1) + per_link(2, j1), per_link(2, j2)]
}

/// Conserved and reported quantities of the chain at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainInvariants {
    /// `sum P_i`.
    pub momentum_kg_m_s: Vec2,
    /// `sum (c_i x P_i + H_i)` about the world origin.
    pub angular_momentum_kg_m2_s: f64,
    /// `E = sum (P_i . v_i + H_i w_i) / 2`.
    pub kinetic_energy_j: f64,
    /// System centre of mass `C` (bodies only, not the water).
    pub centre_of_mass_m: Vec2,
}

/// The chain's momentum, angular momentum and kinetic energy (docs/model.md section 8's invariants).
pub fn invariants(mass: &MassConstants, chain: &Chain) -> ChainInvariants {
    let mut out = ChainInvariants {
        momentum_kg_m_s: Vec2::zeros(),
        angular_momentum_kg_m2_s: 0.0,
        kinetic_energy_j: 0.0,
        centre_of_mass_m: Vec2::zeros(),
    };
    let mut weighted = Vec2::zeros();
    for i in 0..3 {
        let link = &chain.links[i];
        let p = mass.momentum(i, chain);
        let h = mass.inertia_kg_m2[i] * link.angular_rate_rad_s;
        let c = chain.head_m + link.centre_m;
        out.momentum_kg_m_s += p;
        out.angular_momentum_kg_m2_s += cross(c, p) + h;
        out.kinetic_energy_j += 0.5 * (p.dot(&link.velocity_m_s) + h * link.angular_rate_rad_s);
        weighted += mass.mass_kg[i] * link.centre_m;
    }
    let total: f64 = mass.mass_kg.iter().sum();
    out.centre_of_mass_m = chain.head_m + weighted / total;
    out
}
