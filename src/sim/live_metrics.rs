//! Section-6 quantities over the last full tail-beat period, updated at the control rate for the
//! live display (the reports of `sim --headless` use the exact per-step window instead).

use super::simulation::StepSample;
use crate::model::Vec2;
use std::collections::VecDeque;
use std::f64::consts::TAU;

#[derive(Clone, Copy, Debug, PartialEq)]
struct LiveSample {
    time_s: f64,
    phase_rad: f64,
    centre_m: Vec2,
    tail_tip_m: Vec2,
    heading_rad: f64,
    joint_power_w: f64,
    lighthill_force_n: Vec2,
}

/// The live figures; `None` where undefined (no motion, no power).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LiveValues {
    pub speed_m_s: f64,
    pub speed_bl_s: f64,
    pub yaw_amplitude_deg: f64,
    pub strouhal: Option<f64>,
    pub lighthill_efficiency: Option<f64>,
    pub froude_efficiency: Option<f64>,
    pub cost_of_transport_j_m: Option<f64>,
    pub mean_power_w: f64,
}

#[derive(Clone, Debug, Default)]
pub struct LiveMetrics {
    samples: VecDeque<LiveSample>,
    pub current: Option<LiveValues>,
}

impl LiveMetrics {
    /// Adds one tick's physics and recomputes over the last full period.
    pub fn push(&mut self, s: &StepSample, body_length_m: f64, wavelength_m: f64) {
        self.samples.push_back(LiveSample {
            time_s: s.time_s,
            phase_rad: s.phase_rad,
            centre_m: s.centre_of_mass_m,
            tail_tip_m: s.tail_tip_m,
            heading_rad: s.heading_rad,
            joint_power_w: s.joint_power_w,
            lighthill_force_n: s.lighthill_force_n,
        });
        let start_phase = s.phase_rad - TAU;
        while self.samples.len() > 2 && self.samples[1].phase_rad <= start_phase {
            self.samples.pop_front();
        }
        let first = self.samples[0];
        self.current = (first.phase_rad <= start_phase && s.time_s > first.time_s)
            .then(|| self.compute(body_length_m, wavelength_m));
    }

    fn compute(&self, body_length_m: f64, wavelength_m: f64) -> LiveValues {
        let (a, b) = (self.samples[0], self.samples[self.samples.len() - 1]);
        let duration = b.time_s - a.time_s;
        let d = b.centre_m - a.centre_m;
        let speed = d.norm() / duration;
        let dir = if d.norm() > 0.0 {
            d / d.norm()
        } else {
            Vec2::x()
        };
        let across = Vec2::new(-dir.y, dir.x);
        let n = self.samples.len() as f64;
        let (mut lo, mut hi, mut psi_lo, mut psi_hi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let (mut power, mut thrust) = (0.0, 0.0);
        for s in &self.samples {
            let y = s.tail_tip_m.dot(&across);
            lo = lo.min(y);
            hi = hi.max(y);
            psi_lo = psi_lo.min(s.heading_rad);
            psi_hi = psi_hi.max(s.heading_rad);
            power += s.joint_power_w / n;
            thrust += s.lighthill_force_n.dot(&dir) / n;
        }
        let f = (b.phase_rad - a.phase_rad) / TAU / duration;
        let moving = speed > 1e-6;
        LiveValues {
            speed_m_s: speed,
            speed_bl_s: speed / body_length_m,
            yaw_amplitude_deg: (0.5 * (psi_hi - psi_lo)).to_degrees(),
            strouhal: moving.then(|| 2.0 * f * 0.5 * (hi - lo) / speed),
            lighthill_efficiency: (f > 0.0).then(|| 0.5 * (1.0 + speed / (f * wavelength_m))),
            froude_efficiency: (moving && power > 1e-9).then(|| thrust * speed / power),
            cost_of_transport_j_m: moving.then(|| power / speed),
            mean_power_w: power,
        }
    }
}
