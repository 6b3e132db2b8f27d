//! Switching curves (Sec. 5.1.3, 5.2.1): the exact time-optimal curve through a set-point, by
//! integrating the control-oriented model backwards with Tm = ∓Tm_max, and the polynomial
//! approximation φa(e2) of Fig. 5.10 used by NTOC.
//!
//! Backwards in time the speed on each branch is monotone, so the curve is integrated with the
//! speed as the independent variable: dθ/dω = J·ω / (Tm − N·Fcl(θ) − T̄f(θ, ω)) (from (5.1)),
//! RK4 on a uniform speed grid. The tabulated θ(ω) is then a plain array lookup.

use nalgebra::SVector;

use crate::error::{EmbError, Result};
use crate::params::EmbParams;
use crate::plant::friction::smooth_friction_with;
use crate::plant::integrate::{Explicit, Rhs, Rk4};
use crate::plant::stiffness::load_torque;

/// Grid points per branch of a tabulated exact curve.
pub const CURVE_POINTS: usize = 257;
const RK4_SUBSTEPS: usize = 4;

/// θ = φe(ω; θf, 0): the exact switching curve through (θf, 0), both branches.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExactSwitchingCurve {
    pub final_angle: f64,
    speed_step: f64,
    /// θ at ω = k·step ≥ 0, approached with Tm = −Tm_max (braking while moving forward).
    #[serde(with = "serde_big_array::BigArray")]
    upper: [f64; CURVE_POINTS],
    /// θ at ω = −k·step ≤ 0, approached with Tm = +Tm_max.
    #[serde(with = "serde_big_array::BigArray")]
    lower: [f64; CURVE_POINTS],
}

/// dθ/dω along the curve with the torque held, the speed ω as the independent variable.
struct CurveSlope<'a> {
    p: &'a EmbParams,
    eps: f64,
    torque: f64,
}

impl Rhs<1> for CurveSlope<'_> {
    #[inline]
    fn rhs(&self, omega: f64, theta: &SVector<f64, 1>) -> SVector<f64, 1> {
        let (p, theta) = (self.p, theta[0]);
        SVector::<f64, 1>::new(p.j * omega / (self.torque - load_torque(p, theta) - smooth_friction_with(p, self.eps, theta, omega)))
    }
}

/// Fill `out[k]` = θ at ω = sign·k·step, integrating dθ/dω from (θf, 0) with Tm = −sign·Tm_max.
fn integrate_branch(p: &EmbParams, eps: f64, final_angle: f64, step: f64, sign: f64, out: &mut [f64]) {
    let slope = CurveSlope { p, eps, torque: -sign * p.tm_max };
    let h = sign * step / RK4_SUBSTEPS as f64;
    let (mut theta, mut omega) = (SVector::<f64, 1>::new(final_angle), 0.0);
    out[0] = final_angle;
    for value in out.iter_mut().skip(1) {
        for _ in 0..RK4_SUBSTEPS {
            theta = Rk4.advance(&slope, omega, &theta, h);
            omega += h;
        }
        *value = theta[0];
    }
}

impl ExactSwitchingCurve {
    /// Tabulate the curve through (`final_angle`, 0) for |ω| ≤ `speed_extent`, with smooth
    /// friction of slope `eps`; the torque limit must exceed the load torque on the range.
    pub fn new(p: &EmbParams, eps: f64, final_angle: f64, speed_extent: f64) -> Result<Self> {
        if !(speed_extent.is_finite() && speed_extent > 0.0) {
            return Err(EmbError::InvalidParameter {
                name: "speed_extent",
                value: speed_extent,
                allowed: "finite and > 0 [rad/s]".into(),
            });
        }
        let step = speed_extent / (CURVE_POINTS - 1) as f64;
        let mut curve = Self { final_angle, speed_step: step, upper: [0.0; CURVE_POINTS], lower: [0.0; CURVE_POINTS] };
        integrate_branch(p, eps, final_angle, step, 1.0, &mut curve.upper);
        integrate_branch(p, eps, final_angle, step, -1.0, &mut curve.lower);
        if curve.upper.iter().chain(curve.lower.iter()).any(|v| !v.is_finite()) {
            return Err(EmbError::InvalidParameter {
                name: "final_angle",
                value: final_angle,
                allowed: "an angle where Tm_max exceeds the load torque".into(),
            });
        }
        Ok(curve)
    }

    /// Rebuild in place for a new set-point (allocation-free).
    pub fn retarget(&mut self, p: &EmbParams, eps: f64, final_angle: f64) {
        self.final_angle = final_angle;
        integrate_branch(p, eps, final_angle, self.speed_step, 1.0, &mut self.upper);
        integrate_branch(p, eps, final_angle, self.speed_step, -1.0, &mut self.lower);
    }

    /// φe(ω): linear interpolation in the table, linear extrapolation beyond it.
    #[inline]
    pub fn angle_at(&self, motor_speed: f64) -> f64 {
        let branch = if motor_speed >= 0.0 { &self.upper } else { &self.lower };
        let x = motor_speed.abs() / self.speed_step;
        let i = (x.floor() as usize).min(CURVE_POINTS - 2);
        let w = x - i as f64;
        branch[i] + w * (branch[i + 1] - branch[i])
    }

    /// The tabulated points (ω, θ), lower branch first, ω increasing.
    pub fn points(&self) -> (Vec<f64>, Vec<f64>) {
        let n = CURVE_POINTS;
        let speed = |k: usize, s: f64| s * k as f64 * self.speed_step;
        let mut omega: Vec<f64> = (1..n).rev().map(|k| speed(k, -1.0)).collect();
        let mut theta: Vec<f64> = (1..n).rev().map(|k| self.lower[k]).collect();
        omega.extend((0..n).map(|k| speed(k, 1.0)));
        theta.extend(self.upper.iter());
        (omega, theta)
    }
}

/// φa(e2) = Σ_{k=1..5} c_k·e2^k: the fitted curve of Fig. 5.10 (no constant term: SC-1).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SwitchingPolynomial {
    pub coefficients: [f64; 5],
}

impl SwitchingPolynomial {
    /// Least-squares fit of θ(ω) − θf to (ω, θ) samples, on ω scaled to [−1, 1].
    pub fn fit(omega: &[f64], theta: &[f64], final_angle: f64) -> Result<Self> {
        use nalgebra::{SMatrix, SVector};
        if omega.len() != theta.len() || omega.len() < 5 {
            return Err(EmbError::InvalidInput {
                name: "omega",
                reason: format!("{} speeds for {} angles; need equal lengths ≥ 5", omega.len(), theta.len()),
            });
        }
        crate::error::check_finite("omega", omega)?;
        crate::error::check_finite("theta", theta)?;
        let scale = omega.iter().fold(0.0_f64, |m, w| m.max(w.abs()));
        let mut normal = SMatrix::<f64, 5, 5>::zeros();
        let mut rhs = SVector::<f64, 5>::zeros();
        for (&w, &t) in omega.iter().zip(theta) {
            let x = w / scale;
            let row = SVector::<f64, 5>::from_fn(|k, _| x.powi(k as i32 + 1));
            normal += row * row.transpose();
            rhs += row * (t - final_angle);
        }
        let scaled = normal.lu().solve(&rhs).ok_or_else(|| EmbError::InvalidInput {
            name: "omega",
            reason: "the samples do not determine a 5th-order fit".into(),
        })?;
        let mut coefficients = [0.0; 5];
        for (k, c) in coefficients.iter_mut().enumerate() {
            *c = scaled[k] / scale.powi(k as i32 + 1);
        }
        Ok(Self { coefficients })
    }

    /// The thesis' curve: the exact curve for x_f = (0, 0) fitted over |e2| ≤ `speed_extent`.
    pub fn for_model(p: &EmbParams, eps: f64, speed_extent: f64) -> Result<Self> {
        let exact = ExactSwitchingCurve::new(p, eps, 0.0, speed_extent)?;
        let (omega, theta) = exact.points();
        Self::fit(&omega, &theta, 0.0)
    }

    /// φa(e2) (Horner).
    #[inline]
    pub fn value(&self, e2: f64) -> f64 {
        let c = &self.coefficients;
        e2 * (c[0] + e2 * (c[1] + e2 * (c[2] + e2 * (c[3] + e2 * c[4]))))
    }

    /// ξ(e2) = dφa/de2.
    #[inline]
    pub fn slope(&self, e2: f64) -> f64 {
        let c = &self.coefficients;
        c[0] + e2 * (2.0 * c[1] + e2 * (3.0 * c[2] + e2 * (4.0 * c[3] + e2 * 5.0 * c[4])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frictionless_air_gap_curve_is_the_parabola() {
        // Tm = ∓Tm_max with no load or friction: θ = θf − ω·|ω|·J/(2·Tm_max).
        let p = EmbParams { tc: 0.0, ts0: 0.0, tv: 0.0, mu_s: 0.0, ..EmbParams::optimised() };
        let curve = ExactSwitchingCurve::new(&p, 1000.0, -100.0, 300.0).unwrap();
        for omega in [-250.0, -40.0, 0.0, 3.0, 120.0, 299.0] {
            let exact = -100.0 - omega * f64::abs(omega) * p.j / (2.0 * p.tm_max);
            assert!((curve.angle_at(omega) - exact).abs() < 1e-6 * (1.0 + exact.abs()), "{omega}");
        }
    }

    #[test]
    fn fitted_curve_has_the_thesis_slope_at_zero() {
        // docs/modelling/readings.md#switching-curve-slope-at-the-origin: fitting over |e2| ≤ 700 rad/s gives ξ(0) ≈ −0.0067.
        let p = EmbParams::optimised();
        let poly = SwitchingPolynomial::for_model(&p, p.eps, 700.0).unwrap();
        assert!((poly.slope(0.0) + 0.0067).abs() < 0.0007, "{}", poly.slope(0.0));
        assert_eq!(poly.value(0.0), 0.0);
        for e2 in [-600.0, -100.0, -5.0, 5.0, 100.0, 600.0] {
            assert!(e2 * poly.value(e2) < 0.0, "SC-2 at {e2}");
            assert!(poly.slope(e2) < 0.0, "SC-3 at {e2}");
        }
    }
}
