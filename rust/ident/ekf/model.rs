//! The identification model of the filter, generic over the scalar (f64 or the dual number):
//! the stiffness curve, the smooth friction and the right-hand side (3.22) with its Jacobian,
//! operation for operation as the f64 plant functions compute them.

use nalgebra::{Matrix2, Vector2};

use super::Scalar;
use crate::ident::sensitivity::N_PARAMS;
use crate::params::EmbParams;

/// The identified parameters in physical units, as scalars `T`, and the fixed J, N, eps.
#[derive(Debug, Clone, Copy)]
pub(super) struct Model<T> {
    k1: T,
    k2: T,
    tc: T,
    ts0: T,
    tv: T,
    mu_s: T,
    omega_s: T,
    pub(super) inertia: f64,
    gear: f64,
    eps: f64,
}

impl<T: Scalar> Model<T> {
    pub(super) fn new(base: &EmbParams, p_bar: &[T; N_PARAMS], p_nom: &[f64; N_PARAMS]) -> Self {
        let v = |i: usize| p_bar[i] * p_nom[i]; // (4.8)
        Self {
            k1: v(0),
            k2: v(1),
            tc: v(2),
            ts0: v(3),
            tv: v(4),
            mu_s: v(5),
            omega_s: v(6),
            inertia: base.j,
            gear: base.n,
            eps: base.eps,
        }
    }

    pub(super) fn real(&self) -> Model<f64> {
        Model {
            k1: self.k1.re(),
            k2: self.k2.re(),
            tc: self.tc.re(),
            ts0: self.ts0.re(),
            tv: self.tv.re(),
            mu_s: self.mu_s.re(),
            omega_s: self.omega_s.re(),
            inertia: self.inertia,
            gear: self.gear,
            eps: self.eps,
        }
    }

    /// Fcl(θ) = k1·θ³ + k2·θ² for θ > 0, 0 in the air gap (3.8).
    pub(super) fn clamp_force(&self, theta: T) -> T {
        if theta.re() <= 0.0 {
            T::zero()
        } else {
            theta * theta * (self.k1 * theta + self.k2)
        }
    }

    /// dFcl/dθ.
    pub(super) fn clamp_force_slope(&self, theta: T) -> T {
        if theta.re() <= 0.0 {
            T::zero()
        } else {
            theta * (self.k1 * theta * 3.0 + self.k2 * 2.0)
        }
    }

    /// f(x, Tm) = [ω, (Tm − N·Fcl − T̄f)/J] (3.22) with the smooth friction (3.11)–(3.12); the
    /// operations in the order of `plant::reduced::reduced_rhs`.
    pub(super) fn rhs(&self, x: &Vector2<T>, torque: f64) -> Vector2<T> {
        let (theta, omega) = (x[0], x[1]);
        let force = self.clamp_force(theta);
        let static_friction = self.ts0 + self.mu_s * force;
        let r = omega / self.omega_s;
        let level = self.tc + (static_friction - self.tc) / (r * r + 1.0);
        let friction = self.tv * omega + level * tanh(omega * self.eps);
        Vector2::new(omega, (-(force * self.gear) - friction + torque) / self.inertia)
    }

    /// ∂f/∂x (Appendix B), as `plant::friction::friction_partials` with d = tanh(eps·ω).
    pub(super) fn jacobian(&self, x: &Vector2<T>) -> Matrix2<T> {
        let (theta, omega) = (x[0], x[1]);
        let force = self.clamp_force(theta);
        let slope = self.clamp_force_slope(theta);
        let static_friction = self.ts0 + self.mu_s * force;
        let direction = tanh(omega * self.eps);
        let r = omega / self.omega_s;
        let inv = (r * r + 1.0).recip();
        let level = self.tc + (static_friction - self.tc) * inv;
        let dlevel_dtheta = self.mu_s * slope * inv;
        let dlevel_domega = -(static_friction - self.tc) * r * 2.0 / self.omega_s * inv * inv;
        let dfriction_dtheta = dlevel_dtheta * direction;
        let dfriction_domega = self.tv + dlevel_domega * direction + level * (-(direction * direction) + 1.0) * self.eps;
        Matrix2::new(
            T::zero(),
            T::one(),
            -(slope * self.gear + dfriction_dtheta) / self.inertia,
            -dfriction_domega / self.inertia,
        )
    }
}

/// tanh by the first-order chain rule around the real part: num-dual's sinh/cosh quotient
/// overflows to NaN for |x| > 710 (eps·ω reaches 3000), and this keeps the real part equal to
/// f64::tanh, as the f64 path and `plant::friction` compute it.
fn tanh<T: Scalar>(x: T) -> T {
    let value = x.re().tanh();
    T::from(value) + (x - T::from(x.re())) * (1.0 - value * value)
}

/// Closed-form inverse of a 2×2 matrix; None when singular or not finite.
pub(super) fn inverse<T: Scalar>(m: &Matrix2<T>) -> Option<Matrix2<T>> {
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    if !(det.re().is_finite() && det.re() != 0.0) {
        return None;
    }
    let inv = det.recip();
    Some(Matrix2::new(m[(1, 1)] * inv, -m[(0, 1)] * inv, -m[(1, 0)] * inv, m[(0, 0)] * inv))
}
