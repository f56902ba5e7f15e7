//! The coefficients `robofish identify` can fit: the water's (drag, added mass, Lighthill's
//! force), the servo's (lag, speed, torque) and the camera's delay. What is measured on the
//! bench (masses, lengths, depths) stays as the fish file gives it.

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
    /// stamped.
    CameraDelay,
}

/// What `--fit` fits when it is not given: the water's four coefficients and the camera's
/// delay, which every run pins; the servo's only bind where the torque does.
pub const DEFAULT_FIT: [Coefficient; 5] = [
    Coefficient::NormalDrag,
    Coefficient::TangentialDrag,
    Coefficient::AddedMass,
    Coefficient::LighthillForce,
    Coefficient::CameraDelay,
];

impl Coefficient {
    pub const ALL: [Self; 8] = [
        Self::NormalDrag,
        Self::TangentialDrag,
        Self::AddedMass,
        Self::LighthillForce,
        Self::ServoLag,
        Self::ServoSpeed,
        Self::ServoTorque,
        Self::CameraDelay,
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
        }
    }

    /// Where it lives in the fish file (`table.key`); the camera's delay is not the fish's and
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
            Self::CameraDelay => None,
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Self::NormalDrag | Self::TangentialDrag | Self::AddedMass | Self::LighthillForce => "",
            Self::ServoLag | Self::CameraDelay => "s",
            Self::ServoSpeed => "rad/s",
            Self::ServoTorque => "N m",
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
        }
    }

    /// Fitted as its logarithm (a scale, positive, known to a factor) or, the delay, as is.
    pub fn is_logarithmic(self) -> bool {
        self != Self::CameraDelay
    }

    /// Its value in `fish` (the camera's delay is `camera_delay_s`).
    pub fn get(self, fish: &Fish, camera_delay_s: f64) -> f64 {
        match self {
            Self::NormalDrag => fish.fluid.normal_drag,
            Self::TangentialDrag => fish.fluid.tangential_drag,
            Self::AddedMass => fish.fluid.added_mass_scale,
            Self::LighthillForce => fish.fluid.lighthill_scale,
            Self::ServoLag => fish.servo.time_constant_s,
            Self::ServoSpeed => fish.servo.max_rate_rad_s,
            Self::ServoTorque => fish.servo.stall_torque_n_m,
            Self::CameraDelay => camera_delay_s,
        }
    }

    /// Sets it in `fish` (or the delay).
    pub fn set(self, fish: &mut Fish, camera_delay_s: &mut f64, value: f64) {
        match self {
            Self::NormalDrag => fish.fluid.normal_drag = value,
            Self::TangentialDrag => fish.fluid.tangential_drag = value,
            Self::AddedMass => fish.fluid.added_mass_scale = value,
            Self::LighthillForce => fish.fluid.lighthill_scale = value,
            Self::ServoLag => fish.servo.time_constant_s = value,
            Self::ServoSpeed => fish.servo.max_rate_rad_s = value,
            Self::ServoTorque => fish.servo.stall_torque_n_m = value,
            Self::CameraDelay => *camera_delay_s = value,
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

/// A fish and a camera delay: the values a fit works on.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    pub fish: Fish,
    pub camera_delay_s: f64,
}

impl Candidate {
    /// The values of `fitted` as the fit's internal coordinates (logarithms where logarithmic).
    pub fn to_internal(&self, fitted: &[Coefficient]) -> Vec<f64> {
        fitted
            .iter()
            .map(|c| {
                let v = c.get(&self.fish, self.camera_delay_s);
                if c.is_logarithmic() { v.ln() } else { v }
            })
            .collect()
    }

    /// A copy with `fitted` set from internal coordinates, each kept within its bounds.
    pub fn with_internal(&self, fitted: &[Coefficient], x: &[f64]) -> Self {
        let mut out = self.clone();
        for (c, &xi) in fitted.iter().zip(x) {
            let v = if c.is_logarithmic() { xi.exp() } else { xi };
            let (lo, hi) = c.bounds();
            c.set(&mut out.fish, &mut out.camera_delay_s, v.clamp(lo, hi));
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
            if c.is_logarithmic() {
                (lo.ln(), hi.ln())
            } else {
                (lo, hi)
            }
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
        };
        let all = Coefficient::ALL.to_vec();
        let x = c.to_internal(&all);
        let back = c.with_internal(&all, &x);
        for k in &all {
            let (a, b) = (
                k.get(&back.fish, back.camera_delay_s),
                k.get(&c.fish, c.camera_delay_s),
            );
            assert!((a - b).abs() <= 1e-12 * b.abs(), "{k:?}: {a} against {b}");
        }
        let far: Vec<f64> = x.iter().map(|v| v + 100.0).collect();
        let clamped = c.with_internal(&all, &far);
        for k in all {
            assert_eq!(k.get(&clamped.fish, clamped.camera_delay_s), k.bounds().1);
        }
    }
}
