//! The batch step (the studies' and the optimiser's, several times the live 1 ms) is as accurate
//! as it needs to be: the steady speed `U` within 1e-4 relative of a run at dt = 0.1 ms, at the
//! defaults and at the corners of the studies' sweeps (the TBF sweep's lowest and highest TBF at
//! its shortest and longest wavelength, the amplitude sweep's ends at its wavelengths, the
//! wavelength sweep's ends), and at the corner of the optimiser's space that is hardest for it
//! (the operator's top TBF and amplitude at a long wave). The same for the step of headless runs
//! (`sim --headless`, `play --headless`): the batch step made to divide the 20 ms tick.

mod common;

use common::{gait_at, in_parallel};
use robofish::model::{Fish, GaitShape};
use robofish::sim::run::batch_dt_within_tick_s;
use robofish::sim::{RunSpec, SwimSettings, batch_dt_s, run};

/// A point's settings, `(step, U)` at the batch and the headless step, and `U` at 0.1 ms.
type Compared = (SwimSettings, [(f64, f64); 2], f64);

fn speed_m_s(spec: &RunSpec) -> f64 {
    run(spec, &mut |_| {})
        .expect("the run")
        .swim
        .expect("a window")
        .speed_m_s
}

#[test]
fn the_batch_step_gives_the_speed_of_a_tenth_of_a_millisecond_step() {
    let fish = Fish::prototype();
    let d = SwimSettings::defaults(&fish);
    let at = |f: f64, a: f64, l: f64| gait_at(&fish, f, a, l);
    let points = [
        d,
        at(0.05, 0.1, 0.6),
        at(0.05, 0.1, 2.5),
        at(5.0, 0.1, 0.6),
        at(5.0, 0.1, 2.5),
        at(1.0, 0.02, 0.75),
        at(1.0, 0.25, 0.75),
        at(1.0, 0.02, 1.5),
        at(1.0, 0.25, 1.5),
        at(2.5, 0.1, 0.4),
        at(2.5, 0.1, 4.0),
        at(3.0, 0.25, 4.0),
    ];
    let mut worst = 0f64;
    let results: Vec<Compared> = in_parallel(&points, |&s| {
        let fish = fish.clone();
        assert!(GaitShape::new(&fish, s.shape()).is_ok(), "{s:?}");
        let mut spec = RunSpec::new(fish);
        spec.settings = s;
        spec.duration_s = 1.0;
        let batch = spec.clone().at_batch_step();
        let mut headless = spec.clone();
        headless.dt_s = batch_dt_within_tick_s(&headless.fish, &s, 0.02);
        spec.dt_s = 1e-4;
        (
            s,
            [
                (batch.dt_s, speed_m_s(&batch)),
                (headless.dt_s, speed_m_s(&headless)),
            ],
            speed_m_s(&spec),
        )
    });
    for (s, steps, reference) in results {
        for ((dt_s, u), what) in steps.into_iter().zip(["batch", "headless"]) {
            let error = (u / reference - 1.0).abs();
            println!(
                "f {} Hz, a {} BL, lambda {} m: {what} dt {:.2} ms, U {reference:.6} m/s, relative error {error:.1e}",
                s.frequency_hz,
                s.tail_amplitude_bl,
                s.wavelength_m,
                dt_s * 1e3
            );
            assert!(dt_s >= 2e-3, "the {what} step is larger than the live step");
            worst = worst.max(error);
        }
    }
    assert!(worst < 1e-4, "worst relative error {worst:.2e}");
}

#[test]
fn the_batch_step_follows_the_frequency_and_the_servo() {
    let fish = Fish::prototype();
    let mut s = SwimSettings::defaults(&fish);
    // At 1 Hz the servo's lag bounds it (half of 20 ms); at 5 Hz the period does.
    assert!((batch_dt_s(&fish, &s) - 0.5 * fish.servo.time_constant_s).abs() < 1e-12);
    s.frequency_hz = 5.0;
    assert!((batch_dt_s(&fish, &s) - 1.0 / (5.0 * 64.0)).abs() < 1e-12);
}
