//! The scalar interface of the prediction model: the [`Real`] trait, its `f64` implementation
//! (the cost alone) and the fast `tanh` both scalars use. The derivative-carrying scalar is
//! [`super::dual::Hyper`].

use std::ops::{Add, Div, Mul, Neg, Sub};

/// tanh(x) = (1 − e^{−2|x|})/(1 + e^{−2|x|})·sgn x: half the cost of libm's tanh here, within
/// 1e-16 absolute (what the model needs: it multiplies a friction level). Beyond |x| = 19 it
/// is ±1 to the last bit; returning that directly also keeps exp off its underflow path
/// (errno handling), which profiling showed at 16 % of a solve.
#[inline]
pub fn tanh(x: f64) -> f64 {
    let a = x.abs();
    if a > 19.0 {
        return 1.0_f64.copysign(x);
    }
    let e = (-2.0 * a).exp();
    ((1.0 - e) / (1.0 + e)).copysign(x)
}

/// What the prediction model needs from a scalar.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
{
    /// Newton corrections an implicit solve must take in this arithmetic, from the converged
    /// real root, for its derivatives to be exact (0 for f64, 2 for second order: each
    /// correction doubles the number of correct derivative orders, 0 → 1 → 3).
    const NEWTON_CORRECTIONS: usize;
    fn constant(value: f64) -> Self;
    fn re(self) -> f64;
    fn tanh(self) -> Self;
    fn recip(self) -> Self;
}

impl Real for f64 {
    const NEWTON_CORRECTIONS: usize = 0;
    #[inline]
    fn constant(value: f64) -> Self {
        value
    }
    #[inline]
    fn re(self) -> f64 {
        self
    }
    #[inline]
    fn tanh(self) -> Self {
        tanh(self)
    }
    #[inline]
    fn recip(self) -> Self {
        1.0 / self
    }
}
