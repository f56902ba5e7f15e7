//! The tank's walls as a geofence (docs/navigation.md): a rectangle of floor, shrunk by a
//! margin, that the fish's nose must stay inside. Each wall is judged on what the fish can
//! still do at its speed: glide to a stop (the distance its speed carries it with the tail
//! still, from the model) and turn at the tightest steering the controller may give (the
//! steering's own lag first, then a circle). Pure geometry on numbers the caller measured.

use crate::model::Vec2;

/// The fence's verdict for one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FenceAction {
    /// Nothing to do.
    Clear,
    /// Turn away from a wall: the bias to steer with (rad, the sign that turns toward the
    /// tank's inside), and the wall's clearance (m from the nose to the margin's line).
    TurnAway {
        bias_rad: f64,
        wall: Wall,
        clearance_m: f64,
    },
    /// No turn clears the margin any more: stop the tail, E-STOP, and glide.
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

/// What the fish can do at a speed: the run before a turn takes hold and the turn's radius.
/// (Not the glide: this fish coasts metres, so the fence does not look ahead by it; see
/// `judge`.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Manoeuvre {
    /// The distance run before a full steering bias turns the fish: the steering's lag and
    /// the measurement's latency at this speed (m).
    pub reaction_m: f64,
    /// The turn's radius at the largest bias (m).
    pub turn_radius_m: f64,
}

/// The fence: the floor `[x_min, x_max] x [y_min, y_max]` (m) less `margin_m` all round.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Geofence {
    pub floor_min_m: [f64; 2],
    pub floor_max_m: [f64; 2],
    pub margin_m: f64,
    /// The safety factor on the distances the fish needs (1.2: a fifth more room).
    pub factor: f64,
}

impl Geofence {
    /// The fence of a floor `width x length` (m) with its corner at the origin.
    pub fn of_floor(floor_m: (f64, f64), margin_m: f64) -> Self {
        Self {
            floor_min_m: [0.0, 0.0],
            floor_max_m: [floor_m.0, floor_m.1],
            margin_m,
            factor: 1.2,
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

    /// Each wall's clearance from `p` to the margin's line (m, negative beyond it) and its
    /// outward normal.
    pub fn walls(&self, p: Vec2) -> [(Wall, f64, Vec2); 4] {
        let [x0, x1, y0, y1] = self.inner_m();
        [
            (Wall::Left, p.x - x0, Vec2::new(-1.0, 0.0)),
            (Wall::Right, x1 - p.x, Vec2::new(1.0, 0.0)),
            (Wall::Near, p.y - y0, Vec2::new(0.0, -1.0)),
            (Wall::Far, y1 - p.y, Vec2::new(0.0, 1.0)),
        ]
    }

    /// The least clearance (m, to the margin's line) along a turn to `side` (+1 left, -1
    /// right): straight ahead for `straight_m`, then round a circle of `radius_m` until the
    /// heading has turned a quarter circle (a fish heading straight at a wall then runs along
    /// it); and the wall it is least clear of.
    fn turn_clearance(
        &self,
        nose_m: Vec2,
        heading_rad: f64,
        straight_m: f64,
        radius_m: f64,
        side: f64,
    ) -> (f64, Wall) {
        let dir = Vec2::new(heading_rad.cos(), heading_rad.sin());
        let mut worst = (f64::INFINITY, Wall::Left);
        let mut at = |p: Vec2| {
            for (wall, c, _) in self.walls(p) {
                if c < worst.0 {
                    worst = (c, wall);
                }
            }
        };
        let steps = 8;
        for k in 0..=steps {
            at(nose_m + dir * (straight_m * k as f64 / steps as f64));
        }
        let start = nose_m + dir * straight_m;
        let centre = start + Vec2::new(-dir.y, dir.x) * (side * radius_m);
        let from = start - centre;
        for k in 1..=18 {
            let a = side * std::f64::consts::FRAC_PI_2 * k as f64 / 18.0;
            let (sin, cos) = a.sin_cos();
            at(centre + Vec2::new(from.x * cos - from.y * sin, from.x * sin + from.y * cos));
        }
        worst
    }

    /// The verdict for a nose at `nose_m` heading `heading_rad`, with `m` what the fish can
    /// do at its speed and `turn_bias_rad` the bias the fence turns with.
    ///
    /// Each way of turning is judged by the path it would take: straight on while the
    /// steering takes hold (`m.reaction_m`), then round the turn's circle through a quarter
    /// circle. The fence is clear while a turn one more reaction later would still keep the
    /// nose inside the margin with its circle widened by the safety factor; otherwise the fish
    /// turns now, the way with the more room; and where neither way keeps it inside even at
    /// the circle's own radius, no turn avoids the wall and the tail is stopped.
    pub fn judge(
        &self,
        nose_m: Vec2,
        heading_rad: f64,
        m: &Manoeuvre,
        turn_bias_rad: f64,
    ) -> FenceAction {
        let (c0, w0) = self.walls(nose_m).into_iter().map(|(w, c, _)| (c, w)).fold(
            (f64::INFINITY, Wall::Left),
            |a, b| if b.0 < a.0 { b } else { a },
        );
        if c0 <= 0.0 {
            return FenceAction::Stop {
                wall: w0,
                clearance_m: c0,
            };
        }
        let r = m.turn_radius_m.min(1e3);
        let later = |side: f64| {
            self.turn_clearance(
                nose_m,
                heading_rad,
                2.0 * m.reaction_m,
                self.factor * r,
                side,
            )
        };
        if later(1.0).0 >= 0.0 || later(-1.0).0 >= 0.0 {
            return FenceAction::Clear;
        }
        let now = |side: f64| self.turn_clearance(nose_m, heading_rad, m.reaction_m, r, side);
        let (left, right) = (now(1.0), now(-1.0));
        let (side, (clearance_m, wall)) = if left.0 >= right.0 {
            (1.0, left)
        } else {
            (-1.0, right)
        };
        if clearance_m < 0.0 {
            return FenceAction::Stop {
                wall,
                clearance_m: c0,
            };
        }
        FenceAction::TurnAway {
            bias_rad: side * turn_bias_rad,
            wall,
            clearance_m: c0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fence() -> Geofence {
        Geofence::of_floor((3.0, 2.0), 0.2)
    }

    const M: Manoeuvre = Manoeuvre {
        reaction_m: 0.15,
        turn_radius_m: 0.4,
    };

    #[test]
    fn the_middle_of_the_tank_is_clear_whatever_the_heading() {
        for k in 0..16 {
            let h = k as f64 * std::f64::consts::TAU / 16.0;
            assert_eq!(
                fence().judge(Vec2::new(1.5, 1.0), h, &M, 0.35),
                FenceAction::Clear
            );
        }
    }

    #[test]
    fn a_wall_ahead_turns_the_fish_the_way_with_more_room() {
        // Heading at the x-max wall and leaning toward +y, below the tank's middle: turning
        // left (positive) runs it along the wall into the open; so does right from above.
        let a = fence().judge(Vec2::new(2.3, 0.7), 0.2, &M, 0.6);
        assert!(
            matches!(a, FenceAction::TurnAway { bias_rad, .. } if bias_rad > 0.0),
            "{a:?}"
        );
        let b = fence().judge(Vec2::new(2.3, 1.3), -0.2, &M, 0.6);
        assert!(
            matches!(b, FenceAction::TurnAway { bias_rad, .. } if bias_rad < 0.0),
            "{b:?}"
        );
    }

    #[test]
    fn a_wall_behind_or_alongside_is_no_concern() {
        // 0.2 m from the x-max margin, heading away from it, or along it into the open.
        let p = Vec2::new(2.6, 0.6);
        assert_eq!(
            fence().judge(p, std::f64::consts::PI, &M, 0.6),
            FenceAction::Clear
        );
        assert_eq!(
            fence().judge(p, std::f64::consts::FRAC_PI_2, &M, 0.6),
            FenceAction::Clear
        );
    }

    #[test]
    fn too_close_to_turn_stops_and_beyond_the_margin_stops() {
        // Head on, 0.3 m from the margin: a quarter turn of 0.4 m cannot keep it inside.
        let a = fence().judge(Vec2::new(2.5, 1.0), 0.0, &M, 0.6);
        assert!(matches!(a, FenceAction::Stop { .. }), "{a:?}");
        let b = fence().judge(Vec2::new(2.9, 1.0), std::f64::consts::PI, &M, 0.6);
        assert!(matches!(b, FenceAction::Stop { .. }), "{b:?}");
    }
}
