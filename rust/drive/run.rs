//! Drive cycles: the vehicle corner and its driver, the EMB on the braked wheel (a plant with its
//! current loop under a clamp-force controller, with sensors), the disc with its brake torque
//! variation and, optionally, a BTV compensator, advanced together in chunks.
//!
//! Rates are whole multiples of the plant's current-loop period (200 µs). In each period, in
//! this order, whichever is due runs: the driver (drive torque and brake-torque request Tb_r
//! from the cycle), the compensator sample (torque and wheel-speed sensors; Fcl_r from the
//! compensator or the feed-forward Tb_r/(2·μ̂·rd) (6.17)), the clamp-force controller, the
//! record, and the vehicle step (with the brake torque of the present clamp force and disc
//! angle held over the step). The plant then runs to the next due event.
//!
//! Brake torque on the wheel: Tb = max(0, 2·μ·rd·Fcl + Tbtv(θd, Fcl)) (3.27) while the pads
//! touch (Fcl > 0), else 0: an open brake transmits no torque whatever the BTV scaling.
//!
//! The compensator runs while the brake is asked for at least `gate.min_torque` and the measured
//! wheel speed is at least `gate.min_wheel_speed`; it restarts from a reset state at each such
//! braking phase (its design assumes a turning disc and a clamped brake).

use crate::judder::{BtvCompensator, Compensator, DiscMeasurement};
use crate::control::controller::Controller;
use crate::control::{ClampForceController, Measurement};
use crate::judder::disc::{DiscState, Dynamometer};
use crate::drive::driver::{DriveCycle, Driver, DriverCommand};
use crate::error::{EmbError, Result};
use crate::io::schema::DRIVE_CHANNELS;
use crate::plant::open_loop::Plant;
use crate::control::reference::ForceReference;
use crate::sim::resources::{check_rows, never, Poll, POLL_EVERY};
use crate::sim::sensors::Sensors;
use crate::drive::vehicle_corner::{EnergyLedger, VehicleCorner};

/// Periods [s] of the loops; each a whole multiple of the current-loop period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivePeriods {
    pub control: f64,
    pub compensator: f64,
    pub vehicle: f64,
    pub driver: f64,
    pub record: f64,
}

impl Default for DrivePeriods {
    /// Controller, compensator and vehicle at 1 kHz, driver at 100 Hz, records at 500 Hz.
    fn default() -> Self {
        Self { control: 1e-3, compensator: 1e-3, vehicle: 1e-3, driver: 1e-2, record: 2e-3 }
    }
}

/// When the compensator runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompensationGate {
    /// Smallest brake-torque request [N·m].
    pub min_torque: f64,
    /// Smallest measured wheel speed [rad/s].
    pub min_wheel_speed: f64,
}

impl Default for CompensationGate {
    /// 10 N·m and 0.5 Hz (the lower end of the thesis' design range).
    fn default() -> Self {
        Self { min_torque: 10.0, min_wheel_speed: std::f64::consts::PI }
    }
}

/// The EMB on the wheel: plant, clamp-force controller and its sensors.
#[derive(Debug, Clone)]
pub struct Emb {
    pub plant: Plant,
    pub controller: Controller,
    pub sensors: Sensors,
}

/// Recorded drive columns, one row per record instant, in the order of [`DRIVE_CHANNELS`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DriveColumns {
    pub columns: [Vec<f64>; 22],
}

impl DriveColumns {
    pub fn with_capacity(rows: usize) -> Self {
        Self { columns: std::array::from_fn(|_| Vec::with_capacity(rows)) }
    }

    /// One column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        DRIVE_CHANNELS.iter().position(|c| *c == name).map(|k| self.columns[k].as_slice())
    }

    fn push(&mut self, row: [f64; 22]) {
        for (column, value) in self.columns.iter_mut().zip(row) {
            column.push(value);
        }
    }

    /// The columns by name, consumed.
    pub fn into_named(self) -> impl Iterator<Item = (&'static str, Vec<f64>)> {
        DRIVE_CHANNELS.into_iter().zip(self.columns)
    }
}

fn multiple(name: &'static str, period: f64, base: f64) -> Result<u64> {
    let n = (period / base).round();
    if !(period.is_finite() && n >= 1.0 && (n * base - period).abs() <= 1e-9 * period) {
        return Err(EmbError::InvalidInput {
            name,
            reason: format!("{period} s is not a whole multiple (≥ 1) of the current-loop period {base} s"),
        });
    }
    Ok(n as u64)
}

/// Every-how-many current-loop periods each loop runs.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Every {
    control: u64,
    compensator: u64,
    vehicle: u64,
    driver: u64,
    record: u64,
}

/// A drive cycle in progress.
#[derive(Debug, Clone)]
pub struct DriveRun {
    vehicle: VehicleCorner,
    driver: Driver,
    cycle: DriveCycle,
    emb: Emb,
    disc: Dynamometer,
    compensator: Option<Compensator>,
    gate: CompensationGate,
    feed_forward_gain: f64,
    periods: DrivePeriods,
    every: Every,
    base: f64,
    step: u64,
    driver_command: DriverCommand,
    force_reference: f64,
    measured_brake_torque: f64,
    motor_command: f64,
    compensating: bool,
}

impl DriveRun {
    /// A run from the vehicle's present state, the brake open. `disc` supplies the BTV, its
    /// force scaling, μ, rd, θd(0) and the torque- and wheel-speed-sensor noise (its wheel-speed
    /// profile is not used: the wheel comes from `vehicle`). `mu_hat` sets the uncompensated
    /// feed-forward Tb_r/(2·μ̂·rd).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        vehicle: VehicleCorner,
        driver: Driver,
        cycle: DriveCycle,
        emb: Emb,
        disc: Dynamometer,
        compensator: Option<Compensator>,
        gate: CompensationGate,
        mu_hat: f64,
        periods: DrivePeriods,
    ) -> Result<Self> {
        if !(mu_hat.is_finite() && mu_hat > 0.0) {
            return Err(EmbError::InvalidParameter { name: "mu_hat", value: mu_hat, allowed: "finite and > 0 [-]".into() });
        }
        for (name, value, unit) in [("gate.min_torque", gate.min_torque, "N·m"), ("gate.min_wheel_speed", gate.min_wheel_speed, "rad/s")] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(EmbError::InvalidParameter { name, value, allowed: format!("finite and ≥ 0 [{unit}]") });
            }
        }
        let base = emb.plant.params().current_loop_period;
        let every = Every {
            control: multiple("control_period", periods.control, base)?,
            compensator: multiple("compensator_period", periods.compensator, base)?,
            vehicle: multiple("vehicle_period", periods.vehicle, base)?,
            driver: multiple("driver_period", periods.driver, base)?,
            record: multiple("record_period", periods.record, base)?,
        };
        if let Some(c) = &compensator {
            let ts = c.sample_time();
            if (ts - periods.compensator).abs() > 1e-9 * ts {
                return Err(EmbError::InvalidInput {
                    name: "compensator",
                    reason: format!("its sample time {ts} s differs from the compensator period {} s", periods.compensator),
                });
            }
        }
        let feed_forward_gain = 2.0 * mu_hat * disc.disc_radius;
        Ok(Self {
            vehicle,
            driver,
            cycle,
            emb,
            disc,
            compensator,
            gate,
            feed_forward_gain,
            periods,
            every,
            base,
            step: 0,
            driver_command: DriverCommand::default(),
            force_reference: 0.0,
            measured_brake_torque: 0.0,
            motor_command: 0.0,
            compensating: false,
        })
    }

    pub fn time(&self) -> f64 {
        self.step as f64 * self.base
    }

    pub fn record_every(&self) -> u64 {
        self.every.record
    }

    /// The cycle's length [s].
    pub fn cycle_duration(&self) -> f64 {
        self.cycle.duration()
    }

    pub fn vehicle(&self) -> &VehicleCorner {
        &self.vehicle
    }

    pub fn energy(&self) -> EnergyLedger {
        self.vehicle.energy
    }

    /// Number of current-loop periods in `duration` (a whole number of them).
    pub fn periods_in(&self, duration: f64) -> Result<u64> {
        multiple("duration", duration, self.base)
    }

    #[inline]
    fn clamp_force(&self) -> f64 {
        self.emb.plant.sample(self.motor_command).clamp_force
    }

    #[inline]
    fn disc_state(&self) -> DiscState {
        let v = &self.vehicle;
        DiscState { angle: self.disc.initial_angle + v.wheel_angle, speed: v.wheel_speed, acceleration: v.wheel_acceleration }
    }

    /// The brake torque on the wheel at this clamp force and disc angle (module docs) [N·m].
    #[inline]
    fn brake_torque(&mut self, clamp_force: f64, disc_angle: f64) -> f64 {
        if clamp_force <= 0.0 {
            return 0.0;
        }
        let variation = self.disc.torque_variation(disc_angle, clamp_force);
        (2.0 * self.disc.mu * self.disc.disc_radius * clamp_force + variation).max(0.0) // (3.27)
    }

    fn compensator_sample(&mut self) {
        let force = self.clamp_force();
        let disc = self.disc_state();
        let sensed = self.disc.sample_disc(disc, force);
        let noise = sensed.measured_brake_torque - sensed.brake_torque;
        self.measured_brake_torque = self.brake_torque(force, disc.angle) + noise;
        let request = self.driver_command.brake_torque;
        let feed_forward = (request / self.feed_forward_gain).clamp(0.0, self.emb.plant.params().fcl_max); // (6.17)
        let wanted = request >= self.gate.min_torque && sensed.measured_wheel_speed >= self.gate.min_wheel_speed;
        self.force_reference = match self.compensator.as_mut() {
            Some(c) if wanted => {
                if !self.compensating {
                    c.reset();
                }
                self.compensating = true;
                let measurement = DiscMeasurement { angle: disc.angle, speed: sensed.measured_wheel_speed };
                c.step(self.measured_brake_torque, request, &measurement)
            }
            _ => {
                self.compensating = false;
                feed_forward
            }
        };
    }

    /// Advance `periods` current-loop periods, appending a row at every record instant.
    pub fn run(&mut self, periods: u64, out: &mut DriveColumns) -> Result<()> {
        self.run_polled(periods, out, &mut never())
    }

    /// Rows `periods` more periods record, checked against the memory available.
    pub fn rows_for(&self, periods: u64) -> Result<usize> {
        check_rows("duration", periods / self.record_every() + 1, 8 * 22)
    }

    /// [`Self::run`], calling `poll` every [`POLL_EVERY`] periods.
    pub fn run_polled(&mut self, periods: u64, out: &mut DriveColumns, poll: &mut Poll<'_>) -> Result<()> {
        let e = self.every;
        let end = self.step + periods;
        while self.step < end {
            let k = self.step;
            let time = self.time();
            if k % e.driver == 0 {
                self.driver_command = self.driver.step(&self.cycle, time, self.vehicle.speed, self.periods.driver);
            }
            if k % e.compensator == 0 {
                self.compensator_sample();
            }
            if k % e.control == 0 {
                let s = self.emb.plant.sample(self.motor_command);
                let m: Measurement = self.emb.sensors.measure(s.motor_angle, s.motor_speed, s.clamp_force);
                let r = ForceReference { clamp_force: self.force_reference, rate: 0.0, acceleration: 0.0 };
                self.motor_command = self.emb.controller.step(&m, &r);
            }
            if k % e.record == 0 {
                self.record(time, out);
            }
            if k % e.vehicle == 0 {
                let torque = self.brake_torque(self.clamp_force(), self.disc_state().angle);
                self.vehicle.step(self.periods.vehicle, self.driver_command.drive_torque, torque);
            }
            let until_next = [e.driver, e.compensator, e.control, e.record, e.vehicle].iter().map(|n| n - k % n).min().unwrap_or(1);
            let block = until_next.min(end - k);
            self.emb.plant.advance_periods_polled(self.motor_command, block as usize, poll)?;
            if self.step / POLL_EVERY != (self.step + block) / POLL_EVERY {
                poll()?;
            }
            self.step += block;
        }
        Ok(())
    }

    /// Append the present state as a row.
    pub fn record(&mut self, time: f64, out: &mut DriveColumns) {
        let s = self.emb.plant.sample(self.motor_command);
        let disc = self.disc_state();
        let brake_torque = self.brake_torque(s.clamp_force, disc.angle);
        let pad_torque = 2.0 * self.disc.mu * self.disc.disc_radius * s.clamp_force.max(0.0);
        let v = &self.vehicle;
        let flag = |on: bool| if on { 1.0 } else { 0.0 };
        out.push([
            time,
            self.cycle.at(time).0,
            v.speed,
            v.wheel_speed,
            v.slip(),
            disc.angle,
            v.tyre_force,
            self.driver_command.drive_torque,
            self.driver_command.brake_torque,
            brake_torque,
            self.measured_brake_torque,
            brake_torque - pad_torque,
            self.force_reference,
            s.clamp_force,
            s.motor_angle,
            s.motor_speed,
            self.motor_command,
            s.motor_torque,
            s.current.unwrap_or(s.motor_torque / self.emb.plant.params().kt),
            s.voltage.unwrap_or(f64::NAN),
            flag(self.compensating),
            flag(self.driver_command.brake_torque > 0.0),
        ]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::ntoc::{BoundaryLayer, Ntoc, NtocGains, NtocLaw};
    use crate::control::switching::SwitchingPolynomial;
    use crate::control::ControlModel;
    use crate::judder::disc::{BtvScaling, FourierBtv, WheelSpeedProfile};
    use crate::drive::driver::DriverGains;
    use crate::params::EmbParams;
    use crate::plant::full::{FrictionModel, SlipScheme};
    use crate::plant::open_loop::ModelKind;
    use crate::sim::sensors::SensorConfig;
    use crate::drive::vehicle_corner::VehicleParams;

    fn run(speeds: &[f64], initial_speed: f64) -> DriveRun {
        let p = EmbParams::optimised();
        let plant = Plant::new(p, ModelKind::Full { friction: FrictionModel::Karnopp, substeps: 1, scheme: SlipScheme::Auto }, &[0.0, 0.0]).unwrap();
        let model = ControlModel::new(p, 0.2, 50.0, 0.0).unwrap();
        let curve = SwitchingPolynomial::for_model(&p, p.eps, 700.0).unwrap();
        let ntoc = Ntoc::new(model, NtocGains::default(), curve, NtocLaw::Simplified, BoundaryLayer::Fixed).unwrap();
        let emb = Emb { plant, controller: Controller::Ntoc(ntoc), sensors: Sensors::new(SensorConfig::default(), 1e-3).unwrap() };
        let btv = FourierBtv::new(&[15.0, 5.0, 2.0], &[0.4, -1.1, 2.0]).unwrap();
        let scaling = BtvScaling::Stiffness { reference_force: 732.28 };
        let disc = Dynamometer::new(p, btv, scaling, 0.607, 0.127, 0.0, WheelSpeedProfile::Constant { speed: 0.0 }, 0.0, 0.0, 0).unwrap();
        let vp = VehicleParams::default();
        let vehicle = VehicleCorner::new(vp, initial_speed).unwrap();
        let driver = Driver::new(DriverGains::default(), vp).unwrap();
        let cycle = DriveCycle::new(1.0, speeds).unwrap();
        DriveRun::new(vehicle, driver, cycle, emb, disc, None, CompensationGate::default(), 0.607, DrivePeriods::default()).unwrap()
    }

    #[test]
    fn a_stop_from_50_km_h_follows_the_cycle_through_the_emb() {
        // 13.9 m/s held 2 s, then −1.39 m/s² to rest, then 3 s at standstill.
        let mut speeds: Vec<f64> = vec![13.9, 13.9, 13.9];
        speeds.extend((1..=10).map(|i| 13.9 - 1.39 * i as f64));
        speeds.extend([0.0; 3]);
        let mut r = run(&speeds, 13.9);
        let mut out = DriveColumns::default();
        let periods = r.periods_in(15.0).unwrap();
        r.run(periods, &mut out).unwrap();
        let error = |name: &str| out.column(name).unwrap().to_vec();
        let (cycle, speed) = (error("cycle_speed"), error("vehicle_speed"));
        let worst = cycle.iter().zip(&speed).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 0.3, "speed error {worst} m/s");
        assert!(r.vehicle().speed < 0.05);
        let tb = error("brake_torque");
        let peak = tb.iter().cloned().fold(0.0, f64::max);
        // m_eff·a·rw ≈ 412.5·1.39·0.31 ≈ 178 N·m, minus resistance, plus BTV.
        assert!((120.0..300.0).contains(&peak), "{peak}");
        assert!(out.column("clamp_force").unwrap().iter().all(|f| *f <= 30e3));
    }

    #[test]
    fn chunks_equal_one_run() {
        let speeds = [10.0, 10.0, 5.0, 0.0, 0.0];
        let (mut a, mut b) = (run(&speeds, 10.0), run(&speeds, 10.0));
        let mut whole = DriveColumns::default();
        a.run(a.periods_in(4.0).unwrap(), &mut whole).unwrap();
        let mut parts = DriveColumns::default();
        b.run(b.periods_in(1.5).unwrap(), &mut parts).unwrap();
        b.run(b.periods_in(2.5).unwrap(), &mut parts).unwrap();
        assert_eq!(whole, parts);
    }

    #[test]
    fn periods_must_be_whole_multiples() {
        let p = EmbParams::optimised();
        assert!(multiple("vehicle_period", 1e-3, p.current_loop_period).is_ok());
        assert!(multiple("vehicle_period", 3e-4, p.current_loop_period).unwrap_err().to_string().contains("vehicle_period"));
    }
}
