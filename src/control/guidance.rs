//! Closing the loop on the measured fish (docs/navigation.md): heading hold, a route of
//! waypoints (a goal is a route of one), the tank's geofence, and what happens when the
//! measurement is lost. Pure: it takes the time, the gait's phase and the latest measured
//! pose (if a new one came), and says what the steering and the tail should do this tick.
//!
//! The operator's keys always win: the caller ends the automatic mode ([`Guidance::manual`])
//! on any steering or parameter key, and Space is E-STOP whatever the mode.

use super::approach::{Approach, ApproachWatch, GIVE_UP_AFTER_S};
use super::fence_keeper::{FenceKeeper, FishSeen};
use super::geofence::{EscapeTable, FenceAction, Geofence, MAX_LATE_S};
use super::navigation::PhaseAveragedHeading;
use crate::model::Vec2;
use crate::model::angle::wrap_angle;

/// Gains and limits (the fish file's navigation gains, and the loop's own).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GuidanceGains {
    /// `K_psi`: bias per radian of heading error.
    pub heading_gain: f64,
    /// `b_max`.
    pub max_bias_rad: f64,
    /// The bias the geofence turns away with (at least `b_max`).
    pub fence_bias_rad: f64,
    /// A waypoint is reached within this distance of the head (m; 0.5 BL).
    pub arrival_radius_m: f64,
    /// The measurement is lost once no pose came for this long (s), or for
    /// [`LOST_AFTER_FRAMES`] of the camera's own frame intervals where it is slower.
    pub lost_after_s: f64,
    /// Lost, the tail's amplitude falls from full to nothing over this long (s).
    pub ramp_down_s: f64,
}

/// A slow camera (a dry run's on a busy machine, a webcam in poor light) delivers a pose every
/// few tenths of a second while the fish is in view: the loss waits this many of its median
/// frame intervals, up to [`LOST_AFTER_MAX_S`], before the fish is called lost.
pub const LOST_AFTER_FRAMES: f64 = 4.0;
pub const LOST_AFTER_MAX_S: f64 = 2.0;
/// The fix intervals the camera's rate is judged on.
const FIX_INTERVALS_KEPT: usize = 9;

impl GuidanceGains {
    pub const DEFAULT_LOST_AFTER_S: f64 = 0.5;
    pub const DEFAULT_RAMP_DOWN_S: f64 = 3.0;
}

/// A measured pose of the head link: when the fish was there (s, on the run's clock), its
/// centre (m) and heading (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fix {
    pub time_s: f64,
    pub head_m: Vec2,
    pub heading_rad: f64,
}

/// What the fish does once its route has ended (arrived, or given up).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum OnArrival {
    /// The tail stops and the steering is centred: the fish glides on straight until it is
    /// still (about 4 m from this fish's cruise), for open water.
    Stop,
    /// The fish holds station: the tail beats on and the steering is held at the operator's
    /// limit, so that it circles where it arrived, the fence turning it off the walls. A tank's
    /// default: a stopped tail would glide it into a wall, which no steering then avoids.
    Circle,
}

impl OnArrival {
    /// The default: circling where there are walls to keep off, stopping where not.
    pub fn default_for(fenced: bool) -> Self {
        if fenced { Self::Circle } else { Self::Stop }
    }

    /// What the fish does, for the operator.
    pub fn says(self) -> &'static str {
        match self {
            Self::Stop => "the tail stops and the steering is centred",
            Self::Circle => {
                "the fish circles here, the tail beating at the operator's steering limit"
            }
        }
    }
}

/// What the loop is doing.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum Mode {
    /// The operator steers.
    Manual,
    /// Holding a heading (rad).
    HeadingHold { heading_rad: f64 },
    /// Swimming a route, `next` the waypoint it heads for.
    Route {
        waypoints: Vec<[f64; 2]>,
        next: usize,
    },
    /// The measurement was lost: steering centred, amplitude ramping down, until the
    /// operator takes over or resumes.
    Lost {
        since_s: f64,
        /// The mode it was in (resumed on the operator's word).
        was: Box<Mode>,
    },
    /// The geofence stopped the tail (E-STOP).
    Fenced,
    /// The route's last waypoint was reached: the fish stops or circles ([`OnArrival`]), the
    /// fence still on, until the operator takes over.
    Arrived,
    /// A waypoint was not reached in [`GIVE_UP_AFTER_S`]: the fish does as on arrival.
    GaveUp { waypoint: [f64; 2] },
}

/// An angle in whole degrees as an operator reads it: `-0` is `0`.
pub fn whole_degrees(angle_rad: f64) -> String {
    let d = angle_rad.to_degrees().round();
    format!("{}", if d == 0.0 { 0.0 } else { d })
}

impl Mode {
    pub fn label(&self) -> String {
        match self {
            Mode::Manual => "MANUAL".into(),
            Mode::HeadingHold { heading_rad } => {
                format!("HOLD {} deg", whole_degrees(*heading_rad))
            }
            Mode::Route { waypoints, next } => format!("ROUTE {}/{}", next + 1, waypoints.len()),
            Mode::Lost { .. } => "TRACKING LOST".into(),
            Mode::Fenced => "FENCE STOP".into(),
            Mode::Arrived => "ARRIVED".into(),
            Mode::GaveUp { .. } => "GAVE UP".into(),
        }
    }

    /// Whether the route has ended, reached or given up: the fish stopped or circling, the
    /// fence on.
    pub fn route_ended(&self) -> bool {
        matches!(self, Mode::Arrived | Mode::GaveUp { .. })
    }

    fn automatic(&self) -> bool {
        matches!(self, Mode::HeadingHold { .. } | Mode::Route { .. })
    }
}

/// What a loop's event is about: the operator is warned of some.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoopEventKind {
    /// A waypoint reached, the route's end.
    Route,
    /// A waypoint inside the fish's turn: the fish swims out of it and back.
    Approach,
    /// A waypoint not reached in time.
    GaveUp,
    /// The measurement lost.
    Lost,
    /// The geofence turned the fish, let it go, or stopped the tail.
    Fence,
}

impl LoopEventKind {
    /// Whether the operator is warned (the event log's colour, the recording's level).
    pub fn warns(self) -> bool {
        !matches!(self, LoopEventKind::Route)
    }
}

/// One thing the loop did, for the operator and the recording.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopEvent {
    pub kind: LoopEventKind,
    pub text: String,
}

impl LoopEvent {
    pub fn new(kind: LoopEventKind, text: impl Into<String>) -> Self {
        Self {
            kind,
            text: text.into(),
        }
    }
}

/// What the loop says for one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct GuidanceOutput {
    /// The steering bias to command (rad); `None`: the operator's stands.
    pub bias_command_rad: Option<f64>,
    /// The share of the operator's amplitude to swim with (1 but while lost).
    pub amplitude_scale: f64,
    /// Stop the tail and latch E-STOP.
    pub estop: bool,
    /// What changed this tick, for the operator and the recording.
    pub events: Vec<LoopEvent>,
    /// The heading the loop steers to, and its error (rad), while it steers.
    pub set_heading_rad: Option<f64>,
    pub heading_error_rad: Option<f64>,
    /// The fence's verdict, if the fence acted.
    pub fence: Option<FenceAction>,
}

/// The loop's state.
#[derive(Clone, Debug)]
pub struct Guidance {
    pub gains: GuidanceGains,
    pub fence: Option<Geofence>,
    /// From the head's centre to the nose (m): half the head link.
    pub nose_ahead_m: f64,
    mode: Mode,
    filter: PhaseAveragedHeading,
    filtered_heading_rad: Option<f64>,
    /// The last fix, and the fixes over the last beat for the speed.
    last_fix: Option<Fix>,
    recent: std::collections::VecDeque<Fix>,
    /// The last few intervals between fixes (s): the camera's rate as the loop sees it.
    fix_intervals_s: std::collections::VecDeque<f64>,
    /// How old the last few poses were when they came (s): the camera's latency.
    arrival_ages_s: std::collections::VecDeque<f64>,
    /// When the automatic mode was engaged (s): a loss counts from the later of it and the
    /// last fix. `None` until the first tick after engaging.
    engaged_at_s: Option<f64>,
    /// The fence's state from tick to tick.
    keeper: FenceKeeper,
    /// The approach to the route's next waypoint (from the first tick that steers to it).
    approach: Option<ApproachWatch>,
    /// What the fish does once its route has ended.
    pub on_arrival: OnArrival,
    /// The side the fish circles to once arrived (+1 left, -1 right): the last side the fence
    /// turned it to, so that the circle goes on the way the fence turned it, where a circle
    /// to the other side would carry it back to the wall and the two would trade the steering
    /// along it.
    circle_side: f64,
}

impl Guidance {
    pub fn new(gains: GuidanceGains, fence: Option<Geofence>, nose_ahead_m: f64) -> Self {
        let on_arrival = OnArrival::default_for(fence.is_some());
        Self {
            gains,
            fence,
            nose_ahead_m,
            mode: Mode::Manual,
            filter: PhaseAveragedHeading::default(),
            filtered_heading_rad: None,
            last_fix: None,
            recent: Default::default(),
            fix_intervals_s: Default::default(),
            arrival_ages_s: Default::default(),
            engaged_at_s: None,
            keeper: FenceKeeper::default(),
            approach: None,
            on_arrival,
            circle_side: 1.0,
        }
    }

    pub fn mode(&self) -> &Mode {
        &self.mode
    }

    /// The heading filtered over the last beat (rad), once a fix came.
    pub fn heading_rad(&self) -> Option<f64> {
        self.filtered_heading_rad
    }

    /// The last measured pose.
    pub fn last_fix(&self) -> Option<Fix> {
        self.last_fix
    }

    /// How long without a pose the measurement is lost (s): the gains' time, or
    /// [`LOST_AFTER_FRAMES`] of the camera's median frame interval where that is longer (up
    /// to [`LOST_AFTER_MAX_S`]), so that a slow camera's fish in view is steered, not lost.
    pub fn lost_after_s(&self) -> f64 {
        self.gains
            .lost_after_s
            .max((LOST_AFTER_FRAMES * self.frame_interval_s()).min(LOST_AFTER_MAX_S))
    }

    /// The camera's median interval between poses (s; 0 before a few have come).
    pub fn frame_interval_s(&self) -> f64 {
        median_of_three_or_more(&self.fix_intervals_s)
    }

    /// The camera's latency: the median age of the last poses when they came (s; 0 before a
    /// few have come). A camera two frames late at 10 fps delivers every pose 0.2 s old, and
    /// the loss is timed from when the next was due, not from its exposure.
    pub fn latency_s(&self) -> f64 {
        median_of_three_or_more(&self.arrival_ages_s)
    }

    /// How long since a pose was due (s): the newest pose's age less the camera's latency.
    fn without_pose_s(&self, time_s: f64) -> f64 {
        self.last_fix
            .map_or(f64::INFINITY, |f| time_s - f.time_s - self.latency_s())
    }

    /// Holds `heading_rad`, or the measured heading now where `None` (refused, and `false`,
    /// before any fix).
    pub fn hold_heading(&mut self, heading_rad: Option<f64>) -> bool {
        let Some(h) = heading_rad.or(self.filtered_heading_rad) else {
            return false;
        };
        self.mode = Mode::HeadingHold {
            heading_rad: wrap_angle(h),
        };
        self.engaged_at_s = None;
        true
    }

    /// Swims `waypoints` (tank metres) in order.
    pub fn follow(&mut self, waypoints: Vec<[f64; 2]>) {
        self.mode = if waypoints.is_empty() {
            Mode::Manual
        } else {
            Mode::Route { waypoints, next: 0 }
        };
        self.engaged_at_s = None;
        self.approach = None;
    }

    /// The operator took over (a steering or parameter key, Space): the automatic mode ends.
    pub fn manual(&mut self) {
        self.mode = Mode::Manual;
    }

    /// The operator asks the loop back after a loss: the mode it was in resumes (refused, and
    /// `false`, while the measurement is still lost).
    pub fn resume(&mut self, time_s: f64) -> bool {
        if let Mode::Lost { was, .. } = &self.mode {
            let fresh = self.without_pose_s(time_s) <= self.lost_after_s();
            if !fresh {
                return false;
            }
            self.mode = (**was).clone();
            self.engaged_at_s = Some(time_s);
            self.approach = None;
            return true;
        }
        false
    }

    /// Whether a fix came within the loss time of when it was due (or the automatic mode was
    /// engaged within it).
    pub fn measuring(&self, time_s: f64) -> bool {
        let since_engaged = self.engaged_at_s.map_or(f64::INFINITY, |t| time_s - t);
        self.without_pose_s(time_s).min(since_engaged) <= self.lost_after_s()
    }

    /// The first and last fixes of the last beat, and the time between them (s), if they are
    /// apart.
    fn last_beat(&self) -> Option<(&Fix, &Fix, f64)> {
        let (a, b) = (self.recent.front()?, self.recent.back()?);
        (b.time_s > a.time_s + 1e-6).then_some((a, b, b.time_s - a.time_s))
    }

    /// The speed over the last beat of fixes (m/s).
    pub fn speed_m_s(&self) -> f64 {
        self.last_beat()
            .map_or(0.0, |(a, b, dt)| (b.head_m - a.head_m).norm() / dt)
    }

    /// The turn rate over the last beat of fixes (rad/s, positive to the left): the heading's
    /// change from the first to the last, a beat apart, so that the head's swing about its
    /// course cancels.
    pub fn turn_rate_rad_s(&self) -> f64 {
        self.last_beat().map_or(0.0, |(a, b, dt)| {
            wrap_angle(b.heading_rad - a.heading_rad) / dt
        })
    }

    /// One tick at `time_s` and gait phase `phase_rad`, with `fix` the pose measured since
    /// the last tick (if any), `beat_s` the tail-beat period (for the speed's average),
    /// `escapes` the fence's escape turns for the gait, and `bias_in_effect_rad` the bias
    /// the fish was commanded since the last tick (the operator's or the loop's).
    pub fn update(
        &mut self,
        time_s: f64,
        phase_rad: f64,
        fix: Option<Fix>,
        beat_s: f64,
        escapes: &EscapeTable,
        bias_in_effect_rad: f64,
    ) -> GuidanceOutput {
        self.keeper
            .follow_bias(time_s, bias_in_effect_rad, escapes.steering_time_constant_s);
        let mut out = GuidanceOutput {
            bias_command_rad: None,
            amplitude_scale: 1.0,
            estop: false,
            events: Vec::new(),
            set_heading_rad: None,
            heading_error_rad: None,
            fence: None,
        };
        if let Some(f) = fix {
            if let Some(last) = self.last_fix
                && f.time_s > last.time_s
            {
                keep_last(&mut self.fix_intervals_s, f.time_s - last.time_s);
            }
            keep_last(&mut self.arrival_ages_s, (time_s - f.time_s).max(0.0));
            self.last_fix = Some(f);
            self.recent.push_back(f);
            while self.recent.len() > 2 && self.recent[0].time_s < f.time_s - beat_s.max(0.2) {
                self.recent.pop_front();
            }
            self.filtered_heading_rad = Some(self.filter.update(phase_rad, f.heading_rad));
        }
        if self.mode.automatic() && self.engaged_at_s.is_none() {
            self.engaged_at_s = Some(time_s);
        }
        // Lost: no pose for too long, in an automatic mode.
        if self.mode.automatic() && !self.measuring(time_s) {
            out.events.push(LoopEvent::new(LoopEventKind::Lost, format!(
                "tracking lost (no pose for {:.1} s): steering centred, amplitude ramping down; \
                 the loop resumes only when asked",
                self.without_pose_s(time_s).min(99.0)
            )));
            self.mode = Mode::Lost {
                since_s: time_s,
                was: Box::new(self.mode.clone()),
            };
        }
        match &self.mode {
            Mode::Lost { since_s, .. } => {
                out.bias_command_rad = Some(0.0);
                out.amplitude_scale =
                    (1.0 - (time_s - since_s) / self.gains.ramp_down_s.max(1e-3)).clamp(0.0, 1.0);
                // Lost, the loop no longer steers; but a fish seen again (a burst of dropped
                // frames ended) still coasts, and the fence must keep it off the walls until
                // the operator takes it back.
                if self.measuring(time_s) {
                    self.guard_walls(time_s, bias_in_effect_rad, escapes, &mut out);
                }
                return out;
            }
            Mode::Fenced => {
                out.estop = true;
                return out;
            }
            _ => {}
        }
        // What the mode asks.
        let Some(heading) = self.filtered_heading_rad else {
            return out;
        };
        let Some(last) = self.last_fix else {
            return out;
        };
        let mut swing_out = false;
        let set =
            match &mut self.mode {
                Mode::HeadingHold { heading_rad } => Some(*heading_rad),
                Mode::Route { waypoints, next } => {
                    let mut target = waypoints[*next];
                    let mut distance = (Vec2::new(target[0], target[1]) - last.head_m).norm();
                    while distance < self.gains.arrival_radius_m && *next + 1 < waypoints.len() {
                        *next += 1;
                        self.approach = None;
                        out.events.push(LoopEvent::new(
                            LoopEventKind::Route,
                            format!(
                                "waypoint {} reached; heading for waypoint {} ({:.2}, {:.2}) m",
                                *next,
                                *next + 1,
                                waypoints[*next][0],
                                waypoints[*next][1]
                            ),
                        ));
                        target = waypoints[*next];
                        distance = (Vec2::new(target[0], target[1]) - last.head_m).norm();
                    }
                    let watch = self
                        .approach
                        .get_or_insert_with(|| ApproachWatch::new(time_s));
                    let approach = match fix {
                        Some(f) => {
                            let goal = Vec2::new(target[0], target[1]);
                            let said = watch.observe(f.time_s, f.head_m, f.heading_rad, goal);
                            out.events.extend(
                                said.event
                                    .map(|e| LoopEvent::new(LoopEventKind::Approach, e)),
                            );
                            said.approach
                        }
                        None => watch.between_poses(time_s),
                    };
                    if distance < self.gains.arrival_radius_m {
                        out.events.push(LoopEvent::new(LoopEventKind::Route, format!(
                        "arrived: the last waypoint ({:.2}, {:.2}) m is {:.2} m from the head",
                        target[0], target[1], distance
                    )));
                        self.mode = Mode::Arrived;
                        out.events.push(LoopEvent::new(
                            LoopEventKind::Route,
                            format!(
                                "arrived: {}{}",
                                self.on_arrival.says(),
                                if self.fence.is_some() {
                                    "; the fence keeps the fish off the walls"
                                } else {
                                    ""
                                }
                            ),
                        ));
                        None
                    } else if approach == Approach::GiveUp {
                        out.events.push(LoopEvent::new(LoopEventKind::GaveUp, format!(
                        "gave up: waypoint {} ({:.2}, {:.2}) m not reached in {GIVE_UP_AFTER_S:.0} \
                         s ({:.2} m from the head); {}",
                        *next + 1,
                        target[0],
                        target[1],
                        distance,
                        self.on_arrival.says()
                    )));
                        self.mode = Mode::GaveUp { waypoint: target };
                        None
                    } else {
                        swing_out = approach == Approach::SwingOut;
                        let to = Vec2::new(target[0], target[1]) - last.head_m;
                        Some(to.y.atan2(to.x))
                    }
                }
                _ => None,
            };
        // Arrived or given up: the fish stops where it is, or circles there at the operator's
        // limit, never on the last steering the route had.
        if self.mode.route_ended() {
            match self.on_arrival {
                OnArrival::Stop => {
                    out.amplitude_scale = 0.0;
                    out.bias_command_rad = Some(0.0);
                }
                OnArrival::Circle => {
                    out.bias_command_rad = Some(self.circle_side * self.gains.max_bias_rad)
                }
            }
        }
        if let Some(set) = set {
            let error = wrap_angle(set - heading);
            let b = self.gains.max_bias_rad;
            out.bias_command_rad = Some(if swing_out {
                0.0
            } else {
                (self.gains.heading_gain * error).clamp(-b, b)
            });
            out.set_heading_rad = Some(set);
            out.heading_error_rad = Some(error);
        }
        // The fence, in the automatic modes: in the operator's own the operator steers, and
        // answers for the walls (the operator's keys always win).
        if self.mode.automatic() || self.mode.route_ended() {
            self.guard_walls(time_s, bias_in_effect_rad, escapes, &mut out);
        }
        out
    }

    /// The fence's judgement of the fish now, applied to `out`: a turn away from a wall
    /// ahead, or a stop when no turn is left. Judged on the last pose, carried on over its
    /// age (its own time, not the tick's) by the turn rate and the speed of the last beat,
    /// along the arc: the beat's average heading lags a turn by half a beat.
    fn guard_walls(
        &mut self,
        time_s: f64,
        bias_in_effect_rad: f64,
        escapes: &EscapeTable,
        out: &mut GuidanceOutput,
    ) {
        let (Some(fence), Some(last)) = (&self.fence, self.last_fix) else {
            return;
        };
        let speed = self.speed_m_s();
        let age_s = (time_s - last.time_s).clamp(0.0, MAX_LATE_S);
        let turned_rad = self.turn_rate_rad_s() * age_s;
        let mid = last.heading_rad + 0.5 * turned_rad;
        let fish = FishSeen {
            head_m: last.head_m + Vec2::new(mid.cos(), mid.sin()) * (speed * age_s),
            heading_rad: last.heading_rad + turned_rad,
            speed_m_s: speed,
            nose_ahead_m: self.nose_ahead_m,
            // Carried on from a pose this old, and so until the next comes, a frame on.
            late_s: age_s + self.frame_interval_s(),
        };
        let mode_bias = out.bias_command_rad.unwrap_or(bias_in_effect_rad);
        let (verdict, events) =
            self.keeper
                .judge(fence, &fish, mode_bias, escapes, self.gains.fence_bias_rad);
        out.events.extend(
            events
                .into_iter()
                .map(|e| LoopEvent::new(LoopEventKind::Fence, e)),
        );
        match verdict {
            FenceAction::Clear => {}
            FenceAction::TurnAway { bias_rad, plan, .. } => {
                out.bias_command_rad = Some(bias_rad);
                out.fence = Some(verdict);
                // Arrived, given up or lost, the tail was stopped or is ramping down; a
                // gliding fish cannot turn (this one glides 4 m from its cruise), so the fence
                // beats the tail again for its turn and lets it stop once clear. A circling
                // fish circles on the way the fence turned it.
                if !self.mode.automatic() {
                    out.amplitude_scale = 1.0;
                }
                if self.mode.route_ended() {
                    self.circle_side = plan.side;
                }
            }
            FenceAction::Stop { .. } => {
                self.mode = Mode::Fenced;
                out.estop = true;
                out.fence = Some(verdict);
            }
        }
    }
}

/// Appends `value`, keeping the last [`FIX_INTERVALS_KEPT`]: what the camera is judged on.
fn keep_last(values: &mut std::collections::VecDeque<f64>, value: f64) {
    values.push_back(value);
    if values.len() > FIX_INTERVALS_KEPT {
        values.pop_front();
    }
}

/// The median of `values` (0 with fewer than three: too few to judge a camera by).
fn median_of_three_or_more(values: &std::collections::VecDeque<f64>) -> f64 {
    let mut sorted: Vec<f64> = values.iter().copied().collect();
    if sorted.len() < 3 {
        return 0.0;
    }
    sorted.sort_by(f64::total_cmp);
    sorted[sorted.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether a hold survives poses every `camera_period_s`, each delivered `latency_s` after
    /// its exposure, for 5 s and then none for `gap_s`.
    fn holding(camera_period_s: f64, latency_s: f64, gap_s: f64) -> bool {
        let gains = GuidanceGains {
            heading_gain: 1.0,
            max_bias_rad: 0.35,
            fence_bias_rad: 0.35,
            arrival_radius_m: 0.37,
            lost_after_s: GuidanceGains::DEFAULT_LOST_AFTER_S,
            ramp_down_s: GuidanceGains::DEFAULT_RAMP_DOWN_S,
        };
        let mut g = Guidance::new(gains, None, 0.135);
        let escapes = EscapeTable {
            rows: vec![],
            steering_time_constant_s: 0.5,
            glide: Vec::new(),
        };
        let fix = |t: f64| Fix {
            time_s: t,
            head_m: Vec2::new(0.3 * t, 0.0),
            heading_rad: 0.0,
        };
        let mut next_fix = 0.0;
        let mut t = 0.0;
        // Ticks at 50 Hz; poses every camera period for 5 s, then none for `gap_s`.
        while t < 5.0 + gap_s {
            let f = (t >= next_fix && t < 5.0).then(|| {
                next_fix += camera_period_s;
                fix(t - latency_s)
            });
            g.update(t, 0.0, f, 1.0, &escapes, 0.0);
            if t > 0.5 && g.mode() == &Mode::Manual {
                assert!(g.hold_heading(Some(0.0)));
            }
            t += 0.02;
        }
        matches!(g.mode(), Mode::HeadingHold { .. })
    }

    #[test]
    fn a_slow_cameras_fish_is_steered_and_a_fish_gone_is_lost() {
        // At 20 fps a pose missing for 0.6 s is a loss; at 3 fps the loop waits four of the
        // camera's intervals (1.3 s) before it calls the fish lost.
        assert!(holding(0.05, 0.0, 0.4));
        assert!(!holding(0.05, 0.0, 0.6));
        assert!(holding(1.0 / 3.0, 0.0, 0.9));
        assert!(!holding(1.0 / 3.0, 0.0, 1.5));
        // Never longer than two seconds, however slow.
        assert!(!holding(1.0, 0.0, 2.1));
    }

    #[test]
    fn a_late_cameras_poses_are_missed_from_when_they_were_due_not_from_their_exposure() {
        // Two frames late at 10 fps, each pose comes 0.2 s old: three frames dropped in a row
        // (0.45 s since the last came) is not a loss, though the last pose is then 0.65 s old.
        assert!(holding(0.1, 0.2, 0.35));
        assert!(!holding(0.1, 0.2, 0.6));
        assert!(holding(0.05, 0.1, 0.4));
        assert!(!holding(0.05, 0.1, 0.6));
    }

    /// A fish lost in open water (a burst of dropped frames) and seen again heading for a
    /// wall: the loop stays lost (the operator resumes it), but the fence turns the fish away,
    /// beating the tail again for the turn, as it does for a fish that has arrived.
    #[test]
    fn a_lost_fish_seen_again_heading_for_a_wall_is_turned_away_by_the_fence() {
        use super::super::geofence::fixtures::{fence, table};
        let gains = GuidanceGains {
            heading_gain: 1.0,
            max_bias_rad: 0.35,
            fence_bias_rad: 0.6,
            arrival_radius_m: 0.37,
            lost_after_s: GuidanceGains::DEFAULT_LOST_AFTER_S,
            ramp_down_s: GuidanceGains::DEFAULT_RAMP_DOWN_S,
        };
        let mut g = Guidance::new(gains, Some(fence()), 0.12);
        let escapes = table();
        // Along the tank's middle at 0.4 m/s toward the wall at x = 4 m.
        let fix = |t: f64| Fix {
            time_s: t,
            head_m: Vec2::new(0.8 + 0.4 * t, 1.5),
            heading_rad: 0.0,
        };
        let mut t = 0.0;
        let step = |g: &mut Guidance, t: f64, seen: bool| {
            g.update(t, 0.0, seen.then(|| fix(t)), 1.0, &escapes, 0.0)
        };
        while t < 2.0 {
            step(&mut g, t, true);
            if t > 0.5 && g.mode() == &Mode::Manual {
                assert!(g.hold_heading(Some(0.0)));
            }
            t += 0.05;
        }
        // Four seconds without a pose: lost, the steering centred, the tail ramping down.
        while t < 4.0 {
            let out = step(&mut g, t, false);
            assert_eq!(
                out.fence, None,
                "no fence verdict on a fish unseen at {t:.2} s"
            );
            t += 0.05;
        }
        assert!(matches!(g.mode(), Mode::Lost { .. }), "{:?}", g.mode());
        // Seen again at 2.4 m, still heading for the wall 1.6 m on.
        let mut turned = None;
        while t < 8.0 && turned.is_none() {
            let out = step(&mut g, t, true);
            if let Some(FenceAction::TurnAway { bias_rad, .. }) = out.fence {
                turned = Some((t, bias_rad, out.amplitude_scale));
            }
            t += 0.05;
        }
        let (at_s, bias_rad, amplitude) =
            turned.expect("the fence turned the lost fish away from the wall");
        eprintln!(
            "turned at {at_s:.2} s, the head {:.2} m from the wall",
            4.0 - fix(at_s).head_m.x
        );
        assert!(fix(at_s).head_m.x < 3.5, "turned at {at_s:.2} s");
        assert_eq!(bias_rad.abs(), 0.6);
        assert_eq!(amplitude, 1.0);
        assert!(matches!(g.mode(), Mode::Lost { .. }), "{:?}", g.mode());
    }

    #[test]
    fn whole_degrees_never_shows_minus_zero() {
        assert_eq!(whole_degrees(-0.004), "0");
        assert_eq!(whole_degrees(0.0), "0");
        assert_eq!(whole_degrees(-1f64.to_radians()), "-1");
        assert_eq!(
            Mode::HeadingHold {
                heading_rad: -0.3f64.to_radians()
            }
            .label(),
            "HOLD 0 deg"
        );
    }
}
