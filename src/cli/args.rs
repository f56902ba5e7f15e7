//! Arguments shared by the commands that swim a fish.

use super::UsageError;
use crate::config::FishFile;
use crate::config::error::number;
use crate::config::fish_file::PHYSICAL_RANGES;
use crate::model::settings::Param;
use crate::model::time_scales::max_dt_s;
use crate::model::{GaitKind, HydroModel, ServoModel, Vec2};
use crate::sim::SwimSettings;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GaitArg {
    Lighthill,
    Sinusoid,
}

impl From<GaitArg> for GaitKind {
    fn from(g: GaitArg) -> Self {
        match g {
            GaitArg::Lighthill => GaitKind::Lighthill,
            GaitArg::Sinusoid => GaitKind::Sinusoid,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum HydroArg {
    Lighthill,
    Resistive,
}

impl From<HydroArg> for HydroModel {
    fn from(h: HydroArg) -> Self {
        match h {
            HydroArg::Lighthill => HydroModel::Lighthill,
            HydroArg::Resistive => HydroModel::Resistive,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ServoArg {
    Torque,
    Lag,
    Ideal,
}

impl From<ServoArg> for ServoModel {
    fn from(s: ServoArg) -> Self {
        match s {
            ServoArg::Torque => ServoModel::Torque,
            ServoArg::Lag => ServoModel::Lag,
            ServoArg::Ideal => ServoModel::Ideal,
        }
    }
}

/// The fish and its gait parameters; anything not given comes from the fish file.
#[derive(Clone, Debug, Args)]
pub struct GaitArgs {
    /// Fish description file [default: the built-in profiles/fish-74cm.toml]
    #[arg(long, value_name = "FILE")]
    pub fish: Option<PathBuf>,
    /// Tail-beat frequency in Hz [default: from the fish file]
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub tbf: Option<f64>,
    /// Tail amplitude, half peak-to-peak, as a fraction of the body length
    #[arg(long, value_name = "BL", allow_negative_numbers = true)]
    pub amplitude: Option<f64>,
    /// Propulsive wavelength in metres
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub wavelength: Option<f64>,
    /// Envelope shape c2/c1
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub envelope_ratio: Option<f64>,
    /// Steering bias in degrees, positive turns left
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub steering: f64,
    #[arg(long, value_enum, default_value_t = GaitArg::Lighthill)]
    pub gait: GaitArg,
    /// Hydrodynamic model: drag plus Lighthill's tail force, or drag alone
    #[arg(long, value_enum, default_value_t = HydroArg::Lighthill)]
    pub hydro: HydroArg,
    /// Servo model: the saturating lag limited by the motor's torque (its speed-torque line),
    /// the lag with unlimited torque, or ideal (follows the command exactly)
    #[arg(long, value_enum, default_value_t = ServoArg::Torque)]
    pub servo: ServoArg,
    /// Integration step in seconds [default: from the fish file]
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Allow gait flags beyond the fish file's operator limits (for studies): still within
    /// what the model can swim (the chord fit, the joint limit, 20 Hz)
    #[arg(long)]
    pub unlimited: bool,
}

/// The fish file at `path`, or the built-in prototype; a bad file is a usage error.
pub fn load_fish(path: Option<&std::path::Path>) -> Result<FishFile, UsageError> {
    match path {
        Some(p) => FishFile::load(p).map_err(|e| UsageError(e.to_string())),
        None => Ok(FishFile::prototype()),
    }
}

/// The live interface draws on the terminal and reads its keys: without one (a script, a pipe,
/// `setsid ... </dev/null`) it is refused before anything starts, so no recording is left behind.
pub fn require_terminal() -> Result<(), UsageError> {
    use std::io::IsTerminal as _;
    if std::io::stdin().is_terminal() && std::io::stdout().is_terminal() {
        Ok(())
    } else {
        Err(UsageError(
            "the live interface needs a terminal, and standard input or output is not one; \
             run it in a terminal, or without the interface: `robofish sim --headless`, \
             `robofish play FILE --headless`"
                .into(),
        ))
    }
}

/// `--rate-hz`: the control loop's rate.
pub fn check_rate_hz(rate_hz: f64) -> Result<f64, UsageError> {
    if (1.0..=1000.0).contains(&rate_hz) {
        Ok(rate_hz)
    } else {
        Err(UsageError(format!(
            "--rate-hz {rate_hz}: the control rate must be from 1 to 1000 Hz"
        )))
    }
}

impl GaitArgs {
    pub fn fish_file(&self) -> anyhow::Result<FishFile> {
        Ok(load_fish(self.fish.as_deref())?)
    }

    /// The settings these arguments ask for, checked against the fish: each flag given must
    /// lie within the fish file's operator limits (or, with `--unlimited`, within what the model
    /// can swim). What is not given comes from the fish file, which was checked when loaded, so
    /// an error never blames a flag that was not given.
    pub fn settings(&self, file: &FishFile) -> Result<SwimSettings, UsageError> {
        let defaults = file.fish.default_gait;
        let limits = &file.limits;
        let how = if self.unlimited {
            "(--unlimited)"
        } else {
            "(the fish file's limits; --unlimited goes beyond them)"
        };
        // The parameter table's ranges: the operator's limits, or with --unlimited what the
        // model swims at all.
        let range = |param: Param| {
            if self.unlimited {
                param.model_range(&file.fish)
            } else {
                param.range(limits)
            }
        };
        let check = |flag: &str, param: Param, value: Option<f64>| {
            let (lo, hi) = range(param);
            let unit = match param.unit() {
                "deg" => " degrees",
                "" => "",
                u => &format!(" {u}"),
            };
            match value {
                Some(v) if !Param::within(v, (lo, hi)) => Err(UsageError(format!(
                    "{flag} {}: the {} must be from {lo} to {hi}{unit} {how}",
                    number(v),
                    match param {
                        Param::Steering => "steering bias",
                        Param::EnvelopeRatio => "envelope ratio",
                        p => p.long_name(),
                    }
                ))),
                _ => Ok(()),
            }
        };
        check("--tbf", Param::Frequency, self.tbf)?;
        check("--amplitude", Param::Amplitude, self.amplitude)?;
        check("--wavelength", Param::Wavelength, self.wavelength)?;
        check(
            "--envelope-ratio",
            Param::EnvelopeRatio,
            self.envelope_ratio,
        )?;
        check("--steering", Param::Steering, Some(self.steering))?;
        let settings = SwimSettings {
            frequency_hz: self.tbf.unwrap_or(defaults.frequency_hz),
            tail_amplitude_bl: self.amplitude.unwrap_or(defaults.tail_amplitude_bl),
            wavelength_m: self.wavelength.unwrap_or(defaults.wavelength_m),
            envelope_ratio: self.envelope_ratio.unwrap_or(defaults.envelope_ratio),
            steering_rad: self.steering.to_radians(),
            gait: self.gait.into(),
        };
        for gait in GaitKind::ALL {
            let mut shape = settings.shape();
            shape.gait = gait;
            crate::model::GaitShape::new(&file.fish, shape).map_err(|e| {
                let (flag, given) = match e {
                    crate::model::gait::GaitError::Wavelength(_) => {
                        ("--wavelength", self.wavelength.is_some())
                    }
                    crate::model::gait::GaitError::EnvelopeRatio(_) => {
                        ("--envelope-ratio", self.envelope_ratio.is_some())
                    }
                    _ => ("--amplitude", self.amplitude.is_some()),
                };
                let shape_flags_given = self.amplitude.is_some()
                    || self.wavelength.is_some()
                    || self.envelope_ratio.is_some();
                if given || shape_flags_given {
                    UsageError(format!("{flag}: {e} ({gait} gait)"))
                } else {
                    UsageError(format!(
                        "{}: the fish file's [gait] has no {gait} gait: {e}",
                        file.path.display()
                    ))
                }
            })?;
        }
        Ok(settings)
    }

    /// `--dt`, or the fish file's step, for the live simulator: within the simulator's range
    /// and at most a tenth of the fish's time constants.
    pub fn dt_s(&self, file: &FishFile) -> Result<f64, UsageError> {
        let Some(dt) = self.dt else {
            return Ok(file.dt_s);
        };
        let hi = PHYSICAL_RANGES.dt_s.1.min(max_dt_s(&file.fish));
        self.check_dt(
            dt,
            hi,
            "at most a tenth of the servo's and the steering's time constants and of the motor's",
        )
    }

    /// `--dt` for a run faster than real time, if given: up to the batch step's bound of
    /// docs/model.md section 6 (half the fastest of the fish's time constants), since that is
    /// what such a run takes by default.
    pub fn headless_dt_s(&self, file: &FishFile) -> Result<Option<f64>, UsageError> {
        let Some(dt) = self.dt else {
            return Ok(None);
        };
        let fish = &file.fish;
        let fastest_s = fish
            .servo
            .time_constant_s
            .min(fish.steering.time_constant_s);
        let hi = PHYSICAL_RANGES
            .dt_s
            .1
            .min(fastest_s * crate::sim::run::BATCH_STEP_PER_TIME_CONSTANT);
        self.check_dt(
            dt,
            hi,
            "at most half the servo's and the steering's time constants",
        )
        .map(Some)
    }

    fn check_dt(&self, dt: f64, hi: f64, why: &str) -> Result<f64, UsageError> {
        let lo = PHYSICAL_RANGES.dt_s.0;
        if dt.is_finite() && dt >= lo && dt <= hi {
            Ok(dt)
        } else {
            Err(UsageError(format!(
                "--dt {}: the integration step must be from {lo} to {hi} s ({why})",
                number(dt)
            )))
        }
    }
}

/// How far a `--goal` may be: the run gives up after 120 s, and no fish of this size swims
/// further than this in that time.
pub const MAX_GOAL_DISTANCE_M: f64 = 1000.0;

/// Parses `X,Y` in metres.
pub fn parse_point(s: &str) -> Result<Vec2, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [x, y] => match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(x), Ok(y)) if x.is_finite() && y.is_finite() => {
                let goal = Vec2::new(x, y);
                if goal.x.hypot(goal.y) <= MAX_GOAL_DISTANCE_M {
                    Ok(goal)
                } else {
                    Err(format!(
                        "'{s}' is more than {MAX_GOAL_DISTANCE_M} m away: a goal must be within \
                         {MAX_GOAL_DISTANCE_M} m of the start"
                    ))
                }
            }
            _ => Err(format!(
                "'{s}' is not a point: expected two numbers in metres, X,Y"
            )),
        },
        _ => Err(format!(
            "'{s}' is not a point: expected X,Y in metres, e.g. 7.4,2.2"
        )),
    }
}
