//! Brake-torque-variation compensation (Ch. 6–7): the brake-corner model with its regulator
//! solution, the LPV compensator (Ch. 6), the adaptive feed-forward compensator (Ch. 7) and a
//! judder rig that runs a compensator against the disc/dynamometer on a model of the EMB.

pub mod afc;
pub mod compensation;
pub mod corner;
pub mod disc;
pub mod linear_emb;
pub mod lpv;
pub mod quarter_vehicle;
pub mod rig;

use crate::error::{EmbError, Result};

/// What a compensator may measure of the disc at a sample instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct DiscMeasurement {
    /// Disc (wheel) angle θd [rad] from an encoder (the AFC of Ch. 7 needs it).
    pub angle: f64,
    /// Wheel speed ω_d [rad/s].
    pub speed: f64,
}

/// A BTV compensator: called once per sample, returns the clamp-force reference Fcl_r [N].
pub trait BtvCompensator {
    fn step(&mut self, measured_brake_torque: f64, torque_reference: f64, disc: &DiscMeasurement) -> f64;
    /// Forget all internal state.
    fn reset(&mut self);
    /// Fcl_ff(Tb_r) (6.17): the command with compensation off [N].
    fn feed_forward(&self, torque_reference: f64) -> f64;
    /// The wheel acceleration the compensator used at its last step [rad/s²] (NaN if none).
    fn wheel_acceleration(&self) -> f64 {
        f64::NAN
    }
}

/// An error unless a compensator's sample time is finite, > 0 and ≤ 0.1 s.
pub fn check_sample_time(sample_time: f64) -> Result<()> {
    if !(sample_time.is_finite() && sample_time > 0.0 && sample_time <= 0.1) {
        return Err(EmbError::InvalidParameter { name: "sample_time", value: sample_time, allowed: "finite, > 0 and ≤ 0.1 [s]".into() });
    }
    Ok(())
}

/// A compensator's output limit: Fcl_r clipped to [0, Fcl_max], counting the clipped samples.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ForceLimit {
    fcl_max: f64,
    saturated_steps: u64,
}

impl ForceLimit {
    /// The limit [0, fcl_max] [N]; `fcl_max` finite and > 0.
    pub fn new(fcl_max: f64) -> Result<Self> {
        if !(fcl_max.is_finite() && fcl_max > 0.0) {
            return Err(EmbError::InvalidParameter { name: "fcl_max", value: fcl_max, allowed: "finite and > 0 [N]".into() });
        }
        Ok(Self { fcl_max, saturated_steps: 0 })
    }

    /// `force` [N] clipped to [0, Fcl_max].
    #[inline]
    pub fn apply(&mut self, force: f64) -> f64 {
        if !(0.0..=self.fcl_max).contains(&force) {
            self.saturated_steps += 1;
        }
        force.clamp(0.0, self.fcl_max)
    }

    /// Samples clipped since the last reset.
    pub fn saturated_steps(&self) -> u64 {
        self.saturated_steps
    }

    pub fn reset(&mut self) {
        self.saturated_steps = 0;
    }
}

/// Every compensator the rig runs (enum dispatch).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Compensator {
    Lpv(lpv::LpvCompensator),
    Afc(afc::AfcCompensator),
}

impl BtvCompensator for Compensator {
    #[inline]
    fn step(&mut self, measured_brake_torque: f64, torque_reference: f64, disc: &DiscMeasurement) -> f64 {
        match self {
            Compensator::Lpv(c) => c.step(measured_brake_torque, torque_reference, disc),
            Compensator::Afc(c) => c.step(measured_brake_torque, torque_reference, disc),
        }
    }

    fn reset(&mut self) {
        match self {
            Compensator::Lpv(c) => BtvCompensator::reset(c),
            Compensator::Afc(c) => BtvCompensator::reset(c),
        }
    }

    fn feed_forward(&self, torque_reference: f64) -> f64 {
        match self {
            Compensator::Lpv(c) => BtvCompensator::feed_forward(c, torque_reference),
            Compensator::Afc(c) => BtvCompensator::feed_forward(c, torque_reference),
        }
    }

    fn wheel_acceleration(&self) -> f64 {
        match self {
            Compensator::Lpv(c) => BtvCompensator::wheel_acceleration(c),
            Compensator::Afc(c) => BtvCompensator::wheel_acceleration(c),
        }
    }
}

impl Compensator {
    /// The compensator's sample time [s].
    pub fn sample_time(&self) -> f64 {
        match self {
            Compensator::Lpv(c) => c.sample_time(),
            Compensator::Afc(c) => c.sample_time(),
        }
    }
}
