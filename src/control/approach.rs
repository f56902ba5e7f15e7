//! A waypoint the fish cannot turn onto (docs/navigation.md): one that lies inside its tightest
//! turn. Steering at its limit toward such a point, the fish circles it for ever, as near as the
//! turn lets it and never nearer. [`ApproachWatch`] sees it in the poses: after a quarter turn
//! without coming nearer, the circle through the path swum since (its start, its middle and
//! now) holds the waypoint; or, whatever the path's shape, a whole turn went by without coming
//! nearer. It then has the fish swim straight for two of that circle's radii: from there the
//! waypoint is outside the turn toward it, and the fish comes at it from outside. A waypoint not
//! reached within [`GIVE_UP_AFTER_S`] is given up.
//!
//! Pure: it is told each pose (time, head, heading) and the waypoint.

use crate::model::Vec2;
use crate::model::angle::wrap_angle;
use std::f64::consts::TAU;

/// A waypoint not reached in this long is given up (s).
pub const GIVE_UP_AFTER_S: f64 = 60.0;
/// Nearer by this much is progress (m): less is the poses' noise.
const PROGRESS_M: f64 = 0.05;
/// The straight swim out, in turning radii: at two, the waypoint is outside the turn toward it
/// wherever it was inside (the turn's centre moves two radii away along the fish's path); a
/// tenth more for the turn's own spread.
const SWING_OUT_RADII: f64 = 2.2;

/// What the approach should do now.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Approach {
    /// Steer toward the waypoint.
    Steer,
    /// Swim straight (the steering centred) to come at it from outside the turn.
    SwingOut,
    /// It was not reached in time: give it up.
    GiveUp,
}

/// A straight swim out in progress.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Swing {
    left_m: f64,
}

/// Watches one waypoint's approach.
#[derive(Clone, Debug, PartialEq)]
pub struct ApproachWatch {
    started_s: f64,
    nearest_m: f64,
    /// Heading turned (signed, rad) and path swum (m) since the fish was last nearer.
    turned_rad: f64,
    path_m: f64,
    /// `(heading turned so far, head)` at each pose since the fish was last nearer.
    since_nearer: Vec<(f64, Vec2)>,
    last: Option<(Vec2, f64)>,
    swing: Option<Swing>,
    /// The turn's radius the last circling measured (m).
    pub measured_radius_m: Option<f64>,
}

/// What the watch saw this pose, for the operator.
#[derive(Clone, Debug, PartialEq)]
pub struct ApproachSaid {
    pub approach: Approach,
    pub event: Option<String>,
}

impl ApproachWatch {
    /// A waypoint's approach from `time_s`.
    pub fn new(time_s: f64) -> Self {
        Self {
            started_s: time_s,
            nearest_m: f64::INFINITY,
            turned_rad: 0.0,
            path_m: 0.0,
            since_nearer: Vec::new(),
            last: None,
            swing: None,
            measured_radius_m: None,
        }
    }

    /// How long the approach has lasted at `time_s` (s).
    pub fn elapsed_s(&self, time_s: f64) -> f64 {
        time_s - self.started_s
    }

    /// What to do at `time_s` between poses: what the last pose said, or give up.
    pub fn between_poses(&self, time_s: f64) -> Approach {
        if self.elapsed_s(time_s) >= GIVE_UP_AFTER_S {
            Approach::GiveUp
        } else if self.swing.is_some() {
            Approach::SwingOut
        } else {
            Approach::Steer
        }
    }

    /// A pose at `time_s`: the head at `head_m` heading `heading_rad`, the waypoint at
    /// `waypoint_m`.
    pub fn observe(
        &mut self,
        time_s: f64,
        head_m: Vec2,
        heading_rad: f64,
        waypoint_m: Vec2,
    ) -> ApproachSaid {
        let distance_m = (waypoint_m - head_m).norm();
        if self.elapsed_s(time_s) >= GIVE_UP_AFTER_S {
            return ApproachSaid {
                approach: Approach::GiveUp,
                event: None,
            };
        }
        let step_m = self.last.map_or(0.0, |(p, _)| (head_m - p).norm());
        let turn_rad = self.last.map_or(0.0, |(_, h)| wrap_angle(heading_rad - h));
        self.last = Some((head_m, heading_rad));
        if let Some(swing) = &mut self.swing {
            swing.left_m -= step_m;
            if swing.left_m > 0.0 {
                return ApproachSaid {
                    approach: Approach::SwingOut,
                    event: None,
                };
            }
            self.swing = None;
            self.nearest_m = distance_m;
            self.restart();
            return ApproachSaid {
                approach: Approach::Steer,
                event: Some(format!(
                    "outside the turn: steering for the waypoint again, {distance_m:.2} m away"
                )),
            };
        }
        if distance_m < self.nearest_m - PROGRESS_M {
            self.nearest_m = distance_m;
            self.restart();
        } else {
            self.turned_rad += turn_rad;
            self.path_m += step_m;
        }
        self.since_nearer.push((self.turned_rad, head_m));
        let circle = self.circle_swum();
        let inside = circle.is_some_and(|(c, r)| (waypoint_m - c).norm() < r);
        if inside || self.turned_rad.abs() >= TAU {
            let radius_m = match circle {
                Some((_, r)) if inside => r,
                _ => self.path_m / self.turned_rad.abs(),
            };
            self.measured_radius_m = Some(radius_m);
            self.swing = Some(Swing {
                left_m: SWING_OUT_RADII * radius_m,
            });
            self.restart();
            return ApproachSaid {
                approach: Approach::SwingOut,
                event: Some(format!(
                    "circling {distance_m:.2} m from the waypoint, which is inside the fish's \
                     tightest turn (radius {radius_m:.2} m, as swum): swimming straight {:.2} m \
                     to come at it from outside",
                    SWING_OUT_RADII * radius_m
                )),
            };
        }
        ApproachSaid {
            approach: Approach::Steer,
            event: None,
        }
    }
}

impl ApproachWatch {
    fn restart(&mut self) {
        self.turned_rad = 0.0;
        self.path_m = 0.0;
        self.since_nearer.clear();
    }

    /// The circle through the path swum since the fish was last nearer (its centre and radius,
    /// m), once that path has turned a quarter circle: through its first pose, the pose where
    /// it had turned half as far, and the last.
    fn circle_swum(&self) -> Option<(Vec2, f64)> {
        let &(turned, c) = self.since_nearer.last()?;
        if turned.abs() < QUARTER_TURN_RAD {
            return None;
        }
        let (_, a) = self.since_nearer[0];
        let middle = self
            .since_nearer
            .iter()
            .find(|(t, _)| t.abs() >= turned.abs() / 2.0)?;
        circumcircle(a, middle.1, c)
    }
}

/// A quarter turn (rad): the path is judged a circle from then on.
const QUARTER_TURN_RAD: f64 = std::f64::consts::FRAC_PI_2;

/// The circle through three points (centre, radius), `None` if they are in a line.
fn circumcircle(a: Vec2, b: Vec2, c: Vec2) -> Option<(Vec2, f64)> {
    let d = 2.0 * (a.x * (b.y - c.y) + b.x * (c.y - a.y) + c.x * (a.y - b.y));
    if d.abs() < 1e-9 {
        return None;
    }
    let (a2, b2, c2) = (a.norm_squared(), b.norm_squared(), c.norm_squared());
    let centre = Vec2::new(
        (a2 * (b.y - c.y) + b2 * (c.y - a.y) + c2 * (a.y - b.y)) / d,
        (a2 * (c.x - b.x) + b2 * (a.x - c.x) + c2 * (b.x - a.x)) / d,
    );
    Some((centre, (a - centre).norm()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fish swimming at 0.3 m/s on a circle of `radius_m` around `centre`, wagging its head,
    /// seen at 30 fps; the waypoint at `goal`.
    fn circling(radius_m: f64, goal: Vec2, seconds: f64) -> (ApproachWatch, Vec<ApproachSaid>) {
        let mut watch = ApproachWatch::new(0.0);
        let mut said = vec![];
        let omega = 0.3 / radius_m;
        for k in 0..(seconds * 30.0) as usize {
            let t = k as f64 / 30.0;
            let a = omega * t;
            let head = Vec2::new(radius_m * a.sin(), radius_m * (1.0 - a.cos()));
            let heading = wrap_angle(a + 0.1 * (std::f64::consts::TAU * t).sin());
            let s = watch.observe(t, head, heading, goal);
            said.push(s);
        }
        (watch, said)
    }

    #[test]
    fn a_fish_circling_a_waypoint_inside_its_turn_swims_out_two_radii() {
        // The turn's centre is (0, 0.55); the waypoint 0.1 m from it, inside: the fish never
        // comes nearer than 0.45 m.
        let (watch, said) = circling(0.55, Vec2::new(0.1, 0.55), 20.0);
        let first = said
            .iter()
            .position(|s| s.approach == Approach::SwingOut)
            .expect("the circling is seen");
        // The nearest point is a quarter turn in (2 pi 0.55 m / 4 at 0.3 m/s: 2.9 s), the last
        // 5 cm nearer a little before; seen a quarter turn after that.
        let t = first as f64 / 30.0;
        assert!((4.5..6.0).contains(&t), "seen at {t} s");
        let r = watch.measured_radius_m.unwrap();
        assert!((r - 0.55).abs() < 0.02, "radius {r}");
        assert!(said[first].event.as_ref().unwrap().contains("inside"));
    }

    #[test]
    fn a_fish_turning_toward_a_waypoint_outside_its_turn_is_left_to_steer() {
        // The same circle, the waypoint behind the fish but outside the turn: the fish turns
        // half a circle before it comes nearer, and is not sent out.
        let (_, said) = circling(0.55, Vec2::new(-0.9, 1.6), 5.7);
        assert!(
            said.iter().all(|s| s.approach == Approach::Steer),
            "{:?}",
            said.iter().find(|s| s.event.is_some())
        );
    }

    #[test]
    fn a_fish_coming_nearer_is_left_to_steer_and_a_waypoint_never_reached_is_given_up() {
        let mut watch = ApproachWatch::new(0.0);
        for k in 0..1900 {
            let t = k as f64 / 30.0;
            let head = Vec2::new(0.3 * t, 0.0);
            let s = watch.observe(t, head, 0.05 * (6.0 * t).sin(), Vec2::new(2000.0, 0.0));
            let want = if t < GIVE_UP_AFTER_S {
                Approach::Steer
            } else {
                Approach::GiveUp
            };
            assert_eq!(s.approach, want, "at {t} s");
        }
    }
}
