//! The stiffness curve itself: the enum of the thesis' cubic (3.8), a polynomial and a
//! press-measured table, with force, slope and curvature on any scalar, the checks on a
//! parameter set and the one force→angle inverse.

use num_traits::NumOps;

use super::polynomial::Polynomial;
use super::table::Table;
use crate::error::{EmbError, Result};
use crate::plant::scalar::Scalar;

/// The clamp-force curve Fcl(θ), 0 in the air gap θ ≤ 0 (θ = 0 at contact). `C` is the type of
/// its coefficients: f64, or a dual number when they are being identified.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Stiffness<C: Copy = f64> {
    /// Fcl = k1·θ³ + k2·θ² (3.8) [N/rad³, N/rad²]: the thesis' model and the default.
    Cubic { k1: C, k2: C },
    /// Fcl = Σ c_i·θ^i, i = 1..d.
    Polynomial(Polynomial<C>),
    /// The monotone cubic interpolant of a measured force–angle curve.
    Table(Table<C>),
}

impl<C: Scalar> Stiffness<C> {
    /// Fcl(θ) [N].
    #[inline(always)]
    pub fn clamp_force<S: Scalar + NumOps<C>>(&self, theta: S) -> S {
        match self {
            Self::Cubic { k1, k2 } => {
                if theta.re() <= 0.0 {
                    S::from(0.0)
                } else {
                    theta * theta * (theta * *k1 + *k2) // (3.8)
                }
            }
            other => other.evaluate_curve(theta).0,
        }
    }

    /// dFcl/dθ [N/rad].
    #[inline(always)]
    pub fn slope<S: Scalar + NumOps<C>>(&self, theta: S) -> S {
        match self {
            Self::Cubic { k1, k2 } => {
                if theta.re() <= 0.0 {
                    S::from(0.0)
                } else {
                    theta * (theta * (*k1 * 3.0) + *k2 * 2.0)
                }
            }
            other => other.evaluate_curve(theta).1,
        }
    }

    /// d²Fcl/dθ² [N/rad²] (one-sided at the table's points, 0 in the air gap).
    #[inline(always)]
    pub fn curvature<S: Scalar + NumOps<C>>(&self, theta: S) -> S {
        match self {
            Self::Cubic { k1, k2 } => {
                if theta.re() <= 0.0 {
                    S::from(0.0)
                } else {
                    theta * (*k1 * 6.0) + *k2 * 2.0
                }
            }
            other => other.evaluate_curve(theta).2,
        }
    }

    /// (F, F', F'') of a polynomial or a table, out of line so that the cubic's expressions stay
    /// small enough to inline into the plants' right-hand sides (the default model's speed).
    #[inline(never)]
    fn evaluate_curve<S: Scalar + NumOps<C>>(&self, theta: S) -> (S, S, S) {
        match self {
            Self::Cubic { .. } => unreachable!("the cubic is evaluated inline"),
            Self::Polynomial(poly) => poly.evaluate(theta),
            Self::Table(table) => table.evaluate(theta),
        }
    }

    /// The same curve with the real parts of the coefficients.
    pub fn real(&self) -> Stiffness<f64> {
        match self {
            Self::Cubic { k1, k2 } => Stiffness::Cubic { k1: k1.re(), k2: k2.re() },
            Self::Polynomial(poly) => Stiffness::Polynomial(poly.real()),
            Self::Table(table) => Stiffness::Table(table.real()),
        }
    }

    /// Which kind of curve this is, for messages and metadata.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Cubic { .. } => "cubic",
            Self::Polynomial(_) => "polynomial",
            Self::Table(_) => "table",
        }
    }
}

impl Stiffness<f64> {
    /// The coefficients (k1, k2) of the thesis' cubic, None for other curves.
    pub fn cubic_coefficients(&self) -> Option<(f64, f64)> {
        match *self {
            Self::Cubic { k1, k2 } => Some((k1, k2)),
            _ => None,
        }
    }

    /// The angle where the curve stops rising (its peak), ∞ if it rises for ever.
    pub fn peak_angle(&self) -> f64 {
        match self {
            Self::Cubic { k1, k2 } => {
                if *k1 < 0.0 {
                    -2.0 * k2 / (3.0 * k1)
                } else {
                    f64::INFINITY
                }
            }
            Self::Polynomial(poly) => poly.peak_angle(),
            Self::Table(table) => {
                if table.end_slope() > 0.0 {
                    f64::INFINITY
                } else {
                    *table.angles().last().expect("a table has ≥ 2 points")
                }
            }
        }
    }

    /// The force at [`Self::peak_angle`] (∞ for a curve that rises for ever).
    pub fn peak_force(&self) -> f64 {
        let peak = self.peak_angle();
        if peak.is_finite() {
            self.clamp_force(peak)
        } else {
            f64::INFINITY
        }
    }

    /// The largest slope on the rising branch [0, peak], None if it is unbounded.
    pub fn max_slope(&self) -> Option<f64> {
        match self {
            Self::Cubic { k1, k2 } => (*k1 < 0.0).then(|| -k2 * k2 / (3.0 * k1)),
            Self::Polynomial(poly) => {
                let peak = poly.peak_angle();
                peak.is_finite().then(|| poly.max_slope(peak))
            }
            Self::Table(table) => Some(table.max_slope()),
        }
    }

    /// Check that the curve rises from contact and keeps increasing up to `force_limit`; the
    /// error names the offending coefficient or point.
    pub fn validate(&self, force_limit: f64) -> Result<()> {
        match *self {
            Self::Cubic { k1, k2 } => validate_cubic(k1, k2, force_limit),
            Self::Polynomial(poly) => {
                let peak = poly.peak_angle();
                if peak == 0.0 {
                    let first = poly.coefficients().iter().position(|c| *c != 0.0).unwrap_or(0);
                    return Err(EmbError::InvalidParameter {
                        name: "stiffness.coefficients",
                        value: poly.coefficients()[first],
                        allowed: format!("> 0 for the lowest non-zero coefficient c_{} so that Fcl rises from θ = 0", first + 1),
                    });
                }
                let peak_force = self.peak_force();
                if peak_force <= force_limit {
                    return Err(EmbError::InvalidParameter {
                        name: "stiffness.coefficients",
                        value: poly.coefficients()[poly.coefficients().len() - 1],
                        allowed: format!(
                            "coefficients for which Fcl(θ) keeps increasing up to Fcl_max = {force_limit} N \
                             (this polynomial peaks at {peak_force:.1} N, θ = {peak:.3} rad)"
                        ),
                    });
                }
                Ok(())
            }
            Self::Table(table) => {
                let last = table.len() - 1;
                let (end_angle, end_force) = (table.angles()[last], table.forces()[last]);
                if end_force < force_limit && table.end_slope() <= 0.0 {
                    return Err(EmbError::InvalidParameter {
                        name: "stiffness.clamp_force",
                        value: end_force,
                        allowed: format!(
                            "a curve reaching Fcl_max = {force_limit} N: its last point ({end_angle} rad, {end_force} N) \
                             ends with slope 0, so the line beyond it never gets there (point {last})"
                        ),
                    });
                }
                Ok(())
            }
        }
    }

    /// The angle θ ≥ 0 with Fcl(θ) = `force`, for any force on the rising branch [0, peak force]:
    /// the curve's one inverse. Safeguarded Newton inside a bracket that shrinks every step, so
    /// it converges for every force in range; exact to a few ulps.
    pub fn inverse(&self, force: f64) -> Result<f64> {
        if !(force.is_finite() && force >= 0.0) {
            return Err(EmbError::OutOfRange { name: "clamp_force", value: force, allowed: "finite and ≥ 0 [N]".into() });
        }
        if force == 0.0 {
            return Ok(0.0);
        }
        let peak = self.peak_angle();
        let (lo, hi, start) = match self {
            Self::Table(table) => {
                let (lo, hi) = table.angle_bracket(force);
                (lo, hi.min(peak), 0.5 * (lo + hi.min(peak)))
            }
            _ => {
                let mut lo = 0.0_f64;
                // A curve with a peak is bracketed by it: doubling past it would walk onto the
                // falling branch and never bracket the force.
                let mut hi = if peak.is_finite() { peak } else { 1.0 };
                while self.clamp_force(hi) < force {
                    if peak.is_finite() || !hi.is_finite() {
                        return Err(EmbError::OutOfRange {
                            name: "clamp_force",
                            value: force,
                            allowed: format!("at most the stiffness curve's peak {:.1} N", self.peak_force()),
                        });
                    }
                    lo = hi;
                    hi *= 2.0;
                }
                let start = match *self {
                    // Quadratic-term guess, good at small forces where the slope at 0 vanishes.
                    Self::Cubic { k2, .. } => (force / k2.max(f64::MIN_POSITIVE)).sqrt(),
                    _ => 0.5 * (lo + hi),
                };
                (lo, hi, start.clamp(lo, hi))
            }
        };
        if self.clamp_force(hi) < force {
            return Err(EmbError::OutOfRange {
                name: "clamp_force",
                value: force,
                allowed: format!("at most the stiffness curve's peak {:.1} N", self.peak_force()),
            });
        }
        Ok(self.solve_bracketed(force, lo, hi, start, 200))
    }

    /// The angle θ in [lo, hi] with Fcl(θ) = `force`, for a bracket with Fcl(lo) ≤ force ≤ Fcl(hi)
    /// on a rising branch: Newton from `start`, safeguarded by bisection, at most `iterations` steps.
    fn solve_bracketed(&self, force: f64, mut lo: f64, mut hi: f64, start: f64, iterations: usize) -> f64 {
        let mut theta = start;
        for _ in 0..iterations {
            let residual = self.clamp_force(theta) - force;
            if residual == 0.0 {
                return theta;
            }
            if residual > 0.0 {
                hi = theta;
            } else {
                lo = theta;
            }
            let slope = self.slope(theta);
            let newton = theta - residual / slope;
            let next = if slope > 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
            if (next - theta).abs() <= 4.0 * f64::EPSILON * theta.max(1e-300) {
                return next;
            }
            theta = next;
        }
        theta
    }

    /// [`Self::inverse`] warm-started at `guess` (e.g. the previous sample's angle): plain
    /// Newton, which converges in two or three iterations from a nearby guess, with the
    /// bracketed inverse as the fallback when the guess is poor.
    #[inline]
    pub fn inverse_near(&self, force: f64, guess: f64) -> Result<f64> {
        match self.newton_near(force, guess) {
            Some(theta) => Ok(theta),
            None => self.inverse(force),
        }
    }

    /// Newton from `guess` for a positive force; None when it does not settle within six steps.
    #[inline]
    pub(super) fn newton_near(&self, force: f64, guess: f64) -> Option<f64> {
        if !(force > 0.0 && guess > 0.0) {
            return None;
        }
        let mut theta = guess;
        for _ in 0..6 {
            let slope = self.slope(theta);
            if slope <= 0.0 {
                return None;
            }
            let next = theta - (self.clamp_force(theta) - force) / slope;
            if (next - theta).abs() <= 1e-6 * theta {
                // Quadratic convergence: the remaining error is far below round-off.
                let slope = self.slope(next);
                return Some(next - (self.clamp_force(next) - force) / slope);
            }
            if next <= 0.0 {
                return None;
            }
            theta = next;
        }
        None
    }
}

/// Fcl = k1·θ³ + k2·θ² must be strictly increasing on [0, Fcl_max] (3.8): its slope
/// θ·(3·k1·θ + 2·k2) is positive just above 0 only if k2 > 0 (or k2 = 0, k1 > 0), and for
/// k1 < 0 the force must reach Fcl_max before its peak at θ* = −2·k2/(3·k1).
fn validate_cubic(k1: f64, k2: f64, force_limit: f64) -> Result<()> {
    for (name, value) in [("k1", k1), ("k2", k2)] {
        if !value.is_finite() {
            return Err(EmbError::InvalidParameter { name, value, allowed: "a finite number".into() });
        }
    }
    if k2 < 0.0 || (k2 == 0.0 && k1 <= 0.0) {
        return Err(EmbError::InvalidParameter {
            name: "k2",
            value: k2,
            allowed: "> 0 (or k2 = 0 with k1 > 0) so that the stiffness curve rises from θ = 0".into(),
        });
    }
    if k1 < 0.0 {
        let theta_peak = -2.0 * k2 / (3.0 * k1);
        let peak_force = k1 * theta_peak.powi(3) + k2 * theta_peak.powi(2);
        if peak_force <= force_limit {
            return Err(EmbError::InvalidParameter {
                name: "k1",
                value: k1,
                allowed: format!(
                    "a value for which Fcl(θ) keeps increasing up to Fcl_max = {force_limit} N \
                     (this k1 makes the curve peak at {peak_force:.1} N, θ = {theta_peak:.2} rad)"
                ),
            });
        }
    }
    Ok(())
}
