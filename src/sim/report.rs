//! The quantities of docs/model.md section 6, computed from a closed window.

use super::window::{WINDOW_PERIODS, Window, WindowSample};
use crate::model::{Fish, Vec2};
use serde::Serialize;

/// What a run has to report when it ends: the report over its last full periods, or, for a run
/// too short for one, how long it ran and how long it would have needed.
#[derive(Clone, Debug, PartialEq)]
pub enum ClosingReport {
    Ready(Box<SwimReport>),
    TooShort {
        ran_s: f64,
        /// At the frequency it ended at, swum steadily from rest.
        needed_s: f64,
        frequency_hz: f64,
    },
}

impl ClosingReport {
    /// The report over `tracker`'s window, or how far the run was from one.
    pub fn of(
        tracker: &super::window::WindowTracker,
        fish: &Fish,
        wavelength_m: f64,
        ran_s: f64,
        frequency_hz: f64,
    ) -> Self {
        match tracker.window() {
            Some(w) => {
                ClosingReport::Ready(Box::new(SwimReport::from_window(&w, fish, wavelength_m)))
            }
            None => ClosingReport::TooShort {
                ran_s,
                needed_s: super::window::run_needed_for_report_s(frequency_hz),
                frequency_hz,
            },
        }
    }

    /// The sentence said of a run too short for a report.
    pub fn too_short_text(ran_s: f64, needed_s: f64, frequency_hz: f64) -> String {
        format!(
            "no report: the run lasted {ran_s:.1} s, and a report needs the last {} tail beats \
             of a run at least {:.0} s and {} beats long before them ({needed_s:.1} s in all \
             at {frequency_hz:.2} Hz)",
            WINDOW_PERIODS,
            super::window::MIN_START_S,
            super::window::MIN_START_PERIODS
        )
    }
}

/// Swimming performance over the report window.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SwimReport {
    pub window_start_s: f64,
    pub window_end_s: f64,
    pub window_periods: usize,
    /// Tail beats per second over the window.
    pub frequency_hz: f64,
    /// `U`: displacement of the centre of mass over the window per second.
    pub speed_m_s: f64,
    pub speed_bl_s: f64,
    /// Direction of travel `ê`, counter-clockwise from +X.
    pub direction_deg: f64,
    pub yaw_amplitude_deg: f64,
    pub mean_yaw_rate_deg_s: f64,
    /// `T`: mean Lighthill force along `ê`.
    pub thrust_n: f64,
    /// `P`: mean of `sum tau_j q_j'`.
    pub mean_joint_power_w: f64,
    pub peak_joint_torque_n_m: f64,
    /// Peak torque over the servo's stall torque (above 1 with the lag or ideal servo: the
    /// real servo could not give it).
    pub torque_to_stall_ratio: f64,
    /// The share of the window a joint was held at the edge of its motor's torque (the
    /// torque-limited servo; always 0 for the others).
    pub torque_limited_share: f64,
    pub peak_servo_rate_rad_s: f64,
    /// Peak servo rate over its top speed.
    pub servo_rate_to_max_ratio: f64,
    /// The peak rate the gait commands (`|q_jc'|`): above the servo's top speed, the servo
    /// cannot follow the wave.
    pub peak_command_rate_rad_s: f64,
    /// Peak commanded rate over the servo's top speed (above 1: the servo falls behind).
    pub command_rate_to_max_ratio: f64,
    /// `a_tip`: half the peak-to-peak excursion of the tail tip across `ê`.
    pub tail_tip_amplitude_m: f64,
    pub strouhal: Option<f64>,
    /// `U / (f BL)`.
    pub stride_bl: f64,
    /// Wave speed `c = f lambda`.
    pub wave_speed_m_s: f64,
    /// `eta_LH = (1 + U/c) / 2`.
    pub lighthill_efficiency: f64,
    /// `U > c`: Lighthill's efficiency is outside its theory.
    pub lighthill_efficiency_outside_theory: bool,
    /// `eta_F = T U / P`.
    pub froude_efficiency: Option<f64>,
    /// `P / U`.
    pub cost_of_transport_j_m: Option<f64>,
    pub energy: EnergyBalance,
}

/// The energy check of docs/model.md section 8, property 5.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EnergyBalance {
    pub mean_joint_power_w: f64,
    /// `(E_end - E_start) / duration`.
    pub kinetic_energy_rate_w: f64,
    pub mean_external_power_w: f64,
    /// `|P_joint - (dE/dt - P_ext)| / max(|P_joint|, tiny)`.
    pub relative_error: f64,
}

/// `x / y` where it means something.
/// Below this mean joint power the tail is still over the window (a microwatt: a 1 mN m motor
/// beating draws milliwatts), and the Froude efficiency, 0 N over 0 W, is not defined.
const MIN_POWER_W: f64 = 1e-6;

fn ratio(x: f64, y: f64) -> Option<f64> {
    (y.abs() > 1e-12 && x.is_finite()).then(|| x / y)
}

impl SwimReport {
    pub fn from_window(w: &Window, fish: &Fish, wavelength_m: f64) -> Self {
        let duration = w.duration_s();
        let displacement = w.end().centre_m - w.start().centre_m;
        let speed = displacement.norm() / duration;
        let direction = if displacement.norm() > 0.0 {
            displacement / displacement.norm()
        } else {
            Vec2::x()
        };
        let across = Vec2::new(-direction.y, direction.x);
        let f = WINDOW_PERIODS as f64 / duration;
        let bl = fish.body_length_m();
        let lateral = |s: &WindowSample| s.tail_tip_m.dot(&across);
        let a_tip = 0.5 * (w.max(lateral) - w.min(lateral));
        let thrust = w.mean(|s| s.lighthill_force_n.dot(&direction));
        let power = w.mean(|s| s.joint_power_w);
        let peak_torque = w.max(|s| s.peak_torque_n_m);
        let peak_rate = w.max(|s| s.peak_rate_rad_s);
        let peak_command_rate = w.max(|s| s.peak_command_rate_rad_s);
        let c = f * wavelength_m;
        let energy_rate = (w.end().kinetic_energy_j - w.start().kinetic_energy_j) / duration;
        let external = w.mean(|s| s.external_power_w);
        let balance_error = (power - (energy_rate - external)).abs() / power.abs().max(1e-12);
        Self {
            window_start_s: w.start().time_s,
            window_end_s: w.end().time_s,
            window_periods: WINDOW_PERIODS,
            frequency_hz: f,
            speed_m_s: speed,
            speed_bl_s: speed / bl,
            direction_deg: direction.y.atan2(direction.x).to_degrees(),
            yaw_amplitude_deg: (0.5 * (w.max(|s| s.heading_rad) - w.min(|s| s.heading_rad)))
                .to_degrees(),
            mean_yaw_rate_deg_s: ((w.end().heading_rad - w.start().heading_rad) / duration)
                .to_degrees(),
            thrust_n: thrust,
            mean_joint_power_w: power,
            peak_joint_torque_n_m: peak_torque,
            torque_to_stall_ratio: peak_torque / fish.servo.stall_torque_n_m,
            torque_limited_share: w.mean(|s| s.torque_limited),
            peak_servo_rate_rad_s: peak_rate,
            servo_rate_to_max_ratio: peak_rate / fish.servo.max_rate_rad_s,
            peak_command_rate_rad_s: peak_command_rate,
            command_rate_to_max_ratio: peak_command_rate / fish.servo.max_rate_rad_s,
            tail_tip_amplitude_m: a_tip,
            strouhal: ratio(2.0 * f * a_tip, speed),
            stride_bl: speed / (f * bl),
            wave_speed_m_s: c,
            lighthill_efficiency: 0.5 * (1.0 + speed / c),
            lighthill_efficiency_outside_theory: speed > c,
            // At rest (a run that ends with the tail still) the efficiency is 0 N over 0 W: not
            // a figure. A weak fish that crawls has both, however small.
            froude_efficiency: (power.abs() > MIN_POWER_W)
                .then(|| ratio(thrust * speed, power))
                .flatten(),
            cost_of_transport_j_m: ratio(power, speed),
            energy: EnergyBalance {
                mean_joint_power_w: power,
                kinetic_energy_rate_w: energy_rate,
                mean_external_power_w: external,
                relative_error: balance_error,
            },
        }
    }
}
