//! Calliper stiffness: clamp force as a function of motor angle (3.7)–(3.8), one definition for
//! every consumer. [`Stiffness`] is the thesis' cubic, a polynomial or a press-measured table;
//! each gives the force, slope and curvature on any [`Scalar`] and the one force→angle inverse
//! used to turn force references and measurements into motor angles (Sec. 5.1.1).

pub mod curve;
mod polynomial;
mod table;

pub use curve::Stiffness;
pub use polynomial::{Polynomial, MAX_POLYNOMIAL_DEGREE};
pub use table::{Table, MAX_TABLE_POINTS};

use crate::error::{EmbError, Result};
use crate::params::EmbParams;

/// Fcl(θ) of the parameters' curve [N]; 0 in the air gap.
#[inline]
pub fn clamp_force(p: &EmbParams, motor_angle: f64) -> f64 {
    p.stiffness.clamp_force(motor_angle)
}

/// dFcl/dθ of the parameters' curve [N/rad]; 0 in the air gap.
#[inline]
pub fn clamp_force_slope(p: &EmbParams, motor_angle: f64) -> f64 {
    p.stiffness.slope(motor_angle)
}

/// Load torque Tl = N·Fcl(θ) (3.7) [N·m].
#[inline]
pub fn load_torque(p: &EmbParams, motor_angle: f64) -> f64 {
    p.n * clamp_force(p, motor_angle)
}

/// Motor angle θ ≥ 0 at which the clamp force equals `force` ∈ [0, Fcl_max]. Forces above
/// Fcl_max by round-off only (1e-12 relative) are taken as Fcl_max, so that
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
    p.stiffness.inverse(force)
}

/// [`motor_angle`] warm-started at `guess`.
#[inline]
pub fn motor_angle_near(p: &EmbParams, force: f64, guess: f64) -> Result<f64> {
    if force <= p.fcl_max {
        if let Some(theta) = p.stiffness.newton_near(force, guess) {
            return Ok(theta);
        }
    }
    motor_angle(p, force)
}

#[cfg(test)]
mod tests;
