//! Calliper stiffness (3.7)–(3.8): clamp force as a function of motor angle, its slope,
//! and the inverse used to turn force references/measurements into motor angles (Sec. 5.1.1).

use crate::error::{EmbError, Result};
use crate::params::EmbParams;

/// Clamp force Fcl(θ) = k1·θ³ + k2·θ² for θ ≥ 0, 0 in the air gap (3.8) [N].
#[inline]
pub fn clamp_force(p: &EmbParams, motor_angle: f64) -> f64 {
    if motor_angle <= 0.0 {
        0.0
    } else {
        motor_angle * motor_angle * (p.k1 * motor_angle + p.k2)
    }
}

/// dFcl/dθ = 3·k1·θ² + 2·k2·θ for θ ≥ 0, 0 in the air gap [N/rad].
#[inline]
pub fn clamp_force_slope(p: &EmbParams, motor_angle: f64) -> f64 {
    if motor_angle <= 0.0 {
        0.0
    } else {
        motor_angle * (3.0 * p.k1 * motor_angle + 2.0 * p.k2)
    }
}

/// Load torque Tl = N·Fcl(θ) (3.7) [N·m].
#[inline]
pub fn load_torque(p: &EmbParams, motor_angle: f64) -> f64 {
    p.n * clamp_force(p, motor_angle)
}

/// Motor angle θ ≥ 0 at which the clamp force equals `force` ∈ [0, Fcl_max].
///
/// Safeguarded Newton on the validated (strictly increasing) cubic: the iterate stays in a
/// shrinking bracket, so it converges for every force in range; the result is exact to a few ulps.
/// Forces above Fcl_max by round-off only (1e-12 relative) are taken as Fcl_max, so that
/// `motor_angle(clamp_force(θ))` works up to the limit.
pub fn motor_angle(p: &EmbParams, force: f64) -> Result<f64> {
    let force = if force > p.fcl_max && force <= p.fcl_max * (1.0 + 1e-12) { p.fcl_max } else { force };
    if !(0.0..=p.fcl_max).contains(&force) {
        return Err(EmbError::OutOfRange {
            name: "clamp_force",
            value: force,
            allowed: format!("[0, Fcl_max = {}] N", p.fcl_max),
        });
    }
    if force == 0.0 {
        return Ok(0.0);
    }
    let mut lo = 0.0_f64;
    let mut hi = if p.k1 < 0.0 {
        // The validated curve rises to at least Fcl_max before its peak θ* = −2·k2/(3·k1):
        // doubling past θ* would walk onto the falling branch and never bracket the force.
        -2.0 * p.k2 / (3.0 * p.k1)
    } else {
        1.0
    };
    while clamp_force(p, hi) < force {
        if p.k1 < 0.0 || !hi.is_finite() {
            return Err(EmbError::InvalidParameter {
                name: "k1",
                value: p.k1,
                allowed: format!("a stiffness curve reaching Fcl_max = {} N", p.fcl_max),
            });
        }
        lo = hi;
        hi *= 2.0;
    }
    // Quadratic-term guess, good at small forces where the slope at 0 vanishes.
    let start = (force / p.k2.max(f64::MIN_POSITIVE)).sqrt().clamp(lo, hi);
    Ok(solve_bracketed(p, force, lo, hi, start, 100))
}

/// The angle θ in [lo, hi] with Fcl(θ) = `force`, for a bracket with Fcl(lo) ≤ force ≤ Fcl(hi)
/// on a rising branch: Newton from `start`, safeguarded by bisection, at most `iterations` steps.
pub fn solve_bracketed(p: &EmbParams, force: f64, mut lo: f64, mut hi: f64, start: f64, iterations: usize) -> f64 {
    let mut theta = start;
    for _ in 0..iterations {
        let residual = clamp_force(p, theta) - force;
        if residual == 0.0 {
            return theta;
        }
        if residual > 0.0 {
            hi = theta;
        } else {
            lo = theta;
        }
        let slope = clamp_force_slope(p, theta);
        let newton = theta - residual / slope;
        let next = if slope > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - theta).abs() <= 4.0 * f64::EPSILON * theta.max(1e-300) {
            return next;
        }
        theta = next;
    }
    theta
}

/// [`motor_angle`] warm-started at `guess` (e.g. the previous sample's angle): plain Newton,
/// which converges in two or three iterations from a nearby guess, with the bracketed solve as
/// the fallback when the guess is poor.
#[inline]
pub fn motor_angle_near(p: &EmbParams, force: f64, guess: f64) -> Result<f64> {
    if force > 0.0 && force <= p.fcl_max && guess > 0.0 {
        let mut theta = guess;
        for _ in 0..6 {
            let slope = clamp_force_slope(p, theta);
            if slope <= 0.0 {
                break;
            }
            let next = theta - (clamp_force(p, theta) - force) / slope;
            if (next - theta).abs() <= 1e-6 * theta {
                // Quadratic convergence: the remaining error is far below round-off.
                let slope = clamp_force_slope(p, next);
                return Ok(next - (clamp_force(p, next) - force) / slope);
            }
            if next <= 0.0 {
                break;
            }
            theta = next;
        }
    }
    motor_angle(p, force)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn published_check_point() {
        // SPEC §1.2 / §6: Fcl(5.12 rad) = 822.5 N with Table 4.3.
        let f = clamp_force(&EmbParams::optimised(), 5.12);
        assert!((f - 822.5).abs() < 0.5, "{f}");
    }

    #[test]
    fn out_of_range_force_is_an_error() {
        let p = EmbParams::optimised();
        assert!(motor_angle(&p, -1.0).is_err());
        assert!(motor_angle(&p, 30_001.0).is_err());
        assert!(motor_angle(&p, f64::NAN).is_err());
    }

    #[test]
    fn softening_curve_up_to_its_limit() {
        // k1 < 0 with the peak just above Fcl_max: the bracket must stay on the rising branch.
        let base = EmbParams::optimised();
        let theta_peak = 40.0_f64;
        let k1 = -base.k2 / (1.5 * theta_peak);
        let p = EmbParams { k1, fcl_max: 0.999 * (k1 * theta_peak.powi(3) + base.k2 * theta_peak.powi(2)), ..base };
        p.validate().unwrap();
        let theta = motor_angle(&p, p.fcl_max).unwrap();
        assert!(theta < theta_peak && (clamp_force(&p, theta) - p.fcl_max).abs() < 1e-6 * p.fcl_max);
    }

    proptest! {
        #[test]
        fn warm_start_agrees_with_the_bracketed_inverse(force in 1.0..30_000.0_f64, guess in 0.01..40.0_f64) {
            let p = EmbParams::optimised();
            let a = motor_angle_near(&p, force, guess).unwrap();
            let b = motor_angle(&p, force).unwrap();
            prop_assert!((a - b).abs() <= 1e-12 * b, "{force} {guess}: {a} vs {b}");
        }

        #[test]
        fn inverse_round_trips(force in 0.0..30_000.0_f64) {
            let p = EmbParams::optimised();
            let theta = motor_angle(&p, force).unwrap();
            let back = clamp_force(&p, theta);
            prop_assert!((back - force).abs() <= 1e-9 * force.max(1.0), "{force} -> {theta} -> {back}");
        }
    }
}
