//! A periodic function of the phase, tabulated once and read back in a few multiplications.
//!
//! The chord fit costs two root solves per evaluation and RK4 evaluates it four times a step.
//! Its result depends only on the phase once the parameters are fixed, so it is tabulated over
//! one period with its first and second derivatives, and read back by quintic Hermite
//! interpolation: values, slopes and curvatures are continuous across nodes (the servo model
//! differentiates the command) and the error is far below the fit's 1e-9 m requirement.

use super::jet::Jet;
use std::f64::consts::TAU;

/// Nodes over one period. With 256 nodes the interpolation error on the prototype's joint
/// angles is below 1e-13 rad (see the tests of `gait`).
pub const NODES: usize = 256;

/// `CHANNELS` periodic functions of `theta` with period `2 pi`.
#[derive(Clone, Debug)]
pub struct PhaseTable<const CHANNELS: usize> {
    /// For each interval and channel the coefficients `c_0..c_5` of `p(t) = sum c_i t^i`,
    /// `t = (theta - theta_k) / h` in `[0, 1]`.
    coefficients: Vec<[[f64; 6]; CHANNELS]>,
    step_rad: f64,
    /// Periodic over `2 pi`, or spanning `[0, NODES * step]` (ends clamped).
    periodic: bool,
}

impl<const CHANNELS: usize> PhaseTable<CHANNELS> {
    /// Tabulates `f` at `NODES` phases; `f` returns each channel with its first and second
    /// derivative in `theta`.
    pub fn build(f: impl Fn(f64) -> [Jet; CHANNELS]) -> Self {
        let h = TAU / NODES as f64;
        let nodes: Vec<[Jet; CHANNELS]> = (0..NODES).map(|k| f(k as f64 * h)).collect();
        let coefficients = (0..NODES)
            .map(|k| {
                let (a, b) = (&nodes[k], &nodes[(k + 1) % NODES]);
                std::array::from_fn(|c| quintic(a[c], b[c], h))
            })
            .collect();
        Self {
            coefficients,
            step_rad: h,
            periodic: true,
        }
    }

    /// Tabulates a function that is not periodic over `[0, periods * 2 pi]`, with
    /// `periods * NODES` intervals; outside that span the end intervals are extended.
    pub fn build_span(periods: usize, f: impl Fn(f64) -> [Jet; CHANNELS]) -> Self {
        let h = TAU / NODES as f64;
        let intervals = periods * NODES;
        let nodes: Vec<[Jet; CHANNELS]> = (0..=intervals).map(|k| f(k as f64 * h)).collect();
        let coefficients = nodes
            .windows(2)
            .map(|w| std::array::from_fn(|c| quintic(w[0][c], w[1][c], h)))
            .collect();
        Self {
            coefficients,
            step_rad: h,
            periodic: false,
        }
    }

    /// Each channel with its first and second derivative in `theta`, at any real `theta`.
    #[inline]
    pub fn eval(&self, theta_rad: f64) -> [Jet; CHANNELS] {
        let nodes = theta_rad / self.step_rad;
        let intervals = self.coefficients.len();
        let (k, t) = if self.periodic {
            // Whole periods by truncation (cheaper than `floor` on baseline x86-64), one less
            // for negative phases.
            let periods = nodes / NODES as f64;
            let mut whole = periods as i64 as f64;
            if whole > periods {
                whole -= 1.0;
            }
            let x = nodes - whole * NODES as f64;
            // Rounding can put x at exactly NODES just below a period: clamp the index.
            let k = (x as usize).min(NODES - 1);
            (k, x - k as f64)
        } else {
            let k = (nodes.max(0.0) as usize).min(intervals - 1);
            (k, nodes - k as f64)
        };
        let inv_h = 1.0 / self.step_rad;
        let row = &self.coefficients[k];
        let mut out = [Jet::constant(0.0); CHANNELS];
        for (o, &[c0, c1, c2, c3, c4, c5]) in out.iter_mut().zip(row.iter()) {
            let v = c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * c5))));
            let d = c1 + t * (2.0 * c2 + t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5)));
            let dd = 2.0 * c2 + t * (6.0 * c3 + t * (12.0 * c4 + t * 20.0 * c5));
            *o = Jet {
                v,
                d: d * inv_h,
                dd: dd * inv_h * inv_h,
            };
        }
        out
    }
}

/// The quintic through `a` at `t = 0` and `b` at `t = 1` matching values, slopes and curvatures,
/// for an interval of width `h`.
fn quintic(a: Jet, b: Jet, h: f64) -> [f64; 6] {
    let (p0, m0, a0) = (a.v, a.d * h, a.dd * h * h);
    let (p1, m1, a1) = (b.v, b.d * h, b.dd * h * h);
    [
        p0,
        m0,
        0.5 * a0,
        -10.0 * p0 - 6.0 * m0 - 1.5 * a0 + 0.5 * a1 - 4.0 * m1 + 10.0 * p1,
        15.0 * p0 + 8.0 * m0 + 1.5 * a0 - a1 + 7.0 * m1 - 15.0 * p1,
        -6.0 * p0 - 3.0 * m0 - 0.5 * a0 + 0.5 * a1 - 3.0 * m1 + 6.0 * p1,
    ]
}

/// The largest value of a `2 pi`-periodic function: a grid search refined by golden sections.
pub fn periodic_maximum(f: impl Fn(f64) -> f64) -> f64 {
    const GRID: usize = 720;
    let h = TAU / GRID as f64;
    let best = (0..GRID)
        .map(|k| k as f64 * h)
        .max_by(|a, b| f(*a).total_cmp(&f(*b)))
        .unwrap_or(0.0);
    let (mut lo, mut hi) = (best - h, best + h);
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    while hi - lo > 1e-12 {
        let m1 = hi - ratio * (hi - lo);
        let m2 = lo + ratio * (hi - lo);
        if f(m1) < f(m2) {
            lo = m1;
        } else {
            hi = m2;
        }
    }
    f(0.5 * (lo + hi)).max(f(best))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_a_smooth_periodic_function_with_its_derivatives() {
        let f = |t: f64| [Jet::variable(t).sin() * 0.3 + (Jet::variable(t) * 2.0).cos() * 0.1];
        let table = PhaseTable::<1>::build(f);
        for i in 0..1000 {
            let theta = -3.0 + i as f64 * 0.0271;
            let exact = f(theta)[0];
            let got = table.eval(theta)[0];
            assert!((got.v - exact.v).abs() < 1e-13, "value at {theta}");
            assert!((got.d - exact.d).abs() < 1e-9, "slope at {theta}");
            assert!((got.dd - exact.dd).abs() < 1e-5, "curvature at {theta}");
        }
    }

    #[test]
    fn finds_the_maximum_between_grid_points() {
        let m = periodic_maximum(|t| (t - 1.234567).cos() * 2.0);
        assert!((m - 2.0).abs() < 1e-14);
    }
}
