//! The closed loop in the live interface (docs/navigation.md): the guidance fed with the
//! camera's poses of the fish on the tank's floor and with the control loop's ticks, its
//! steering sent to the loop as the operator's own commands would be. State and update only:
//! the interface turns what it returns into commands and notes.

use crate::config::profile::GuidanceCue;
use crate::control::ProfileCue;
use crate::control::geofence::{EscapeTable, Geofence};
use crate::control::guidance::{Fix, Guidance, GuidanceGains, Mode};
use crate::control::{OperatorCommand, Param};
use crate::live::escape_planner::{EscapePlanner, GaitKey, swim_escapes};
use crate::live::stepper::Snapshot;
use crate::model::{Fish, HydroModel, SwimSettings};
use crate::vision::MeasuredPose;

/// The guidance of a live session, and what it needs besides the poses and the ticks.
#[derive(Debug)]
pub struct LiveGuidance {
    guidance: Guidance,
    /// The route `G` swims: the command line's goal (tank metres), if one was given.
    pub route: Vec<[f64; 2]>,
    /// The escapes the fence judges with: the gait's being swum, once they are swum (until
    /// then, the last gait's).
    escapes: EscapeTable,
    /// The gait `escapes` are of.
    escapes_of: Option<GaitKey>,
    /// The escapes of the operator's gaits, swum off the interface's thread.
    planner: EscapePlanner,
    /// A gait whose escapes could not be swum, and why: the loop is not engaged on it.
    refused: Option<(GaitKey, String)>,
    fish: Fish,
    /// The newest pose not yet handed to the guidance.
    pending: Option<Fix>,
    /// The operator's amplitude when the loop found the measurement lost (BL): given back
    /// when the loop resumes. Also the amplitude the route ended at, which the fence's turns
    /// swim at once the tail has stopped.
    amplitude_before_loss_bl: Option<f64>,
    /// The steering last sent (deg), so that a steady command is not sent every tick.
    last_sent_deg: Option<f64>,
    last_label: String,
    /// Which mode that was (a mode's kind, not its heading or waypoint).
    last_kind: std::mem::Discriminant<Mode>,
    /// The profile's cue last acted on, and the last one that could not be (told once).
    acted_cue: Option<ProfileCue>,
    warned_cue: Option<ProfileCue>,
}

/// What a tick asks of the interface.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GuidanceTick {
    pub commands: Vec<OperatorCommand>,
    /// For the event log and the recording: `(a warning, text)`.
    pub notes: Vec<(bool, String)>,
    /// For the recording: the loop at this tick, while it steers and as its mode changes.
    pub record: Option<crate::recording::records::GuidanceRecord>,
}

impl LiveGuidance {
    /// The loop for `fish`, with the tank's `fence` (none where the floor has no walls to
    /// keep to) and `route` the goal given on the command line. With a fence, its escapes are
    /// swum for the fish file's default gait here, before the session starts, and for each
    /// gait the operator swims after, in the background ([`EscapePlanner`]).
    pub fn new(fish: &Fish, fence: Option<Geofence>, route: Vec<[f64; 2]>) -> Result<Self, String> {
        let gains = GuidanceGains {
            heading_gain: fish.steering.heading_gain,
            max_bias_rad: fish.steering.max_bias_rad,
            fence_bias_rad: fish.steering.fence_bias_rad,
            arrival_radius_m: 0.5 * fish.body_length_m(),
            lost_after_s: GuidanceGains::DEFAULT_LOST_AFTER_S,
            ramp_down_s: GuidanceGains::DEFAULT_RAMP_DOWN_S,
        };
        let nose_ahead_m = 0.5 * fish.links[0].length_m;
        let defaults = GaitKey::new(&SwimSettings::defaults(fish), HydroModel::Lighthill);
        let (escapes, escapes_of) = match fence {
            Some(_) => (
                swim_escapes(fish, &defaults.settings, defaults.hydro)?,
                Some(defaults),
            ),
            None => (
                EscapeTable {
                    rows: Vec::new(),
                    steering_time_constant_s: fish.steering.time_constant_s,
                    glide: Vec::new(),
                },
                None,
            ),
        };
        Ok(Self {
            guidance: Guidance::new(gains, fence, nose_ahead_m),
            route,
            escapes,
            escapes_of,
            planner: EscapePlanner::new(fish),
            refused: None,
            fish: fish.clone(),
            pending: None,
            amplitude_before_loss_bl: None,
            last_sent_deg: None,
            last_label: Mode::Manual.label(),
            last_kind: std::mem::discriminant(&Mode::Manual),
            acted_cue: None,
            warned_cue: None,
        })
    }

    pub fn mode(&self) -> &Mode {
        self.guidance.mode()
    }

    pub fn fence(&self) -> Option<&Geofence> {
        self.guidance.fence.as_ref()
    }

    /// The heading the loop steers to now (rad), while it steers one.
    pub fn set_heading_rad(&self) -> Option<f64> {
        match self.mode() {
            Mode::HeadingHold { heading_rad } => Some(*heading_rad),
            Mode::Route { waypoints, next } => {
                let fix = self.guidance.last_fix()?;
                let w = waypoints[*next];
                Some((w[1] - fix.head_m.y).atan2(w[0] - fix.head_m.x))
            }
            _ => None,
        }
    }

    /// A measured pose (tank floor, the session's clock).
    pub fn on_pose(&mut self, pose: &MeasuredPose) {
        self.pending = Some(Fix {
            time_s: pose.time_s,
            head_m: crate::model::Vec2::new(pose.head_m[0], pose.head_m[1]),
            heading_rad: pose.heading_rad,
        });
    }

    /// `H`: hold the measured heading; after a loss, resume. Returns what to tell the
    /// operator.
    pub fn hold(&mut self, snapshot: Option<&Snapshot>) -> Result<String, String> {
        let time_s = snapshot.map_or(0.0, |s| s.time_s);
        if matches!(self.mode(), Mode::Lost { .. }) {
            return self.resume(time_s);
        }
        self.hold_at(snapshot, None)
    }

    /// Holds `heading_rad` (a typed heading, a profile's), or the measured one where `None`.
    /// Needs a pose: the loop steers by what the camera measures.
    pub fn hold_at(
        &mut self,
        snapshot: Option<&Snapshot>,
        heading_rad: Option<f64>,
    ) -> Result<String, String> {
        const NO_POSE: &str =
            "heading hold: no measured pose yet (the camera has not found the fish)";
        if self.guidance.last_fix().is_none() {
            return Err(NO_POSE.into());
        }
        self.prepare(snapshot)?;
        if !self.guidance.hold_heading(heading_rad) {
            return Err(NO_POSE.into());
        }
        Ok(format!("loop: {}", self.mode().label()))
    }

    /// `G`: swim the route (the command line's goal, or the profile's waypoints); after a
    /// loss, resume.
    pub fn go(&mut self, snapshot: Option<&Snapshot>) -> Result<String, String> {
        let time_s = snapshot.map_or(0.0, |s| s.time_s);
        if matches!(self.mode(), Mode::Lost { .. }) {
            return self.resume(time_s);
        }
        if self.route.is_empty() {
            return Err(
                "no route: give a goal with --goal X,Y (tank metres), or play a profile with a \
                 [route]"
                    .into(),
            );
        }
        if self.guidance.last_fix().is_none() {
            return Err("route: no measured pose yet (the camera has not found the fish)".into());
        }
        self.prepare(snapshot)?;
        self.guidance.follow(self.route.clone());
        let w = self.route[self.route.len() - 1];
        Ok(format!(
            "loop: {} to ({:.2}, {:.2}) m on the tank's floor",
            self.mode().label(),
            w[0],
            w[1]
        ))
    }

    /// A profile starts: its cues are new, and its route (if it has one) is the one `G` and
    /// its `guidance = "route"` swim.
    pub fn new_playback(&mut self, route_m: &[[f64; 2]]) {
        self.acted_cue = None;
        self.warned_cue = None;
        if !route_m.is_empty() {
            self.route = route_m.to_vec();
        }
    }

    /// What the fish does once the route ends (`--on-arrival`).
    pub fn set_on_arrival(&mut self, on_arrival: crate::control::guidance::OnArrival) {
        self.guidance.on_arrival = on_arrival;
    }

    /// A profile's word on who steers, acted on once per cue: the loop holds, swims the
    /// route, or stands by. Returns the note to make; a cue the loop cannot follow yet (no
    /// pose) is tried again on the next tick, and told once.
    pub fn on_cue(&mut self, cue: ProfileCue, snapshot: &Snapshot) -> Option<(bool, String)> {
        if self.acted_cue == Some(cue) {
            return None;
        }
        let said = format!("profile keyframe {}", cue.keyframe);
        let result = match cue.cue {
            GuidanceCue::Manual => {
                self.acted_cue = Some(cue);
                return self.manual_because(&said).map(|note| (false, note));
            }
            GuidanceCue::Hold(heading_deg) => {
                self.hold_at(Some(snapshot), heading_deg.map(f64::to_radians))
            }
            GuidanceCue::Route => self.go(Some(snapshot)),
        };
        match result {
            Ok(note) => {
                self.acted_cue = Some(cue);
                Some((false, format!("{note} ({said})")))
            }
            Err(why) if self.warned_cue != Some(cue) => {
                self.warned_cue = Some(cue);
                Some((true, format!("{said}: {why}; trying again as poses come")))
            }
            Err(_) => None,
        }
    }

    fn resume(&mut self, time_s: f64) -> Result<String, String> {
        if self.guidance.resume(time_s) {
            Ok(format!("loop resumed: {}", self.mode().label()))
        } else {
            Err("the measurement is still lost: the loop resumes once poses come again".into())
        }
    }

    /// The fence's escapes for the gait now: the table if it is swum, else asked for (the
    /// fence judges with the last gait's until it comes, a tick or a few later). Never waits.
    /// Refused for a gait whose escapes could not be swum.
    fn prepare(&mut self, snapshot: Option<&Snapshot>) -> Result<(), String> {
        if self.guidance.fence.is_none() {
            return Ok(());
        }
        let settings: SwimSettings =
            snapshot.map_or_else(|| SwimSettings::defaults(&self.fish), |s| s.target);
        let hydro = snapshot.map_or(HydroModel::Lighthill, |s| s.hydro);
        let key = GaitKey::new(&settings, hydro);
        if let Some((gait, why)) = &self.refused
            && *gait == key
        {
            return Err(why.clone());
        }
        self.take_escapes(key);
        Ok(())
    }

    /// Asks for `key`'s escapes, and judges with them if they are swum.
    fn take_escapes(&mut self, key: GaitKey) {
        if self.escapes_of == Some(key) {
            return;
        }
        self.planner.want(key);
        if let Some(table) = self.planner.table(&key) {
            self.escapes = table.clone();
            self.escapes_of = Some(key);
        }
    }

    /// Whether the fence judges with the escapes of the gait being swum.
    pub fn escapes_current(&self, snapshot: &Snapshot) -> bool {
        self.guidance.fence.is_none()
            || self.escapes_of == Some(GaitKey::new(&snapshot.target, snapshot.hydro))
    }

    /// Waits for the escapes being swum (a test's).
    pub fn finish_escapes(&mut self) {
        if let Some(failed) = self.planner.finish() {
            self.refused = Some(failed);
        }
    }

    /// The operator took over: a steering or parameter key, a preset, a profile, Space.
    /// Returns the note to make, if an automatic mode ended.
    pub fn manual(&mut self) -> Option<String> {
        self.manual_because("the operator's key")
    }

    /// The automatic mode ends, for `reason`; the note to make, if one was on.
    fn manual_because(&mut self, reason: &str) -> Option<String> {
        if matches!(self.mode(), Mode::Manual) {
            return None;
        }
        let was = self.mode().label();
        self.guidance.manual();
        self.last_sent_deg = None;
        // A loss's lowered amplitude stays the operator's to raise.
        self.amplitude_before_loss_bl = None;
        self.last_label = self.mode().label();
        self.last_kind = std::mem::discriminant(self.mode());
        Some(format!("loop: {was} -> MANUAL ({reason})"))
    }

    /// One control tick.
    pub fn tick(&mut self, snapshot: &Snapshot) -> GuidanceTick {
        let mut out = GuidanceTick::default();
        if self.guidance.fence.is_some() {
            let key = GaitKey::new(&snapshot.target, snapshot.hydro);
            if let Some((gait, why)) = self.planner.poll() {
                if gait == key
                    && let Some(note) = self.manual_because(&why)
                {
                    out.notes.push((true, note));
                }
                self.refused = Some((gait, why));
            }
            if self.refused.as_ref().is_none_or(|(gait, _)| *gait != key) {
                self.take_escapes(key);
            }
        }
        let fix = self.pending.take();
        let automatic = !matches!(self.mode(), Mode::Manual) && !self.mode().route_ended();
        // Arrived, the loop still stops the tail, centres the steering and keeps the fence.
        if matches!(self.mode(), Mode::Manual) && self.guidance.fence.is_none() {
            // Nothing to steer and no fence to keep: the poses still go in, for the speed and
            // the heading filter.
            if let Some(f) = fix {
                self.feed(snapshot, Some(f));
            }
            return out;
        }
        let g = self.feed(snapshot, fix);
        out.notes.extend(
            g.events
                .iter()
                .map(|e| (e.kind.warns(), format!("loop: {}", e.text))),
        );
        // The fence's stop latches: E-STOP is sent once, as the mode changes.
        if g.estop && self.last_kind != std::mem::discriminant(&Mode::Fenced) {
            out.commands.push(OperatorCommand::EStop);
        }
        if let Some(b) = g.bias_command_rad {
            let deg = b.to_degrees();
            // Centred is centred: a last step under the resolution is sent too.
            if self
                .last_sent_deg
                .is_none_or(|last| (last - deg).abs() > 0.05 || (deg == 0.0 && last != 0.0))
            {
                out.commands.push(OperatorCommand::Guide {
                    param: Param::Steering,
                    value: deg,
                });
                self.last_sent_deg = Some(deg);
            }
        }
        // Lost: the amplitude ramps down from the operator's; it is given back on resuming.
        // Arrived or given up: the tail stops (ramped, as every amplitude change is) or beats
        // on as the arrival says, and beats again while the fence turns a stopped fish off a
        // wall.
        match self.mode() {
            m if matches!(m, Mode::Lost { .. }) || m.route_ended() => {
                let base = *self
                    .amplitude_before_loss_bl
                    .get_or_insert(snapshot.target.tail_amplitude_bl);
                let want = base * g.amplitude_scale;
                if (snapshot.target.tail_amplitude_bl - want).abs() > 1e-4 {
                    out.commands.push(OperatorCommand::Guide {
                        param: Param::Amplitude,
                        value: want,
                    });
                }
            }
            Mode::HeadingHold { .. } | Mode::Route { .. } => {
                if let Some(base) = self.amplitude_before_loss_bl.take() {
                    out.commands.push(OperatorCommand::Guide {
                        param: Param::Amplitude,
                        value: base,
                    });
                }
            }
            _ => {}
        }
        let label = self.mode().label();
        let changed = std::mem::discriminant(self.mode()) != self.last_kind;
        if changed {
            out.notes
                .push((false, format!("loop: {} -> {label}", self.last_label)));
        }
        self.last_label = label;
        self.last_kind = std::mem::discriminant(self.mode());
        if changed || automatic {
            out.record = Some(self.record(snapshot));
        }
        out
    }

    /// The loop now, for the recording.
    fn record(&self, snapshot: &Snapshot) -> crate::recording::records::GuidanceRecord {
        let (route_m, next) = match self.mode() {
            Mode::Route { waypoints, next } => (waypoints.clone(), Some(*next)),
            _ => (Vec::new(), None),
        };
        crate::recording::records::GuidanceRecord {
            tick: snapshot.tick,
            time_s: snapshot.time_s,
            mode: self.mode().label(),
            set_heading_rad: self.set_heading_rad(),
            route_m,
            next,
            fence_m: self.fence().map(|f| f.inner_m()),
        }
    }

    fn feed(
        &mut self,
        snapshot: &Snapshot,
        fix: Option<Fix>,
    ) -> crate::control::guidance::GuidanceOutput {
        let settings = &snapshot.applied;
        let beat_s = 1.0 / settings.frequency_hz.max(0.1);
        let phase_rad = snapshot.telemetry.physics.map_or(
            std::f64::consts::TAU * settings.frequency_hz * snapshot.time_s,
            |p| p.phase_rad,
        );
        self.guidance.update(
            snapshot.time_s,
            phase_rad,
            fix,
            beat_s,
            &self.escapes,
            settings.steering_rad,
        )
    }
}
