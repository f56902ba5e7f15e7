//! Second-order jets: a value with its first and second derivative with respect to one scalar.
//!
//! The gait needs joint commands together with their first and second time derivatives (the
//! servo model uses `q_c'`, the ideal servo also `q_c''`). The commands come out of an implicit
//! equation (the chord fit), so rather than differentiate it by hand, the fit is run once more in
//! jet arithmetic: two Newton steps from the converged root carry the derivatives exactly (each
//! Newton step doubles the number of correct Taylor terms).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// `v + d e + dd e^2 / 2`: a value, its derivative and its second derivative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet {
    /// The value.
    pub v: f64,
    /// Its first derivative.
    pub d: f64,
    /// Its second derivative.
    pub dd: f64,
}

impl Jet {
    /// A quantity that does not depend on the variable.
    pub const fn constant(v: f64) -> Self {
        Self { v, d: 0.0, dd: 0.0 }
    }

    /// The independent variable itself.
    pub const fn variable(v: f64) -> Self {
        Self { v, d: 1.0, dd: 0.0 }
    }

    /// Chain rule for a scalar function with value `f`, derivative `f1` and second derivative `f2`
    /// at `self.v`.
    #[inline]
    fn compose(self, f: f64, f1: f64, f2: f64) -> Self {
        Self {
            v: f,
            d: f1 * self.d,
            dd: f2 * self.d * self.d + f1 * self.dd,
        }
    }

    #[inline]
    /// `sin` with its derivatives (chain rule).
    pub fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.compose(s, c, -s)
    }

    #[inline]
    /// `cos` with its derivatives.
    pub fn cos(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.compose(c, -s, -c)
    }

    #[inline]
    /// `1 / x` with its derivatives.
    pub fn recip(self) -> Self {
        let r = 1.0 / self.v;
        self.compose(r, -r * r, 2.0 * r * r * r)
    }

    #[inline]
    /// Multiplied by a constant.
    pub fn scale(self, k: f64) -> Self {
        Self {
            v: self.v * k,
            d: self.d * k,
            dd: self.dd * k,
        }
    }

    /// `atan2(self, x)`, the angle of the vector `(x, self)`.
    pub fn atan2(self, x: Jet) -> Self {
        let y = self;
        let r2 = x.v * x.v + y.v * y.v;
        let num = x.v * y.d - y.v * x.d;
        let d = num / r2;
        let num_d = x.v * y.dd - y.v * x.dd;
        let r2_d = 2.0 * (x.v * x.d + y.v * y.d);
        Self {
            v: y.v.atan2(x.v),
            d,
            dd: (num_d * r2 - num * r2_d) / (r2 * r2),
        }
    }
}

impl Add for Jet {
    type Output = Jet;
    #[inline]
    fn add(self, o: Jet) -> Jet {
        Jet {
            v: self.v + o.v,
            d: self.d + o.d,
            dd: self.dd + o.dd,
        }
    }
}

impl Sub for Jet {
    type Output = Jet;
    #[inline]
    fn sub(self, o: Jet) -> Jet {
        Jet {
            v: self.v - o.v,
            d: self.d - o.d,
            dd: self.dd - o.dd,
        }
    }
}

impl Neg for Jet {
    type Output = Jet;
    #[inline]
    fn neg(self) -> Jet {
        self.scale(-1.0)
    }
}

impl Mul for Jet {
    type Output = Jet;
    #[inline]
    fn mul(self, o: Jet) -> Jet {
        Jet {
            v: self.v * o.v,
            d: self.d * o.v + self.v * o.d,
            dd: self.dd * o.v + 2.0 * self.d * o.d + self.v * o.dd,
        }
    }
}

impl Div for Jet {
    type Output = Jet;
    #[inline]
    #[allow(clippy::suspicious_arithmetic_impl)] // a / b = a * (1 / b) in jet arithmetic
    fn div(self, o: Jet) -> Jet {
        self * o.recip()
    }
}

impl Add<f64> for Jet {
    type Output = Jet;
    #[inline]
    fn add(self, o: f64) -> Jet {
        Jet {
            v: self.v + o,
            ..self
        }
    }
}

impl Sub<f64> for Jet {
    type Output = Jet;
    #[inline]
    fn sub(self, o: f64) -> Jet {
        Jet {
            v: self.v - o,
            ..self
        }
    }
}

impl Mul<f64> for Jet {
    type Output = Jet;
    #[inline]
    fn mul(self, k: f64) -> Jet {
        self.scale(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of a scalar function, for checking jets.
    fn numeric(f: impl Fn(f64) -> f64, x: f64) -> (f64, f64) {
        let h = 1e-4;
        let d = (f(x + h) - f(x - h)) / (2.0 * h);
        let dd = (f(x + h) - 2.0 * f(x) + f(x - h)) / (h * h);
        (d, dd)
    }

    #[test]
    fn derivatives_of_a_composite_match_finite_differences() {
        let f_jet = |x: Jet| {
            let y = (x * x).sin() + x.cos() * 3.0;
            let z = (x + 2.0).recip() * y;
            z.atan2(x * 0.5 + 1.5)
        };
        let f = |x: f64| {
            let y = (x * x).sin() + 3.0 * x.cos();
            let z = y / (x + 2.0);
            z.atan2(0.5 * x + 1.5)
        };
        for &x in &[-0.7, 0.1, 0.9, 1.7] {
            let j = f_jet(Jet::variable(x));
            let (d, dd) = numeric(f, x);
            assert!((j.v - f(x)).abs() < 1e-15);
            assert!((j.d - d).abs() < 1e-7, "d at {x}: {} vs {d}", j.d);
            assert!((j.dd - dd).abs() < 1e-5, "dd at {x}: {} vs {dd}", j.dd);
        }
    }
}
