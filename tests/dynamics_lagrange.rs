//! An independent check of the Newton-Euler dynamics: the accelerations and joint torques
//! against the Euler-Lagrange equations of the fluid-augmented kinetic energy
//! `T = 1/2 sum (m_i |v_i|^2 + mu_i (v_i . n_i)^2 + (J_i + mu_i l_i^2/12) w_i^2)`, differentiated
//! numerically in generalized coordinates `Q = (x, y, psi, q_1, q_2)`, on random states.

use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use robofish::model::Fish;
use robofish::model::dynamics::{MassConstants, joint_torques, solve};
use robofish::model::hydro::{DragConstants, ExternalLoads, HydroModel, external_loads};
use robofish::model::kinematics::{Chain, Pose, Vec2};

type Q = [f64; 5];

struct Lagrangian {
    fish: Fish,
}

impl Lagrangian {
    /// Link angles and centres, and joint positions, straight from docs/model.md section 1.
    fn geometry(&self, q: &Q) -> ([f64; 3], [Vec2; 3], [Vec2; 2]) {
        let [l0, l1, l2] = self.fish.links.map(|l| l.length_m);
        let phi = [q[2], q[2] + q[3], q[2] + q[3] + q[4]];
        let e = phi.map(|p| Vec2::new(p.cos(), p.sin()));
        let c0 = Vec2::new(q[0], q[1]);
        let j1 = c0 - 0.5 * l0 * e[0];
        let c1 = j1 - 0.5 * l1 * e[1];
        let j2 = j1 - l1 * e[1];
        let c2 = j2 - 0.5 * l2 * e[2];
        (phi, [c0, c1, c2], [j1, j2])
    }

    /// `dc_i/dQ`: translation moves every centre, a rotation about a joint (or c_0 for psi)
    /// moves the centres behind it on a circle.
    fn jacobian(&self, q: &Q) -> [[Vec2; 5]; 3] {
        let (_, c, j) = self.geometry(q);
        let perp = |v: Vec2| Vec2::new(-v.y, v.x);
        let mut jac = [[Vec2::zeros(); 5]; 3];
        for i in 0..3 {
            jac[i][0] = Vec2::x();
            jac[i][1] = Vec2::y();
            jac[i][2] = perp(c[i] - c[0]);
            if i >= 1 {
                jac[i][3] = perp(c[i] - j[0]);
            }
            if i >= 2 {
                jac[i][4] = perp(c[i] - j[1]);
            }
        }
        jac
    }

    fn kinetic_energy(&self, q: &Q, dq: &Q) -> f64 {
        let (phi, _, _) = self.geometry(q);
        let jac = self.jacobian(q);
        let omega = [dq[2], dq[2] + dq[3], dq[2] + dq[3] + dq[4]];
        let rho = self.fish.fluid.density_kg_m3;
        (0..3)
            .map(|i| {
                let link = &self.fish.links[i];
                let v: Vec2 = (0..5).map(|k| jac[i][k] * dq[k]).sum();
                let n = Vec2::new(-phi[i].sin(), phi[i].cos());
                let mu = 0.25 * std::f64::consts::PI * rho * link.depth_m.powi(2) * link.length_m;
                let inertia = link.inertia_kg_m2 + mu * link.length_m.powi(2) / 12.0;
                0.5 * (link.mass_kg * v.norm_squared()
                    + mu * v.dot(&n).powi(2)
                    + inertia * omega[i].powi(2))
            })
            .sum()
    }

    /// `dT/d(dQ_k)`, exact for a quadratic form.
    fn momentum(&self, q: &Q, dq: &Q, k: usize) -> f64 {
        let (mut up, mut down) = (*dq, *dq);
        up[k] += 1.0;
        down[k] -= 1.0;
        0.5 * (self.kinetic_energy(q, &up) - self.kinetic_energy(q, &down))
    }

    /// `d/dt dT/d(dQ_k) - dT/dQ_k` for the given accelerations: the generalized force.
    fn generalized_force(&self, q: &Q, dq: &Q, ddq: &Q, k: usize) -> f64 {
        let h = 1e-6;
        let mut total = 0.0;
        for j in 0..5 {
            let mut dq1 = *dq;
            dq1[j] += 1.0;
            let mass_kj = self.momentum(q, &dq1, k) - self.momentum(q, dq, k);
            let (mut qp, mut qm) = (*q, *q);
            qp[j] += h;
            qm[j] -= h;
            let dp_dq = (self.momentum(&qp, dq, k) - self.momentum(&qm, dq, k)) / (2.0 * h);
            let dt_dq = (self.kinetic_energy(&qp, dq) - self.kinetic_energy(&qm, dq)) / (2.0 * h);
            total += mass_kj * ddq[j] + dp_dq * dq[j];
            if j == k {
                total -= dt_dq;
            }
        }
        total
    }

    /// Generalized forces of the external loads: `sum F_i . dc_i/dQ_k + M_i dphi_i/dQ_k`, with
    /// `M_i` about the link's centre.
    fn external_force(&self, q: &Q, loads: &ExternalLoads, k: usize) -> f64 {
        let (_, c, _) = self.geometry(q);
        let jac = self.jacobian(q);
        let dphi_dq: [[f64; 5]; 3] = [
            [0.0, 0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 1.0, 0.0],
            [0.0, 0.0, 1.0, 1.0, 1.0],
        ];
        (0..3)
            .map(|i| {
                let r = c[i] - c[0];
                let moment_about_centre =
                    loads.moment_n_m[i] - (r.x * loads.force_n[i].y - r.y * loads.force_n[i].x);
                loads.force_n[i].dot(&jac[i][k]) + moment_about_centre * dphi_dq[i][k]
            })
            .sum()
    }
}

fn state() -> impl Strategy<Value = (Q, Q, [f64; 2])> {
    (
        (
            -5.0..5.0f64,
            -5.0..5.0f64,
            -3.1..3.1f64,
            -1.0..1.0f64,
            -1.0..1.0f64,
        ),
        (
            -1.0..1.0f64,
            -1.0..1.0f64,
            -2.0..2.0f64,
            -5.0..5.0f64,
            -5.0..5.0f64,
        ),
        (-50.0..50.0f64, -50.0..50.0f64),
    )
        .prop_map(|(q, dq, ddq)| {
            (
                [q.0, q.1, q.2, q.3, q.4],
                [dq.0, dq.1, dq.2, dq.3, dq.4],
                [ddq.0, ddq.1],
            )
        })
}

fn check(fish: Fish, hydro: Option<HydroModel>, q: Q, dq: Q, joint_acc: [f64; 2]) {
    let mass = MassConstants::new(&fish);
    let pose = Pose {
        head_m: Vec2::new(q[0], q[1]),
        heading_rad: q[2],
        head_velocity_m_s: Vec2::new(dq[0], dq[1]),
        heading_rate_rad_s: dq[2],
        joint_rad: [q[3], q[4]],
        joint_rate_rad_s: [dq[3], dq[4]],
    };
    let chain = Chain::new(mass.lengths_m, &pose);
    let loads = match hydro {
        Some(h) => external_loads(&DragConstants::new(&fish), h, &chain),
        None => ExternalLoads::default(),
    };
    let acc = solve(&mass, &chain, joint_acc, &loads);
    let torques = joint_torques(&mass, &chain, &acc, &loads);
    let lagrangian = Lagrangian { fish };

    // Euler-Lagrange for the free coordinates: a 3x3 linear system in (x'', y'', psi'').
    let mut ddq = [0.0, 0.0, 0.0, joint_acc[0], joint_acc[1]];
    let residual = |ddq: &Q, k: usize| {
        lagrangian.generalized_force(&q, &dq, ddq, k) - lagrangian.external_force(&q, &loads, k)
    };
    let base: Vector3<f64> = Vector3::from_fn(|k, _| residual(&ddq, k));
    let mut m = Matrix3::zeros();
    for j in 0..3 {
        let mut unit = ddq;
        unit[j] += 1.0;
        for k in 0..3 {
            m[(k, j)] = residual(&unit, k) - base[k];
        }
    }
    let free = m.lu().solve(&(-base)).unwrap();
    ddq[0] = free[0];
    ddq[1] = free[1];
    ddq[2] = free[2];

    let scale = 1.0 + free.norm();
    let model = [acc.head_m_s2.x, acc.head_m_s2.y, acc.heading_rad_s2];
    for k in 0..3 {
        assert!(
            (model[k] - free[k]).abs() < 1e-6 * scale,
            "acceleration {k}: Newton-Euler {} vs Euler-Lagrange {}",
            model[k],
            free[k]
        );
    }
    for j in 0..2 {
        let tau = residual(&ddq, 3 + j);
        assert!(
            (torques[j] - tau).abs() < 1e-6 * (1.0 + tau.abs()),
            "torque {j}: Newton-Euler {} vs Euler-Lagrange {tau}",
            torques[j]
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn accelerations_and_torques_match_euler_lagrange_without_external_forces(
        (q, dq, joint_acc) in state()
    ) {
        check(Fish::prototype(), None, q, dq, joint_acc);
    }

    #[test]
    fn accelerations_and_torques_match_euler_lagrange_with_drag_and_tail_force(
        (q, dq, joint_acc) in state()
    ) {
        check(Fish::prototype(), Some(HydroModel::Lighthill), q, dq, joint_acc);
    }
}
