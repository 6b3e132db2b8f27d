//! A stiffness curve measured on a press: the monotone piecewise-cubic (PCHIP, Fritsch–Butland)
//! interpolant through (θ_i, F_i), the one `scipy.interpolate.PchipInterpolator` builds, linear
//! beyond the last point with the end slope, 0 below the first point (contact, θ = 0).

use num_traits::NumOps;

use crate::error::{EmbError, Result};
use crate::plant::scalar::Scalar;

/// The most points a table holds (fixed storage keeps the parameters `Copy` and allocation-free).
pub const MAX_TABLE_POINTS: usize = 64;

/// The interpolant in the local power basis of each interval,
/// F(θ) = F_i + s·(d_i + s·(c2_i + s·c3_i)), s = θ − θ_i, with coefficients of type `C`
/// (f64, or a dual number when the forces are identified).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(bound(serialize = "C: serde::Serialize", deserialize = "C: serde::Deserialize<'de>"))]
pub struct Table<C: Copy = f64> {
    len: usize,
    #[serde(with = "serde_big_array::BigArray")]
    angle: [f64; MAX_TABLE_POINTS],
    #[serde(with = "serde_big_array::BigArray")]
    force: [C; MAX_TABLE_POINTS],
    #[serde(with = "serde_big_array::BigArray")]
    slope: [C; MAX_TABLE_POINTS],
    #[serde(with = "serde_big_array::BigArray")]
    c2: [C; MAX_TABLE_POINTS],
    #[serde(with = "serde_big_array::BigArray")]
    c3: [C; MAX_TABLE_POINTS],
}

fn bad_point(name: &'static str, index: usize, value: f64, allowed: String) -> EmbError {
    EmbError::InvalidParameter { name, value, allowed: format!("{allowed} (point {index})") }
}

impl<C: Scalar> Table<C> {
    /// Through the points (θ_i, F_i): 2..=64 of them, θ_0 = 0 and F_0 = 0 (contact), both
    /// strictly increasing and finite; the error names the offending point.
    pub fn new(angle: &[f64], force: &[C]) -> Result<Self> {
        let n = angle.len();
        Self::check_points(angle, force)?;
        for i in 1..n {
            if force[i].re() <= force[i - 1].re() {
                let allowed = format!("> {} N, the previous force (the curve must increase)", force[i - 1].re());
                return Err(bad_point("stiffness.clamp_force", i, force[i].re(), allowed));
            }
        }
        Ok(Self::build(angle, force))
    }

    /// As [`Table::new`] but the forces need not increase: scipy's PCHIP of any data (flat where
    /// the secants change sign). An estimator's trial point can be such a curve.
    pub fn through(angle: &[f64], force: &[C]) -> Result<Self> {
        Self::check_points(angle, force)?;
        Ok(Self::build(angle, force))
    }

    fn check_points(angle: &[f64], force: &[C]) -> Result<()> {
        let n = angle.len();
        if force.len() != n {
            return Err(EmbError::InvalidParameter {
                name: "stiffness.clamp_force",
                value: force.len() as f64,
                allowed: format!("{n} points, one force per motor_angle"),
            });
        }
        if !(2..=MAX_TABLE_POINTS).contains(&n) {
            return Err(EmbError::InvalidParameter {
                name: "stiffness.motor_angle",
                value: n as f64,
                allowed: format!("2..={MAX_TABLE_POINTS} points (resample a longer press curve)"),
            });
        }
        for i in 0..n {
            let (a, f) = (angle[i], force[i].re());
            if !a.is_finite() {
                return Err(bad_point("stiffness.motor_angle", i, a, "a finite angle [rad]".into()));
            }
            if !f.is_finite() {
                return Err(bad_point("stiffness.clamp_force", i, f, "a finite force [N]".into()));
            }
        }
        if angle[0] != 0.0 {
            return Err(bad_point("stiffness.motor_angle", 0, angle[0], "0: the first point is contact, θ = 0 (shift the curve)".into()));
        }
        if force[0].re() != 0.0 {
            return Err(bad_point("stiffness.clamp_force", 0, force[0].re(), "0: the first point is contact".into()));
        }
        for i in 1..n {
            if angle[i] <= angle[i - 1] {
                let allowed = format!("> {} rad, the previous angle (angles strictly increasing)", angle[i - 1]);
                return Err(bad_point("stiffness.motor_angle", i, angle[i], allowed));
            }
        }
        Ok(())
    }

    fn build(angle: &[f64], force: &[C]) -> Self {
        let n = angle.len();
        let zero = C::from(0.0);
        let mut table = Self {
            len: n,
            angle: [0.0; MAX_TABLE_POINTS],
            force: [zero; MAX_TABLE_POINTS],
            slope: [zero; MAX_TABLE_POINTS],
            c2: [zero; MAX_TABLE_POINTS],
            c3: [zero; MAX_TABLE_POINTS],
        };
        table.angle[..n].copy_from_slice(angle);
        table.force[..n].copy_from_slice(force);
        let h = |i: usize| angle[i + 1] - angle[i];
        let secant = |i: usize| (force[i + 1] - force[i]) / h(i);
        if n == 2 {
            table.slope[0] = secant(0);
            table.slope[1] = secant(0);
        } else {
            // Interior: the weighted harmonic mean of the neighbouring secants; 0 where they
            // differ in sign or one is 0 (a local extremum of the data).
            for k in 1..n - 1 {
                let (m0, m1) = (secant(k - 1), secant(k));
                if m0.re().signum() != m1.re().signum() || m0.re() == 0.0 || m1.re() == 0.0 {
                    continue;
                }
                let (w1, w2) = (2.0 * h(k) + h(k - 1), h(k) + 2.0 * h(k - 1));
                table.slope[k] = C::from(w1 + w2) / (m0.recip() * w1 + m1.recip() * w2);
            }
            table.slope[0] = edge_slope(h(0), h(1), secant(0), secant(1));
            table.slope[n - 1] = edge_slope(h(n - 2), h(n - 3), secant(n - 2), secant(n - 3));
        }
        for i in 0..n - 1 {
            let (d0, d1, s) = (table.slope[i], table.slope[i + 1], secant(i));
            table.c2[i] = (s * 3.0 - d0 * 2.0 - d1) / h(i);
            table.c3[i] = (d0 + d1 - s * 2.0) / (h(i) * h(i));
        }
        table
    }

    /// The same interpolant with the real parts of the coefficients.
    pub fn real(&self) -> Table<f64> {
        let re = |a: &[C; MAX_TABLE_POINTS]| a.map(|c| c.re());
        Table { len: self.len, angle: self.angle, force: re(&self.force), slope: re(&self.slope), c2: re(&self.c2), c3: re(&self.c3) }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn angles(&self) -> &[f64] {
        &self.angle[..self.len]
    }

    pub fn forces(&self) -> &[C] {
        &self.force[..self.len]
    }

    /// The slope beyond the last point.
    pub fn end_slope(&self) -> C {
        self.slope[self.len - 1]
    }

    /// The interval i with θ_i ≤ θ < θ_{i+1}, or len − 1 beyond the last point (θ > 0).
    #[inline]
    fn interval(&self, theta: f64) -> usize {
        let last = self.len - 1;
        if theta >= self.angle[last] {
            return last;
        }
        self.angle[1..last].partition_point(|&a| a <= theta)
    }

    /// (F, dF/dθ, d²F/dθ²) at θ; all 0 at and below contact.
    #[inline]
    pub fn evaluate<S: Scalar + NumOps<C>>(&self, theta: S) -> (S, S, S) {
        let t = theta.re();
        let zero = S::from(0.0);
        if t <= 0.0 {
            return (zero, zero, zero);
        }
        let i = self.interval(t);
        let s = theta - self.angle[i];
        if i == self.len - 1 {
            let slope = zero + self.slope[i];
            return (s * self.slope[i] + self.force[i], slope, zero);
        }
        let (d, c2, c3) = (self.slope[i], self.c2[i], self.c3[i]);
        let force = s * (s * (s * c3 + c2) + d) + self.force[i];
        let slope = s * (s * c3 * 3.0 + c2 * 2.0) + d;
        let curvature = s * c3 * 6.0 + c2 * 2.0;
        (force, slope, curvature)
    }
}

impl Table<f64> {
    /// The largest slope over θ ≥ 0: per interval the quadratic F' peaks at an end or at its
    /// vertex; beyond the last point it is the end slope.
    pub fn max_slope(&self) -> f64 {
        let mut best = self.slope[self.len - 1];
        for i in 0..self.len - 1 {
            best = best.max(self.slope[i]);
            let (c2, c3) = (self.c2[i], self.c3[i]);
            if c3 < 0.0 {
                let s = -c2 / (3.0 * c3);
                if s > 0.0 && s < self.angle[i + 1] - self.angle[i] {
                    best = best.max(self.slope[i] + s * (2.0 * c2 + 3.0 * c3 * s));
                }
            }
        }
        best
    }

    /// The interval bracketing `force` (F_i ≤ force ≤ F_{i+1}, or len − 1 beyond the last point).
    pub fn interval_of_force(&self, force: f64) -> usize {
        let last = self.len - 1;
        if force >= self.force[last] {
            return last;
        }
        self.force[1..last].partition_point(|&f| f <= force)
    }

    /// The angle bracket [θ_i, θ_{i+1}] of `force` (beyond the last point: up to where the end
    /// line reaches it).
    pub fn angle_bracket(&self, force: f64) -> (f64, f64) {
        let i = self.interval_of_force(force);
        if i == self.len - 1 {
            let beyond = (force - self.force[i]) / self.slope[i];
            return (self.angle[i], self.angle[i] + beyond * (1.0 + 1e-12) + f64::MIN_POSITIVE);
        }
        (self.angle[i], self.angle[i + 1])
    }
}

/// scipy's `PchipInterpolator._edge_case`: the three-point estimate, set to 0 when its sign
/// differs from the end secant's and limited to 3× the secant where the secants change sign.
fn edge_slope<C: Scalar>(h0: f64, h1: f64, m0: C, m1: C) -> C {
    let d = (m0 * (2.0 * h0 + h1) - m1 * h0) / (h0 + h1);
    if d.re().signum() != m0.re().signum() || d.re() == 0.0 {
        C::from(0.0)
    } else if m0.re().signum() != m1.re().signum() && d.re().abs() > 3.0 * m0.re().abs() {
        m0 * 3.0
    } else {
        d
    }
}
