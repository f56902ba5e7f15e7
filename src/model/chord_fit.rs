//! Inverse kinematics of the Lighthill gait: fit the two rear links to the body wave as chords
//! (docs/model.md section 2).
//!
//! Link 1 spans from joint 1 (`s = 0`, on the head's axis) to the point `s_1` of the wave at
//! distance `l_1`; link 2 from `s_1` to the point `s_2` at distance `l_2` from it. Each end is the
//! single root of a distance equation on a bracket where it changes sign, found by Newton's
//! method kept inside the bracket (bisection when a step would leave it).

use super::jet::Jet;
use super::scalar::Scalar;
use super::wave::BodyWave;

/// Root tolerance on `s` in metres (docs/model.md section 2 asks for 1e-12 m; this is tighter).
const ROOT_TOLERANCE_M: f64 = 1e-13;
const MAX_ITERATIONS: usize = 100;

/// The fitted link ends: distances behind joint 1 along the head's axis, in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChordEnds {
    /// Where link 1 ends: distance behind joint 1 along the head's axis.
    pub s1_m: f64,
    /// Where link 2 ends (the tail tip), the same way.
    pub s2_m: f64,
}

/// `|P(s) - P(s_from)|^2 - length^2` for the points `P(s) = (s, h(s))` of the wave.
#[inline]
fn chord_residual<T: Scalar>(
    wave: &BodyWave,
    s: T,
    s_from: T,
    h_from: T,
    length_m: f64,
    theta: T,
    scale: T,
) -> (T, T) {
    let h = wave.lateral_m(s, theta, scale);
    let ds = s - s_from;
    let dh = h - h_from;
    let residual = ds * ds + dh * dh - length_m * length_m;
    let derivative = (ds + dh * wave.slope(s, theta, scale)) * 2.0;
    (residual, derivative)
}

/// The root of `chord_residual` in `(s_from, s_from + length]`, plain f64.
fn solve_chord(
    wave: &BodyWave,
    s_from: f64,
    h_from: f64,
    length_m: f64,
    theta: f64,
    scale: f64,
) -> f64 {
    let (mut lo, mut hi) = (s_from, s_from + length_m);
    // Start from the point at distance `length` measured along the chord's straight-line guess.
    let h_end = wave.lateral_m(hi, theta, scale) - h_from;
    let mut s = if h_end.abs() < length_m {
        s_from + (length_m * length_m - h_end * h_end).sqrt()
    } else {
        0.5 * (lo + hi)
    };
    for _ in 0..MAX_ITERATIONS {
        let (g, dg) = chord_residual(wave, s, s_from, h_from, length_m, theta, scale);
        if g < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
        let mut next = s - g / dg;
        if !(next > lo && next < hi && next.is_finite()) {
            next = 0.5 * (lo + hi);
        }
        let step = (next - s).abs();
        s = next;
        if step < ROOT_TOLERANCE_M || hi - lo < ROOT_TOLERANCE_M {
            break;
        }
    }
    s
}

/// The link ends at phase `theta_rad`, the wave scaled by `amplitude_scale`.
pub fn chord_ends(
    wave: &BodyWave,
    link_lengths_m: [f64; 2],
    theta_rad: f64,
    amplitude_scale: f64,
) -> ChordEnds {
    let [l1, l2] = link_lengths_m;
    let s1 = solve_chord(wave, 0.0, 0.0, l1, theta_rad, amplitude_scale);
    let h1 = wave.lateral_m(s1, theta_rad, amplitude_scale);
    let s2 = solve_chord(wave, s1, h1, l2, theta_rad, amplitude_scale);
    ChordEnds { s1_m: s1, s2_m: s2 }
}

/// Joint angles `[q_1, q_2]` of the chord fit (no steering bias, no clamp), as jets in `theta`.
///
/// `amplitude_scale` is a jet too, so that the soft start's dependence on the phase is carried
/// into the derivatives.
pub fn joint_angles(
    wave: &BodyWave,
    link_lengths_m: [f64; 2],
    theta_rad: f64,
    amplitude_scale: Jet,
) -> [Jet; 2] {
    let [l1, l2] = link_lengths_m;
    let ends = chord_ends(wave, link_lengths_m, theta_rad, amplitude_scale.v);
    let theta = Jet::variable(theta_rad);
    let zero = Jet::constant(0.0);
    // Two Newton steps in jet arithmetic from the converged root give exact first and second
    // derivatives of the root with respect to theta.
    let newton = |s: Jet, s_from: Jet, h_from: Jet, length: f64| {
        let mut s = s;
        for _ in 0..2 {
            let (g, dg) = chord_residual(wave, s, s_from, h_from, length, theta, amplitude_scale);
            s = s - g / dg;
        }
        s
    };
    let s1 = newton(Jet::constant(ends.s1_m), zero, zero, l1);
    let h1 = wave.lateral_m(s1, theta, amplitude_scale);
    let s2 = newton(Jet::constant(ends.s2_m), s1, h1, l2);
    let h2 = wave.lateral_m(s2, theta, amplitude_scale);
    let beta1 = h1.atan2(s1);
    let beta2 = (h2 - h1).atan2(s2 - s1);
    [-beta1, -(beta2 - beta1)]
}

/// Whether each chord equation has a single root on its bracket at every phase, so that the fit
/// is well defined. Checked once per parameter set on a grid of phases and of points along the
/// bracket: a residual that is not increasing along the bracket could have several roots.
pub fn fit_is_unambiguous(wave: &BodyWave, link_lengths_m: [f64; 2]) -> bool {
    const PHASES: usize = 90;
    const POINTS: usize = 120;
    let [l1, l2] = link_lengths_m;
    for p in 0..PHASES {
        let theta = std::f64::consts::TAU * p as f64 / PHASES as f64;
        let ends = chord_ends(wave, link_lengths_m, theta, 1.0);
        let h1 = wave.lateral_m(ends.s1_m, theta, 1.0);
        let brackets = [(0.0, 0.0, l1), (ends.s1_m, h1, l2)];
        for (s_from, h_from, length) in brackets {
            let mut sign_changes = 0;
            let mut previous = -1.0;
            for i in 1..=POINTS {
                // The step along the axis taken as it is, not as `s - s_from`: at the bracket's
                // end it is exactly `length`, where the residual is `dh^2 >= 0`. Recovered from
                // `s`, its rounding (about 1e-17 m^2) outweighs `dh^2` for a wave of a
                // millionth of a body length, and such a wave was refused as too steep.
                let ds = length * i as f64 / POINTS as f64;
                let dh = wave.lateral_m(s_from + ds, theta, 1.0) - h_from;
                let g = ds * ds + dh * dh - length * length;
                if (g >= 0.0) != (previous >= 0.0) {
                    sign_changes += 1;
                }
                previous = g;
            }
            if sign_changes != 1 {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    const LINKS: [f64; 2] = [0.22, 0.25];

    fn wave(a_t: f64, lambda: f64) -> BodyWave {
        BodyWave::new(0.74, 0.47, a_t, 0.0868, lambda)
    }

    #[test]
    fn link_ends_lie_on_the_wave_at_the_link_lengths() {
        let w = wave(0.1, 1.0);
        for i in 0..200 {
            let theta = i as f64 * 0.0317;
            let e = chord_ends(&w, LINKS, theta, 1.0);
            let h1 = w.lateral_m(e.s1_m, theta, 1.0);
            let h2 = w.lateral_m(e.s2_m, theta, 1.0);
            let d1 = (e.s1_m.powi(2) + h1.powi(2)).sqrt();
            let d2 = ((e.s2_m - e.s1_m).powi(2) + (h2 - h1).powi(2)).sqrt();
            assert!(
                (d1 - LINKS[0]).abs() < 1e-12,
                "link 1 length off by {}",
                d1 - LINKS[0]
            );
            assert!(
                (d2 - LINKS[1]).abs() < 1e-12,
                "link 2 length off by {}",
                d2 - LINKS[1]
            );
        }
    }

    #[test]
    fn jet_derivatives_match_finite_differences_of_the_fit() {
        let w = wave(0.12, 0.7);
        let scale = Jet::constant(1.0);
        for &theta in &[0.0, 0.8, 2.5, 4.0, 5.9] {
            let q = joint_angles(&w, LINKS, theta, scale);
            let h = 1e-4;
            let qp = joint_angles(&w, LINKS, theta + h, scale);
            let qm = joint_angles(&w, LINKS, theta - h, scale);
            for j in 0..2 {
                let d = (qp[j].v - qm[j].v) / (2.0 * h);
                let dd = (qp[j].v - 2.0 * q[j].v + qm[j].v) / (h * h);
                assert!((q[j].d - d).abs() < 1e-8, "joint {j} d: {} vs {d}", q[j].d);
                assert!(
                    (q[j].dd - dd).abs() < 1e-5,
                    "joint {j} dd: {} vs {dd}",
                    q[j].dd
                );
            }
        }
    }

    #[test]
    fn a_wave_of_a_millionth_of_a_body_length_is_as_unambiguous_as_none() {
        // Found by tests/ranges.rs: 6.4e-8 BL at 5 m was refused, 1e-8 and 1.3e-7 were not.
        for a_t in [0.0, 1e-12, 1e-8, 6.4e-8, 1e-6, 1e-3] {
            assert!(fit_is_unambiguous(&wave(a_t, 5.0), LINKS), "{a_t} BL");
        }
    }

    #[test]
    fn the_defaults_are_unambiguous_and_an_extreme_wave_is_not() {
        assert!(fit_is_unambiguous(&wave(0.1, 1.0), LINKS));
        assert!(!fit_is_unambiguous(&wave(0.6, 0.15), LINKS));
    }
}
