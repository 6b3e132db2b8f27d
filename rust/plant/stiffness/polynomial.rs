//! A polynomial stiffness Fcl = Σ_{i=1..d} c_i·θ^i for θ ≥ 0 (the thesis' cubic is c = [0, k2, k1]).

use num_traits::NumOps;

use crate::error::{EmbError, Result};
use crate::plant::scalar::Scalar;

/// The highest degree supported.
pub const MAX_POLYNOMIAL_DEGREE: usize = 8;

/// Coefficients c_1..c_d (no constant term: the force is 0 at contact).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Polynomial<C: Copy = f64> {
    degree: usize,
    coefficients: [C; MAX_POLYNOMIAL_DEGREE],
}

impl<C: Scalar> Polynomial<C> {
    /// `coefficients[i]` multiplies θ^(i+1); 1..=8 finite values, the last one non-zero.
    pub fn new(coefficients: &[C]) -> Result<Self> {
        let degree = coefficients.len();
        if !(1..=MAX_POLYNOMIAL_DEGREE).contains(&degree) {
            return Err(EmbError::InvalidParameter {
                name: "stiffness.coefficients",
                value: degree as f64,
                allowed: format!("1..={MAX_POLYNOMIAL_DEGREE} values (c_1..c_d of θ^1..θ^d)"),
            });
        }
        if let Some(i) = coefficients.iter().position(|c| !c.re().is_finite()) {
            return Err(EmbError::InvalidParameter {
                name: "stiffness.coefficients",
                value: coefficients[i].re(),
                allowed: format!("a finite number (coefficient c_{} of θ^{})", i + 1, i + 1),
            });
        }
        if coefficients[degree - 1].re() == 0.0 {
            return Err(EmbError::InvalidParameter {
                name: "stiffness.coefficients",
                value: 0.0,
                allowed: format!("a non-zero leading coefficient c_{degree} (drop trailing zeros)"),
            });
        }
        let mut stored = [C::from(0.0); MAX_POLYNOMIAL_DEGREE];
        stored[..degree].copy_from_slice(coefficients);
        Ok(Self { degree, coefficients: stored })
    }

    /// The same polynomial with the real parts of the coefficients.
    pub fn real(&self) -> Polynomial<f64> {
        Polynomial { degree: self.degree, coefficients: self.coefficients.map(|c| c.re()) }
    }

    pub fn coefficients(&self) -> &[C] {
        &self.coefficients[..self.degree]
    }

    /// (F, dF/dθ, d²F/dθ²) at θ by Horner; all 0 in the air gap θ ≤ 0.
    #[inline]
    pub fn evaluate<S: Scalar + NumOps<C>>(&self, theta: S) -> (S, S, S) {
        let zero = S::from(0.0);
        if theta.re() <= 0.0 {
            return (zero, zero, zero);
        }
        let c = &self.coefficients;
        let d = self.degree;
        let (mut p, mut dp, mut ddp) = (zero + c[d - 1], zero + c[d - 1] * d as f64, zero);
        if d >= 2 {
            ddp = zero + c[d - 1] * (d * (d - 1)) as f64;
        }
        for i in (0..d - 1).rev() {
            // P(θ) = θ·(c_1 + θ·(c_2 + …)), P'(θ) = Σ i·c_i·θ^(i−1), P''(θ) = Σ i·(i−1)·c_i·θ^(i−2).
            let k = i + 1;
            p = p * theta + c[i];
            dp = dp * theta + c[i] * k as f64;
            if k >= 2 {
                ddp = ddp * theta + c[i] * (k * (k - 1)) as f64;
            }
        }
        (p * theta, dp, ddp)
    }
}

impl Polynomial<f64> {
    /// The first angle θ > 0 where the slope vanishes (the curve's peak), or ∞ if it keeps rising.
    /// Found by scanning the slope on a geometric grid and bisecting the first sign change.
    pub fn peak_angle(&self) -> f64 {
        let slope = |t: f64| self.evaluate(t).1;
        let mut previous = 1e-9;
        if slope(previous) <= 0.0 {
            return 0.0;
        }
        let mut theta = previous;
        while theta < 1e9 {
            theta *= 1.05;
            if slope(theta) <= 0.0 {
                let (mut lo, mut hi) = (previous, theta);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    if slope(mid) > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                return lo;
            }
            previous = theta;
        }
        if self.coefficients[self.degree - 1] > 0.0 {
            f64::INFINITY
        } else {
            theta
        }
    }

    /// The largest slope on [0, `up_to`] (sampled finely and refined by golden section around
    /// the best sample: the slope is a polynomial, smooth).
    pub fn max_slope(&self, up_to: f64) -> f64 {
        let slope = |t: f64| self.evaluate(t).1;
        let n = 2000;
        let (mut best, mut at) = (slope(up_to), n);
        for k in 1..n {
            let s = slope(up_to * k as f64 / n as f64);
            if s > best {
                best = s;
                at = k;
            }
        }
        let (mut lo, mut hi) = (up_to * (at as f64 - 1.0) / n as f64, (up_to * (at as f64 + 1.0) / n as f64).min(up_to));
        for _ in 0..100 {
            let (a, b) = (lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo));
            if slope(a) > slope(b) {
                hi = b;
            } else {
                lo = a;
            }
        }
        best.max(slope(0.5 * (lo + hi)))
    }
}
