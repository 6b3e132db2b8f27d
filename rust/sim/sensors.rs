//! Sensor models of the test rig (Sec. 2.4): a clamp-force load cell with Gaussian noise and
//! quantisation, and a motor-position encoder whose speed is either ideal or, as on the
//! hardware, the difference of two quantised positions over the force-loop period.
//!
//! Noise comes from a seeded ChaCha8 generator: the same seed gives the same run.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::control::Measurement;
use crate::error::{EmbError, Result};

/// How the controller gets the motor speed.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum SpeedSensor {
    /// The true speed (plus `speed_noise_std`).
    Ideal,
    /// (θq(k) − θq(k−1))/ts from an encoder with this many counts per motor revolution.
    Differentiated { counts_per_revolution: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorConfig {
    /// Load-cell noise standard deviation [N].
    pub force_noise_std: f64,
    /// Load-cell quantisation step [N] (0: none).
    pub force_quantum: f64,
    pub speed: SpeedSensor,
    /// Additive speed-noise standard deviation [rad/s].
    pub speed_noise_std: f64,
    pub seed: u64,
}

impl Default for SensorConfig {
    /// Ideal sensors.
    fn default() -> Self {
        Self { force_noise_std: 0.0, force_quantum: 0.0, speed: SpeedSensor::Ideal, speed_noise_std: 0.0, seed: 0 }
    }
}

impl SensorConfig {
    pub fn validate(&self) -> Result<()> {
        let non_negative = |name: &'static str, v: f64, unit: &str| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(EmbError::InvalidParameter { name, value: v, allowed: format!("finite and ≥ 0 [{unit}]") })
            }
        };
        non_negative("sensors.force_noise_std", self.force_noise_std, "N")?;
        non_negative("sensors.force_quantum", self.force_quantum, "N")?;
        non_negative("sensors.speed_noise_std", self.speed_noise_std, "rad/s")?;
        if let SpeedSensor::Differentiated { counts_per_revolution: c } = self.speed {
            // Beyond 2^32 counts the quantum 2π/c no longer resolves motor angles of a few rad.
            if !(c.is_finite() && (1.0..=MAX_COUNTS_PER_REVOLUTION).contains(&c)) {
                return Err(EmbError::InvalidParameter {
                    name: "sensors.counts_per_revolution",
                    value: c,
                    allowed: format!("[1, {MAX_COUNTS_PER_REVOLUTION:e}] counts"),
                });
            }
        }
        Ok(())
    }
}

/// Finest encoder the sensor model accepts: 2^32 counts per revolution.
pub const MAX_COUNTS_PER_REVOLUTION: f64 = 4_294_967_296.0;

/// The sensors with their state (random stream, last encoder reading).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Sensors {
    config: SensorConfig,
    rng: ChaCha8Rng,
    period: f64,
    last_encoder: Option<f64>,
}

/// Zero-mean Gaussian noise of standard deviation `std` from `rng` (no draw when `std` is 0).
#[inline]
pub fn gaussian(rng: &mut ChaCha8Rng, std: f64) -> f64 {
    if std > 0.0 {
        let z: f64 = StandardNormal.sample(rng);
        std * z
    } else {
        0.0
    }
}

#[inline]
fn quantise(value: f64, quantum: f64) -> f64 {
    if quantum > 0.0 {
        (value / quantum).round() * quantum
    } else {
        value
    }
}

impl Sensors {
    /// Sensors sampled every `period` seconds (the force-loop period).
    pub fn new(config: SensorConfig, period: f64) -> Result<Self> {
        config.validate()?;
        Ok(Self { config, rng: ChaCha8Rng::seed_from_u64(config.seed), period, last_encoder: None })
    }

    /// Sample the true (θ, ω, Fcl).
    #[inline]
    pub fn measure(&mut self, motor_angle: f64, motor_speed: f64, clamp_force: f64) -> Measurement {
        let c = self.config;
        let force = quantise(clamp_force + gaussian(&mut self.rng, c.force_noise_std), c.force_quantum);
        let (angle, speed) = match c.speed {
            SpeedSensor::Ideal => (motor_angle, motor_speed),
            SpeedSensor::Differentiated { counts_per_revolution } => {
                let encoder = quantise(motor_angle, std::f64::consts::TAU / counts_per_revolution);
                let speed = self.last_encoder.map_or(motor_speed, |last| (encoder - last) / self.period);
                self.last_encoder = Some(encoder);
                (encoder, speed)
            }
        };
        Measurement { clamp_force: force, motor_angle: angle, motor_speed: speed + gaussian(&mut self.rng, c.speed_noise_std) }
    }

    pub fn reset(&mut self) {
        self.rng = ChaCha8Rng::seed_from_u64(self.config.seed);
        self.last_encoder = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_noise_and_quantised_speed() {
        let config = SensorConfig { force_noise_std: 20.0, force_quantum: 5.0, seed: 7, ..Default::default() };
        let mut a = Sensors::new(config, 1e-3).unwrap();
        let mut b = Sensors::new(config, 1e-3).unwrap();
        for _ in 0..10 {
            let (ma, mb) = (a.measure(1.0, 2.0, 1000.0), b.measure(1.0, 2.0, 1000.0));
            assert_eq!(ma, mb);
            assert_eq!((ma.clamp_force / 5.0).fract(), 0.0);
        }
        let encoder = SensorConfig { speed: SpeedSensor::Differentiated { counts_per_revolution: 4096.0 }, ..Default::default() };
        let mut s = Sensors::new(encoder, 1e-3).unwrap();
        s.measure(0.0, 0.0, 0.0);
        let m = s.measure(0.1, 100.0, 0.0);
        let q = std::f64::consts::TAU / 4096.0;
        assert!((m.motor_speed - 100.0).abs() <= q / 1e-3 + 1e-9);
    }
}
