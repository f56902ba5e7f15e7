//! The coefficients `robofish identify` can fit: the water's (drag, added mass, Lighthill's
//! force), the servo's (lag, speed, torque) and the camera's clock (its delay and its rate
//! against the run's). What is measured on the bench (masses, lengths, depths) stays as the
//! fish file gives it.

use crate::model::Fish;

/// One fittable coefficient.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Coefficient {
    /// `C_n`, the cross-flow drag.
    NormalDrag,
    /// `C_t`, the skin friction.
    TangentialDrag,
    /// `C_a`, the scale on the sideways added mass.
    AddedMass,
    /// `C_L`, the scale on Lighthill's tail force.
    LighthillForce,
    /// `tau_s`, the servo's lag.
    ServoLag,
    /// `w_max`, the servo's top (no-load) speed.
    ServoSpeed,
    /// `tau_stall`, the servo's stall torque.
    ServoTorque,
    /// The camera's delay: how long after the fish was where a frame shows it the frame is
    /// stamped, at the middle of the run's frames.
    CameraDelay,
    /// The camera clock's rate against the run's (ppm): how much the delay grows per second of
    /// the run. `track import --to` finds the video's clock (offset and drift) against the
    /// commands as the file's fish would have swum them; a fish whose servo lags otherwise,
    /// or whose torque runs out in heavier water, beats later at some frequencies than at
    /// others, and over a run whose TBF steps up that is taken for a drift (300 ppm and more
    /// on the wide recovery test's fish). Fitted with the fish, it is given back.
    CameraDrift,
}

/// What `--fit` fits when it is not given: the water's four coefficients and the camera's
/// clock, which every run pins; the servo's only bind where the torque does.
pub const DEFAULT_FIT: [Coefficient; 6] = [
    Coefficient::NormalDrag,
    Coefficient::TangentialDrag,
    Coefficient::AddedMass,
    Coefficient::LighthillForce,
    Coefficient::CameraDelay,
    Coefficient::CameraDrift,
];

impl Coefficient {
    pub const ALL: [Self; 9] = [
        Self::NormalDrag,
        Self::TangentialDrag,
        Self::AddedMass,
        Self::LighthillForce,
        Self::ServoLag,
        Self::ServoSpeed,
        Self::ServoTorque,
        Self::CameraDelay,
        Self::CameraDrift,
    ];

    /// Its name for `--fit` and in the report.
    pub fn name(self) -> &'static str {
        match self {
            Self::NormalDrag => "cn",
            Self::TangentialDrag => "ct",
            Self::AddedMass => "added-mass",
            Self::LighthillForce => "lighthill",
            Self::ServoLag => "servo-lag",
            Self::ServoSpeed => "servo-speed",
            Self::ServoTorque => "servo-torque",
            Self::CameraDelay => "camera-delay",
            Self::CameraDrift => "camera-drift",
        }
    }

    /// Where it lives in the fish file (`table.key`); the camera's clock is not the fish's and
    /// lives in the report only.
    pub fn fish_file_key(self) -> Option<(&'static str, &'static str)> {
        match self {
            Self::NormalDrag => Some(("water", "normal_drag_coefficient")),
            Self::TangentialDrag => Some(("water", "tangential_drag_coefficient")),
            Self::AddedMass => Some(("water", "added_mass_scale")),
            Self::LighthillForce => Some(("water", "lighthill_force_scale")),
            Self::ServoLag => Some(("servo", "time_constant_s")),
            Self::ServoSpeed => Some(("servo", "max_rate_rad_s")),
            Self::ServoTorque => Some(("servo", "stall_torque_n_m")),
            Self::CameraDelay | Self::CameraDrift => None,
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Self::NormalDrag | Self::TangentialDrag | Self::AddedMass | Self::LighthillForce => "",
            Self::ServoLag | Self::CameraDelay => "s",
            Self::ServoSpeed => "rad/s",
            Self::ServoTorque => "N m",
            Self::CameraDrift => "ppm",
        }
    }

    /// The physical bounds the fit stays within: wide enough for any fish of this kind, narrow
    /// enough to exclude the nonsense a poorly pinned coefficient would otherwise wander to.
    pub fn bounds(self) -> (f64, f64) {
        match self {
            Self::NormalDrag => (0.1, 10.0),
            Self::TangentialDrag => (0.002, 0.5),
            Self::AddedMass => (0.1, 5.0),
            Self::LighthillForce => (0.05, 5.0),
            Self::ServoLag => (0.002, 0.5),
            Self::ServoSpeed => (0.5, 50.0),
            Self::ServoTorque => (0.05, 20.0),
            // Below 0: a track aligned to its run by `track import --to` (offset found) holds
            // in the offset how much later the fish's tail beat than its file's fish would
            // have, either way, and the delay takes it up. The servo's lag alone moves it -10
            // to +9 ms (0.6 to 1.5 times the prototype's), but where the torque runs out the
            // water decides: a weak servo in heavy water (the recovery test's fish, each
            // coefficient 0.4 to 2.5 times the file's) beats up to 160 ms later.
            Self::CameraDelay => (-0.3, 0.3),
            // A camera's crystal is good to 100 ppm; the rest is the lag taken for a drift.
            Self::CameraDrift => (-1000.0, 1000.0),
        }
    }

    /// Fitted as its logarithm (a scale, positive, known to a factor) or, the clock, as is.
    pub fn is_logarithmic(self) -> bool {
        !matches!(self, Self::CameraDelay | Self::CameraDrift)
    }

    /// How much of it one unit of the fit's internal coordinate is: the drift is fitted in
    /// thousands of ppm (ms per s), so that every coordinate moves the path by a like amount
    /// per unit, as the swarm's and the restarts' spreads assume.
    fn internal_unit(self) -> f64 {
        if self == Self::CameraDrift { 1e3 } else { 1.0 }
    }

    /// The finite-difference step in internal coordinates: 1 % of a scale, 2 ms of delay, 30
    /// ppm of drift (2 ms at either end of a two-minute run). Large against the integrator's
    /// own roughness (a step that takes its substeps where the servo is held, or not, changes
    /// the path by far less than these do), small against the intervals.
    pub fn finite_difference_step(self) -> f64 {
        match self {
            Self::CameraDelay => 2e-3,
            Self::CameraDrift => 30.0 / self.internal_unit(),
            _ => 1e-2,
        }
    }

    /// `value` in the fit's internal coordinates (a logarithm where logarithmic).
    pub fn to_internal(self, value: f64) -> f64 {
        if self.is_logarithmic() {
            value.ln()
        } else {
            value / self.internal_unit()
        }
    }

    /// The value at internal coordinate `x`, unclamped.
    pub fn from_internal(self, x: f64) -> f64 {
        if self.is_logarithmic() {
            x.exp()
        } else {
            x * self.internal_unit()
        }
    }

    /// Its value in `candidate`.
    pub fn get(self, candidate: &Candidate) -> f64 {
        let fish = &candidate.fish;
        match self {
            Self::NormalDrag => fish.fluid.normal_drag,
            Self::TangentialDrag => fish.fluid.tangential_drag,
            Self::AddedMass => fish.fluid.added_mass_scale,
            Self::LighthillForce => fish.fluid.lighthill_scale,
            Self::ServoLag => fish.servo.time_constant_s,
            Self::ServoSpeed => fish.servo.max_rate_rad_s,
            Self::ServoTorque => fish.servo.stall_torque_n_m,
            Self::CameraDelay => candidate.camera_delay_s,
            Self::CameraDrift => candidate.camera_drift_ppm,
        }
    }

    /// Sets it in `candidate`.
    pub fn set(self, candidate: &mut Candidate, value: f64) {
        let fish = &mut candidate.fish;
        match self {
            Self::NormalDrag => fish.fluid.normal_drag = value,
            Self::TangentialDrag => fish.fluid.tangential_drag = value,
            Self::AddedMass => fish.fluid.added_mass_scale = value,
            Self::LighthillForce => fish.fluid.lighthill_scale = value,
            Self::ServoLag => fish.servo.time_constant_s = value,
            Self::ServoSpeed => fish.servo.max_rate_rad_s = value,
            Self::ServoTorque => fish.servo.stall_torque_n_m = value,
            Self::CameraDelay => candidate.camera_delay_s = value,
            Self::CameraDrift => candidate.camera_drift_ppm = value,
        }
    }

    /// The experiment that pins it, for the report to name when the runs given do not.
    pub fn pinned_by(self) -> &'static str {
        match self {
            Self::NormalDrag => {
                "steady turns at several steering biases (the sideways drag sets the turning \
                 radius) and the head's sway at a steady TBF"
            }
            Self::TangentialDrag => {
                "coast-downs: the tail stopped at speed, the glide's deceleration is the skin \
                 friction"
            }
            Self::AddedMass => {
                "steps in TBF (the added mass sets how fast the fish reaches its new speed) and \
                 zig-zags"
            }
            Self::LighthillForce => "steady straight swimming at two or more TBFs",
            Self::ServoLag => {
                "swimming at the highest TBFs the servo follows: the lag's phase and amplitude \
                 loss grow with frequency"
            }
            Self::ServoSpeed | Self::ServoTorque => {
                "swimming at TBFs and amplitudes where the motor runs out of torque (past the \
                 peak of speed against TBF)"
            }
            Self::CameraDelay => {
                "any run with tail beats; it is the delay from the fish's motion to the frame's \
                 stamp less the servo's dead time, which pose data cannot tell apart"
            }
            Self::CameraDrift => {
                "a run long enough for its frames' clock to move: tail beats at its start and \
                 at its end, at the same TBF"
            }
        }
    }

    /// The coefficients of a `--fit` list (`cn,ct,...`), or an error naming the unknown one and
    /// what is allowed.
    pub fn parse_list(list: &str) -> Result<Vec<Self>, String> {
        let mut out: Vec<Self> = Vec::new();
        for name in list.split(',').map(str::trim) {
            let c = Self::ALL
                .into_iter()
                .find(|c| c.name() == name)
                .ok_or_else(|| {
                    format!(
                        "--fit: no coefficient {name:?}; the coefficients are {}",
                        Self::ALL.map(Self::name).join(", ")
                    )
                })?;
            if out.contains(&c) {
                return Err(format!("--fit: {name} is given twice"));
            }
            out.push(c);
        }
        out.sort();
        Ok(out)
    }
}

/// A fish and a camera clock: the values a fit works on.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    pub fish: Fish,
    /// The frames' stamps less the times the fish was where they show it, at the middle of a
    /// run's frames (`reference_s`)...
    pub camera_delay_s: f64,
    /// ... and how that grows over the run (ppm, 1e-6 s per s).
    pub camera_drift_ppm: f64,
}

impl Candidate {
    /// The file's fish on a clock taken as it is: no delay, no drift.
    pub fn of(fish: Fish) -> Self {
        Self {
            fish,
            camera_delay_s: 0.0,
            camera_drift_ppm: 0.0,
        }
    }

    /// The delay of a frame stamped `stamp_s` in a run whose frames' middle is `reference_s`.
    pub fn delay_at(&self, stamp_s: f64, reference_s: f64) -> f64 {
        self.camera_delay_s + 1e-6 * self.camera_drift_ppm * (stamp_s - reference_s)
    }

    /// The values of `fitted` as the fit's internal coordinates (logarithms where logarithmic).
    pub fn to_internal(&self, fitted: &[Coefficient]) -> Vec<f64> {
        fitted.iter().map(|c| c.to_internal(c.get(self))).collect()
    }

    /// A copy with `fitted` set from internal coordinates, each kept within its bounds.
    pub fn with_internal(&self, fitted: &[Coefficient], x: &[f64]) -> Self {
        let mut out = self.clone();
        for (c, &xi) in fitted.iter().zip(x) {
            let (lo, hi) = c.bounds();
            c.set(&mut out, c.from_internal(xi).clamp(lo, hi));
        }
        out
    }
}

/// The bounds of `fitted` in internal coordinates.
pub fn internal_bounds(fitted: &[Coefficient]) -> Vec<(f64, f64)> {
    fitted
        .iter()
        .map(|c| {
            let (lo, hi) = c.bounds();
            (c.to_internal(lo), c.to_internal(hi))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fit_list_parses_names_and_refuses_unknown_and_repeated_ones() {
        assert_eq!(
            Coefficient::parse_list("ct, cn").unwrap(),
            vec![Coefficient::NormalDrag, Coefficient::TangentialDrag]
        );
        let e = Coefficient::parse_list("cn,drag").unwrap_err();
        assert!(e.contains("\"drag\"") && e.contains("servo-torque"), "{e}");
        assert!(
            Coefficient::parse_list("cn,cn")
                .unwrap_err()
                .contains("twice")
        );
    }

    #[test]
    fn internal_coordinates_round_trip_and_stay_within_bounds() {
        let c = Candidate {
            fish: Fish::prototype(),
            camera_delay_s: 0.05,
            camera_drift_ppm: -120.0,
        };
        let all = Coefficient::ALL.to_vec();
        let x = c.to_internal(&all);
        let back = c.with_internal(&all, &x);
        for k in &all {
            let (a, b) = (k.get(&back), k.get(&c));
            assert!((a - b).abs() <= 1e-12 * b.abs(), "{k:?}: {a} against {b}");
        }
        let far: Vec<f64> = x.iter().map(|v| v + 100.0).collect();
        let clamped = c.with_internal(&all, &far);
        for k in all {
            assert_eq!(k.get(&clamped), k.bounds().1);
        }
    }
}
