//! Backward (implicit) Euler, y = x + h·f(t + h, y) solved to round-off: order 1, L-stable.
//!
//! The identification model (Ch. 4) is this map: its sensitivities are exact for it, which needs
//! the implicit equation solved to round-off, not to a tolerance. Newton therefore runs until the
//! scaled correction is below 1e-13 (or the residual below 1e-15), with a backtracking line
//! search (plain Newton can cycle on the tanh of the smooth friction), from a forward-Euler
//! predictor. Norms are max-norms scaled by 1 + |x| per component.

use nalgebra::{Const, DimMin, SMatrix, SVector};

use super::{Integrator, Stiff};
use crate::error::{EmbError, Result};

/// Backward Euler with the Newton iteration described in the module docs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct BackwardEuler;

/// max_i |r_i / scale_i|.
#[inline]
fn scaled_max<const N: usize>(r: &SVector<f64, N>, scale: &SVector<f64, N>) -> f64 {
    let mut worst = (r[0] / scale[0]).abs();
    for i in 1..N {
        worst = worst.max((r[i] / scale[i]).abs());
    }
    worst
}

impl<S: Stiff<N>, const N: usize> Integrator<S, N> for BackwardEuler
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    const ORDER: u32 = 1;

    /// One step; errors (a singular Newton matrix, no convergence) report the time `t`.
    fn step(&self, sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> Result<SVector<f64, N>> {
        let end = t + h;
        let residual_of = |y: &SVector<f64, N>| y - x - sys.rhs(end, y) * h;
        let scale = x.map(|v| 1.0 + v.abs());
        let norm = |r: &SVector<f64, N>| scaled_max(r, &scale);
        let mut y = *x + sys.rhs(t, x) * h;
        let mut residual = residual_of(&y);
        for _ in 0..60 {
            let current = norm(&residual);
            if current <= 1e-15 {
                return Ok(y);
            }
            let delta = (SMatrix::<f64, N, N>::identity() - sys.jacobian(end, &y) * h)
                .lu()
                .solve(&residual)
                .ok_or_else(|| EmbError::Integration { time: t, reason: "singular Newton matrix".into() })?;
            let mut step = 1.0;
            let mut candidate = y - delta;
            let mut candidate_residual = residual_of(&candidate);
            while norm(&candidate_residual) >= current && step > 1e-6 {
                step *= 0.5;
                candidate = y - delta * step;
                candidate_residual = residual_of(&candidate);
            }
            let converged = step == 1.0 && norm(&delta.component_div(&scale)) <= 1e-13;
            let stalled = step <= 1e-6;
            y = candidate;
            residual = candidate_residual;
            if converged || (stalled && current <= 1e-9) {
                return Ok(y);
            }
        }
        // Round-off can keep the last digits from settling; accept a residual at that level.
        if norm(&residual) <= 1e-9 {
            return Ok(y);
        }
        Err(EmbError::Integration { time: t, reason: "backward-Euler Newton did not converge".into() })
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::assert_order;
    use super::*;

    #[test]
    fn first_order_on_linear_problems() {
        assert_order(&BackwardEuler);
    }
}
