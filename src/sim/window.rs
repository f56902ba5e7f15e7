//! The report window (docs/model.md section 6): the last K full tail-beat periods of a run, between
//! crossings of the phase through multiples of `2 pi` (interpolated between steps), starting at
//! least 20 periods and 30 s after the start.

use super::simulation::StepSample;
use crate::model::Vec2;
use std::collections::VecDeque;
use std::f64::consts::TAU;

/// Periods in the window.
pub const WINDOW_PERIODS: usize = 5;
/// The window may start no earlier than this many periods...
pub const MIN_START_PERIODS: u64 = 20;
/// ...and no earlier than this many seconds after the start.
pub const MIN_START_S: f64 = 30.0;

/// A phase within this of a multiple of `2 pi` counts as having reached it, so that a run whose
/// integrated phase lands a rounding error short of a period boundary still closes that period.
/// Summing 10^5 to 10^6 steps of phase leaves rounding errors of 1e-8 to 1e-7 rad; at 1e-9 a run
/// whose end fell on a boundary closed that period or not depending on the step size.
const CROSSING_TOLERANCE_RAD: f64 = 1e-6;

/// The per-step quantities the report needs.
#[derive(Clone, Copy, Debug)]
pub struct WindowSample {
    pub time_s: f64,
    pub phase_rad: f64,
    pub centre_m: Vec2,
    pub heading_rad: f64,
    pub tail_tip_m: Vec2,
    pub lighthill_force_n: Vec2,
    pub joint_power_w: f64,
    pub external_power_w: f64,
    pub kinetic_energy_j: f64,
    pub peak_torque_n_m: f64,
    pub peak_rate_rad_s: f64,
    /// The larger `|q_jc'|`: what the gait asks of the servos (the lag servo's own rate never
    /// reaches its top speed, so this is what tells whether it can follow).
    pub peak_command_rate_rad_s: f64,
    /// 1 while a joint is held at the edge of its motor's torque, else 0 (its mean over the
    /// window is the share of the time the torque limits the gait).
    pub torque_limited: f64,
}

impl From<&StepSample> for WindowSample {
    fn from(s: &StepSample) -> Self {
        Self {
            time_s: s.time_s,
            phase_rad: s.phase_rad,
            centre_m: s.centre_of_mass_m,
            heading_rad: s.heading_rad,
            tail_tip_m: s.tail_tip_m,
            lighthill_force_n: s.lighthill_force_n,
            joint_power_w: s.joint_power_w,
            external_power_w: s.external_power_w,
            kinetic_energy_j: s.kinetic_energy_j,
            peak_torque_n_m: s.joint_torque_n_m[0].abs().max(s.joint_torque_n_m[1].abs()),
            peak_rate_rad_s: s.joint_rate_rad_s[0].abs().max(s.joint_rate_rad_s[1].abs()),
            peak_command_rate_rad_s: s.joint_command_rate_rad_s[0]
                .abs()
                .max(s.joint_command_rate_rad_s[1].abs()),
            torque_limited: if s.torque_limited[0] || s.torque_limited[1] {
                1.0
            } else {
                0.0
            },
        }
    }
}

impl WindowSample {
    /// Linear interpolation between two samples (for the window's ends).
    fn lerp(a: &Self, b: &Self, u: f64) -> Self {
        let l = |x: f64, y: f64| x + u * (y - x);
        let lv = |x: Vec2, y: Vec2| x + u * (y - x);
        Self {
            time_s: l(a.time_s, b.time_s),
            phase_rad: l(a.phase_rad, b.phase_rad),
            centre_m: lv(a.centre_m, b.centre_m),
            heading_rad: l(a.heading_rad, b.heading_rad),
            tail_tip_m: lv(a.tail_tip_m, b.tail_tip_m),
            lighthill_force_n: lv(a.lighthill_force_n, b.lighthill_force_n),
            joint_power_w: l(a.joint_power_w, b.joint_power_w),
            external_power_w: l(a.external_power_w, b.external_power_w),
            kinetic_energy_j: l(a.kinetic_energy_j, b.kinetic_energy_j),
            peak_torque_n_m: l(a.peak_torque_n_m, b.peak_torque_n_m),
            peak_rate_rad_s: l(a.peak_rate_rad_s, b.peak_rate_rad_s),
            peak_command_rate_rad_s: l(a.peak_command_rate_rad_s, b.peak_command_rate_rad_s),
            torque_limited: l(a.torque_limited, b.torque_limited),
        }
    }
}

/// A crossing of the phase through `2 pi n`, interpolated between two steps.
#[derive(Clone, Copy, Debug)]
struct Crossing {
    period: u64,
    sample: WindowSample,
}

/// The samples of a closed window, its ends interpolated onto the crossings.
#[derive(Clone, Debug)]
pub struct Window {
    /// Interpolated start, the samples strictly inside, interpolated end.
    pub samples: Vec<WindowSample>,
    pub first_period: u64,
}

impl Window {
    pub fn start(&self) -> &WindowSample {
        &self.samples[0]
    }

    pub fn end(&self) -> &WindowSample {
        &self.samples[self.samples.len() - 1]
    }

    pub fn duration_s(&self) -> f64 {
        self.end().time_s - self.start().time_s
    }

    /// Time average of `f` by the trapezoidal rule.
    pub fn mean(&self, f: impl Fn(&WindowSample) -> f64) -> f64 {
        let integral: f64 = self
            .samples
            .windows(2)
            .map(|w| 0.5 * (f(&w[0]) + f(&w[1])) * (w[1].time_s - w[0].time_s))
            .sum();
        integral / self.duration_s()
    }

    pub fn max(&self, f: impl Fn(&WindowSample) -> f64) -> f64 {
        self.samples.iter().map(f).fold(f64::NEG_INFINITY, f64::max)
    }

    pub fn min(&self, f: impl Fn(&WindowSample) -> f64) -> f64 {
        self.samples.iter().map(f).fold(f64::INFINITY, f64::min)
    }
}

/// Follows a run step by step and keeps just the samples that the last window can need.
#[derive(Clone, Debug, Default)]
pub struct WindowTracker {
    samples: VecDeque<WindowSample>,
    crossings: VecDeque<Crossing>,
}

fn period_index(phase_rad: f64) -> i64 {
    ((phase_rad + CROSSING_TOLERANCE_RAD) / TAU).floor() as i64
}

impl WindowTracker {
    pub fn push(&mut self, sample: WindowSample) {
        if let Some(prev) = self.samples.back() {
            let (k0, k1) = (period_index(prev.phase_rad), period_index(sample.phase_rad));
            for k in (k0 + 1)..=k1 {
                let target = k as f64 * TAU;
                let span = sample.phase_rad - prev.phase_rad;
                let u = ((target - prev.phase_rad) / span).clamp(0.0, 1.0);
                self.crossings.push_back(Crossing {
                    period: k as u64,
                    sample: WindowSample::lerp(prev, &sample, u),
                });
            }
            while self.crossings.len() > WINDOW_PERIODS + 1 {
                self.crossings.pop_front();
            }
        }
        self.samples.push_back(sample);
        // Keep one sample at or before the oldest crossing that a window can start on; before
        // the first crossing (the wave standing still, say) only the newest one is needed.
        match self.crossings.front() {
            Some(first) => {
                let t0 = first.sample.time_s;
                while self.samples.len() > 1 && self.samples[1].time_s <= t0 {
                    self.samples.pop_front();
                }
            }
            None => {
                while self.samples.len() > 1 {
                    self.samples.pop_front();
                }
            }
        }
    }

    /// Whether the last `K` periods form a window that starts late enough.
    pub fn ready(&self) -> bool {
        self.crossings.len() == WINDOW_PERIODS + 1 && {
            let first = &self.crossings[0];
            first.period >= MIN_START_PERIODS && first.sample.time_s >= MIN_START_S - 1e-9
        }
    }

    /// The window over the last `K` full periods, if [`Self::ready`].
    pub fn window(&self) -> Option<Window> {
        if !self.ready() {
            return None;
        }
        let start = &self.crossings[0];
        let end = &self.crossings[WINDOW_PERIODS];
        let (t0, t1) = (start.sample.time_s, end.sample.time_s);
        let mut samples = vec![start.sample];
        samples.extend(
            self.samples
                .iter()
                .filter(|s| s.time_s > t0 && s.time_s < t1)
                .copied(),
        );
        samples.push(end.sample);
        Some(Window {
            samples,
            first_period: start.period,
        })
    }
}

/// How long a run from rest needs at a steady `frequency_hz` before the report window closes:
/// its start at least [`MIN_START_S`] and [`MIN_START_PERIODS`] periods in, then
/// [`WINDOW_PERIODS`] periods.
pub fn run_needed_for_report_s(frequency_hz: f64) -> f64 {
    let period_s = 1.0 / frequency_hz.max(1e-3);
    MIN_START_S.max(MIN_START_PERIODS as f64 * period_s) + WINDOW_PERIODS as f64 * period_s
}
