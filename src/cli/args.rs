//! Arguments shared by the commands that swim a fish.

use super::UsageError;
use crate::config::FishFile;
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
    Lag,
    Ideal,
}

impl From<ServoArg> for ServoModel {
    fn from(s: ServoArg) -> Self {
        match s {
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
    /// Servo model: saturating lag, or ideal (follows the command exactly)
    #[arg(long, value_enum, default_value_t = ServoArg::Lag)]
    pub servo: ServoArg,
    /// Integration step in seconds [default: from the fish file]
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub dt: Option<f64>,
}

/// The fish file at `path`, or the built-in prototype; a bad file is a usage error.
pub fn load_fish(path: Option<&std::path::Path>) -> Result<FishFile, UsageError> {
    match path {
        Some(p) => FishFile::load(p).map_err(|e| UsageError(e.to_string())),
        None => Ok(FishFile::prototype()),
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

    /// The settings these arguments ask for, checked against the fish.
    pub fn settings(&self, file: &FishFile) -> Result<SwimSettings, UsageError> {
        let defaults = file.fish.default_gait;
        let f = self.tbf.unwrap_or(defaults.frequency_hz);
        if !(f > 0.0 && f <= 20.0) {
            return Err(UsageError(format!(
                "--tbf {f}: the tail-beat frequency must be more than 0 and at most 20 Hz"
            )));
        }
        let limit = file.fish.joint_limit_rad.to_degrees();
        if self.steering.is_nan() || self.steering.abs() > limit {
            return Err(UsageError(format!(
                "--steering {}: the steering bias must be within the joint limit, -{limit} to {limit} degrees",
                self.steering
            )));
        }
        let settings = SwimSettings {
            frequency_hz: f,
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
                let flag = match e {
                    crate::model::gait::GaitError::Wavelength(_) => "--wavelength",
                    crate::model::gait::GaitError::EnvelopeRatio(_) => "--envelope-ratio",
                    _ => "--amplitude",
                };
                UsageError(format!("{flag}: {e}"))
            })?;
        }
        Ok(settings)
    }

    pub fn dt_s(&self, file: &FishFile) -> Result<f64, UsageError> {
        let dt = self.dt.unwrap_or(file.dt_s);
        if dt > 0.0 && dt <= 0.01 {
            Ok(dt)
        } else {
            Err(UsageError(format!(
                "--dt {dt}: the integration step must be more than 0 and at most 0.01 s"
            )))
        }
    }
}

/// Parses `X,Y` in metres.
pub fn parse_point(s: &str) -> Result<Vec2, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [x, y] => match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(x), Ok(y)) if x.is_finite() && y.is_finite() => Ok(Vec2::new(x, y)),
            _ => Err(format!(
                "'{s}' is not a point: expected two numbers in metres, X,Y"
            )),
        },
        _ => Err(format!(
            "'{s}' is not a point: expected X,Y in metres, e.g. 7.4,2.2"
        )),
    }
}
