//! A simple analytic ΔTm law, for tests and benchmarks of the table machinery before (and
//! beside) the NMPC: a rate-limited PD torque law with load feed-forward,
//!
//! ```text
//! Tm* = clip(kF·(Fcl_r − Fcl) + kL·Fcl − kω·ω, ±Tm_max),   ΔTm = clip(Tm* − Tm(k−1), ±ΔTm_max).
//! ```
//!
//! Not a thesis controller; any batched law `Fn(&[[f64; 4]], &mut [f64])` builds a table.

use super::table::INPUTS;
use crate::error::{EmbError, Result};

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ProportionalLaw {
    /// kF [N·m/N].
    pub force_gain: f64,
    /// kL [N·m/N] (e.g. the gear ratio N: the load torque N·Fcl).
    pub load_gain: f64,
    /// kω [N·m·s/rad].
    pub speed_gain: f64,
    /// Largest torque change per step ΔTm_max [N·m].
    pub max_step: f64,
    /// Tm_max [N·m].
    pub torque_limit: f64,
}

impl ProportionalLaw {
    pub fn new(force_gain: f64, load_gain: f64, speed_gain: f64, max_step: f64, torque_limit: f64) -> Result<Self> {
        let values = [("force_gain", force_gain), ("load_gain", load_gain), ("speed_gain", speed_gain)];
        for (name, v) in values {
            if !v.is_finite() {
                return Err(EmbError::InvalidParameter { name, value: v, allowed: "finite".into() });
            }
        }
        for (name, v) in [("max_step", max_step), ("torque_limit", torque_limit)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EmbError::InvalidParameter { name, value: v, allowed: "finite and > 0 [N·m]".into() });
            }
        }
        Ok(Self { force_gain, load_gain, speed_gain, max_step, torque_limit })
    }

    #[inline]
    pub fn delta(&self, q: [f64; INPUTS]) -> f64 {
        let [reference, force, speed, previous] = q;
        let target = (self.force_gain * (reference - force) + self.load_gain * force - self.speed_gain * speed)
            .clamp(-self.torque_limit, self.torque_limit);
        (target - previous).clamp(-self.max_step, self.max_step)
    }

    /// The batched form a table build takes.
    pub fn evaluate(&self, inputs: &[[f64; INPUTS]], out: &mut [f64]) {
        for (q, o) in inputs.iter().zip(out.iter_mut()) {
            *o = self.delta(*q);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturates_the_step_and_the_target() {
        let law = ProportionalLaw::new(1e-3, 0.0, 0.0, 0.5, 3.0).unwrap();
        assert_eq!(law.delta([10e3, 0.0, 0.0, 0.0]), 0.5);
        assert!((law.delta([10e3, 0.0, 0.0, 2.8]) - 0.2).abs() < 1e-12);
        assert!((law.delta([1e3, 1.2e3, 0.0, 0.0]) + 0.2).abs() < 1e-12);
        assert!(ProportionalLaw::new(1.0, 0.0, 0.0, 0.0, 3.0).is_err());
    }
}
