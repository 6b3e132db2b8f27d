//! Time-optimal feedback (5.18) from the exact switching curve through the set-point.
//!
//! s_e = θ − φe(ω; θr, 0);  Tm = Tm_cv on the velocity limit while s_e·e2 < 0, else
//! −Tm_max·sgn(s_e) (−Tm_max·sgn(e2) on the curve). The curve is re-integrated when the
//! reference angle changes. The law chatters between ±Tm_max at the target (Fig. 5.5): that is
//! the expected behaviour of a sampled bang–bang law and the reason NTOC exists.

use super::switching::ExactSwitchingCurve;
use super::{AngleMemo, ClampForceController, ControlModel, Measurement};
use crate::error::Result;
use crate::control::reference::ForceReference;

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TimeOptimalFeedback {
    pub model: ControlModel,
    curve: ExactSwitchingCurve,
    memo: AngleMemo,
}

impl TimeOptimalFeedback {
    pub fn new(model: ControlModel) -> Result<Self> {
        let p = &model.params;
        let curve = ExactSwitchingCurve::new(p, p.eps, -model.clearance, p.omega_max)?;
        Ok(Self { model, curve, memo: AngleMemo::default() })
    }
}

impl ClampForceController for TimeOptimalFeedback {
    fn step(&mut self, m: &Measurement, r: &ForceReference) -> f64 {
        let (theta, reference) = self.memo.update(&self.model, m, r);
        let target = reference.motor_angle;
        let model = &self.model;
        let p = &model.params;
        if target != self.curve.final_angle {
            self.curve.retarget(p, p.eps, target);
        }
        let omega = m.motor_speed;
        let s_e = theta - self.curve.angle_at(omega);
        let torque = if omega.abs() >= p.omega_max && s_e * omega < 0.0 {
            model.holding_torque(theta, omega) // (5.15)
        } else if s_e == 0.0 {
            -p.tm_max * omega.signum()
        } else {
            -p.tm_max * s_e.signum()
        };
        torque.clamp(-p.tm_max, p.tm_max)
    }

    fn reset(&mut self) {
        self.memo = AngleMemo::default();
    }
}
