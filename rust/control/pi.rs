//! The industry baseline: cascaded clamp-force → speed → current control (Fig. 2.1, Line et al.
//! 2008). The current loop is the plant's; this is the outer part:
//!
//! ω_cmd = sat_{±ω_max}(k_F·(F_r − F));   Tm_ref = sat_{±Tm_max}(k_p·(ω_cmd − ω) + k_i·∫(ω_cmd − ω) dt)
//!
//! with clamping anti-wind-up (the integrator is frozen while the output is saturated in the
//! direction of the error), so the loop uses the full torque without winding up. The force gain
//! is tuned by the rule in `embcore.control.tuning.tune_baseline_pi` (docs/modelling/readings.md#baseline-pi-tuning-rule).

use super::{ClampForceController, Measurement};
use crate::error::{EmbError, Result};
use crate::control::reference::ForceReference;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PiGains {
    /// Force-loop proportional gain k_F [rad/s per N].
    pub force_gain: f64,
    /// Speed-loop proportional gain k_p [N·m·s/rad].
    pub speed_kp: f64,
    /// Speed-loop integral gain k_i [N·m/rad].
    pub speed_ki: f64,
    /// Speed-command limit [rad/s] (the amplifier limit, 300 rad/s).
    pub speed_limit: f64,
    /// Torque-command limit [N·m].
    pub torque_limit: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CascadedPi {
    pub gains: PiGains,
    /// Force-loop sample time [s].
    pub period: f64,
    integral: f64,
}

impl CascadedPi {
    pub fn new(gains: PiGains, period: f64) -> Result<Self> {
        let checks = [
            ("gains.force_gain", gains.force_gain, "rad/s/N"),
            ("gains.speed_kp", gains.speed_kp, "N·m·s/rad"),
            ("gains.speed_ki", gains.speed_ki, "N·m/rad"),
            ("gains.speed_limit", gains.speed_limit, "rad/s"),
            ("gains.torque_limit", gains.torque_limit, "N·m"),
            ("period", period, "s"),
        ];
        for (name, value, unit) in checks {
            if !(value.is_finite() && value > 0.0) {
                return Err(EmbError::InvalidParameter { name, value, allowed: format!("finite and > 0 [{unit}]") });
            }
        }
        Ok(Self { gains, period, integral: 0.0 })
    }
}

impl ClampForceController for CascadedPi {
    fn step(&mut self, m: &Measurement, r: &ForceReference) -> f64 {
        let g = &self.gains;
        let speed_command = (g.force_gain * (r.clamp_force - m.clamp_force)).clamp(-g.speed_limit, g.speed_limit);
        let error = speed_command - m.motor_speed;
        let candidate = self.integral + error * self.period;
        let unsaturated = g.speed_kp * error + g.speed_ki * candidate;
        let torque = unsaturated.clamp(-g.torque_limit, g.torque_limit);
        // Clamping anti-wind-up: integrate only if not saturated, or if it unwinds.
        if torque == unsaturated || unsaturated.signum() != error.signum() {
            self.integral = candidate;
        }
        torque
    }

    fn reset(&mut self) {
        self.integral = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> PiGains {
        PiGains { force_gain: 0.065, speed_kp: 0.09, speed_ki: 6.5, speed_limit: 300.0, torque_limit: 3.0 }
    }

    #[test]
    fn saturated_loop_does_not_wind_up() {
        let mut pi = CascadedPi::new(gains(), 1e-3).unwrap();
        let m = Measurement { clamp_force: 0.0, motor_angle: 0.0, motor_speed: 0.0 };
        let r = ForceReference { clamp_force: 20e3, ..Default::default() };
        for _ in 0..1000 {
            assert_eq!(pi.step(&m, &r), 3.0);
        }
        // Once the error reverses the command leaves saturation at once.
        let m = Measurement { clamp_force: 20e3, motor_angle: 0.0, motor_speed: 300.0 };
        assert!(pi.step(&m, &r) < 0.0);
    }

    #[test]
    fn rejects_bad_gains() {
        let err = CascadedPi::new(PiGains { speed_ki: f64::NAN, ..gains() }, 1e-3).unwrap_err();
        assert!(err.to_string().contains("gains.speed_ki"));
    }
}
