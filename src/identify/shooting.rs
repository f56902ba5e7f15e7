//! Multiple shooting: each run cut into short windows, each window swum by the model from the
//! fish's measured state at its start, on the joint commands the servos were sent, and compared
//! with the poses measured through it. An open-loop swim of a whole run drifts in heading
//! within a few tail beats, and a small error in heading early on swamps every later pose; a
//! window restarted from the measurement keeps the comparison on what the coefficients do.

use super::coefficients::Candidate;
use super::run_data::{PoseSample, RunData};
use crate::model::{
    FishModel, GaitShape, HydroModel, PrescribedCommand, ServoModel, State, StepInputs,
    SwimSettings, Vec2,
};
use rayon::prelude::*;

/// Heading errors weigh as position errors at this lever (m/rad): a degree as 1.7 mm, about
/// what a camera measures of each.
pub const HEADING_LEVER_M: f64 = 0.1;
/// How long the joints are swum before a window that starts a chain (s), from where the lag
/// law alone brings them ([`lag_settled_joints`]): where the torque runs out (a weak servo at
/// a high TBF) the joints' cycle settles over seconds, not lags, and a half-second burn-in
/// left the true fish's residuals 20 % above the camera's noise.
pub const JOINT_BURN_IN_S: f64 = 3.0;
/// At most this many windows are chained (each starting with the joints the one before it
/// ended with, as the fish's own joints carried on): the chains are swum in parallel.
pub const CHAIN_WINDOWS: usize = 8;

/// The joints' angles and rates (rad, rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joints {
    pub angle_rad: [f64; 2],
    pub rate_rad_s: [f64; 2],
}
/// The span of a start's fit, in beats, and the harmonics of the beat it fits.
pub const START_FIT_BEATS: f64 = 1.5;
pub const START_FIT_HARMONICS: usize = 3;
/// The fewest frames a start is fitted over, each side.
const START_FIT_MIN_FRAMES_EACH_SIDE: usize = 3;

/// The fish's measured state at a window's start: `(head, heading, head velocity, heading
/// rate)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    pub head_m: Vec2,
    pub heading_rad: f64,
    pub head_velocity_m_s: Vec2,
    pub heading_rate_rad_s: f64,
}

impl Start {
    /// This start moved by `d`, the six of [`start_sensitivities`]' columns: the head by
    /// `(d0, d1)`, the heading by `d2` (turning the velocity with it), the head's velocity by
    /// `(d3, d4)` and the heading's rate by `d5`.
    pub fn moved(&self, d: &[f64]) -> Start {
        let v = self.head_velocity_m_s;
        Start {
            head_m: self.head_m + Vec2::new(d[0], d[1]),
            heading_rad: self.heading_rad + d[2],
            head_velocity_m_s: v + Vec2::new(d[3], d[4]) + Vec2::new(-v.y, v.x) * d[2],
            heading_rate_rad_s: self.heading_rate_rad_s + d[5],
        }
    }
}

/// One window: measured frames `first..=last` of run `run`, swum from `start`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    pub run: usize,
    pub first: usize,
    pub last: usize,
    pub start: Start,
}

/// The windows of `runs`, each `window_s` long, back to back through each run's measured
/// frames; a window needs a start the measurement pins (frames on both sides of it) and at
/// least half its span measured.
pub fn windows(runs: &[RunData], window_s: f64) -> Vec<Window> {
    let mut out = Vec::new();
    for (r, run) in runs.iter().enumerate() {
        let m = &run.measured;
        let frame_s = typical_frame_s(m);
        let mut first = 0;
        while first < m.len() {
            let end_t = m[first].time_s + window_s;
            let last = m.partition_point(|p| p.time_s <= end_t).saturating_sub(1);
            let enough = (last - first) as f64 * frame_s >= 0.5 * window_s
                && m[last].time_s - m[first].time_s >= 0.75 * window_s;
            let start = if enough { start_fit(run, first) } else { None };
            match start {
                Some(start) => {
                    out.push(Window {
                        run: r,
                        first,
                        last,
                        start,
                    });
                    first = last;
                }
                None => first += 1,
            }
        }
    }
    out
}

/// The median spacing of the frames (s).
pub fn typical_frame_s(m: &[PoseSample]) -> f64 {
    let mut d: Vec<f64> = m.windows(2).map(|w| w[1].time_s - w[0].time_s).collect();
    if d.is_empty() {
        return 1.0 / 30.0;
    }
    let mid = d.len() / 2;
    *d.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// The state at frame `i`, from a least-squares fit through the frames about it: a quadratic
/// and, while the tail beats at `f`, the beat's first two harmonics (`sin`, `cos` of `2 pi f t`
/// and `4 pi f t`) over one beat. The harmonics carry the head's sway and yaw through the beat,
/// which a polynomial alone would smooth away and so start every window with a velocity biased
/// by the beat's phase there; without a beat, the quadratic over 0.2 s.
pub fn start_fit(run: &RunData, i: usize) -> Option<Start> {
    use std::f64::consts::TAU;
    let m = &run.measured;
    let t0 = m[i].time_s;
    let (frequency_hz, _) = run.setting_at(t0);
    let beating = frequency_hz > 0.3;
    let half_span_s = if beating {
        START_FIT_BEATS * 0.5 / frequency_hz
    } else {
        0.1
    };
    let omega = TAU * frequency_hz;
    let columns = if beating {
        4 + 2 * START_FIT_HARMONICS
    } else {
        3
    };
    let lo = m.partition_point(|p| p.time_s < t0 - half_span_s - 1e-9);
    let hi = m.partition_point(|p| p.time_s <= t0 + half_span_s + 1e-9);
    let near = &m[lo..hi];
    let before = near.iter().filter(|p| p.time_s < t0).count();
    let after = near.iter().filter(|p| p.time_s > t0).count();
    if before < START_FIT_MIN_FRAMES_EACH_SIDE
        || after < START_FIT_MIN_FRAMES_EACH_SIDE
        || near.len() < columns + 3
    {
        return None;
    }
    // A cubic, then sin and cos of each harmonic.
    let basis = |t: f64| -> Vec<f64> {
        let mut b = vec![1.0, t, t * t, t * t * t];
        if beating {
            for h in 1..=START_FIT_HARMONICS {
                let (s, c) = (h as f64 * omega * t).sin_cos();
                b.push(s);
                b.push(c);
            }
        }
        b.truncate(columns);
        b
    };
    // d/dt of the basis at t = 0.
    let mut slope = vec![0.0, 1.0, 0.0, 0.0];
    for h in 1..=START_FIT_HARMONICS {
        slope.push(h as f64 * omega);
        slope.push(0.0);
    }
    let slope = &slope[..columns];
    let mut ata = nalgebra::DMatrix::<f64>::zeros(columns, columns);
    let mut atb = nalgebra::DMatrix::<f64>::zeros(columns, 3);
    for p in near {
        let row = basis(p.time_s - t0);
        for a in 0..columns {
            for b in 0..columns {
                ata[(a, b)] += row[a] * row[b];
            }
            for (k, v) in [p.head_m.x, p.head_m.y, p.heading_rad].iter().enumerate() {
                atb[(a, k)] += row[a] * v;
            }
        }
    }
    let coefficients = ata.cholesky()?.solve(&atb);
    let at_zero = basis(0.0);
    let at = |k: usize| -> (f64, f64) {
        let value: f64 = (0..columns)
            .map(|a| coefficients[(a, k)] * at_zero[a])
            .sum();
        let rate: f64 = (0..columns).map(|a| coefficients[(a, k)] * slope[a]).sum();
        (value, rate)
    };
    let ((x, vx), (y, vy), (h, vh)) = (at(0), at(1), at(2));
    Some(Start {
        head_m: Vec2::new(x, y),
        heading_rad: h,
        head_velocity_m_s: Vec2::new(vx, vy),
        heading_rate_rad_s: vh,
    })
}

/// What the model needs that does not change during a fit: the shape (unused by prescribed
/// commands, but the model's step takes one) and the integration step.
pub struct Swimmer {
    shape: GaitShape,
    /// The step for the fish the fit starts from; a stiffer candidate gets its own.
    pub dt_s: f64,
    /// The gait the step is sized for, and the tick it divides.
    sized_for: SwimSettings,
    tick_s: f64,
}

impl Swimmer {
    /// For `runs` swum by fish like `nominal`: the step is the batch step (docs/model.md
    /// section 6) of the fastest TBF the runs hold at a quarter body length, made to divide the
    /// tick.
    pub fn new(
        nominal: &Candidate,
        runs: &[RunData],
    ) -> Result<Self, crate::model::gait::GaitError> {
        let fish = &nominal.fish;
        let top_hz = runs
            .iter()
            .flat_map(|r| r.frequency_hz.iter().copied())
            .fold(0.5f64, f64::max);
        let settings = SwimSettings {
            frequency_hz: top_hz,
            tail_amplitude_bl: 0.25,
            ..SwimSettings::defaults(fish)
        };
        let tick_s = runs.first().map_or(0.02, RunData::tick_s);
        let batch = crate::sim::run::batch_dt_s(fish, &settings);
        Ok(Self {
            shape: GaitShape::new(fish, SwimSettings::defaults(fish).shape())?,
            dt_s: tick_s / (tick_s / batch).ceil().max(1.0),
            sized_for: settings,
            tick_s,
        })
    }

    /// The step for `fish`: the fit's own, unless the fish is stiffer (more drag, a quicker
    /// servo) than that step keeps RK4 accurate for. Held the same across nearby candidates,
    /// so that the finite differences of the fit see no change of step.
    pub fn dt_for(&self, fish: &crate::model::Fish) -> f64 {
        let batch = crate::sim::run::batch_dt_s(fish, &self.sized_for);
        if batch >= self.dt_s {
            self.dt_s
        } else {
            self.tick_s / (self.tick_s / batch).ceil().max(1.0)
        }
    }

    /// The model's poses at the stamps of the window's frames after its first, swum from its
    /// start with its joints burned in; `None` where the model failed.
    pub fn swim(
        &self,
        candidate: &Candidate,
        run: &RunData,
        window: &Window,
    ) -> Option<Vec<(Vec2, f64)>> {
        self.swim_from(candidate, run, window, None)
            .map(|(poses, _)| poses)
    }

    /// [`Self::swim`] with the joints at the window's start given (the end of the window
    /// before it, in a chain), or burned in where `joints` is `None`; also the joints at the
    /// window's end, for the next.
    pub fn swim_from(
        &self,
        candidate: &Candidate,
        run: &RunData,
        window: &Window,
        joints: Option<Joints>,
    ) -> Option<(Vec<(Vec2, f64)>, Joints)> {
        let m = &run.measured;
        let (first, last) = (window.first, window.last);
        // Each frame's stamp less its delay is when the fish was there (the camera's clock
        // may run at another rate than the run's: the delay grows with the stamp).
        let reference_s = run.clock_reference_s();
        let when = |stamp_s: f64| stamp_s - candidate.delay_at(stamp_s, reference_s);
        let fish = &candidate.fish;
        // The servos act on the commands of their dead time ago: the recorded stream is looked
        // up there (as the simulator's gait is delayed by its phase, and as the board acted on
        // what it received), so the model itself delays nothing.
        let dead_time_s = fish.servo.dead_time_s;
        let mut undelayed = fish.clone();
        undelayed.servo.dead_time_s = 0.0;
        let model = FishModel::new(undelayed, HydroModel::Lighthill, ServoModel::Torque);
        // The joints at the start are not measured (two markers give their sum at best): they
        // are swum there, on the commands of the last half second, from where the servo's lag
        // law alone would have brought them ([`lag_settled_joints`]); the servo's own lag and
        // torque then set them as they set the fish's. The body is then put where it was
        // measured.
        let dt = self.dt_for(fish);
        let t0 = when(m[first].time_s);
        let burn_in_steps = if joints.is_some() {
            0
        } else {
            (JOINT_BURN_IN_S / dt).ceil() as usize
        };
        let mut t = t0 - burn_in_steps as f64 * dt;
        let Joints {
            angle_rad: q,
            rate_rad_s: q_rate,
        } = joints.unwrap_or_else(|| lag_settled_joints(&fish.servo, run, t));
        let body = |mut s: State| {
            s.head_m = window.start.head_m;
            s.heading_rad = window.start.heading_rad;
            s.head_velocity_m_s = window.start.head_velocity_m_s;
            s.heading_rate_rad_s = window.start.heading_rate_rad_s;
            s
        };
        let mut state = body(State {
            joint_rad: q,
            joint_rate_rad_s: q_rate,
            ..State::at_rest()
        });
        let step = |state: &State, t: f64| {
            let (angle, rate, acceleration) = run.command_over_step(t - dead_time_s, dt);
            let inputs = StepInputs {
                prescribed: Some(PrescribedCommand {
                    angle_rad: angle,
                    rate_rad_s: rate,
                    acceleration_rad_s2: acceleration,
                }),
                ..StepInputs::gait(0.0, 0.0)
            };
            model.step(&self.shape, state, &inputs, dt).0
        };
        for _ in 0..burn_in_steps {
            state = step(&state, t);
            t += dt;
        }
        if !state.joint_rad[0].is_finite() || !state.joint_rad[1].is_finite() {
            return None;
        }
        state = body(state);
        t = t0;
        let mut out = Vec::with_capacity(last - first);
        let mut previous = state;
        let mut joints_at_end = Joints {
            angle_rad: state.joint_rad,
            rate_rad_s: state.joint_rate_rad_s,
        };
        for p in &m[first + 1..=last] {
            let target = when(p.time_s);
            while t < target {
                previous = state;
                state = step(&state, t);
                t += dt;
                if !state.head_m.x.is_finite() || !state.heading_rad.is_finite() {
                    return None;
                }
            }
            // Between the last two steps, linearly.
            let u = 1.0 - (t - target) / dt;
            let head = previous.head_m + (state.head_m - previous.head_m) * u;
            let heading = previous.heading_rad + (state.heading_rad - previous.heading_rad) * u;
            out.push((head, heading));
            let between = |a: [f64; 2], b: [f64; 2]| [0, 1].map(|j| a[j] + (b[j] - a[j]) * u);
            joints_at_end = Joints {
                angle_rad: between(previous.joint_rad, state.joint_rad),
                rate_rad_s: between(previous.joint_rate_rad_s, state.joint_rate_rad_s),
            };
        }
        Some((out, joints_at_end))
    }
}

/// How long the servo's lag law alone is run before a window's burn-in, in lags (and at least
/// [`LAG_SETTLE_MIN_S`]): long enough that its start is forgotten.
const LAG_SETTLE_LAGS: f64 = 10.0;
const LAG_SETTLE_MIN_S: f64 = 1.0;

/// The joints at `t`, as the servo's lag law alone (`q' = w_max tanh((q_c(t - T_d) - q) /
/// (tau w_max))`, docs/model.md section 3; no chain, no torque limit) brings them there from
/// the command some lags earlier: a few scalar steps that put the model's burn-in near the
/// servo's own response to the beat (its amplitude cut and its phase behind), where a start
/// on the command one lag back is far off at a high TBF (a weak, slow servo at 2.4 Hz is cut
/// to half the command's amplitude and 60 degrees behind it), and the burn-in's half second
/// would not forget it.
pub fn lag_settled_joints(servo: &crate::model::fish::ServoSpec, run: &RunData, t: f64) -> Joints {
    let tau = servo.time_constant_s.max(1e-4);
    let w_max = servo.max_rate_rad_s.max(1e-6);
    let span = (LAG_SETTLE_LAGS * tau).max(LAG_SETTLE_MIN_S);
    let dt = (0.1 * tau).min(run.tick_s() / 2.0).max(1e-4);
    let steps = (span / dt).ceil() as usize;
    let delay = servo.dead_time_s;
    let rate = |q: [f64; 2], at: f64| {
        let (c, _) = run.command_at(at - delay);
        [0, 1].map(|j| w_max * ((c[j] - q[j]) / (tau * w_max)).tanh())
    };
    let mut at = t - steps as f64 * dt;
    let mut q = run.command_at(at - delay).0;
    for _ in 0..steps {
        // Midpoint steps: second order, far below the model's own error over a burn-in.
        let k1 = rate(q, at);
        let mid = [0, 1].map(|j| q[j] + 0.5 * dt * k1[j]);
        let k2 = rate(mid, at + 0.5 * dt);
        q = [0, 1].map(|j| q[j] + dt * k2[j]);
        at += dt;
    }
    Joints {
        angle_rad: q,
        rate_rad_s: rate(q, t),
    }
}

/// The residuals of `poses` (the model's head and heading) against the measured `frames`:
/// per frame `(dx, dy, lever * dheading)`, metres.
pub fn pose_residuals(poses: &[(Vec2, f64)], frames: &[PoseSample]) -> Vec<f64> {
    poses
        .iter()
        .zip(frames)
        .flat_map(|((head, heading), p)| {
            [
                head.x - p.head_m.x,
                head.y - p.head_m.y,
                HEADING_LEVER_M * (heading - p.heading_rad),
            ]
        })
        .collect()
}

/// Each window's residuals: per frame after its start `(dx, dy, lever * dheading)` in metres.
/// A window the model cannot swim (it blew up) gives a large constant penalty, so that the fit
/// moves away from it rather than stopping.
pub fn residuals(
    swimmer: &Swimmer,
    candidate: &Candidate,
    runs: &[RunData],
    windows: &[Window],
) -> Vec<Vec<f64>> {
    swum(swimmer, candidate, runs, windows).0
}

/// The windows in chains: runs of back-to-back windows of one run (each starting at the frame
/// the one before it ends on), at most [`CHAIN_WINDOWS`] long.
pub fn chains(windows: &[Window]) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut from = 0;
    for i in 1..=windows.len() {
        let ends = i == windows.len()
            || i - from >= CHAIN_WINDOWS
            || windows[i].run != windows[i - 1].run
            || windows[i].first != windows[i - 1].last;
        if ends {
            out.push(from..i);
            from = i;
        }
    }
    out
}

/// [`residuals`], and the joints each window started from (`None`: burned in): the windows of
/// a chain one after the other, each from the joints the one before it ended with, the
/// chains in parallel.
pub fn swum(
    swimmer: &Swimmer,
    candidate: &Candidate,
    runs: &[RunData],
    windows: &[Window],
) -> (Vec<Vec<f64>>, Vec<Option<Joints>>) {
    let per_chain: Vec<Vec<(Vec<f64>, Option<Joints>)>> = chains(windows)
        .into_par_iter()
        .map(|range| {
            let mut joints = None;
            windows[range]
                .iter()
                .map(|w| {
                    let run = &runs[w.run];
                    let n = 3 * (w.last - w.first);
                    let started_from = joints;
                    match swimmer.swim_from(candidate, run, w, started_from) {
                        Some((poses, end)) => {
                            joints = Some(end);
                            (
                                pose_residuals(&poses, &run.measured[w.first + 1..=w.last]),
                                started_from,
                            )
                        }
                        None => {
                            joints = None;
                            (vec![1.0; n], started_from)
                        }
                    }
                })
                .collect()
        })
        .collect();
    per_chain.into_iter().flatten().unzip()
}

/// How a window's residuals `r0` (at `candidate`) move with its start: one column each for the
/// head's position (x, y), the heading, the head's velocity (x, y) and the heading's rate.
/// Moving or turning the whole fish moves or turns its path, so the first three are exact; the
/// rates' are finite differences.
pub fn start_sensitivities(
    swimmer: &Swimmer,
    candidate: &Candidate,
    run: &RunData,
    w: &Window,
    joints: Option<Joints>,
    r0: &[f64],
) -> nalgebra::DMatrix<f64> {
    let frames = &run.measured[w.first + 1..=w.last];
    let n = 3 * frames.len();
    let mut s = nalgebra::DMatrix::<f64>::zeros(n, 6);
    let p0 = w.start.head_m;
    for (k, p) in frames.iter().enumerate() {
        s[(3 * k, 0)] = 1.0;
        s[(3 * k + 1, 1)] = 1.0;
        s[(3 * k, 2)] = -(p.head_m.y - p0.y);
        s[(3 * k + 1, 2)] = p.head_m.x - p0.x;
        s[(3 * k + 2, 2)] = HEADING_LEVER_M;
    }
    if r0.len() != n {
        return s;
    }
    let steps = [
        (
            Vec2::new(START_VELOCITY_STEP_M_S, 0.0),
            0.0,
            START_VELOCITY_STEP_M_S,
        ),
        (
            Vec2::new(0.0, START_VELOCITY_STEP_M_S),
            0.0,
            START_VELOCITY_STEP_M_S,
        ),
        (Vec2::zeros(), START_RATE_STEP_RAD_S, START_RATE_STEP_RAD_S),
    ];
    for (c, (dv, dr, h)) in steps.into_iter().enumerate() {
        let mut moved = *w;
        moved.start.head_velocity_m_s += dv;
        moved.start.heading_rate_rad_s += dr;
        if let Some((poses, _)) = swimmer.swim_from(candidate, run, &moved, joints) {
            for (i, r) in pose_residuals(&poses, frames).iter().enumerate() {
                s[(i, 3 + c)] = (r - r0[i]) / h;
            }
        }
    }
    s
}

/// The velocity steps of the start's sensitivities (m/s, rad/s).
const START_VELOCITY_STEP_M_S: f64 = 0.01;
const START_RATE_STEP_RAD_S: f64 = 0.02;

/// What a window's residuals owe to its start's own error, taken out: the measured start (a
/// fit through noisy frames) is off by a little in position, heading and their rates, and
/// those errors grow through the window as much as a coefficient's would. Each window's
/// residuals are projected off the span of their sensitivities to the six (the position and
/// heading ones exact, from the model's invariance under moving and turning the whole fish;
/// the rates' by finite differences), so that the fit sees only what no start explains:
/// variable projection, with the sensitivities held between refreshes.
///
/// The starts themselves are moved too, each by the least-squares step its sensitivities give
/// (a Gauss-Newton step on the six, taken at each refresh): the projection alone takes out a
/// start's error to first order, and what is left of it at second order (the drag grows as
/// the square of a start's sideways speed) biased the fitted coefficients by one to two of
/// their standard deviations.
pub struct StartProjection {
    /// Per window, an orthonormal basis of the sensitivities' span.
    bases: Vec<nalgebra::DMatrix<f64>>,
    /// Per window, the start it is swum from (empty: the windows' own).
    starts: Vec<Start>,
}

impl StartProjection {
    /// The projection at `candidate`, whose plain residuals are `base`, swum from the joints
    /// `joints` (as [`swum`] gives them).
    pub fn at(
        swimmer: &Swimmer,
        candidate: &Candidate,
        runs: &[RunData],
        windows: &[Window],
        (base, joints): (&[Vec<f64>], &[Option<Joints>]),
    ) -> Self {
        let (bases, starts) = windows
            .par_iter()
            .zip(base)
            .zip(joints)
            .map(|((w, r0), j)| {
                let s = start_sensitivities(swimmer, candidate, &runs[w.run], w, *j, r0);
                // Orthonormal columns through the SVD, dropping any direction the window does
                // not see (a start the model ignores, a window too short).
                let svd = s.clone().svd(true, true);
                let top = svd.singular_values.max();
                let floor = 1e-9 * top.max(1e-300);
                let keep: Vec<usize> = (0..svd.singular_values.len())
                    .filter(|&i| svd.singular_values[i] > floor)
                    .collect();
                let moved = if r0.len() == s.nrows() {
                    let b = -nalgebra::DVector::from_column_slice(r0);
                    svd.solve(&b, floor)
                        .ok()
                        .map_or(w.start, |d| w.start.moved(d.as_slice()))
                } else {
                    w.start
                };
                let u = svd.u.expect("asked for U");
                (u.select_columns(&keep), moved)
            })
            .unzip();
        Self { bases, starts }
    }

    /// `windows` swum from this projection's starts.
    pub fn applied(&self, windows: &[Window]) -> Vec<Window> {
        windows
            .iter()
            .enumerate()
            .map(|(i, w)| Window {
                start: self.starts.get(i).copied().unwrap_or(w.start),
                ..*w
            })
            .collect()
    }

    /// `residuals` (one vector per window) with the starts' part taken out.
    pub fn project(&self, residuals: &mut [Vec<f64>]) {
        if self.bases.is_empty() {
            return;
        }
        for (r, q) in residuals.iter_mut().zip(&self.bases) {
            if q.nrows() != r.len() {
                continue;
            }
            let v = nalgebra::DVector::from_column_slice(r);
            let out = &v - q * (q.transpose() * &v);
            r.copy_from_slice(out.as_slice());
        }
    }

    /// No projection: the residuals as they are.
    pub fn empty() -> Self {
        Self {
            bases: Vec::new(),
            starts: Vec::new(),
        }
    }

    /// The projection of the windows `which`, in that order.
    pub fn select(&self, which: &[usize]) -> Self {
        Self {
            bases: which
                .iter()
                .filter_map(|&i| self.bases.get(i).cloned())
                .collect(),
            starts: which
                .iter()
                .filter_map(|&i| self.starts.get(i).copied())
                .collect(),
        }
    }

    /// How many degrees of freedom the starts take.
    pub fn dimensions(&self) -> usize {
        self.bases.iter().map(|q| q.ncols()).sum()
    }
}
