//! The multi-rate closed loop (Fig. 5.11 on the test rig): the plant's current loop at its
//! period (200 µs), the clamp-force controller every `control_every` periods, the force
//! reference sampled every `reference_every` periods, all held between updates (zero-order hold),
//! and the state recorded every `record_every` periods.
//!
//! A [`ClosedLoop`] can be advanced in chunks (`run` appends to caller-owned columns), so long
//! runs stream to a sink with bounded memory.

use crate::control::controller::Controller;
use crate::control::{ClampForceController, Measurement};
use crate::error::{EmbError, Result};
use crate::plant::open_loop::Plant;
use crate::control::reference::{ForceReference, ReferenceProfile};
use crate::sim::resources::{check_rows, never, Poll, POLL_EVERY};
use crate::sim::sensors::{SensorConfig, Sensors};

/// Loop rates as integer multiples of the current-loop period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoopTiming {
    pub control_every: usize,
    pub reference_every: usize,
    pub record_every: usize,
}

impl LoopTiming {
    /// Rates from periods [s]; each must be a whole number of current-loop periods.
    pub fn from_periods(base: f64, control: f64, reference: f64, record: f64) -> Result<Self> {
        let multiple = |name: &'static str, period: f64| -> Result<usize> {
            let n = (period / base).round();
            if !(period.is_finite() && n >= 1.0 && (n * base - period).abs() <= 1e-9 * period) {
                return Err(EmbError::InvalidInput {
                    name,
                    reason: format!("{period} s is not a whole multiple (≥ 1) of the current-loop period {base} s"),
                });
            }
            Ok(n as usize)
        };
        Ok(Self {
            control_every: multiple("control_period", control)?,
            reference_every: multiple("reference_period", reference)?,
            record_every: multiple("record_period", record)?,
        })
    }
}

/// Recorded closed-loop columns, one row per record instant.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClosedLoopColumns {
    pub time: Vec<f64>,
    pub clamp_force_reference: Vec<f64>,
    pub clamp_force: Vec<f64>,
    pub measured_clamp_force: Vec<f64>,
    pub motor_angle: Vec<f64>,
    pub motor_speed: Vec<f64>,
    pub measured_motor_speed: Vec<f64>,
    pub torque_reference: Vec<f64>,
    pub motor_torque: Vec<f64>,
    pub current: Vec<f64>,
    pub voltage: Vec<f64>,
}

impl ClosedLoopColumns {
    pub fn with_capacity(rows: usize) -> Self {
        let c = || Vec::with_capacity(rows);
        Self {
            time: c(),
            clamp_force_reference: c(),
            clamp_force: c(),
            measured_clamp_force: c(),
            motor_angle: c(),
            motor_speed: c(),
            measured_motor_speed: c(),
            torque_reference: c(),
            motor_torque: c(),
            current: c(),
            voltage: c(),
        }
    }

    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// The columns by name, in the order of [`crate::io::schema::CHANNELS`].
    pub fn channels(&self) -> [(&'static str, &Vec<f64>); 11] {
        [
            ("time", &self.time),
            ("clamp_force_reference", &self.clamp_force_reference),
            ("clamp_force", &self.clamp_force),
            ("measured_clamp_force", &self.measured_clamp_force),
            ("motor_angle", &self.motor_angle),
            ("motor_speed", &self.motor_speed),
            ("measured_motor_speed", &self.measured_motor_speed),
            ("torque_reference", &self.torque_reference),
            ("motor_torque", &self.motor_torque),
            ("current", &self.current),
            ("voltage", &self.voltage),
        ]
    }

    /// [`Self::channels`], consumed.
    pub fn into_named(self) -> [(&'static str, Vec<f64>); 11] {
        let ClosedLoopColumns {
            time,
            clamp_force_reference,
            clamp_force,
            measured_clamp_force,
            motor_angle,
            motor_speed,
            measured_motor_speed,
            torque_reference,
            motor_torque,
            current,
            voltage,
        } = self;
        [
            ("time", time),
            ("clamp_force_reference", clamp_force_reference),
            ("clamp_force", clamp_force),
            ("measured_clamp_force", measured_clamp_force),
            ("motor_angle", motor_angle),
            ("motor_speed", motor_speed),
            ("measured_motor_speed", measured_motor_speed),
            ("torque_reference", torque_reference),
            ("motor_torque", motor_torque),
            ("current", current),
            ("voltage", voltage),
        ]
    }

    /// [`Self::channels`], mutable.
    pub fn channels_mut(&mut self) -> [(&'static str, &mut Vec<f64>); 11] {
        [
            ("time", &mut self.time),
            ("clamp_force_reference", &mut self.clamp_force_reference),
            ("clamp_force", &mut self.clamp_force),
            ("measured_clamp_force", &mut self.measured_clamp_force),
            ("motor_angle", &mut self.motor_angle),
            ("motor_speed", &mut self.motor_speed),
            ("measured_motor_speed", &mut self.measured_motor_speed),
            ("torque_reference", &mut self.torque_reference),
            ("motor_torque", &mut self.motor_torque),
            ("current", &mut self.current),
            ("voltage", &mut self.voltage),
        ]
    }

    /// Empty every column, keeping the allocations.
    pub fn clear(&mut self) {
        for (_, column) in self.channels_mut() {
            column.clear();
        }
    }

    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
}

/// A plant, a controller, a reference and sensors, advanced together.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    plant: Plant,
    controller: Controller,
    reference: ReferenceProfile,
    sensors: Sensors,
    timing: LoopTiming,
    period: f64,
    step: u64,
    held_reference: ForceReference,
    measurement: Measurement,
    command: f64,
}

impl ClosedLoop {
    pub fn new(
        plant: Plant,
        controller: Controller,
        reference: ReferenceProfile,
        sensors: SensorConfig,
        timing: LoopTiming,
    ) -> Result<Self> {
        let params = *plant.params();
        reference.validate(params.fcl_max)?;
        let period = params.current_loop_period;
        let sensors = Sensors::new(sensors, period * timing.control_every as f64)?;
        Ok(Self {
            plant,
            controller,
            reference,
            sensors,
            timing,
            period,
            step: 0,
            held_reference: ForceReference::default(),
            measurement: Measurement::default(),
            command: 0.0,
        })
    }

    pub fn time(&self) -> f64 {
        self.step as f64 * self.period
    }

    /// Number of current-loop periods in `duration` (which must be a whole number of them).
    pub fn periods_in(&self, duration: f64) -> Result<u64> {
        crate::plant::full::periods_in(duration, self.period)
            .map(|n| n as u64)
            .map_err(|e| match e {
                EmbError::InvalidInput { reason, .. } => EmbError::InvalidInput { name: "duration", reason },
                other => other,
            })
    }

    /// Advance `periods` current-loop periods, appending a row at every record instant.
    pub fn run(&mut self, periods: u64, out: &mut ClosedLoopColumns) -> Result<()> {
        self.run_polled(periods, out, &mut never())
    }

    /// Rows of columns `periods` more periods record (the capacity a chunk needs), checked
    /// against the memory available.
    pub fn rows_for(&self, periods: u64) -> Result<usize> {
        check_rows("duration", periods / self.timing.record_every as u64 + 1, 8 * 11)
    }

    /// [`Self::run`], calling `poll` every [`POLL_EVERY`] periods.
    pub fn run_polled(&mut self, periods: u64, out: &mut ClosedLoopColumns, poll: &mut Poll<'_>) -> Result<()> {
        let t = self.timing;
        let (reference, control, record) = (t.reference_every as u64, t.control_every as u64, t.record_every as u64);
        let end = self.step + periods;
        while self.step < end {
            let k = self.step;
            let time = self.time();
            if k % reference == 0 {
                self.held_reference = self.reference.at(time);
            }
            if k % control == 0 {
                let s = self.plant.sample(self.command);
                self.measurement = self.sensors.measure(s.motor_angle, s.motor_speed, s.clamp_force);
                self.command = self.controller.step(&self.measurement, &self.held_reference);
            }
            if k % record == 0 {
                let s = self.plant.sample(self.command);
                if !(s.motor_angle.is_finite() && s.motor_speed.is_finite()) {
                    return Err(EmbError::Integration { time, reason: "the state left the finite numbers".into() });
                }
                self.record(time, out);
            }
            // Hold the command up to the next update of any of the three rates.
            let until_next = [reference, control, record].iter().map(|every| every - k % every).min().unwrap_or(1);
            let block = until_next.min(end - k);
            self.plant.advance_periods_polled(self.command, block as usize, poll)?;
            if self.step / POLL_EVERY != (self.step + block) / POLL_EVERY {
                poll()?;
            }
            self.step += block;
        }
        Ok(())
    }

    /// Append the present state as a row (used at record instants and for a final row).
    pub fn record(&self, time: f64, out: &mut ClosedLoopColumns) {
        let s = self.plant.sample(self.command);
        out.time.push(time);
        out.clamp_force_reference.push(self.held_reference.clamp_force);
        out.clamp_force.push(s.clamp_force);
        out.measured_clamp_force.push(self.measurement.clamp_force);
        out.motor_angle.push(s.motor_angle);
        out.motor_speed.push(s.motor_speed);
        out.measured_motor_speed.push(self.measurement.motor_speed);
        out.torque_reference.push(self.command);
        out.motor_torque.push(s.motor_torque);
        out.current.push(s.current.unwrap_or(s.motor_torque / self.plant.params().kt));
        out.voltage.push(s.voltage.unwrap_or(f64::NAN));
    }

    pub fn reset_controller(&mut self) {
        self.controller.reset();
        self.sensors.reset();
    }
}

/// Run a closed loop for `duration` seconds and return its columns.
pub fn simulate_closed_loop(closed_loop: &mut ClosedLoop, duration: f64) -> Result<ClosedLoopColumns> {
    let periods = closed_loop.periods_in(duration)?;
    let mut out = ClosedLoopColumns::with_capacity(closed_loop.rows_for(periods)?);
    closed_loop.run(periods, &mut out)?;
    if periods % closed_loop.timing.record_every as u64 == 0 {
        closed_loop.record(closed_loop.time(), &mut out);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::ntoc::{BoundaryLayer, Ntoc, NtocGains, NtocLaw};
    use crate::control::switching::SwitchingPolynomial;
    use crate::control::ControlModel;
    use crate::params::EmbParams;
    use crate::plant::full::{FrictionModel, SlipScheme};
    use crate::plant::open_loop::ModelKind;

    fn ntoc_loop(target: f64) -> ClosedLoop {
        let p = EmbParams::optimised();
        let plant = Plant::new(p, ModelKind::Full { friction: FrictionModel::Karnopp, substeps: 1, scheme: SlipScheme::Auto }, &[0.0, 0.0]).unwrap();
        let model = ControlModel::new(p, 0.2, 50.0, 0.0).unwrap();
        let curve = SwitchingPolynomial::for_model(&p, p.eps, 700.0).unwrap();
        let ntoc = Ntoc::new(model, NtocGains::default(), curve, NtocLaw::Simplified, BoundaryLayer::Fixed).unwrap();
        let reference = ReferenceProfile::Step { initial: 0.0, target, at: 0.0 };
        let timing = LoopTiming::from_periods(p.current_loop_period, 1e-3, 1e-3, 1e-3).unwrap();
        ClosedLoop::new(plant, Controller::Ntoc(ntoc), reference, SensorConfig::default(), timing).unwrap()
    }

    #[test]
    fn ntoc_reaches_a_20_kn_step_without_exceeding_limits() {
        let mut cl = ntoc_loop(20e3);
        let out = simulate_closed_loop(&mut cl, 0.3).unwrap();
        assert_eq!(out.len(), 301);
        let last = *out.clamp_force.last().unwrap();
        assert!((last - 20e3).abs() < 0.02 * 20e3, "{last}");
        assert!(out.torque_reference.iter().all(|t| t.abs() <= 3.0));
        assert!(out.voltage.iter().all(|v| v.abs() <= 42.0));
        let peak = out.clamp_force.iter().cloned().fold(0.0, f64::max);
        assert!(peak < 20e3 * 1.03, "overshoot {peak}");
    }

    #[test]
    fn chunks_equal_one_run() {
        let mut a = ntoc_loop(5e3);
        let mut b = ntoc_loop(5e3);
        let whole = simulate_closed_loop(&mut a, 0.1).unwrap();
        let mut chunked = ClosedLoopColumns::default();
        b.run(200, &mut chunked).unwrap();
        b.run(300, &mut chunked).unwrap();
        assert_eq!(whole.clamp_force[..100], chunked.clamp_force[..100]);
    }

    #[test]
    fn rates_must_be_whole_multiples() {
        assert!(LoopTiming::from_periods(2e-4, 1e-3, 8e-3, 1e-3).is_ok());
        let err = LoopTiming::from_periods(2e-4, 3e-4, 8e-3, 1e-3).unwrap_err();
        assert!(err.to_string().contains("control_period"));
    }
}
