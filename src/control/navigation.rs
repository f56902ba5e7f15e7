//! Navigation toward a goal (docs/model.md section 6): steer the bias by the heading error to the
//! goal, measured against the heading averaged over the last tail beat so that the beat's own
//! yaw oscillation does not make the command chatter.

use super::approach::{Approach, ApproachWatch};
use crate::model::Vec2;
use crate::model::angle::wrap_angle;
use std::collections::VecDeque;
use std::f64::consts::TAU;

/// Navigation gains and limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavigationGains {
    /// `K_psi`: bias per radian of heading error.
    pub heading_gain: f64,
    /// `b_max`.
    pub max_bias_rad: f64,
    /// Arrived within this distance of the goal (`0.5 BL`).
    pub arrival_radius_m: f64,
    /// Give up after this long (120 s).
    pub give_up_after_s: f64,
}

/// What navigation decided at one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavigationCommand {
    pub bias_command_rad: f64,
    pub heading_error_rad: f64,
    pub distance_m: f64,
    pub arrived: bool,
    pub gave_up: bool,
}

/// The mean of the unwrapped heading over the last `2 pi` of phase: a moving average in phase,
/// kept as a running integral `I(theta) = int psi dtheta` sampled at each step. The headings
/// given may be wrapped (a camera's are, at +-180 degrees): each is unwrapped against the last
/// before it is averaged, so that a fish heading 175 degrees and wagging across 180 averages
/// to 175, not to the mean of 170 and -170.
#[derive(Clone, Debug, Default)]
pub struct PhaseAveragedHeading {
    /// `(theta, I(theta), psi)` samples, `psi` unwrapped; the first one is at or before
    /// `theta_now - 2 pi`.
    samples: VecDeque<(f64, f64, f64)>,
}

impl PhaseAveragedHeading {
    /// Adds the heading at phase `phase_rad` (phases never decrease) and returns the filtered
    /// heading: the mean over the last period, or `psi` itself before one period has passed;
    /// on the same branch as `heading_rad` (within half a turn of it).
    pub fn update(&mut self, phase_rad: f64, heading_rad: f64) -> f64 {
        let given = heading_rad;
        // No sample is a turn from the last: the shortest way round is the way it went.
        let heading_rad = match self.samples.back() {
            Some(&(_, _, last)) => last + wrap_angle(heading_rad - last),
            None => heading_rad,
        };
        let on_given_branch = |mean: f64| given + wrap_angle(mean - heading_rad);
        let integral = match self.samples.back() {
            Some(&(theta, i, psi)) => i + 0.5 * (psi + heading_rad) * (phase_rad - theta),
            None => 0.0,
        };
        self.samples.push_back((phase_rad, integral, heading_rad));
        let start = phase_rad - TAU;
        while self.samples.len() > 2 && self.samples[1].0 <= start {
            self.samples.pop_front();
        }
        let (t0, i0, p0) = self.samples[0];
        if t0 > start || self.samples.len() < 2 {
            return given;
        }
        // Interpolate the integral at theta_now - 2 pi inside the first interval (psi linear).
        let (t1, _, p1) = self.samples[1];
        let u = if t1 > t0 {
            (start - t0) / (t1 - t0)
        } else {
            0.0
        };
        let psi_start = p0 + u * (p1 - p0);
        let i_start = i0 + 0.5 * (p0 + psi_start) * (start - t0);
        on_given_branch((integral - i_start) / TAU)
    }
}

/// Navigation toward a fixed goal.
#[derive(Clone, Debug)]
pub struct Navigator {
    pub goal_m: Vec2,
    pub gains: NavigationGains,
    heading: PhaseAveragedHeading,
    /// The approach: a goal inside the fish's tightest turn is come at from outside it.
    pub approach: ApproachWatch,
}

impl Navigator {
    pub fn new(goal_m: Vec2, gains: NavigationGains) -> Self {
        Self {
            goal_m,
            gains,
            heading: PhaseAveragedHeading::default(),
            approach: ApproachWatch::new(0.0),
        }
    }

    /// The bias command for the next step, from the current time, phase, heading and centre of
    /// mass `C`.
    pub fn update(
        &mut self,
        time_s: f64,
        phase_rad: f64,
        heading_rad: f64,
        centre_m: Vec2,
    ) -> NavigationCommand {
        let filtered = self.heading.update(phase_rad, heading_rad);
        let to_goal = self.goal_m - centre_m;
        let bearing = to_goal.y.atan2(to_goal.x);
        let error = wrap_angle(bearing - filtered);
        let b_max = self.gains.max_bias_rad;
        let distance = to_goal.norm();
        let approach = self
            .approach
            .observe(time_s, centre_m, heading_rad, self.goal_m)
            .approach;
        let bias = if approach == Approach::SwingOut {
            0.0
        } else {
            (self.gains.heading_gain * error).clamp(-b_max, b_max)
        };
        NavigationCommand {
            bias_command_rad: bias,
            heading_error_rad: error,
            distance_m: distance,
            arrived: distance < self.gains.arrival_radius_m,
            gave_up: time_s >= self.gains.give_up_after_s || approach == Approach::GiveUp,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn phase_average_removes_the_beat_and_keeps_the_trend() {
        let mut f = PhaseAveragedHeading::default();
        let mut last = 0.0;
        for k in 0..5000 {
            let theta = k as f64 * 0.01;
            // A slow turn at 0.02 rad per radian of phase plus a beat-synchronous wiggle.
            let psi = 0.02 * theta + 0.1 * theta.sin();
            last = f.update(theta, psi);
        }
        let theta_now = 4999.0 * 0.01;
        // The mean of a linear trend over the last period is its value half a period back.
        let expected = 0.02 * (theta_now - PI);
        assert!((last - expected).abs() < 1e-4, "{last} vs {expected}");
    }

    #[test]
    fn a_heading_wrapped_at_180_degrees_averages_on_the_circle() {
        // A fish heading 175 degrees, wagging 10 degrees either way, its heading wrapped to
        // (-180, 180] as a camera gives it; and one turning through 180 at a steady rate.
        for (mean_deg, turn_deg_per_rad) in
            [(175.0, 0.0), (180.0, 0.0), (-179.0, 0.0), (150.0, 1.0)]
        {
            let mut f = PhaseAveragedHeading::default();
            let (mut last, mut given, mut truth) = (0.0, 0.0, 0.0);
            for k in 0..5000 {
                let theta = k as f64 * 0.01;
                let psi = (mean_deg + turn_deg_per_rad * theta).to_radians()
                    + 10f64.to_radians() * theta.sin();
                given = wrap_angle(psi);
                last = f.update(theta, given);
                truth = (mean_deg + turn_deg_per_rad * (theta - PI)).to_radians();
            }
            let error = wrap_angle(last - truth).to_degrees();
            assert!(
                error.abs() < 0.01,
                "{mean_deg} deg: filtered {} deg",
                last.to_degrees()
            );
            assert!(
                (last - given).abs() < PI,
                "on the given branch: {last} for {given}"
            );
        }
    }

    #[test]
    fn bias_is_limited_and_points_toward_the_goal() {
        let gains = NavigationGains {
            heading_gain: 0.8,
            max_bias_rad: 20f64.to_radians(),
            arrival_radius_m: 0.37,
            give_up_after_s: 120.0,
        };
        let mut nav = Navigator::new(Vec2::new(0.0, 10.0), gains);
        let c = nav.update(0.0, 0.0, 0.0, Vec2::zeros());
        assert!(
            (c.bias_command_rad - gains.max_bias_rad).abs() < 1e-12,
            "goal on the left"
        );
        assert!(!c.arrived && !c.gave_up);
        let mut nav = Navigator::new(Vec2::new(5.0, -0.1), gains);
        let c = nav.update(0.0, 0.0, 0.0, Vec2::zeros());
        assert!(c.bias_command_rad < 0.0 && c.bias_command_rad > -gains.max_bias_rad);
    }
}
