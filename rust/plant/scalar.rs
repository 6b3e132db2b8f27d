//! The scalar every model function is generic over: `f64` for simulation, and num-dual's
//! forward-mode numbers for exact derivatives — first order (`DualSVec64`) for the PEM gradient,
//! second order (`Dual2SVec64`) for the NMPC's Newton steps. One definition of the model then
//! gives values, gradients and Hessians (the model functions of [`super::stiffness`] and
//! [`super::friction`], the MPC prediction, the identification model).

use num_dual::{Dual2SVec64, Dual2_64, Dual64, DualNum, DualSVec64};

/// What a model function needs from its scalar.
pub trait Scalar: DualNum<f64> + Copy + nalgebra::Scalar + Chain {}
impl<T> Scalar for T where T: DualNum<f64> + Copy + nalgebra::Scalar + Chain {}

/// φ(x) from φ, φ′, φ″ at the real part of x, in one pass over the derivatives (num-dual's own
/// chain rule is private): what [`tanh`] and [`exp`] use, so that a second-order number costs
/// one gradient scaling and one rank-one Hessian update instead of two full products.
pub trait Chain: Sized {
    fn chain(&self, f0: f64, f1: f64, f2: f64) -> Self;
}

impl Chain for f64 {
    #[inline]
    fn chain(&self, f0: f64, _: f64, _: f64) -> f64 {
        f0
    }
}

impl Chain for Dual64 {
    #[inline]
    fn chain(&self, f0: f64, f1: f64, _: f64) -> Self {
        Dual64::new(f0, self.eps * f1)
    }
}

impl Chain for Dual2_64 {
    #[inline]
    fn chain(&self, f0: f64, f1: f64, f2: f64) -> Self {
        Dual2_64::new(f0, self.v1 * f1, self.v2 * f1 + self.v1 * self.v1 * f2)
    }
}

impl<const N: usize> Chain for DualSVec64<N> {
    #[inline]
    fn chain(&self, f0: f64, f1: f64, _: f64) -> Self {
        DualSVec64::new(f0, &self.eps * f1)
    }
}

impl<const N: usize> Chain for Dual2SVec64<N> {
    #[inline]
    fn chain(&self, f0: f64, f1: f64, f2: f64) -> Self {
        Dual2SVec64::new(f0, &self.v1 * f1, &self.v2 * f1 + self.v1.tr_mul(&self.v1) * f2)
    }
}

/// tanh(x) = (1 − e^{−2|x|})/(1 + e^{−2|x|})·sgn x: half the cost of libm's tanh, within 1e-16
/// absolute (what a friction level times it needs). Beyond |x| = 19 it is ±1 to the last bit;
/// returning that directly also keeps exp off its underflow path (errno handling), which
/// profiling showed at 16 % of an NMPC solve.
#[inline]
pub fn fast_tanh(x: f64) -> f64 {
    let a = x.abs();
    if a > 19.0 {
        return 1.0_f64.copysign(x);
    }
    let e = (-2.0 * a).exp();
    ((1.0 - e) / (1.0 + e)).copysign(x)
}

/// tanh on any scalar with libm's tanh for the real part (what the f64 plant computes), its
/// derivatives 1 − t² and −2t·(1 − t²) by the chain rule. num-dual's own tanh, sinh/cosh,
/// overflows to NaN for |x| > 710 (eps·ω reaches 3000).
#[inline]
pub fn tanh<S: Scalar>(x: S) -> S {
    let t = x.re().tanh();
    let d1 = 1.0 - t * t;
    x.chain(t, d1, -2.0 * t * d1)
}

/// exp on any scalar with libm's exp for the real part, derivatives by the chain rule.
#[inline]
pub fn exp<S: Scalar>(x: S) -> S {
    let e = x.re().exp();
    x.chain(e, e, e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{Dual2SVec64, DualSVec64};

    #[test]
    fn tanh_and_exp_carry_first_and_second_derivatives() {
        for x0 in [-3.0, -0.4, 0.0, 0.7, 25.0] {
            let t = x0.tanh();
            let d: DualSVec64<1> = tanh(DualSVec64::from_re(x0).derivative(0));
            assert_eq!(d.re, t);
            let g = d.eps.unwrap_generic(nalgebra::U1, nalgebra::U1)[0];
            assert!((g - (1.0 - t * t)).abs() < 1e-15);
            let h: Dual2SVec64<1> = tanh(Dual2SVec64::from_re(x0).derivative(0));
            let h2 = h.v2.unwrap_generic(nalgebra::U1, nalgebra::U1)[0];
            assert!((h2 - (-2.0 * t * (1.0 - t * t))).abs() < 1e-15, "{x0}: {h2}");
            let e: Dual2SVec64<1> = exp(Dual2SVec64::from_re(x0 / 10.0).derivative(0));
            let e2 = e.v2.unwrap_generic(nalgebra::U1, nalgebra::U1)[0];
            assert!((e2 - (x0 / 10.0).exp()).abs() < 1e-14 * e.re);
        }
        assert!((fast_tanh(0.3) - 0.3_f64.tanh()).abs() < 1e-16);
    }
}
