//! The operator's parameters: one settings type, and one table of what each parameter is
//! (name, key, unit, key steps, limits and ramp rate) that the controller, the profiles, the
//! fish file's presets, the interface and its help all read.

use super::{Fish, GaitKind, GaitParams, ShapeParams};
use serde::Serialize;

/// The operator's parameters for a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SwimSettings {
    /// The tail-beat frequency `f`.
    pub frequency_hz: f64,
    /// `a_T`, a fraction of BL.
    pub tail_amplitude_bl: f64,
    /// `lambda`.
    pub wavelength_m: f64,
    /// `c_2 / c_1`.
    pub envelope_ratio: f64,
    /// Steering command `b_cmd` (ignored when navigating).
    pub steering_rad: f64,
    /// Which gait.
    pub gait: GaitKind,
}

impl SwimSettings {
    /// The fish's default gait, straight.
    pub fn defaults(fish: &Fish) -> Self {
        Self::from_gait(fish.default_gait, GaitKind::Lighthill)
    }

    /// `gait`'s four parameters swum with `kind`, straight.
    pub fn from_gait(gait: GaitParams, kind: GaitKind) -> Self {
        Self {
            frequency_hz: gait.frequency_hz,
            tail_amplitude_bl: gait.tail_amplitude_bl,
            wavelength_m: gait.wavelength_m,
            envelope_ratio: gait.envelope_ratio,
            steering_rad: 0.0,
            gait: kind,
        }
    }

    /// The four gait parameters (without steering and the gait kind).
    pub fn gait_params(&self) -> GaitParams {
        GaitParams {
            frequency_hz: self.frequency_hz,
            tail_amplitude_bl: self.tail_amplitude_bl,
            wavelength_m: self.wavelength_m,
            envelope_ratio: self.envelope_ratio,
        }
    }

    /// The parameters that set the wave's shape (not the frequency, not the steering).
    pub fn shape(&self) -> ShapeParams {
        ShapeParams {
            tail_amplitude_bl: self.tail_amplitude_bl,
            wavelength_m: self.wavelength_m,
            envelope_ratio: self.envelope_ratio,
            gait: self.gait,
        }
    }
}

/// The envelope ratio's range, as the operator may set it.
pub const MAX_ENVELOPE_RATIO: f64 = 10.0;
/// The lowest tail-beat frequency anything may set (the operator, a profile, a preset, the fish
/// file's default gait, a flag): below it the report window (five periods after twenty) would
/// outlast any run.
pub const MIN_FREQUENCY_HZ: f64 = 0.05;
/// The highest tail-beat frequency the model is asked to swim (a fish file's
/// `limits.max_frequency_hz`, `--unlimited`).
pub const MAX_FREQUENCY_HZ: f64 = 20.0;
/// The propulsive wavelengths the model is asked to swim, `(shortest, longest)`.
pub const WAVELENGTH_RANGE_M: (f64, f64) = (0.05, 100.0);

/// How fast the applied parameters follow their targets.
pub const FREQUENCY_RAMP_HZ_PER_S: f64 = 1.0;
/// How fast the applied amplitude follows its target.
pub const AMPLITUDE_RAMP_BL_PER_S: f64 = 0.1;
/// How fast the applied wavelength follows its target.
pub const WAVELENGTH_RAMP_M_PER_S: f64 = 2.0;
/// How fast the applied envelope ratio follows its target.
pub const ENVELOPE_RAMP_PER_S: f64 = 2.0;
/// Steering commands change this fast (the bias itself then follows with `tau_b`).
pub const STEERING_RAMP_RAD_PER_S: f64 = 0.5;

/// What the operator may set, and how far.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct OperatorLimits {
    /// The highest tail-beat frequency.
    pub max_frequency_hz: f64,
    /// The largest tail amplitude.
    pub max_tail_amplitude_bl: f64,
    /// The shortest wavelength.
    pub min_wavelength_m: f64,
    /// The longest wavelength.
    pub max_wavelength_m: f64,
    /// The largest steering bias either way.
    pub max_steering_rad: f64,
}

/// The parameters the operator tunes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Param {
    /// The tail-beat frequency (Hz).
    Frequency,
    /// The tail amplitude (BL).
    Amplitude,
    /// The propulsive wavelength (m).
    Wavelength,
    /// The envelope ratio `c_2 / c_1`.
    EnvelopeRatio,
    /// The steering bias (degrees).
    Steering,
}

impl Param {
    /// Every parameter, in the interface's order.
    pub const ALL: [Param; 5] = [
        Param::Frequency,
        Param::Amplitude,
        Param::Wavelength,
        Param::EnvelopeRatio,
        Param::Steering,
    ];

    /// The short name the interface shows.
    pub fn name(self) -> &'static str {
        match self {
            Param::Frequency => "TBF",
            Param::Amplitude => "tail amplitude",
            Param::Wavelength => "wavelength",
            Param::EnvelopeRatio => "envelope c2/c1",
            Param::Steering => "steering",
        }
    }

    /// The position in [`Param::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The name in full, for the help.
    pub fn long_name(self) -> &'static str {
        match self {
            Param::Frequency => "tail-beat frequency",
            Param::Amplitude => "tail amplitude",
            Param::Wavelength => "wavelength",
            Param::EnvelopeRatio => "envelope ratio c2/c1",
            Param::Steering => "steering",
        }
    }

    /// The key used in profiles and recordings.
    pub fn key(self) -> &'static str {
        match self {
            Param::Frequency => "frequency_hz",
            Param::Amplitude => "tail_amplitude_bl",
            Param::Wavelength => "wavelength_m",
            Param::EnvelopeRatio => "envelope_ratio",
            Param::Steering => "steering_deg",
        }
    }

    /// The value in the unit shown to the operator (degrees for steering).
    pub fn get(self, s: &SwimSettings) -> f64 {
        match self {
            Param::Frequency => s.frequency_hz,
            Param::Amplitude => s.tail_amplitude_bl,
            Param::Wavelength => s.wavelength_m,
            Param::EnvelopeRatio => s.envelope_ratio,
            Param::Steering => s.steering_rad.to_degrees(),
        }
    }

    /// Sets the value, given in the unit shown to the operator.
    pub fn set(self, s: &mut SwimSettings, v: f64) {
        match self {
            Param::Frequency => s.frequency_hz = v,
            Param::Amplitude => s.tail_amplitude_bl = v,
            Param::Wavelength => s.wavelength_m = v,
            Param::EnvelopeRatio => s.envelope_ratio = v,
            Param::Steering => s.steering_rad = v.to_radians(),
        }
    }

    /// `(low, high)` in the operator's unit, within the operator's limits: the one range that
    /// the interface's keys, profiles, presets, the fish file's default gait and the command
    /// line's flags all hold to.
    pub fn range(self, limits: &OperatorLimits) -> (f64, f64) {
        match self {
            Param::Frequency => (MIN_FREQUENCY_HZ, limits.max_frequency_hz),
            Param::Amplitude => (0.0, limits.max_tail_amplitude_bl),
            Param::Wavelength => (limits.min_wavelength_m, limits.max_wavelength_m),
            Param::EnvelopeRatio => (0.0, MAX_ENVELOPE_RATIO),
            Param::Steering => {
                let m = limits.max_steering_rad.to_degrees();
                (-m, m)
            }
        }
    }

    /// `(low, high)` in the operator's unit of what the model swims at all, beyond any operator
    /// limits (`--unlimited`, for studies): up to 20 Hz, the tail amplitude the fitted links
    /// can reach, the joint limit for the steering.
    pub fn model_range(self, fish: &Fish) -> (f64, f64) {
        match self {
            Param::Frequency => (MIN_FREQUENCY_HZ, MAX_FREQUENCY_HZ),
            Param::Amplitude => (0.0, super::gait::max_tail_amplitude_bl(fish)),
            Param::Wavelength => WAVELENGTH_RANGE_M,
            Param::EnvelopeRatio => (0.0, MAX_ENVELOPE_RATIO),
            Param::Steering => {
                let m = fish.joint_limit_rad.to_degrees();
                (-m, m)
            }
        }
    }

    /// Whether `value` lies in `(low, high)` (finite, both ends included).
    pub fn within(value: f64, (low, high): (f64, f64)) -> bool {
        value.is_finite() && value >= low && value <= high
    }

    /// How fast the applied value follows its target, in the operator's unit per second.
    pub fn ramp_rate_per_s(self) -> f64 {
        match self {
            Param::Frequency => FREQUENCY_RAMP_HZ_PER_S,
            Param::Amplitude => AMPLITUDE_RAMP_BL_PER_S,
            Param::Wavelength => WAVELENGTH_RAMP_M_PER_S,
            Param::EnvelopeRatio => ENVELOPE_RAMP_PER_S,
            Param::Steering => STEERING_RAMP_RAD_PER_S.to_degrees(),
        }
    }

    /// The interface's fine and coarse key steps, in the operator's unit.
    pub const fn steps(self) -> (f64, f64) {
        match self {
            Param::Frequency => (0.05, 0.25),
            Param::Amplitude => (0.005, 0.02),
            Param::Wavelength => (0.05, 0.25),
            Param::EnvelopeRatio => (0.02, 0.1),
            Param::Steering => (1.0, 5.0),
        }
    }

    /// The unit shown to the operator.
    pub fn unit(self) -> &'static str {
        match self {
            Param::Frequency => "Hz",
            Param::Amplitude => "BL",
            Param::Wavelength => "m",
            Param::EnvelopeRatio => "",
            Param::Steering => "deg",
        }
    }
}
