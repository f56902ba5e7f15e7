//! From operator parameters to joint commands (docs/model.md section 2): the Lighthill gait (chord
//! fit of the body wave) and the sinusoid gait (both joints in phase, same tail amplitude), each
//! with the soft start. Steering bias and clamping are applied by the caller ([`super::command`]).

use super::chord_fit::{self, fit_is_unambiguous};
use super::fish::Fish;
use super::jet::Jet;
use super::phase_table::{PhaseTable, periodic_maximum};
use super::wave::BodyWave;
use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

/// Which joint-command law the fish swims with.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum GaitKind {
    /// Chord fit of the Lighthill/Barrett travelling wave.
    #[default]
    Lighthill,
    /// In-phase sinusoids with the Lighthill gait's tail amplitude: no travelling wave.
    Sinusoid,
}

impl GaitKind {
    /// Both gaits.
    pub const ALL: [GaitKind; 2] = [GaitKind::Lighthill, GaitKind::Sinusoid];

    /// `lighthill` or `sinusoid`, as the flags and files write it.
    pub fn name(self) -> &'static str {
        match self {
            GaitKind::Lighthill => "lighthill",
            GaitKind::Sinusoid => "sinusoid",
        }
    }

    /// The other gait, for a toggle key.
    pub fn other(self) -> Self {
        match self {
            GaitKind::Lighthill => GaitKind::Sinusoid,
            GaitKind::Sinusoid => GaitKind::Lighthill,
        }
    }
}

impl fmt::Display for GaitKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for GaitKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        GaitKind::ALL
            .into_iter()
            .find(|g| g.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("unknown gait '{s}': expected lighthill or sinusoid"))
    }
}

/// The parameters that fix the shape of the wave (the frequency and bias only move along it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeParams {
    /// `a_T`, half peak-to-peak at the tail tip, a fraction of BL.
    pub tail_amplitude_bl: f64,
    /// `lambda`, the propulsive wavelength.
    pub wavelength_m: f64,
    /// `r = c_2 / c_1`, the envelope's shape.
    pub envelope_ratio: f64,
    /// Which gait.
    pub gait: GaitKind,
}

impl ShapeParams {
    /// The exact values, as a key: two shapes with the same bits have the same gait.
    pub fn bits(&self) -> ([u64; 3], GaitKind) {
        (
            [
                self.tail_amplitude_bl.to_bits(),
                self.wavelength_m.to_bits(),
                self.envelope_ratio.to_bits(),
            ],
            self.gait,
        )
    }
}

/// Why a parameter set has no gait.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GaitError {
    #[error("tail amplitude {value} BL is not allowed: it must be a number from 0 to {max} BL")]
    /// The tail amplitude is beyond what the fitted links can reach.
    Amplitude {
        /// The amplitude asked for (BL).
        value: f64,
        /// The largest the links reach (BL).
        max: f64,
    },
    #[error("wavelength {0} m is not allowed: it must be a positive number of metres")]
    /// The wavelength is not a positive length.
    Wavelength(f64),
    #[error("envelope ratio {0} is not allowed: it must be a number of at least 0 (c2/c1)")]
    /// The envelope ratio is negative or not a number.
    EnvelopeRatio(f64),
    #[error(
        "the chord fit cannot follow a wave of tail amplitude {tail_amplitude_bl} BL at wavelength \
         {wavelength_m} m: the wave is too steep for links of this length (lower the amplitude or \
         lengthen the wavelength)"
    )]
    /// The chord fit has more than one root somewhere over the period: the wave is too steep.
    Unreachable {
        /// The amplitude asked for.
        tail_amplitude_bl: f64,
        /// At this wavelength.
        wavelength_m: f64,
    },
}

/// The soft start `S(theta / 4 pi)`, `S(u) = 10u^3 - 15u^4 + 6u^5`, 1 after two periods, as a jet
/// in `theta`.
#[inline]
pub fn soft_start(theta_rad: f64) -> Jet {
    let u = theta_rad / (4.0 * PI);
    if u >= 1.0 {
        return Jet::constant(1.0);
    }
    if u <= 0.0 {
        return Jet::constant(0.0);
    }
    let du = 1.0 / (4.0 * PI);
    let s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
    let s1 = 30.0 * u * u * (1.0 - u) * (1.0 - u);
    let s2 = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u);
    Jet {
        v: s,
        d: s1 * du,
        dd: s2 * du * du,
    }
}

/// A gait ready to evaluate: everything that depends only on the shape parameters is computed
/// once here.
#[derive(Clone, Debug)]
pub struct GaitShape {
    /// The parameters it was built from.
    pub params: ShapeParams,
    /// The body wave they give.
    pub wave: BodyWave,
    link_lengths_m: [f64; 2],
    /// The Lighthill joint angles at full amplitude over one period.
    lighthill: PhaseTable<2>,
    /// The Lighthill joint angles through the soft start (the first two periods), where the
    /// amplitude grows with the phase; built only for a fish that starts from rest.
    soft_start: Option<PhaseTable<2>>,
    /// `Q_j`: the largest `|q_j|` of the Lighthill gait over a period.
    pub lighthill_joint_amplitude_rad: [f64; 2],
    /// Largest lateral offset of the tail tip in the head frame, both gaits sweep it.
    pub tail_tip_amplitude_m: f64,
    /// `kappa`: the sinusoid gait's joint amplitudes are `kappa Q_j` (1 for the Lighthill gait,
    /// which does not use it).
    pub sinusoid_scale: f64,
}

/// The largest allowed tail amplitude: the fitted links cannot reach further sideways than their
/// length. The chord-fit check rejects steep waves well before this.
pub fn max_tail_amplitude_bl(fish: &Fish) -> f64 {
    let [l1, l2] = fish.fitted_link_lengths_m();
    (l1 + l2) / fish.body_length_m()
}

impl GaitShape {
    /// The gait of `params` on `fish`, checked: refused if the chord fit cannot follow it.
    pub fn new(fish: &Fish, params: ShapeParams) -> Result<Self, GaitError> {
        let max = max_tail_amplitude_bl(fish);
        let a_t = params.tail_amplitude_bl;
        if !(0.0..max).contains(&a_t) {
            return Err(GaitError::Amplitude { value: a_t, max });
        }
        if !(params.wavelength_m > 0.0 && params.wavelength_m.is_finite()) {
            return Err(GaitError::Wavelength(params.wavelength_m));
        }
        if !(params.envelope_ratio >= 0.0 && params.envelope_ratio.is_finite()) {
            return Err(GaitError::EnvelopeRatio(params.envelope_ratio));
        }
        let lengths = fish.fitted_link_lengths_m();
        let wave = BodyWave::new(
            fish.body_length_m(),
            lengths[0] + lengths[1],
            a_t,
            params.envelope_ratio,
            params.wavelength_m,
        );
        if !fit_is_unambiguous(&wave, lengths) {
            return Err(GaitError::Unreachable {
                tail_amplitude_bl: a_t,
                wavelength_m: params.wavelength_m,
            });
        }
        let full = Jet::constant(1.0);
        let lighthill =
            PhaseTable::build(|theta| chord_fit::joint_angles(&wave, lengths, theta, full));
        let q_amp = [0, 1].map(|j| periodic_maximum(|t| lighthill.eval(t)[j].v.abs()));
        let tip = |q: [f64; 2]| tail_tip_offset_m(lengths, q);
        let tip_amp = periodic_maximum(|t| {
            let q = lighthill.eval(t);
            tip([q[0].v, q[1].v]).abs()
        });
        let sinusoid_tip =
            |kappa: f64| periodic_maximum(|t| tip(q_amp.map(|a| kappa * a * t.sin())).abs());
        // Only the sinusoid gait needs kappa (a bisection of periodic maxima, the costliest part
        // of building a gait), so the Lighthill gait skips it.
        let sinusoid_scale = match params.gait {
            GaitKind::Sinusoid => bisect_increasing(|k| sinusoid_tip(k) - tip_amp, 0.0, 1.0),
            GaitKind::Lighthill => 1.0,
        };
        Ok(Self {
            params,
            wave,
            link_lengths_m: lengths,
            lighthill,
            soft_start: None,
            lighthill_joint_amplitude_rad: q_amp,
            tail_tip_amplitude_m: tip_amp,
            sinusoid_scale,
        })
    }

    /// The same gait with the soft start tabulated too, for a fish that starts from rest (the
    /// chord fit is otherwise solved at every evaluation of the first two periods).
    pub fn with_soft_start_table(mut self) -> Self {
        if self.params.gait == GaitKind::Lighthill {
            self.soft_start = Some(PhaseTable::build_span(2, |theta| {
                self.lighthill_exact(theta)
            }));
        }
        self
    }

    /// Joint angles `[q_1, q_2]` without bias or clamp, as jets in `theta`, soft start included.
    #[inline]
    pub fn joint_angles(&self, theta_rad: f64) -> [Jet; 2] {
        let ramp = soft_start(theta_rad);
        match self.params.gait {
            // Before the start (a servo's dead time looks back past it) the fish is at rest;
            // the table's polynomial would extrapolate.
            GaitKind::Lighthill if ramp.v <= 0.0 => [Jet::constant(0.0); 2],
            GaitKind::Lighthill if ramp.v < 1.0 => match &self.soft_start {
                Some(table) => table.eval(theta_rad),
                None => chord_fit::joint_angles(&self.wave, self.link_lengths_m, theta_rad, ramp),
            },
            GaitKind::Lighthill => self.lighthill.eval(theta_rad),
            GaitKind::Sinusoid => {
                let wave = ramp * Jet::variable(theta_rad).sin() * self.sinusoid_scale;
                self.lighthill_joint_amplitude_rad.map(|q| wave * q)
            }
        }
    }

    /// The steady gait's fastest joint rate per radian of phase, `max_j max_theta |dq_j/dtheta|`
    /// (times `2 pi f` it is the peak commanded joint rate, rad/s). From the wave itself, not
    /// from samples of it: a peak read off samples `2 pi f dt` apart is lower the coarser the
    /// step, and a gait judged at one step and checked at another would fail by that hair.
    pub fn peak_joint_rate_per_phase(&self) -> f64 {
        // Two periods in, the soft start is over.
        let steady = 4.0 * PI;
        [0, 1]
            .map(|j| periodic_maximum(|t| self.joint_angles(steady + t)[j].d.abs()))
            .into_iter()
            .fold(0.0, f64::max)
    }

    /// The Lighthill joint angles computed by the chord fit itself rather than the table (for
    /// checking the table and for the soft start).
    pub fn lighthill_exact(&self, theta_rad: f64) -> [Jet; 2] {
        chord_fit::joint_angles(
            &self.wave,
            self.link_lengths_m,
            theta_rad,
            soft_start(theta_rad),
        )
    }
}

/// Lateral offset of the tail tip from the head's axis (toward `+n_0`) for joint angles `q`.
pub fn tail_tip_offset_m(link_lengths_m: [f64; 2], q: [f64; 2]) -> f64 {
    -link_lengths_m[0] * q[0].sin() - link_lengths_m[1] * (q[0] + q[1]).sin()
}

/// The root of an increasing `g` on `[lo, hi]` by bisection (to 1e-12); `hi` when `g(hi) < 0`.
fn bisect_increasing(g: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    if g(hi) <= 0.0 {
        return hi;
    }
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape(gait: GaitKind) -> GaitShape {
        let fish = Fish::prototype();
        let g = fish.default_gait;
        GaitShape::new(
            &fish,
            ShapeParams {
                tail_amplitude_bl: g.tail_amplitude_bl,
                wavelength_m: g.wavelength_m,
                envelope_ratio: g.envelope_ratio,
                gait,
            },
        )
        .unwrap()
    }

    #[test]
    fn the_table_agrees_with_the_chord_fit_to_far_below_a_nanometre() {
        let s = shape(GaitKind::Lighthill);
        let mut worst = 0f64;
        for i in 0..5000 {
            let theta = 4.0 * PI + i as f64 * 0.00731;
            let a = s.joint_angles(theta);
            let b = s.lighthill_exact(theta);
            for j in 0..2 {
                worst = worst.max((a[j].v - b[j].v).abs());
                assert!((a[j].d - b[j].d).abs() < 1e-8);
                assert!((a[j].dd - b[j].dd).abs() < 1e-5);
            }
        }
        // 0.25 m links: an angle error of 4e-9 rad moves a link end by 1e-9 m.
        assert!(worst < 1e-11, "table error {worst} rad");
    }

    #[test]
    fn sinusoid_sweeps_the_same_tail_amplitude() {
        let l = shape(GaitKind::Lighthill);
        let s = shape(GaitKind::Sinusoid);
        let lengths = Fish::prototype().fitted_link_lengths_m();
        let tip = |g: &GaitShape| {
            periodic_maximum(|t| {
                let q = g.joint_angles(8.0 * PI + t);
                tail_tip_offset_m(lengths, [q[0].v, q[1].v]).abs()
            })
        };
        assert!((tip(&l) - tip(&s)).abs() < 1e-9);
        assert!(s.sinusoid_scale > 0.0 && s.sinusoid_scale <= 1.0);
    }

    #[test]
    fn soft_start_is_smooth_and_reaches_one_after_two_periods() {
        assert_eq!(soft_start(0.0).v, 0.0);
        assert_eq!(soft_start(4.0 * PI).v, 1.0);
        let near_end = soft_start(4.0 * PI - 1e-9);
        assert!((near_end.v - 1.0).abs() < 1e-12 && near_end.d.abs() < 1e-9);
        let mid = soft_start(2.0 * PI);
        assert!((mid.v - 0.5).abs() < 1e-15);
    }

    #[test]
    fn gait_names_parse_and_unknown_names_are_refused() {
        assert_eq!("Sinusoid".parse::<GaitKind>(), Ok(GaitKind::Sinusoid));
        assert!(
            "crawl"
                .parse::<GaitKind>()
                .unwrap_err()
                .contains("lighthill or sinusoid")
        );
    }
}
