//! The integration step's physics: the time scales of the fish (its servo's and steering's
//! lags, its motor's, its links' sideways drag) that a fixed step must resolve, and the largest
//! step they allow. Pure functions of the fish; the fish file checks `simulation.dt_s` against
//! [`max_dt_s`], and the batch step of `sim::run` is chosen from them.

use super::Fish;
use super::settings::OperatorLimits;

/// The integration step must be this many times shorter than the servo's (and the steering's)
/// time constant: RK4 on a first-order lag is accurate only for `dt` well under `tau` (and
/// unstable beyond about `2.8 tau`).
pub const STEPS_PER_TIME_CONSTANT: f64 = 10.0;

/// The largest step the fish's own time constants allow: the servo's and the steering's lags,
/// and the motor's own time scale ([`motor_time_scale_s`]).
pub fn max_dt_s(fish: &Fish) -> f64 {
    fish.servo
        .time_constant_s
        .min(fish.steering.time_constant_s)
        .min(motor_time_scale_s(fish))
        / STEPS_PER_TIME_CONSTANT
}

/// How fast the torque-limited servo's motor changes a joint's speed where it holds the joint
/// at the edge of its speed-torque line: the torque there falls by the stall torque over the
/// no-load speed for each rad/s, so the joint's speed settles with the time constant
/// `J w_max / tau_stall`, `J` the joint's inertia. A strong motor on a light link is fast,
/// and a step that does not resolve it makes RK4 diverge. `J` is taken as half the lightest
/// link's yaw inertia with its added mass (a joint between two free links moves against
/// their reduced inertia), which errs on the short side.
pub fn motor_time_scale_s(fish: &Fish) -> f64 {
    let lightest = (0..3)
        .map(|i| fish.augmented_inertia_kg_m2(i))
        .fold(f64::INFINITY, f64::min);
    0.5 * lightest * fish.servo.max_rate_rad_s / fish.servo.stall_torque_n_m
}

/// The shortest time scale of a link's sideways motion in the water, and which link: its mass
/// and added mass (and, turning, its yaw inertia) over its normal drag at `speed_m_s`,
/// `(m + mu) / (rho Cn d l v / 2)`. A light, long, deep link in dense water has a fast one, and
/// a step that does not resolve it makes RK4 diverge.
pub fn drag_time_scale_s(fish: &Fish, speed_m_s: f64) -> (usize, f64) {
    (0..3)
        .map(|i| {
            let l = &fish.links[i];
            let drag_per_speed = 0.5
                * fish.fluid.density_kg_m3
                * fish.fluid.normal_drag
                * l.depth_m
                * l.length_m
                * speed_m_s;
            let translation = l.mass_kg + fish.added_mass_kg(i);
            let rotation = fish.augmented_inertia_kg_m2(i) * 12.0 / (l.length_m * l.length_m);
            let scale = if drag_per_speed > 0.0 {
                translation.min(rotation) / drag_per_speed
            } else {
                f64::INFINITY
            };
            (i, scale)
        })
        .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
}

/// The fastest sideways speed the limits allow the tail tip: `2 pi f_max A_max BL`.
pub fn max_lateral_speed_m_s(fish: &Fish, limits: &OperatorLimits) -> f64 {
    std::f64::consts::TAU
        * limits.max_frequency_hz
        * limits.max_tail_amplitude_bl
        * fish.body_length_m()
}
