//! `robofish identify plan`: a profile that makes the coefficients identifiable at the tank.
//! Each segment pins something (steady TBFs the thrust and drag balance, steps the added mass,
//! coast-downs the skin friction, turns the sideways drag, high TBFs the servo's torque), and
//! each is short enough that the fish, swimming open loop, stays in the tank; rests between
//! them let it glide to a stop and the operator aim it again.

use crate::config::profile::{Interpolation, Keyframe, Profile};
use crate::model::{Fish, Param, SwimSettings};
use crate::sim::run::{RunSpec, run};

/// One segment of the plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    pub what: &'static str,
    /// What it pins, for the plan's description and docs/identify.md.
    pub pins: &'static str,
    pub frequency_hz: f64,
    pub tail_amplitude_bl: f64,
    /// Steering (deg); a zig-zag flips it every `flip_s`.
    pub steering_deg: f64,
    pub flip_s: Option<f64>,
    pub duration_s: f64,
}

/// The rest after each segment (s): the tail straight, the fish gliding to a stop.
pub const REST_S: f64 = 12.0;

/// The segments, before they are fitted to a tank.
pub fn segments() -> Vec<Segment> {
    let straight = |f: f64, a: f64| Segment {
        what: "straight",
        pins: "thrust against drag: C_L with C_n and C_t at this TBF; the step into it, C_a",
        frequency_hz: f,
        tail_amplitude_bl: a,
        steering_deg: 0.0,
        flip_s: None,
        duration_s: 12.0,
    };
    let turn = |s: f64| Segment {
        what: "steady turn",
        pins: "the turning radius: C_n against C_L",
        frequency_hz: 1.2,
        tail_amplitude_bl: 0.12,
        steering_deg: s,
        flip_s: None,
        duration_s: 10.0,
    };
    vec![
        straight(0.6, 0.12),
        straight(1.0, 0.12),
        straight(1.4, 0.12),
        straight(1.8, 0.10),
        Segment {
            what: "torque",
            pins: "the servo's torque and speed: past the peak of speed against TBF",
            frequency_hz: 2.4,
            tail_amplitude_bl: 0.18,
            steering_deg: 0.0,
            flip_s: None,
            duration_s: 8.0,
        },
        turn(10.0),
        turn(-10.0),
        turn(20.0),
        turn(-20.0),
        Segment {
            what: "zig-zag",
            pins: "the yaw response: C_a and C_n, the steering's lag",
            frequency_hz: 1.2,
            tail_amplitude_bl: 0.12,
            steering_deg: 20.0,
            flip_s: Some(2.0),
            duration_s: 12.0,
        },
    ]
}

/// Each segment shortened, where it must be, so that the fish (as the model predicts it)
/// covers at most `run_m` of the tank in a straight segment and turns within its width.
/// Returns the segments and what was shortened.
pub fn fit_to_tank(fish: &Fish, segments: Vec<Segment>, run_m: f64) -> (Vec<Segment>, Vec<String>) {
    let mut notes = Vec::new();
    let out = segments
        .into_iter()
        .map(|mut s| {
            if s.steering_deg == 0.0 || s.flip_s.is_some() {
                let speed = predicted_speed_m_s(fish, s.frequency_hz, s.tail_amplitude_bl);
                // The glide after it carries the fish about a further second of swimming.
                let longest = (run_m / speed.max(0.05) - 1.0).max(3.0);
                // Whole seconds, and the note says the duration the plan holds.
                let shortened = longest.floor();
                if s.duration_s > shortened {
                    notes.push(format!(
                        "{} at {:.1} Hz: {:.0} s, shortened from {:.0} s (the model's {:.2} m/s \
                         in a {run_m:.1} m run)",
                        s.what, s.frequency_hz, shortened, s.duration_s, speed
                    ));
                    s.duration_s = shortened;
                }
            }
            s
        })
        .collect();
    (out, notes)
}

/// The model's steady speed at `f` and `a` (the fish file's other defaults).
pub fn predicted_speed_m_s(fish: &Fish, frequency_hz: f64, tail_amplitude_bl: f64) -> f64 {
    let mut spec = RunSpec::new(fish.clone());
    spec.settings = SwimSettings {
        frequency_hz,
        tail_amplitude_bl,
        ..SwimSettings::defaults(fish)
    };
    spec.duration_s = 20.0;
    let spec = spec.at_batch_step();
    run(&spec, &mut |_| {})
        .ok()
        .and_then(|o| o.swim.map(|r| r.speed_m_s))
        .unwrap_or(0.3)
}

/// The plan as a profile (hold interpolation; every segment followed by a rest).
pub fn profile(fish: &Fish, segments: &[Segment], fish_path: Option<&std::path::Path>) -> Profile {
    let defaults = SwimSettings::defaults(fish);
    let mut keyframes = Vec::new();
    let mut t = 0.0;
    let mut key = |t: f64, f: f64, a: f64, steer: f64| {
        let mut k = Keyframe::at(t);
        k.set(Param::Frequency, f);
        k.set(Param::Amplitude, a);
        k.set(Param::Wavelength, defaults.wavelength_m);
        k.set(Param::EnvelopeRatio, defaults.envelope_ratio);
        k.set(Param::Steering, steer);
        keyframes.push(k);
    };
    for s in segments {
        match s.flip_s {
            Some(flip) => {
                let mut at = 0.0;
                let mut sign = 1.0;
                while at < s.duration_s - 1e-9 {
                    key(
                        t + at,
                        s.frequency_hz,
                        s.tail_amplitude_bl,
                        sign * s.steering_deg,
                    );
                    sign = -sign;
                    at += flip;
                }
            }
            None => key(t, s.frequency_hz, s.tail_amplitude_bl, s.steering_deg),
        }
        t += s.duration_s;
        // The rest: the tail straight at a slow beat's phase, the fish gliding.
        key(t, s.frequency_hz.min(1.0), 0.0, 0.0);
        t += REST_S;
    }
    key(t, defaults.frequency_hz, 0.0, 0.0);
    let description = segments
        .iter()
        .map(|s| {
            format!(
                "{} {:.1} Hz {:.2} BL {:+.0} deg for {:.0} s: {}",
                s.what, s.frequency_hz, s.tail_amplitude_bl, s.steering_deg, s.duration_s, s.pins
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    Profile {
        name: "identify plan".into(),
        description: format!(
            "Swims segments that pin the simulator's coefficients, each followed by a {REST_S:.0} \
             s rest to glide and re-aim the fish: {description}"
        ),
        fish: fish_path.map(std::path::Path::to_path_buf),
        interpolation: Interpolation::Hold,
        looped: false,
        keyframes,
        route_m: vec![],
    }
}
