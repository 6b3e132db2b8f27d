//! The closed loop on the test rig (Fig. 5.11): the EMB unit ([`Emb`]: the plant's current loop
//! at its period, 200 µs, the clamp-force controller every `control_every` periods) under a force
//! reference sampled every `reference_every` periods, all held between updates (zero-order hold),
//! the state recorded every `record_every` periods. A configuration of the [`Scheduler`].

use super::emb::Emb;
use super::rates::whole_multiple;
use super::resources::Poll;
use super::schedule::{Scheduler, System};
use super::sensors::SensorConfig;
use super::columns::Columns;
use crate::control::controller::Controller;
use crate::control::reference::{ForceReference, ReferenceProfile};
use crate::error::{EmbError, Result};
use crate::io::schema::CHANNELS;
use crate::plant::open_loop::{Plant, PlantSample};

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
        Ok(Self {
            control_every: whole_multiple("control_period", control, base)? as usize,
            reference_every: whole_multiple("reference_period", reference, base)? as usize,
            record_every: whole_multiple("record_period", record, base)? as usize,
        })
    }
}

/// What the closed loop does at its sample instants, in this order when due together.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Task {
    Reference,
    Control,
    Record,
}

/// The EMB unit under a reference profile.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    emb: Emb,
    reference: ReferenceProfile,
    timing: LoopTiming,
    held_reference: ForceReference,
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
        let control_period = params.current_loop_period * timing.control_every as f64;
        let emb = Emb::new(plant, controller, sensors, control_period)?;
        Ok(Self { emb, reference, timing, held_reference: ForceReference::default() })
    }

    /// Append the row of plant sample `s`, taken at `time`.
    #[inline]
    fn push_row(&self, time: f64, s: &PlantSample, out: &mut Columns) {
        let m = self.emb.measurement();
        out.push(&[
            time,
            self.held_reference.clamp_force,
            s.clamp_force,
            m.clamp_force,
            s.motor_angle,
            s.motor_speed,
            m.motor_speed,
            self.emb.command(),
            s.motor_torque,
            self.emb.current(s),
            s.voltage.unwrap_or(f64::NAN),
        ]);
    }
}

impl System for ClosedLoop {
    type Task = Task;

    fn base_period(&self) -> f64 {
        self.emb.params().current_loop_period
    }

    fn tasks(&self) -> Vec<(Task, u64)> {
        let t = self.timing;
        vec![(Task::Reference, t.reference_every as u64), (Task::Control, t.control_every as u64), (Task::Record, t.record_every as u64)]
    }

    fn column_names(&self) -> &'static [&'static str] {
        &CHANNELS
    }

    fn rows_in(&self, periods: u64) -> u64 {
        periods / self.timing.record_every as u64 + 1
    }

    #[inline]
    fn run_task(&mut self, task: Task, _step: u64, time: f64, out: &mut Columns) -> Result<()> {
        match task {
            Task::Reference => self.held_reference = self.reference.at(time),
            Task::Control => self.emb.control(&self.held_reference),
            Task::Record => {
                let s = self.emb.sample();
                if !(s.motor_angle.is_finite() && s.motor_speed.is_finite()) {
                    return Err(EmbError::Integration { time, reason: "the state left the finite numbers".into() });
                }
                self.push_row(time, &s, out);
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
        self.push_row(time, &s, out);
        Ok(())
    }

    fn records_at(&self, step: u64) -> bool {
        step % self.timing.record_every as u64 == 0
    }
}

/// Run a closed loop for `duration` seconds and return its columns.
pub fn simulate_closed_loop(closed_loop: ClosedLoop, duration: f64) -> Result<Columns> {
    Scheduler::new(closed_loop).simulate(duration)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::resources::never;
    use crate::control::ntoc::{BoundaryLayer, Ntoc, NtocGains, NtocLaw};
    use crate::control::switching::SwitchingPolynomial;
    use crate::control::ControlModel;
    use crate::params::EmbParams;
    use crate::plant::full::FrictionModel;
    use crate::plant::integrate::StepScheme;
    use crate::plant::open_loop::ModelKind;

    fn ntoc_loop(target: f64) -> ClosedLoop {
        let p = EmbParams::optimised();
        let plant = Plant::new(p, ModelKind::Full { friction: FrictionModel::Karnopp, substeps: 1, scheme: StepScheme::Auto }, &[0.0, 0.0]).unwrap();
        let model = ControlModel::new(p, 0.2, 50.0, 0.0).unwrap();
        let curve = SwitchingPolynomial::for_model(&p, p.eps, 700.0).unwrap();
        let ntoc = Ntoc::new(model, NtocGains::default(), curve, NtocLaw::Simplified, BoundaryLayer::Fixed).unwrap();
        let reference = ReferenceProfile::Step { initial: 0.0, target, at: 0.0 };
        let timing = LoopTiming::from_periods(p.current_loop_period, 1e-3, 1e-3, 1e-3).unwrap();
        ClosedLoop::new(plant, Controller::Ntoc(ntoc), reference, SensorConfig::default(), timing).unwrap()
    }

    #[test]
    fn ntoc_reaches_a_20_kn_step_without_exceeding_limits() {
        let out = simulate_closed_loop(ntoc_loop(20e3), 0.3).unwrap();
        assert_eq!(out.len(), 301);
        let force = out.column("clamp_force").unwrap();
        let last = *force.last().unwrap();
        assert!((last - 20e3).abs() < 0.02 * 20e3, "{last}");
        assert!(out.column("torque_reference").unwrap().iter().all(|t| t.abs() <= 3.0));
        assert!(out.column("voltage").unwrap().iter().all(|v| v.abs() <= 42.0));
        let peak = force.iter().cloned().fold(0.0, f64::max);
        assert!(peak < 20e3 * 1.03, "overshoot {peak}");
    }

    #[test]
    fn chunks_equal_one_run() {
        let whole = simulate_closed_loop(ntoc_loop(5e3), 0.1).unwrap();
        let mut b = Scheduler::new(ntoc_loop(5e3));
        let mut chunked = b.chunk(0.04, &mut never()).unwrap();
        chunked.extend(&b.chunk(0.06, &mut never()).unwrap());
        assert_eq!(chunked.len(), 100);
        assert_eq!(whole.column("clamp_force").unwrap()[..100], *chunked.column("clamp_force").unwrap());
    }

    #[test]
    fn rates_must_be_whole_multiples() {
        assert!(LoopTiming::from_periods(2e-4, 1e-3, 8e-3, 1e-3).is_ok());
        let err = LoopTiming::from_periods(2e-4, 3e-4, 8e-3, 1e-3).unwrap_err();
        assert!(err.to_string().contains("control_period"));
    }
}
