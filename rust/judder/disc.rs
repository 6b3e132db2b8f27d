//! The brake disc on its dynamometer (Sec. 3.4, Ch. 6–7): brake torque with a Fourier brake
//! torque variation (3.27)–(3.29) whose amplitude may scale with the clamp force, and the disc
//! angle/speed/acceleration from a wheel-speed profile.
//!
//! **BTV scaling with clamp force** ([`BtvScaling`]). The thesis' model (3.27) adds a fixed
//! Tbtv(θd) to 2·μ·rd·Fcl, which is what its Ch. 6–7 designs and simulations use
//! ([`BtvScaling::Fixed`]). Physically the BTV comes from the disc thickness variation (DTV):
//! a thickness change δ(θd) squeezes the calliper by δ, so the clamp force changes by
//! k_c(F)·δ, with k_c the calliper stiffness at the present force, and the torque by
//! 2·μ·rd·k_c(F)·δ. With Table 4.3 at the measured 732 N, k_c = Fcl'(θ)/N = 1.1e7 N/m, and the
//! measured ≈ 18 µm peak-to-peak DTV (±9 µm) gives ±15.7 N·m: the measured ≈ 15 N·m first harmonic
//! (Sec. 3.4). So [`BtvScaling::Stiffness`] scales each harmonic by
//! Fcl'(θ(F)) / Fcl'(θ(F_ref)), with F_ref the force at which the profile's amplitudes hold (≈ √F
//! for the quadratic calliper; zero without contact). [`BtvScaling::Proportional`] (F/F_ref) is the
//! alternative reading, a friction-coefficient variation μ(θd) along the track.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::{check_finite, EmbError, Result};
use crate::params::EmbParams;
use crate::plant::stiffness::{clamp_force_slope, motor_angle_near};
use crate::sim::sensors::gaussian;

/// A BTV as a Fourier series in disc angle: Tbtv(θd) = a_0 + Σ_k a_k·cos(k·θd + φ_k) (3.29).
///
/// `offset` a_0 is 0 for a BTV in the thesis' sense (zero-mean); a plotted profile such as
/// Fig. 6.2 may carry one, which acts as a constant torque offset.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FourierBtv {
    offset: f64,
    amplitudes: Vec<f64>,
    phases: Vec<f64>,
}

impl FourierBtv {
    /// `amplitudes[k−1]` [N·m] and `phases[k−1]` [rad] of harmonic k, zero mean.
    pub fn new(amplitudes: &[f64], phases: &[f64]) -> Result<Self> {
        Self::with_offset(0.0, amplitudes, phases)
    }

    /// As [`Self::new`] with a constant `offset` a_0 [N·m].
    pub fn with_offset(offset: f64, amplitudes: &[f64], phases: &[f64]) -> Result<Self> {
        check_finite("offset", &[offset])?;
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
        Ok(Self { offset, amplitudes: amplitudes.to_vec(), phases: phases.to_vec() })
    }

    pub fn offset(&self) -> f64 {
        self.offset
    }

    pub fn amplitudes(&self) -> &[f64] {
        &self.amplitudes
    }

    pub fn phases(&self) -> &[f64] {
        &self.phases
    }

    /// Tbtv(θd) (3.29) [N·m].
    pub fn torque_variation(&self, disc_angle: f64) -> f64 {
        self.offset
            + self
                .amplitudes
                .iter()
                .zip(&self.phases)
                .enumerate()
                .map(|(k, (a, phi))| a * ((k + 1) as f64 * disc_angle + phi).cos())
                .sum::<f64>()
    }

    /// Tb = 2·mu·rd·Fcl + Tbtv(θd) (3.27) [N·m].
    #[inline]
    pub fn brake_torque(&self, clamp_force: f64, disc_angle: f64, mu: f64, disc_radius: f64) -> f64 {
        2.0 * mu * disc_radius * clamp_force + self.torque_variation(disc_angle)
    }
}

/// How the BTV amplitude depends on the clamp force (module docs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum BtvScaling {
    /// Independent of the force (3.27), as the thesis' simulations.
    Fixed,
    /// × Fcl'(θ(F))/Fcl'(θ(F_ref)): DTV through the calliper stiffness [F_ref in N].
    Stiffness { reference_force: f64 },
    /// × F/F_ref: a friction-coefficient variation along the track [F_ref in N].
    Proportional { reference_force: f64 },
}

impl BtvScaling {
    pub fn validate(&self, p: &EmbParams) -> Result<()> {
        match *self {
            BtvScaling::Fixed => Ok(()),
            BtvScaling::Stiffness { reference_force: f } | BtvScaling::Proportional { reference_force: f } => {
                if f.is_finite() && f > 0.0 && f <= p.fcl_max {
                    Ok(())
                } else {
                    Err(EmbError::InvalidParameter {
                        name: "reference_force",
                        value: f,
                        allowed: format!("finite, > 0 and ≤ Fcl_max = {} [N]", p.fcl_max),
                    })
                }
            }
        }
    }
}

/// The scaling with its Newton warm start (θ(F) of the last call).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct ScaleState {
    scaling: BtvScaling,
    reference_slope: f64,
    last_angle: f64,
}

impl ScaleState {
    fn new(p: &EmbParams, scaling: BtvScaling) -> Result<Self> {
        scaling.validate(p)?;
        let (reference_slope, last_angle) = match scaling {
            BtvScaling::Stiffness { reference_force } => {
                let theta = motor_angle_near(p, reference_force, 0.0)?;
                (clamp_force_slope(p, theta), theta)
            }
            _ => (1.0, 0.0),
        };
        Ok(Self { scaling, reference_slope, last_angle })
    }

    #[inline]
    fn factor(&mut self, p: &EmbParams, clamp_force: f64) -> f64 {
        match self.scaling {
            BtvScaling::Fixed => 1.0,
            BtvScaling::Proportional { reference_force } => clamp_force.max(0.0) / reference_force,
            BtvScaling::Stiffness { .. } => {
                let force = clamp_force.clamp(0.0, p.fcl_max);
                if force <= 0.0 {
                    return 0.0;
                }
                let theta = motor_angle_near(p, force, self.last_angle).unwrap_or(self.last_angle);
                self.last_angle = theta;
                clamp_force_slope(p, theta) / self.reference_slope
            }
        }
    }
}

/// Wheel (disc) speed over time. Speeds are ≥ 0 (the dynamometer does not reverse).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum WheelSpeedProfile {
    /// ω_d = speed [rad/s].
    Constant { speed: f64 },
    /// ω_d = max(initial_speed + acceleration·t, 0) [rad/s, rad/s²]: a deceleration stops the disc.
    Ramp { initial_speed: f64, acceleration: f64 },
    /// Samples every `dt` [s], linearly interpolated, held after the last one; the angle is their
    /// exact integral (trapezoids), precomputed in `angles`.
    Samples { dt: f64, speeds: Vec<f64>, angles: Vec<f64> },
}

/// The disc's kinematic state at an instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct DiscState {
    /// θd [rad] (not wrapped).
    pub angle: f64,
    /// ω_d [rad/s].
    pub speed: f64,
    /// α_d = ω̇_d [rad/s²].
    pub acceleration: f64,
}

impl WheelSpeedProfile {
    /// Sampled speeds (validated: finite, ≥ 0, at least one, dt > 0).
    pub fn samples(dt: f64, speeds: &[f64]) -> Result<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(EmbError::InvalidParameter { name: "dt", value: dt, allowed: "finite and > 0 [s]".into() });
        }
        if speeds.is_empty() {
            return Err(EmbError::InvalidInput { name: "speeds", reason: "is empty; give at least one sample".into() });
        }
        check_finite("speeds", speeds)?;
        if let Some(i) = speeds.iter().position(|&s| s < 0.0) {
            return Err(EmbError::InvalidInput {
                name: "speeds",
                reason: format!("element {i} is {} rad/s; wheel speeds must be ≥ 0", speeds[i]),
            });
        }
        let mut angles = Vec::with_capacity(speeds.len());
        let mut angle = 0.0;
        angles.push(0.0);
        for w in speeds.windows(2) {
            angle += 0.5 * dt * (w[0] + w[1]);
            angles.push(angle);
        }
        Ok(WheelSpeedProfile::Samples { dt, speeds: speeds.to_vec(), angles })
    }

    pub fn validate(&self) -> Result<()> {
        let non_negative = |name: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(EmbError::InvalidParameter { name, value: v, allowed: "finite and ≥ 0 [rad/s]".into() })
            }
        };
        match self {
            WheelSpeedProfile::Constant { speed } => non_negative("wheel_speed", *speed),
            WheelSpeedProfile::Ramp { initial_speed, acceleration } => {
                non_negative("initial_speed", *initial_speed)?;
                check_finite("acceleration", &[*acceleration])
            }
            WheelSpeedProfile::Samples { dt, speeds, .. } => Self::samples(*dt, speeds).map(|_| ()),
        }
    }

    /// (θd − θd(0), ω_d, α_d) at time `t` ≥ 0.
    #[inline]
    pub fn at(&self, t: f64) -> DiscState {
        match self {
            WheelSpeedProfile::Constant { speed } => DiscState { angle: speed * t, speed: *speed, acceleration: 0.0 },
            WheelSpeedProfile::Ramp { initial_speed: w0, acceleration: a } => {
                // Stops at ω = 0 for a deceleration.
                let stop = if *a < 0.0 { -w0 / a } else { f64::INFINITY };
                if t < stop {
                    DiscState { angle: w0 * t + 0.5 * a * t * t, speed: w0 + a * t, acceleration: *a }
                } else {
                    DiscState { angle: w0 * stop + 0.5 * a * stop * stop, speed: 0.0, acceleration: 0.0 }
                }
            }
            WheelSpeedProfile::Samples { dt, speeds, angles } => {
                let last = speeds.len() - 1;
                let x = (t / dt).max(0.0);
                let i = x.floor() as usize;
                if i >= last {
                    let extra = t - last as f64 * dt;
                    return DiscState { angle: angles[last] + speeds[last] * extra, speed: speeds[last], acceleration: 0.0 };
                }
                let s = (x - i as f64) * dt;
                let a = (speeds[i + 1] - speeds[i]) / dt;
                DiscState { angle: angles[i] + speeds[i] * s + 0.5 * a * s * s, speed: speeds[i] + a * s, acceleration: a }
            }
        }
    }
}

/// The dynamometer: disc kinematics, the brake torque the disc produces and its torque sensor.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Dynamometer {
    params: EmbParams,
    btv: FourierBtv,
    scale: ScaleState,
    /// True pad–disc friction coefficient μ [-].
    pub mu: f64,
    /// Effective disc radius rd [m].
    pub disc_radius: f64,
    /// θd at t = 0 [rad].
    pub initial_angle: f64,
    wheel: WheelSpeedProfile,
    /// Torque-sensor noise std [N·m] and wheel-speed-sensor noise std [rad/s].
    torque_noise_std: f64,
    speed_noise_std: f64,
    seed: u64,
    rng: ChaCha8Rng,
}

/// What the dynamometer's sensors report at a sample instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct DynamometerSample {
    /// True disc state.
    pub disc: DiscState,
    /// True brake torque Tb and its variation part (including any scaling) [N·m].
    pub brake_torque: f64,
    pub torque_variation: f64,
    /// Torque-sensor reading [N·m] and wheel-speed-sensor reading [rad/s].
    pub measured_brake_torque: f64,
    pub measured_wheel_speed: f64,
}

impl Dynamometer {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        params: EmbParams,
        btv: FourierBtv,
        scaling: BtvScaling,
        mu: f64,
        disc_radius: f64,
        initial_angle: f64,
        wheel: WheelSpeedProfile,
        torque_noise_std: f64,
        speed_noise_std: f64,
        seed: u64,
    ) -> Result<Self> {
        params.validate()?;
        let positive = |name: &'static str, v: f64, unit: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(EmbError::InvalidParameter { name, value: v, allowed: format!("finite and > 0 [{unit}]") })
            }
        };
        positive("mu", mu, "-")?;
        positive("disc_radius", disc_radius, "m")?;
        check_finite("initial_angle", &[initial_angle])?;
        for (name, v, unit) in [("torque_noise_std", torque_noise_std, "N·m"), ("wheel_speed_noise_std", speed_noise_std, "rad/s")] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(EmbError::InvalidParameter { name, value: v, allowed: format!("finite and ≥ 0 [{unit}]") });
            }
        }
        wheel.validate()?;
        let scale = ScaleState::new(&params, scaling)?;
        Ok(Self {
            params,
            btv,
            scale,
            mu,
            disc_radius,
            initial_angle,
            wheel,
            torque_noise_std,
            speed_noise_std,
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }

    pub fn btv(&self) -> &FourierBtv {
        &self.btv
    }

    pub fn wheel(&self) -> &WheelSpeedProfile {
        &self.wheel
    }

    /// True disc state at time `t`.
    #[inline]
    pub fn disc(&self, t: f64) -> DiscState {
        let mut s = self.wheel.at(t);
        s.angle += self.initial_angle;
        s
    }

    /// Tbtv at this disc angle and clamp force (scaling applied) [N·m].
    #[inline]
    pub fn torque_variation(&mut self, disc_angle: f64, clamp_force: f64) -> f64 {
        let factor = self.scale.factor(&self.params, clamp_force);
        let harmonics = self.btv.torque_variation(disc_angle) - self.btv.offset;
        self.btv.offset + factor * harmonics
    }

    /// The pads' friction torque 2·μ·rd·Fcl, the mean part of (3.27) [N·m].
    #[inline]
    pub fn pad_torque(&self, clamp_force: f64) -> f64 {
        2.0 * self.mu * self.disc_radius * clamp_force
    }

    /// The brake torque Tb = 2·μ·rd·Fcl + Tbtv(θd, Fcl) (3.27) and its variation Tbtv [N·m].
    #[inline]
    pub fn brake_torque(&mut self, disc_angle: f64, clamp_force: f64) -> (f64, f64) {
        let variation = self.torque_variation(disc_angle, clamp_force);
        (self.pad_torque(clamp_force) + variation, variation)
    }

    /// The true brake torque and the sensor readings at time `t` for this clamp force.
    #[inline]
    pub fn sample(&mut self, t: f64, clamp_force: f64) -> DynamometerSample {
        self.sample_disc(self.disc(t), clamp_force)
    }

    /// As [`Self::sample`] for a disc state given by the caller (a vehicle wheel instead of the
    /// dynamometer's profile).
    #[inline]
    pub fn sample_disc(&mut self, disc: DiscState, clamp_force: f64) -> DynamometerSample {
        let (torque, variation) = self.brake_torque(disc.angle, clamp_force); // (3.27)
        let noise_t = gaussian(&mut self.rng, self.torque_noise_std);
        let noise_w = gaussian(&mut self.rng, self.speed_noise_std);
        DynamometerSample {
            disc,
            brake_torque: torque,
            torque_variation: variation,
            measured_brake_torque: torque + noise_t,
            measured_wheel_speed: disc.speed + noise_w,
        }
    }

    /// Restart the noise stream (same seed: same run).
    pub fn reset(&mut self) {
        self.rng = ChaCha8Rng::seed_from_u64(self.seed);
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

    #[test]
    fn dtv_through_the_calliper_stiffness_gives_the_measured_first_harmonic() {
        // Module docs: ±9 µm DTV at 732.28 N → 2·μ·rd·Fcl'(θ)/N·δ ≈ 15 N·m.
        let p = EmbParams::optimised();
        let theta = motor_angle_near(&p, 732.28, 0.0).unwrap();
        let torque = 2.0 * 0.607 * 0.127 * clamp_force_slope(&p, theta) / p.n * 9e-6;
        assert!((torque - 15.0).abs() < 1.0, "{torque}");
    }

    #[test]
    fn scalings_are_one_at_the_reference_force_and_order_as_documented() {
        let p = EmbParams::optimised();
        let mut s = ScaleState::new(&p, BtvScaling::Stiffness { reference_force: 732.28 }).unwrap();
        assert!((s.factor(&p, 732.28) - 1.0).abs() < 1e-9);
        // ≈ √F for the quadratic calliper (the cubic term lowers it): 4× the force, 1.89× the stiffness.
        let f4 = s.factor(&p, 4.0 * 732.28);
        assert!((f4 - 1.894).abs() < 0.01, "{f4}");
        assert_eq!(s.factor(&p, 0.0), 0.0);
        let mut q = ScaleState::new(&p, BtvScaling::Proportional { reference_force: 500.0 }).unwrap();
        assert!((q.factor(&p, 1000.0) - 2.0).abs() < 1e-12);
        assert!(ScaleState::new(&p, BtvScaling::Stiffness { reference_force: -1.0 }).is_err());
    }

    #[test]
    fn ramp_stops_and_samples_integrate_exactly() {
        let w = WheelSpeedProfile::Ramp { initial_speed: 12.0, acceleration: -2.0 };
        let s = w.at(3.0);
        assert_eq!((s.speed, s.acceleration), (6.0, -2.0));
        assert!((s.angle - (36.0 - 9.0)).abs() < 1e-12);
        let stopped = w.at(10.0);
        assert_eq!((stopped.speed, stopped.acceleration), (0.0, 0.0));
        assert!((stopped.angle - 36.0).abs() < 1e-12);
        // The same ramp as samples: identical kinematics while it runs.
        let dt = 0.01;
        let speeds: Vec<f64> = (0..=600).map(|i| (12.0 - 2.0 * i as f64 * dt).max(0.0)).collect();
        let sampled = WheelSpeedProfile::samples(dt, &speeds).unwrap();
        for t in [0.0, 0.123, 2.5, 5.999] {
            let (a, b) = (w.at(t), sampled.at(t));
            assert!((a.angle - b.angle).abs() < 1e-9 && (a.speed - b.speed).abs() < 1e-9, "{t}: {a:?} {b:?}");
        }
        assert!(WheelSpeedProfile::samples(dt, &[1.0, -1.0]).unwrap_err().to_string().contains("speeds"));
        assert!(WheelSpeedProfile::Constant { speed: -1.0 }.validate().is_err());
    }

    #[test]
    fn dynamometer_noise_is_seeded() {
        let p = EmbParams::optimised();
        let btv = FourierBtv::new(&[15.0], &[0.4]).unwrap();
        let wheel = WheelSpeedProfile::Constant { speed: 31.4 };
        let make = || Dynamometer::new(p, btv.clone(), BtvScaling::Fixed, 0.607, 0.127, 0.0, wheel.clone(), 1.0, 0.1, 3).unwrap();
        let (mut a, mut b) = (make(), make());
        for k in 0..5 {
            let t = k as f64 * 1e-3;
            assert_eq!(a.sample(t, 700.0), b.sample(t, 700.0));
        }
        let s = a.sample(0.0, 700.0);
        assert!((s.brake_torque - (2.0 * 0.607 * 0.127 * 700.0 + 15.0 * 0.4f64.cos())).abs() < 1e-12);
        assert!(s.measured_brake_torque != s.brake_torque);
    }
}
