//! The joint servo (docs/model.md section 3): a first-order lag that saturates smoothly at the
//! servo's top speed, the same lag limited by the torque the motor has (its speed-torque line),
//! or an ideal servo that follows its command exactly.

use super::fish::ServoSpec;

#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
/// How the joints follow their commands (docs/model.md section 3).
pub enum ServoModel {
    /// The lag law, with the torque it takes limited to the motor's speed-torque line: the
    /// joint's rate is a state, driven by the chain's dynamics when the torque runs out.
    #[default]
    Torque,
    /// `q' = w_max tanh((q_c - q) / (tau_s w_max))`, with whatever torque that takes.
    Lag,
    /// `q = q_c`, with its derivatives.
    Ideal,
}

impl ServoModel {
    /// `lag` or `ideal`, as the flags write it.
    pub fn name(self) -> &'static str {
        match self {
            ServoModel::Torque => "torque",
            ServoModel::Lag => "lag",
            ServoModel::Ideal => "ideal",
        }
    }
}

impl std::str::FromStr for ServoModel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "torque" => Ok(ServoModel::Torque),
            "lag" => Ok(ServoModel::Lag),
            "ideal" => Ok(ServoModel::Ideal),
            _ => Err(format!(
                "unknown servo model '{s}': expected torque, lag or ideal"
            )),
        }
    }
}

/// Joint rate and acceleration of the lag servo at angle `q_rad` following a command with value
/// `command_rad` and rate `command_rate_rad_s`.
#[inline]
pub fn lag_response(
    spec: &ServoSpec,
    q_rad: f64,
    command_rad: f64,
    command_rate_rad_s: f64,
) -> (f64, f64) {
    let t = lag_tanh(spec, q_rad, command_rad);
    let rate = spec.max_rate_rad_s * t;
    let acceleration = (1.0 - t * t) * (command_rate_rad_s - rate) / spec.time_constant_s;
    (rate, acceleration)
}

/// `tanh z`, `z = (q_c - q) / (tau_s w_max)`: the lag law's rate as a share of the top speed.
#[inline]
fn lag_tanh(spec: &ServoSpec, q_rad: f64, command_rad: f64) -> f64 {
    ((command_rad - q_rad) / (spec.time_constant_s * spec.max_rate_rad_s)).tanh()
}

/// What the torque-limited servo asks of a joint at rate `rate_rad_s`: the lag law's rate
/// `r = w_max tanh(z)` and the acceleration that makes the joint's rate follow it,
/// `q'' = (1 - tanh(z)^2) (q_c' - q') / tau_s + (r - q') / tau_s`. The first term is the lag
/// rate's own derivative along the joint's actual motion; the second pulls the rate back onto
/// it (critically damped at `tau_s`) after the torque ran out. While `q' = r` this is the lag
/// servo's acceleration exactly.
#[inline]
pub fn torque_servo_demand(
    spec: &ServoSpec,
    q_rad: f64,
    rate_rad_s: f64,
    command_rad: f64,
    command_rate_rad_s: f64,
) -> (f64, f64) {
    let t = lag_tanh(spec, q_rad, command_rad);
    let lag_rate = spec.max_rate_rad_s * t;
    let acceleration = ((1.0 - t * t) * (command_rate_rad_s - rate_rad_s)
        + (lag_rate - rate_rad_s))
        / spec.time_constant_s;
    (lag_rate, acceleration)
}

/// The torques the motor can give at joint rate `rate_rad_s`, `[lo, hi]`: a DC motor at full
/// voltage either way, `tau = tau_stall (+-1 - q' / w_max)`, clipped at the driver's limit
/// `tau_max` where the fish file gives one ([`ServoSpec::max_torque_n_m`]). Pushing along its
/// motion the torque falls from the stall torque at rest to zero at the no-load speed `w_max`;
/// against it (braking) the line grows toward twice the stall torque, as the back-EMF adds to
/// the supply, unless the driver limits the current, and so the torque.
#[inline]
pub fn torque_band_n_m(spec: &ServoSpec, rate_rad_s: f64) -> (f64, f64) {
    let s = spec.stall_torque_n_m;
    let w = rate_rad_s / spec.max_rate_rad_s;
    let (lo, hi) = (-s * (1.0 + w), s * (1.0 - w));
    match spec.max_torque_n_m {
        Some(limit) => (lo.clamp(-limit, limit), hi.clamp(-limit, limit)),
        None => (lo, hi),
    }
}

/// The joint accelerations once the torque is limited: `demand` needs the torques
/// `torque_at_demand`, and the torques move with the accelerations as
/// `tau = torque_at_demand + b (q'' - demand)` (`b` the chain's joint-space inertia, symmetric
/// positive definite). Returns the accelerations and which joints are held at an edge.
///
/// The accelerations are those nearest the demand, in the inertia's metric, whose torques lie in
/// the bands: minimise `(q'' - d)^T b (q'' - d)` subject to `tau` in the bands. Its conditions
/// say which joints are held: a held joint sits on an edge with its acceleration short of its
/// demand on that side (below it at the top edge, above it at the bottom); a free joint keeps its
/// demand with its torque inside its band. With one joint held, the other's demand is kept
/// exactly. The problem is strictly convex, so exactly one of the nine cases (each joint free,
/// at its top or at its bottom) meets the conditions, and the result moves continuously with the
/// state: a joint arriving at its edge is held from there without a jump, so RK4's stages never
/// straddle a jump in the acceleration.
pub fn torque_limited_accelerations(
    demand: [f64; 2],
    torque_at_demand: [f64; 2],
    b: [[f64; 2]; 2],
    band: [(f64, f64); 2],
) -> ([f64; 2], [bool; 2]) {
    #[derive(Clone, Copy, PartialEq)]
    enum Held {
        Free,
        Top,
        Bottom,
    }
    let inside = |tau: f64, j: usize| tau >= band[j].0 && tau <= band[j].1;
    if inside(torque_at_demand[0], 0) && inside(torque_at_demand[1], 1) {
        return (demand, [false, false]);
    }
    let target = |h: Held, j: usize| match h {
        Held::Free => None,
        Held::Top => Some(band[j].1),
        Held::Bottom => Some(band[j].0),
    };
    // A little room for rounding in the checks, relative to the torques at stake.
    let slack = 1e-12 * (1.0 + torque_at_demand[0].abs() + torque_at_demand[1].abs());
    let mut best: Option<([f64; 2], [bool; 2], f64)> = None;
    for h0 in [Held::Free, Held::Top, Held::Bottom] {
        for h1 in [Held::Free, Held::Top, Held::Bottom] {
            if h0 == Held::Free && h1 == Held::Free {
                continue;
            }
            let need = [
                target(h0, 0).map(|t| t - torque_at_demand[0]),
                target(h1, 1).map(|t| t - torque_at_demand[1]),
            ];
            let delta = match need {
                [Some(n0), Some(n1)] => {
                    let det = b[0][0] * b[1][1] - b[0][1] * b[1][0];
                    [
                        (b[1][1] * n0 - b[0][1] * n1) / det,
                        (b[0][0] * n1 - b[1][0] * n0) / det,
                    ]
                }
                [Some(n0), None] => [n0 / b[0][0], 0.0],
                [None, Some(n1)] => [0.0, n1 / b[1][1]],
                [None, None] => unreachable!("the free case returned above"),
            };
            let tau = [0, 1].map(|j| torque_at_demand[j] + b[j][0] * delta[0] + b[j][1] * delta[1]);
            // How far this case is from its conditions (0 when it meets them all).
            let miss = [(h0, 0), (h1, 1)]
                .iter()
                .map(|&(h, j)| match h {
                    Held::Free => (band[j].0 - tau[j]).max(tau[j] - band[j].1).max(0.0),
                    Held::Top => delta[j].max(0.0),
                    Held::Bottom => (-delta[j]).max(0.0),
                })
                .fold(0.0, f64::max);
            let case = (
                [demand[0] + delta[0], demand[1] + delta[1]],
                [h0 != Held::Free, h1 != Held::Free],
                miss,
            );
            if miss <= slack {
                return (case.0, case.1);
            }
            if best.is_none_or(|b| miss < b.2) {
                best = Some(case);
            }
        }
    }
    // Only rounding can leave every case short of its conditions: the nearest one.
    let (acc, held, _) = best.expect("eight cases were tried");
    (acc, held)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: ServoSpec = ServoSpec {
        time_constant_s: 0.02,
        max_rate_rad_s: 5.24,
        stall_torque_n_m: 1.11,
        max_torque_n_m: None,
        dead_time_s: 0.0,
    };

    #[test]
    fn small_errors_behave_as_a_first_order_lag() {
        let (rate, _) = lag_response(&SPEC, 0.0, 1e-4, 0.0);
        assert!((rate / (1e-4 / 0.02) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn large_errors_saturate_below_the_top_speed() {
        for err in [0.5, 2.0, -3.0, 50.0] {
            let (rate, _) = lag_response(&SPEC, 0.0, err, 0.0);
            assert!(rate.abs() <= SPEC.max_rate_rad_s);
            assert!(rate.signum() == f64::signum(err));
        }
    }

    #[test]
    fn on_the_lag_rate_the_demand_is_the_lag_acceleration() {
        for (q, c, cr) in [(0.0, 0.1, 0.5), (0.2, -0.4, 2.0), (-0.3, 0.9, -1.0)] {
            let (rate, acc) = lag_response(&SPEC, q, c, cr);
            let (r, a) = torque_servo_demand(&SPEC, q, rate, c, cr);
            assert_eq!(r, rate);
            assert!(
                (a - acc).abs() <= 1e-12 * acc.abs().max(1.0),
                "{a} against {acc}"
            );
        }
    }

    #[test]
    fn the_band_is_the_speed_torque_line() {
        assert_eq!(torque_band_n_m(&SPEC, 0.0), (-1.11, 1.11));
        let (lo, hi) = torque_band_n_m(&SPEC, 5.24);
        assert!(hi.abs() < 1e-12 && (lo + 2.22).abs() < 1e-12);
        let (lo, hi) = torque_band_n_m(&SPEC, -2.62);
        assert!((hi - 1.665).abs() < 1e-12 && (lo + 0.555).abs() < 1e-12);
    }

    #[test]
    fn the_band_is_clipped_at_the_driver_s_limit_where_the_file_gives_one() {
        // At the stall torque: along the motion, the line; braking, the stall torque at most.
        let stall = ServoSpec {
            max_torque_n_m: Some(1.11),
            ..SPEC
        };
        assert_eq!(torque_band_n_m(&stall, 0.0), (-1.11, 1.11));
        let (lo, hi) = torque_band_n_m(&stall, 5.24);
        assert!(hi.abs() < 1e-12 && lo == -1.11);
        let (lo, hi) = torque_band_n_m(&stall, -2.62);
        assert!(hi == 1.11 && (lo + 0.555).abs() < 1e-12);
        // A driver that allows more when braking (1.5 N m) lets the line grow to it.
        let strong = ServoSpec {
            max_torque_n_m: Some(1.5),
            ..SPEC
        };
        let (lo, hi) = torque_band_n_m(&strong, 2.62);
        assert!((lo + 1.5).abs() < 1e-12 && (hi - 0.555).abs() < 1e-12);
        let (lo, _) = torque_band_n_m(&strong, 1.0);
        assert!((lo + 1.11 * (1.0 + 1.0 / 5.24)).abs() < 1e-12);
        // One under the stall torque (0.8 N m) caps pushing too.
        let weak = ServoSpec {
            max_torque_n_m: Some(0.8),
            ..SPEC
        };
        assert_eq!(torque_band_n_m(&weak, 0.0), (-0.8, 0.8));
        let (lo, hi) = torque_band_n_m(&weak, 2.62);
        assert!(lo == -0.8 && (hi - 0.555).abs() < 1e-12);
    }

    #[test]
    fn a_limited_joint_sits_on_its_band_and_the_other_keeps_its_demand() {
        let b = [[0.05, 0.01], [0.01, 0.02]];
        let band = [(-1.0, 1.0), (-1.0, 1.0)];
        // Within the band: nothing changes.
        let (acc, lim) = torque_limited_accelerations([3.0, 4.0], [0.5, -0.2], b, band);
        assert_eq!((acc, lim), ([3.0, 4.0], [false, false]));
        // Joint 1 over its top: held at 1.0, joint 2's acceleration unchanged.
        let (acc, lim) = torque_limited_accelerations([30.0, 4.0], [1.5, 0.2], b, band);
        assert_eq!(lim, [true, false]);
        assert_eq!(acc[1], 4.0);
        let tau1 = 1.5 + b[0][0] * (acc[0] - 30.0);
        assert!((tau1 - 1.0).abs() < 1e-12 && acc[0] < 30.0);
        // Limiting joint 1 pushes joint 2 out of its band (the coupling): both are then held,
        // joint 2 at the edge it was pushed past.
        let (acc, lim) = torque_limited_accelerations([30.0, 4.0], [3.0, -0.95], b, band);
        assert_eq!(lim, [true, true]);
        let d = [acc[0] - 30.0, acc[1] - 4.0];
        let tau = [
            3.0 + b[0][0] * d[0] + b[0][1] * d[1],
            -0.95 + b[1][0] * d[0] + b[1][1] * d[1],
        ];
        assert!(
            (tau[0] - 1.0).abs() < 1e-12 && (tau[1] + 1.0).abs() < 1e-9,
            "{tau:?}"
        );
    }

    #[test]
    fn the_accelerations_move_continuously_as_a_joint_reaches_its_edge() {
        // The chain's coupling makes joint 1's torque depend on joint 2's acceleration: holding
        // joint 2 moves joint 1 toward its edge. Sweep the demand's torques across both edges.
        let b = [[0.05, 0.02], [0.02, 0.03]];
        let band = [(-1.0, 1.0), (-0.6, 0.6)];
        let at = |t0: f64, t1: f64| torque_limited_accelerations([5.0, -3.0], [t0, t1], b, band).0;
        for t1 in [0.55, 0.7, 1.2, -0.8] {
            let mut last = at(0.5, t1);
            for k in 1..=4000 {
                let t0 = 0.5 + k as f64 * 1e-3;
                let now = at(t0, t1);
                // The accelerations are Lipschitz in the torques, at most |b^-1| ~ 80 per N m.
                let jump = (now[0] - last[0]).abs().max((now[1] - last[1]).abs());
                assert!(
                    jump < 0.2,
                    "t0 {t0}, t1 {t1}: jumped by {jump} ({last:?} to {now:?})"
                );
                last = now;
            }
        }
    }

    #[test]
    fn names_parse() {
        assert_eq!("ideal".parse::<ServoModel>(), Ok(ServoModel::Ideal));
        assert!("fast".parse::<ServoModel>().is_err());
    }
}
