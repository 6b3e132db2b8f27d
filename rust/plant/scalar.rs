//! The scalar every model function is generic over: `f64` for simulation, and num-dual's
//! forward-mode numbers for exact derivatives — first order (`DualSVec64`) for the PEM gradient,
//! second order (`Dual2SVec64`) for the NMPC's Newton steps. One definition of the model then
//! gives values, gradients and Hessians (the model functions of [`super::stiffness`] and
//! [`super::friction`], the MPC prediction, the identification model).

use num_dual::DualNum;

/// What a model function needs from its scalar.
pub trait Scalar: DualNum<f64> + Copy + nalgebra::Scalar {}
impl<T> Scalar for T where T: DualNum<f64> + Copy + nalgebra::Scalar {}

/// Newton corrections an implicit solve must take in `S`'s arithmetic, from the converged real
/// root, for the derivatives of the root to be exact (implicit-function theorem): each
/// correction doubles the number of correct derivative orders, 0 → 1 → 3.
pub const fn newton_corrections<S: Scalar>() -> usize {
    match S::NDERIV {
        0 => 0,
        1 => 1,
        2 | 3 => 2,
        _ => 3,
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

/// tanh on any scalar with libm's tanh for the real part (what the f64 plant computes).
/// num-dual's own tanh, sinh/cosh, overflows to NaN for |x| > 710 (eps·ω reaches 3000).
#[inline]
pub fn tanh<S: Scalar>(x: S) -> S {
    tanh_from(x, x.re().tanh())
}

/// tanh on any scalar with [`fast_tanh`] for the real part (the MPC's prediction model).
#[inline]
pub fn tanh_fast<S: Scalar>(x: S) -> S {
    tanh_from(x, fast_tanh(x.re()))
}

/// tanh(x) from its real value t by the second-order Taylor composition around the real part,
/// t + δ·(1 − t²) − δ²·t·(1 − t²) with δ = x − re(x): exact for derivatives up to second order.
#[inline]
fn tanh_from<S: Scalar>(x: S, t: f64) -> S {
    if S::NDERIV == 0 {
        return S::from(t);
    }
    let d1 = 1.0 - t * t;
    let delta = x - x.re();
    if S::NDERIV == 1 {
        return S::from(t) + delta * d1;
    }
    S::from(t) + delta * (delta * (-t * d1) + d1)
}

/// exp on any scalar with libm's exp for the real part, derivatives by the chain rule.
#[inline]
pub fn exp<S: Scalar>(x: S) -> S {
    let e = x.re().exp();
    if S::NDERIV == 0 {
        return S::from(e);
    }
    let delta = x - x.re();
    S::from(e) + delta * (delta * (0.5 * e) + e)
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
        assert_eq!(newton_corrections::<f64>(), 0);
        assert_eq!(newton_corrections::<DualSVec64<3>>(), 1);
        assert_eq!(newton_corrections::<Dual2SVec64<3>>(), 2);
    }
}
