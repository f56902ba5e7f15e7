//! The fish description: geometry, masses, fluid, servo and steering constants (docs/model.md
//! sections 1 and 7). Plain data; reading it from a file is `config::fish_file`'s job.

use std::f64::consts::PI;

/// One rigid link. Its centre of mass is at its midpoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    /// `l_i`.
    pub length_m: f64,
    /// `m_i`.
    pub mass_kg: f64,
    /// Yaw inertia about the centre of mass.
    pub inertia_kg_m2: f64,
    /// Height of the side profile, which sets the added mass and the drag area.
    pub depth_m: f64,
}

impl Link {
    /// A link with the inertia of a uniform rod, `m l^2 / 12`.
    pub fn rod(length_m: f64, mass_kg: f64, depth_m: f64) -> Self {
        Self {
            length_m,
            mass_kg,
            inertia_kg_m2: mass_kg * length_m * length_m / 12.0,
            depth_m,
        }
    }
}

/// The surrounding water and the drag coefficients of the resistive model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fluid {
    /// `rho` (0 is a vacuum: no added mass, no force).
    pub density_kg_m3: f64,
    /// Tangential (skin friction) coefficient `C_t`.
    pub tangential_drag: f64,
    /// Normal (cross-flow) coefficient `C_n`.
    pub normal_drag: f64,
    /// `C_a`, the scale on the links' sideways added mass `mu_i` (1: the strip theory's
    /// flat plate; fitted by `robofish identify`).
    pub added_mass_scale: f64,
    /// `C_L`, the scale on Lighthill's reactive tail force (1: the slender-body theory's).
    pub lighthill_scale: f64,
}

/// The joint servos (both the same model, HS-5646WP on the prototype).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoSpec {
    /// Lag time constant `tau_s`.
    pub time_constant_s: f64,
    /// Top speed `w_max`: where the lag saturates, and the motor's no-load speed, where the
    /// torque-limited servo has no torque left.
    pub max_rate_rad_s: f64,
    /// Stall torque `tau_stall`: the most the motor gives at rest (the torque-limited servo's
    /// limit; the lag and ideal servos only report it as a margin).
    pub stall_torque_n_m: f64,
    /// The most torque the servo's driver lets the motor give either way (its current limit),
    /// where the fish file gives one: braking against the motion, the back-EMF adds to the
    /// supply and the bare speed-torque line would give up to twice the stall torque, while a
    /// driver limits its current, and so its torque, both ways. `None`: the bare line.
    pub max_torque_n_m: Option<f64>,
    /// Dead time `T_d` between a command and the servo acting on it (the pulse frame's wait).
    pub dead_time_s: f64,
}

/// Steering and navigation constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Steering {
    /// `tau_b`, how fast the bias follows its command.
    pub time_constant_s: f64,
    /// `K_psi`, bias per heading error (rad/rad).
    pub heading_gain: f64,
    /// `b_max`, the largest bias navigation commands.
    pub max_bias_rad: f64,
    /// The bias the geofence may turn away from a wall with (docs/navigation.md): more than
    /// navigation's comfortable `b_max` where that turns too wide for the tank, within the
    /// joints' limit.
    pub fence_bias_rad: f64,
}

/// Operator parameters of the gait.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GaitParams {
    /// Tail-beat frequency `f`.
    pub frequency_hz: f64,
    /// `a_T`, half peak-to-peak, as a fraction of the body length.
    pub tail_amplitude_bl: f64,
    /// Propulsive wavelength `lambda`.
    pub wavelength_m: f64,
    /// Envelope shape `r = c_2 / c_1`.
    pub envelope_ratio: f64,
}

/// Everything the model needs to know about one fish.
#[derive(Clone, Debug, PartialEq)]
pub struct Fish {
    /// Head, body, tail.
    pub links: [Link; 3],
    /// Caudal fin span at the trailing edge, `s`.
    pub fin_span_m: f64,
    /// The water.
    pub fluid: Fluid,
    /// The servos (both joints alike).
    pub servo: ServoSpec,
    /// `q_max`: commands are clamped to `|q| <= q_max`.
    pub joint_limit_rad: f64,
    /// The steering bias's lag and the navigation's gains.
    pub steering: Steering,
    /// The gait the fish starts with.
    pub default_gait: GaitParams,
}

impl Fish {
    /// The 74 cm, 4.5 kg prototype of docs/model.md section 7.
    pub fn prototype() -> Self {
        Self {
            links: [
                Link::rod(0.27, 2.2, 0.14),
                Link::rod(0.22, 1.6, 0.12),
                Link::rod(0.25, 0.7, 0.10),
            ],
            fin_span_m: 0.20,
            fluid: Fluid {
                density_kg_m3: 1000.0,
                tangential_drag: 0.03,
                normal_drag: 1.5,
                added_mass_scale: 1.0,
                lighthill_scale: 1.0,
            },
            servo: ServoSpec {
                time_constant_s: 0.02,
                max_rate_rad_s: 5.24,
                stall_torque_n_m: 1.11,
                max_torque_n_m: None,
                dead_time_s: 0.0115,
            },
            joint_limit_rad: 60f64.to_radians(),
            steering: Steering {
                time_constant_s: 0.5,
                heading_gain: 0.8,
                max_bias_rad: 20f64.to_radians(),
                fence_bias_rad: 35f64.to_radians(),
            },
            default_gait: GaitParams {
                frequency_hz: 1.0,
                tail_amplitude_bl: 0.10,
                wavelength_m: 1.0,
                envelope_ratio: 0.0868,
            },
        }
    }

    /// `BL = l_0 + l_1 + l_2`.
    pub fn body_length_m(&self) -> f64 {
        self.links.iter().map(|l| l.length_m).sum()
    }

    /// The lengths of the two links fitted to the wave, `[l_1, l_2]`.
    pub fn fitted_link_lengths_m(&self) -> [f64; 2] {
        [self.links[1].length_m, self.links[2].length_m]
    }

    /// The fish's mass, all links.
    pub fn total_mass_kg(&self) -> f64 {
        self.links.iter().map(|l| l.mass_kg).sum()
    }

    /// Sideways added mass of link `i`, `mu_i = C_a (pi/4) rho d_i^2 l_i`.
    pub fn added_mass_kg(&self, i: usize) -> f64 {
        let l = &self.links[i];
        self.fluid.added_mass_scale
            * 0.25
            * PI
            * self.fluid.density_kg_m3
            * l.depth_m
            * l.depth_m
            * l.length_m
    }

    /// Yaw inertia with the added mass's share, `J_i + mu_i l_i^2 / 12`.
    pub fn augmented_inertia_kg_m2(&self, i: usize) -> f64 {
        let l = &self.links[i];
        l.inertia_kg_m2 + self.added_mass_kg(i) * l.length_m * l.length_m / 12.0
    }

    /// Trailing-edge added mass per length, `m_L = (pi/4) rho s^2`.
    pub fn trailing_edge_added_mass_kg_per_m(&self) -> f64 {
        0.25 * PI * self.fluid.density_kg_m3 * self.fin_span_m * self.fin_span_m
    }
}
