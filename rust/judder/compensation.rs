//! The clamp-force reference of a braked corner: a BTV compensator while it runs, otherwise the
//! feed-forward Fcl_ff = Tb_r/(2·μ̂·rd) (6.17); the compensator starts from its reset state at the
//! first sample of each run of compensated samples.

use super::{BtvCompensator, Compensator, DiscMeasurement};
use crate::error::{EmbError, Result};

fn check_mu_hat(mu_hat: f64) -> Result<()> {
    if mu_hat.is_finite() && mu_hat > 0.0 {
        Ok(())
    } else {
        Err(EmbError::InvalidParameter { name: "mu_hat", value: mu_hat, allowed: "finite and > 0 [-]".into() })
    }
}

/// The feed-forward force Tb_r/(2·μ̂·rd) (6.17) [N] that holds the brake torque `torque_reference`
/// [N·m], which must lie in (0, 2·μ̂·rd·Fcl_max].
pub fn feed_forward_force(torque_reference: f64, mu_hat: f64, disc_radius: f64, fcl_max: f64) -> Result<f64> {
    check_mu_hat(mu_hat)?;
    let gain = 2.0 * mu_hat * disc_radius;
    check_torque_reference(torque_reference, gain, fcl_max)?;
    Ok(torque_reference / gain)
}

fn check_torque_reference(torque_reference: f64, gain: f64, fcl_max: f64) -> Result<()> {
    let max = gain * fcl_max;
    if torque_reference.is_finite() && torque_reference > 0.0 && torque_reference <= max {
        Ok(())
    } else {
        Err(EmbError::InvalidParameter {
            name: "torque_reference",
            value: torque_reference,
            allowed: format!("finite, > 0 and ≤ 2·mu_hat·rd·Fcl_max = {max:.1} [N·m]"),
        })
    }
}

/// A compensator (or none) with its feed-forward fallback.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Compensation {
    compensator: Option<Compensator>,
    /// 2·μ̂·rd [N·m/N].
    gain: f64,
    fcl_max: f64,
    /// Whether the last sample was compensated.
    active: bool,
}

impl Compensation {
    /// `mu_hat` is the friction estimate of the feed-forward (the compensator has its own),
    /// `disc_radius` rd [m]; the compensator, if any, must sample every `sample_period` [s].
    pub fn new(compensator: Option<Compensator>, mu_hat: f64, disc_radius: f64, fcl_max: f64, sample_period: f64) -> Result<Self> {
        check_mu_hat(mu_hat)?;
        if let Some(c) = &compensator {
            let ts = c.sample_time();
            if (ts - sample_period).abs() > 1e-9 * ts {
                return Err(EmbError::InvalidInput {
                    name: "compensator",
                    reason: format!("its sample time {ts} s differs from the compensator period {sample_period} s"),
                });
            }
        }
        Ok(Self { compensator, gain: 2.0 * mu_hat * disc_radius, fcl_max, active: false })
    }

    /// An error unless 0 < Tb_r ≤ 2·μ̂·rd·Fcl_max [N·m] (a brake torque the feed-forward can hold).
    pub fn check_torque_reference(&self, torque_reference: f64) -> Result<()> {
        check_torque_reference(torque_reference, self.gain, self.fcl_max)
    }

    /// Tb_r/(2·μ̂·rd) (6.17), unclipped [N].
    #[inline]
    pub fn feed_forward_force(&self, torque_reference: f64) -> f64 {
        torque_reference / self.gain
    }

    /// Fcl_r for this sample [N]: the compensator's if `on` and there is one, else the
    /// feed-forward clipped to [0, Fcl_max].
    #[inline]
    pub fn force_reference(&mut self, on: bool, measured_brake_torque: f64, torque_reference: f64, disc: &DiscMeasurement) -> f64 {
        match self.compensator.as_mut() {
            Some(c) if on => {
                if !self.active {
                    c.reset();
                }
                self.active = true;
                c.step(measured_brake_torque, torque_reference, disc)
            }
            _ => {
                self.active = false;
                self.feed_forward_force(torque_reference).clamp(0.0, self.fcl_max) // (6.17)
            }
        }
    }

    /// Whether the last sample was compensated.
    pub fn active(&self) -> bool {
        self.active
    }

    /// Start the compensator from its reset state at the next compensated sample.
    pub fn restart(&mut self) {
        self.active = false;
    }

    pub fn compensator(&self) -> Option<&Compensator> {
        self.compensator.as_ref()
    }

    /// The compensator, to retune it between chunks (e.g. the AFC's active order).
    pub fn compensator_mut(&mut self) -> Option<&mut Compensator> {
        self.compensator.as_mut()
    }

    /// The wheel acceleration α_d the compensator used at its last step, NaN without one [rad/s²].
    pub fn wheel_acceleration(&self) -> f64 {
        self.compensator.as_ref().map_or(f64::NAN, |c| c.wheel_acceleration())
    }
}
