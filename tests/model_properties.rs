//! The properties of docs/model.md section 8 that any correct implementation has.

mod common;

use common::*;
use robofish::model::{Fish, GaitKind, HydroModel, ServoModel, Vec2};
use robofish::sim::{RunSpec, run};

fn max_drift<T>(samples: &[T], f: impl Fn(&T) -> f64) -> f64 {
    samples.iter().map(f).fold(0.0, |a: f64, b| a.max(b.abs()))
}

/// Property 1: in a vacuum the centre of mass stays put and the angular momentum stays zero.
fn vacuum_case(servo: ServoModel, frequency_hz: f64, tolerance: f64) {
    let mut sim = simulation(vacuum_fish(), HydroModel::Lighthill, servo, 1e-3);
    let s = samples(&mut sim, &inputs(frequency_hz, 0.0), 10_000);
    let c0 = s[0].centre_of_mass_m;
    let drift = max_drift(&s, |x| (x.centre_of_mass_m - c0).norm());
    let spin = max_drift(&s, |x| x.angular_momentum_kg_m2_s);
    assert!(
        drift < tolerance,
        "{servo:?} at {frequency_hz} Hz: C drifted {drift:e} m"
    );
    assert!(
        spin < tolerance,
        "{servo:?} at {frequency_hz} Hz: L reached {spin:e}"
    );
    // The joints really moved: the test is not vacuous.
    let swing = max_drift(&s, |x| x.joint_rad[1]);
    assert!(swing > 0.1, "joint 2 only swung {swing} rad");
}

#[test]
fn vacuum_ideal_servo_conserves_centre_and_angular_momentum() {
    vacuum_case(ServoModel::Ideal, 1.0, 1e-9);
}

#[test]
fn vacuum_lag_servo_conserves_centre_and_angular_momentum() {
    vacuum_case(ServoModel::Lag, 1.0, 1e-6);
}

#[test]
fn vacuum_lag_servo_conserves_even_when_saturated() {
    let mut sim = simulation(vacuum_fish(), HydroModel::Lighthill, ServoModel::Lag, 1e-3);
    let s = samples(&mut sim, &inputs(2.5, 0.0), 3000);
    let peak = max_drift(&s, |x| x.joint_rate_rad_s[0].max(x.joint_rate_rad_s[1]));
    assert!(
        peak > 0.9 * 5.24,
        "servo not saturated at 2.5 Hz: peak {peak} rad/s"
    );
    vacuum_case(ServoModel::Lag, 2.5, 1e-6);
}

#[test]
fn vacuum_torque_servo_conserves_centre_and_angular_momentum() {
    vacuum_case(ServoModel::Torque, 1.0, 1e-6);
    vacuum_case(ServoModel::Torque, 2.5, 1e-6);
}

/// Property 2: in an ideal fluid (added mass, no drag) the fluid-augmented momenta stay zero.
fn ideal_fluid_case(servo: ServoModel, tolerance: f64) {
    let mut sim = simulation(ideal_fluid_fish(), HydroModel::Resistive, servo, 1e-3);
    let s = samples(&mut sim, &inputs(1.0, 0.0), 10_000);
    let p = max_drift(&s, |x| x.momentum_kg_m_s.norm());
    let l = max_drift(&s, |x| x.angular_momentum_kg_m2_s);
    assert!(p < tolerance, "{servo:?}: momentum reached {p:e}");
    assert!(l < tolerance, "{servo:?}: angular momentum reached {l:e}");
    // The added mass makes the fish move even without drag, so C does move here.
    let moved = (s.last().unwrap().centre_of_mass_m - s[0].centre_of_mass_m).norm();
    assert!(moved > 1e-3, "ideal fluid: C moved only {moved} m");
}

#[test]
fn ideal_fluid_ideal_servo_conserves_momenta() {
    ideal_fluid_case(ServoModel::Ideal, 1e-9);
}

#[test]
fn ideal_fluid_lag_servo_conserves_momenta() {
    ideal_fluid_case(ServoModel::Lag, 1e-6);
}

#[test]
fn ideal_fluid_torque_servo_conserves_momenta() {
    ideal_fluid_case(ServoModel::Torque, 1e-6);
}

fn spec_with(f: impl FnOnce(&mut RunSpec)) -> RunSpec {
    let mut spec = RunSpec::new(Fish::prototype());
    spec.duration_s = 35.0;
    f(&mut spec);
    spec
}

/// Property 3: no amplitude, no motion.
#[test]
fn zero_amplitude_gives_no_motion() {
    let spec = spec_with(|s| s.settings.tail_amplitude_bl = 0.0);
    let mut worst = 0f64;
    let mut start = None;
    let out = run(&spec, &mut |s| {
        let c0 = *start.get_or_insert(s.centre_of_mass_m);
        worst = worst
            .max((s.centre_of_mass_m - c0).norm())
            .max(s.heading_rad.abs())
    })
    .unwrap();
    assert_eq!(worst, 0.0);
    assert_eq!(out.swim.unwrap().speed_m_s, 0.0);
}

/// Property 3: without bias the fish swims straight.
#[test]
fn no_bias_swims_straight() {
    let out = run(&spec_with(|_| {}), &mut |_| {}).unwrap();
    let w = out.swim.unwrap();
    assert!(
        w.mean_yaw_rate_deg_s.abs() < 0.5,
        "yaw rate {}",
        w.mean_yaw_rate_deg_s
    );
}

/// Property 3 and the steering sign: a positive bias held turns the fish left (psi increases),
/// a negative one right.
#[test]
fn positive_bias_turns_left_and_negative_right() {
    for (bias_deg, sign) in [(10.0f64, 1.0), (-10.0, -1.0)] {
        let mut sim = simulation(
            Fish::prototype(),
            HydroModel::Lighthill,
            ServoModel::Lag,
            1e-3,
        );
        let s = samples(&mut sim, &inputs(1.0, bias_deg.to_radians()), 20_000);
        let (first, last) = (&s[5000], s.last().unwrap());
        let turned = last.heading_rad - first.heading_rad;
        assert!(
            sign * turned > 0.2,
            "bias {bias_deg} deg turned the heading by {turned} rad"
        );
        // And the tail is bent to that side: the mean command of joint 2 is -b.
        let mean_q2 = s[5000..]
            .iter()
            .map(|x| x.joint_command_rad[1])
            .sum::<f64>()
            / (s.len() - 5000) as f64;
        assert!(-sign * mean_q2 > 0.0);
    }
}

/// Property 4: halving dt changes U by less than 0.5 %.
#[test]
fn halving_the_step_changes_speed_by_under_half_a_percent() {
    let u = |dt: f64| {
        let out = run(&spec_with(|s| s.dt_s = dt), &mut |_| {}).unwrap();
        out.swim.unwrap().speed_m_s
    };
    let (coarse, fine) = (u(1e-3), u(5e-4));
    let change = (coarse - fine).abs() / fine;
    assert!(change < 5e-3, "U {coarse} vs {fine}: {change:e}");
}

/// Property 5: the joints' mean power balances the change of kinetic energy and the water's
/// work, to 1e-3 relative, for both gaits and both hydro models.
#[test]
fn energy_balances_over_the_window() {
    for gait in GaitKind::ALL {
        for hydro in [HydroModel::Lighthill, HydroModel::Resistive] {
            let spec = spec_with(|s| {
                s.settings.gait = gait;
                s.hydro = hydro;
            });
            let out = run(&spec, &mut |_| {}).unwrap();
            let e = out.swim.unwrap().energy;
            assert!(
                e.mean_joint_power_w > 1e-3,
                "{gait} / {}: {e:?}",
                hydro.name()
            );
            assert!(e.relative_error < 1e-3, "{gait} / {}: {e:?}", hydro.name());
        }
    }
}

/// Property 5 where the torque-limited servo runs out of torque most of the time: the motor's
/// work still balances the energy.
#[test]
fn energy_balances_while_the_torque_runs_out() {
    let spec = spec_with(|s| {
        s.servo = ServoModel::Torque;
        s.settings.frequency_hz = 2.0;
    });
    let w = run(&spec, &mut |_| {}).unwrap().swim.unwrap();
    assert!(
        w.torque_limited_share > 0.5,
        "limited {} of the time",
        w.torque_limited_share
    );
    assert!(w.energy.relative_error < 1e-3, "{:?}", w.energy);
}

/// A physically plausible swimmer at the defaults, and the reference figures of docs/model.md
/// section 9 to well under 0.1 %.
#[test]
fn defaults_reproduce_the_reference_figures() {
    let out = run(&spec_with(|s| s.duration_s = 40.0), &mut |_| {}).unwrap();
    let w = out.swim.unwrap();
    let close = |x: f64, reference: f64, tol: f64, what: &str| {
        assert!(
            ((x - reference) / reference).abs() < tol,
            "{what}: {x} against the reference {reference}"
        );
    };
    close(w.speed_m_s, 0.40563, 1e-4, "U");
    close(w.strouhal.unwrap(), 0.205, 5e-3, "St");
    close(w.yaw_amplitude_deg, 3.66, 5e-3, "yaw amplitude");
    close(w.lighthill_efficiency, 0.703, 1e-3, "eta_LH");
    close(w.froude_efficiency.unwrap(), 0.471, 1e-3, "eta_F");
    close(
        w.cost_of_transport_j_m.unwrap(),
        0.927,
        1e-3,
        "cost of transport",
    );
    close(w.peak_joint_torque_n_m, 0.517, 1e-3, "peak torque");
    close(out.displacement_30s_m.unwrap(), 10.76, 1e-3, "D_LH");
    let sinusoid = run(
        &spec_with(|s| s.settings.gait = GaitKind::Sinusoid),
        &mut |_| {},
    )
    .unwrap();
    close(
        sinusoid.swim.unwrap().speed_m_s,
        0.27896,
        1e-4,
        "U (sinusoid)",
    );
    close(sinusoid.displacement_30s_m.unwrap(), 6.972, 1e-3, "D_sin");
}

#[test]
fn a_short_run_is_lengthened_to_the_minimum_window() {
    let out = run(&spec_with(|s| s.duration_s = 1.0), &mut |_| {}).unwrap();
    let w = out.swim.unwrap();
    assert!(w.window_start_s >= 30.0 - 1e-6);
    assert!(
        (out.duration_run_s - 35.0).abs() < 2e-3,
        "ran {}",
        out.duration_run_s
    );
    // At a low frequency the 20-period rule dominates: 0.5 Hz needs 40 s + 10 s.
    let out = run(
        &spec_with(|s| {
            s.duration_s = 1.0;
            s.settings.frequency_hz = 0.5;
        }),
        &mut |_| {},
    )
    .unwrap();
    assert!(
        (out.duration_run_s - 50.0).abs() < 2e-3,
        "ran {}",
        out.duration_run_s
    );
}

#[test]
fn navigation_reaches_a_goal_to_the_side() {
    let bl = Fish::prototype().body_length_m();
    let spec = spec_with(|s| s.goal_m = Some(Vec2::new(10.0 * bl, 3.0 * bl)));
    let out = run(&spec, &mut |_| {}).unwrap();
    let nav = out.navigation.unwrap();
    assert!(nav.arrived, "{nav:?}");
    let t = nav.time_to_arrive_s.unwrap();
    assert!(t > 10.0 && t < 60.0, "arrived after {t} s");
    assert!(nav.final_distance_m < 0.5 * bl);
}
