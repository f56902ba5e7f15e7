//! A whole run of the simulated fish from rest, faster than real time: straight for a duration
//! (lengthened until the report window exists) or toward a goal, and the report of docs/model.md
//! section 6 with both gaits compared.

use super::report::SwimReport;
use super::simulation::{Simulation, StepSample};
use super::window::{WindowSample, WindowTracker};
use crate::control::fence_keeper::{FenceKeeper, FishSeen};
use crate::control::geofence::{EscapeTable, FenceAction, Geofence};
use crate::control::navigation::{NavigationGains, Navigator};
pub use crate::model::SwimSettings;
use crate::model::gait::GaitError;
use crate::model::{
    Fish, FishModel, GaitKind, HydroModel, PrescribedCommand, ServoModel, StepInputs, Vec2,
};
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The performance index compares displacements after this long.
pub const COMPARISON_S: f64 = 30.0;
/// A run that has not produced its window by this time stops without one.
pub const MAX_RUN_S: f64 = 4000.0;

/// Steps per tail-beat period at most, in runs faster than real time: RK4's error in the
/// speed grows as `(f dt)^4`, and 64 steps a period keep it under 1e-4 at 5 Hz.
pub const BATCH_STEPS_PER_PERIOD: f64 = 64.0;
/// The batch step is at most this fraction of the fish's fastest time constant (the servo's
/// lag, the steering's, a link's sideways drag time scale): RK4 is stable to 2.8 times it, and
/// at a half it follows the lag's decay to 4e-4 of the (small) tracking error a step.
pub const BATCH_STEP_PER_TIME_CONSTANT: f64 = 0.5;

/// The step for a run faster than real time (the studies, the optimiser): as large as the
/// accuracy allows, which is several times the live simulator's 1 ms. `U` is within 1e-4 of a
/// run at dt = 0.1 ms at the defaults and at the studies' corners (tests/sim_accuracy.rs).
pub fn batch_dt_s(fish: &Fish, settings: &SwimSettings) -> f64 {
    let tail_speed_m_s = std::f64::consts::TAU
        * settings.frequency_hz
        * settings.tail_amplitude_bl
        * fish.body_length_m();
    let (_, drag_s) = crate::model::time_scales::drag_time_scale_s(fish, tail_speed_m_s);
    let fastest_s = fish
        .servo
        .time_constant_s
        .min(fish.steering.time_constant_s)
        .min(crate::model::time_scales::motor_time_scale_s(fish))
        .min(drag_s);
    let per_period_s = 1.0 / (settings.frequency_hz.max(1e-3) * BATCH_STEPS_PER_PERIOD);
    per_period_s.min(fastest_s * BATCH_STEP_PER_TIME_CONSTANT)
}

/// The batch step made to divide a control tick of `tick_s` evenly (at most [`batch_dt_s`]), so
/// that a run recorded every tick has a sample at each: for headless runs and playback.
pub fn batch_dt_within_tick_s(fish: &Fish, settings: &SwimSettings, tick_s: f64) -> f64 {
    let batch = batch_dt_s(fish, settings);
    tick_s / (tick_s / batch).ceil().max(1.0)
}

/// Everything that defines a run.
#[derive(Clone, Debug)]
pub struct RunSpec {
    pub fish: Fish,
    pub settings: SwimSettings,
    pub hydro: HydroModel,
    pub servo: ServoModel,
    pub dt_s: f64,
    /// Run at least this long (lengthened until the report window exists).
    pub duration_s: f64,
    /// Navigate toward this point instead of swimming straight: the run ends on arrival or when
    /// navigation gives up.
    pub goal_m: Option<Vec2>,
    /// Navigate in a tank: the goal is in its metres, the fish starts where it says, and the
    /// fence keeps it off the walls.
    pub in_tank: Option<InTank>,
    /// Set from outside (Ctrl-C) to end the run early; what was run is still reported.
    pub cancel: Option<Arc<AtomicBool>>,
}

impl RunSpec {
    pub fn new(fish: Fish) -> Self {
        Self {
            settings: SwimSettings::defaults(&fish),
            fish,
            hydro: HydroModel::Lighthill,
            servo: ServoModel::default(),
            dt_s: 1e-3,
            duration_s: 40.0,
            goal_m: None,
            in_tank: None,
            cancel: None,
        }
    }

    /// The same run at the batch step ([`batch_dt_s`]).
    pub fn at_batch_step(mut self) -> Self {
        self.dt_s = batch_dt_s(&self.fish, &self.settings);
        self
    }

    pub fn with_gait(&self, gait: GaitKind) -> Self {
        let mut s = self.clone();
        s.settings.gait = gait;
        s
    }

    pub fn navigation_gains(&self) -> NavigationGains {
        NavigationGains {
            heading_gain: self.fish.steering.heading_gain,
            max_bias_rad: self.fish.steering.max_bias_rad,
            arrival_radius_m: 0.5 * self.fish.body_length_m(),
            give_up_after_s: crate::control::approach::GIVE_UP_AFTER_S,
        }
    }
}

/// A navigation run's tank: where the fish's world origin (its head at rest) is on the floor
/// and which way it heads there, and the fence inside its walls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InTank {
    pub start_m: Vec2,
    /// Counter-clockwise from the floor's `+X` (rad): the simulator's world is the floor's,
    /// shifted by `start_m`, not turned.
    pub start_heading_rad: f64,
    pub fence: Geofence,
}

/// What the fence did in a navigation run in a tank.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FenceReport {
    /// The floor less the margin: `[x_min, x_max, y_min, y_max]` (m).
    pub inner_m: [f64; 4],
    /// `(time (s), what the fence did)`.
    pub events: Vec<(f64, String)>,
    /// When it stopped the tail, if it did: no turn kept the nose off the wall.
    pub stopped_s: Option<f64>,
    /// The least distance from the nose to a wall over the run (m).
    pub closest_to_wall_m: f64,
}

/// How a navigation run ended.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct NavigationReport {
    pub goal_m: [f64; 2],
    pub arrived: bool,
    /// Time to come within the arrival radius.
    pub time_to_arrive_s: Option<f64>,
    pub final_distance_m: f64,
    /// Length of the path of the centre of mass.
    pub path_length_m: f64,
    /// Straight-line distance from the start to the end of that path.
    pub net_displacement_m: f64,
    /// In a tank: the fence's doings.
    pub fence: Option<FenceReport>,
}

/// What one run produced.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RunOutcome {
    pub duration_run_s: f64,
    /// `None` when the run ended before its window (a navigation run that arrived early).
    pub swim: Option<SwimReport>,
    /// `|C(30 s) - C(0)|`, if the run lasted that long.
    pub displacement_30s_m: Option<f64>,
    pub navigation: Option<NavigationReport>,
}

/// Why a run produced no report.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Gait(#[from] GaitError),
    /// The state stopped being finite: constants whose dynamics the step cannot follow. Refused
    /// rather than reported, so no report ever shows NaN or infinity.
    #[error(
        "the simulation diverged at t = {time_s:.3} s (the fish's state became infinite or NaN): \
         its constants give dynamics that a step of {dt_s} s cannot follow; check the fish file, \
         or try a smaller --dt"
    )]
    Diverged { time_s: f64, dt_s: f64 },
}

/// Runs one simulation from rest, handing every step's sample to `observer`.
pub fn run(spec: &RunSpec, observer: &mut dyn FnMut(&StepSample)) -> Result<RunOutcome, RunError> {
    let model = FishModel::new(spec.fish.clone(), spec.hydro, spec.servo);
    let mut sim = Simulation::new(model, spec.settings.shape(), spec.dt_s)?;
    if let Some(t) = &spec.in_tank {
        sim.place(Vec2::zeros(), t.start_heading_rad);
    }
    let mut tracker = WindowTracker::default();
    // In a tank the simulator's world is the floor less the start: the goal is moved into it,
    // and the fence judges the fish moved back onto the floor.
    let start_m = spec.in_tank.map_or(Vec2::zeros(), |t| t.start_m);
    let mut navigator = spec
        .goal_m
        .map(|g| Navigator::new(g - start_m, spec.navigation_gains()));
    let mut keeping = match (&spec.in_tank, &spec.goal_m) {
        (Some(t), Some(_)) => Some(HeadlessFence::new(spec, t.fence)?),
        _ => None,
    };
    let ticks_every = (crate::sim::closed_loop::CONTROL_TICK_S / spec.dt_s)
        .round()
        .max(1.0) as u64;
    let mut inputs = StepInputs::gait(spec.settings.frequency_hz, spec.settings.steering_rad);
    let mut previous: Option<StepSample> = None;
    let mut start_centre = None;
    let mut displacement_30s = None;
    let mut path_length = 0.0;
    let mut navigation = None;
    loop {
        let state = *sim.state();
        let mut finished = false;
        if let Some(nav) = navigator.as_mut() {
            let centre = previous.map(|p| p.centre_of_mass_m).unwrap_or_default();
            let c = nav.update(sim.time_s(), state.phase_rad, state.heading_rad, centre);
            inputs.bias_command_rad = c.bias_command_rad;
            let mut fence_stopped = false;
            if let Some(k) = keeping.as_mut() {
                if sim.steps().is_multiple_of(ticks_every) {
                    let seen = k.seen(&state, previous.as_ref(), start_m, &spec.fish);
                    let in_effect = previous.map_or(0.0, |p| p.bias_command_rad);
                    k.tick(sim.time_s(), &seen, c.bias_command_rad, in_effect);
                }
                k.watch(&k.seen(&state, previous.as_ref(), start_m, &spec.fish));
                if let Some(b) = k.bias_rad {
                    inputs.bias_command_rad = b;
                }
                if k.report.stopped_s.is_some() {
                    // The tail stopped: the fish glides on, the joints held straight, until it
                    // is still.
                    inputs = StepInputs {
                        prescribed: Some(PrescribedCommand::held([0.0; 2])),
                        ..StepInputs::gait(spec.settings.frequency_hz, 0.0)
                    };
                    let speed = previous.map_or(0.0, |p| p.head_velocity_m_s.norm());
                    fence_stopped = speed < STILL_M_S;
                }
            }
            if c.arrived || c.gave_up || fence_stopped {
                finished = true;
                navigation = Some(NavigationReport {
                    goal_m: [nav.goal_m.x + start_m.x, nav.goal_m.y + start_m.y],
                    arrived: c.arrived && !fence_stopped,
                    time_to_arrive_s: (c.arrived && !fence_stopped).then(|| sim.time_s()),
                    final_distance_m: c.distance_m,
                    path_length_m: path_length,
                    net_displacement_m: (centre - start_centre.unwrap_or(centre)).norm(),
                    fence: keeping.as_ref().map(|k| k.report.clone()),
                });
            }
        } else {
            finished = sim.time_s() >= spec.duration_s - 0.5 * spec.dt_s && tracker.ready();
        }
        finished |= sim.time_s() >= MAX_RUN_S;
        if sim.steps() % 1024 == 0
            && let Some(c) = &spec.cancel
        {
            finished |= c.load(Ordering::Relaxed);
        }
        let sample = if finished {
            sim.observe(&inputs)
        } else {
            sim.step(&inputs)
        };
        if !(sample.centre_of_mass_m.iter().all(|x| x.is_finite())
            && sample.heading_rad.is_finite()
            && sample.joint_power_w.is_finite()
            && sample.kinetic_energy_j.is_finite())
        {
            return Err(RunError::Diverged {
                time_s: sample.time_s,
                dt_s: spec.dt_s,
            });
        }
        let start = *start_centre.get_or_insert(sample.centre_of_mass_m);
        if let Some(p) = &previous {
            path_length += (sample.centre_of_mass_m - p.centre_of_mass_m).norm();
            if p.time_s < COMPARISON_S && sample.time_s >= COMPARISON_S - 1e-9 {
                let u = (COMPARISON_S - p.time_s) / (sample.time_s - p.time_s);
                let c = p.centre_of_mass_m + u * (sample.centre_of_mass_m - p.centre_of_mass_m);
                displacement_30s = Some((c - start).norm());
            }
        }
        tracker.push(WindowSample::from(&sample));
        observer(&sample);
        previous = Some(sample);
        if finished {
            break;
        }
    }
    Ok(RunOutcome {
        duration_run_s: sim.time_s(),
        swim: tracker
            .window()
            .map(|w| SwimReport::from_window(&w, &spec.fish, spec.settings.wavelength_m)),
        displacement_30s_m: displacement_30s,
        navigation,
    })
}

/// A fish gliding slower than this is still (m/s): a run the fence stopped ends there.
const STILL_M_S: f64 = 0.01;

/// The fence of a headless navigation run: judged each control tick on the simulated fish's
/// own pose, as the live loop judges the camera's ([`FenceKeeper`]).
struct HeadlessFence {
    fence: Geofence,
    escapes: EscapeTable,
    keeper: FenceKeeper,
    fence_bias_rad: f64,
    /// The fence's bias while it turns the fish away (rad).
    bias_rad: Option<f64>,
    report: FenceReport,
}

impl HeadlessFence {
    fn new(spec: &RunSpec, fence: Geofence) -> Result<Self, RunError> {
        let fence_bias_rad = spec.fish.steering.fence_bias_rad;
        let table = crate::sim::manoeuvre::ManoeuvreTable::swim(
            &spec.fish,
            &spec.settings,
            spec.hydro,
            spec.servo,
            fence_bias_rad,
        )?;
        Ok(Self {
            fence,
            escapes: table.escapes,
            keeper: FenceKeeper::default(),
            fence_bias_rad,
            bias_rad: None,
            report: FenceReport {
                inner_m: fence.inner_m(),
                events: Vec::new(),
                stopped_s: None,
                closest_to_wall_m: f64::INFINITY,
            },
        })
    }

    /// The simulated fish as the fence sees it: its head moved onto the tank's floor.
    fn seen(
        &self,
        state: &crate::model::State,
        previous: Option<&StepSample>,
        start_m: Vec2,
        fish: &Fish,
    ) -> FishSeen {
        FishSeen {
            head_m: state.head_m + start_m,
            heading_rad: state.heading_rad,
            speed_m_s: previous.map_or(0.0, |p| p.head_velocity_m_s.norm()),
            nose_ahead_m: 0.5 * fish.links[0].length_m,
            late_s: 0.0,
        }
    }

    /// A control tick at `time_s`: the fence's verdict on the fish `seen`, steered as the
    /// navigator asks (`navigator_bias_rad`), commanded `bias_in_effect_rad` since the last.
    fn tick(
        &mut self,
        time_s: f64,
        seen: &FishSeen,
        navigator_bias_rad: f64,
        bias_in_effect_rad: f64,
    ) {
        if self.report.stopped_s.is_some() {
            return;
        }
        self.keeper.follow_bias(
            time_s,
            bias_in_effect_rad,
            self.escapes.steering_time_constant_s,
        );
        let (verdict, events) = self.keeper.judge(
            &self.fence,
            seen,
            navigator_bias_rad,
            &self.escapes,
            self.fence_bias_rad,
        );
        self.report
            .events
            .extend(events.into_iter().map(|e| (time_s, e)));
        self.bias_rad = match verdict {
            FenceAction::Clear => None,
            FenceAction::TurnAway { bias_rad, .. } => Some(bias_rad),
            FenceAction::Stop { .. } => {
                self.report.stopped_s = Some(time_s);
                Some(0.0)
            }
        };
    }

    /// Every step: how near the nose came to a wall.
    fn watch(&mut self, seen: &FishSeen) {
        let to_wall = self.fence.nearest_wall(seen.nose_m()).1 + self.fence.margin_m;
        self.report.closest_to_wall_m = self.report.closest_to_wall_m.min(to_wall);
    }
}

/// The Lighthill gait against the sinusoid (the paper's eq. 7, docs/model.md section 6).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct GaitComparison {
    pub lighthill_displacement_30s_m: f64,
    pub sinusoid_displacement_30s_m: f64,
    /// `(D_LH - D_sin) / D_sin`.
    pub performance_index: Option<f64>,
    pub lighthill_speed_m_s: Option<f64>,
    pub sinusoid_speed_m_s: Option<f64>,
    pub lighthill_cost_of_transport_j_m: Option<f64>,
    pub sinusoid_cost_of_transport_j_m: Option<f64>,
}

impl GaitComparison {
    pub fn new(lighthill: &RunOutcome, sinusoid: &RunOutcome) -> Self {
        let d_lh = lighthill.displacement_30s_m.unwrap_or(0.0);
        let d_sin = sinusoid.displacement_30s_m.unwrap_or(0.0);
        let swim = |o: &RunOutcome| o.swim.clone();
        Self {
            lighthill_displacement_30s_m: d_lh,
            sinusoid_displacement_30s_m: d_sin,
            performance_index: (d_sin > 0.0).then(|| (d_lh - d_sin) / d_sin),
            lighthill_speed_m_s: swim(lighthill).map(|s| s.speed_m_s),
            sinusoid_speed_m_s: swim(sinusoid).map(|s| s.speed_m_s),
            lighthill_cost_of_transport_j_m: swim(lighthill).and_then(|s| s.cost_of_transport_j_m),
            sinusoid_cost_of_transport_j_m: swim(sinusoid).and_then(|s| s.cost_of_transport_j_m),
        }
    }
}

/// The full report of `robofish sim --headless`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SimReport {
    pub settings: SwimSettings,
    pub hydro: HydroModel,
    pub servo: ServoModel,
    pub dt_s: f64,
    pub duration_requested_s: f64,
    pub duration_run_s: f64,
    pub body_length_m: f64,
    pub swim: Option<SwimReport>,
    pub gaits: GaitComparison,
    pub navigation: Option<NavigationReport>,
}

/// The requested run (observed step by step) and, in parallel, the straight runs of both gaits
/// that the performance index needs.
pub fn simulate(
    spec: &RunSpec,
    observer: &mut (dyn FnMut(&StepSample) + Send),
) -> Result<SimReport, RunError> {
    // Validate both gaits up front so that no thread starts on a bad parameter set.
    for gait in GaitKind::ALL {
        crate::model::GaitShape::new(&spec.fish, spec.with_gait(gait).settings.shape())?;
    }
    let straight = |gait: GaitKind| {
        let mut s = spec.with_gait(gait);
        s.goal_m = None;
        s.duration_s = s.duration_s.max(COMPARISON_S);
        run(&s, &mut |_| {})
    };
    let (main, others) = std::thread::scope(|scope| {
        let handles: Vec<_> = GaitKind::ALL
            .into_iter()
            .filter(|&g| spec.goal_m.is_some() || g != spec.settings.gait)
            .map(|g| (g, scope.spawn(move || straight(g))))
            .collect();
        let main = run(spec, observer);
        let others: Vec<_> = handles
            .into_iter()
            .map(|(g, h)| (g, h.join().expect("comparison run panicked")))
            .collect();
        (main, others)
    });
    let main = main?;
    let by_gait = |gait: GaitKind| -> Result<RunOutcome, RunError> {
        match others.iter().find(|(g, _)| *g == gait) {
            Some((_, r)) => r.clone(),
            None => Ok(main.clone()),
        }
    };
    let gaits = GaitComparison::new(
        &by_gait(GaitKind::Lighthill)?,
        &by_gait(GaitKind::Sinusoid)?,
    );
    Ok(SimReport {
        settings: spec.settings,
        hydro: spec.hydro,
        servo: spec.servo,
        dt_s: spec.dt_s,
        duration_requested_s: spec.duration_s,
        duration_run_s: main.duration_run_s,
        body_length_m: spec.fish.body_length_m(),
        swim: main.swim,
        gaits,
        navigation: main.navigation,
    })
}
