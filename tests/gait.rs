//! The gait: the chord fit on the wave, the sinusoid match, phase continuity, clamping, the
//! servo's rate limit.

mod common;

use common::*;
use robofish::model::gait::soft_start;
use robofish::model::wave::BodyWave;
use robofish::model::{Fish, GaitKind, GaitShape, HydroModel, ServoModel, ShapeParams};
use std::f64::consts::PI;

fn shape(a_t: f64, lambda: f64, r: f64, gait: GaitKind) -> GaitShape {
    GaitShape::new(
        &Fish::prototype(),
        ShapeParams {
            tail_amplitude_bl: a_t,
            wavelength_m: lambda,
            envelope_ratio: r,
            gait,
        },
    )
    .unwrap()
}

/// Property 4: the link ends that the joint commands put in the head frame lie on the wave, at
/// every phase, during the soft start and after it, through the phase table.
#[test]
fn chord_fit_link_ends_lie_on_the_wave() {
    let [l1, l2] = Fish::prototype().fitted_link_lengths_m();
    let cases = [(0.1, 1.0, 0.0868), (0.2, 0.6, 0.0868), (0.05, 2.0, 4.175)];
    for (&(a_t, lambda, r), tabulated_start) in cases.iter().flat_map(|c| [(c, false), (c, true)]) {
        let mut g = shape(a_t, lambda, r, GaitKind::Lighthill);
        if tabulated_start {
            g = g.with_soft_start_table();
        }
        let mut worst = 0f64;
        for i in 0..4000 {
            let theta = i as f64 * 0.00731;
            let q = g.joint_angles(theta);
            let scale = soft_start(theta).v;
            // Joint 2 and the tail tip in the head frame: s backwards from joint 1, lateral left.
            let b1 = -q[0].v;
            let b2 = -(q[0].v + q[1].v);
            let (s1, y1) = (l1 * b1.cos(), l1 * b1.sin());
            let (s2, y2) = (s1 + l2 * b2.cos(), y1 + l2 * b2.sin());
            worst = worst
                .max((y1 - g.wave.lateral_m(s1, theta, scale)).abs())
                .max((y2 - g.wave.lateral_m(s2, theta, scale)).abs());
        }
        assert!(
            worst < 1e-9,
            "a_T {a_t}, lambda {lambda}: {worst:e} m off the wave"
        );
    }
}

#[test]
fn envelope_reaches_the_tail_amplitude_exactly_at_the_tail() {
    let fish = Fish::prototype();
    let bl = fish.body_length_m();
    for &(a_t, r) in &[(0.1, 0.0868), (0.00464, 4.175), (0.134, 0.0868), (0.2, 0.0)] {
        let w = BodyWave::new(bl, 0.47, a_t, r, 1.0);
        assert!(
            (w.envelope_m(0.47) - a_t * bl).abs() < 1e-15,
            "a_T {a_t}, r {r}"
        );
        assert!(w.envelope_m(0.0).abs() < 1e-18);
    }
}

#[test]
fn sinusoid_joints_move_in_phase_with_the_lighthill_tail_amplitude() {
    let g = shape(0.1, 1.0, 0.0868, GaitKind::Sinusoid);
    let l = shape(0.1, 1.0, 0.0868, GaitKind::Lighthill);
    assert_eq!(g.tail_tip_amplitude_m, l.tail_tip_amplitude_m);
    for i in 0..100 {
        let theta = 4.0 * PI + i as f64 * 0.0631;
        let q = g.joint_angles(theta);
        // In phase: the ratio of the joints is fixed.
        let k = q[0].v * g.lighthill_joint_amplitude_rad[1]
            - q[1].v * g.lighthill_joint_amplitude_rad[0];
        assert!(k.abs() < 1e-12);
    }
    assert!(
        g.sinusoid_scale > 0.0 && g.sinusoid_scale < 1.0,
        "kappa {}",
        g.sinusoid_scale
    );
}

/// The phase is integrated: changing the frequency mid-run never jumps the wave or the commands.
#[test]
fn phase_and_commands_are_continuous_when_the_frequency_changes() {
    let mut sim = simulation(
        Fish::prototype(),
        HydroModel::Lighthill,
        ServoModel::Lag,
        1e-3,
    );
    let mut s = samples(&mut sim, &inputs(1.0, 0.0), 3_337);
    s.pop();
    s.extend(samples(&mut sim, &inputs(2.0, 0.0), 2_000));
    let dt = 1e-3;
    let mut biggest_before = 0f64;
    for (k, w) in s.windows(2).enumerate() {
        let dtheta = w[1].phase_rad - w[0].phase_rad;
        let f = w[0].frequency_hz;
        assert!(
            (dtheta - 2.0 * PI * f * dt).abs() < 1e-12,
            "phase jumped at step {k}"
        );
        let dq = (w[1].joint_command_rad[1] - w[0].joint_command_rad[1]).abs();
        if k < 3_336 {
            biggest_before = biggest_before.max(dq);
        } else {
            // At twice the frequency the command moves at most twice as far per step.
            assert!(
                dq <= 2.0 * biggest_before + 1e-9,
                "command jumped {dq} at step {k}"
            );
        }
    }
}

#[test]
fn commands_are_clamped_at_the_joint_limit() {
    let fish = Fish::prototype();
    let limit = fish.joint_limit_rad;
    let mut sim = simulation(fish, HydroModel::Lighthill, ServoModel::Lag, 1e-3);
    // A bias near the limit plus the beat pushes the commands past it.
    let s = samples(&mut sim, &inputs(1.0, 55f64.to_radians()), 8_000);
    let mut clamped = 0;
    for x in &s {
        for j in 0..2 {
            assert!(x.joint_command_rad[j].abs() <= limit + 1e-15);
            assert!(
                x.joint_rad[j].abs() <= limit + 1e-6,
                "joint {j} at {}",
                x.joint_rad[j]
            );
            if x.joint_clamped[j] {
                clamped += 1;
                assert_eq!(x.joint_command_rad[j].abs(), limit);
                assert_eq!(x.joint_command_rate_rad_s[j], 0.0);
            }
        }
    }
    assert!(clamped > 100, "the limit was reached only {clamped} times");
}

#[test]
fn the_servo_never_exceeds_its_top_speed() {
    let fish = Fish::prototype();
    let w_max = fish.servo.max_rate_rad_s;
    let mut sim = simulation(fish, HydroModel::Lighthill, ServoModel::Lag, 1e-3);
    sim.set_shape(ShapeParams {
        tail_amplitude_bl: 0.2,
        wavelength_m: 1.0,
        envelope_ratio: 0.0868,
        gait: GaitKind::Lighthill,
    })
    .unwrap();
    let s = samples(&mut sim, &inputs(3.0, 0.0), 6_000);
    let peak_command = s
        .iter()
        .map(|x| x.joint_command_rate_rad_s[1].abs())
        .fold(0.0, f64::max);
    assert!(
        peak_command > 2.0 * w_max,
        "the test needs commands faster than the servo"
    );
    for x in &s {
        for j in 0..2 {
            assert!(
                x.joint_rate_rad_s[j].abs() <= w_max,
                "{} rad/s",
                x.joint_rate_rad_s[j]
            );
        }
    }
}

#[test]
fn unreachable_amplitudes_and_bad_wavelengths_are_refused() {
    let fish = Fish::prototype();
    let try_shape = |a_t: f64, lambda: f64| {
        GaitShape::new(
            &fish,
            ShapeParams {
                tail_amplitude_bl: a_t,
                wavelength_m: lambda,
                envelope_ratio: 0.0868,
                gait: GaitKind::Lighthill,
            },
        )
    };
    assert!(try_shape(0.25, 1.0).is_ok());
    let steep = try_shape(0.5, 0.2).unwrap_err().to_string();
    assert!(steep.contains("chord fit cannot follow"), "{steep}");
    assert!(
        try_shape(0.7, 1.0)
            .unwrap_err()
            .to_string()
            .contains("from 0 to")
    );
    assert!(try_shape(-0.1, 1.0).is_err());
    assert!(try_shape(f64::NAN, 1.0).is_err());
    assert!(
        try_shape(0.1, 0.0)
            .unwrap_err()
            .to_string()
            .contains("wavelength")
    );
}
