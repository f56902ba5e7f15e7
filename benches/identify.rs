//! `robofish identify`'s cost: ten 60 s runs of a hidden fish (the plan's segments, looped to
//! a minute each, filmed at 30 fps with 1 mm of noise) fitted for all eight coefficients on
//! every core; three fits, each timed, the median and the spread printed with what was
//! recovered. Not criterion: one sample is a whole fit of half a minute or more.

use robofish::identify::plan;
use robofish::identify::synthetic::{self, CameraModel, Truth};
use robofish::identify::{Candidate, Coefficient, FitSettings, fit, shooting};
use robofish::model::{Fish, Vec2};
use std::time::Instant;

fn main() {
    let file_fish = Fish::prototype();
    let mut fish = Fish::prototype();
    fish.fluid.normal_drag *= 1.4;
    fish.fluid.tangential_drag *= 0.7;
    fish.fluid.added_mass_scale = 1.3;
    fish.fluid.lighthill_scale = 0.75;
    fish.servo.stall_torque_n_m *= 0.7;
    fish.servo.max_rate_rad_s *= 0.8;
    fish.servo.time_constant_s *= 1.3;
    let truth = Truth {
        fish: fish.clone(),
        trim_rad: [0.0; 2],
    };
    let camera = CameraModel {
        delay_s: 0.05,
        ..CameraModel::default()
    };
    // Ten runs of a minute: each the plan's segments in turn, from segment k on, until 60 s.
    let segments = plan::segments();
    let runs: Vec<_> = (0..10)
        .map(|k| {
            let mut chosen = Vec::new();
            let mut t = 0.0;
            let mut i = k;
            while t < 60.0 {
                let s = segments[i % segments.len()].clone();
                t += s.duration_s + plan::REST_S;
                chosen.push(s);
                i += 1;
            }
            let profile = plan::profile(&file_fish, &chosen, None);
            let mut commands = synthetic::commands(&file_fish, &profile).unwrap();
            let ticks = (60.0 / synthetic::TICK_S) as usize + 1;
            commands.tick_time_s.truncate(ticks);
            commands.joint_command_rad.truncate(ticks);
            commands.frequency_hz.truncate(ticks);
            commands.steering_rad.truncate(ticks);
            commands.tail_amplitude_bl.truncate(ticks);
            synthetic::filmed(
                &commands,
                &truth,
                &camera,
                (Vec2::zeros(), 0.3 * k as f64),
                k as u64,
            )
            .unwrap()
        })
        .collect();
    let measured_s: f64 = runs.iter().map(|r| r.measured_span_s()).sum();
    let windows = shooting::windows(&runs, 2.0);
    let nominal = Candidate::of(file_fish);
    let fitted = Coefficient::ALL.to_vec();
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..3 {
        let started = Instant::now();
        let f = fit(
            &nominal,
            &fitted,
            &runs,
            &windows,
            &FitSettings::default(),
            &|_| {},
        )
        .unwrap();
        times.push(started.elapsed().as_secs_f64());
        last = Some(f);
    }
    times.sort_by(f64::total_cmp);
    let f = last.unwrap();
    println!(
        "identify: {} runs, {:.0} s measured, {} windows, {} coefficients, on {} threads",
        runs.len(),
        measured_s,
        windows.len(),
        fitted.len(),
        rayon::current_num_threads()
    );
    println!(
        "  fit: median {:.1} s (min {:.1}, max {:.1}) over {} fits; {} evaluations, {} iterations; \
         {:.2} s of fit per minute of run",
        times[1],
        times[0],
        times[2],
        times.len(),
        f.evaluations,
        f.iterations,
        times[1] / (measured_s / 60.0)
    );
    let truth = Candidate {
        camera_delay_s: camera.delay_s,
        ..Candidate::of(fish.clone())
    };
    for c in &fitted {
        let want = c.get(&truth);
        let got = c.get(&f.best);
        println!(
            "  {:<13} true {want:.4}  fitted {got:.4}  ({:+.1} %)",
            c.name(),
            if want != 0.0 {
                100.0 * (got / want - 1.0)
            } else {
                0.0
            }
        );
    }
}
