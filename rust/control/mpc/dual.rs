//! [`Hyper`], the derivative-carrying scalar of the prediction model: a second-order
//! forward-mode number carrying the gradient and Hessian with respect to N ≤ 3 decision
//! variables. Fixed-size arrays on the stack: no allocation, no `Option` per operation.

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::real::{tanh, Real};

/// v + gᵀδ + ½ δᵀHδ: value, gradient and Hessian in N variables. Only the upper triangle
/// `h[i][j]`, i ≤ j, is carried (the Hessian is symmetric); read it with [`Hyper::hessian`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hyper<const N: usize> {
    pub v: f64,
    pub g: [f64; N],
    pub h: [[f64; N]; N],
}

impl<const N: usize> Hyper<N> {
    /// The i-th independent variable at `value`.
    #[inline]
    pub fn variable(value: f64, i: usize) -> Self {
        let mut g = [0.0; N];
        g[i] = 1.0;
        Self { v: value, g, h: [[0.0; N]; N] }
    }

    /// H_ij of the symmetric Hessian from the stored upper triangle.
    #[inline]
    pub fn hessian(&self, i: usize, j: usize) -> f64 {
        self.h[i.min(j)][i.max(j)]
    }

    /// φ(self) from φ, φ', φ'' at the value.
    #[inline]
    fn chain(self, f: f64, d1: f64, d2: f64) -> Self {
        let mut out = Self { v: f, g: [0.0; N], h: [[0.0; N]; N] };
        for i in 0..N {
            out.g[i] = d1 * self.g[i];
            for j in i..N {
                out.h[i][j] = d1 * self.h[i][j] + d2 * self.g[i] * self.g[j];
            }
        }
        out
    }
}

impl<const N: usize> Add for Hyper<N> {
    type Output = Self;
    #[inline]
    fn add(mut self, b: Self) -> Self {
        self.v += b.v;
        for i in 0..N {
            self.g[i] += b.g[i];
            for j in i..N {
                self.h[i][j] += b.h[i][j];
            }
        }
        self
    }
}

impl<const N: usize> Sub for Hyper<N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, b: Self) -> Self {
        self.v -= b.v;
        for i in 0..N {
            self.g[i] -= b.g[i];
            for j in i..N {
                self.h[i][j] -= b.h[i][j];
            }
        }
        self
    }
}

impl<const N: usize> Neg for Hyper<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self * -1.0
    }
}

impl<const N: usize> Mul for Hyper<N> {
    type Output = Self;
    #[inline]
    fn mul(self, b: Self) -> Self {
        let mut out = Self { v: self.v * b.v, g: [0.0; N], h: [[0.0; N]; N] };
        for i in 0..N {
            out.g[i] = self.g[i] * b.v + b.g[i] * self.v;
            for j in i..N {
                out.h[i][j] =
                    self.h[i][j] * b.v + b.h[i][j] * self.v + self.g[i] * b.g[j] + self.g[j] * b.g[i];
            }
        }
        out
    }
}

impl<const N: usize> Div for Hyper<N> {
    type Output = Self;
    #[inline]
    #[allow(clippy::suspicious_arithmetic_impl)] // a/b = a·(1/b), with 1/b's own derivatives
    fn div(self, b: Self) -> Self {
        self * b.recip()
    }
}

impl<const N: usize> Add<f64> for Hyper<N> {
    type Output = Self;
    #[inline]
    fn add(mut self, b: f64) -> Self {
        self.v += b;
        self
    }
}

impl<const N: usize> Sub<f64> for Hyper<N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, b: f64) -> Self {
        self.v -= b;
        self
    }
}

impl<const N: usize> Mul<f64> for Hyper<N> {
    type Output = Self;
    #[inline]
    fn mul(mut self, b: f64) -> Self {
        self.v *= b;
        for i in 0..N {
            self.g[i] *= b;
            for j in i..N {
                self.h[i][j] *= b;
            }
        }
        self
    }
}

impl<const N: usize> Real for Hyper<N> {
    const NEWTON_CORRECTIONS: usize = 2;
    #[inline]
    fn constant(value: f64) -> Self {
        Self { v: value, g: [0.0; N], h: [[0.0; N]; N] }
    }
    #[inline]
    fn re(self) -> f64 {
        self.v
    }
    #[inline]
    fn tanh(self) -> Self {
        let t = tanh(self.v);
        let d1 = 1.0 - t * t;
        self.chain(t, d1, -2.0 * t * d1)
    }
    #[inline]
    fn recip(self) -> Self {
        let r = 1.0 / self.v;
        self.chain(r, -r * r, 2.0 * r * r * r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f<T: Real>(x: T, y: T) -> T {
        (x * y + x * 3.0).tanh() / (y * y + 2.0) - x
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let (x0, y0, h) = (0.3, -0.7, 1e-4);
        let d = f(Hyper::<2>::variable(x0, 0), Hyper::<2>::variable(y0, 1));
        assert!((d.v - f(x0, y0)).abs() < 1e-15);
        let gx = (f(x0 + h, y0) - f(x0 - h, y0)) / (2.0 * h);
        let gy = (f(x0, y0 + h) - f(x0, y0 - h)) / (2.0 * h);
        assert!((d.g[0] - gx).abs() < 1e-7 && (d.g[1] - gy).abs() < 1e-7);
        let hxx = (f(x0 + h, y0) - 2.0 * f(x0, y0) + f(x0 - h, y0)) / (h * h);
        let hxy = (f(x0 + h, y0 + h) - f(x0 + h, y0 - h) - f(x0 - h, y0 + h) + f(x0 - h, y0 - h)) / (4.0 * h * h);
        assert!((d.hessian(0, 0) - hxx).abs() < 1e-5, "{} vs {hxx}", d.h[0][0]);
        assert!((d.hessian(0, 1) - hxy).abs() < 1e-5 && (d.hessian(1, 0) - hxy).abs() < 1e-5);
    }
}
