//! The integrator interface: a right-hand side x' = f(t, x), its Jacobian for implicit schemes,
//! and one step signature that every scheme implements, one scheme per file.
//!
//! A caller names a scheme (a unit struct such as [`Rk4`] or [`Sdirk3`]) and steps a system
//! that implements [`Rhs`] (explicit schemes) or [`Stiff`] (schemes that need ∂f/∂x):
//! `Sdirk3.step(&sys, t, &x, h)`. Everything is generic over a fixed-size state (nalgebra
//! `SVector<f64, N>`), so the hot loops stay allocation-free and monomorphised, never `dyn`.
//!
//! - [`Integrator::step`] returns `Result`: implicit schemes can fail (Newton) after their own
//!   recovery (step halving in [`Sdirk3`]).
//! - [`Explicit::advance`] is the infallible step of the explicit schemes, which also implement
//!   [`Integrator`] (wrapping the state in `Ok`).
//!
//! Schemes: [`ForwardEuler`], [`Rk4`] and [`Rk4Paired`] (the same RK4 with its stage sum in
//! another order: kept so that each call site keeps its rounding), [`BackwardEuler`],
//! [`Sdirk3`], [`linearly_implicit_euler`] (increments for a diagonal mass matrix, used by the
//! vehicle corner), [`Hybrid`] (RK4 where h·‖J‖∞ is small, SDIRK3 elsewhere, with the
//! event location of [`hybrid::locate_event`]) and [`layered::advance_layered`] (RK4 outside a
//! thin stiff layer, SDIRK3 in it, the entries located).

use nalgebra::{SMatrix, SVector};

use crate::error::Result;

pub mod backward_euler;
pub mod forward_euler;
pub mod hybrid;
pub mod layered;
pub mod linearly_implicit_euler;
pub mod rk4;
pub mod sdirk3;

pub use backward_euler::BackwardEuler;
pub use forward_euler::ForwardEuler;
pub use hybrid::{ExplicitSteps, Hybrid};
pub use rk4::{Rk4, Rk4Paired};
pub use sdirk3::Sdirk3;

/// How a model with stiff and non-stiff phases is stepped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum StepScheme {
    /// Explicit RK4 where the model is not stiff (h·‖J‖∞ ≤ 1: Karnopp slip, smooth friction
    /// outside its layer at ω = 0), SDIRK3 elsewhere; see [`Hybrid`] and [`layered`].
    #[default]
    Auto,
    /// SDIRK3 throughout.
    Implicit,
    /// Classical RK4 throughout, fixed steps (a real-time target's scheme): cheap where the
    /// accuracy asked for is loose, stable only while h·‖J‖∞ stays small (smooth friction's
    /// layer at ω = 0 is stiff; the tanh bounds what an unstable step can do there).
    Explicit,
}

/// A right-hand side x' = f(t, x).
///
/// Inputs (voltage, torque) are held constant over a step by the caller (zero-order hold);
/// autonomous systems ignore `t`.
pub trait Rhs<const N: usize> {
    /// The derivative f(t, x).
    fn rhs(&self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N>;
}

/// A right-hand side with its analytic Jacobian, for the implicit schemes.
pub trait Stiff<const N: usize>: Rhs<N> {
    /// The Jacobian ∂f/∂x at (t, x).
    fn jacobian(&self, t: f64, x: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    /// Absolute Newton tolerance per component (units of the state).
    fn newton_atol(&self) -> SVector<f64, N>;
}

/// One step of a scheme: x(t) ↦ x(t + h) for the system `S`.
pub trait Integrator<S, const N: usize> {
    /// Order of convergence (checked by each scheme's tests).
    const ORDER: u32;
    /// One step of size `h` from (`t`, `x`); an error if the scheme's solve fails.
    fn step(&self, sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> Result<SVector<f64, N>>;
}

/// An explicit scheme: one step that cannot fail.
pub trait Explicit<S, const N: usize> {
    /// One step of size `h` from (`t`, `x`).
    fn advance(&self, sys: &S, t: f64, x: &SVector<f64, N>, h: f64) -> SVector<f64, N>;
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The Prothero–Robinson problem x' = λ·(x − cos t) − sin t, exact solution x = cos t from
    /// x(0) = 1: linear, with a stiffness λ of our choice and a time dependence the stages
    /// must follow.
    pub struct ProtheroRobinson(pub f64);

    impl Rhs<1> for ProtheroRobinson {
        fn rhs(&self, t: f64, x: &SVector<f64, 1>) -> SVector<f64, 1> {
            SVector::<f64, 1>::new(self.0 * (x[0] - t.cos()) - t.sin())
        }
    }

    impl Stiff<1> for ProtheroRobinson {
        fn jacobian(&self, _: f64, _: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
            SMatrix::<f64, 1, 1>::new(self.0)
        }
        fn newton_atol(&self) -> SVector<f64, 1> {
            SVector::<f64, 1>::new(1e-14)
        }
    }

    /// x' = −x (λ = −1 and the cosine terms dropped: exact solution e^−t).
    pub struct Decay;

    impl Rhs<1> for Decay {
        fn rhs(&self, _: f64, x: &SVector<f64, 1>) -> SVector<f64, 1> {
            -x
        }
    }

    impl Stiff<1> for Decay {
        fn jacobian(&self, _: f64, _: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
            SMatrix::<f64, 1, 1>::new(-1.0)
        }
        fn newton_atol(&self) -> SVector<f64, 1> {
            SVector::<f64, 1>::new(1e-14)
        }
    }

    /// Observed orders log2(e(h)/e(h/2)) of `scheme` on `sys` over [0, 1] from x(0) = 1, with
    /// 10, 20, 40 and 80 steps, against the exact end value `exact`.
    pub fn observed_orders<S, I: Integrator<S, 1>>(scheme: &I, sys: &S, exact: f64) -> Vec<f64> {
        let errors: Vec<f64> = [10, 20, 40, 80]
            .iter()
            .map(|&n| {
                let h = 1.0 / n as f64;
                let mut x = SVector::<f64, 1>::new(1.0);
                for k in 0..n {
                    x = scheme.step(sys, k as f64 * h, &x, h).unwrap();
                }
                (x[0] - exact).abs()
            })
            .collect();
        errors.windows(2).map(|pair| (pair[0] / pair[1]).log2()).collect()
    }

    /// Every observed order of `scheme` within 0.3 of its [`Integrator::ORDER`], on x' = −x and
    /// on the time-dependent Prothero–Robinson problem with λ = −2.
    pub fn assert_order<I: Integrator<Decay, 1> + Integrator<ProtheroRobinson, 1>>(scheme: &I) {
        let expected = <I as Integrator<Decay, 1>>::ORDER as f64;
        let decay = observed_orders(scheme, &Decay, (-1.0_f64).exp());
        let forced = observed_orders(scheme, &ProtheroRobinson(-2.0), 1.0_f64.cos());
        for order in decay.iter().chain(&forced) {
            assert!((order - expected).abs() < 0.3, "observed {decay:?} on x' = −x, {forced:?} on Prothero–Robinson; expected {expected}");
        }
    }
}
