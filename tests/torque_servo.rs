//! The torque-limited servo of docs/model.md section 3: with a torque that never runs out it is
//! the lag servo (the steady speed within 1e-4 at the defaults and the studies' corners); where
//! the HS-5646WP runs out, every joint torque stays on the motor's speed-torque line, the joints
//! fall behind their commands and the tail's amplitude shrinks.

mod common;

use common::*;
use robofish::model::{Fish, HydroModel, ServoModel, SwimSettings};
use robofish::sim::{RunSpec, run};

fn speed_m_s(spec: &RunSpec) -> f64 {
    run(spec, &mut |_| {})
        .expect("the run")
        .swim
        .expect("a window")
        .speed_m_s
}

#[test]
fn with_a_torque_that_never_runs_out_it_is_the_lag_servo() {
    let mut strong = Fish::prototype();
    strong.servo.stall_torque_n_m = 1e9;
    let d = SwimSettings::defaults(&strong);
    let at = |f: f64, a: f64, l: f64| gait_at(&strong, f, a, l);
    // The defaults and the corners of the studies' sweeps (TBF, amplitude, wavelength).
    let points = [
        d,
        at(0.05, 0.1, 0.6),
        at(5.0, 0.1, 0.6),
        at(5.0, 0.1, 2.5),
        at(1.0, 0.25, 0.75),
        at(1.0, 0.02, 1.5),
        at(4.0, 0.1, 0.4),
        at(4.0, 0.1, 4.0),
    ];
    let compared: Vec<(SwimSettings, f64, f64)> = in_parallel(&points, |&s| {
        let mut spec = RunSpec::new(strong.clone());
        spec.settings = s;
        spec.duration_s = 1.0;
        // The prototype's batch step: a motor this strong never holds a joint, so its own time
        // scale (which bounds the batch step, and is a hundred-billionth of a second here) never
        // comes into play.
        let mut spec = spec.at_batch_step();
        spec.dt_s = robofish::sim::batch_dt_s(&Fish::prototype(), &s);
        let mut lag = spec.clone();
        lag.servo = ServoModel::Lag;
        let mut torque = spec;
        torque.servo = ServoModel::Torque;
        (s, speed_m_s(&lag), speed_m_s(&torque))
    });
    for (s, lag, torque) in compared {
        let relative = (torque / lag - 1.0).abs();
        println!(
            "f {} Hz, a {} BL, lambda {} m: U lag {lag:.6}, torque {torque:.6} m/s, relative {relative:.1e}",
            s.frequency_hz, s.tail_amplitude_bl, s.wavelength_m
        );
        assert!(relative < 1e-4, "{s:?}: lag {lag}, torque {torque}");
    }
}

#[test]
fn where_the_motor_runs_out_the_torque_stays_on_its_line_and_the_tail_swings_less() {
    let fish = Fish::prototype();
    let stall = fish.servo.stall_torque_n_m;
    let no_load = fish.servo.max_rate_rad_s;
    let steps = 20_000; // 20 s at 1 ms, 40 beats at 2 Hz
    let run_with = |servo: ServoModel| {
        let mut sim = simulation(fish.clone(), HydroModel::Lighthill, servo, 1e-3);
        samples(&mut sim, &inputs(2.0, 0.0), steps)
    };
    let limited = run_with(ServoModel::Torque);
    let lag = run_with(ServoModel::Lag);
    let mut held = 0usize;
    for s in &limited {
        for j in 0..2 {
            let w = s.joint_rate_rad_s[j] / no_load;
            let (lo, hi) = (-stall * (1.0 + w), stall * (1.0 - w));
            let tau = s.joint_torque_n_m[j];
            assert!(
                tau >= lo - 1e-9 && tau <= hi + 1e-9,
                "t {} s, joint {}: {tau} N m outside [{lo}, {hi}] at {} rad/s",
                s.time_s,
                j + 1,
                s.joint_rate_rad_s[j]
            );
        }
        held += usize::from(s.torque_limited[0] || s.torque_limited[1]);
    }
    assert!(
        held > steps / 2,
        "held at the limit in {held} of {steps} steps"
    );
    // The lag servo asks more than the motor has: beyond the stall torque itself.
    let lag_peak = lag
        .iter()
        .map(|s| s.joint_torque_n_m[0].abs().max(s.joint_torque_n_m[1].abs()))
        .fold(0.0, f64::max);
    assert!(
        lag_peak > 1.5 * stall,
        "the lag servo's peak is {lag_peak} N m"
    );
    // Over the last 10 s: the tail joint's swing, and how far it trails its command.
    let late = |v: &[robofish::sim::StepSample], f: &dyn Fn(&robofish::sim::StepSample) -> f64| {
        v[steps / 2..]
            .iter()
            .map(f)
            .fold(0.0, |a: f64, b| a.max(b.abs()))
    };
    let swing_limited = late(&limited, &|s| s.joint_rad[1]);
    let swing_lag = late(&lag, &|s| s.joint_rad[1]);
    let command = late(&limited, &|s| s.joint_command_rad[1]);
    assert!(
        swing_limited < 0.8 * swing_lag,
        "joint 2 swings {swing_limited} rad limited, {swing_lag} rad with the lag servo"
    );
    assert!(swing_lag < command * 1.01);
    let trail = late(&limited, &|s| s.joint_command_rad[1] - s.joint_rad[1]);
    let trail_lag = late(&lag, &|s| s.joint_command_rad[1] - s.joint_rad[1]);
    assert!(
        trail > 1.5 * trail_lag,
        "joint 2 trails by {trail} rad limited, {trail_lag} rad with the lag servo"
    );
}

#[test]
fn the_speed_rises_with_the_frequency_then_falls_once_the_torque_runs_out() {
    let fish = Fish::prototype();
    let speeds: Vec<(f64, f64)> = in_parallel(&[0.5, 1.0, 1.5, 3.0, 5.0], |&f| {
        let mut spec = RunSpec::new(fish.clone());
        spec.settings.frequency_hz = f;
        spec.duration_s = 1.0;
        (f, speed_m_s(&spec.at_batch_step()))
    });
    println!("{speeds:?}");
    let u = |i: usize| speeds[i].1;
    assert!(u(0) < u(1) && u(1) < u(2), "{speeds:?}");
    assert!(u(3) < u(2) && u(4) < u(3), "{speeds:?}");
}
