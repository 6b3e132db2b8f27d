//! Forward (explicit) Euler, x + h·f(t, x): order 1; the discrete model (3.25) is defined by it.

use nalgebra::SVector;

use super::{Explicit, Integrator, Rhs};
use crate::error::Result;

/// Forward Euler.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct ForwardEuler;

impl<S: Rhs<N>, const N: usize> Explicit<S, N> for ForwardEuler {
    #[inline]
    fn advance(&self, sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> SVector<f64, N> {
        x + sys.rhs(t, x) * h
    }
}

impl<S: Rhs<N>, const N: usize> Integrator<S, N> for ForwardEuler {
    const ORDER: u32 = 1;
    #[inline]
    fn step(&self, sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> Result<SVector<f64, N>> {
        Ok(self.advance(sys, t, x, h))
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::assert_order;
    use super::*;

    #[test]
    fn first_order_on_linear_problems() {
        assert_order(&ForwardEuler);
    }
}
