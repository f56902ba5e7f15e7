//! The predicted fish at the tank. The robot has no pose sensor, so the simulator swims beside
//! it: the same fish model (drag, Lighthill's tail force, the servos' lag), driven by the joint
//! commands the board acknowledges in TELEMETRY (its pulses back through the calibration), each
//! held over the control tick with the rate it moved at since the last. Open loop: what the
//! model says the robot does with those commands, never a measurement.

use crate::model::{FishModel, HydroModel, PrescribedCommand, ServoModel, StepInputs};
use crate::sim::window::{WindowSample, WindowTracker};
use crate::sim::{ClosingReport, Simulation, StepSample, SwimSettings};

/// The predictor's integration step: the simulator's default, stable for the prototype fish.
pub const PREDICTOR_DT_S: f64 = 1e-3;

pub struct Predictor {
    sim: Simulation,
    last_rad: Option<[f64; 2]>,
    /// The section-6 window over every step, for the session's closing report.
    window: WindowTracker,
}

impl Predictor {
    pub fn new(
        fish: crate::model::Fish,
        start: &SwimSettings,
    ) -> Result<Self, crate::model::gait::GaitError> {
        let model = FishModel::new(fish, HydroModel::Lighthill, ServoModel::default());
        Ok(Self {
            sim: Simulation::new(model, start.shape(), PREDICTOR_DT_S)?,
            last_rad: None,
            window: WindowTracker::default(),
        })
    }

    /// One control tick of `dt_s` on the acknowledged joint commands `acknowledged_rad` (none
    /// before the board's first TELEMETRY: the joints stay where they are). The settings give
    /// the wave the target is drawn from and the hydrodynamic model.
    pub fn step(
        &mut self,
        acknowledged_rad: Option<[f64; 2]>,
        settings: &SwimSettings,
        hydro: HydroModel,
        dt_s: f64,
    ) -> StepSample {
        self.sim.model.hydro = hydro;
        // The joints follow the prescribed commands, never the gait: the shape is not rebuilt
        // when the operator changes it (a chord fit of a millisecond or more on the loop's path).
        let angle = acknowledged_rad.or(self.last_rad).unwrap_or([0.0; 2]);
        let previous = self.last_rad.unwrap_or(angle);
        let rate = [0, 1].map(|j| (angle[j] - previous[j]) / dt_s.max(1e-6));
        self.last_rad = Some(angle);
        let inputs = StepInputs {
            prescribed: Some(PrescribedCommand {
                angle_rad: angle,
                rate_rad_s: rate,
                acceleration_rad_s2: [0.0; 2],
            }),
            ..StepInputs::gait(settings.frequency_hz, 0.0)
        };
        let steps = (dt_s / self.sim.dt_s()).round().max(1.0) as usize;
        for _ in 0..steps {
            let sample = self.sim.step(&inputs);
            self.window.push(WindowSample::from(&sample));
        }
        self.sim.observe(&inputs)
    }

    /// The predicted fish's report over its last full periods, or how far it was from one.
    pub fn closing_report(&self, settings: &SwimSettings) -> ClosingReport {
        ClosingReport::of(
            &self.window,
            &self.sim.model.fish,
            settings.wavelength_m,
            self.sim.time_s(),
            settings.frequency_hz,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::FishFile;

    #[test]
    fn a_long_enough_session_has_the_predicted_fish_s_report() {
        let file = FishFile::prototype();
        let settings = SwimSettings::defaults(&file.fish);
        let mut p = Predictor::new(file.fish.clone(), &settings).unwrap();
        let shape = crate::model::GaitShape::new(&file.fish, settings.shape()).unwrap();
        // The board acknowledges the gait's commands, tick by tick, for 40 s.
        let omega = std::f64::consts::TAU * settings.frequency_hz;
        for tick in 0..(40 * 50) {
            let theta = omega * 0.02 * tick as f64;
            let q = crate::model::command::joint_command(
                &shape,
                theta,
                omega,
                [0.0; 3],
                file.fish.joint_limit_rad,
            );
            p.step(Some(q.angle_rad), &settings, HydroModel::Lighthill, 0.02);
        }
        match p.closing_report(&settings) {
            ClosingReport::Ready(r) => assert!(r.speed_m_s > 0.1, "{r:?}"),
            other => panic!("{other:?}"),
        }
        let short = Predictor::new(file.fish.clone(), &settings).unwrap();
        assert!(matches!(
            short.closing_report(&settings),
            ClosingReport::TooShort { .. }
        ));
    }

    #[test]
    fn the_predicted_fish_swims_on_acknowledged_commands_and_rests_without_them() {
        let file = FishFile::prototype();
        let settings = SwimSettings::defaults(&file.fish);
        let mut p = Predictor::new(file.fish.clone(), &settings).unwrap();
        // No telemetry yet: it does not move.
        for _ in 0..50 {
            let s = p.step(None, &settings, HydroModel::Lighthill, 0.02);
            assert!(
                s.head_velocity_m_s.norm() < 1e-9,
                "{:?}",
                s.head_velocity_m_s
            );
        }
        // The joints beating at 1 Hz, as a board would acknowledge them: it swims forward.
        let mut last = None;
        for k in 0..1500 {
            let t = k as f64 * 0.02;
            let w = std::f64::consts::TAU * t;
            let q = [0.15 * w.sin(), 0.35 * (w - 1.0).sin()];
            last = Some(p.step(Some(q), &settings, HydroModel::Lighthill, 0.02));
        }
        let s = last.unwrap();
        assert!(
            s.centre_of_mass_m.norm() > 1.0,
            "swam {:?}",
            s.centre_of_mass_m
        );
        // It follows the commands through the servo's lag, not exactly.
        assert!(s.joint_rad[1].abs() <= 0.36, "{:?}", s.joint_rad);
    }
}
