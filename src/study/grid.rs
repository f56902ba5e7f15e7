//! Which runs each study needs.

use std::fmt;
use std::str::FromStr;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StudyName {
    /// Fig. 3: Lighthill against sinusoid, toward a goal and for 30 s.
    Gaits,
    /// Fig. 4: speed against TBF for several wavelengths.
    Tbf,
    /// Figs. 5-6: speed against tail amplitude.
    Amplitude,
    /// Figs. 7-8: yaw amplitude against TBF, speed against yaw.
    Yaw,
    /// Fig. 9: speed against wavelength at the TBF of peak speed.
    Wavelength,
    /// Lighthill and Froude efficiency against TBF.
    Efficiency,
}

impl StudyName {
    pub const ALL: [StudyName; 6] = [
        StudyName::Gaits,
        StudyName::Tbf,
        StudyName::Amplitude,
        StudyName::Yaw,
        StudyName::Wavelength,
        StudyName::Efficiency,
    ];

    pub fn name(self) -> &'static str {
        match self {
            StudyName::Gaits => "gaits",
            StudyName::Tbf => "tbf",
            StudyName::Amplitude => "amplitude",
            StudyName::Yaw => "yaw",
            StudyName::Wavelength => "wavelength",
            StudyName::Efficiency => "efficiency",
        }
    }
}

impl fmt::Display for StudyName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for StudyName {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        StudyName::ALL
            .into_iter()
            .find(|n| n.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown study '{s}': expected one of gaits, tbf, amplitude, yaw, wavelength, efficiency"
                )
            })
    }
}

/// The sweep points. [`Grid::full`] is what `robofish study` runs; [`Grid::reduced`] keeps the
/// shape of every result at a fraction of the cost (for tests).
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    pub frequencies_hz: Vec<f64>,
    /// Wavelengths of the TBF sweep; the first is the reference for yaw, efficiency and the
    /// wavelength study's peak TBF.
    pub tbf_wavelengths_m: Vec<f64>,
    pub amplitudes_bl: Vec<f64>,
    pub amplitude_wavelengths_m: Vec<f64>,
    /// TBF of the amplitude study.
    pub amplitude_frequency_hz: f64,
    pub wavelengths_m: Vec<f64>,
}

impl Grid {
    /// The TBF sweep goes past the 3 Hz to 5 Hz: at 0.1 BL the servos only reach their
    /// top speed near 3 Hz, and the knee of the curve is the point of the study.
    pub fn full() -> Self {
        Self {
            frequencies_hz: vec![
                0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.25, 2.5,
                2.75, 3.0, 3.5, 4.0, 5.0,
            ],
            tbf_wavelengths_m: vec![1.0, 0.6, 1.5, 2.5],
            amplitudes_bl: vec![
                0.02, 0.04, 0.06, 0.08, 0.10, 0.12, 0.14, 0.16, 0.18, 0.20, 0.22, 0.25,
            ],
            amplitude_wavelengths_m: vec![1.0, 0.75, 1.5],
            amplitude_frequency_hz: 1.0,
            wavelengths_m: vec![0.4, 0.5, 0.6, 0.75, 0.9, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0],
        }
    }

    pub fn reduced() -> Self {
        Self {
            frequencies_hz: vec![0.4, 1.0, 1.8, 3.0],
            tbf_wavelengths_m: vec![1.0, 2.5],
            amplitudes_bl: vec![0.04, 0.10, 0.25],
            amplitude_wavelengths_m: vec![1.0],
            amplitude_frequency_hz: 1.0,
            wavelengths_m: vec![0.6, 1.0, 3.0],
        }
    }
}
