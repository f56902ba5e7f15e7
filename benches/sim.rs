//! One simulated second at the defaults (dt = 1 ms, lag servo, Lighthill gait and hydro), timed
//! from rest (soft start, where the chord fit is solved at every evaluation) and in steady
//! swimming (the fit read from its phase table). Prints the real-time factor: simulated seconds
//! per wall-clock second on one core.

use criterion::{Criterion, criterion_group, criterion_main};
use robofish::model::{Fish, FishModel, HydroModel, ServoModel, StepInputs};
use robofish::sim::{Simulation, SwimSettings};
use std::hint::black_box;
use std::time::{Duration, Instant};

fn simulation() -> (Simulation, StepInputs) {
    let fish = Fish::prototype();
    let settings = SwimSettings::defaults(&fish);
    let model = FishModel::new(fish, HydroModel::Lighthill, ServoModel::Lag);
    let sim = Simulation::new(model, settings.shape(), 1e-3).expect("default gait");
    let inputs = StepInputs::gait(settings.frequency_hz, 0.0);
    (sim, inputs)
}

fn one_second(sim: &mut Simulation, inputs: &StepInputs) {
    for _ in 0..1000 {
        black_box(sim.step(inputs));
    }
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
}

criterion_group!(benches, bench);
criterion_main!(benches);
