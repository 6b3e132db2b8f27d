//! SDIRK3, the stiff integrator: a 3-stage, order-3, L-stable SDIRK method (Alexander, 1977;
//! Hairer & Wanner, *Solving ODEs II*, Table IV.6.5 with γ = 0.4358665215).
//!
//! Why this scheme: the smooth friction tanh(eps·ω) gives a friction slope eps·Ts/J of up to
//! ≈ 6·10⁶ s⁻¹ near ω = 0, so an explicit method at the 200 µs current-loop period is unstable.
//! L-stability (R(∞) = 0, stiffly accurate: the last stage is the solution) damps those modes in
//! one step instead of letting them ring, while order 3 keeps a single step per current-loop
//! period well inside the accuracy the models need. Being diagonally implicit, every stage is an
//! N×N Newton solve with the same matrix I − h·γ·J, so it stays generic over a fixed-size state
//! (N = 3 for the full-order model, 2 for the control-oriented one) with one LU per step.
//!
//! Newton: simplified (Jacobian and LU at the step start) first; if it fails to contract, the
//! stage is redone with full Newton and a backtracking line search (tanh makes plain Newton
//! cycle between ±Ts); if that fails too, the step is halved recursively ([`Sdirk3`]'s
//! [`Integrator::step`]).
//!
//! For phases that are not stiff, [`super::Hybrid`] takes explicit RK4 instead.

use nalgebra::{Const, DimMin, SMatrix, SVector};

use super::{Integrator, Stiff};
use crate::error::{EmbError, Result};

/// SDIRK3 with step halving where Newton fails (at most 24 halvings).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Sdirk3;

const GAMMA: f64 = 0.435_866_521_508_459;
const C2: f64 = (1.0 + GAMMA) / 2.0;
const A21: f64 = C2 - GAMMA;
const B1: f64 = -(6.0 * GAMMA * GAMMA - 16.0 * GAMMA + 1.0) / 4.0;
const B2: f64 = (6.0 * GAMMA * GAMMA - 20.0 * GAMMA + 5.0) / 4.0;
/// The embedded order-2 weights (b̂1, b̂2, 0): Σb̂ = 1, Σb̂·c = 1/2 on stages 1 and 2.
const E2: f64 = (0.5 - GAMMA) / (C2 - GAMMA);
const E1: f64 = 1.0 - E2;
const NEWTON_RTOL: f64 = 1e-10;
const SIMPLIFIED_ITERATIONS: usize = 8;
const FULL_ITERATIONS: usize = 40;
const MAX_HALVINGS: u32 = 24;

/// Reciprocal error weights 1/(atol + rtol·|x|), computed once per stage.
fn weights<const N: usize>(x: &SVector<f64, N>, atol: &SVector<f64, N>) -> SVector<f64, N> {
    SVector::<f64, N>::from_fn(|i, _| 1.0 / (atol[i] + NEWTON_RTOL * x[i].abs()))
}

fn weighted_norm<const N: usize>(delta: &SVector<f64, N>, weights: &SVector<f64, N>) -> f64 {
    let mut worst = 0.0_f64;
    for i in 0..N {
        worst = worst.max(delta[i].abs() * weights[i]);
    }
    worst
}

fn scaled_norm<const N: usize>(
    delta: &SVector<f64, N>,
    x: &SVector<f64, N>,
    atol: &SVector<f64, N>,
) -> f64 {
    weighted_norm(delta, &weights(x, atol))
}

/// Solve Y = base + hγ·f(t, Y) at the stage time `t` with the frozen iteration matrix; None if
/// it does not contract.
///
/// Stops when the estimated remaining error ρ/(1−ρ)·‖ΔY‖ is within tolerance (Hairer & Wanner,
/// Sec. IV.8), with the contraction rate ρ measured here or carried over from the previous stage.
#[allow(clippy::too_many_arguments)]
fn simplified_newton<S: Stiff<N>, const N: usize>(
    sys: &S,
    inverse: &SMatrix<f64, N, N>,
    t: f64,
    base: &SVector<f64, N>,
    guess: SVector<f64, N>,
    hg: f64,
    atol: &SVector<f64, N>,
    rate: &mut Option<f64>,
) -> Option<SVector<f64, N>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let mut y = guess;
    let mut previous = f64::INFINITY;
    let scale = weights(&guess, atol);
    for iteration in 0..SIMPLIFIED_ITERATIONS {
        let residual = y - base - sys.rhs(t, &y) * hg;
        let delta = -(inverse * residual);
        y += delta;
        let norm = weighted_norm(&delta, &scale);
        if !norm.is_finite() {
            return None;
        }
        if iteration > 0 {
            let measured = norm / previous;
            if measured >= 0.9 {
                return None;
            }
            *rate = Some(measured);
        }
        let converged = match *rate {
            Some(r) => r / (1.0 - r) * norm <= 1.0,
            None => norm <= 1e-3,
        };
        if converged || norm == 0.0 {
            return Some(y);
        }
        previous = norm;
    }
    None
}

/// Full Newton with a backtracking line search on the scaled residual, at the stage time `t`.
fn damped_newton<S: Stiff<N>, const N: usize>(
    sys: &S,
    t: f64,
    base: &SVector<f64, N>,
    guess: SVector<f64, N>,
    hg: f64,
    atol: &SVector<f64, N>,
) -> Option<SVector<f64, N>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let identity = SMatrix::<f64, N, N>::identity();
    let residual_of = |y: &SVector<f64, N>| y - base - sys.rhs(t, y) * hg;
    let mut y = guess;
    let mut residual = residual_of(&y);
    for _ in 0..FULL_ITERATIONS {
        let matrix = identity - sys.jacobian(t, &y) * hg;
        let delta = matrix.lu().solve(&(-residual))?;
        let start_norm = scaled_norm(&residual, &y, atol);
        let mut step = 1.0;
        let mut candidate = y + delta;
        let mut candidate_residual = residual_of(&candidate);
        for _ in 0..30 {
            if scaled_norm(&candidate_residual, &candidate, atol) < start_norm || step < 1e-9 {
                break;
            }
            step *= 0.5;
            candidate = y + delta * step;
            candidate_residual = residual_of(&candidate);
        }
        y = candidate;
        residual = candidate_residual;
        let norm = scaled_norm(&(delta * step), &y, atol);
        if !norm.is_finite() {
            return None;
        }
        if norm <= 1.0 && step == 1.0 {
            return Some(y);
        }
    }
    None
}

/// One SDIRK3 step of size h from (t, x0); None if Newton fails (the caller should reduce h).
/// The stages sit at t + γ·h, t + c2·h and t + h.
fn sdirk3_step<S: Stiff<N>, const N: usize>(sys: &S, t: f64, x0: &SVector<f64, N>, h: f64) -> Option<SVector<f64, N>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    sdirk3_stages(sys, t, x0, h).map(|(x1, _)| x1)
}

/// The step's result and the estimate of its local error: the difference from the embedded
/// order-2 solution, filtered by (I − hγ·J)⁻¹ so that stiff components, which the L-stable step
/// damps, do not inflate it (Hairer & Wanner, Sec. IV.8).
fn sdirk3_stages<S: Stiff<N>, const N: usize>(sys: &S, t: f64, x0: &SVector<f64, N>, h: f64) -> Option<(SVector<f64, N>, SVector<f64, N>)>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let hg = h * GAMMA;
    let atol = sys.newton_atol();
    let slope = sys.rhs(t, x0);
    let iteration_matrix = SMatrix::<f64, N, N>::identity() - sys.jacobian(t, x0) * hg;
    let inverse = iteration_matrix.try_inverse()?;
    let mut rate = None;
    let mut solve_stage = |stage_time: f64, base: &SVector<f64, N>, guess: SVector<f64, N>| {
        simplified_newton(sys, &inverse, stage_time, base, guess, hg, &atol, &mut rate)
            .or_else(|| damped_newton(sys, stage_time, base, guess, hg, &atol))
    };
    // Predictors: a linearly implicit (Rosenbrock-Euler) stage 1, then the stage derivatives
    // extrapolated, so simplified Newton usually needs one or two corrections per stage.
    let y1 = solve_stage(t + hg, x0, x0 + inverse * slope * hg)?;
    let k1 = (y1 - x0) / hg;
    let base2 = x0 + k1 * (h * A21);
    let y2 = solve_stage(t + h * C2, &base2, base2 + k1 * hg)?;
    let k2 = (y2 - base2) / hg;
    let base3 = x0 + k1 * (h * B1) + k2 * (h * B2);
    let y3 = solve_stage(t + h, &base3, base3 + k2 * hg)?;
    let k3 = (y3 - base3) / hg;
    let error = inverse * ((k1 * (B1 - E1) + k2 * (B2 - E2) + k3 * GAMMA) * h);
    // Stiffly accurate: the last stage is the step's result.
    Some((y3, error))
}

impl Sdirk3 {
    /// One step of size h without halving, with its filtered local-error estimate (of order
    /// h³), for a caller that controls the step length; an error if Newton fails.
    pub fn step_with_error<S: Stiff<N>, const N: usize>(sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> Result<(SVector<f64, N>, SVector<f64, N>)>
    where
        Const<N>: DimMin<Const<N>, Output = Const<N>>,
    {
        sdirk3_stages(sys, t, x, h).ok_or_else(|| EmbError::Integration { time: t, reason: format!("Newton failed in a step of {h:.3e} s") })
    }
}

impl<S: Stiff<N>, const N: usize> Integrator<S, N> for Sdirk3
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    const ORDER: u32 = 3;

    /// One step of size h, split into halves recursively where Newton fails.
    fn step(&self, sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> Result<SVector<f64, N>> {
        fn recurse<S: Stiff<N>, const N: usize>(sys: &S, x0: &SVector<f64, N>, h: f64, depth: u32, time: f64) -> Result<SVector<f64, N>>
        where
            Const<N>: DimMin<Const<N>, Output = Const<N>>,
        {
            if let Some(x1) = sdirk3_step(sys, time, x0, h) {
                return Ok(x1);
            }
            if depth >= MAX_HALVINGS {
                return Err(EmbError::Integration {
                    time,
                    reason: format!("Newton failed to converge even at step {h:.3e} s"),
                });
            }
            let mid = recurse(sys, x0, 0.5 * h, depth + 1, time)?;
            recurse(sys, &mid, 0.5 * h, depth + 1, time + 0.5 * h)
        }
        recurse(sys, x, h, 0, t)
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{assert_order, ProtheroRobinson};
    use super::*;

    /// x' = λ·x.
    struct Linear(f64);
    impl super::super::Rhs<1> for Linear {
        fn rhs(&self, _: f64, x: &SVector<f64, 1>) -> SVector<f64, 1> {
            x * self.0
        }
    }
    impl Stiff<1> for Linear {
        fn jacobian(&self, _: f64, _: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
            SMatrix::<f64, 1, 1>::new(self.0)
        }
        fn newton_atol(&self) -> SVector<f64, 1> {
            SVector::<f64, 1>::new(1e-14)
        }
    }

    #[test]
    fn l_stable_damps_very_stiff_modes_in_one_step() {
        let x = sdirk3_step(&Linear(-1e9), 0.0, &SVector::<f64, 1>::new(1.0), 1.0).unwrap();
        assert!(x[0].abs() < 1e-8, "{}", x[0]);
        // The same with a forcing the stage times must follow: x ends near cos(1).
        let y = sdirk3_step(&ProtheroRobinson(-1e9), 0.0, &SVector::<f64, 1>::new(2.0), 1.0).unwrap();
        assert!((y[0] - 1.0_f64.cos()).abs() < 1e-7, "{}", y[0]);
    }

    #[test]
    fn error_estimate_is_third_order_and_small_for_stiff_modes() {
        // On x' = −x the estimate falls by ≈ 8 per halving of h; on x' = −10⁹·x the filter keeps
        // it near zero (the step damps that mode exactly as it should).
        let one = SVector::<f64, 1>::new(1.0);
        let estimates: Vec<f64> = [0.1, 0.05, 0.025].iter().map(|&h| Sdirk3::step_with_error(&Linear(-1.0), 0.0, &one, h).unwrap().1[0].abs()).collect();
        for pair in estimates.windows(2) {
            let ratio = pair[0] / pair[1];
            assert!((6.5..9.5).contains(&ratio), "estimates {estimates:?}");
        }
        let (_, stiff) = Sdirk3::step_with_error(&Linear(-1e9), 0.0, &one, 1e-3).unwrap();
        assert!(stiff[0].abs() < 1e-5, "{}", stiff[0]);
    }

    #[test]
    fn third_order_on_linear_problems() {
        assert_order(&Sdirk3);
    }

    /// A tanh "friction" problem that makes plain Newton cycle.
    struct Tanh;
    impl super::super::Rhs<1> for Tanh {
        fn rhs(&self, _: f64, x: &SVector<f64, 1>) -> SVector<f64, 1> {
            SVector::<f64, 1>::new(-5000.0 * (1000.0 * x[0]).tanh())
        }
    }
    impl Stiff<1> for Tanh {
        fn jacobian(&self, _: f64, x: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
            let c = (1000.0 * x[0]).cosh();
            SMatrix::<f64, 1, 1>::new(-5e6 / (c * c))
        }
        fn newton_atol(&self) -> SVector<f64, 1> {
            SVector::<f64, 1>::new(1e-10)
        }
    }

    #[test]
    fn tanh_friction_converges_to_rest() {
        let mut x = SVector::<f64, 1>::new(0.3);
        for i in 0..100 {
            x = Sdirk3.step(&Tanh, i as f64 * 2e-4, &x, 2e-4).unwrap();
        }
        assert!(x[0].abs() < 1e-6, "{}", x[0]);
    }
}
