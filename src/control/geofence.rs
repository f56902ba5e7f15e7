//! The tank's walls as a geofence (docs/navigation.md): a rectangle of floor, shrunk by a
//! margin, that the fish's nose must stay inside.
//!
//! The fence is a shield on the steering. The fish is safe while it has a way out: a turn at
//! the fence's bias, commanded now and held, whose whole circle (the nose's path round it,
//! measured on the model from the fish's speed and steering) lies inside the margin. A fish
//! that has one can circle inside the tank for ever. Each tick the fence lets the mode's
//! steering through if the fish would still have a way out a moment later; otherwise it
//! takes the way out it has now; and where it has none, no turn avoids the wall and the
//! tail is stopped. Pure geometry on numbers the caller measured.

use crate::model::Vec2;

/// The fence's verdict for one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FenceAction {
    /// The mode's steering keeps a way out: nothing to do.
    Clear,
    /// Turn away: the bias to steer with (rad, positive to the left), the wall the fish is
    /// nearest (the one the turn avoids) and the nose's clearance from its margin (m).
    TurnAway {
        bias_rad: f64,
        /// The plan the turn follows (the held one where it was kept).
        plan: Plan,
        wall: Wall,
        clearance_m: f64,
    },
    /// No turn keeps the nose inside the margin any more: stop the tail, E-STOP, and glide.
    Stop { wall: Wall, clearance_m: f64 },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Wall {
    /// x = x_min, x = x_max, y = y_min, y = y_max.
    Left,
    Right,
    Near,
    Far,
}

impl Wall {
    pub fn name(self) -> &'static str {
        match self {
            Wall::Left => "x-min wall",
            Wall::Right => "x-max wall",
            Wall::Near => "y-min wall",
            Wall::Far => "y-max wall",
        }
    }
}

/// One escape turn, measured on the model: the fence's bias commanded at a moment and held
/// until the fish circles steadily. All in the head's frame at that moment.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Escape {
    /// The turn circle's centre from the head link's centre (m): ahead along the heading,
    /// and aside toward the turn.
    pub centre_ahead_m: f64,
    pub centre_aside_m: f64,
    /// The radius about that centre that holds the nose's whole path from the moment the
    /// bias is commanded on (the run while the steering takes hold, the turn's tightening,
    /// the beat's own sway) (m).
    pub reach_m: f64,
}

impl Escape {
    fn lerp(a: &Escape, b: &Escape, t: f64) -> Escape {
        let l = |x: f64, y: f64| x + (y - x) * t;
        Escape {
            centre_ahead_m: l(a.centre_ahead_m, b.centre_ahead_m),
            centre_aside_m: l(a.centre_aside_m, b.centre_aside_m),
            reach_m: l(a.reach_m, b.reach_m),
        }
    }
}

/// The escape turns of one gait (`src/sim/manoeuvre.rs` swims them): for each of several
/// biases, the fish started from rest at that bias and the escape commanded after ever
/// longer swims, from the standing start to the steady swim. The fish is taken as
/// mirror-symmetric: a turn to the right from a bias `b` is the turn to the left from `-b`,
/// mirrored.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EscapeTable {
    /// Bias rising.
    pub rows: Vec<EscapeRow>,
    /// The steering's time constant (s): how the bias the fish has follows its command.
    pub steering_time_constant_s: f64,
    /// The glide with the tail stopped: `(speed (m/s), distance to a stop (m))`, speed
    /// falling (none: unknown, taken as endless).
    pub glide: Vec<(f64, f64)>,
}

/// The escapes from the swims at one bias.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EscapeRow {
    /// The bias swum at (rad, positive toward the escape's side).
    pub bias_rad: f64,
    /// `(speed when the escape was commanded (m/s), escape)`, speed rising: from rest to the
    /// steady swim's speed.
    pub by_speed: Vec<(f64, Escape)>,
}

impl EscapeRow {
    /// At `speed_m_s`, between the two swims about it (the slowest below them, the fastest
    /// above).
    fn read(&self, speed_m_s: f64) -> Escape {
        let e = &self.by_speed;
        match e.len() {
            0 => Escape::default(),
            1 => e[0].1,
            n => {
                let i = e.partition_point(|(v, _)| *v < speed_m_s).clamp(1, n - 1);
                let ((v0, a), (v1, b)) = (e[i - 1], e[i]);
                let t = ((speed_m_s - v0) / (v1 - v0).max(1e-12)).clamp(0.0, 1.0);
                Escape::lerp(&a, &b, t)
            }
        }
    }
}

/// A glide ends below this speed (m/s): a fish drifting slower is stopped for the fence.
pub const GLIDE_STOPPED_M_S: f64 = 0.02;

impl EscapeTable {
    /// The glide's distance from `speed_m_s` (m): read off the swum glide, and beyond its
    /// start (a fish faster than the gait's cruise) grown in proportion to the speed; endless
    /// where no glide was swum.
    pub fn stopping_m(&self, speed_m_s: f64) -> f64 {
        if speed_m_s <= GLIDE_STOPPED_M_S {
            return 0.0;
        }
        let Some(&(top, top_d)) = self.glide.first() else {
            return f64::INFINITY;
        };
        if speed_m_s >= top {
            return top_d * speed_m_s / top.max(1e-9);
        }
        // The glide's speeds fall: find the pair about the speed.
        let i = self.glide.partition_point(|(s, _)| *s > speed_m_s);
        let (s0, d0) = self.glide[i.saturating_sub(1)];
        let (s1, d1) = self.glide[i.min(self.glide.len() - 1)];
        if (s0 - s1).abs() < 1e-12 {
            return d0;
        }
        d1 + (d0 - d1) * (speed_m_s - s1) / (s0 - s1)
    }

    /// The escape turn toward a side from a fish at `speed_m_s` whose bias is
    /// `bias_toward_rad` (positive toward that side): in each of the two rows about the bias,
    /// read at the speed, and between the rows in the bias.
    pub fn read(&self, speed_m_s: f64, bias_toward_rad: f64) -> Escape {
        let rows = &self.rows;
        match rows.len() {
            0 => Escape::default(),
            1 => rows[0].read(speed_m_s),
            n => {
                let i = rows
                    .partition_point(|r| r.bias_rad < bias_toward_rad)
                    .clamp(1, n - 1);
                let (a, b) = (&rows[i - 1], &rows[i]);
                let t = ((bias_toward_rad - a.bias_rad) / (b.bias_rad - a.bias_rad).max(1e-12))
                    .clamp(0.0, 1.0);
                Escape::lerp(&a.read(speed_m_s), &b.read(speed_m_s), t)
            }
        }
    }
}

/// The fish as the fence sees it this tick: where its head is, now (the measured pose
/// carried on by its age), its speed and the bias it has (the commands it was given, through
/// the steering's lag).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FishNow {
    pub head_m: Vec2,
    pub heading_rad: f64,
    pub speed_m_s: f64,
    pub bias_rad: f64,
    /// The bias the fish's turn has caught up with (rad): the bias through the body's own
    /// yaw response, which lags it again. A turn is judged on the less favourable of the two.
    pub turning_rad: f64,
    /// From the head link's centre to the nose (m).
    pub nose_ahead_m: f64,
}

impl FishNow {
    pub fn nose_m(&self) -> Vec2 {
        self.head_m + Vec2::new(self.heading_rad.cos(), self.heading_rad.sin()) * self.nose_ahead_m
    }
}

/// Room kept on every escape for what the model's reach leaves out (m): the camera's noise
/// on the pose (a millimetre and a third of a degree, half a metre from the turn's centre)
/// and the pose carried on over its latency.
const MEASUREMENT_ALLOWANCE_M: f64 = 0.03;

/// What a turn in progress needs on top of [`Geofence::factor`] to end.
const RELEASE_EXTRA: f64 = 0.1;

/// A turn whose reach passes the wall by less than this (m) grazes it: better than a stop
/// whose glide goes straight into it. Deeper than this (a tank too small for the fish's
/// circle), the tail is stopped and the operator told.
pub const GRAZE_M: f64 = 0.3;

/// The most a pose's age widens the look-ahead by (s): beyond it the measurement is about to
/// be called lost.
pub const MAX_LATE_S: f64 = 1.0;

/// How much more room (m) the other side's plan must have before a turn in progress that has
/// no room on its own side changes side. Heading straight at a wall, the two circles have
/// nearly the same room, and a fish turned to the better one frame by frame has its bias
/// reversed each time before it has built up: it swims straight on into the wall. A reversal
/// costs two of the steering's time constants, more than this is worth below it.
const SIDE_SWITCH_GAIN_M: f64 = 0.1;

/// The fence: the floor `[x_min, x_max] x [y_min, y_max]` (m) less `margin_m` all round.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Geofence {
    pub floor_min_m: [f64; 2],
    pub floor_max_m: [f64; 2],
    pub margin_m: f64,
    /// The safety factor on an escape's reach (1.2: a fifth more room round the turn).
    pub factor: f64,
    /// How far ahead the mode's steering is judged (s): it passes if the fish would still
    /// have a way out after this long of it.
    pub look_ahead_s: f64,
}

impl Geofence {
    /// The fence of a floor `width x length` (m) with its corner at the origin.
    pub fn of_floor(floor_m: (f64, f64), margin_m: f64) -> Self {
        Self {
            floor_min_m: [0.0, 0.0],
            floor_max_m: [floor_m.0, floor_m.1],
            margin_m,
            factor: 1.3,
            look_ahead_s: 0.1,
        }
    }

    /// The margin's line: `[x_min, x_max, y_min, y_max]`.
    pub fn inner_m(&self) -> [f64; 4] {
        [
            self.floor_min_m[0] + self.margin_m,
            self.floor_max_m[0] - self.margin_m,
            self.floor_min_m[1] + self.margin_m,
            self.floor_max_m[1] - self.margin_m,
        ]
    }

    /// Whether `p` is inside the margin's line.
    pub fn inside(&self, p: Vec2) -> bool {
        let [x0, x1, y0, y1] = self.inner_m();
        p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1
    }

    /// Each wall's clearance from `p` to the margin's line (m, negative beyond it).
    pub fn walls(&self, p: Vec2) -> [(Wall, f64); 4] {
        let [x0, x1, y0, y1] = self.inner_m();
        [
            (Wall::Left, p.x - x0),
            (Wall::Right, x1 - p.x),
            (Wall::Near, p.y - y0),
            (Wall::Far, y1 - p.y),
        ]
    }

    /// The wall `p` is nearest, and its clearance (m).
    pub fn nearest_wall(&self, p: Vec2) -> (Wall, f64) {
        self.walls(p).into_iter().fold(
            (Wall::Left, f64::INFINITY),
            |a, b| if b.1 < a.1 { b } else { a },
        )
    }

    /// The room an escape to `side` (+1 left, -1 right) leaves (m): the least distance from
    /// the disc of its reach (times `factor`) to the margin's lines, negative where the disc
    /// crosses one.
    pub fn escape_room(
        &self,
        head_m: Vec2,
        heading_rad: f64,
        escape: &Escape,
        side: f64,
        factor: f64,
    ) -> f64 {
        let dir = Vec2::new(heading_rad.cos(), heading_rad.sin());
        let left = Vec2::new(-dir.y, dir.x);
        let centre = head_m + dir * escape.centre_ahead_m + left * (side * escape.centre_aside_m);
        let reach = factor * escape.reach_m + MEASUREMENT_ALLOWANCE_M;
        self.walls(centre)
            .into_iter()
            .map(|(_, c)| c - reach)
            .fold(f64::INFINITY, f64::min)
    }

    /// The room of the escape to `side` from `fish` (see [`Self::escape_room`]): read at the
    /// less favourable of its bias and its turn (the one leaning less toward the side).
    fn room(&self, fish: &FishNow, table: &EscapeTable, side: f64, factor: f64) -> f64 {
        let toward = (side * fish.bias_rad).min(side * fish.turning_rad);
        let e = table.read(fish.speed_m_s, toward);
        self.escape_room(fish.head_m, fish.heading_rad, &e, side, factor)
    }

    /// The room an escape plan leaves (m; see [`Self::escape_room`]): the plain circle's
    /// room, or for a plan with a first turn, the least of the first turn's nose path (each
    /// point allowed the factor's share of its distance from the turn's centre) and the room
    /// of the circle from where the first turn ends (the fish then turning the other way at
    /// the fence's bias).
    fn plan_room(
        &self,
        fish: &FishNow,
        table: &EscapeTable,
        plan: Plan,
        turn_bias_rad: f64,
        factor: f64,
    ) -> f64 {
        if plan.first_turn_rad <= 0.0 {
            return self.room(fish, table, plan.side, factor);
        }
        let first = -plan.side;
        let toward = (first * fish.bias_rad).min(first * fish.turning_rad);
        let e = table.read(fish.speed_m_s, toward);
        let dir = Vec2::new(fish.heading_rad.cos(), fish.heading_rad.sin());
        let left = Vec2::new(-dir.y, dir.x);
        let centre = fish.head_m + dir * e.centre_ahead_m + left * (first * e.centre_aside_m);
        let rotate = |p: Vec2, a: f64| {
            let (sin, cos) = a.sin_cos();
            let d = p - centre;
            centre + Vec2::new(d.x * cos - d.y * sin, d.x * sin + d.y * cos)
        };
        let nose = fish.nose_m();
        let allowance = (factor - 1.0) * (nose - centre).norm();
        let steps = 6;
        let mut worst = f64::INFINITY;
        for k in 0..=steps {
            let p = rotate(nose, first * plan.first_turn_rad * k as f64 / steps as f64);
            worst = worst.min(self.nearest_wall(p).1 - allowance);
        }
        let turned = FishNow {
            head_m: rotate(fish.head_m, first * plan.first_turn_rad),
            heading_rad: fish.heading_rad + first * plan.first_turn_rad,
            bias_rad: first * turn_bias_rad,
            turning_rad: first * turn_bias_rad,
            ..*fish
        };
        worst.min(self.room(&turned, table, plan.side, factor))
    }

    /// The room of the best way out `fish` has (m), its reaches widened by the fence's
    /// factor: negative where no plan keeps the nose inside the margin with that room to
    /// spare, by the model.
    pub fn way_out_m(&self, fish: &FishNow, table: &EscapeTable, turn_bias_rad: f64) -> f64 {
        self.best_plan(fish, table, turn_bias_rad, self.factor, None)
            .1
    }

    /// Whether `fish`, its tail stopped now, glides to rest (straight on, [`EscapeTable::
    /// stopping_m`]) with its nose inside the tank's wall.
    pub fn glide_fits(&self, fish: &FishNow, table: &EscapeTable) -> bool {
        let glide_m = table.stopping_m(fish.speed_m_s);
        let dir = Vec2::new(fish.heading_rad.cos(), fish.heading_rad.sin());
        glide_m.is_finite()
            && self.nearest_wall(fish.nose_m() + dir * glide_m).1 + self.margin_m > 0.0
    }

    /// The plan with the most room from `fish` (among those circling to `side` only, if
    /// given), and its room.
    fn best_plan(
        &self,
        fish: &FishNow,
        table: &EscapeTable,
        turn_bias_rad: f64,
        factor: f64,
        side: Option<f64>,
    ) -> (Plan, f64) {
        let mut best = (Plan::circle(1.0), f64::NEG_INFINITY);
        for s in [1.0, -1.0] {
            if side.is_some_and(|only| only != s) {
                continue;
            }
            let turns = FIRST_TURNS_DEG.map(|deg| Plan {
                first_turn_rad: deg.to_radians(),
                ..Plan::circle(s)
            });
            for plan in turns {
                let room = self.plan_room(fish, table, plan, turn_bias_rad, factor);
                if room > best.1 {
                    best = (plan, room);
                }
            }
        }
        best
    }

    /// The verdict for `fish`, whose mode would steer with `mode_bias_rad`; `turn_bias_rad`
    /// is the fence's own bias (the one its escapes were swum at) and `held_side` the side
    /// the fence's turn in progress circles to.
    ///
    /// The escapes are plans: circle to a side at once, or first turn the other way through
    /// some heading (to get off a line from which neither circle fits, such as the middle of
    /// a narrow tank along its length) and then circle. Clear where, after
    /// [`Self::look_ahead_s`] of the mode's steering (the fish carried on straight, its bias
    /// moved toward the mode's through the steering's lag), one plan would still have room
    /// with its reaches widened by the factor. Otherwise the fence steers by the plan with
    /// the most room now (on the held side while a plan there has room): the first turn's bias,
    /// or the circle's; and where even the best plan would meet the tank's wall (not only
    /// the margin), it stops.
    ///
    /// `late_s` is how old the pose `fish` was carried on from (0 for a fish known now): the
    /// look-ahead grows by it, so that a slow or late camera, whose fish may be further on
    /// than its last pose says, is turned as much earlier.
    pub fn judge(
        &self,
        fish: &FishNow,
        mode_bias_rad: f64,
        table: &EscapeTable,
        turn_bias_rad: f64,
        held_side: Option<f64>,
        late_s: f64,
    ) -> FenceAction {
        let (wall, clearance_m) = self.nearest_wall(fish.nose_m());
        let look_ahead_s = self.look_ahead_s + late_s.clamp(0.0, MAX_LATE_S);
        let lag = (-look_ahead_s / table.steering_time_constant_s.max(1e-3)).exp();
        let dir = Vec2::new(fish.heading_rad.cos(), fish.heading_rad.sin());
        let later = FishNow {
            head_m: fish.head_m + dir * (fish.speed_m_s * look_ahead_s),
            bias_rad: mode_bias_rad + (fish.bias_rad - mode_bias_rad) * lag,
            ..*fish
        };
        // A turn in progress ends only with a little more room than it began with, so that
        // the fence and the mode do not trade the steering tick by tick at the edge.
        let factor = match held_side {
            Some(_) => self.factor + RELEASE_EXTRA,
            None => self.factor,
        };
        if self.best_plan(&later, table, turn_bias_rad, factor, None).1 >= 0.0 {
            return FenceAction::Clear;
        }
        // A turn in progress keeps the side it circles to while a plan there has room, so
        // that it does not flip between two walls, and where no plan has room, until the
        // other side's is clearly better ([`SIDE_SWITCH_GAIN_M`]).
        let best = self.best_plan(fish, table, turn_bias_rad, 1.0, None);
        let (plan, room) = match held_side {
            Some(s) => match self.best_plan(fish, table, turn_bias_rad, 1.0, Some(s)) {
                kept if kept.1 >= 0.0 || best.1 < kept.1 + SIDE_SWITCH_GAIN_M => kept,
                _ => best,
            },
            None => best,
        };
        // The margin is the fence's own; the wall is the tank's. A turn that crosses the
        // margin but not the wall is still the best there is (this fish glides metres with
        // its tail stopped, straight on). Where the turn too would meet the wall, the tail is
        // stopped, unless the turn would only graze it (its reach past the wall under
        // [`GRAZE_M`]) while the glide would carry the fish straight into it: then the turn,
        // the best there is, goes on.
        if room + self.margin_m < 0.0 {
            let grazes = room + self.margin_m + GRAZE_M >= 0.0;
            if !grazes || self.glide_fits(fish, table) {
                return FenceAction::Stop { wall, clearance_m };
            }
        }
        let bias_rad = if plan.first_turn_rad > 0.0 {
            -plan.side * turn_bias_rad
        } else {
            plan.side * turn_bias_rad
        };
        FenceAction::TurnAway {
            bias_rad,
            plan,
            wall,
            clearance_m,
        }
    }
}

/// An escape plan: first turn away from `side` through `first_turn_rad` of heading (none for
/// the plain circle), then circle toward `side` (+1 left, -1 right).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    pub side: f64,
    pub first_turn_rad: f64,
}

impl Plan {
    fn circle(side: f64) -> Self {
        Self {
            side,
            first_turn_rad: 0.0,
        }
    }
}

/// The first turns the fence's plans try (degrees of heading).
const FIRST_TURNS_DEG: [f64; 7] = [0.0, 15.0, 30.0, 45.0, 60.0, 90.0, 120.0];

#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;

    /// A 4 x 3 m floor: room for this fish's circle (about 1.1 m across) with some to spare.
    pub(crate) fn fence() -> Geofence {
        Geofence::of_floor((4.0, 3.0), 0.15)
    }

    /// Escapes of about the prototype's at 35 degrees (`src/sim/manoeuvre.rs` swims them):
    /// from rest, a circle beside and a little behind the head; at 0.4 m/s, a circle about
    /// half a metre aside, tighter from a turn its way, wider from a turn the other way.
    pub(crate) fn table() -> EscapeTable {
        let e = |ahead: f64, aside: f64, reach: f64| Escape {
            centre_ahead_m: ahead,
            centre_aside_m: aside,
            reach_m: reach,
        };
        let rest = e(-0.23, 0.42, 0.55);
        EscapeTable {
            rows: [
                (-0.6, e(-0.09, 0.59, 0.63)),
                (0.0, e(0.02, 0.54, 0.56)),
                (0.6, e(0.18, 0.43, 0.43)),
            ]
            .map(|(bias_rad, swum)| EscapeRow {
                bias_rad,
                by_speed: vec![(0.0, rest), (0.4, swum)],
            })
            .to_vec(),
            steering_time_constant_s: 0.5,
            // The prototype's: 4.1 m from its cruise, 1.6 m from 0.1 m/s.
            glide: vec![(0.41, 4.1), (0.1, 1.6), (0.02, 0.0)],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{fence, table};
    use super::*;

    /// [`table`] for a fish that brakes hard: its glide is a twentieth as long.
    fn short_glide_table() -> EscapeTable {
        let mut t = table();
        for g in &mut t.glide {
            g.1 *= 0.05;
        }
        t
    }

    fn fish(x: f64, y: f64, heading_rad: f64, speed_m_s: f64) -> FishNow {
        FishNow {
            head_m: Vec2::new(x, y),
            heading_rad,
            speed_m_s,
            bias_rad: 0.0,
            turning_rad: 0.0,
            nose_ahead_m: 0.12,
        }
    }

    #[test]
    fn the_table_reads_between_its_biases_and_speeds() {
        let t = table();
        assert_eq!(t.read(0.0, 0.3), t.rows[0].by_speed[0].1);
        let mid = t.read(0.4, -0.3);
        assert!((mid.centre_ahead_m + 0.035).abs() < 1e-12, "{mid:?}");
        let half = t.read(0.2, 0.0);
        assert!((half.reach_m - 0.555).abs() < 1e-12, "{half:?}");
        // Beyond the table's biases and speeds it holds its ends.
        let end = t.read(0.6, 2.0);
        assert!(
            (end.centre_ahead_m - 0.18).abs() < 1e-12 && end.reach_m == 0.43,
            "{end:?}"
        );
    }

    #[test]
    fn the_middle_of_the_tank_is_clear_whatever_the_heading() {
        for k in 0..16 {
            let h = k as f64 * std::f64::consts::TAU / 16.0;
            assert_eq!(
                fence().judge(&fish(2.0, 1.5, h, 0.4), 0.0, &table(), 0.6, None, 0.0),
                FenceAction::Clear,
                "heading {h}"
            );
        }
    }

    #[test]
    fn a_wall_ahead_turns_the_fish_toward_the_room() {
        // Heading at the x-max wall below the floor's middle: the left circle (toward +y) has
        // room, the right one not; above the middle the other way round.
        let a = fence().judge(&fish(3.1, 1.2, 0.0, 0.4), 0.0, &table(), 0.6, None, 0.0);
        assert!(
            matches!(a, FenceAction::TurnAway { plan, wall: Wall::Right, .. } if plan.side > 0.0),
            "{a:?}"
        );
        let b = fence().judge(&fish(3.1, 1.8, 0.0, 0.4), 0.0, &table(), 0.6, None, 0.0);
        assert!(
            matches!(b, FenceAction::TurnAway { plan, .. } if plan.side < 0.0),
            "{b:?}"
        );
    }

    #[test]
    fn a_turn_in_progress_keeps_its_side_while_it_has_room() {
        // Heading at the x-max wall across the floor's middle: both sides have room; the held
        // one is kept.
        let f = fish(3.1, 1.5, 0.0, 0.4);
        for held in [1.0, -1.0] {
            let a = fence().judge(&f, 0.0, &table(), 0.6, Some(held), 0.0);
            assert!(
                matches!(a, FenceAction::TurnAway { plan, .. } if plan.side == held),
                "{a:?}"
            );
        }
    }

    #[test]
    fn a_turn_with_no_room_either_side_keeps_its_side_until_the_other_is_clearly_better() {
        // Head on at the x-max wall, close enough that neither side's plans keep the margin;
        // off the floor's middle line the circle toward the nearer side wall has less room.
        let judged = |y: f64, held: Option<f64>| match fence().judge(
            &fish(3.3, y, 0.0, 0.4),
            0.0,
            &table(),
            0.6,
            held,
            0.0,
        ) {
            FenceAction::TurnAway { plan, .. } => plan.side,
            other => panic!("{other:?}"),
        };
        let room = |y: f64, side: f64| {
            let f = fish(3.3, y, 0.0, 0.4);
            fence().best_plan(&f, &table(), 0.6, 1.0, Some(side)).1
        };
        for (y, better) in [(1.8, -1.0), (1.2, 1.0)] {
            let (kept, other) = (room(y, -better), room(y, better));
            assert!(kept < 0.0 && other > kept, "{kept} {other}");
            assert!(other - kept < SIDE_SWITCH_GAIN_M, "{kept} {other}");
            // Free, the better side is taken; held to the other, that is kept, so that its
            // bias builds up instead of reversing frame by frame while the fish swims on.
            assert_eq!(judged(y, None), better);
            assert_eq!(judged(y, Some(-better)), -better);
        }
        // Further off the middle the other side is clearly better, and taken.
        for (y, better) in [(2.0, -1.0), (1.0, 1.0)] {
            assert!(room(y, better) - room(y, -better) > SIDE_SWITCH_GAIN_M);
            assert_eq!(judged(y, Some(-better)), better);
        }
    }

    #[test]
    fn off_the_line_where_no_circle_fits_a_first_turn_the_other_way_makes_room() {
        // A 3 x 2 m floor, heading along its middle at cruise: neither circle fits across
        // 1.7 m with the factor's room; the plan turns the other way first.
        let narrow = Geofence::of_floor((3.0, 2.0), 0.15);
        let a = narrow.judge(&fish(1.5, 1.0, 0.0, 0.4), 0.0, &table(), 0.6, None, 0.0);
        assert!(
            matches!(a, FenceAction::TurnAway { bias_rad, plan, .. }
                if plan.first_turn_rad > 0.0 && bias_rad == -plan.side * 0.6),
            "{a:?}"
        );
    }

    #[test]
    fn where_even_the_best_turn_meets_the_wall_the_tail_is_stopped_if_the_glide_ends_short_of_it() {
        // Head on at the x-max wall 0.35 m from its margin: every plan's circle reaches the
        // wall itself. A fish whose glide stops it short of the wall is stopped.
        let a = fence().judge(
            &fish(3.5, 1.5, 0.0, 0.4),
            0.0,
            &short_glide_table(),
            0.6,
            None,
            0.0,
        );
        assert!(
            matches!(
                a,
                FenceAction::Stop {
                    wall: Wall::Right,
                    ..
                }
            ),
            "{a:?}"
        );
        // A turn that crosses only the margin is still taken.
        let b = fence().judge(&fish(3.25, 1.5, 0.0, 0.4), 0.0, &table(), 0.6, None, 0.0);
        assert!(matches!(b, FenceAction::TurnAway { .. }), "{b:?}");
        // This fish glides 4 m: a stop would carry it straight into the wall, and the best
        // turn only grazes it, so the turn goes on.
        let c = fence().judge(&fish(3.5, 1.5, 0.0, 0.4), 0.0, &table(), 0.6, None, 0.0);
        assert!(matches!(c, FenceAction::TurnAway { .. }), "{c:?}");
        // Slow and far enough, its glide too ends inside.
        assert!(fence().glide_fits(&fish(2.0, 1.5, 0.0, 0.1), &table()));
        assert!(!fence().glide_fits(&fish(3.5, 1.5, 0.0, 0.1), &table()));
    }

    #[test]
    fn a_late_pose_turns_the_fish_earlier() {
        // Heading at the x-max wall at 0.4 m/s, a little before the fence would act on a pose
        // known now: a pose 0.3 s old (a slow camera) has the fence turn it already.
        let fish = fish(2.94, 1.5, 0.0, 0.4);
        let now = fence().judge(&fish, 0.0, &table(), 0.6, None, 0.0);
        let late = fence().judge(&fish, 0.0, &table(), 0.6, None, 0.3);
        assert_eq!(now, FenceAction::Clear);
        assert!(matches!(late, FenceAction::TurnAway { .. }), "{late:?}");
    }

    #[test]
    fn a_fish_at_rest_by_a_wall_has_the_tighter_escape_of_a_standing_start() {
        // Heading at the x-max wall: at cruise no turn keeps its nose off the wall; from
        // rest the standing start's tighter turn does.
        let f = fish(3.5, 1.5, 0.0, 0.4);
        assert!(matches!(
            fence().judge(&f, 0.0, &short_glide_table(), 0.6, None, 0.0),
            FenceAction::Stop { .. }
        ));
        let rest = fish(3.5, 1.5, 0.0, 0.0);
        assert!(matches!(
            fence().judge(&rest, 0.0, &table(), 0.6, None, 0.0),
            FenceAction::Clear | FenceAction::TurnAway { .. }
        ));
    }
}
