//! Clamp-force reference profiles: value, rate and acceleration at any time.
//!
//! The general NTOC (5.24) needs ω_r and ω̇_r, which follow from the force derivatives through
//! the inverse stiffness; every profile therefore reports its first two time derivatives
//! (zero where a profile has a kink or a jump, as a sampled trajectory generator would).

use crate::error::{check_finite, EmbError, Result};

/// A clamp-force reference sample [N, N/s, N/s²].
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ForceReference {
    pub clamp_force: f64,
    pub rate: f64,
    pub acceleration: f64,
}

/// The reference profiles of the thesis' experiments.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ReferenceProfile {
    /// `initial` before `at`, `target` from then on.
    Step { initial: f64, target: f64, at: f64 },
    /// From `initial`, starting at `at`, change at `slope` [N/s] until `target` is reached.
    Ramp { initial: f64, target: f64, at: f64, slope: f64 },
    /// Symmetric triangle between `low` and `high` with `frequency` [Hz], starting at `low`.
    Triangle { low: f64, high: f64, frequency: f64 },
    /// `mean + amplitude·sin(2π·frequency·t + phase)`.
    Sine { mean: f64, amplitude: f64, frequency: f64, phase: f64 },
    /// Linear interpolation through (`times`, `values`), held constant outside.
    Piecewise { times: Vec<f64>, values: Vec<f64> },
    /// Samples held for `dt` each (zero-order hold), the last one held afterwards.
    Samples { dt: f64, values: Vec<f64> },
}

fn invalid(name: &'static str, reason: String) -> EmbError {
    EmbError::InvalidInput { name, reason }
}

impl ReferenceProfile {
    /// Check finiteness, ordering and that every value lies in [0, fcl_max].
    pub fn validate(&self, fcl_max: f64) -> Result<()> {
        let in_range = |name: &'static str, v: f64| -> Result<()> {
            if (0.0..=fcl_max).contains(&v) {
                Ok(())
            } else {
                Err(EmbError::OutOfRange { name, value: v, allowed: format!("[0, Fcl_max = {fcl_max}] N") })
            }
        };
        let positive = |name: &'static str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(name, format!("{v}; must be finite and > 0")))
            }
        };
        let finite = |name: &'static str, v: f64| check_finite(name, &[v]);
        match self {
            Self::Step { initial, target, at } => {
                finite("reference.at", *at)?;
                in_range("reference.initial", *initial)?;
                in_range("reference.target", *target)
            }
            Self::Ramp { initial, target, at, slope } => {
                finite("reference.at", *at)?;
                positive("reference.slope", *slope)?;
                in_range("reference.initial", *initial)?;
                in_range("reference.target", *target)
            }
            Self::Triangle { low, high, frequency } => {
                positive("reference.frequency", *frequency)?;
                in_range("reference.low", *low)?;
                in_range("reference.high", *high)?;
                if high < low {
                    return Err(invalid("reference.high", format!("{high} N is below low = {low} N")));
                }
                Ok(())
            }
            Self::Sine { mean, amplitude, frequency, phase } => {
                positive("reference.frequency", *frequency)?;
                finite("reference.phase", *phase)?;
                finite("reference.amplitude", *amplitude)?;
                in_range("reference.mean - |amplitude|", mean - amplitude.abs())?;
                in_range("reference.mean + |amplitude|", mean + amplitude.abs())
            }
            Self::Piecewise { times, values } => {
                check_finite("reference.times", times)?;
                if times.is_empty() || times.len() != values.len() {
                    return Err(invalid(
                        "reference.values",
                        format!("{} values for {} times; need equal, non-zero lengths", values.len(), times.len()),
                    ));
                }
                if let Some(i) = times.windows(2).position(|w| w[1] <= w[0]) {
                    return Err(invalid("reference.times", format!("not increasing at element {}", i + 1)));
                }
                values.iter().try_for_each(|&v| in_range("reference.values", v))
            }
            Self::Samples { dt, values } => {
                positive("reference.dt", *dt)?;
                if values.is_empty() {
                    return Err(invalid("reference.values", "is empty".into()));
                }
                values.iter().try_for_each(|&v| in_range("reference.values", v))
            }
        }
    }

    /// The reference and its first two derivatives at time `t`.
    pub fn at(&self, t: f64) -> ForceReference {
        let constant = |v: f64| ForceReference { clamp_force: v, rate: 0.0, acceleration: 0.0 };
        match self {
            Self::Step { initial, target, at } => constant(if t < *at { *initial } else { *target }),
            Self::Ramp { initial, target, at, slope } => {
                let signed = slope.copysign(target - initial);
                let duration = (target - initial).abs() / slope;
                if t < *at {
                    constant(*initial)
                } else if t >= at + duration {
                    constant(*target)
                } else {
                    ForceReference { clamp_force: initial + signed * (t - at), rate: signed, acceleration: 0.0 }
                }
            }
            Self::Triangle { low, high, frequency } => {
                let phase = (t * frequency).rem_euclid(1.0);
                let slope = 2.0 * (high - low) * frequency;
                if phase < 0.5 {
                    ForceReference { clamp_force: low + slope * phase / frequency, rate: slope, acceleration: 0.0 }
                } else {
                    ForceReference {
                        clamp_force: high - slope * (phase - 0.5) / frequency,
                        rate: -slope,
                        acceleration: 0.0,
                    }
                }
            }
            Self::Sine { mean, amplitude, frequency, phase } => {
                let w = 2.0 * std::f64::consts::PI * frequency;
                let (s, c) = (w * t + phase).sin_cos();
                ForceReference {
                    clamp_force: mean + amplitude * s,
                    rate: amplitude * w * c,
                    acceleration: -amplitude * w * w * s,
                }
            }
            Self::Piecewise { times, values } => {
                let last = times.len() - 1;
                if t <= times[0] {
                    return constant(values[0]);
                }
                if t >= times[last] {
                    return constant(values[last]);
                }
                let i = times.partition_point(|&x| x <= t) - 1;
                let rate = (values[i + 1] - values[i]) / (times[i + 1] - times[i]);
                ForceReference { clamp_force: values[i] + rate * (t - times[i]), rate, acceleration: 0.0 }
            }
            Self::Samples { dt, values } => {
                let k = ((t / dt).floor().max(0.0) as usize).min(values.len() - 1);
                constant(values[k])
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_and_their_derivatives() {
        let ramp = ReferenceProfile::Ramp { initial: 1000.0, target: 0.0, at: 0.1, slope: 1e4 };
        assert_eq!(ramp.at(0.05).clamp_force, 1000.0);
        assert!((ramp.at(0.15).clamp_force - 500.0).abs() < 1e-9);
        assert_eq!(ramp.at(0.15).rate, -1e4);
        assert_eq!(ramp.at(0.3).clamp_force, 0.0);
        let tri = ReferenceProfile::Triangle { low: 0.0, high: 20e3, frequency: 1.0 };
        assert!((tri.at(0.25).clamp_force - 10e3).abs() < 1e-6);
        assert!((tri.at(0.75).clamp_force - 10e3).abs() < 1e-6);
        assert!((tri.at(1.5).clamp_force - 20e3).abs() < 1e-6);
        let sine = ReferenceProfile::Sine { mean: 1000.0, amplitude: 500.0, frequency: 1.0, phase: 0.0 };
        let h = 1e-5;
        let numeric = (sine.at(0.3 + h).clamp_force - sine.at(0.3 - h).clamp_force) / (2.0 * h);
        assert!((numeric - sine.at(0.3).rate).abs() < 1e-3);
        let pw = ReferenceProfile::Piecewise { times: vec![0.0, 1.0, 2.0], values: vec![0.0, 10.0, 10.0] };
        assert_eq!(pw.at(0.5).clamp_force, 5.0);
        assert_eq!(pw.at(5.0).clamp_force, 10.0);
        let samples = ReferenceProfile::Samples { dt: 0.1, values: vec![1.0, 2.0] };
        assert_eq!(samples.at(0.15).clamp_force, 2.0);
        assert_eq!(samples.at(9.0).clamp_force, 2.0);
    }

    #[test]
    fn invalid_profiles_name_the_field() {
        let msg = |p: ReferenceProfile| p.validate(30e3).unwrap_err().to_string();
        assert!(msg(ReferenceProfile::Step { initial: 0.0, target: 31e3, at: 0.0 }).contains("reference.target"));
        assert!(msg(ReferenceProfile::Sine { mean: 500.0, amplitude: 600.0, frequency: 1.0, phase: 0.0 })
            .contains("mean - |amplitude|"));
        assert!(msg(ReferenceProfile::Piecewise { times: vec![0.0, 0.0], values: vec![1.0, 1.0] })
            .contains("not increasing"));
        assert!(msg(ReferenceProfile::Ramp { initial: 0.0, target: 1.0, at: 0.0, slope: -1.0 }).contains("slope"));
    }
}
