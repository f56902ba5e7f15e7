//! The fish description file (`profiles/fish-74cm.toml`): every constant of docs/model.md section 7,
//! the servo calibration of each joint, the operator's limits and parameter presets.
//!
//! Every number is read with its position so that a value that fails validation is reported as
//! `file:line:column: key = value is not allowed: what is`. Unknown keys are errors too: a typo
//! must not silently fall back to a default.

use super::checker::Checker;
use super::error::FileError;
use crate::model::fish::{Fluid, GaitParams, Link, ServoSpec, Steering};
use crate::model::gait::GaitError;
use crate::model::settings::Param;
use crate::model::{Fish, GaitKind, GaitShape, ShapeParams};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

type Num = Spanned<f64>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    name: Option<String>,
    head: RawLink,
    body: RawLink,
    tail: RawLink,
    fin: RawFin,
    water: RawWater,
    servo: RawServo,
    joints: RawJoints,
    steering: RawSteering,
    gait: RawGait,
    simulation: RawSimulation,
    limits: RawLimits,
    servo_calibration: Vec<RawCalibration>,
    #[serde(default)]
    presets: Vec<RawPreset>,
    camera: Option<RawMarkers>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMarkers {
    head_tag: Spanned<i64>,
    tail_tag: Spanned<i64>,
    tag_size_m: Num,
    head_tag_offset_m: Num,
    tail_tag_offset_m: Num,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLink {
    length_m: Num,
    mass_kg: Num,
    depth_m: Num,
    /// Optional: a uniform rod's `m l^2 / 12` when absent.
    yaw_inertia_kg_m2: Option<Num>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFin {
    span_m: Num,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWater {
    density_kg_m3: Num,
    tangential_drag_coefficient: Num,
    normal_drag_coefficient: Num,
    added_mass_scale: Option<Num>,
    lighthill_force_scale: Option<Num>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawServo {
    model: Option<String>,
    time_constant_s: Num,
    max_rate_rad_s: Num,
    stall_torque_n_m: Num,
    max_torque_n_m: Option<Num>,
    dead_time_s: Option<Num>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoints {
    limit_deg: Num,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSteering {
    time_constant_s: Num,
    heading_gain: Num,
    max_bias_deg: Num,
    fence_bias_deg: Option<Num>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGait {
    frequency_hz: Num,
    tail_amplitude_bl: Num,
    wavelength_m: Num,
    envelope_ratio: Num,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSimulation {
    dt_s: Num,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    max_frequency_hz: Num,
    max_tail_amplitude_bl: Num,
    min_wavelength_m: Num,
    max_wavelength_m: Num,
    max_steering_deg: Num,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCalibration {
    joint: Spanned<i64>,
    center_us: Num,
    us_per_rad: Num,
    min_us: Num,
    max_us: Num,
}

/// A preset as written: the four gait keys again rather than a flattened [`RawGait`], because
/// serde cannot refuse unknown keys through a flatten, and a misspelt key must be an error.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPreset {
    name: String,
    frequency_hz: Num,
    tail_amplitude_bl: Num,
    wavelength_m: Num,
    envelope_ratio: Num,
    gait: Option<Spanned<String>>,
}

/// How one joint's angle maps to the servo's pulse width.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ServoCalibration {
    /// Pulse at `q = 0`.
    pub center_us: f64,
    /// Pulse change per radian (negative for a servo mounted the other way round).
    pub us_per_rad: f64,
    /// The shortest pulse the servo may be sent (its end stop, or the mechanism's).
    pub min_us: f64,
    /// The longest pulse the servo may be sent.
    pub max_us: f64,
}

impl ServoCalibration {
    /// The pulse for `angle_rad`, clamped to the calibrated limits.
    pub fn pulse_us(&self, angle_rad: f64) -> f64 {
        (self.center_us + self.us_per_rad * angle_rad).clamp(self.min_us, self.max_us)
    }

    /// The angle a pulse drives to.
    pub fn angle_rad(&self, pulse_us: f64) -> f64 {
        (pulse_us - self.center_us) / self.us_per_rad
    }

    /// The joint range the pulse limits allow, `(lowest, highest)` angle.
    pub fn angle_range_rad(&self) -> (f64, f64) {
        let (a, b) = (self.angle_rad(self.min_us), self.angle_rad(self.max_us));
        (a.min(b), a.max(b))
    }
}

/// The fish's markers for the overhead camera: which AprilTag tag36h11 is where.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FishMarkers {
    /// The tag on the head.
    pub head_tag: u32,
    /// The tag on the tail link.
    pub tail_tag: u32,
    /// Both tags' size (the black border's width), m.
    pub tag_size_m: f64,
    /// The head tag's centre along the head from the head's centre, toward the nose (m).
    pub head_tag_offset_m: f64,
    /// The tail tag's centre along the tail link from its centre, toward the head (m).
    pub tail_tag_offset_m: f64,
}

/// A named parameter set the operator can jump to.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PresetParams {
    /// Its name, shown when the key is pressed.
    pub name: String,
    /// The four gait parameters.
    pub gait: GaitParams,
    /// The gait it swims (Lighthill or sinusoid).
    pub kind: GaitKind,
}

/// A loaded and validated fish file.
#[derive(Clone, Debug, PartialEq)]
pub struct FishFile {
    /// Where it was read from; for the built-in file, the path of the shipped copy (for
    /// messages only: nothing is ever written there).
    pub path: PathBuf,
    /// Built into the binary rather than read from disk: there is no file to write back to.
    pub builtin: bool,
    /// The text it was parsed from, verbatim (recorded with every run).
    pub text: String,
    /// `name`, for the interface and the recording.
    pub name: String,
    /// `servo.model`, for the interface.
    pub servo_model: String,
    /// The fish's physical description (docs/model.md section 7).
    pub fish: Fish,
    /// The live simulator's integration step, in seconds.
    pub dt_s: f64,
    /// Each joint's pulse calibration: joint 1 (head-body), joint 2 (body-tail).
    pub calibration: [ServoCalibration; 2],
    /// What the operator may set.
    pub limits: OperatorLimits,
    /// The parameter sets on keys 1 to 9.
    pub presets: Vec<PresetParams>,
    /// The markers the overhead camera tracks, if the fish carries them (`[camera]`).
    pub markers: Option<FishMarkers>,
}

/// The fish file shipped with the project, built in so that `robofish` runs from any directory.
pub const PROTOTYPE_TOML: &str = include_str!("../../profiles/fish-74cm.toml");
/// The shipped copy's path, for messages (the built-in file names itself by it).
pub const PROTOTYPE_PATH: &str = "profiles/fish-74cm.toml";

/// The ranges a fish file's physical constants must lie in: wide enough for any fish-sized
/// robot (a few centimetres to a few metres, grams to hundreds of kilograms), narrow enough that
/// what passes gives finite dynamics.
pub struct PhysicalRanges {
    /// A link's length.
    pub length_m: (f64, f64),
    /// A link's mass.
    pub mass_kg: (f64, f64),
    /// A link's side depth.
    pub depth_m: (f64, f64),
    /// The caudal fin's span (0: no Lighthill force).
    pub fin_span_m: (f64, f64),
    /// The water's density (0: a vacuum).
    pub density_kg_m3: (f64, f64),
    /// `C_t` and `C_n`.
    pub drag_coefficient: (f64, f64),
    /// `C_a` and `C_L`, the scales on the added mass and on Lighthill's tail force.
    pub hydro_scale: (f64, f64),
    /// The servo lag's time constant.
    pub servo_time_constant_s: (f64, f64),
    /// The servo's top speed.
    pub servo_max_rate_rad_s: (f64, f64),
    /// The servo's stall torque.
    pub stall_torque_n_m: (f64, f64),
    /// The servo's dead time (0 when the file gives none).
    pub servo_dead_time_s: (f64, f64),
    /// The steering bias's time constant.
    pub steering_time_constant_s: (f64, f64),
    /// The navigation's heading gain.
    pub heading_gain: (f64, f64),
    /// `limits.max_frequency_hz`.
    pub max_frequency_hz: (f64, f64),
    /// `limits.min_wavelength_m` and `limits.max_wavelength_m`.
    pub wavelength_m: (f64, f64),
    /// `simulation.dt_s` (further bounded by the fish's own time constants).
    pub dt_s: (f64, f64),
}

/// The physical ranges (see [`PhysicalRanges`]).
pub const PHYSICAL_RANGES: PhysicalRanges = PhysicalRanges {
    length_m: (0.02, 3.0),
    mass_kg: (0.01, 200.0),
    depth_m: (0.005, 1.5),
    fin_span_m: (0.0, 1.5),
    density_kg_m3: (0.0, 2000.0),
    drag_coefficient: (0.0, 10.0),
    hydro_scale: (0.0, 5.0),
    servo_time_constant_s: (0.001, 1.0),
    servo_max_rate_rad_s: (0.1, 100.0),
    stall_torque_n_m: (0.001, 1000.0),
    servo_dead_time_s: (0.0, 0.5),
    steering_time_constant_s: (0.01, 60.0),
    heading_gain: (0.0, 10.0),
    max_frequency_hz: (MIN_FREQUENCY_HZ, MAX_FREQUENCY_HZ),
    wavelength_m: WAVELENGTH_RANGE_M,
    dt_s: (1e-4, 0.01),
};

/// Presets reachable from the keyboard (keys 1 to 9).
pub const MAX_PRESETS: usize = 9;
pub use crate::model::settings::{
    MAX_ENVELOPE_RATIO, MAX_FREQUENCY_HZ, MIN_FREQUENCY_HZ, OperatorLimits, WAVELENGTH_RANGE_M,
};
use crate::model::time_scales::{
    STEPS_PER_TIME_CONSTANT, drag_time_scale_s, max_dt_s, max_lateral_speed_m_s,
};

impl Checker<'_> {
    fn link(&self, name: &str, raw: &RawLink) -> Result<Link, FileError> {
        let r = &PHYSICAL_RANGES;
        let length = self.within(
            &format!("{name}.length_m"),
            &raw.length_m,
            r.length_m.0,
            r.length_m.1,
            "metres",
        )?;
        let mass = self.within(
            &format!("{name}.mass_kg"),
            &raw.mass_kg,
            r.mass_kg.0,
            r.mass_kg.1,
            "kilograms",
        )?;
        let depth = self.within(
            &format!("{name}.depth_m"),
            &raw.depth_m,
            r.depth_m.0,
            r.depth_m.1,
            "metres",
        )?;
        let mut link = Link::rod(length, mass, depth);
        if let Some(j) = &raw.yaw_inertia_kg_m2 {
            // From a tenth to ten times a uniform rod's: a link is neither a point nor a dumbbell
            // of absurd reach.
            let rod = link.inertia_kg_m2;
            link.inertia_kg_m2 = self.within(
                &format!("{name}.yaw_inertia_kg_m2"),
                j,
                rod / 10.0,
                rod * 10.0,
                "kg m^2 (a tenth to ten times a uniform rod of this length and mass)",
            )?;
        }
        Ok(link)
    }

    /// A gait (the defaults or a preset) inside the file's own operator limits: what the
    /// operator could not dial in, the file may not start from either. The ranges are the
    /// parameter table's ([`Param::range`]), named here by the keys that set them.
    fn gait_within_limits(
        &self,
        prefix: &str,
        g: &RawGait,
        limits: &OperatorLimits,
    ) -> Result<GaitParams, FileError> {
        let check = |param: Param, v: &Num| {
            let (lo, hi) = param.range(limits);
            let (lo_name, hi_name) = match param {
                Param::Frequency => (None, Some("limits.max_frequency_hz")),
                Param::Amplitude => (None, Some("limits.max_tail_amplitude_bl")),
                Param::Wavelength => (
                    Some("limits.min_wavelength_m"),
                    Some("limits.max_wavelength_m"),
                ),
                Param::EnvelopeRatio | Param::Steering => (None, None),
            };
            let bound = |name: Option<&str>, x: f64| match name {
                Some(n) => format!("{n} = {x}"),
                None => x.to_string(),
            };
            let unit = match param {
                Param::Frequency => " hertz",
                Param::Amplitude => " BL",
                Param::Wavelength => " m",
                _ => "",
            };
            self.num(
                &format!("{prefix}.{}", param.key()),
                v,
                |x| Param::within(x, (lo, hi)),
                &format!(
                    "it must be from {} to {}{unit}",
                    bound(lo_name, lo),
                    bound(hi_name, hi)
                ),
            )
        };
        Ok(GaitParams {
            frequency_hz: check(Param::Frequency, &g.frequency_hz)?,
            tail_amplitude_bl: check(Param::Amplitude, &g.tail_amplitude_bl)?,
            wavelength_m: check(Param::Wavelength, &g.wavelength_m)?,
            envelope_ratio: check(Param::EnvelopeRatio, &g.envelope_ratio)?,
        })
    }

    /// The fish's physical description: links, fin, water, servo, joints, steering (its
    /// default gait is set once the limits it must lie in are known).
    fn fish(&self, raw: &RawFile) -> Result<Fish, FileError> {
        let c = self;
        let r = &PHYSICAL_RANGES;
        let links = [
            c.link("head", &raw.head)?,
            c.link("body", &raw.body)?,
            c.link("tail", &raw.tail)?,
        ];
        let fluid = c.water(&raw.water)?;
        let servo = c.servo(&raw.servo)?;
        let limit_deg = c.num(
            "joints.limit_deg",
            &raw.joints.limit_deg,
            |x| x > 0.0 && x <= 90.0,
            "it must be more than 0 and at most 90 degrees",
        )?;
        let steering = c.steering(&raw.steering, limit_deg)?;
        Ok(Fish {
            links,
            fin_span_m: c.within(
                "fin.span_m",
                &raw.fin.span_m,
                r.fin_span_m.0,
                r.fin_span_m.1,
                "metres",
            )?,
            fluid,
            servo,
            joint_limit_rad: limit_deg.to_radians(),
            steering,
            default_gait: GaitParams {
                frequency_hz: 1.0,
                tail_amplitude_bl: 0.0,
                wavelength_m: 1.0,
                envelope_ratio: 0.0,
            },
        })
    }

    fn water(&self, w: &RawWater) -> Result<Fluid, FileError> {
        let (c, r) = (self, &PHYSICAL_RANGES);
        let drag = |key: &str, v: &Num| {
            c.within(
                key,
                v,
                r.drag_coefficient.0,
                r.drag_coefficient.1,
                "(dimensionless)",
            )
        };
        // Absent: the theory's own value, 1.
        let scale = |key: &str, v: &Option<Num>| match v {
            None => Ok(1.0),
            Some(v) => c.within(
                key,
                v,
                r.hydro_scale.0,
                r.hydro_scale.1,
                "(dimensionless; 1 is the theory's value)",
            ),
        };
        Ok(Fluid {
            density_kg_m3: c.within(
                "water.density_kg_m3",
                &w.density_kg_m3,
                r.density_kg_m3.0,
                r.density_kg_m3.1,
                "kg/m^3 (0 is a vacuum)",
            )?,
            tangential_drag: drag(
                "water.tangential_drag_coefficient",
                &w.tangential_drag_coefficient,
            )?,
            normal_drag: drag("water.normal_drag_coefficient", &w.normal_drag_coefficient)?,
            added_mass_scale: scale("water.added_mass_scale", &w.added_mass_scale)?,
            lighthill_scale: scale("water.lighthill_force_scale", &w.lighthill_force_scale)?,
        })
    }

    fn servo(&self, s: &RawServo) -> Result<ServoSpec, FileError> {
        let (c, r) = (self, &PHYSICAL_RANGES);
        Ok(ServoSpec {
            time_constant_s: c.within(
                "servo.time_constant_s",
                &s.time_constant_s,
                r.servo_time_constant_s.0,
                r.servo_time_constant_s.1,
                "seconds",
            )?,
            max_rate_rad_s: c.within(
                "servo.max_rate_rad_s",
                &s.max_rate_rad_s,
                r.servo_max_rate_rad_s.0,
                r.servo_max_rate_rad_s.1,
                "rad/s",
            )?,
            stall_torque_n_m: c.within(
                "servo.stall_torque_n_m",
                &s.stall_torque_n_m,
                r.stall_torque_n_m.0,
                r.stall_torque_n_m.1,
                "N m",
            )?,
            max_torque_n_m: s
                .max_torque_n_m
                .as_ref()
                .map(|t| {
                    c.within(
                        "servo.max_torque_n_m",
                        t,
                        r.stall_torque_n_m.0,
                        r.stall_torque_n_m.1,
                        "N m",
                    )
                })
                .transpose()?,
            dead_time_s: match &s.dead_time_s {
                None => 0.0,
                Some(t) => c.within(
                    "servo.dead_time_s",
                    t,
                    r.servo_dead_time_s.0,
                    r.servo_dead_time_s.1,
                    "seconds",
                )?,
            },
        })
    }

    fn steering(&self, st: &RawSteering, limit_deg: f64) -> Result<Steering, FileError> {
        let (c, r) = (self, &PHYSICAL_RANGES);
        let max_bias_rad = c
            .num(
                "steering.max_bias_deg",
                &st.max_bias_deg,
                |x| (0.0..=limit_deg).contains(&x),
                &format!("it must be from 0 to the joint limit, {limit_deg} degrees"),
            )?
            .to_radians();
        Ok(Steering {
            time_constant_s: c.within(
                "steering.time_constant_s",
                &st.time_constant_s,
                r.steering_time_constant_s.0,
                r.steering_time_constant_s.1,
                "seconds",
            )?,
            heading_gain: c.within(
                "steering.heading_gain",
                &st.heading_gain,
                r.heading_gain.0,
                r.heading_gain.1,
                "rad of bias per rad of heading error",
            )?,
            max_bias_rad,
            fence_bias_rad: match &st.fence_bias_deg {
                None => max_bias_rad,
                Some(v) => c
                    .num(
                        "steering.fence_bias_deg",
                        v,
                        |x| x >= max_bias_rad.to_degrees() - 1e-9 && x <= limit_deg,
                        &format!(
                            "it must be from steering.max_bias_deg ({}) to the joint limit, \
                             {limit_deg} degrees",
                            max_bias_rad.to_degrees()
                        ),
                    )?
                    .to_radians(),
            },
        })
    }

    /// `simulation.dt_s`: within the simulator's range and a tenth of the time constants.
    fn step(&self, raw: &RawSimulation, fish: &Fish) -> Result<f64, FileError> {
        let (c, r) = (self, &PHYSICAL_RANGES);
        let max_dt = max_dt_s(fish);
        c.num(
            "simulation.dt_s",
            &raw.dt_s,
            |x| (r.dt_s.0..=r.dt_s.1.min(max_dt)).contains(&x),
            &format!(
                "it must be from {} to {} seconds, and at most a tenth of the servo's and the \
                 steering's time constants and of the motor's (joint inertia times no-load \
                 speed over stall torque) ({} s here)",
                r.dt_s.0, r.dt_s.1, max_dt
            ),
        )
    }

    /// The operator's limits, within the physical ranges and the joint limit.
    fn limits(&self, l: &RawLimits, fish: &Fish) -> Result<OperatorLimits, FileError> {
        let (c, r) = (self, &PHYSICAL_RANGES);
        let (path, text) = (self.path, self.text);
        let limit_deg = fish.joint_limit_rad.to_degrees();
        let limits = OperatorLimits {
            max_frequency_hz: c.within(
                "limits.max_frequency_hz",
                &l.max_frequency_hz,
                r.max_frequency_hz.0,
                r.max_frequency_hz.1,
                "hertz",
            )?,
            max_tail_amplitude_bl: c.num(
                "limits.max_tail_amplitude_bl",
                &l.max_tail_amplitude_bl,
                |x| x > 0.0 && x < crate::model::gait::max_tail_amplitude_bl(fish),
                "it must be more than 0 and less than the fitted links' share of the body",
            )?,
            min_wavelength_m: c.within(
                "limits.min_wavelength_m",
                &l.min_wavelength_m,
                r.wavelength_m.0,
                r.wavelength_m.1,
                "metres",
            )?,
            max_wavelength_m: c.within(
                "limits.max_wavelength_m",
                &l.max_wavelength_m,
                r.wavelength_m.0,
                r.wavelength_m.1,
                "metres",
            )?,
            max_steering_rad: c
                .num(
                    "limits.max_steering_deg",
                    &l.max_steering_deg,
                    |x| x >= 0.0 && x <= limit_deg,
                    &format!("it must be from 0 to the joint limit, {limit_deg} degrees"),
                )?
                .to_radians(),
        };
        if limits.min_wavelength_m > limits.max_wavelength_m {
            return Err(FileError::invalid(
                path,
                text,
                l.min_wavelength_m.span(),
                "limits.min_wavelength_m",
                limits.min_wavelength_m,
                format!(
                    "it must not exceed limits.max_wavelength_m = {}",
                    limits.max_wavelength_m
                ),
            ));
        }
        Ok(limits)
    }

    /// The step must also resolve each link's sideways motion in the water at the fastest
    /// tail speed the limits allow (docs/model.md section 7).
    fn step_follows_the_water(
        &self,
        raw: &RawSimulation,
        dt_s: f64,
        fish: &Fish,
        limits: &OperatorLimits,
    ) -> Result<(), FileError> {
        let (path, text) = (self.path, self.text);
        let (link, scale_s) = drag_time_scale_s(fish, max_lateral_speed_m_s(fish, limits));
        if dt_s > scale_s / STEPS_PER_TIME_CONSTANT {
            return Err(FileError::invalid(
                path,
                text,
                raw.dt_s.span(),
                "simulation.dt_s",
                super::error::number(dt_s),
                format!(
                    "the {} link's sideways motion has a time scale of {} s (its mass and added \
                     mass over its drag at the fastest tail speed the limits allow), and the \
                     step must be at most a tenth of it; check that link's mass, length and \
                     depth, or lower the limits",
                    ["head", "body", "tail"][link],
                    super::error::number(scale_s)
                ),
            ));
        }
        Ok(())
    }

    /// A gait's wave must be one the chord fit follows.
    fn swimmable(
        &self,
        key: &str,
        raw: &RawGait,
        gait: GaitParams,
        fish: &Fish,
    ) -> Result<(), FileError> {
        let shape = ShapeParams {
            tail_amplitude_bl: gait.tail_amplitude_bl,
            wavelength_m: gait.wavelength_m,
            envelope_ratio: gait.envelope_ratio,
            gait: GaitKind::Lighthill,
        };
        GaitShape::new(fish, shape)
            .map(|_| ())
            .map_err(|e| self.shape_error(key, raw, e))
    }

    /// `[camera]`: two different tags, of a size and at offsets that fit on their links.
    fn markers(&self, m: &RawMarkers, fish: &Fish) -> Result<FishMarkers, FileError> {
        let tag = |key: &str, v: &Spanned<i64>| -> Result<u32, FileError> {
            let id = *v.get_ref();
            if (0..587).contains(&id) {
                Ok(id as u32)
            } else {
                Err(FileError::invalid(
                    self.path,
                    self.text,
                    v.span(),
                    format!("camera.{key}"),
                    id,
                    "it must be a tag36h11 id, from 0 to 586",
                ))
            }
        };
        let head_tag = tag("head_tag", &m.head_tag)?;
        let tail_tag = tag("tail_tag", &m.tail_tag)?;
        if head_tag == tail_tag {
            return Err(FileError::invalid(
                self.path,
                self.text,
                m.tail_tag.span(),
                "camera.tail_tag",
                tail_tag,
                "it must be another tag than camera.head_tag: the two are told apart by id",
            ));
        }
        let tag_size_m = self.within("camera.tag_size_m", &m.tag_size_m, 0.005, 0.5, "m")?;
        let offset = |key: &str, v: &Num, link: usize| {
            let half = fish.links[link].length_m / 2.0;
            self.within(
                &format!("camera.{key}"),
                v,
                -half,
                half,
                "m (within the link)",
            )
        };
        Ok(FishMarkers {
            head_tag,
            tail_tag,
            tag_size_m,
            head_tag_offset_m: offset("head_tag_offset_m", &m.head_tag_offset_m, 0)?,
            tail_tag_offset_m: offset("tail_tag_offset_m", &m.tail_tag_offset_m, 2)?,
        })
    }

    /// The presets (keys 1 to 9): each a gait within the limits that the chord fit follows.
    fn presets(
        &self,
        raw: &[RawPreset],
        fish: &Fish,
        limits: &OperatorLimits,
    ) -> Result<Vec<PresetParams>, FileError> {
        let (c, path, text) = (self, self.path, self.text);
        // Only nine presets can be reached (keys 1 to 9); more is a mistake, and refusing it
        // keeps validation short whatever the file holds.
        if let Some(extra) = raw.get(MAX_PRESETS) {
            return Err(FileError::invalid(
                path,
                text,
                extra.frequency_hz.span(),
                format!("presets[{MAX_PRESETS}]"),
                format!("{} presets", raw.len()),
                format!("a fish file holds at most {MAX_PRESETS} presets, one per key 1 to 9"),
            ));
        }
        raw.iter()
            .enumerate()
            .map(|(i, p)| {
                let key = format!("presets[{i}]");
                let raw_gait = RawGait {
                    frequency_hz: p.frequency_hz.clone(),
                    tail_amplitude_bl: p.tail_amplitude_bl.clone(),
                    wavelength_m: p.wavelength_m.clone(),
                    envelope_ratio: p.envelope_ratio.clone(),
                };
                let gait = c.gait_within_limits(&key, &raw_gait, limits)?;
                c.swimmable(&key, &raw_gait, gait, fish)?;
                let kind = match &p.gait {
                    None => GaitKind::Lighthill,
                    Some(s) => s.get_ref().parse().map_err(|_| {
                        FileError::invalid(
                            path,
                            text,
                            s.span(),
                            format!("{key}.gait"),
                            format!("\"{}\"", s.get_ref()),
                            "it must be \"lighthill\" or \"sinusoid\"",
                        )
                    })?,
                };
                Ok(PresetParams {
                    name: p.name.clone(),
                    gait,
                    kind,
                })
            })
            .collect::<Result<Vec<_>, FileError>>()
    }

    fn shape_error(&self, key_prefix: &str, raw: &RawGait, e: GaitError) -> FileError {
        let (key, v) = match e {
            GaitError::Wavelength(_) => ("wavelength_m", &raw.wavelength_m),
            GaitError::EnvelopeRatio(_) => ("envelope_ratio", &raw.envelope_ratio),
            _ => ("tail_amplitude_bl", &raw.tail_amplitude_bl),
        };
        FileError::invalid(
            self.path,
            self.text,
            v.span(),
            format!("{key_prefix}.{key}"),
            v.get_ref(),
            e.to_string(),
        )
    }
}

impl FishFile {
    /// Reads and validates a fish file.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let text = super::read::read_text(path)?;
        Self::parse(path, &text)
    }

    /// The prototype's file as shipped.
    pub fn prototype() -> Self {
        let mut file = Self::parse(Path::new(PROTOTYPE_PATH), PROTOTYPE_TOML)
            .expect("the shipped fish file is valid (tested)");
        file.builtin = true;
        file
    }

    /// Validates `text`, the content of `path` (used in messages only).
    pub fn parse(path: &Path, text: &str) -> Result<Self, FileError> {
        let raw: RawFile = toml::from_str(text).map_err(|e| FileError::syntax(path, text, &e))?;
        let c = Checker { path, text };
        let mut fish = c.fish(&raw)?;
        let dt_s = c.step(&raw.simulation, &fish)?;
        let limits = c.limits(&raw.limits, &fish)?;
        c.step_follows_the_water(&raw.simulation, dt_s, &fish, &limits)?;
        let default_gait = c.gait_within_limits("gait", &raw.gait, &limits)?;
        fish.default_gait = default_gait;
        c.swimmable("gait", &raw.gait, default_gait, &fish)?;
        let calibration = Self::calibration(&c, &raw.servo_calibration, text, path)?;
        let presets = c.presets(&raw.presets, &fish, &limits)?;
        let markers = raw
            .camera
            .as_ref()
            .map(|m| c.markers(m, &fish))
            .transpose()?;
        Ok(Self {
            path: path.to_path_buf(),
            builtin: false,
            text: text.to_string(),
            name: raw.name.unwrap_or_else(|| "unnamed fish".into()),
            servo_model: raw
                .servo
                .model
                .unwrap_or_else(|| "unspecified servo".into()),
            fish,
            dt_s,
            calibration,
            limits,
            presets,
            markers,
        })
    }

    fn calibration(
        c: &Checker<'_>,
        raw: &[RawCalibration],
        text: &str,
        path: &Path,
    ) -> Result<[ServoCalibration; 2], FileError> {
        let mut out: [Option<ServoCalibration>; 2] = [None, None];
        use crate::protocol::{SERVO_PULSE_MAX_US, SERVO_PULSE_MIN_US};
        const PULSE_RANGE: std::ops::RangeInclusive<f64> = SERVO_PULSE_MIN_US..=SERVO_PULSE_MAX_US;
        for (i, r) in raw.iter().enumerate() {
            let key = |k: &str| format!("servo_calibration[{i}].{k}");
            let joint = *r.joint.get_ref();
            if !(1..=2).contains(&joint) || out[(joint - 1) as usize].is_some() {
                return Err(FileError::invalid(
                    path,
                    text,
                    r.joint.span(),
                    key("joint"),
                    joint,
                    "it must be 1 (head-body) or 2 (body-tail), each given once",
                ));
            }
            let pulse = |k: &str, v: &Num| {
                c.num(
                    &key(k),
                    v,
                    |x| PULSE_RANGE.contains(&x),
                    &format!("it must be from {SERVO_PULSE_MIN_US} to {SERVO_PULSE_MAX_US} us"),
                )
            };
            let min = pulse("min_us", &r.min_us)?;
            let max = pulse("max_us", &r.max_us)?;
            if min >= max {
                return Err(FileError::invalid(
                    path,
                    text,
                    r.min_us.span(),
                    key("min_us"),
                    min,
                    format!("it must be below max_us = {max}"),
                ));
            }
            let center = c.num(
                &key("center_us"),
                &r.center_us,
                |x| x > min && x < max,
                &format!("it must lie strictly between min_us = {min} and max_us = {max}"),
            )?;
            let per_rad = c.num(
                &key("us_per_rad"),
                &r.us_per_rad,
                |x| x.abs() >= 50.0 && x.abs() <= 5000.0,
                "its size must be from 50 to 5000 us per radian (negative for a reversed servo)",
            )?;
            out[(joint - 1) as usize] = Some(ServoCalibration {
                center_us: center,
                us_per_rad: per_rad,
                min_us: min,
                max_us: max,
            });
        }
        match out {
            [Some(a), Some(b)] => Ok([a, b]),
            _ => Err(FileError::Invalid {
                path: path.to_path_buf(),
                line: 1,
                column: 1,
                key: "servo_calibration".into(),
                value: format!("{} entries", raw.len()),
                allowed: "it needs one [[servo_calibration]] table for joint 1 and one for joint 2"
                    .into(),
            }),
        }
    }

    /// The parameters the operator starts with, as a named preset.
    pub fn default_preset(&self) -> PresetParams {
        PresetParams {
            name: "defaults".into(),
            gait: self.fish.default_gait,
            kind: GaitKind::Lighthill,
        }
    }
}

/// The fish file's text with each joint's `[[servo_calibration]]` values replaced, everything
/// else (comments, order, the other tables) kept: edited with `toml_edit`, which keeps a
/// document's formatting. The result is validated before it is returned, so a calibration that
/// the file would refuse never reaches the disk.
pub fn with_calibration(
    path: &Path,
    text: &str,
    calibration: &[ServoCalibration; 2],
) -> Result<String, FileError> {
    let syntax = |message: String| FileError::Invalid {
        path: path.to_path_buf(),
        line: 1,
        column: 1,
        key: "servo_calibration".into(),
        value: "the file".into(),
        allowed: message,
    };
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| syntax(e.to_string()))?;
    let tables = doc
        .get_mut("servo_calibration")
        .and_then(toml_edit::Item::as_array_of_tables_mut)
        .ok_or_else(|| syntax("it needs its [[servo_calibration]] tables".into()))?;
    for table in tables.iter_mut() {
        let Some(joint) = table.get("joint").and_then(toml_edit::Item::as_integer) else {
            continue;
        };
        let Some(c) = usize::try_from(joint)
            .ok()
            .filter(|j| (1..=2).contains(j))
            .map(|j| calibration[j - 1])
        else {
            continue;
        };
        for (key, v) in [
            ("center_us", c.center_us),
            ("min_us", c.min_us),
            ("max_us", c.max_us),
        ] {
            // The value changes, its comment and spacing stay.
            if let Some(item) = table.get_mut(key).and_then(toml_edit::Item::as_value_mut) {
                let decor = item.decor().clone();
                *item = toml_edit::Value::from(v.round() as i64);
                *item.decor_mut() = decor;
            }
        }
    }
    let new_text = doc.to_string();
    FishFile::parse(path, &new_text)?;
    Ok(new_text)
}

#[cfg(test)]
mod calibration_tests {
    use super::*;

    #[test]
    fn calibration_is_written_in_place_and_the_rest_kept() {
        let mut cal = FishFile::prototype().calibration;
        cal[1].center_us = 1520.0;
        cal[1].min_us = 1010.0;
        cal[0].max_us = 1990.0;
        let path = Path::new(PROTOTYPE_PATH);
        let text = with_calibration(path, PROTOTYPE_TOML, &cal).unwrap();
        let file = FishFile::parse(path, &text).unwrap();
        assert_eq!(file.calibration[1].center_us, 1520.0);
        assert_eq!(file.calibration[1].min_us, 1010.0);
        assert_eq!(file.calibration[0].max_us, 1990.0);
        assert_eq!(file.calibration[0].min_us, 900.0);
        assert!(text.contains("# head-body") && text.contains("HS-5646WP: about 0.105"));
        assert_eq!(text.lines().count(), PROTOTYPE_TOML.lines().count());
        // A centre outside the limits is refused, not written.
        cal[0].center_us = 2500.0;
        assert!(with_calibration(path, PROTOTYPE_TOML, &cal).is_err());
    }
}
