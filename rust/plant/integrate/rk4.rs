//! The classical 4-stage Runge–Kutta method, explicit and of order 4.
//!
//! Two types with the same stages and the same result up to rounding, which differ only in the
//! order of the final sum, so that every caller keeps the rounding it always had:
//! [`Rk4`] forms x + (k1 + 2·k2 + 2·k3 + k4)·h/6 (the discrete model (3.24), the switching
//! curves, the time-optimal arcs), [`Rk4Paired`] x + (k1 + 2·(k2 + k3) + k4)·h/6 (the full-order
//! model in Karnopp slip, through [`super::Hybrid`]).

use nalgebra::SVector;

use super::{Explicit, Integrator, Rhs};
use crate::error::Result;

/// Classical RK4, final sum k1 + 2·k2 + 2·k3 + k4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Rk4;

/// Classical RK4, final sum k1 + 2·(k2 + k3) + k4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Rk4Paired;

/// The four stage derivatives at t, t + h/2, t + h/2 and t + h.
#[inline]
fn stages<S: Rhs<N>, const N: usize>(sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> [SVector<f64, N>; 4] {
    let k1 = sys.rhs(t, x);
    let k2 = sys.rhs(t + 0.5 * h, &(x + k1 * (0.5 * h)));
    let k3 = sys.rhs(t + 0.5 * h, &(x + k2 * (0.5 * h)));
    let k4 = sys.rhs(t + h, &(x + k3 * h));
    [k1, k2, k3, k4]
}

impl Rk4 {
    /// One step and the states its stages 2–4 are evaluated at (x + h/2·k1, x + h/2·k2,
    /// x + h·k3), for a caller that must know where the step has looked.
    #[inline]
    pub fn advance_with_stage_states<S: Rhs<N>, const N: usize>(
        sys: &S,
        t: f64,
        x: &SVector<f64, N>,
        h: f64,
    ) -> (SVector<f64, N>, [SVector<f64, N>; 3]) {
        let k1 = sys.rhs(t, x);
        let x2 = x + k1 * (0.5 * h);
        let k2 = sys.rhs(t + 0.5 * h, &x2);
        let x3 = x + k2 * (0.5 * h);
        let k3 = sys.rhs(t + 0.5 * h, &x3);
        let x4 = x + k3 * h;
        let k4 = sys.rhs(t + h, &x4);
        (x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0), [x2, x3, x4])
    }
}

impl<S: Rhs<N>, const N: usize> Explicit<S, N> for Rk4 {
    #[inline]
    fn advance(&self, sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> SVector<f64, N> {
        let [k1, k2, k3, k4] = stages(sys, t, x, h);
        x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
    }
}

impl<S: Rhs<N>, const N: usize> Explicit<S, N> for Rk4Paired {
    #[inline]
    fn advance(&self, sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> SVector<f64, N> {
        let [k1, k2, k3, k4] = stages(sys, t, x, h);
        x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
    }
}

impl<S: Rhs<N>, const N: usize> Integrator<S, N> for Rk4 {
    const ORDER: u32 = 4;
    #[inline]
    fn step(&self, sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> Result<SVector<f64, N>> {
        Ok(self.advance(sys, t, x, h))
    }
}

impl<S: Rhs<N>, const N: usize> Integrator<S, N> for Rk4Paired {
    const ORDER: u32 = 4;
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
    fn fourth_order_on_linear_problems() {
        assert_order(&Rk4);
        assert_order(&Rk4Paired);
    }

    #[test]
    fn both_sums_agree_to_rounding() {
        let sys = super::super::tests::ProtheroRobinson(-3.0);
        let x = SVector::<f64, 1>::new(0.7);
        let (a, b) = (Rk4.advance(&sys, 0.2, &x, 0.1), Rk4Paired.advance(&sys, 0.2, &x, 0.1));
        assert!((a - b).abs()[0] <= 4.0 * f64::EPSILON, "{a} vs {b}");
    }
}
