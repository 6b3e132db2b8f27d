//! Drive cycles: the vehicle corner and its driver, the EMB on the braked wheel (a plant with its
//! current loop under a clamp-force controller, with sensors), the disc with its brake torque
//! variation and, optionally, a BTV compensator: a configuration of the loop engine's
//! [`Scheduler`](crate::sim::schedule::Scheduler), advanced in chunks.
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

use super::driver::{DriveCycle, Driver, DriverCommand};
use super::vehicle_corner::{EnergyLedger, VehicleCorner};
use crate::control::reference::ForceReference;
use crate::error::{EmbError, Result};
use crate::io::schema::DRIVE_CHANNELS;
use crate::judder::compensation::Compensation;
use crate::judder::disc::{DiscState, Dynamometer};
use crate::judder::{Compensator, DiscMeasurement};
use crate::sim::columns::Columns;
use crate::sim::emb::Emb;
use crate::sim::rates::whole_multiple;
use crate::sim::resources::Poll;
use crate::sim::schedule::System;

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

/// Every-how-many current-loop periods each loop runs.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Every {
    compensator: u64,
    vehicle: u64,
    driver: u64,
    record: u64,
}

/// What a drive does at its sample instants, in this order when due together.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Task {
    Driver,
    Compensator,
    Control,
    Record,
    Vehicle,
}

/// A drive cycle in progress.
#[derive(Debug, Clone)]
pub struct DriveRun {
    vehicle: VehicleCorner,
    driver: Driver,
    cycle: DriveCycle,
    emb: Emb,
    disc: Dynamometer,
    compensation: Compensation,
    gate: CompensationGate,
    periods: DrivePeriods,
    every: Every,
    driver_command: DriverCommand,
    force_reference: f64,
    measured_brake_torque: f64,
}

impl DriveRun {
    /// A run from the vehicle's present state, the brake open. `disc` supplies the BTV, its
    /// force scaling, μ, rd, θd(0) and the torque- and wheel-speed-sensor noise (its wheel-speed
    /// profile is not used: the wheel comes from `vehicle`). `mu_hat` sets the uncompensated
    /// feed-forward Tb_r/(2·μ̂·rd). The controller period is the EMB unit's.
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
        for (name, value, unit) in [("gate.min_torque", gate.min_torque, "N·m"), ("gate.min_wheel_speed", gate.min_wheel_speed, "rad/s")] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(EmbError::InvalidParameter { name, value, allowed: format!("finite and ≥ 0 [{unit}]") });
            }
        }
        let base = emb.params().current_loop_period;
        let every = Every {
            compensator: whole_multiple("compensator_period", periods.compensator, base)?,
            vehicle: whole_multiple("vehicle_period", periods.vehicle, base)?,
            driver: whole_multiple("driver_period", periods.driver, base)?,
            record: whole_multiple("record_period", periods.record, base)?,
        };
        let compensation = Compensation::new(compensator, mu_hat, disc.disc_radius, emb.params().fcl_max, periods.compensator)?;
        Ok(Self {
            vehicle,
            driver,
            cycle,
            emb,
            disc,
            compensation,
            gate,
            periods,
            every,
            driver_command: DriverCommand::default(),
            force_reference: 0.0,
            measured_brake_torque: 0.0,
        })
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
        self.disc.brake_torque(disc_angle, clamp_force).0.max(0.0)
    }

    fn compensator_sample(&mut self) {
        let force = self.emb.clamp_force();
        let disc = self.disc_state();
        let sensed = self.disc.sample_disc(disc, force);
        let noise = sensed.measured_brake_torque - sensed.brake_torque;
        self.measured_brake_torque = self.brake_torque(force, disc.angle) + noise;
        let request = self.driver_command.brake_torque;
        let wanted = request >= self.gate.min_torque && sensed.measured_wheel_speed >= self.gate.min_wheel_speed;
        let measurement = DiscMeasurement { angle: disc.angle, speed: sensed.measured_wheel_speed };
        self.force_reference = self.compensation.force_reference(wanted, self.measured_brake_torque, request, &measurement);
    }
}

impl System for DriveRun {
    type Task = Task;

    fn base_period(&self) -> f64 {
        self.emb.params().current_loop_period
    }

    fn tasks(&self) -> Vec<(Task, u64)> {
        let e = self.every;
        vec![
            (Task::Driver, e.driver),
            (Task::Compensator, e.compensator),
            (Task::Control, self.emb.control_every()),
            (Task::Record, e.record),
            (Task::Vehicle, e.vehicle),
        ]
    }

    fn column_names(&self) -> &'static [&'static str] {
        &DRIVE_CHANNELS
    }

    fn rows_in(&self, periods: u64) -> u64 {
        periods / self.every.record + 1
    }

    #[inline]
    fn run_task(&mut self, task: Task, _step: u64, time: f64, out: &mut Columns) -> Result<()> {
        match task {
            Task::Driver => self.driver_command = self.driver.step(&self.cycle, time, self.vehicle.speed, self.periods.driver),
            Task::Compensator => self.compensator_sample(),
            Task::Control => self.emb.control(&ForceReference { clamp_force: self.force_reference, rate: 0.0, acceleration: 0.0 }),
            Task::Record => self.record(time, out)?,
            Task::Vehicle => {
                let torque = self.brake_torque(self.emb.clamp_force(), self.disc_state().angle);
                self.vehicle.step(self.periods.vehicle, self.driver_command.drive_torque, torque);
            }
        }
        Ok(())
    }

    #[inline]
    fn advance(&mut self, periods: u64, poll: &mut Poll<'_>) -> Result<()> {
        self.emb.advance(periods, poll)
    }

    fn record(&mut self, time: f64, out: &mut Columns) -> Result<()> {
        let s = self.emb.sample();
        let disc = self.disc_state();
        let brake_torque = self.brake_torque(s.clamp_force, disc.angle);
        let pad_torque = self.disc.pad_torque(s.clamp_force.max(0.0));
        let v = &self.vehicle;
        let flag = |on: bool| if on { 1.0 } else { 0.0 };
        out.push(&[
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
            self.emb.command(),
            s.motor_torque,
            self.emb.current(&s),
            s.voltage.unwrap_or(f64::NAN),
            flag(self.compensation.active()),
            flag(self.driver_command.brake_torque > 0.0),
        ]);
        Ok(())
    }

    fn records_at(&self, step: u64) -> bool {
        step % self.every.record == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::controller::Controller;
    use crate::control::ntoc::{BoundaryLayer, Ntoc, NtocGains, NtocLaw};
    use crate::control::switching::SwitchingPolynomial;
    use crate::control::ControlModel;
    use crate::judder::disc::{BtvScaling, FourierBtv, WheelSpeedProfile};
    use crate::drive::driver::DriverGains;
    use crate::params::EmbParams;
    use crate::plant::full::FrictionModel;
    use crate::plant::integrate::StepScheme;
    use crate::plant::open_loop::{ModelKind, Plant};
    use crate::sim::resources::never;
    use crate::sim::schedule::Scheduler;
    use crate::sim::sensors::SensorConfig;
    use crate::drive::vehicle_corner::VehicleParams;

    fn run(speeds: &[f64], initial_speed: f64) -> Scheduler<DriveRun> {
        let p = EmbParams::optimised();
        let plant = Plant::new(p, ModelKind::Full { friction: FrictionModel::Karnopp, substeps: 1, scheme: StepScheme::Auto }, &[0.0, 0.0]).unwrap();
        let model = ControlModel::new(p, 0.2, 50.0, 0.0).unwrap();
        let curve = SwitchingPolynomial::for_model(&p, p.eps, 700.0).unwrap();
        let ntoc = Ntoc::new(model, NtocGains::default(), curve, NtocLaw::Simplified, BoundaryLayer::Fixed).unwrap();
        let emb = Emb::new(plant, Controller::Ntoc(ntoc), SensorConfig::default(), 1e-3).unwrap();
        let btv = FourierBtv::new(&[15.0, 5.0, 2.0], &[0.4, -1.1, 2.0]).unwrap();
        let scaling = BtvScaling::Stiffness { reference_force: 732.28 };
        let disc = Dynamometer::new(p, btv, scaling, 0.607, 0.127, 0.0, WheelSpeedProfile::Constant { speed: 0.0 }, 0.0, 0.0, 0).unwrap();
        let vp = VehicleParams::default();
        let vehicle = VehicleCorner::new(vp, initial_speed).unwrap();
        let driver = Driver::new(DriverGains::default(), vp).unwrap();
        let cycle = DriveCycle::new(1.0, speeds).unwrap();
        Scheduler::new(DriveRun::new(vehicle, driver, cycle, emb, disc, None, CompensationGate::default(), 0.607, DrivePeriods::default()).unwrap())
    }

    #[test]
    fn a_stop_from_50_km_h_follows_the_cycle_through_the_emb() {
        // 13.9 m/s held 2 s, then −1.39 m/s² to rest, then 3 s at standstill.
        let mut speeds: Vec<f64> = vec![13.9, 13.9, 13.9];
        speeds.extend((1..=10).map(|i| 13.9 - 1.39 * i as f64));
        speeds.extend([0.0; 3]);
        let mut r = run(&speeds, 13.9);
        let out = r.chunk(15.0, &mut never()).unwrap();
        let error = |name: &str| out.column(name).unwrap().to_vec();
        let (cycle, speed) = (error("cycle_speed"), error("vehicle_speed"));
        let worst = cycle.iter().zip(&speed).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 0.3, "speed error {worst} m/s");
        assert!(r.system().vehicle().speed < 0.05);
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
        let whole = a.chunk(4.0, &mut never()).unwrap();
        let mut parts = b.chunk(1.5, &mut never()).unwrap();
        parts.extend(&b.chunk(2.5, &mut never()).unwrap());
        assert_eq!(whole, parts);
    }
}
