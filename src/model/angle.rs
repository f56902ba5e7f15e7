//! Angles on the circle, one convention for the whole code: a wrapped angle lies in
//! `(-pi, pi]`, and a series is unwrapped sample by sample, each moved by whole turns to within
//! half a turn of the one before.

use std::f64::consts::{PI, TAU};

/// `angle_rad` wrapped to `(-pi, pi]`.
pub fn wrap_angle(angle_rad: f64) -> f64 {
    let a = (angle_rad + PI).rem_euclid(TAU) - PI;
    if a <= -PI { a + TAU } else { a }
}

/// `angle_rad` moved by whole turns to within half a turn of `near_rad`: the next sample of a
/// series unwrapped against the last. An angle already within half a turn is returned as it is,
/// bit for bit.
pub fn unwrap_near(angle_rad: f64, near_rad: f64) -> f64 {
    let step = angle_rad - near_rad;
    if step.abs() <= PI {
        angle_rad
    } else {
        angle_rad - TAU * (step / TAU).round()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapped_angles_lie_in_the_half_open_circle() {
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5 * PI - 4.0 * TAU) + 0.5 * PI).abs() < 1e-12);
        assert_eq!(wrap_angle(0.25), 0.25);
    }

    #[test]
    fn an_unwrapped_series_never_steps_more_than_half_a_turn() {
        // A heading turning steadily through +-180 degrees, as a camera reports it.
        let mut last = 0.0;
        for k in 0..200 {
            let true_rad = 0.1 * k as f64;
            let seen = wrap_angle(true_rad);
            let unwrapped = unwrap_near(seen, last);
            assert!(
                (unwrapped - true_rad).abs() < 1e-9,
                "{k}: {unwrapped} for {true_rad}"
            );
            last = unwrapped;
        }
        assert_eq!(unwrap_near(1.0, 0.5), 1.0);
        assert!((unwrap_near(3.0, -3.0) - (3.0 - TAU)).abs() < 1e-15);
    }
}
