//! The full-order model with LuGre friction: mechanics, armature and the bristle state,
//! x = [θ, ω, iq, z], with the voltage held. One generic right-hand side; its Jacobian by
//! forward-mode AD (num-dual), for SDIRK3.

use nalgebra::{Matrix4, Vector4};
use num_dual::jacobian;

use super::armature::Reciprocals;
use crate::params::EmbParams;
use crate::plant::friction::lugre::LuGre;
use crate::plant::integrate::{Rhs, Stiff};
use crate::plant::scalar::Scalar;

pub(super) struct LuGreArmatureRhs<'a> {
    pub(super) p: &'a EmbParams,
    pub(super) lugre: &'a LuGre,
    pub(super) inv: &'a Reciprocals,
    pub(super) voltage: f64,
    /// Some(c): the amplifier holds iq at c·i_max (iq' = 0).
    pub(super) current_held: Option<f64>,
}

impl LuGreArmatureRhs<'_> {
    /// (3.6) with Tf from the bristle state.
    #[inline]
    fn evaluate<S: Scalar>(&self, x: &Vector4<S>) -> Vector4<S> {
        let p = self.p;
        let (theta, omega, current, bristle) = (x[0], x[1], x[2], x[3]);
        let force = p.stiffness.clamp_force(theta);
        let (rate, friction) = self.lugre.rate_and_torque(force, omega, bristle);
        let current_rate = match self.current_held {
            Some(_) => S::from(0.0),
            None => (current * -p.rm - omega * p.kb + self.voltage) * self.inv.lm,
        };
        let acceleration = (current * p.kt - force * p.n - friction) * self.inv.j;
        Vector4::new(omega, acceleration, current_rate, rate)
    }
}

impl Rhs<4> for LuGreArmatureRhs<'_> {
    #[inline]
    fn rhs(&self, _: f64, x: &Vector4<f64>) -> Vector4<f64> {
        self.evaluate(x)
    }
}

impl Stiff<4> for LuGreArmatureRhs<'_> {
    fn jacobian(&self, _: f64, x: &Vector4<f64>) -> Matrix4<f64> {
        jacobian(|x| self.evaluate(&x), x).1
    }

    fn newton_atol(&self) -> Vector4<f64> {
        Vector4::new(1e-10, 1e-8, 1e-9, 1e-13)
    }
}
