//! A speed–time drive cycle and the driver that follows it with the vehicle corner.
//!
//! The driver asks for the wheel torque that gives the cycle's acceleration a little ahead of
//! now, plus a PI correction of the speed error, plus the resistance at the present speed:
//!
//! ```text
//! F = m_eff·(a_cycle(t + t_preview) + kp·e + ki·∫e) + Fres(v),   e = v_cycle(t) − v
//! T = F·rw:  T ≥ 0 → drive torque min(T, T_drive,max);  T < 0 → brake request min(−T, Tb,max)
//! ```
//!
//! At standstill (cycle speed 0 and v below `standstill_speed`) it holds the brake with
//! `hold_torque` and forgets its integral. The integral stops while the request saturates.

use crate::error::{check_finite, EmbError, Result};
use crate::drive::vehicle_corner::VehicleParams;

/// A speed table sampled every `dt`, linearly interpolated, 0 after its end.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveCycle {
    dt: f64,
    speeds: Vec<f64>,
}

impl DriveCycle {
    /// Speeds [m/s] (finite, ≥ 0, at least two) every `dt` [s].
    pub fn new(dt: f64, speeds: &[f64]) -> Result<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(EmbError::InvalidParameter { name: "cycle.dt", value: dt, allowed: "finite and > 0 [s]".into() });
        }
        if speeds.len() < 2 {
            return Err(EmbError::InvalidInput { name: "cycle.speeds", reason: format!("has {} samples; give at least 2", speeds.len()) });
        }
        check_finite("cycle.speeds", speeds)?;
        if let Some(i) = speeds.iter().position(|&v| v < 0.0) {
            return Err(EmbError::InvalidInput { name: "cycle.speeds", reason: format!("element {i} is {} m/s; speeds must be ≥ 0", speeds[i]) });
        }
        Ok(Self { dt, speeds: speeds.to_vec() })
    }

    /// Length of the table [s].
    pub fn duration(&self) -> f64 {
        (self.speeds.len() - 1) as f64 * self.dt
    }

    /// (speed [m/s], acceleration [m/s²]) at `t` [s].
    #[inline]
    pub fn at(&self, t: f64) -> (f64, f64) {
        let x = (t / self.dt).max(0.0);
        let i = x.floor() as usize;
        if i + 1 >= self.speeds.len() {
            return (*self.speeds.last().unwrap_or(&0.0), 0.0);
        }
        let (a, b) = (self.speeds[i], self.speeds[i + 1]);
        (a + (b - a) * (x - i as f64), (b - a) / self.dt)
    }
}

/// The driver's gains and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverGains {
    /// Speed-error gain kp [1/s].
    pub speed_gain: f64,
    /// Integral gain ki [1/s²].
    pub integral_gain: f64,
    /// Look-ahead of the feed-forward acceleration t_preview [s].
    pub preview: f64,
    /// Largest drive torque at the wheel [N·m].
    pub max_drive_torque: f64,
    /// Largest brake-torque request [N·m].
    pub max_brake_torque: f64,
    /// Brake torque held at standstill [N·m].
    pub hold_torque: f64,
    /// Below this body speed with the cycle at 0 the vehicle is at standstill [m/s].
    pub standstill_speed: f64,
}

impl Default for DriverGains {
    fn default() -> Self {
        Self {
            speed_gain: 2.0,
            integral_gain: 0.5,
            preview: 0.1,
            max_drive_torque: 1_200.0,
            max_brake_torque: 2_000.0,
            hold_torque: 100.0,
            standstill_speed: 0.1,
        }
    }
}

impl DriverGains {
    pub fn validate(&self) -> Result<()> {
        let checks: [(&'static str, f64, &str); 7] = [
            ("driver.speed_gain", self.speed_gain, "1/s"),
            ("driver.integral_gain", self.integral_gain, "1/s²"),
            ("driver.preview", self.preview, "s"),
            ("driver.max_drive_torque", self.max_drive_torque, "N·m"),
            ("driver.max_brake_torque", self.max_brake_torque, "N·m"),
            ("driver.hold_torque", self.hold_torque, "N·m"),
            ("driver.standstill_speed", self.standstill_speed, "m/s"),
        ];
        for (name, value, unit) in checks {
            if !(value.is_finite() && value >= 0.0) {
                return Err(EmbError::InvalidParameter { name, value, allowed: format!("finite and ≥ 0 [{unit}]") });
            }
        }
        if self.hold_torque > self.max_brake_torque {
            return Err(EmbError::InvalidParameter {
                name: "driver.hold_torque",
                value: self.hold_torque,
                allowed: format!("≤ driver.max_brake_torque = {} [N·m]", self.max_brake_torque),
            });
        }
        Ok(())
    }
}

/// What the driver commands until its next update [N·m].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriverCommand {
    pub drive_torque: f64,
    pub brake_torque: f64,
}

/// The driver: PI on the speed error with acceleration and resistance feed-forward.
#[derive(Debug, Clone, PartialEq)]
pub struct Driver {
    gains: DriverGains,
    vehicle: VehicleParams,
    integral: f64,
}

impl Driver {
    pub fn new(gains: DriverGains, vehicle: VehicleParams) -> Result<Self> {
        gains.validate()?;
        vehicle.validate()?;
        Ok(Self { gains, vehicle, integral: 0.0 })
    }

    /// The command at time `t` [s] for body speed `speed` [m/s]; `h` [s] until the next update.
    pub fn step(&mut self, cycle: &DriveCycle, t: f64, speed: f64, h: f64) -> DriverCommand {
        let g = &self.gains;
        let (target, _) = cycle.at(t);
        if target == 0.0 && speed < g.standstill_speed && cycle.at(t + g.preview).0 == 0.0 {
            self.integral = 0.0;
            return DriverCommand { drive_torque: 0.0, brake_torque: g.hold_torque };
        }
        let (_, acceleration) = cycle.at(t + g.preview);
        let error = target - speed;
        let p = &self.vehicle;
        let force = p.effective_mass() * (acceleration + g.speed_gain * error + g.integral_gain * self.integral) + p.resistance(speed).0;
        let torque = force * p.wheel_radius;
        let saturated = torque > g.max_drive_torque || -torque > g.max_brake_torque;
        if !saturated {
            self.integral += h * error;
        }
        if torque >= 0.0 {
            DriverCommand { drive_torque: torque.min(g.max_drive_torque), brake_torque: 0.0 }
        } else {
            DriverCommand { drive_torque: 0.0, brake_torque: (-torque).min(g.max_brake_torque) }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drive::vehicle_corner::VehicleCorner;

    #[test]
    fn cycle_interpolates_and_ends_at_its_last_speed() {
        let c = DriveCycle::new(1.0, &[0.0, 2.0, 2.0, 0.0]).unwrap();
        assert_eq!(c.at(0.5), (1.0, 2.0));
        assert_eq!(c.at(2.5), (1.0, -2.0));
        assert_eq!(c.at(10.0), (0.0, 0.0));
        assert_eq!(c.duration(), 3.0);
        assert!(DriveCycle::new(1.0, &[0.0, -1.0]).unwrap_err().to_string().contains("cycle.speeds"));
        assert!(DriveCycle::new(0.0, &[0.0, 1.0]).is_err());
    }

    /// Worst |v_cycle − v| [m/s] over a 0 → 15 m/s in 10 s, 10 s hold, stop in 10 s (±1.5 m/s²)
    /// trapezoid, with the requested torques applied exactly.
    fn trapezoid_error(gains: DriverGains) -> f64 {
        let speeds: Vec<f64> = (0..=40)
            .map(|i| match i {
                0..=10 => 1.5 * i as f64,
                11..=20 => 15.0,
                21..=30 => 15.0 - 1.5 * (i - 20) as f64,
                _ => 0.0,
            })
            .collect();
        let cycle = DriveCycle::new(1.0, &speeds).unwrap();
        let p = VehicleParams::default();
        let mut corner = VehicleCorner::new(p, 0.0).unwrap();
        let mut driver = Driver::new(gains, p).unwrap();
        let h = 1e-3;
        let mut worst: f64 = 0.0;
        for k in 0..40_000 {
            let t = k as f64 * h;
            let c = driver.step(&cycle, t, corner.speed, h);
            corner.step(h, c.drive_torque, c.brake_torque);
            worst = worst.max((cycle.at(t + h).0 - corner.speed).abs());
        }
        assert_eq!(corner.speed, 0.0);
        worst
    }

    #[test]
    fn driver_follows_a_trapezoid_with_an_ideal_brake() {
        // Without preview only the one-step lag and tyre slip remain.
        let exact = trapezoid_error(DriverGains { preview: 0.0, ..DriverGains::default() });
        assert!(exact < 0.02, "{exact} m/s");
        // The preview (for the EMB's lag) leads each acceleration change by a·t_preview = 0.15 m/s.
        let led = trapezoid_error(DriverGains::default());
        assert!(led < 1.5 * 0.1 + 0.02, "{led} m/s");
    }
}
