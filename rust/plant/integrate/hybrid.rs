//! The hybrid step of event-driven models: explicit RK4 where a phase is not stiff (h·‖J‖∞
//! small), SDIRK3 elsewhere, and the location of an event inside a step.
//!
//! The full-order plant in Karnopp slip (no tanh) has h·‖J‖∞ ≈ 0.3 at 200 µs, where RK4 is
//! cheaper (no Jacobian, no Newton) and more accurate (order 4) than SDIRK3; the smooth-friction
//! model is stiff and takes SDIRK3. Which applies is resolved once per model where a global bound
//! of ‖J‖∞ exists ([`ExplicitSteps::Always`]), else checked at every step. An event (a margin
//! function of the state crossing zero within a step) is located on the step length by Illinois
//! regula falsi on re-stepped states ([`locate_event`]); what the event means (the stick–slip
//! switch) is the model's business.

use nalgebra::{Const, DimMin, SVector};

use super::{Explicit, Integrator, Rk4Paired, Sdirk3, Stiff};
use crate::error::Result;

/// Largest h·‖J‖∞ for which a step is taken by explicit RK4 (its real stability interval is
/// 2.79; the norm bounds the spectral radius, so this keeps a wide margin).
pub const EXPLICIT_STEP_LIMIT: f64 = 1.0;

/// Where the hybrid step is explicit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ExplicitSteps {
    /// SDIRK3 throughout.
    Never,
    /// RK4 throughout: a bound of ‖J‖∞ times the step is within the limit everywhere.
    Always,
    /// RK4 where h·‖J(x)‖∞ ≤ [`EXPLICIT_STEP_LIMIT`] at the step start (no global bound).
    Check,
}

/// RK4 ([`Rk4Paired`]) or SDIRK3 with halving ([`Sdirk3`]), chosen per [`ExplicitSteps`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Hybrid(pub ExplicitSteps);

impl<S: Stiff<N>, const N: usize> Integrator<S, N> for Hybrid
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    /// The lower of the two schemes' orders.
    const ORDER: u32 = 3;

    /// RK4 inline where it applies everywhere (the hot Karnopp slip loop); the checked and the
    /// implicit step out of line, so that the explicit path stays small enough to inline.
    #[inline]
    fn step(&self, sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> Result<SVector<f64, N>> {
        match self.0 {
            ExplicitSteps::Always => Ok(Rk4Paired.advance(sys, t, x, h)),
            steps => checked_step(steps, sys, t, x, h),
        }
    }
}

/// RK4 where h·‖J(x)‖∞ ≤ [`EXPLICIT_STEP_LIMIT`] at the step start under `Check`, else SDIRK3.
#[inline(never)]
fn checked_step<S: Stiff<N>, const N: usize>(steps: ExplicitSteps, sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> Result<SVector<f64, N>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    if steps == ExplicitSteps::Check {
        let j = sys.jacobian(t, x);
        if h * (0..N).map(|i| j.row(i).abs().sum()).fold(0.0, f64::max) <= EXPLICIT_STEP_LIMIT {
            return Ok(Rk4Paired.advance(sys, t, x, h));
        }
    }
    Sdirk3.step(sys, t, x, h)
}

/// Step length τ ∈ (0, h] at which `margin` (≥ 0 at x0, < 0 at x1, the end of the step of
/// length h from (t, x0)) reaches 0, by Illinois regula falsi on states re-stepped from x0 with
/// `scheme`; converged where |margin| ≤ `tolerance` or the bracket is down to 1e-14·h.
/// Returns τ and the state there.
#[allow(clippy::too_many_arguments)]
pub fn locate_event<S, I: Integrator<S, N>, const N: usize>(
    scheme: &I,
    sys: &S,
    t: f64,
    x0: &SVector<f64, N>,
    x1: &SVector<f64, N>,
    h: f64,
    margin: impl Fn(&SVector<f64, N>) -> f64,
    tolerance: f64,
) -> Result<(f64, SVector<f64, N>)> {
    let restep = |tau: f64| -> Result<(f64, SVector<f64, N>)> {
        let x = scheme.step(sys, t, x0, tau)?;
        Ok((margin(&x), x))
    };
    locate_root(restep, (margin(x0), margin(x1), *x1), h, tolerance)
}

/// τ ∈ (0, h] where `margin_at(τ)` = (margin, state) reaches 0, by Illinois regula falsi from
/// the bracket's margins at 0 (≥ 0) and at h (< 0, with the state there); converged where
/// |margin| ≤ `tolerance` or the bracket is down to 1e-14·h. Returns τ and the state there
/// (the bracket's negative end if the search does not converge).
pub fn locate_root<X: Copy>(
    margin_at: impl Fn(f64) -> Result<(f64, X)>,
    (start, end, end_state): (f64, f64, X),
    h: f64,
    tolerance: f64,
) -> Result<(f64, X)> {
    let (mut a, mut fa) = (0.0, start);
    let (mut b, mut fb) = (h, end);
    let mut xb = end_state;
    let mut side = 0;
    for _ in 0..60 {
        let tau = if fa - fb > 0.0 { b - fb * (b - a) / (fb - fa) } else { 0.5 * (a + b) };
        let tau = tau.clamp(a + 1e-3 * (b - a), b - 1e-3 * (b - a));
        let (f, x) = margin_at(tau)?;
        if f.abs() <= tolerance || (b - a) <= 1e-14 * h.max(1e-300) {
            return Ok((tau, x));
        }
        if f < 0.0 {
            (b, fb, xb) = (tau, f, x);
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            (a, fa) = (tau, f);
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    Ok((b, xb))
}

#[cfg(test)]
mod tests {
    use super::super::tests::{assert_order, observed_orders, Decay};
    use super::*;

    #[test]
    fn third_order_implicit_and_fourth_order_explicit() {
        assert_order(&Hybrid(ExplicitSteps::Never));
        // h·‖J‖∞ = h ≤ 1 on x' = −x: the checked step is RK4.
        for hybrid in [Hybrid(ExplicitSteps::Always), Hybrid(ExplicitSteps::Check)] {
            for order in observed_orders(&hybrid, &Decay, (-1.0_f64).exp()) {
                assert!((order - 4.0).abs() < 0.3, "{hybrid:?}: observed order {order}");
            }
        }
    }

    #[test]
    fn locates_where_a_decay_crosses_a_level() {
        // x' = −x from 1 crosses 0.5 at τ = ln 2.
        let scheme = Hybrid(ExplicitSteps::Always);
        let x0 = SVector::<f64, 1>::new(1.0);
        let x1 = scheme.step(&Decay, 0.0, &x0, 1.0).unwrap();
        let (tau, x) = locate_event(&scheme, &Decay, 0.0, &x0, &x1, 1.0, |x| x[0] - 0.5, 1e-12).unwrap();
        assert!((x[0] - 0.5).abs() <= 1e-12, "{}", x[0]);
        assert!((tau - 2.0_f64.ln()).abs() < 1e-2, "{tau}");
    }
}
