//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod harness;
pub mod tmux;

use robofish::model::{Fish, FishModel, HydroModel, ServoModel, StepInputs};
use robofish::sim::{Simulation, StepSample, SwimSettings};

/// A simulation of `fish` at its default gait.
pub fn simulation(fish: Fish, hydro: HydroModel, servo: ServoModel, dt_s: f64) -> Simulation {
    let settings = SwimSettings::defaults(&fish);
    Simulation::new(FishModel::new(fish, hydro, servo), settings.shape(), dt_s).unwrap()
}

pub fn inputs(frequency_hz: f64, bias_command_rad: f64) -> StepInputs {
    StepInputs {
        frequency_hz,
        bias_command_rad,
    }
}

/// Runs `steps` steps and returns every sample, plus the closing one.
pub fn samples(sim: &mut Simulation, inputs: &StepInputs, steps: usize) -> Vec<StepSample> {
    let mut out: Vec<StepSample> = (0..steps).map(|_| sim.step(inputs)).collect();
    out.push(sim.observe(inputs));
    out
}

/// The prototype in a vacuum: no fluid, so no added mass and no external force.
pub fn vacuum_fish() -> Fish {
    let mut f = Fish::prototype();
    f.fluid.density_kg_m3 = 0.0;
    f
}

/// The prototype in an ideal fluid: added mass, but no drag.
pub fn ideal_fluid_fish() -> Fish {
    let mut f = Fish::prototype();
    f.fluid.tangential_drag = 0.0;
    f.fluid.normal_drag = 0.0;
    f
}
