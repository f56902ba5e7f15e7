//! One candidate gait swum from rest on the simulator and judged: its steady speed, its cost of
//! transport, and how close it runs to the servo's limits. The servo model never moves a joint
//! faster than its top speed, so what tells whether the real servo can follow a gait is the rate
//! the gait *commands*, not the rate the model reaches. The torque is the torque-limited servo's
//! own business: a gait that asks more than the motor has is swum with what it has (the joints
//! fall behind and the tail swings less), so it is judged on the speed it really makes.

use crate::model::settings::{MAX_ENVELOPE_RATIO, OperatorLimits};
use crate::model::{Fish, GaitKind, GaitShape, SwimSettings};
use crate::sim::{RunSpec, run};
use serde::Serialize;

/// The four parameters searched, in this order: TBF, tail amplitude, wavelength, envelope ratio.
pub const DIMENSIONS: usize = 4;
/// The slowest tail beat searched: below it a run needs minutes to reach its window, and no
/// objective here prefers it.
pub const SEARCH_MIN_FREQUENCY_HZ: f64 = 0.25;
/// The smallest tail amplitude searched (a fish that barely beats swims nowhere).
pub const SEARCH_MIN_TAIL_AMPLITUDE_BL: f64 = 0.01;

/// Which limits a gait must respect beside the operator's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Constraints {
    /// The commanded joint rate within the servo's top speed (the torque is limited in the
    /// simulation itself).
    Servo,
    /// Only the operator's limits and the chord fit.
    None,
}

/// The box searched: the fish file's operator limits (and the envelope ratio's range).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SearchSpace {
    pub lower: [f64; DIMENSIONS],
    pub upper: [f64; DIMENSIONS],
}

impl SearchSpace {
    pub fn from_limits(limits: &OperatorLimits) -> Self {
        Self {
            lower: [
                SEARCH_MIN_FREQUENCY_HZ.min(limits.max_frequency_hz),
                SEARCH_MIN_TAIL_AMPLITUDE_BL.min(limits.max_tail_amplitude_bl),
                limits.min_wavelength_m,
                0.0,
            ],
            upper: [
                limits.max_frequency_hz,
                limits.max_tail_amplitude_bl,
                limits.max_wavelength_m,
                MAX_ENVELOPE_RATIO,
            ],
        }
    }

    /// The gait at `x` (clamped into the box), straight, Lighthill.
    pub fn settings(&self, x: &[f64]) -> SwimSettings {
        let v = |i: usize| x[i].clamp(self.lower[i], self.upper[i]);
        SwimSettings {
            frequency_hz: v(0),
            tail_amplitude_bl: v(1),
            wavelength_m: v(2),
            envelope_ratio: v(3),
            steering_rad: 0.0,
            gait: GaitKind::Lighthill,
        }
    }

    pub fn point(s: &SwimSettings) -> [f64; DIMENSIONS] {
        [
            s.frequency_hz,
            s.tail_amplitude_bl,
            s.wavelength_m,
            s.envelope_ratio,
        ]
    }
}

/// `s` at the precision the presets and profiles are written in (1 mHz, 1e-4 BL, 1 mm, 1e-4),
/// each toward the gentler side (lower TBF and amplitude, longer wave), since the best points
/// sit on the limits; the winners are verified as they are written.
pub fn rounded(s: SwimSettings) -> SwimSettings {
    let k = |digits: i32| 10f64.powi(digits);
    SwimSettings {
        frequency_hz: (s.frequency_hz * k(3)).floor() / k(3),
        tail_amplitude_bl: (s.tail_amplitude_bl * k(4)).floor() / k(4),
        wavelength_m: (s.wavelength_m * k(3)).ceil() / k(3),
        envelope_ratio: (s.envelope_ratio * k(4)).round() / k(4),
        ..s
    }
}

/// What a swim gave.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Figures {
    pub speed_m_s: f64,
    pub speed_bl_s: f64,
    pub cost_of_transport_j_m: f64,
    pub mean_joint_power_w: f64,
    /// Peak commanded joint rate over the servo's top speed.
    pub command_rate_ratio: f64,
    /// Peak joint torque over the servo's stall torque.
    pub torque_ratio: f64,
    /// The share of the window a joint is held at its motor's torque limit.
    pub torque_limited_share: f64,
}

/// A candidate and its verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluated {
    pub settings: SwimSettings,
    /// `None` when the gait cannot be swum (the chord fit cannot follow the wave, say): `refused`
    /// says why.
    pub figures: Option<Figures>,
    pub refused: Option<String>,
    /// The integration step the run took.
    pub dt_s: f64,
}

impl Evaluated {
    /// How far beyond the constraints it is (0 within them); `None` if it cannot be swum.
    pub fn violation(&self, constraints: Constraints) -> Option<f64> {
        let f = self.figures?;
        Some(match constraints {
            Constraints::Servo => (f.command_rate_ratio - 1.0).max(0.0),
            Constraints::None => 0.0,
        })
    }

    pub fn feasible(&self, constraints: Constraints) -> bool {
        self.violation(constraints) == Some(0.0)
    }
}

/// Swims `settings` from rest to its report window at `dt_s` (the batch step when `None`).
pub fn evaluate(fish: &Fish, settings: SwimSettings, dt_s: Option<f64>) -> Evaluated {
    let refused = |dt_s: f64, why: String| Evaluated {
        settings,
        figures: None,
        refused: Some(why),
        dt_s,
    };
    let mut spec = RunSpec::new(fish.clone());
    spec.settings = settings;
    spec.duration_s = 1.0; // lengthened to the report window
    let spec = match dt_s {
        Some(dt) => RunSpec { dt_s: dt, ..spec },
        None => spec.at_batch_step(),
    };
    let shape = match GaitShape::new(fish, settings.shape()) {
        Ok(shape) => shape,
        Err(e) => return refused(spec.dt_s, e.to_string()),
    };
    // The gait's own peak commanded rate, the same at every step (the window's, read off its
    // samples, is a little lower at the batch step than at the live one).
    let peak_command_rate_rad_s =
        2.0 * std::f64::consts::PI * settings.frequency_hz * shape.peak_joint_rate_per_phase();
    let swim = match run(&spec, &mut |_| {}) {
        Ok(o) => o.swim,
        Err(e) => return refused(spec.dt_s, e.to_string()),
    };
    let Some(w) = swim else {
        return refused(spec.dt_s, "the run ended before its report window".into());
    };
    let Some(cot) = w.cost_of_transport_j_m else {
        return refused(spec.dt_s, "the fish does not move forward".into());
    };
    Evaluated {
        settings,
        figures: Some(Figures {
            speed_m_s: w.speed_m_s,
            speed_bl_s: w.speed_bl_s,
            cost_of_transport_j_m: cot,
            mean_joint_power_w: w.mean_joint_power_w,
            command_rate_ratio: w
                .command_rate_to_max_ratio
                .max(peak_command_rate_rad_s / fish.servo.max_rate_rad_s),
            torque_ratio: w.torque_to_stall_ratio,
            torque_limited_share: w.torque_limited_share,
        }),
        refused: None,
        dt_s: spec.dt_s,
    }
}

/// What holds a winner where it is.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Binding {
    /// The commanded joint rate is at the servo's top speed.
    ServoRate,
    /// The motor's torque runs out within the window: the joints fall behind their commands.
    StallTorque,
    /// A steeper wave (more amplitude, or a shorter wavelength) is one the chord fit cannot follow.
    ChordFit,
    /// A parameter is at the operator's limit (its name and which end).
    OperatorLimit(String),
    /// The speed asked for (the cost-of-transport objective).
    Speed,
}

impl std::fmt::Display for Binding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Binding::ServoRate => f.write_str("servo rate"),
            Binding::StallTorque => f.write_str("motor torque"),
            Binding::ChordFit => f.write_str("chord fit"),
            Binding::OperatorLimit(what) => write!(f, "operator limit ({what})"),
            Binding::Speed => f.write_str("speed asked for"),
        }
    }
}

/// Within this fraction of a limit, the limit binds.
const BINDING_MARGIN: f64 = 0.03;

/// The constraints that a winner `e` sits on.
pub fn binding(
    fish: &Fish,
    space: &SearchSpace,
    e: &Evaluated,
    constraints: Constraints,
    speed_m_s: Option<f64>,
) -> Vec<Binding> {
    let mut out = vec![];
    let Some(f) = e.figures else { return out };
    if constraints == Constraints::Servo && f.command_rate_ratio >= 1.0 - BINDING_MARGIN {
        out.push(Binding::ServoRate);
    }
    if f.torque_limited_share > 0.0 {
        out.push(Binding::StallTorque);
    }
    let s = e.settings;
    let steeper = |a: f64, l: f64| {
        let mut t = s;
        t.tail_amplitude_bl = a;
        t.wavelength_m = l;
        GaitShape::new(fish, t.shape()).is_err()
    };
    if steeper(s.tail_amplitude_bl * (1.0 + BINDING_MARGIN), s.wavelength_m)
        || steeper(s.tail_amplitude_bl, s.wavelength_m * (1.0 - BINDING_MARGIN))
    {
        out.push(Binding::ChordFit);
    }
    let names = ["TBF", "tail amplitude", "wavelength", "envelope ratio"];
    let x = SearchSpace::point(&s);
    for i in 0..DIMENSIONS {
        let span = space.upper[i] - space.lower[i];
        if x[i] >= space.upper[i] - 0.01 * span {
            out.push(Binding::OperatorLimit(format!(
                "{} at its maximum",
                names[i]
            )));
        } else if i < 3 && x[i] <= space.lower[i] + 0.01 * span {
            out.push(Binding::OperatorLimit(format!(
                "{} at its minimum",
                names[i]
            )));
        }
    }
    if let Some(u) = speed_m_s
        && f.speed_m_s <= u * (1.0 + BINDING_MARGIN)
    {
        out.push(Binding::Speed);
    }
    out
}
