//! The judder rig: an EMB model, the disc on its dynamometer and (optionally) a BTV compensator,
//! advanced together in chunks (Fig. 6.1).
//!
//! EMB models:
//! - [`EmbModel::Linear`]: the closed-loop model (6.1)–(6.3) that the compensator is designed
//!   on, discretised exactly (zero-order hold on Fcl_r over one compensator period). The motor
//!   torque it would take, Tm = J·θ̈ + N·k̄·θ + T̄f(θ, ω), is reported for the power columns.
//! - [`EmbModel::ClosedLoop`]: a plant (full-order with the 5 kHz current loop, or reduced) under a
//!   clamp-force controller (NTOC) at its own rate, with its sensors; the compensator's Fcl_r is
//!   the controller's force reference, held between compensator samples.
//!
//! Per compensator sample: the dynamometer gives the true brake torque for the present clamp
//! force (3.27), the torque sensor adds its noise, the wheel-speed sensor its own; the
//! compensator (or, uncompensated, the feed-forward Fcl_ff = Tb_r/(2·μ̂·rd) (6.17)) sets Fcl_r.

use nalgebra::{Matrix2, Matrix3, Vector2};

use super::{BtvCompensator, Compensator, DiscMeasurement};
use crate::control::controller::Controller;
use crate::control::{ClampForceController, Measurement};
use crate::judder::disc::{Dynamometer, DynamometerSample};
use crate::error::{EmbError, Result};
use crate::params::EmbParams;
use crate::plant::friction::smooth_friction;
use crate::plant::open_loop::Plant;
use crate::control::reference::ForceReference;
use crate::sim::resources::{check_rows, never, Poll, POLL_EVERY};
use crate::sim::sensors::{SensorConfig, Sensors};

/// The closed-loop model (6.1)–(6.3), exact ZOH over `period`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearEmb {
    params: EmbParams,
    kp: f64,
    kd: f64,
    k_bar: f64,
    period: f64,
    phi: Matrix2<f64>,
    gamma: Vector2<f64>,
    state: Vector2<f64>,
}

impl LinearEmb {
    /// At rest at `initial_force` [N]; kp [s⁻²], kd [s⁻¹], k̄ [N/rad], `period` [s].
    pub fn new(params: EmbParams, kp: f64, kd: f64, k_bar: f64, period: f64, initial_force: f64) -> Result<Self> {
        for (name, v, unit) in [("kp", kp, "s⁻²"), ("kd", kd, "s⁻¹"), ("k_bar", k_bar, "N/rad"), ("sample_time", period, "s")] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EmbError::InvalidParameter { name, value: v, allowed: format!("finite and > 0 [{unit}]") });
            }
        }
        // exp([[A, Bu], [0, 0]]·ts) = [[Φ, Γ], [0, 1]]
        let m = Matrix3::new(0.0, 1.0, 0.0, -kp, -kd, kp / k_bar, 0.0, 0.0, 0.0) * period;
        let e = m.exp();
        let phi = Matrix2::new(e[(0, 0)], e[(0, 1)], e[(1, 0)], e[(1, 1)]);
        let gamma = Vector2::new(e[(0, 2)], e[(1, 2)]);
        Ok(Self { params, kp, kd, k_bar, period, phi, gamma, state: Vector2::new(initial_force / k_bar, 0.0) })
    }

    #[inline]
    pub(crate) fn clamp_force(&self) -> f64 {
        self.k_bar * self.state[0] // (6.2)
    }

    /// The motor torque that makes the brake follow (6.1) [N·m].
    #[inline]
    fn motor_torque(&self, force_reference: f64) -> f64 {
        let (theta, omega) = (self.state[0], self.state[1]);
        let acceleration = -self.kp * theta - self.kd * omega + self.kp / self.k_bar * force_reference;
        let p = &self.params;
        p.j * acceleration + p.n * self.k_bar * theta + smooth_friction(p, theta, omega)
    }

    #[inline]
    pub(crate) fn advance(&mut self, force_reference: f64) {
        self.state = self.phi * self.state + self.gamma * force_reference;
    }
}

/// A plant under a clamp-force controller with its sensors.
#[derive(Debug, Clone)]
pub struct ClosedLoopEmb {
    plant: Plant,
    controller: Controller,
    sensors: Sensors,
    control_every: u64,
    command: f64,
}

impl ClosedLoopEmb {
    /// `control_period` [s] a whole multiple of the plant's current-loop period.
    pub fn new(plant: Plant, controller: Controller, sensors: SensorConfig, control_period: f64) -> Result<Self> {
        let base = plant.params().current_loop_period;
        let control_every = multiple("control_period", control_period, base)?;
        let sensors = Sensors::new(sensors, control_period)?;
        Ok(Self { plant, controller, sensors, control_every, command: 0.0 })
    }
}

/// Which model of the EMB the rig runs.
#[derive(Debug, Clone)]
pub enum EmbModel {
    Linear(LinearEmb),
    ClosedLoop(Box<ClosedLoopEmb>),
}

fn multiple(name: &'static str, period: f64, base: f64) -> Result<u64> {
    let n = (period / base).round();
    if !(period.is_finite() && n >= 1.0 && (n * base - period).abs() <= 1e-9 * period) {
        return Err(EmbError::InvalidInput {
            name,
            reason: format!("{period} s is not a whole multiple (≥ 1) of the base period {base} s"),
        });
    }
    Ok(n as u64)
}

/// Recorded rig columns, one row per record instant (SI units).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JudderColumns {
    pub time: Vec<f64>,
    pub disc_angle: Vec<f64>,
    pub wheel_speed: Vec<f64>,
    pub wheel_acceleration: Vec<f64>,
    /// α_d the compensator used (NaN when it has none or is off).
    pub estimated_wheel_acceleration: Vec<f64>,
    pub brake_torque: Vec<f64>,
    pub measured_brake_torque: Vec<f64>,
    pub brake_torque_reference: Vec<f64>,
    /// e_b = Tb − Tb_r, true torque (6.12).
    pub brake_torque_error: Vec<f64>,
    pub torque_variation: Vec<f64>,
    pub clamp_force: Vec<f64>,
    pub clamp_force_reference: Vec<f64>,
    pub motor_angle: Vec<f64>,
    pub motor_speed: Vec<f64>,
    pub motor_torque: Vec<f64>,
    /// Tm·ω [W].
    pub mechanical_power: Vec<f64>,
    /// vq·iq [W] (NaN for models without the electrical loop).
    pub electrical_power: Vec<f64>,
    /// 1 while compensating, 0 otherwise.
    pub compensating: Vec<f64>,
}

impl JudderColumns {
    pub const NAMES: [&'static str; 18] = [
        "time",
        "disc_angle",
        "wheel_speed",
        "wheel_acceleration",
        "estimated_wheel_acceleration",
        "brake_torque",
        "measured_brake_torque",
        "brake_torque_reference",
        "brake_torque_error",
        "torque_variation",
        "clamp_force",
        "clamp_force_reference",
        "motor_angle",
        "motor_speed",
        "motor_torque",
        "mechanical_power",
        "electrical_power",
        "compensating",
    ];

    pub fn with_capacity(rows: usize) -> Self {
        let mut c = Self::default();
        for column in c.columns_mut() {
            column.reserve(rows);
        }
        c
    }

    pub fn columns_mut(&mut self) -> [&mut Vec<f64>; 18] {
        [
            &mut self.time,
            &mut self.disc_angle,
            &mut self.wheel_speed,
            &mut self.wheel_acceleration,
            &mut self.estimated_wheel_acceleration,
            &mut self.brake_torque,
            &mut self.measured_brake_torque,
            &mut self.brake_torque_reference,
            &mut self.brake_torque_error,
            &mut self.torque_variation,
            &mut self.clamp_force,
            &mut self.clamp_force_reference,
            &mut self.motor_angle,
            &mut self.motor_speed,
            &mut self.motor_torque,
            &mut self.mechanical_power,
            &mut self.electrical_power,
            &mut self.compensating,
        ]
    }

    /// The columns by name, in the order of [`Self::NAMES`] (consumes the columns).
    pub fn into_named(self) -> [(&'static str, Vec<f64>); 18] {
        let JudderColumns {
            time,
            disc_angle,
            wheel_speed,
            wheel_acceleration,
            estimated_wheel_acceleration,
            brake_torque,
            measured_brake_torque,
            brake_torque_reference,
            brake_torque_error,
            torque_variation,
            clamp_force,
            clamp_force_reference,
            motor_angle,
            motor_speed,
            motor_torque,
            mechanical_power,
            electrical_power,
            compensating,
        } = self;
        let n = Self::NAMES;
        [
            (n[0], time),
            (n[1], disc_angle),
            (n[2], wheel_speed),
            (n[3], wheel_acceleration),
            (n[4], estimated_wheel_acceleration),
            (n[5], brake_torque),
            (n[6], measured_brake_torque),
            (n[7], brake_torque_reference),
            (n[8], brake_torque_error),
            (n[9], torque_variation),
            (n[10], clamp_force),
            (n[11], clamp_force_reference),
            (n[12], motor_angle),
            (n[13], motor_speed),
            (n[14], motor_torque),
            (n[15], mechanical_power),
            (n[16], electrical_power),
            (n[17], compensating),
        ]
    }

    pub fn len(&self) -> usize {
        self.time.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
}

/// Rig timing [s]: the compensator (and torque-sensor) period, the record period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigTiming {
    pub compensator_period: f64,
    pub record_period: f64,
}

/// An EMB, a dynamometer and a compensator, advanced together.
#[derive(Debug, Clone)]
pub struct JudderRig {
    emb: EmbModel,
    dyno: Dynamometer,
    compensator: Option<Compensator>,
    /// 2·μ̂·rd used for the uncompensated feed-forward [N·m/N].
    feed_forward_gain: f64,
    fcl_max: f64,
    torque_reference: f64,
    compensating: bool,
    base_period: f64,
    compensator_every: u64,
    record_every: u64,
    step: u64,
    force_reference: f64,
    last: DynamometerSample,
}

impl JudderRig {
    /// A rig at rest at the feed-forward force for `torque_reference` [N·m]; `mu_hat` is the
    /// friction estimate of the feed-forward (the compensator has its own). The linear model runs
    /// at the compensator period; the closed-loop model at its current-loop period, of which the
    /// compensator and record periods must be whole multiples.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        emb: EmbModel,
        dyno: Dynamometer,
        compensator: Option<Compensator>,
        torque_reference: f64,
        mu_hat: f64,
        timing: RigTiming,
        compensating: bool,
    ) -> Result<Self> {
        if !(mu_hat.is_finite() && mu_hat > 0.0) {
            return Err(EmbError::InvalidParameter { name: "mu_hat", value: mu_hat, allowed: "finite and > 0 [-]".into() });
        }
        let feed_forward_gain = 2.0 * mu_hat * dyno.disc_radius;
        let (params, base) = match &emb {
            EmbModel::Linear(l) => (l.params, timing.compensator_period),
            EmbModel::ClosedLoop(c) => (*c.plant.params(), c.plant.params().current_loop_period),
        };
        let fcl_max = params.fcl_max;
        check_torque_reference(torque_reference, feed_forward_gain, fcl_max)?;
        if !(timing.compensator_period.is_finite() && timing.compensator_period > 0.0) {
            return Err(EmbError::InvalidParameter {
                name: "compensator_period",
                value: timing.compensator_period,
                allowed: "finite and > 0 [s]".into(),
            });
        }
        if let EmbModel::Linear(l) = &emb {
            if (l.period - timing.compensator_period).abs() > 1e-9 * l.period {
                return Err(EmbError::InvalidInput {
                    name: "compensator_period",
                    reason: format!("the linear model is discretised at {} s, the rig samples at {} s", l.period, timing.compensator_period),
                });
            }
        }
        let compensator_every = multiple("compensator_period", timing.compensator_period, base)?;
        let record_every = multiple("record_period", timing.record_period, base)?;
        if let Some(c) = &compensator {
            let ts = c.sample_time();
            if (ts - timing.compensator_period).abs() > 1e-9 * ts {
                return Err(EmbError::InvalidInput {
                    name: "compensator",
                    reason: format!("its sample time {ts} s differs from the rig's compensator period {} s", timing.compensator_period),
                });
            }
        }
        let force = torque_reference / feed_forward_gain;
        let mut emb = emb;
        if let EmbModel::ClosedLoop(c) = &mut emb {
            c.command = 0.0;
        }
        let mut rig = Self {
            emb,
            dyno,
            compensator,
            feed_forward_gain,
            fcl_max,
            torque_reference,
            compensating: false,
            base_period: base,
            compensator_every,
            record_every,
            step: 0,
            force_reference: force,
            last: DynamometerSample::default(),
        };
        rig.set_compensating(compensating)?;
        Ok(rig)
    }

    pub fn time(&self) -> f64 {
        self.step as f64 * self.base_period
    }

    pub fn base_period(&self) -> f64 {
        self.base_period
    }

    pub fn record_every(&self) -> u64 {
        self.record_every
    }

    /// Number of base periods in `duration` (a whole number of them).
    pub fn periods_in(&self, duration: f64) -> Result<u64> {
        multiple("duration", duration, self.base_period)
    }

    /// Change Tb_r from the next compensator sample on [N·m].
    pub fn set_torque_reference(&mut self, torque_reference: f64) -> Result<()> {
        check_torque_reference(torque_reference, self.feed_forward_gain, self.fcl_max)?;
        self.torque_reference = torque_reference;
        Ok(())
    }

    /// Switch the compensator on (from a reset state) or off (Fcl_r = Fcl_ff).
    pub fn set_compensating(&mut self, on: bool) -> Result<()> {
        if on && self.compensator.is_none() {
            return Err(EmbError::InvalidInput { name: "compensating", reason: "the rig has no compensator".into() });
        }
        if on && !self.compensating {
            if let Some(c) = self.compensator.as_mut() {
                c.reset();
            }
        }
        self.compensating = on;
        Ok(())
    }

    pub fn compensator(&self) -> Option<&Compensator> {
        self.compensator.as_ref()
    }

    /// The compensator, to retune it between chunks (e.g. the AFC's active order).
    pub fn compensator_mut(&mut self) -> Option<&mut Compensator> {
        self.compensator.as_mut()
    }

    #[inline]
    fn clamp_force(&self) -> f64 {
        match &self.emb {
            EmbModel::Linear(l) => l.clamp_force(),
            EmbModel::ClosedLoop(c) => c.plant.sample(c.command).clamp_force,
        }
    }

    /// Advance `periods` base periods, appending a row at every record instant.
    pub fn run(&mut self, periods: u64, out: &mut JudderColumns) -> Result<()> {
        self.run_polled(periods, out, &mut never())
    }

    /// Rows `periods` more base periods record, checked against the memory available.
    pub fn rows_for(&self, periods: u64) -> Result<usize> {
        check_rows("duration", periods / self.record_every + 1, 8 * JudderColumns::NAMES.len() as u64)
    }

    /// [`Self::run`], calling `poll` every [`POLL_EVERY`] base periods.
    pub fn run_polled(&mut self, periods: u64, out: &mut JudderColumns, poll: &mut Poll<'_>) -> Result<()> {
        let end = self.step + periods;
        while self.step < end {
            let k = self.step;
            let time = self.time();
            if k % self.compensator_every == 0 {
                let force = self.clamp_force();
                self.last = self.dyno.sample(time, force);
                let feed_forward = self.torque_reference / self.feed_forward_gain; // (6.17)
                self.force_reference = match (&mut self.compensator, self.compensating) {
                    (Some(c), true) => {
                        let disc = DiscMeasurement { angle: self.last.disc.angle, speed: self.last.measured_wheel_speed };
                        c.step(self.last.measured_brake_torque, self.torque_reference, &disc)
                    }
                    _ => feed_forward.clamp(0.0, self.fcl_max),
                };
            }
            let mut until_next = [self.compensator_every, self.record_every].iter().map(|e| e - k % e).min().unwrap_or(1);
            if let EmbModel::ClosedLoop(c) = &mut self.emb {
                if k % c.control_every == 0 {
                    let s = c.plant.sample(c.command);
                    let m: Measurement = c.sensors.measure(s.motor_angle, s.motor_speed, s.clamp_force);
                    let r = ForceReference { clamp_force: self.force_reference, rate: 0.0, acceleration: 0.0 };
                    c.command = c.controller.step(&m, &r);
                }
                until_next = until_next.min(c.control_every - k % c.control_every);
            }
            if k % self.record_every == 0 {
                self.record(time, out);
            }
            let block = until_next.min(end - k);
            match &mut self.emb {
                EmbModel::Linear(l) => {
                    // Base period = compensator period: one exact step.
                    for _ in 0..block {
                        l.advance(self.force_reference);
                    }
                }
                EmbModel::ClosedLoop(c) => c.plant.advance_periods_polled(c.command, block as usize, poll)?,
            }
            if self.step / POLL_EVERY != (self.step + block) / POLL_EVERY {
                poll()?;
            }
            self.step += block;
        }
        Ok(())
    }

    /// Append the present state as a row.
    pub fn record(&mut self, time: f64, out: &mut JudderColumns) {
        let (force, theta, omega, torque, electrical) = match &self.emb {
            EmbModel::Linear(l) => (l.clamp_force(), l.state[0], l.state[1], l.motor_torque(self.force_reference), f64::NAN),
            EmbModel::ClosedLoop(c) => {
                let s = c.plant.sample(c.command);
                let electrical = match (s.voltage, s.current) {
                    (Some(v), Some(i)) => v * i,
                    _ => f64::NAN,
                };
                (s.clamp_force, s.motor_angle, s.motor_speed, s.motor_torque, electrical)
            }
        };
        let disc = self.dyno.disc(time);
        let variation = self.dyno.torque_variation(disc.angle, force);
        let brake_torque = 2.0 * self.dyno.mu * self.dyno.disc_radius * force + variation; // (3.27)
        let estimated = match (&self.compensator, self.compensating) {
            (Some(c), true) => c.wheel_acceleration(),
            _ => f64::NAN,
        };
        out.time.push(time);
        out.disc_angle.push(disc.angle);
        out.wheel_speed.push(disc.speed);
        out.wheel_acceleration.push(disc.acceleration);
        out.estimated_wheel_acceleration.push(estimated);
        out.brake_torque.push(brake_torque);
        out.measured_brake_torque.push(self.last.measured_brake_torque);
        out.brake_torque_reference.push(self.torque_reference);
        out.brake_torque_error.push(brake_torque - self.torque_reference);
        out.torque_variation.push(variation);
        out.clamp_force.push(force);
        out.clamp_force_reference.push(self.force_reference);
        out.motor_angle.push(theta);
        out.motor_speed.push(omega);
        out.motor_torque.push(torque);
        out.mechanical_power.push(torque * omega);
        out.electrical_power.push(electrical);
        out.compensating.push(if self.compensating { 1.0 } else { 0.0 });
    }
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

/// Run a rig for `duration` seconds and return its columns (with a final row).
pub fn simulate_rig(rig: &mut JudderRig, duration: f64) -> Result<JudderColumns> {
    let periods = rig.periods_in(duration)?;
    let mut out = JudderColumns::with_capacity(rig.rows_for(periods)?);
    rig.run(periods, &mut out)?;
    if periods % rig.record_every == 0 {
        let t = rig.time();
        rig.record(t, &mut out);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::super::corner::{closed_loop_gains, BrakeCorner};
    use super::super::lpv::{Discretisation, LpvCompensator, LpvGains};
    use super::*;
    use crate::judder::disc::{BtvScaling, FourierBtv, WheelSpeedProfile};

    const MU: f64 = 0.607;
    const RD: f64 = 0.127;

    fn corner() -> BrakeCorner {
        let p = EmbParams::optimised();
        let (kp, kd) = closed_loop_gains(&p, 2.0, 4.0, 50.0, -0.006872).unwrap();
        BrakeCorner::new(&p, 100.0, 0.9 * MU, RD, kp, kd).unwrap()
    }

    fn gains(order: usize) -> LpvGains {
        let observer = match order {
            1 => vec![-2.0e-4, -1.1e-3, -1.0, -0.9986, -5.28e-2],
            2 => vec![-1.0e-4, -1.2e-3, -1.0, -0.9995, -3.16e-2, -0.9989, -4.75e-2],
            _ => vec![0.0, -3.2e-3, -1.0, -0.9996, -2.66e-2, -0.9995, -3.08e-2, -0.9988, -4.82e-2],
        };
        LpvGains { kx: [-0.00331987, -0.07049022], observer }
    }

    fn rig(order: Option<usize>, method: Discretisation, ts: f64, hz: f64) -> JudderRig {
        let p = EmbParams::optimised();
        let c = corner();
        let btv = FourierBtv::new(&[15.0, 5.0, 2.0], &[0.4, -1.1, 2.0]).unwrap();
        let wheel = WheelSpeedProfile::Constant { speed: std::f64::consts::TAU * hz };
        let dyno = Dynamometer::new(p, btv, BtvScaling::Fixed, MU, RD, 0.0, wheel, 0.0, 0.0, 0).unwrap();
        let emb = EmbModel::Linear(LinearEmb::new(p, c.kp, c.kd, c.k_bar, ts, c.feed_forward(100.0)).unwrap());
        let comp = order.map(|n| Compensator::Lpv(LpvCompensator::new(c, n, &gains(n), method, ts, 10.0, p.fcl_max).unwrap()));
        let on = comp.is_some();
        JudderRig::new(emb, dyno, comp, 100.0, 0.9 * MU, RigTiming { compensator_period: ts, record_period: ts }, on).unwrap()
    }

    fn ac_rms(x: &[f64]) -> f64 {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
    }

    #[test]
    fn tustin_leaves_only_the_unmodelled_harmonics() {
        // Floors sqrt(Σ_{k>n} a_k² / Σ a_k²) = 33.8 / 12.5 / 0 % (SPEC §6).
        let reference = simulate_rig(&mut rig(None, Discretisation::Tustin, 1e-3, 5.0), 20.0).unwrap();
        let window = 16_000..20_000;
        let base = ac_rms(&reference.brake_torque_error[window.clone()]);
        for method in [Discretisation::Tustin, Discretisation::TustinPrewarped] {
            for (order, floor) in [(1, 0.338), (2, 0.1255), (3, 0.0)] {
                let out = simulate_rig(&mut rig(Some(order), method, 1e-3, 5.0), 20.0).unwrap();
                let e = &out.brake_torque_error[window.clone()];
                let ratio = ac_rms(e) / base;
                let mean = e.iter().sum::<f64>() / e.len() as f64;
                eprintln!("{method:?} order {order}: {ratio} mean {mean}");
                // Literal Tustin: frequency warping leaves ≈ 2 % at order 3 (see Discretisation).
                let tolerance = if method == Discretisation::Tustin { 0.025 } else { 0.005 };
                assert!((ratio - floor).abs() < tolerance, "{method:?} order {order}: {ratio}");
                assert!(mean.abs() < 0.5, "order {order}: mean {mean}");
            }
        }
    }

    #[test]
    fn forward_euler_at_1_ms_diverges_for_order_two() {
        let out = simulate_rig(&mut rig(Some(2), Discretisation::ForwardEuler, 1e-3, 5.0), 8.0).unwrap();
        let late = ac_rms(&out.brake_torque_error[7000..8000]);
        let early = ac_rms(&out.brake_torque_error[2000..3000]);
        assert!(late > 10.0 * early, "{early} → {late}");
    }

    #[test]
    fn rejects_mismatched_periods() {
        let p = EmbParams::optimised();
        let c = corner();
        let btv = FourierBtv::new(&[15.0], &[0.4]).unwrap();
        let dyno = Dynamometer::new(p, btv, BtvScaling::Fixed, MU, RD, 0.0, WheelSpeedProfile::Constant { speed: 31.4 }, 0.0, 0.0, 0).unwrap();
        let emb = EmbModel::Linear(LinearEmb::new(p, c.kp, c.kd, c.k_bar, 1e-3, 700.0).unwrap());
        let comp = Compensator::Lpv(LpvCompensator::new(c, 1, &gains(1), Discretisation::Tustin, 1e-4, 10.0, p.fcl_max).unwrap());
        let err = JudderRig::new(emb, dyno, Some(comp), 100.0, 0.9 * MU, RigTiming { compensator_period: 1e-3, record_period: 1e-3 }, true)
            .unwrap_err()
            .to_string();
        assert!(err.contains("compensator"), "{err}");
    }
}
