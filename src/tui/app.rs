//! The interface's state and its update function: no terminal, no clock, no I/O. Everything the
//! view draws is here, and every key's effect is a testable change of it.

use super::keys::{action_for, is_estop_key};
use crate::config::profile::{Interpolation, Keyframe, Profile};
use crate::config::{FishFile, ServoCalibration};
use crate::control::{OperatorCommand, Param, Safety};
use crate::live::Snapshot;
use crate::model::{HydroModel, Vec2};
use crate::sim::SwimSettings;
use crossterm::event::KeyEvent;
use std::collections::VecDeque;
use std::path::PathBuf;

/// Fine and coarse steps per parameter, in the operator's units (the parameter table's).
pub fn steps(param: Param) -> (f64, f64) {
    param.steps()
}

/// Seconds of history the charts show.
pub const CHART_SECONDS: f64 = 15.0;
/// Seconds of tick lateness the status bar's p99 covers.
pub const LATENESS_WINDOW_S: f64 = 10.0;
/// Seconds of tail-tip trail in the top view.
pub const TRAIL_SECONDS: f64 = 2.0;
const EVENT_LINES: usize = 200;
const PATH_POINTS: usize = 4000;

#[derive(Clone, Debug, PartialEq)]
pub enum Mode {
    Normal,
    Help,
    ConfirmArm,
    ConfirmQuit,
    /// Jogging one servo at a time to find its centre and limits, with what is marked so far.
    Calibrate(CalibrationSession),
    /// `T`: typing the heading for the loop to hold (degrees, as typed so far).
    TypeHeading(String),
}

/// The most characters a typed heading takes (`-359.99` and a little more).
pub const HEADING_CHARACTERS: usize = 8;

/// Step sizes of the calibration jog, in microseconds.
pub const JOG_FINE_US: f64 = 1.0;
pub const JOG_US: f64 = 10.0;
pub const JOG_COARSE_US: f64 = 50.0;

/// A calibration in progress.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationSession {
    /// 0 head-body, 1 body-tail.
    pub joint: usize,
    pub pulses_us: [f64; 2],
    /// The calibration as marked so far.
    pub values: [ServoCalibration; 2],
}

/// What a key means.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    Adjust(Param, f64),
    CentreSteering,
    SwitchGait,
    ToggleHydro,
    Preset(usize),
    RequestArm,
    Disarm,
    EStop,
    ToggleHelp,
    RequestQuit,
    Confirm,
    Cancel,
    /// Start the loaded profile, or pause / resume the one playing.
    PlayPause,
    StopPlayback,
    /// Start or stop recording the operator's changes as a profile.
    ToggleProfileRecording,
    ToggleCalibration,
    NextJoint,
    Jog(f64),
    MarkCentre,
    MarkMin,
    MarkMax,
    WriteCalibration,
    /// The closed loop: hold the measured heading (or resume it after a loss).
    HoldHeading,
    /// The closed loop: swim to the command line's goal (or resume after a loss).
    GoToGoal,
    /// The closed loop: type a heading to hold.
    TypeHeading,
    /// A character typed into the prompt.
    TypeChar(char),
    /// The prompt's last character removed.
    DeleteChar,
}

/// What the runtime must do after an update.
#[derive(Clone, Debug, PartialEq)]
pub enum Effect {
    Send(OperatorCommand),
    /// Write this recorded profile to `profiles/`.
    SaveProfile(Profile),
    /// Write this calibration into the fish file.
    WriteCalibration([ServoCalibration; 2]),
    /// A line for the event log and the recording, through the control loop: `(a warning,
    /// text)`.
    Note(bool, String),
    /// The closed loop at a tick, for the recording.
    Record(Box<crate::recording::records::GuidanceRecord>),
    Quit,
}

/// The operator's changes since recording started, as keyframes.
#[derive(Clone, Debug)]
pub struct ProfileRecording {
    pub start_time_s: f64,
    pub last: SwimSettings,
    pub keyframes: Vec<Keyframe>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct LogLine {
    pub time_s: f64,
    pub warning: bool,
    pub text: String,
}

/// Rolling series for the charts, as `(time, value)`.
#[derive(Clone, Debug, Default)]
pub struct History {
    pub speed_m_s: VecDeque<(f64, f64)>,
    pub yaw_deg: VecDeque<(f64, f64)>,
    pub command_deg: [VecDeque<(f64, f64)>; 2],
    pub actual_deg: [VecDeque<(f64, f64)>; 2],
    /// Tail-tip positions of the last seconds (world frame).
    pub trail_m: VecDeque<(f64, Vec2)>,
    /// Centre of mass, decimated, since the start.
    pub path_m: Vec<Vec2>,
}

fn push_window<T>(q: &mut VecDeque<(f64, T)>, t: f64, v: T, seconds: f64) {
    q.push_back((t, v));
    while q.front().is_some_and(|(t0, _)| *t0 < t - seconds) {
        q.pop_front();
    }
}

/// A typed heading: degrees on the tank's floor, from its X axis toward its Y axis.
pub fn parse_heading_deg(typed: &str) -> Result<f64, String> {
    match typed.parse::<f64>() {
        Ok(deg) if deg.is_finite() && (-360.0..=360.0).contains(&deg) => Ok(deg),
        _ => Err(format!(
            "heading '{typed}': type degrees from -360 to 360 (on the tank's floor, from its X \
             axis toward its Y axis), then Enter; Esc cancels"
        )),
    }
}

pub struct App {
    pub backend: String,
    pub fish: FishFile,
    pub recording: Option<PathBuf>,
    pub recording_bytes: Option<u64>,
    pub mode: Mode,
    pub latest: Option<Snapshot>,
    pub history: History,
    pub events: VecDeque<LogLine>,
    /// Worst tick lateness over the last second, for the status bar.
    pub recent_lateness_us: VecDeque<(f64, f64)>,
    pub should_quit: bool,
    /// A profile given on the command line, played once armed: `(profile, speed, loop)`.
    pub pending_profile: Option<(Profile, f64, bool)>,
    pub profile_recording: Option<ProfileRecording>,
    /// The control loop's scheduling, for the status bar (none before the loop runs).
    pub loop_priority: Option<crate::live::priority::LoopPriority>,
    /// The overhead camera, when the session has one.
    pub camera: Option<super::camera_state::CameraState>,
    /// The closed loop on the camera's poses, when the session has a camera.
    pub guidance: Option<super::guidance_state::LiveGuidance>,
}

impl App {
    pub fn new(backend: &str, fish: FishFile, recording: Option<PathBuf>) -> Self {
        Self {
            backend: backend.into(),
            fish,
            recording,
            recording_bytes: None,
            mode: Mode::Normal,
            latest: None,
            history: History::default(),
            events: VecDeque::new(),
            recent_lateness_us: VecDeque::new(),
            should_quit: false,
            pending_profile: None,
            profile_recording: None,
            loop_priority: None,
            camera: None,
            guidance: None,
        }
    }

    /// Takes in one event of the camera thread.
    pub fn on_camera(&mut self, event: crate::live::camera::CameraEvent) {
        if let (Some(g), crate::live::camera::CameraEvent::Frame(f)) = (&mut self.guidance, &event)
            && let crate::vision::pose::Measurement::Found(p) = &f.measurement
        {
            g.on_pose(p);
        }
        let Some(camera) = &mut self.camera else {
            return;
        };
        if let Some((warning, text)) = camera.on_event(event) {
            self.log(warning, text);
        }
    }

    pub fn safety(&self) -> Safety {
        self.latest.as_ref().map_or(Safety::Disarmed, |s| s.safety)
    }

    pub fn hydro(&self) -> HydroModel {
        self.latest
            .as_ref()
            .map_or(HydroModel::Lighthill, |s| s.hydro)
    }

    pub fn log(&mut self, warning: bool, text: impl Into<String>) {
        let time_s = self.latest.as_ref().map_or(0.0, |s| s.time_s);
        self.events.push_back(LogLine {
            time_s,
            warning,
            text: text.into(),
        });
        while self.events.len() > EVENT_LINES {
            self.events.pop_front();
        }
    }

    /// Applies every key that was waiting, in one go. An E-STOP (Space) among them is applied
    /// first, whatever is queued ahead of it, and the keys typed before it are dropped: they
    /// asked for something the stop supersedes. Keys after it apply as usual, each read in the
    /// mode the keys before it left (so `a` then `y` arms).
    pub fn on_keys(&mut self, keys: &[KeyEvent]) -> Vec<Effect> {
        let mut effects = vec![];
        let after_stop = match keys.iter().rposition(is_estop_key) {
            Some(last_stop) => {
                effects.extend(self.update(Action::EStop));
                let dropped = keys[..last_stop]
                    .iter()
                    .filter(|k| action_for(&self.mode, **k).is_some() && !is_estop_key(k))
                    .count();
                if dropped > 0 {
                    self.log(
                        true,
                        format!("E-STOP first: {dropped} keys queued before it were dropped"),
                    );
                }
                &keys[last_stop + 1..]
            }
            None => keys,
        };
        for key in after_stop {
            if let Some(action) = action_for(&self.mode, *key) {
                effects.extend(self.update(action));
            }
        }
        effects
    }

    /// A paste (the terminal's bracketed paste) is one event that changes nothing: text pasted
    /// into the interface by mistake must not become a storm of parameter changes.
    pub fn on_paste(&mut self, characters: usize) {
        self.log(
            true,
            format!("paste of {characters} characters ignored: type keys one at a time"),
        );
    }

    /// Applies one action; returns what the runtime must do.
    pub fn update(&mut self, action: Action) -> Vec<Effect> {
        let send = |c| vec![Effect::Send(c)];
        match (self.mode.clone(), action) {
            // Space stops everything, in every mode (and ends a calibration and the loop).
            (_, Action::EStop) => {
                self.mode = if self.mode == Mode::Help {
                    Mode::Help
                } else {
                    Mode::Normal
                };
                let mut effects = send(OperatorCommand::EStop);
                effects.extend(self.take_over());
                effects
            }
            (Mode::Calibrate(_), a) => self.calibrate(a),
            (Mode::TypeHeading(typed), a) => self.type_heading(typed, a),
            (Mode::ConfirmArm, Action::Confirm) => {
                self.mode = Mode::Normal;
                let mut effects = self.take_over();
                effects.extend(send(OperatorCommand::Arm));
                effects.extend(self.start_pending_profile());
                effects
            }
            (Mode::ConfirmQuit, Action::Confirm) => {
                self.should_quit = true;
                vec![Effect::Quit]
            }
            (Mode::ConfirmArm | Mode::ConfirmQuit, Action::Cancel) => {
                self.mode = Mode::Normal;
                vec![]
            }
            (Mode::ConfirmQuit, Action::RequestQuit) => {
                // Ctrl-C twice quits without waiting for the answer.
                self.should_quit = true;
                vec![Effect::Quit]
            }
            (Mode::ConfirmArm | Mode::ConfirmQuit, _) => vec![],
            (Mode::Help, Action::ToggleHelp | Action::Cancel) => {
                self.mode = Mode::Normal;
                vec![]
            }
            (_, Action::ToggleHelp) => {
                self.mode = Mode::Help;
                vec![]
            }
            (_, Action::RequestQuit) => {
                if self.safety() == Safety::Armed {
                    self.mode = Mode::ConfirmQuit;
                    vec![]
                } else {
                    self.should_quit = true;
                    vec![Effect::Quit]
                }
            }
            (Mode::Help, _) => vec![],
            (Mode::Normal, a) => self.normal(a),
        }
    }

    /// The operator's own steering or parameter change: the loop's automatic mode ends first.
    fn take_over(&mut self) -> Vec<Effect> {
        self.guidance
            .as_mut()
            .and_then(|g| g.manual())
            .map(|note| Effect::Note(false, note))
            .into_iter()
            .collect()
    }

    /// `H` and `G`: the loop engaged (only armed: a fish at rest has no heading to hold).
    fn engage(&mut self, action: Action) -> Vec<Effect> {
        self.engage_with(action, None)
    }

    /// A typed heading held.
    fn engage_at(&mut self, heading_rad: Option<f64>) -> Vec<Effect> {
        self.engage_with(Action::TypeHeading, heading_rad)
    }

    /// `T`: the prompt opens where the loop could hold what is typed.
    fn open_heading_prompt(&mut self) -> Vec<Effect> {
        if self.loop_refuses() {
            return vec![];
        }
        self.mode = Mode::TypeHeading(String::new());
        vec![]
    }

    /// Whether the loop cannot engage now (no camera, not armed), told to the operator.
    fn loop_refuses(&mut self) -> bool {
        if self.guidance.is_none() {
            self.log(
                true,
                "the closed loop needs the camera: start with --camera (synthetic, or a video or \
                 device with --tank)",
            );
            return true;
        }
        if self.latest.as_ref().map(|s| s.safety) != Some(Safety::Armed) {
            self.log(true, "arm first (a): the loop steers a swimming fish");
            return true;
        }
        false
    }

    fn engage_with(&mut self, action: Action, heading_rad: Option<f64>) -> Vec<Effect> {
        if self.loop_refuses() {
            return vec![];
        }
        let Some(g) = &mut self.guidance else {
            return vec![];
        };
        let latest = self.latest.as_ref();
        let result = match action {
            Action::HoldHeading => g.hold(latest),
            Action::TypeHeading => g.hold_at(latest, heading_rad),
            _ => g.go(latest),
        };
        match result {
            Ok(note) => vec![Effect::Note(false, note)],
            Err(why) => {
                self.log(true, why);
                vec![]
            }
        }
    }

    /// The heading prompt: digits, a sign, a point and an exponent are typed (so that what is
    /// refused is echoed as typed: `1e999`, not `1999`); Enter holds the heading, Esc leaves
    /// it; anything else is not a number and is ignored.
    fn type_heading(&mut self, mut typed: String, action: Action) -> Vec<Effect> {
        match action {
            Action::TypeChar(c)
                if (c.is_ascii_digit() || matches!(c, '-' | '+' | '.' | 'e' | 'E'))
                    && typed.len() < HEADING_CHARACTERS =>
            {
                typed.push(c);
                self.mode = Mode::TypeHeading(typed);
                vec![]
            }
            Action::DeleteChar => {
                typed.pop();
                self.mode = Mode::TypeHeading(typed);
                vec![]
            }
            Action::Cancel => {
                self.mode = Mode::Normal;
                vec![]
            }
            // Ctrl-C quits from the prompt too (asking first while armed).
            Action::RequestQuit => {
                self.mode = Mode::Normal;
                self.update(Action::RequestQuit)
            }
            Action::Confirm => match parse_heading_deg(&typed) {
                Ok(deg) => {
                    self.mode = Mode::Normal;
                    self.engage_at(Some(deg.to_radians()))
                }
                Err(why) => {
                    self.log(true, why);
                    vec![]
                }
            },
            _ => vec![],
        }
    }

    fn normal(&mut self, action: Action) -> Vec<Effect> {
        let operator_steers = matches!(
            action,
            Action::Adjust(..)
                | Action::CentreSteering
                | Action::SwitchGait
                | Action::Preset(_)
                | Action::Disarm
                | Action::PlayPause
                | Action::StopPlayback
                | Action::ToggleCalibration
        );
        let mut effects = if operator_steers {
            self.take_over()
        } else {
            vec![]
        };
        effects.extend(self.normal_action(action));
        effects
    }

    fn normal_action(&mut self, action: Action) -> Vec<Effect> {
        let send = |c| vec![Effect::Send(c)];
        match action {
            Action::HoldHeading | Action::GoToGoal => self.engage(action),
            Action::TypeHeading => self.open_heading_prompt(),
            Action::Adjust(param, delta) => send(OperatorCommand::Adjust { param, delta }),
            Action::CentreSteering => send(OperatorCommand::Set {
                param: Param::Steering,
                value: 0.0,
            }),
            Action::SwitchGait => send(OperatorCommand::SwitchGait),
            Action::ToggleHydro => send(OperatorCommand::SetHydro(match self.hydro() {
                HydroModel::Lighthill => HydroModel::Resistive,
                HydroModel::Resistive => HydroModel::Lighthill,
            })),
            Action::Preset(i) => self.preset(i),
            Action::RequestArm => {
                if self.safety() != Safety::Armed {
                    self.mode = Mode::ConfirmArm;
                }
                vec![]
            }
            Action::Disarm => send(OperatorCommand::Disarm),
            Action::PlayPause => self.play_or_pause(),
            Action::StopPlayback => send(OperatorCommand::StopPlayback),
            Action::ToggleProfileRecording => match self.profile_recording.take() {
                Some(rec) => self.finish_profile_recording(rec),
                None => self.start_profile_recording(),
            },
            Action::ToggleCalibration => self.start_calibration(),
            Action::Confirm | Action::Cancel => vec![],
            Action::NextJoint
            | Action::Jog(_)
            | Action::MarkCentre
            | Action::MarkMin
            | Action::MarkMax
            | Action::WriteCalibration
            | Action::TypeChar(_)
            | Action::DeleteChar => vec![],
            Action::EStop | Action::ToggleHelp | Action::RequestQuit => unreachable!("handled"),
        }
    }

    /// Keys 1 to 9: the fish file's presets.
    fn preset(&mut self, i: usize) -> Vec<Effect> {
        match self.fish.presets.get(i) {
            Some(p) => vec![Effect::Send(OperatorCommand::Preset(p.clone()))],
            None => {
                self.log(
                    true,
                    format!("no preset {} in {}", i + 1, self.fish.path.display()),
                );
                vec![]
            }
        }
    }

    /// `p`: pause or resume the profile playing, or start the loaded one once armed.
    fn play_or_pause(&mut self) -> Vec<Effect> {
        if self.latest.as_ref().is_some_and(|s| s.playback.is_some()) {
            vec![Effect::Send(OperatorCommand::PauseResume)]
        } else if self.pending_profile.is_some() {
            if self.safety() == Safety::Armed {
                self.start_pending_profile()
            } else {
                self.log(true, "arm first (a): the profile starts once armed");
                vec![]
            }
        } else {
            self.log(true, "no profile to play: start robofish with `play FILE`");
            vec![]
        }
    }

    /// `r`, recording: every parameter change from now on becomes a keyframe.
    fn start_profile_recording(&mut self) -> Vec<Effect> {
        let Some(s) = &self.latest else { return vec![] };
        let mut first = Keyframe::default();
        for p in Param::ALL {
            first.set(p, p.get(&s.target));
        }
        first.gait = Some(s.target.gait);
        self.profile_recording = Some(ProfileRecording {
            start_time_s: s.time_s,
            last: s.target,
            keyframes: vec![first],
        });
        self.log(
            false,
            "recording a profile: every parameter change becomes a keyframe (r to stop)",
        );
        vec![]
    }

    /// `r` again: the recorded profile is saved, and ready to play back with `p`.
    fn finish_profile_recording(&mut self, rec: ProfileRecording) -> Vec<Effect> {
        let profile = Profile {
            name: "recorded session".into(),
            description: format!(
                "recorded from the live interface on {}, {} keyframes",
                self.backend,
                rec.keyframes.len()
            ),
            fish: Some(self.fish.path.clone()),
            interpolation: Interpolation::Hold,
            looped: false,
            keyframes: rec.keyframes,
            route_m: vec![],
        };
        self.pending_profile = Some((profile.clone(), 1.0, false));
        self.log(false, "profile recorded: p plays it back");
        vec![Effect::SaveProfile(profile)]
    }

    /// `c`: calibration, armed only (it drives the servos), from the calibrated centres.
    fn start_calibration(&mut self) -> Vec<Effect> {
        if self.safety() != Safety::Armed {
            self.log(true, "calibration drives the servos: arm first (a)");
            return vec![];
        }
        let values = self.fish.calibration;
        let pulses_us = values.map(|c| c.center_us);
        self.mode = Mode::Calibrate(CalibrationSession {
            joint: 0,
            pulses_us,
            values,
        });
        vec![Effect::Send(OperatorCommand::Jog(Some(pulses_us)))]
    }

    fn calibrate(&mut self, action: Action) -> Vec<Effect> {
        let Mode::Calibrate(c) = &mut self.mode else {
            return vec![];
        };
        let j = c.joint;
        match action {
            Action::NextJoint => {
                c.joint = 1 - c.joint;
                vec![]
            }
            Action::Jog(delta) => {
                c.pulses_us[j] = (c.pulses_us[j] + delta).clamp(
                    crate::protocol::SERVO_PULSE_MIN_US,
                    crate::protocol::SERVO_PULSE_MAX_US,
                );
                vec![Effect::Send(OperatorCommand::Jog(Some(c.pulses_us)))]
            }
            Action::MarkCentre => {
                c.values[j].center_us = c.pulses_us[j];
                vec![]
            }
            Action::MarkMin => {
                c.values[j].min_us = c.pulses_us[j];
                vec![]
            }
            Action::MarkMax => {
                c.values[j].max_us = c.pulses_us[j];
                vec![]
            }
            Action::WriteCalibration => vec![Effect::WriteCalibration(c.values)],
            Action::ToggleCalibration | Action::Cancel => {
                self.mode = Mode::Normal;
                vec![Effect::Send(OperatorCommand::Jog(None))]
            }
            Action::RequestQuit => {
                self.mode = Mode::Normal;
                let mut effects = vec![Effect::Send(OperatorCommand::Jog(None))];
                effects.extend(self.update(Action::RequestQuit));
                effects
            }
            _ => vec![],
        }
    }

    fn start_pending_profile(&mut self) -> Vec<Effect> {
        match self.pending_profile.take() {
            Some((profile, speed, looped)) => {
                if let Some(g) = &mut self.guidance {
                    g.new_playback(&profile.route_m);
                }
                vec![Effect::Send(OperatorCommand::Play {
                    profile: Box::new(profile),
                    speed,
                    looped,
                })]
            }
            None => vec![],
        }
    }

    /// Takes in one snapshot from the control loop; returns what the closed loop asks this
    /// tick (its steering, and its notes).
    pub fn on_snapshot(&mut self, snapshot: Snapshot) -> Vec<Effect> {
        let mut effects = vec![];
        let cue = snapshot.playback.as_ref().and_then(|p| p.cue);
        if let (Some(g), Some(cue)) = (&mut self.guidance, cue)
            && let Some((warning, note)) = g.on_cue(cue, &snapshot)
        {
            effects.push(Effect::Note(warning, note));
        }
        if let Some(g) = &mut self.guidance {
            let tick = g.tick(&snapshot);
            effects.extend(tick.commands.into_iter().map(Effect::Send));
            effects.extend(tick.notes.into_iter().map(|(w, t)| Effect::Note(w, t)));
            if let Some(r) = tick.record {
                effects.push(Effect::Record(Box::new(r)));
            }
        }
        let t = snapshot.time_s;
        if let Some(rec) = &mut self.profile_recording {
            let now = snapshot.target;
            let mut frame = Keyframe::at(((t - rec.start_time_s) * 1e6).round() / 1e6);
            let mut changed = false;
            for p in Param::ALL {
                if (p.get(&now) - p.get(&rec.last)).abs() > 1e-12 {
                    frame.set(p, p.get(&now));
                    changed = true;
                }
            }
            if now.gait != rec.last.gait {
                frame.gait = Some(now.gait);
                changed = true;
            }
            if changed {
                rec.keyframes.push(frame);
                rec.last = now;
            }
        }
        for e in &snapshot.events {
            self.events.push_back(LogLine {
                time_s: t,
                warning: e.warning,
                text: e.text.clone(),
            });
        }
        while self.events.len() > EVENT_LINES {
            self.events.pop_front();
        }
        let h = &mut self.history;
        let tel = &snapshot.telemetry;
        for j in 0..2 {
            push_window(
                &mut h.command_deg[j],
                t,
                tel.joint_command_rad[j].to_degrees(),
                CHART_SECONDS,
            );
            push_window(
                &mut h.actual_deg[j],
                t,
                tel.joint_rad[j].to_degrees(),
                CHART_SECONDS,
            );
        }
        if let Some(p) = &tel.physics {
            push_window(
                &mut h.speed_m_s,
                t,
                p.head_velocity_m_s.norm(),
                CHART_SECONDS,
            );
            push_window(&mut h.yaw_deg, t, p.heading_rad.to_degrees(), CHART_SECONDS);
            push_window(&mut h.trail_m, t, p.tail_tip_m, TRAIL_SECONDS);
            if snapshot.tick.is_multiple_of(10) {
                h.path_m.push(p.centre_of_mass_m);
                if h.path_m.len() > PATH_POINTS {
                    // Keep the whole path at half the resolution.
                    h.path_m = h.path_m.iter().step_by(2).copied().collect();
                }
            }
        }
        push_window(
            &mut self.recent_lateness_us,
            t,
            snapshot.lateness_us,
            LATENESS_WINDOW_S,
        );
        self.latest = Some(snapshot);
        effects
    }

    /// Feasibility warnings for the operator: what the real servos would complain about.
    pub fn warnings(&self) -> Vec<String> {
        let Some(s) = &self.latest else {
            return vec![];
        };
        let fish = &self.fish.fish;
        let mut out = vec![];
        let tel = &s.telemetry;
        for j in 0..2 {
            let rate = tel.joint_command_rate_rad_s[j].abs();
            if rate > fish.servo.max_rate_rad_s {
                out.push(format!(
                    "joint {}: commanded {rate:.1} rad/s, servo max {:.2}",
                    j + 1,
                    fish.servo.max_rate_rad_s
                ));
            }
            if tel.rate_limited[j] {
                out.push(format!(
                    "joint {}: held to the servo's {:.2} rad/s by the host's rate limiter",
                    j + 1,
                    fish.servo.max_rate_rad_s
                ));
            }
            if tel.joint_clamped[j] {
                out.push(format!(
                    "joint {}: at its limit of {:.0} deg",
                    j + 1,
                    fish.joint_limit_rad.to_degrees()
                ));
            }
            if let Some(p) = &tel.physics {
                let torque = p.joint_torque_n_m[j].abs();
                if p.torque_limited[j] {
                    out.push(format!(
                        "joint {}: at its motor's torque limit ({torque:.2} N m), behind its command",
                        j + 1
                    ));
                } else if torque > fish.servo.stall_torque_n_m {
                    out.push(format!(
                        "joint {}: torque {torque:.2} N m over stall {:.2}",
                        j + 1,
                        fish.servo.stall_torque_n_m
                    ));
                }
            }
        }
        out
    }
}
