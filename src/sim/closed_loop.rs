//! The loop closed through the synthetic camera, headless (docs/navigation.md): the simulated
//! fish, measured by [`PoseCamera`] (its rate, noise, latency and lost frames), steered by
//! [`Guidance`] from those poses alone, with the tank's geofence. The same guidance runs at
//! the tank from the real camera; here it is tested faster than real time.

use super::manoeuvre::ManoeuvreTable;
use super::pose_camera::{PoseCamera, PoseCameraSpec};
use super::simulation::Simulation;
use crate::control::geofence::Geofence;
use crate::control::guidance::{Guidance, GuidanceGains, Mode};
use crate::model::gait::GaitError;
use crate::model::{
    Fish, FishModel, HydroModel, PrescribedCommand, ServoModel, StepInputs, SwimSettings, Vec2,
};

/// The control tick (s): the live loop's 50 Hz.
pub const CONTROL_TICK_S: f64 = 0.02;

/// What the loop is asked to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Task {
    /// Hold this heading (rad), or the measured one at the start where `None`.
    HoldHeading(Option<f64>),
    /// Swim these waypoints (tank metres) in order.
    Route(Vec<[f64; 2]>),
}

#[derive(Clone, Debug)]
pub struct ClosedLoopSpec {
    pub fish: Fish,
    pub settings: SwimSettings,
    pub hydro: HydroModel,
    pub servo: ServoModel,
    pub duration_s: f64,
    /// Where the head starts, and its heading (the fish at rest).
    pub start_head_m: Vec2,
    pub start_heading_rad: f64,
    pub camera: PoseCameraSpec,
    pub fence: Option<Geofence>,
    pub task: Task,
    /// When the loop takes over (s): the fish swims straight until then, measured.
    pub engage_s: f64,
    /// When the operator asks the loop back after a loss, if ever (s).
    pub resume_at_s: Option<f64>,
}

impl ClosedLoopSpec {
    /// The guidance's gains for this fish: the fish file's navigation gains, the loss time.
    pub fn gains(&self) -> GuidanceGains {
        GuidanceGains {
            heading_gain: self.fish.steering.heading_gain,
            max_bias_rad: self.fish.steering.max_bias_rad,
            fence_bias_rad: self.fish.steering.fence_bias_rad,
            arrival_radius_m: 0.5 * self.fish.body_length_m(),
            lost_after_s: GuidanceGains::DEFAULT_LOST_AFTER_S,
            ramp_down_s: GuidanceGains::DEFAULT_RAMP_DOWN_S,
        }
    }
}

/// One control tick of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopSample {
    pub time_s: f64,
    /// The true head, heading and nose.
    pub head_m: Vec2,
    pub heading_rad: f64,
    pub nose_m: Vec2,
    /// The heading the loop steers to, and the heading filtered from the measurement.
    pub set_heading_rad: Option<f64>,
    pub measured_heading_rad: Option<f64>,
    pub bias_command_rad: f64,
    pub amplitude_scale: f64,
    pub mode: String,
    pub speed_m_s: f64,
}

/// A whole run.
#[derive(Clone, Debug, Default)]
pub struct LoopOutcome {
    pub samples: Vec<LoopSample>,
    /// `(time (s), what happened)`: mode changes and the fence's actions.
    pub events: Vec<(f64, String)>,
    /// When the fence stopped the tail, if it did.
    pub fence_stop_s: Option<f64>,
    /// When the route's last waypoint was reached, if it was.
    pub arrived_s: Option<f64>,
    /// When a waypoint was given up, if one was.
    pub gave_up_s: Option<f64>,
    pub final_mode: String,
}

/// Runs `spec`.
pub fn run(spec: &ClosedLoopSpec) -> Result<LoopOutcome, GaitError> {
    let fish = &spec.fish;
    let gains = spec.gains();
    let table = ManoeuvreTable::swim(
        fish,
        &spec.settings,
        spec.hydro,
        spec.servo,
        gains.fence_bias_rad,
    )?;
    let tick_s = CONTROL_TICK_S;
    let batch = super::run::batch_dt_s(fish, &spec.settings);
    let dt = tick_s / (tick_s / batch).ceil().max(1.0);
    let model = FishModel::new(fish.clone(), spec.hydro, spec.servo);
    let mut sim = Simulation::new(model, spec.settings.shape(), dt)?;
    sim.place(spec.start_head_m, spec.start_heading_rad);
    let mut camera = PoseCamera::new(spec.camera);
    let nose_ahead_m = 0.5 * fish.links[0].length_m;
    let mut guidance = Guidance::new(gains, spec.fence, nose_ahead_m);
    let beat_s = 1.0 / spec.settings.frequency_hz.max(0.1);
    let mut out = LoopOutcome::default();
    let mut engaged = false;
    let mut resumed = false;
    let mut bias = spec.settings.steering_rad;
    let mut scale = 1.0;
    let mut stopped = false;
    let mut last_mode = guidance.mode().label();
    let mut last_kind = std::mem::discriminant(guidance.mode());
    let steps_per_tick = (tick_s / dt).round().max(1.0) as usize;
    while sim.time_s() < spec.duration_s {
        let t = sim.time_s();
        // The newest pose the camera delivered over the tick's steps.
        let mut fix = None;
        let mut amplitude = spec.settings.tail_amplitude_bl * scale;
        if !stopped && amplitude < 1e-3 {
            amplitude = 0.0;
        }
        if amplitude > 0.0 {
            let mut shape = spec.settings.shape();
            shape.tail_amplitude_bl = amplitude;
            sim.set_shape(shape)?;
        }
        let inputs = if stopped || amplitude == 0.0 {
            StepInputs {
                prescribed: Some(PrescribedCommand::held([0.0; 2])),
                ..StepInputs::gait(spec.settings.frequency_hz, 0.0)
            }
        } else {
            StepInputs::gait(spec.settings.frequency_hz, bias)
        };
        for _ in 0..steps_per_tick {
            let s = sim.step(&inputs);
            if let Some(f) = camera.observe(s.time_s, sim.state().head_m, sim.state().heading_rad) {
                fix = Some(f);
            }
        }
        let state = *sim.state();
        if !engaged && t >= spec.engage_s {
            engaged = true;
            match &spec.task {
                Task::HoldHeading(h) => {
                    if !guidance.hold_heading(*h) {
                        out.events
                            .push((t, "no pose yet: the heading hold waits".into()));
                        engaged = false;
                    }
                }
                Task::Route(w) => guidance.follow(w.clone()),
            }
        }
        if let Some(at) = spec.resume_at_s
            && !resumed
            && t >= at
            && matches!(guidance.mode(), Mode::Lost { .. })
            && guidance.resume(t)
        {
            resumed = true;
            out.events.push((t, "the operator resumed the loop".into()));
        }
        let speed = guidance.speed_m_s();
        let g = guidance.update(t, state.phase_rad, fix, beat_s, &table.escapes, bias);
        for e in g.events {
            out.events.push((t, e.text));
        }
        if g.estop && !stopped {
            stopped = true;
            out.fence_stop_s = Some(t);
        }
        if let Some(b) = g.bias_command_rad {
            bias = b;
        } else if matches!(guidance.mode(), Mode::Manual) || guidance.mode().route_ended() {
            bias = spec.settings.steering_rad;
        }
        scale = g.amplitude_scale;
        let label = guidance.mode().label();
        // A change of mode (not of the held heading within one).
        if std::mem::discriminant(guidance.mode()) != last_kind {
            last_kind = std::mem::discriminant(guidance.mode());
            out.events
                .push((t, format!("mode: {last_mode} -> {label}")));
            match guidance.mode() {
                Mode::Arrived => out.arrived_s = Some(t),
                Mode::GaveUp { .. } => out.gave_up_s = Some(t),
                _ => {}
            }
            last_mode = label.clone();
        }
        let dir = Vec2::new(state.heading_rad.cos(), state.heading_rad.sin());
        out.samples.push(LoopSample {
            time_s: sim.time_s(),
            head_m: state.head_m,
            heading_rad: state.heading_rad,
            nose_m: state.head_m + dir * nose_ahead_m,
            set_heading_rad: g.set_heading_rad,
            measured_heading_rad: guidance.heading_rad(),
            bias_command_rad: bias,
            amplitude_scale: scale,
            mode: label,
            speed_m_s: speed,
        });
    }
    out.final_mode = guidance.mode().label();
    Ok(out)
}
