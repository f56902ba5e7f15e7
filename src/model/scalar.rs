//! The arithmetic that the wave and the chord fit are written in, so that one formula serves both
//! plain `f64` evaluation (the root solve, the hot path) and [`Jet`] evaluation (the derivatives).

use super::jet::Jet;
use std::ops::{Add, Div, Mul, Sub};

/// What the chord fit and the wave compute with: plain `f64`, or a [`super::jet::Jet`] carrying derivatives.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Mul<f64, Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
{
    /// The sine.
    fn sin(self) -> Self;
    /// The cosine.
    fn cos(self) -> Self;
}

impl Scalar for f64 {
    #[inline]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        f64::cos(self)
    }
}

impl Scalar for Jet {
    #[inline]
    fn sin(self) -> Self {
        Jet::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        Jet::cos(self)
    }
}
