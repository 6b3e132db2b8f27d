//! The model structure of the identification (Sec. 4.2) and the identification model with its
//! identified parameters as scalars of any type (f64, or dual numbers for the sensitivities and
//! the EKF's gradient).
//!
//! The identified parameters of a calliper, in a fixed order: the stiffness curve's own — the
//! cubic's k1, k2 (3.8), a polynomial's c_1..c_d, a table's forces F_1..F_{n−1} at its fixed
//! angles (F_0 = 0 is contact) — then the friction's TC, Ts0, Tv, mu_s, omega_s (3.9)–(3.11),
//! then LuGre's σ0, σ1. J, N and the rest are known.
//!
//! The model is (3.22) with the smooth friction (3.12) at the parameters' `eps`, or with LuGre's
//! bristle state; x = [θ, ω, z] (z stays 0 with the thesis' friction). Its operations are those
//! of the plant's `reduced_rhs` and `LuGreReducedRhs`, so the f64 model is the plant to the bit.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use crate::error::{EmbError, Result};
use crate::params::EmbParams;
use crate::plant::friction::lugre::LuGre;
use crate::plant::friction::Friction;
use crate::plant::scalar::{tanh, Scalar};
use crate::plant::stiffness::{Polynomial, Stiffness, Table, MAX_TABLE_POINTS};

/// The most identified parameters: a full table's forces and the LuGre friction's seven.
pub const MAX_IDENTIFIED: usize = MAX_TABLE_POINTS - 1 + 7;

const FRICTION: [&str; 5] = ["TC", "Ts0", "Tv", "mu_s", "omega_s"];

/// The names of `p`'s identified parameters, in their order.
pub fn parameter_names(p: &EmbParams) -> Vec<String> {
    let mut names: Vec<String> = match &p.stiffness {
        Stiffness::Cubic { .. } => vec!["k1".into(), "k2".into()],
        Stiffness::Polynomial(poly) => (1..=poly.coefficients().len()).map(|i| format!("c{i}")).collect(),
        Stiffness::Table(table) => (1..table.len()).map(|i| format!("F{i}")).collect(),
    };
    names.extend(FRICTION.iter().map(|n| n.to_string()));
    if p.friction.is_lugre() {
        names.extend(["sigma0".to_string(), "sigma1".to_string()]);
    }
    names
}

/// The values of `p`'s identified parameters, in the order of [`parameter_names`].
pub fn identified(p: &EmbParams) -> Vec<f64> {
    let mut values: Vec<f64> = match &p.stiffness {
        Stiffness::Cubic { k1, k2 } => vec![*k1, *k2],
        Stiffness::Polynomial(poly) => poly.coefficients().to_vec(),
        Stiffness::Table(table) => table.forces()[1..].to_vec(),
    };
    values.extend([p.tc, p.ts0, p.tv, p.mu_s, p.omega_s]);
    if let Friction::LuGre { sigma0, sigma1 } = p.friction {
        values.extend([sigma0, sigma1]);
    }
    values
}

/// Errors unless `values` has one entry per identified parameter of `p`.
pub fn check_count(p: &EmbParams, name: &'static str, values: &[f64]) -> Result<()> {
    let expected = identified(p).len();
    if values.len() != expected {
        return Err(EmbError::InvalidInput {
            name,
            reason: format!("{} values; the model has {expected}: {}", values.len(), parameter_names(p).join(", ")),
        });
    }
    Ok(())
}

/// The stiffness curve of `p`'s kind (and table angles) with the parameters `values`.
fn stiffness_with<T: Scalar>(p: &EmbParams, values: &[T]) -> Result<Stiffness<T>> {
    Ok(match &p.stiffness {
        Stiffness::Cubic { .. } => Stiffness::Cubic { k1: values[0], k2: values[1] },
        Stiffness::Polynomial(poly) => Stiffness::Polynomial(Polynomial::new(&values[..poly.coefficients().len()])?),
        Stiffness::Table(table) => {
            let mut forces = [T::from(0.0); MAX_TABLE_POINTS];
            forces[1..table.len()].copy_from_slice(&values[..table.len() - 1]);
            Stiffness::Table(Table::through(table.angles(), &forces[..table.len()])?)
        }
    })
}

fn stiffness_count(p: &EmbParams) -> usize {
    match &p.stiffness {
        Stiffness::Cubic { .. } => 2,
        Stiffness::Polynomial(poly) => poly.coefficients().len(),
        Stiffness::Table(table) => table.len() - 1,
    }
}

/// `base` with the identified parameters set to `values` (physical units). Not validated as a
/// whole: an estimator's trial point may bend the curve over where the experiment never goes.
pub fn with_values(base: &EmbParams, values: &[f64]) -> Result<EmbParams> {
    check_count(base, "p_bar", values)?;
    let k = stiffness_count(base);
    let friction = match base.friction {
        Friction::Thesis => Friction::Thesis,
        Friction::LuGre { .. } => Friction::LuGre { sigma0: values[k + 5], sigma1: values[k + 6] },
    };
    let stiffness = stiffness_with(base, values)?;
    Ok(EmbParams { stiffness, friction, tc: values[k], ts0: values[k + 1], tv: values[k + 2], mu_s: values[k + 3], omega_s: values[k + 4], ..*base })
}

/// `base` with the identified parameters set to p̄·p_nom (4.8).
pub fn with_parameters(base: &EmbParams, p_bar: &[f64], p_nom: &[f64]) -> Result<EmbParams> {
    check_count(base, "p_nom", p_nom)?;
    let values: Vec<f64> = p_bar.iter().zip(p_nom).map(|(b, n)| b * n).collect();
    with_values(base, &values)
}

/// The identification model with its identified parameters of type `T`, in physical units.
#[derive(Debug, Clone, Copy)]
pub struct IdentModel<T: Copy> {
    stiffness: Stiffness<T>,
    tc: T,
    ts0: T,
    tv: T,
    mu_s: T,
    omega_s: T,
    lugre: Option<LuGre<T>>,
    pub inertia: f64,
    gear: f64,
    eps: f64,
}

impl<T: Scalar> IdentModel<T> {
    /// The model of `base`'s structure with the identified parameters `values` (physical).
    pub fn new(base: &EmbParams, values: &[T]) -> Result<Self> {
        let k = stiffness_count(base);
        let v = |i: usize| values[k + i];
        let lugre = base.friction.is_lugre().then(|| LuGre::new([v(5), v(6)], v(0), v(1), v(3), v(4), v(2)));
        Ok(Self {
            stiffness: stiffness_with(base, values)?,
            tc: v(0),
            ts0: v(1),
            tv: v(2),
            mu_s: v(3),
            omega_s: v(4),
            lugre,
            inertia: base.j,
            gear: base.n,
            eps: base.eps,
        })
    }

    /// The model with parameters p̄·p_nom (4.8).
    pub fn normalised(base: &EmbParams, p_bar: &[T], p_nom: &[f64]) -> Result<Self> {
        let values: Vec<T> = p_bar.iter().zip(p_nom).map(|(b, n)| *b * *n).collect();
        Self::new(base, &values)
    }

    /// The same model with the real parts of the parameters.
    pub fn real(&self) -> IdentModel<f64> {
        IdentModel {
            stiffness: self.stiffness.real(),
            tc: self.tc.re(),
            ts0: self.ts0.re(),
            tv: self.tv.re(),
            mu_s: self.mu_s.re(),
            omega_s: self.omega_s.re(),
            lugre: self.lugre.map(|l| {
                LuGre::new([l.sigma0.re(), l.sigma1.re()], self.tc.re(), self.ts0.re(), self.mu_s.re(), self.omega_s.re(), self.tv.re())
            }),
            inertia: self.inertia,
            gear: self.gear,
            eps: self.eps,
        }
    }

    /// Fcl(θ), 0 in the air gap.
    pub fn clamp_force(&self, theta: T) -> T {
        self.stiffness.clamp_force(theta)
    }

    /// dFcl/dθ. The thesis' cubic in the filter's own operation order, θ·(k1·θ·3 + k2·2), which
    /// rounds differently from the plant's θ·(θ·3k1 + 2k2): the default's PEM estimates stay
    /// the same to the bit.
    pub fn clamp_force_slope(&self, theta: T) -> T {
        match self.stiffness {
            Stiffness::Cubic { k1, k2 } if theta.re() > 0.0 => theta * (k1 * theta * 3.0 + k2 * 2.0),
            _ => self.stiffness.slope(theta),
        }
    }

    /// f(x, Tm) = [ω, (Tm − N·Fcl − Tf)/J, ż] (3.22): the smooth friction (3.11)–(3.12) with
    /// ż = 0, or LuGre's; the operations in the order of the plant's right-hand sides.
    pub fn rhs(&self, x: &Vector3<T>, torque: f64) -> Vector3<T> {
        let (theta, omega) = (x[0], x[1]);
        let force = self.clamp_force(theta);
        let (friction, rate) = match &self.lugre {
            Some(lugre) => {
                let (rate, friction) = lugre.rate_and_torque(force, omega, x[2]);
                (friction, rate)
            }
            None => {
                let static_friction = self.ts0 + self.mu_s * force;
                let r = omega / self.omega_s;
                let level = self.tc + (static_friction - self.tc) / (r * r + 1.0);
                (self.tv * omega + level * tanh(omega * self.eps), T::zero())
            }
        };
        Vector3::new(omega, (-(force * self.gear) - friction + torque) / self.inertia, rate)
    }

    /// f of the two-state model (the thesis' friction).
    pub fn rhs2(&self, x: &Vector2<T>, torque: f64) -> Vector2<T> {
        let f = self.rhs(&Vector3::new(x[0], x[1], T::zero()), torque);
        Vector2::new(f[0], f[1])
    }

    /// ∂f/∂x of the two-state model with the thesis' friction (Appendix B), as
    /// `plant::friction::friction_partials` with d = tanh(eps·ω).
    pub fn jacobian2(&self, x: &Vector2<T>) -> Matrix2<T> {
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

impl<T: Scalar> IdentModel<T> {
    /// ∂f/∂x of the three-state model (LuGre's bristles; with the thesis' friction z does not
    /// enter and the upper 2×2 block is [`Self::jacobian2`]).
    pub fn jacobian3(&self, x: &Vector3<T>) -> Matrix3<T> {
        let Some(lugre) = &self.lugre else {
            let j = self.jacobian2(&Vector2::new(x[0], x[1]));
            return Matrix3::new(j[(0, 0)], j[(0, 1)], T::zero(), j[(1, 0)], j[(1, 1)], T::zero(), T::zero(), T::zero(), T::zero());
        };
        let (theta, omega) = (x[0], x[1]);
        let slope = self.stiffness.slope(theta);
        let d = lugre.partials(self.clamp_force(theta), slope, omega, x[2]);
        let inv_j = 1.0 / self.inertia;
        Matrix3::new(
            T::zero(),
            T::one(),
            T::zero(),
            -(slope * self.gear + d.torque[0]) * inv_j,
            -d.torque[1] * inv_j,
            -d.torque[2] * inv_j,
            d.rate[0],
            d.rate[1],
            d.rate[2],
        )
    }
}

/// Closed-form inverse of a 2×2 matrix; None when singular or not finite.
pub fn inverse2<T: Scalar>(m: &Matrix2<T>) -> Option<Matrix2<T>> {
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    if !(det.re().is_finite() && det.re() != 0.0) {
        return None;
    }
    let inv = det.recip();
    Some(Matrix2::new(m[(1, 1)] * inv, -m[(0, 1)] * inv, -m[(1, 0)] * inv, m[(0, 0)] * inv))
}

/// Inverse of a 3×3 matrix by its cofactors; None when singular or not finite.
pub fn inverse3<T: Scalar>(m: &Matrix3<T>) -> Option<Matrix3<T>> {
    let c = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        m[(r0, c0)] * m[(r1, c1)] - m[(r0, c1)] * m[(r1, c0)]
    };
    let det = m[(0, 0)] * c(0, 0) + m[(0, 1)] * c(0, 1) + m[(0, 2)] * c(0, 2);
    if !(det.re().is_finite() && det.re() != 0.0) {
        return None;
    }
    let inv = det.recip();
    Some(Matrix3::from_fn(|i, j| c(j, i) * inv))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::reduced::{reduced_rhs, LuGreReducedRhs};
    use crate::plant::integrate::Rhs;

    fn press() -> EmbParams {
        let angles: Vec<f64> = (0..12).map(|i| i as f64 * 2.5).collect();
        let forces: Vec<f64> = angles.iter().map(|a| a * a * (14.0 * a + 24.0)).collect();
        EmbParams { stiffness: Stiffness::Table(Table::new(&angles, &forces).unwrap()), ..EmbParams::optimised() }
    }

    /// The closed-form three-state Jacobian is forward-mode AD of the right-hand side.
    #[test]
    fn jacobian3_is_the_derivative_of_the_rhs() {
        use num_dual::{jacobian, DualSVec64};
        let p = EmbParams { friction: Friction::LuGre { sigma0: 1e4, sigma1: 0.3 }, ..press() };
        let model = IdentModel::new(&p, &identified(&p)).unwrap();
        let values: Vec<DualSVec64<3>> = identified(&p).iter().map(|&v| DualSVec64::from(v)).collect();
        let dual = IdentModel::new(&p, &values).unwrap();
        for x in [Vector3::new(11.0, 25.0, 1e-4), Vector3::new(4.0, -3.0, -2e-5), Vector3::new(-0.2, 0.5, 1e-6), Vector3::new(20.0, 1e-3, 3e-5)] {
            let (_, expected) = jacobian(|x| dual.rhs(&x, 0.7), &x);
            let got = model.jacobian3(&x);
            for (a, b) in got.iter().zip(expected.iter()) {
                assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{x}: {got} vs {expected}");
            }
        }
    }

    #[test]
    fn names_values_and_round_trip_for_every_structure() {
        let lugre = EmbParams { friction: Friction::LuGre { sigma0: 1e4, sigma1: 0.3 }, ..press() };
        let quartic = EmbParams { stiffness: Stiffness::Polynomial(Polynomial::new(&[150.0, 25.0, 0.2, -0.003]).unwrap()), ..EmbParams::optimised() };
        for p in [EmbParams::optimised(), press(), lugre, quartic] {
            let (names, values) = (parameter_names(&p), identified(&p));
            assert_eq!(names.len(), values.len());
            let back = with_values(&p, &values).unwrap();
            assert_eq!(back, p, "{names:?}");
        }
        assert_eq!(parameter_names(&lugre)[..2], ["F1".to_string(), "F2".to_string()]);
        assert_eq!(parameter_names(&lugre).len(), 11 + 7);
        assert!(with_values(&lugre, &[1.0; 3]).is_err());
    }

    #[test]
    fn the_f64_model_is_the_plant() {
        for p in [EmbParams { eps: 10.0, ..EmbParams::optimised() }, EmbParams { eps: 10.0, ..press() }] {
            let model = IdentModel::new(&p, &identified(&p)).unwrap();
            for x in [Vector2::new(12.0, 40.0), Vector2::new(3.0, -2.0), Vector2::new(-0.5, 0.1)] {
                assert_eq!(model.rhs2(&x, 1.3), reduced_rhs(&p, &x, 1.3));
            }
        }
        let p = EmbParams { friction: Friction::LuGre { sigma0: 1e4, sigma1: 0.3 }, ..press() };
        let model = IdentModel::new(&p, &identified(&p)).unwrap();
        let lugre = LuGre::of(&p).unwrap();
        let plant = LuGreReducedRhs { p: &p, lugre: &lugre, torque: 0.7 };
        let x = Vector3::new(11.0, 25.0, 1e-4);
        assert_eq!(model.rhs(&x, 0.7), plant.rhs(0.0, &x));
    }
}
