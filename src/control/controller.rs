//! The operator's side of the control loop: target parameters set from the keyboard (or a
//! profile), the parameters actually applied (ramped toward the targets so nothing jumps), and
//! the safety state. Pure: it takes commands and a time step and returns what the backend should
//! do this tick.

use crate::config::fish_file::{OperatorLimits, PresetParams};
use crate::config::profile::{GuidanceCue, Profile, Schedule};
use crate::model::SwimSettings;
pub use crate::model::settings::Param;
use crate::model::{Fish, GaitKind, GaitShape, HydroModel, ShapeParams};

pub use crate::model::settings::{
    AMPLITUDE_RAMP_BL_PER_S, ENVELOPE_RAMP_PER_S, FREQUENCY_RAMP_HZ_PER_S, STEERING_RAMP_RAD_PER_S,
    WAVELENGTH_RAMP_M_PER_S,
};

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Safety {
    /// Joints held at neutral; the wave does not move them.
    Disarmed,
    Armed,
    /// Latched by Space until the operator arms again.
    EStopped,
}

impl Safety {
    pub fn label(self) -> &'static str {
        match self {
            Safety::Disarmed => "DISARMED",
            Safety::Armed => "ARMED",
            Safety::EStopped => "E-STOP",
        }
    }
}

/// What the operator (or a profile) asks of the controller.
#[derive(Clone, Debug, PartialEq)]
pub enum OperatorCommand {
    /// Change a parameter's target by `delta` (operator units), clamped to its range.
    Adjust {
        param: Param,
        delta: f64,
    },
    /// Set a parameter's target (operator units), clamped to its range.
    Set {
        param: Param,
        value: f64,
    },
    /// The closed loop's change of a target (docs/navigation.md): as `Set`, but only its
    /// warnings go to the event log (the loop changes the steering every few ticks, and
    /// records what it steers to itself). Its steering reaches the fish unramped, up to the
    /// geofence's bias (beyond the operator's steering limit where the fence's is wider):
    /// the fence's escapes are turns at that bias from the tick it is commanded, and a ramp
    /// or a narrower bias would turn the fish wider and later than they plan. The joints stay
    /// within their calibration and the servos' rate as always.
    Guide {
        param: Param,
        value: f64,
    },
    SwitchGait,
    SetGait(GaitKind),
    SetHydro(HydroModel),
    Preset(PresetParams),
    Arm,
    Disarm,
    EStop,
    /// Play a (validated) profile from its start; the operator's parameter keys take over.
    Play {
        profile: Box<Profile>,
        speed: f64,
        looped: bool,
    },
    PauseResume,
    StopPlayback,
    /// Calibration: hold the servos at these raw pulses (None: back to the gait). The gait's
    /// amplitude ramps to zero meanwhile.
    Jog(Option<[f64; 2]>),
}

/// A profile being played.
#[derive(Clone, Debug, PartialEq)]
pub struct Playback {
    pub profile: Profile,
    /// Profile time (scaled by the speed).
    pub elapsed_s: f64,
    pub speed: f64,
    pub looped: bool,
    pub paused: bool,
    /// The targets when it started: what the profile has not set yet stays at these.
    base: SwimSettings,
    /// The profile's keyframes by parameter, built once for the ticks to look up.
    schedule: Schedule,
    /// Times round a looped profile.
    laps: u32,
    /// Who steers now, by the profile's cues.
    cue: Option<ProfileCue>,
}

/// The profile's word on who steers, and which keyframe said it on which lap: the interface
/// acts on a cue once, when a new one comes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ProfileCue {
    pub keyframe: usize,
    pub lap: u32,
    pub cue: GuidanceCue,
}

/// What the interface shows of a playback.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PlaybackStatus {
    pub name: String,
    pub elapsed_s: f64,
    pub duration_s: f64,
    pub paused: bool,
    pub looped: bool,
    /// Who steers, if the profile has said so yet.
    pub cue: Option<ProfileCue>,
}

/// Something worth telling the operator and writing in the recording's event log.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlEvent {
    pub warning: bool,
    pub text: String,
}

impl ControlEvent {
    fn info(text: impl Into<String>) -> Self {
        Self {
            warning: false,
            text: text.into(),
        }
    }
    fn warn(text: impl Into<String>) -> Self {
        Self {
            warning: true,
            text: text.into(),
        }
    }
}

/// What the backend does this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickCommand {
    /// The applied parameters, the amplitude already at zero unless armed.
    pub settings: SwimSettings,
    pub safety: Safety,
    pub hydro: HydroModel,
    /// Calibration: drive these raw pulses instead of the gait (only when armed).
    pub jog_pulses_us: Option<[f64; 2]>,
}

#[derive(Clone, Debug)]
pub struct Controller {
    fish: Fish,
    pub limits: OperatorLimits,
    target: SwimSettings,
    applied: SwimSettings,
    safety: Safety,
    hydro: HydroModel,
    /// A gait switch waits for the amplitude to ramp to zero, so the commands never jump.
    pending_gait: Option<GaitKind>,
    playback: Option<Playback>,
    jog_pulses_us: Option<[f64; 2]>,
    /// The wave the ramp last refused to step to; while the next step is still that one, the
    /// ramp stays held without checking the chord fit again every tick.
    refused_shape: Option<ShapeParams>,
    /// The steering target is the closed loop's: applied at once, not ramped.
    steering_guided: bool,
}

fn approach(current: f64, target: f64, max_step: f64) -> f64 {
    current + (target - current).clamp(-max_step, max_step)
}

impl Controller {
    pub fn new(fish: Fish, limits: OperatorLimits, start: SwimSettings, hydro: HydroModel) -> Self {
        let mut applied = start;
        applied.tail_amplitude_bl = 0.0;
        applied.steering_rad = 0.0;
        Self {
            fish,
            limits,
            target: start,
            applied,
            safety: Safety::Disarmed,
            hydro,
            pending_gait: None,
            playback: None,
            jog_pulses_us: None,
            refused_shape: None,
            steering_guided: false,
        }
    }

    pub fn playback(&self) -> Option<PlaybackStatus> {
        self.playback.as_ref().map(|p| PlaybackStatus {
            name: p.profile.name.clone(),
            elapsed_s: p.elapsed_s,
            duration_s: p.profile.duration_s(),
            paused: p.paused,
            looped: p.looped,
            cue: p.cue,
        })
    }

    /// An operator's parameter change ends a playback: the operator has the fish now.
    fn take_over(&mut self) -> Vec<ControlEvent> {
        match self.playback.take() {
            Some(p) => vec![ControlEvent::info(format!(
                "operator took over from profile '{}' at {:.2} s",
                p.profile.name, p.elapsed_s
            ))],
            None => vec![],
        }
    }

    pub fn fish(&self) -> &Fish {
        &self.fish
    }

    pub fn target(&self) -> &SwimSettings {
        &self.target
    }

    pub fn applied(&self) -> &SwimSettings {
        &self.applied
    }

    pub fn safety(&self) -> Safety {
        self.safety
    }

    pub fn hydro(&self) -> HydroModel {
        self.hydro
    }

    /// Whether `settings` give a gait the chord fit can follow.
    fn reachable(&self, settings: &SwimSettings) -> Result<(), String> {
        GaitShape::new(&self.fish, settings.shape())
            .map(|_| ())
            .map_err(|e| e.to_string())
    }

    fn set_target(&mut self, param: Param, value: f64) -> Vec<ControlEvent> {
        let (lo, hi) = param.range(&self.limits);
        let value = value.clamp(lo, hi);
        let old = param.get(&self.target);
        if !value.is_finite() || (value - old).abs() < 1e-12 {
            return vec![];
        }
        let mut next = self.target;
        param.set(&mut next, value);
        // Frequency and steering do not change the wave's shape: only the others can make it
        // unreachable, and only they pay for the check.
        let shape_changed = !matches!(param, Param::Frequency | Param::Steering);
        if shape_changed && let Err(e) = self.reachable(&next) {
            return vec![ControlEvent::warn(format!(
                "{} {value:.3} {} refused: {e}",
                param.name(),
                param.unit()
            ))];
        }
        self.target = next;
        vec![ControlEvent::info(format!(
            "{} {old:.3} -> {value:.3} {}",
            param.name(),
            param.unit()
        ))]
    }

    /// The closed loop's steering (deg): up to the wider of the operator's steering limit and
    /// the geofence's bias, applied without the ramp.
    fn guide_steering(&mut self, value_deg: f64) -> Vec<ControlEvent> {
        if !value_deg.is_finite() {
            return vec![];
        }
        let (lo, hi) = Param::Steering.range(&self.limits);
        let fence_deg = self.fish.steering.fence_bias_rad.to_degrees();
        let v = value_deg.clamp(lo.min(-fence_deg), hi.max(fence_deg));
        Param::Steering.set(&mut self.target, v);
        self.steering_guided = true;
        vec![]
    }

    pub fn apply(&mut self, command: OperatorCommand) -> Vec<ControlEvent> {
        // The loop's steering plays along with a profile that handed the steering to it; any
        // other change, the loop's own amplitude when the measurement is lost included, ends
        // the playback.
        let cued_steering = matches!(
            command,
            OperatorCommand::Guide {
                param: Param::Steering,
                ..
            }
        ) && self
            .playback
            .as_ref()
            .and_then(|p| p.cue)
            .is_some_and(|c| c.cue.loop_steers());
        let operator_change = !cued_steering
            && matches!(
                command,
                OperatorCommand::Adjust { .. }
                    | OperatorCommand::Set { .. }
                    | OperatorCommand::Guide { .. }
                    | OperatorCommand::SwitchGait
                    | OperatorCommand::SetGait(_)
                    | OperatorCommand::Preset(_)
            );
        // The operator's own commands (and arming, stopping, a profile) ramp the steering
        // again; the loop's other changes and the model's switches leave it as it is.
        let keeps_the_loop_s_steering = matches!(
            command,
            OperatorCommand::Guide { .. }
                | OperatorCommand::SetHydro(_)
                | OperatorCommand::PauseResume
                | OperatorCommand::SwitchGait
                | OperatorCommand::SetGait(_)
        );
        if !keeps_the_loop_s_steering {
            self.steering_guided = false;
        }
        let mut events = if operator_change {
            self.take_over()
        } else {
            vec![]
        };
        events.extend(self.apply_inner(command));
        events
    }

    fn apply_inner(&mut self, command: OperatorCommand) -> Vec<ControlEvent> {
        match command {
            OperatorCommand::Play {
                profile,
                speed,
                looped,
            } => self.start_playback(*profile, speed, looped),
            OperatorCommand::Jog(pulses) => self.jog(pulses),
            OperatorCommand::PauseResume => self.pause_resume(),
            OperatorCommand::StopPlayback => match self.playback.take() {
                Some(p) => vec![ControlEvent::info(format!(
                    "profile '{}' stopped at {:.2} s",
                    p.profile.name, p.elapsed_s
                ))],
                None => vec![],
            },
            OperatorCommand::Adjust { param, delta } => {
                let v = param.get(&self.target) + delta;
                self.set_target(param, v)
            }
            OperatorCommand::Set { param, value } => self.set_target(param, value),
            OperatorCommand::Guide {
                param: Param::Steering,
                value,
            } => self.guide_steering(value),
            OperatorCommand::Guide { param, value } => self
                .set_target(param, value)
                .into_iter()
                .filter(|e| e.warning)
                .collect(),
            OperatorCommand::SwitchGait => {
                let next = self.pending_gait.unwrap_or(self.target.gait).other();
                self.set_gait(next)
            }
            OperatorCommand::SetGait(gait) => self.set_gait(gait),
            OperatorCommand::SetHydro(h) => {
                if h == self.hydro {
                    return vec![];
                }
                self.hydro = h;
                vec![ControlEvent::info(format!("hydro model -> {}", h.name()))]
            }
            OperatorCommand::Preset(p) => self.apply_preset(&p),
            OperatorCommand::Arm => {
                if self.safety == Safety::Armed {
                    return vec![];
                }
                self.safety = Safety::Armed;
                vec![ControlEvent::info("armed")]
            }
            OperatorCommand::Disarm => {
                if self.safety != Safety::Armed {
                    return vec![];
                }
                self.safety = Safety::Disarmed;
                vec![ControlEvent::info("disarmed: joints ramp to neutral")]
            }
            OperatorCommand::EStop => self.estop(),
        }
    }

    fn start_playback(&mut self, profile: Profile, speed: f64, looped: bool) -> Vec<ControlEvent> {
        let text = format!(
            "profile '{}' started ({:.1} s{}{})",
            profile.name,
            profile.duration_s(),
            if speed != 1.0 {
                format!(", speed x{speed}")
            } else {
                String::new()
            },
            if looped { ", looping" } else { "" }
        );
        self.playback = Some(Playback {
            schedule: Schedule::new(&profile),
            profile,
            elapsed_s: 0.0,
            speed,
            looped,
            paused: false,
            base: self.target,
            laps: 0,
            cue: None,
        });
        vec![ControlEvent::info(text)]
    }

    fn jog(&mut self, pulses: Option<[f64; 2]>) -> Vec<ControlEvent> {
        let was = self.jog_pulses_us.is_some();
        self.jog_pulses_us = pulses;
        match (was, pulses.is_some()) {
            (false, true) => vec![ControlEvent::info(
                "calibration: servos follow the jog keys",
            )],
            (true, false) => vec![ControlEvent::info("calibration ended: back to the gait")],
            _ => vec![],
        }
    }

    fn pause_resume(&mut self) -> Vec<ControlEvent> {
        let Some(p) = &mut self.playback else {
            return vec![];
        };
        p.paused = !p.paused;
        let what = if p.paused { "paused" } else { "resumed" };
        vec![ControlEvent::info(format!(
            "profile '{}' {what} at {:.2} s",
            p.profile.name, p.elapsed_s
        ))]
    }

    /// A gait switch waits for the amplitude to ramp through zero (see [`Self::tick`]).
    fn set_gait(&mut self, gait: GaitKind) -> Vec<ControlEvent> {
        if gait == self.target.gait && self.pending_gait.is_none() {
            return vec![];
        }
        self.target.gait = gait;
        self.pending_gait = (gait != self.applied.gait).then_some(gait);
        vec![ControlEvent::info(format!(
            "gait -> {gait} (amplitude ramps through zero)"
        ))]
    }

    /// A preset's four parameters as targets, held to the parameter table's ranges as every
    /// target is, then its gait.
    fn apply_preset(&mut self, p: &PresetParams) -> Vec<ControlEvent> {
        let mut next = self.target;
        let preset = SwimSettings::from_gait(p.gait, p.kind);
        for param in [
            Param::Frequency,
            Param::Amplitude,
            Param::Wavelength,
            Param::EnvelopeRatio,
        ] {
            let (lo, hi) = param.range(&self.limits);
            param.set(&mut next, param.get(&preset).clamp(lo, hi));
        }
        if let Err(e) = self.reachable(&next) {
            return vec![ControlEvent::warn(format!(
                "preset '{}' refused: {e}",
                p.name
            ))];
        }
        self.target = next;
        let mut events = vec![ControlEvent::info(format!("preset '{}'", p.name))];
        events.extend(self.set_gait(p.kind));
        events
    }

    /// Space: the amplitude to zero at once (not ramped), joints to neutral, latched.
    fn estop(&mut self) -> Vec<ControlEvent> {
        self.safety = Safety::EStopped;
        self.jog_pulses_us = None;
        self.applied.tail_amplitude_bl = 0.0;
        self.applied.steering_rad = 0.0;
        vec![ControlEvent::warn(
            "E-STOP: amplitude to zero, joints to neutral, disarmed",
        )]
    }

    /// The profile's targets for this tick, and its end.
    fn play(&mut self, dt_s: f64) -> Vec<ControlEvent> {
        let Some(p) = &mut self.playback else {
            return vec![];
        };
        let mut next = p.schedule.at(p.elapsed_s, &p.base);
        p.cue = p
            .schedule
            .cue_at(p.elapsed_s)
            .map(|(keyframe, cue)| ProfileCue {
                keyframe,
                lap: p.laps,
                cue,
            });
        let limits = self.limits;
        for param in Param::ALL {
            let (lo, hi) = param.range(&limits);
            let v = param.get(&next).clamp(lo, hi);
            param.set(&mut next, v);
        }
        if p.cue.is_some_and(|c| c.cue.loop_steers()) {
            // The loop steers: the profile's own steering stands aside.
            next.steering_rad = self.target.steering_rad;
        } else {
            self.steering_guided = false;
        }
        let gait = next.gait;
        let mut events = vec![];
        if !p.paused {
            p.elapsed_s += dt_s * p.speed;
        }
        let duration = p.profile.duration_s();
        if p.elapsed_s > duration {
            if p.looped && duration > 0.0 {
                p.elapsed_s -= duration;
                p.laps += 1;
            } else {
                events.push(ControlEvent::info(format!(
                    "profile '{}' finished",
                    p.profile.name
                )));
                self.playback = None;
            }
        }
        next.gait = self.target.gait;
        self.target = next;
        events.extend(self.set_gait(gait));
        events
    }

    /// The ramps move each parameter at its own rate, so between two waves the chord fit can
    /// follow they may pass through one it cannot (amplitude still rising while the wavelength
    /// has already shortened). The applied wave never goes there: the step that would is held
    /// (keeping at most a lower amplitude), and the operator is told once. The applied wave
    /// starts reachable (no amplitude), so it stays reachable.
    fn keep_shape_reachable(&mut self, before: &SwimSettings) -> Vec<ControlEvent> {
        if self.applied.shape() == before.shape() {
            return vec![];
        }
        if self.refused_shape == Some(self.applied.shape()) {
            self.hold_shape_at(before);
            return vec![];
        }
        if self.reachable(&self.applied).is_ok() {
            self.refused_shape = None;
            return vec![];
        }
        let wanted = self.applied;
        let mut held = wanted;
        held.wavelength_m = before.wavelength_m;
        held.envelope_ratio = before.envelope_ratio;
        held.tail_amplitude_bl = wanted.tail_amplitude_bl.min(before.tail_amplitude_bl);
        if held.shape() != before.shape() && self.reachable(&held).is_err() {
            held.tail_amplitude_bl = before.tail_amplitude_bl;
        }
        self.applied = held;
        if self.refused_shape.replace(wanted.shape()).is_some() {
            return vec![];
        }
        vec![ControlEvent::warn(format!(
            "ramp held at tail amplitude {:.3} BL, wavelength {:.3} m: the next step (amplitude \
             {:.3} BL, wavelength {:.3} m) is a wave the chord fit cannot follow; change the \
             target to go on",
            held.tail_amplitude_bl,
            held.wavelength_m,
            wanted.tail_amplitude_bl,
            wanted.wavelength_m
        ))]
    }

    /// Keeps the applied wave's shape where it was (`before`, reachable).
    fn hold_shape_at(&mut self, before: &SwimSettings) {
        self.applied.tail_amplitude_bl = before.tail_amplitude_bl;
        self.applied.wavelength_m = before.wavelength_m;
        self.applied.envelope_ratio = before.envelope_ratio;
    }

    /// Advances the playback and the ramps by `dt_s` and returns this tick's command.
    pub fn tick(&mut self, dt_s: f64) -> (TickCommand, Vec<ControlEvent>) {
        let mut events = self.play(dt_s);
        let armed = self.safety == Safety::Armed;
        let mut goal = self.target;
        if !armed || self.pending_gait.is_some() || self.jog_pulses_us.is_some() {
            goal.tail_amplitude_bl = 0.0;
        }
        if !armed {
            goal.steering_rad = 0.0;
        }
        let before = self.applied;
        for p in Param::ALL {
            let step = if p == Param::Steering && self.steering_guided && armed {
                f64::INFINITY
            } else {
                p.ramp_rate_per_s() * dt_s
            };
            let v = approach(p.get(&self.applied), p.get(&goal), step);
            p.set(&mut self.applied, v);
        }
        events.extend(self.keep_shape_reachable(&before));
        let a = &mut self.applied;
        if let Some(g) = self.pending_gait
            && a.tail_amplitude_bl == 0.0
        {
            a.gait = g;
            self.pending_gait = None;
            events.push(ControlEvent::info(format!("gait switched to {g}")));
        }
        (
            TickCommand {
                settings: self.applied,
                safety: self.safety,
                hydro: self.hydro,
                jog_pulses_us: self.jog_pulses_us.filter(|_| armed),
            },
            events,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::FishFile;

    fn controller() -> Controller {
        let file = FishFile::prototype();
        let start = SwimSettings::defaults(&file.fish);
        Controller::new(file.fish.clone(), file.limits, start, HydroModel::Lighthill)
    }

    fn run(c: &mut Controller, seconds: f64) -> TickCommand {
        let mut last = c.tick(0.02).0;
        for _ in 0..(seconds / 0.02) as usize {
            last = c.tick(0.02).0;
        }
        last
    }

    #[test]
    fn the_ramps_never_pass_through_a_wave_the_chord_fit_cannot_follow() {
        // Both ends are reachable; on the way the wavelength shortens faster than the amplitude
        // rises, and near the end the amplitude crosses a wave the fit refuses.
        let mut c = controller();
        c.apply(OperatorCommand::Arm);
        c.apply(OperatorCommand::Set {
            param: Param::Wavelength,
            value: 0.4314835677414529,
        });
        c.apply(OperatorCommand::Set {
            param: Param::Amplitude,
            value: 0.24579141628462406,
        });
        let mut warnings = 0;
        for _ in 0..500 {
            let (t, events) = c.tick(0.02);
            warnings += events
                .iter()
                .filter(|e| e.text.starts_with("ramp held"))
                .count();
            assert!(
                c.reachable(&t.settings).is_ok(),
                "applied an unreachable wave: {:?}",
                t.settings
            );
        }
        assert_eq!(warnings, 1, "the hold is told once");
    }

    #[test]
    fn starts_disarmed_with_the_joints_at_rest() {
        let mut c = controller();
        assert_eq!(c.safety(), Safety::Disarmed);
        let t = run(&mut c, 5.0);
        assert_eq!(t.settings.tail_amplitude_bl, 0.0);
    }

    #[test]
    fn arming_ramps_the_amplitude_up_without_a_jump() {
        let mut c = controller();
        c.apply(OperatorCommand::Arm);
        let mut previous = 0.0;
        for _ in 0..100 {
            let a = c.tick(0.02).0.settings.tail_amplitude_bl;
            assert!(a - previous <= AMPLITUDE_RAMP_BL_PER_S * 0.02 + 1e-12);
            previous = a;
        }
        assert_eq!(previous, 0.1);
    }

    #[test]
    fn targets_are_clamped_to_the_limits() {
        let mut c = controller();
        c.apply(OperatorCommand::Adjust {
            param: Param::Frequency,
            delta: 100.0,
        });
        assert_eq!(c.target().frequency_hz, c.limits.max_frequency_hz);
        c.apply(OperatorCommand::Set {
            param: Param::Steering,
            value: -90.0,
        });
        assert_eq!(c.target().steering_rad, -c.limits.max_steering_rad);
    }

    #[test]
    fn estop_zeroes_the_amplitude_at_once_and_latches() {
        let mut c = controller();
        c.apply(OperatorCommand::Arm);
        run(&mut c, 3.0);
        c.apply(OperatorCommand::EStop);
        let t = c.tick(0.02).0;
        assert_eq!(t.settings.tail_amplitude_bl, 0.0);
        assert_eq!(t.safety, Safety::EStopped);
        // Disarm does not clear the latch; only arming does.
        c.apply(OperatorCommand::Disarm);
        assert_eq!(c.safety(), Safety::EStopped);
        assert_eq!(run(&mut c, 2.0).settings.tail_amplitude_bl, 0.0);
        c.apply(OperatorCommand::Arm);
        assert!(run(&mut c, 0.5).settings.tail_amplitude_bl > 0.0);
    }

    #[test]
    fn a_gait_switch_goes_through_zero_amplitude() {
        let mut c = controller();
        c.apply(OperatorCommand::Arm);
        run(&mut c, 2.0);
        c.apply(OperatorCommand::SwitchGait);
        let mut saw_zero = false;
        for _ in 0..200 {
            let t = c.tick(0.02).0.settings;
            saw_zero |= t.tail_amplitude_bl == 0.0;
            assert!(
                t.gait == GaitKind::Lighthill || saw_zero,
                "switched before the amplitude reached zero"
            );
        }
        assert_eq!(c.applied().gait, GaitKind::Sinusoid);
        assert_eq!(c.applied().tail_amplitude_bl, 0.1);
    }

    #[test]
    fn an_unreachable_target_is_refused_and_the_old_one_kept() {
        let mut c = controller();
        c.apply(OperatorCommand::Set {
            param: Param::Wavelength,
            value: 0.3,
        });
        let events = c.apply(OperatorCommand::Set {
            param: Param::Amplitude,
            value: 0.25,
        });
        assert!(events[0].warning, "{events:?}");
        assert_eq!(c.target().tail_amplitude_bl, 0.1);
    }

    /// A profile that hands the steering to the loop: its steering stands aside while the
    /// loop's steers, each keyframe's cue is told once per lap, the loop's steering does not
    /// end the playback, and its amplitude (a loss) does.
    #[test]
    fn a_profile_s_cues_hand_the_steering_to_the_loop_and_back() {
        let f = FishFile::prototype();
        let text = "name = \"cued\"\nloop = true\n[route]\nwaypoints_m = [[1, 1], [2, 1]]\n\
                    [[keyframe]]\ntime_s = 0\nsteering_deg = 5\n\
                    [[keyframe]]\ntime_s = 1\nheading_deg = 90\n\
                    [[keyframe]]\ntime_s = 2\nguidance = \"manual\"\nsteering_deg = -5\n\
                    [[keyframe]]\ntime_s = 3\n";
        let profile =
            Profile::parse(std::path::Path::new("cued.toml"), text, &f.fish, &f.limits).unwrap();
        let mut c = controller();
        c.apply(OperatorCommand::Arm);
        c.apply(OperatorCommand::Play {
            profile: Box::new(profile),
            speed: 1.0,
            looped: true,
        });
        run(&mut c, 0.5);
        // No cue before the first keyframe that says who steers: the profile steers.
        assert_eq!(c.playback().unwrap().cue, None);
        assert!((c.target().steering_rad.to_degrees() - 5.0).abs() < 1e-9);
        run(&mut c, 1.0);
        let cue = c.playback().unwrap().cue.unwrap();
        assert_eq!(cue.keyframe, 1);
        assert_eq!(cue.cue, GuidanceCue::Hold(Some(90.0)));
        // The loop steers: its steering stays, and the profile plays on.
        c.apply(OperatorCommand::Guide {
            param: Param::Steering,
            value: 12.0,
        });
        run(&mut c, 0.2);
        assert!(
            c.playback().is_some(),
            "the loop's steering ended the playback"
        );
        assert!((c.target().steering_rad.to_degrees() - 12.0).abs() < 1e-9);
        // The profile takes the steering back at its next keyframe.
        run(&mut c, 0.5);
        assert_eq!(c.playback().unwrap().cue.unwrap().cue, GuidanceCue::Manual);
        assert!((c.target().steering_rad.to_degrees() + 5.0).abs() < 1e-9);
        // Round the loop: the same keyframes, told again as a new lap.
        run(&mut c, 2.3);
        let cue = c.playback().unwrap().cue.unwrap();
        assert_eq!((cue.keyframe, cue.lap), (1, 1));
        // The loop's amplitude (the measurement lost) is the end of the playback.
        let events = c.apply(OperatorCommand::Guide {
            param: Param::Amplitude,
            value: 0.05,
        });
        assert!(c.playback().is_none(), "{events:?}");
    }

    /// The loop's steering reaches the fish at once and as far as the fence's bias: the
    /// fence's escapes are planned as turns at that bias from the tick they are commanded.
    /// The operator's steering is ramped and limited as ever.
    #[test]
    fn the_loop_s_steering_is_unramped_up_to_the_fence_s_bias() {
        let mut c = controller();
        c.apply(OperatorCommand::Arm);
        run(&mut c, 0.1);
        c.apply(OperatorCommand::Guide {
            param: Param::Steering,
            value: 35.0,
        });
        let applied = c.tick(0.02).0.settings.steering_rad.to_degrees();
        assert!((applied - 35.0).abs() < 1e-9, "{applied}");
        c.apply(OperatorCommand::Guide {
            param: Param::Steering,
            value: -80.0,
        });
        let applied = c.tick(0.02).0.settings.steering_rad.to_degrees();
        assert!((applied + 35.0).abs() < 1e-9, "{applied}");
        // The operator's key: the operator's limit (20 degrees) and ramp (0.5 rad/s) again.
        c.apply(OperatorCommand::Set {
            param: Param::Steering,
            value: 20.0,
        });
        let applied = c.tick(0.02).0.settings.steering_rad.to_degrees();
        let step = 0.5f64.to_degrees() * 0.02;
        assert!((applied - (-35.0 + step)).abs() < 1e-9, "{applied}");
        c.apply(OperatorCommand::Set {
            param: Param::Steering,
            value: 35.0,
        });
        assert!((c.target().steering_rad.to_degrees() - 20.0).abs() < 1e-9);
    }
}
