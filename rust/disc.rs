//! Brake torque with a Fourier brake-torque variation (3.27)–(3.29).

use crate::error::{check_finite, EmbError, Result};

/// A BTV as a Fourier series in disc angle: Tbtv(θd) = Σ_k a_k·cos(k·θd + φ_k) (3.29).
#[derive(Debug, Clone, PartialEq)]
pub struct FourierBtv {
    amplitudes: Vec<f64>,
    phases: Vec<f64>,
}

impl FourierBtv {
    /// `amplitudes[k−1]` [N·m] and `phases[k−1]` [rad] of harmonic k.
    pub fn new(amplitudes: &[f64], phases: &[f64]) -> Result<Self> {
        check_finite("amplitudes", amplitudes)?;
        check_finite("phases", phases)?;
        if amplitudes.len() != phases.len() {
            return Err(EmbError::InvalidInput {
                name: "phases",
                reason: format!(
                    "has {} elements but amplitudes has {}; give one phase per harmonic",
                    phases.len(),
                    amplitudes.len()
                ),
            });
        }
        Ok(Self { amplitudes: amplitudes.to_vec(), phases: phases.to_vec() })
    }

    /// Tbtv(θd) (3.29) [N·m].
    pub fn torque_variation(&self, disc_angle: f64) -> f64 {
        self.amplitudes
            .iter()
            .zip(&self.phases)
            .enumerate()
            .map(|(k, (a, phi))| a * ((k + 1) as f64 * disc_angle + phi).cos())
            .sum()
    }

    /// Tb = 2·mu·rd·Fcl + Tbtv(θd) (3.27) [N·m].
    pub fn brake_torque(&self, clamp_force: f64, disc_angle: f64, mu: f64, disc_radius: f64) -> f64 {
        2.0 * mu * disc_radius * clamp_force + self.torque_variation(disc_angle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_torque_matches_the_measured_case() {
        // Sec. 3.4: Fcl = 732.28 N, rd = 0.127 m, mu = 0.607 → mean 112.85 N·m.
        let btv = FourierBtv::new(&[15.0, 5.0, 2.0], &[0.4, -1.1, 2.0]).unwrap();
        let n = 3600;
        let mean: f64 = (0..n)
            .map(|i| btv.brake_torque(732.28, i as f64 * std::f64::consts::TAU / n as f64, 0.607, 0.127))
            .sum::<f64>()
            / n as f64;
        // mu = 0.607 is rounded to 3 digits: ±0.0005 is ±0.09 N·m here.
        assert!((mean - 112.85).abs() < 0.1, "{mean}");
    }

    #[test]
    fn mismatched_lengths_are_an_error() {
        assert!(FourierBtv::new(&[1.0, 2.0], &[0.0]).is_err());
    }
}
