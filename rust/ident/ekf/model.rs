//! The identification model of the filter, generic over the scalar (f64 or the dual number):
//! the smooth friction and the right-hand side (3.22) with its Jacobian on the stiffness curve
//! of `plant::stiffness` (with coefficients of type T), operation for operation as the f64
//! plant functions compute them.

use nalgebra::{Matrix2, Vector2};

use crate::ident::sensitivity::N_PARAMS;
use crate::params::EmbParams;
use crate::plant::scalar::{tanh, Scalar};
use crate::plant::stiffness::Stiffness;

/// The identified parameters in physical units, as scalars `T`, and the fixed J, N, eps.
#[derive(Debug, Clone, Copy)]
pub(super) struct Model<T: Copy> {
    stiffness: Stiffness<T>,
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
            stiffness: Stiffness::Cubic { k1: v(0), k2: v(1) },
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
            stiffness: self.stiffness.real(),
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

    /// Fcl(θ), 0 in the air gap.
    pub(super) fn clamp_force(&self, theta: T) -> T {
        self.stiffness.clamp_force(theta)
    }

    /// dFcl/dθ.
    pub(super) fn clamp_force_slope(&self, theta: T) -> T {
        self.stiffness.slope(theta)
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

/// Closed-form inverse of a 2×2 matrix; None when singular or not finite.
pub(super) fn inverse<T: Scalar>(m: &Matrix2<T>) -> Option<Matrix2<T>> {
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    if !(det.re().is_finite() && det.re() != 0.0) {
        return None;
    }
    let inv = det.recip();
    Some(Matrix2::new(m[(1, 1)] * inv, -m[(0, 1)] * inv, -m[(1, 0)] * inv, m[(0, 0)] * inv))
}
