//! External forces of the water (docs/model.md section 5): resistive drag on four segments per link,
//! and Lighthill's reactive force at the trailing edge.

use super::fish::Fish;
use super::kinematics::{Chain, Vec2, cross};

#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
/// Which forces the water exerts (docs/model.md section 5).
pub enum HydroModel {
    /// Resistive drag plus the Lighthill tail force.
    #[default]
    Lighthill,
    /// Resistive drag alone.
    Resistive,
}

impl HydroModel {
    /// `lighthill` or `resistive`, as the flags write it.
    pub fn name(self) -> &'static str {
        match self {
            HydroModel::Lighthill => "lighthill",
            HydroModel::Resistive => "resistive",
        }
    }
}

impl std::str::FromStr for HydroModel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "lighthill" => Ok(HydroModel::Lighthill),
            "resistive" => Ok(HydroModel::Resistive),
            _ => Err(format!(
                "unknown hydro model '{s}': expected lighthill or resistive"
            )),
        }
    }
}

/// Drag constants per link, computed once from the fish.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DragConstants {
    /// `rho C_t d l`: the four segments' tangential coefficients `1/2 rho C_t (2 d l / 4)` summed.
    tangential_kg_per_m: [f64; 3],
    /// `1/2 rho C_n (d l / 4)` for one segment.
    normal_segment_kg_per_m: [f64; 3],
    /// Segment midpoints' offsets along `e_i` from the centre of mass.
    segment_offsets_m: [[f64; 4]; 3],
    /// `C_L m_L`, `m_L = (pi/4) rho s^2`: the Lighthill force's factor.
    trailing_edge_kg_per_m: f64,
}

impl DragConstants {
    /// The drag constants of `fish`.
    pub fn new(fish: &Fish) -> Self {
        let rho = fish.fluid.density_kg_m3;
        let per_link = |f: &dyn Fn(usize) -> f64| [0, 1, 2].map(f);
        Self {
            tangential_kg_per_m: per_link(&|i| {
                let l = &fish.links[i];
                rho * fish.fluid.tangential_drag * l.depth_m * l.length_m
            }),
            normal_segment_kg_per_m: per_link(&|i| {
                let l = &fish.links[i];
                0.5 * rho * fish.fluid.normal_drag * l.depth_m * l.length_m / 4.0
            }),
            segment_offsets_m: [0, 1, 2].map(|i| {
                let l = fish.links[i].length_m;
                [-3.0, -1.0, 1.0, 3.0].map(|k| k * l / 8.0)
            }),
            trailing_edge_kg_per_m: fish.fluid.lighthill_scale
                * fish.trailing_edge_added_mass_kg_per_m(),
        }
    }
}

/// Forces of the water on each link, their moments about `c_0`, and their power.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExternalLoads {
    /// The force on each link.
    pub force_n: [Vec2; 3],
    /// Moment about the head's centre of mass `c_0`.
    pub moment_n_m: [f64; 3],
    /// `sum F . v` over every point of application (negative: the water takes energy).
    pub power_w: f64,
    /// The Lighthill force alone (zero under the resistive model), on link 2 at `p_T`.
    pub lighthill_force_n: Vec2,
}

impl ExternalLoads {
    /// The sum of the forces.
    pub fn total_force_n(&self) -> Vec2 {
        self.force_n[0] + self.force_n[1] + self.force_n[2]
    }

    /// The sum of the moments about the origin.
    pub fn total_moment_n_m(&self) -> f64 {
        self.moment_n_m.iter().sum()
    }
}

#[inline]
/// The water's loads on `chain` under `model`.
pub fn external_loads(drag: &DragConstants, model: HydroModel, chain: &Chain) -> ExternalLoads {
    let mut loads = ExternalLoads::default();
    for (i, link) in chain.links.iter().enumerate() {
        let u = link.velocity_m_s.dot(&link.forward);
        let w0 = link.velocity_m_s.dot(&link.left);
        let tangential = -drag.tangential_kg_per_m[i] * u.abs() * u;
        let (mut normal, mut offset_moment, mut normal_power) = (0.0, 0.0, 0.0);
        for &delta in &drag.segment_offsets_m[i] {
            let w = w0 + link.angular_rate_rad_s * delta;
            let f = -drag.normal_segment_kg_per_m[i] * w.abs() * w;
            normal += f;
            offset_moment += delta * f;
            normal_power += f * w;
        }
        let force = tangential * link.forward + normal * link.left;
        loads.force_n[i] = force;
        // The tangential forces act along e_i through points on the link's axis: their moment is
        // that of their sum at the centre; each normal force adds delta * f (e x n = 1).
        loads.moment_n_m[i] = cross(link.centre_m, force) + offset_moment;
        loads.power_w += tangential * u + normal_power;
    }
    if model == HydroModel::Lighthill {
        let tail = &chain.links[2];
        let v = chain.tail_tip_velocity_m_s;
        let w = v.dot(&tail.left);
        let u = v.dot(&tail.forward);
        let f = drag.trailing_edge_kg_per_m * (0.5 * w * w * tail.forward - u * w * tail.left);
        loads.lighthill_force_n = f;
        loads.force_n[2] += f;
        loads.moment_n_m[2] += cross(chain.tail_tip_m, f);
        loads.power_w += f.dot(&v);
    }
    loads
}
