//! Brake-torque-variation compensation (Ch. 6–7): the brake-corner model with its regulator
//! solution, the LPV compensator (Ch. 6), the adaptive feed-forward compensator (Ch. 7) and a
//! judder rig that runs a compensator against the disc/dynamometer on a model of the EMB.

pub mod afc;
pub mod corner;
pub mod harness;
pub mod lpv;
pub mod vehicle;

/// What a compensator may measure of the disc at a sample instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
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

/// Every compensator the rig runs (enum dispatch).
#[derive(Debug, Clone, PartialEq)]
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
