//! The Lighthill/Barrett travelling body wave (docs/model.md section 2).
//!
//! In the head's frame, `s >= 0` runs backwards from joint 1 along `-e_0` and the lateral
//! displacement toward `+n_0` is `h(s, t) = BL A(s/BL) sin(k s - theta)` with
//! `A(x) = c_1 x + c_2 x^2`. The wave travels from head to tail.

use super::scalar::Scalar;
use std::f64::consts::PI;

/// The wave at full amplitude. The soft start scales it by a factor in `[0, 1]`, which enters
/// [`BodyWave::lateral_m`] as `amplitude_scale` (the wave is linear in its amplitude).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyWave {
    /// BL: `h` is scaled by it.
    pub body_length_m: f64,
    /// `k = 2 pi / lambda`.
    pub wavenumber_rad_per_m: f64,
    /// `c_1` of the envelope `A(x) = c_1 x + c_2 x^2` (dimensionless).
    pub c1: f64,
    /// `c_2` of the envelope.
    pub c2: f64,
}

impl BodyWave {
    /// The wave whose envelope reaches `tail_amplitude_bl` (a fraction of BL) at the end of the
    /// fitted part of the body, `fitted_length_m = l_1 + l_2` behind joint 1, with the envelope
    /// shape `envelope_ratio = c_2 / c_1`.
    pub fn new(
        body_length_m: f64,
        fitted_length_m: f64,
        tail_amplitude_bl: f64,
        envelope_ratio: f64,
        wavelength_m: f64,
    ) -> Self {
        let x_tail = fitted_length_m / body_length_m;
        let c1 = tail_amplitude_bl / (x_tail + envelope_ratio * x_tail * x_tail);
        Self {
            body_length_m,
            wavenumber_rad_per_m: 2.0 * PI / wavelength_m,
            c1,
            c2: envelope_ratio * c1,
        }
    }

    /// The envelope `BL A(s/BL)` in metres at `s` metres behind joint 1.
    #[inline]
    pub fn envelope_m<T: Scalar>(&self, s_m: T) -> T {
        let x = s_m * (1.0 / self.body_length_m);
        (x * self.c1 + x * x * self.c2) * self.body_length_m
    }

    /// `h(s, theta)` in metres, times `amplitude_scale`.
    #[inline]
    pub fn lateral_m<T: Scalar>(&self, s_m: T, theta_rad: T, amplitude_scale: T) -> T {
        let phase = s_m * self.wavenumber_rad_per_m - theta_rad;
        self.envelope_m(s_m) * phase.sin() * amplitude_scale
    }

    /// `dh/ds` (dimensionless), times `amplitude_scale`.
    #[inline]
    pub fn slope<T: Scalar>(&self, s_m: T, theta_rad: T, amplitude_scale: T) -> T {
        let x = s_m * (1.0 / self.body_length_m);
        let phase = s_m * self.wavenumber_rad_per_m - theta_rad;
        let envelope_slope = x * (2.0 * self.c2) + self.c1;
        let k_envelope = self.envelope_m(s_m) * self.wavenumber_rad_per_m;
        (envelope_slope * phase.sin() + k_envelope * phase.cos()) * amplitude_scale
    }
}

/// Where the target wave is drawn: joint 1 and the head's axes in the world, and the phase.
#[derive(Clone, Copy, Debug)]
pub struct WaveFrame {
    /// Joint 1 in the world frame.
    pub joint1_m: super::Vec2,
    /// The head's forward axis `e_0`.
    pub forward: super::Vec2,
    /// The head's left axis `n_0`.
    pub left: super::Vec2,
    /// The wave's phase `theta`.
    pub theta_rad: f64,
}

impl BodyWave {
    /// The wave of `settings` on a fish of this body length and fitted length.
    pub fn of_settings(
        body_length_m: f64,
        fitted_length_m: f64,
        settings: &super::SwimSettings,
    ) -> Self {
        Self::new(
            body_length_m,
            fitted_length_m,
            settings.tail_amplitude_bl,
            settings.envelope_ratio,
            settings.wavelength_m,
        )
    }

    /// The target wave in the world, for drawing: `points + 1` points along the fitted links
    /// from joint 1, with the soft start's scale. The interface and the recording draw this same
    /// line.
    pub fn world_line(
        &self,
        fitted_length_m: f64,
        at: &WaveFrame,
        points: u32,
    ) -> Vec<super::Vec2> {
        let scale = super::gait::soft_start(at.theta_rad).v;
        (0..=points)
            .map(|k| {
                let s_m = fitted_length_m * f64::from(k) / f64::from(points);
                at.joint1_m - s_m * at.forward + self.lateral_m(s_m, at.theta_rad, scale) * at.left
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_reaches_the_tail_amplitude_at_the_tail() {
        for &(a_t, r) in &[(0.1, 0.0868), (0.05, 4.175), (0.2, 0.0)] {
            let w = BodyWave::new(0.74, 0.47, a_t, r, 1.0);
            assert!((w.envelope_m(0.47) - a_t * 0.74).abs() < 1e-15);
            assert!((w.c2 / w.c1 - r).abs() < 1e-12);
        }
    }

    #[test]
    fn slope_is_the_derivative_of_the_lateral_displacement() {
        let w = BodyWave::new(0.74, 0.47, 0.1, 0.0868, 0.8);
        for &(s, th) in &[(0.05, 0.3), (0.2, 2.0), (0.45, -1.0)] {
            let e = 1e-6;
            let num = (w.lateral_m(s + e, th, 1.0) - w.lateral_m(s - e, th, 1.0)) / (2.0 * e);
            assert!((w.slope(s, th, 1.0) - num).abs() < 1e-9);
        }
    }
}
