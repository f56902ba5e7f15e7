//! One simulated second at the defaults (dt = 1 ms, torque-limited servo, Lighthill gait and
//! hydro), timed from rest (soft start, where the chord fit is solved at every evaluation) and in
//! steady swimming (the fit read from its phase table). Prints the real-time factor: simulated
//! seconds per wall-clock second on one core, and at the batch step with the torque-limited and
//! the lag servo (what the torque limit costs: its extra solves where a joint is held, and the
//! substeps where one is held or released).

use criterion::{Criterion, criterion_group, criterion_main};
use robofish::model::{Fish, FishModel, HydroModel, ServoModel, StepInputs};
use robofish::sim::{Simulation, SwimSettings};
use std::hint::black_box;
use std::time::{Duration, Instant};

fn simulation_at(
    settings: &SwimSettings,
    dt_s: f64,
    servo: ServoModel,
) -> (Simulation, StepInputs) {
    let fish = Fish::prototype();
    let model = FishModel::new(fish, HydroModel::Lighthill, servo);
    let sim = Simulation::new(model, settings.shape(), dt_s).expect("default gait");
    let inputs = StepInputs::gait(settings.frequency_hz, 0.0);
    (sim, inputs)
}

fn simulation() -> (Simulation, StepInputs) {
    simulation_at(
        &SwimSettings::defaults(&Fish::prototype()),
        1e-3,
        ServoModel::default(),
    )
}

fn one_second(sim: &mut Simulation, inputs: &StepInputs) {
    let steps = (1.0 / sim.dt_s()).round() as usize;
    for _ in 0..steps {
        black_box(sim.step(inputs));
    }
}

/// The real-time factor in steady swimming at the batch step of the studies and the optimiser
/// (`robofish::sim::batch_dt_s`), at `settings`.
fn batch_factor(settings: &SwimSettings, servo: ServoModel) -> (f64, f64) {
    let dt_s = robofish::sim::batch_dt_s(&Fish::prototype(), settings);
    let (mut steady, inputs) = simulation_at(settings, dt_s, servo);
    for _ in 0..3 {
        one_second(&mut steady, &inputs);
    }
    (dt_s, median_real_time_factor(&steady, &inputs, 101))
}

/// The median of `runs` timings of one simulated second starting from `start`.
fn median_real_time_factor(start: &Simulation, inputs: &StepInputs, runs: usize) -> f64 {
    let mut times: Vec<Duration> = (0..runs)
        .map(|_| {
            let mut sim = start.clone();
            let t = Instant::now();
            one_second(&mut sim, inputs);
            t.elapsed()
        })
        .collect();
    times.sort();
    1.0 / times[runs / 2].as_secs_f64()
}

fn bench(c: &mut Criterion) {
    let (rest, inputs) = simulation();
    let mut steady = rest.clone();
    for _ in 0..3 {
        one_second(&mut steady, &inputs);
    }
    let mut group = c.benchmark_group("sim");
    group.bench_function("one simulated second from rest", |b| {
        b.iter_batched(
            || rest.clone(),
            |mut s| one_second(&mut s, &inputs),
            criterion::BatchSize::SmallInput,
        )
    });
    group.bench_function("one simulated second, steady swimming", |b| {
        b.iter_batched(
            || steady.clone(),
            |mut s| one_second(&mut s, &inputs),
            criterion::BatchSize::SmallInput,
        )
    });
    group.finish();
    println!(
        "real-time factor (median of 101, one core, dt = 1 ms): from rest {:.0}x, steady swimming {:.0}x",
        median_real_time_factor(&rest, &inputs, 101),
        median_real_time_factor(&steady, &inputs, 101)
    );
    let defaults = SwimSettings::defaults(&Fish::prototype());
    for (name, settings) in [
        ("the defaults (1 Hz)", defaults),
        (
            "3 Hz",
            SwimSettings {
                frequency_hz: 3.0,
                ..defaults
            },
        ),
        (
            "5 Hz",
            SwimSettings {
                frequency_hz: 5.0,
                ..defaults
            },
        ),
    ] {
        for servo in [ServoModel::Torque, ServoModel::Lag] {
            let (dt_s, factor) = batch_factor(&settings, servo);
            println!(
                "real-time factor at the batch step (studies, optimiser), steady swimming at {name}, {} servo: dt = {:.2} ms, {factor:.0}x",
                servo.name(),
                dt_s * 1e3
            );
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
