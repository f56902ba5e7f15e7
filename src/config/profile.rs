//! Gait profiles: timed schedules of operator parameters, in TOML (documented in
//! `docs/profiles.md`). Parsing validates everything a playback relies on, so nothing starts
//! moving on a file that failed: times that never go backwards, known keys, known gaits, values
//! inside the fish's limits and waves the chord fit can follow. A profile may also hand the
//! steering to the camera's closed loop (docs/navigation.md): a heading to hold, or its route
//! of waypoints on the tank's floor.

use super::error::FileError;
use super::fish_file::OperatorLimits;
use crate::model::{Fish, GaitKind, GaitShape};
use crate::model::{Param, SwimSettings};
use serde::Deserialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use toml::Spanned;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
/// How a parameter moves between two keyframes that set it.
pub enum Interpolation {
    /// Each value holds until the next keyframe that sets it.
    #[default]
    Hold,
    /// Values move linearly between the keyframes that set them (the gait always holds).
    Linear,
}

/// Who steers from a keyframe on: the profile's own `steering_deg`, or the camera's closed
/// loop on the measured fish.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub enum GuidanceCue {
    /// The profile steers (its `steering_deg`), the loop stands by.
    Manual,
    /// The loop holds this heading (degrees as written, on the tank's floor, from its X axis
    /// toward its Y axis), or the measured one when `None`.
    Hold(Option<f64>),
    /// The loop swims the profile's route.
    Route,
}

impl GuidanceCue {
    /// Whether the loop steers (and the profile's own steering stands aside).
    pub fn loop_steers(self) -> bool {
        !matches!(self, GuidanceCue::Manual)
    }
}

/// The most waypoints a route may have.
pub const MAX_WAYPOINTS: usize = 1000;

/// How far a waypoint may be from the floor's origin (m): no tank is larger.
pub const MAX_WAYPOINT_M: f64 = 1000.0;

/// One point of the schedule; a parameter it does not name keeps its value.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Keyframe {
    /// When, in profile time (seconds from the start).
    pub time_s: f64,
    /// The value of each parameter it names (operator units), in [`Param::ALL`] order.
    values: [Option<f64>; 5],
    /// The gait from this keyframe on, if it sets one.
    pub gait: Option<GaitKind>,
    /// Who steers from this keyframe on, if it says.
    pub guidance: Option<GuidanceCue>,
}

impl Keyframe {
    /// A keyframe at `time_s` that names nothing yet.
    pub fn at(time_s: f64) -> Self {
        Self {
            time_s,
            ..Self::default()
        }
    }

    /// The value it sets for `p`, if any.
    pub fn get(&self, p: Param) -> Option<f64> {
        self.values[p.index()]
    }

    /// Sets `p` to `v`.
    pub fn set(&mut self, p: Param, v: f64) {
        self.values[p.index()] = Some(v);
    }
}

#[derive(Clone, Debug, PartialEq)]
/// A gait profile: a timed schedule of operator parameters (docs/profiles.md).
pub struct Profile {
    /// Its name, shown while it plays.
    pub name: String,
    /// What it is for.
    pub description: String,
    /// The fish file it was made for, if it says.
    pub fish: Option<PathBuf>,
    /// Hold each value until the next keyframe, or move linearly.
    pub interpolation: Interpolation,
    /// Start again at the end.
    pub looped: bool,
    /// The keyframes, in time order.
    pub keyframes: Vec<Keyframe>,
    /// The waypoints the closed loop swims (`guidance = "route"`, or `G`), in tank metres on
    /// the camera's floor; empty if the profile has none.
    pub route_m: Vec<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRoute {
    waypoints_m: Spanned<Vec<Spanned<Vec<Spanned<f64>>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProfile {
    name: String,
    #[serde(default)]
    description: String,
    fish: Option<String>,
    interpolation: Option<Spanned<String>>,
    #[serde(default, rename = "loop")]
    looped: bool,
    #[serde(rename = "keyframe")]
    keyframes: Vec<RawKeyframe>,
    route: Option<RawRoute>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawKeyframe {
    time_s: Spanned<f64>,
    frequency_hz: Option<Spanned<f64>>,
    tail_amplitude_bl: Option<Spanned<f64>>,
    wavelength_m: Option<Spanned<f64>>,
    envelope_ratio: Option<Spanned<f64>>,
    steering_deg: Option<Spanned<f64>>,
    gait: Option<Spanned<String>>,
    guidance: Option<Spanned<String>>,
    heading_deg: Option<Spanned<f64>>,
}

impl Profile {
    /// Reads and validates the profile at `path` against the fish and its limits.
    pub fn load(path: &Path, fish: &Fish, limits: &OperatorLimits) -> Result<Self, FileError> {
        let text = super::read::read_text(path)?;
        Self::parse(path, &text, fish, limits)
    }

    /// Validates `text`, the content of `path` (used in messages only), against the fish and its limits.
    pub fn parse(
        path: &Path,
        text: &str,
        fish: &Fish,
        limits: &OperatorLimits,
    ) -> Result<Self, FileError> {
        let raw: RawProfile =
            toml::from_str(text).map_err(|e| FileError::syntax(path, text, &e))?;
        let invalid = |span, key: String, value: String, allowed: String| {
            FileError::invalid(path, text, span, key, value, allowed)
        };
        let interpolation = match &raw.interpolation {
            None => Interpolation::Hold,
            Some(s) => match s.get_ref().as_str() {
                "hold" => Interpolation::Hold,
                "linear" => Interpolation::Linear,
                other => {
                    return Err(invalid(
                        s.span(),
                        "interpolation".into(),
                        format!("\"{other}\""),
                        "it must be \"hold\" or \"linear\"".into(),
                    ));
                }
            },
        };
        if raw.keyframes.is_empty() {
            return Err(FileError::Invalid {
                path: path.to_path_buf(),
                line: 1,
                column: 1,
                key: "keyframe".into(),
                value: "none".into(),
                allowed: "a profile needs at least one [[keyframe]]".into(),
            });
        }
        let route_m = match &raw.route {
            Some(r) => parse_route(r, &invalid)?,
            None => vec![],
        };
        let mut keyframes = vec![];
        let mut previous_time = f64::NEG_INFINITY;
        for (i, k) in raw.keyframes.iter().enumerate() {
            let key = |name: &str| format!("keyframe[{i}].{name}");
            let t = *k.time_s.get_ref();
            if !(t.is_finite() && t >= 0.0) {
                return Err(invalid(
                    k.time_s.span(),
                    key("time_s"),
                    t.to_string(),
                    "it must be a number of seconds, at least 0".into(),
                ));
            }
            if t < previous_time {
                return Err(invalid(
                    k.time_s.span(),
                    key("time_s"),
                    t.to_string(),
                    format!(
                        "times must not go backwards: the keyframe before is at {previous_time} s"
                    ),
                ));
            }
            previous_time = t;
            let mut frame = Keyframe::at(t);
            let fields = [
                (Param::Frequency, &k.frequency_hz),
                (Param::Amplitude, &k.tail_amplitude_bl),
                (Param::Wavelength, &k.wavelength_m),
                (Param::EnvelopeRatio, &k.envelope_ratio),
                (Param::Steering, &k.steering_deg),
            ];
            for (param, value) in fields {
                let Some(v) = value else { continue };
                let x = *v.get_ref();
                let (lo, hi) = param.range(limits);
                if !(x.is_finite() && x >= lo && x <= hi) {
                    return Err(invalid(
                        v.span(),
                        key(param.key()),
                        x.to_string(),
                        format!(
                            "it must be from {lo} to {hi} {} (the fish's limits)",
                            param.unit()
                        )
                        .trim_end()
                        .to_string(),
                    ));
                }
                frame.set(param, x);
            }
            if let Some(g) = &k.gait {
                frame.gait = Some(g.get_ref().parse().map_err(|_| {
                    invalid(
                        g.span(),
                        key("gait"),
                        format!("\"{}\"", g.get_ref()),
                        "it must be \"lighthill\" or \"sinusoid\"".into(),
                    )
                })?);
            }
            frame.guidance = parse_cue(k, &key, !route_m.is_empty(), &invalid)?;
            keyframes.push(frame);
        }
        let profile = Self {
            name: raw.name,
            description: raw.description,
            fish: raw.fish.map(PathBuf::from),
            interpolation,
            looped: raw.looped,
            keyframes,
            route_m,
        };
        // Every keyframe's parameters, resolved from the fish's defaults, must be a wave the
        // chord fit can follow (linear interpolation between two such waves stays one: the wave
        // only gets steeper with amplitude and shorter wavelengths). One pass, each shape checked
        // once: a long recorded profile mostly repeats the same few shapes.
        let base = SwimSettings::defaults(fish);
        let schedule = Schedule::new(&profile);
        let mut checked = std::collections::HashSet::new();
        for (i, k) in profile.keyframes.iter().enumerate() {
            let shape = schedule.at(k.time_s, &base).shape();
            if !checked.insert(shape.bits()) {
                continue;
            }
            if let Err(e) = GaitShape::new(fish, shape) {
                let span = raw.keyframes[i].time_s.span();
                return Err(invalid(
                    span,
                    format!("keyframe[{i}]"),
                    format!("at {} s", k.time_s),
                    e.to_string(),
                ));
            }
        }
        Ok(profile)
    }

    /// Where the fish file the profile names is: relative to the profile's own directory (so a
    /// profile plays from anywhere), or as written when absolute.
    pub fn fish_path_from(profile_path: &Path, named: &Path) -> PathBuf {
        if named.is_absolute() {
            named.to_path_buf()
        } else {
            profile_path
                .parent()
                .unwrap_or_else(|| Path::new(""))
                .join(named)
        }
    }

    /// The time of the last keyframe.
    pub fn duration_s(&self) -> f64 {
        self.keyframes.last().map_or(0.0, |k| k.time_s)
    }

    /// The parameters at `time_s` into the profile, starting from `base` for anything the
    /// profile has not set yet. (Builds the [`Schedule`] each call: a playback keeps one.)
    pub fn settings_at(&self, time_s: f64, base: &SwimSettings) -> SwimSettings {
        Schedule::new(self).at(time_s, base)
    }

    /// The profile as TOML, in the documented format (strings quoted and escaped as TOML, not
    /// as Rust, so any name survives a round trip).
    pub fn to_toml(&self) -> String {
        let string = |v: &str| toml::Value::String(v.to_string()).to_string();
        let float = |v: f64| toml::Value::Float(v).to_string();
        let mut o = String::new();
        let _ = writeln!(o, "name = {}", string(&self.name));
        let _ = writeln!(o, "description = {}", string(&self.description));
        if let Some(f) = &self.fish {
            let _ = writeln!(o, "fish = {}", string(&f.display().to_string()));
        }
        let interp = match self.interpolation {
            Interpolation::Hold => "hold",
            Interpolation::Linear => "linear",
        };
        let _ = writeln!(o, "interpolation = \"{interp}\"\nloop = {}", self.looped);
        if !self.route_m.is_empty() {
            let points: Vec<String> = self
                .route_m
                .iter()
                .map(|[x, y]| format!("[{}, {}]", float(*x), float(*y)))
                .collect();
            let _ = writeln!(o, "\n[route]\nwaypoints_m = [{}]", points.join(", "));
        }
        for k in &self.keyframes {
            let _ = writeln!(o, "\n[[keyframe]]\ntime_s = {}", float(k.time_s));
            for p in Param::ALL {
                if let Some(v) = k.get(p) {
                    let _ = writeln!(o, "{} = {}", p.key(), float(v));
                }
            }
            if let Some(g) = k.gait {
                let _ = writeln!(o, "gait = \"{g}\"");
            }
            match k.guidance {
                None => {}
                Some(GuidanceCue::Manual) => {
                    let _ = writeln!(o, "guidance = \"manual\"");
                }
                Some(GuidanceCue::Hold(None)) => {
                    let _ = writeln!(o, "guidance = \"hold\"");
                }
                Some(GuidanceCue::Hold(Some(h))) => {
                    let _ = writeln!(o, "heading_deg = {}", float(h));
                }
                Some(GuidanceCue::Route) => {
                    let _ = writeln!(o, "guidance = \"route\"");
                }
            }
        }
        o
    }

    /// Whether any keyframe hands the steering to the camera's closed loop.
    pub fn uses_the_loop(&self) -> Option<usize> {
        self.keyframes
            .iter()
            .position(|k| k.guidance.is_some_and(GuidanceCue::loop_steers))
    }
}

type Invalid<'a> = dyn Fn(std::ops::Range<usize>, String, String, String) -> FileError + 'a;

/// `[route] waypoints_m = [[x, y], ...]`: at least one waypoint, each two finite numbers of
/// tank metres.
fn parse_route(raw: &RawRoute, invalid: &Invalid) -> Result<Vec<[f64; 2]>, FileError> {
    let points = raw.waypoints_m.get_ref();
    if points.is_empty() || points.len() > MAX_WAYPOINTS {
        return Err(invalid(
            raw.waypoints_m.span(),
            "route.waypoints_m".into(),
            format!("{} waypoints", points.len()),
            format!("a route has 1 to {MAX_WAYPOINTS} waypoints, each [x, y] in tank metres"),
        ));
    }
    let mut route = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let xy: Vec<f64> = p.get_ref().iter().map(|v| *v.get_ref()).collect();
        let written = format!(
            "[{}]",
            xy.iter().map(f64::to_string).collect::<Vec<_>>().join(", ")
        );
        let fits = xy.len() == 2
            && xy
                .iter()
                .all(|v| v.is_finite() && v.abs() <= MAX_WAYPOINT_M);
        if !fits {
            return Err(invalid(
                p.span(),
                format!("route.waypoints_m[{i}]"),
                written,
                format!(
                    "a waypoint is [x, y]: two numbers of tank metres, each within \
                     {MAX_WAYPOINT_M} m of the floor's origin"
                ),
            ));
        }
        route.push([xy[0], xy[1]]);
    }
    Ok(route)
}

/// A keyframe's `guidance` and `heading_deg`.
fn parse_cue(
    k: &RawKeyframe,
    key: &dyn Fn(&str) -> String,
    has_route: bool,
    invalid: &Invalid,
) -> Result<Option<GuidanceCue>, FileError> {
    let heading = match &k.heading_deg {
        None => None,
        Some(h) => {
            let x = *h.get_ref();
            if !(x.is_finite() && (-360.0..=360.0).contains(&x)) {
                return Err(invalid(
                    h.span(),
                    key("heading_deg"),
                    x.to_string(),
                    "it must be from -360 to 360 degrees (on the tank's floor, from its X axis \
                     toward its Y axis)"
                        .into(),
                ));
            }
            Some(x)
        }
    };
    let cue = match &k.guidance {
        None => match heading {
            None => return Ok(None),
            Some(h) => GuidanceCue::Hold(Some(h)),
        },
        Some(g) => {
            let cue = match g.get_ref().as_str() {
                "manual" => GuidanceCue::Manual,
                "hold" => GuidanceCue::Hold(heading),
                "route" => GuidanceCue::Route,
                other => {
                    return Err(invalid(
                        g.span(),
                        key("guidance"),
                        format!("\"{other}\""),
                        "it must be \"manual\", \"hold\" or \"route\"".into(),
                    ));
                }
            };
            if let Some(h) = &k.heading_deg
                && !matches!(cue, GuidanceCue::Hold(_))
            {
                return Err(invalid(
                    h.span(),
                    key("heading_deg"),
                    format!("{} with guidance = \"{}\"", h.get_ref(), g.get_ref()),
                    "a heading to hold goes with guidance = \"hold\", or alone".into(),
                ));
            }
            if cue == GuidanceCue::Route && !has_route {
                return Err(invalid(
                    g.span(),
                    key("guidance"),
                    "\"route\"".into(),
                    "the profile has no route: add [route] waypoints_m = [[x, y], ...] in \
                     tank metres"
                        .into(),
                ));
            }
            cue
        }
    };
    if cue.loop_steers()
        && let Some(s) = &k.steering_deg
    {
        return Err(invalid(
            s.span(),
            key("steering_deg"),
            s.get_ref().to_string(),
            "the closed loop steers from this keyframe on (its guidance or heading_deg): leave \
             steering_deg out"
                .into(),
        ));
    }
    Ok(Some(cue))
}

/// A profile's keyframes sorted into one track per parameter, so that the parameters at any
/// time are found by binary search: a playback asks every tick, and validation once per
/// keyframe, and neither may grow with the square of a long profile.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// `(time, value)` of the keyframes that set each parameter, in [`Param::ALL`] order.
    tracks: [Vec<(f64, f64)>; 5],
    gaits: Vec<(f64, GaitKind)>,
    /// `(time, keyframe index, cue)` of the keyframes that say who steers.
    cues: Vec<(f64, usize, GuidanceCue)>,
    interpolation: Interpolation,
}

impl Schedule {
    /// The schedule of `profile`, built once for the ticks to look up.
    pub fn new(profile: &Profile) -> Self {
        let tracks = Param::ALL.map(|p| {
            profile
                .keyframes
                .iter()
                .filter_map(|k| k.get(p).map(|v| (k.time_s, v)))
                .collect()
        });
        let gaits = profile
            .keyframes
            .iter()
            .filter_map(|k| k.gait.map(|g| (k.time_s, g)))
            .collect();
        let cues = profile
            .keyframes
            .iter()
            .enumerate()
            .filter_map(|(i, k)| k.guidance.map(|c| (k.time_s, i, c)))
            .collect();
        Self {
            tracks,
            gaits,
            cues,
            interpolation: profile.interpolation,
        }
    }

    /// The parameters at `time_s` into the profile, starting from `base` for anything the
    /// profile has not set yet.
    pub fn at(&self, time_s: f64, base: &SwimSettings) -> SwimSettings {
        // A keyframe reached to within rounding counts as reached: profile time is accumulated
        // tick by tick and would otherwise land a hair short of a keyframe and miss a tick.
        let time_s = time_s + 1e-9;
        let mut s = *base;
        for (p, track) in Param::ALL.iter().zip(&self.tracks) {
            // Keyframes at or before `time_s`; among equal times the last one wins.
            let reached = track.partition_point(|(t, _)| *t <= time_s);
            let Some(&(ta, va)) = reached.checked_sub(1).map(|i| &track[i]) else {
                continue;
            };
            let v = match (track.get(reached), self.interpolation) {
                (Some(&(tb, vb)), Interpolation::Linear) => {
                    va + (vb - va) * (time_s - ta) / (tb - ta)
                }
                _ => va,
            };
            p.set(&mut s, v);
        }
        let reached = self.gaits.partition_point(|(t, _)| *t <= time_s);
        if let Some(&(_, g)) = reached.checked_sub(1).map(|i| &self.gaits[i]) {
            s.gait = g;
        }
        s
    }

    /// Who steers at `time_s` into the profile: the last cue reached, and the index of its
    /// keyframe (none before the first).
    pub fn cue_at(&self, time_s: f64) -> Option<(usize, GuidanceCue)> {
        let time_s = time_s + 1e-9;
        let reached = self.cues.partition_point(|(t, _, _)| *t <= time_s);
        reached
            .checked_sub(1)
            .map(|i| (self.cues[i].1, self.cues[i].2))
    }
}
