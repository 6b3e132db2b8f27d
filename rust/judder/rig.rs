//! The judder rig (Fig. 6.1): an EMB model, the disc on its dynamometer and (optionally) a BTV
//! compensator, a configuration of the loop engine's [`Scheduler`].
//!
//! EMB models:
//! - [`EmbModel::Linear`]: the closed-loop model (6.1)–(6.3) ([`LinearEmb`]) that the compensator
//!   is designed on; the motor torque it would take, Tm = J·θ̈ + N·k̄·θ + T̄f(θ, ω), is reported for
//!   the power columns.
//! - [`EmbModel::ClosedLoop`]: the EMB unit ([`Emb`]: a full-order or reduced plant under a
//!   clamp-force controller at its own rate, with its sensors); the compensator's Fcl_r is the
//!   controller's force reference, held between compensator samples.
//!
//! Per compensator sample: the dynamometer gives the true brake torque for the present clamp
//! force (3.27), the torque sensor adds its noise, the wheel-speed sensor its own; the
//! compensator (or, uncompensated, the feed-forward Fcl_ff = Tb_r/(2·μ̂·rd) (6.17)) sets Fcl_r.

use super::compensation::Compensation;
use super::disc::{Dynamometer, DynamometerSample};
use super::linear_emb::LinearEmb;
use super::{Compensator, DiscMeasurement};
use crate::control::reference::ForceReference;
use crate::error::{EmbError, Result};
use crate::sim::columns::Columns;
use crate::sim::emb::Emb;
use crate::sim::rates::whole_multiple;
use crate::sim::resources::Poll;
use crate::sim::schedule::{Scheduler, System};

/// Which model of the EMB the rig runs.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum EmbModel {
    Linear(LinearEmb),
    ClosedLoop(Box<Emb>),
}

/// The rig's recorded columns (SI units), one row per record instant.
///
/// `estimated_wheel_acceleration` is the α_d the compensator used (NaN when it has none or is
/// off); `brake_torque_error` e_b = Tb − Tb_r with the true torque (6.12); `mechanical_power`
/// Tm·ω [W]; `electrical_power` vq·iq [W] (NaN for models without the electrical loop);
/// `compensating` 1 while compensating, else 0.
pub const COLUMNS: [&str; 18] = [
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

/// Rig timing [s]: the compensator (and torque-sensor) period, the record period.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RigTiming {
    pub compensator_period: f64,
    pub record_period: f64,
}

/// What the rig does at its sample instants, in this order when due together.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Task {
    Compensator,
    Control,
    Record,
}

/// An EMB, a dynamometer and a compensator, advanced together.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct JudderRig {
    emb: EmbModel,
    dyno: Dynamometer,
    compensation: Compensation,
    torque_reference: f64,
    compensating: bool,
    base_period: f64,
    compensator_every: u64,
    record_every: u64,
    force_reference: f64,
    last: DynamometerSample,
}

impl JudderRig {
    /// A rig at rest at the feed-forward force for `torque_reference` [N·m]; `mu_hat` is the
    /// friction estimate of the feed-forward (the compensator has its own). The linear model runs
    /// at the compensator period; the closed-loop model at its current-loop period, of which the
    /// compensator and record periods must be whole multiples.
    pub fn new(
        emb: EmbModel,
        dyno: Dynamometer,
        compensator: Option<Compensator>,
        torque_reference: f64,
        mu_hat: f64,
        timing: RigTiming,
        compensating: bool,
    ) -> Result<Self> {
        let (params, base) = match &emb {
            EmbModel::Linear(l) => (*l.params(), timing.compensator_period),
            EmbModel::ClosedLoop(c) => (*c.params(), c.params().current_loop_period),
        };
        let compensation = Compensation::new(compensator, mu_hat, dyno.disc_radius, params.fcl_max, timing.compensator_period)?;
        compensation.check_torque_reference(torque_reference)?;
        if !(timing.compensator_period.is_finite() && timing.compensator_period > 0.0) {
            return Err(EmbError::InvalidParameter {
                name: "compensator_period",
                value: timing.compensator_period,
                allowed: "finite and > 0 [s]".into(),
            });
        }
        if let EmbModel::Linear(l) = &emb {
            if (l.period() - timing.compensator_period).abs() > 1e-9 * l.period() {
                return Err(EmbError::InvalidInput {
                    name: "compensator_period",
                    reason: format!("the linear model is discretised at {} s, the rig samples at {} s", l.period(), timing.compensator_period),
                });
            }
        }
        let compensator_every = whole_multiple("compensator_period", timing.compensator_period, base)?;
        let record_every = whole_multiple("record_period", timing.record_period, base)?;
        let force_reference = compensation.feed_forward_force(torque_reference);
        let mut rig = Self {
            emb,
            dyno,
            compensation,
            torque_reference,
            compensating: false,
            base_period: base,
            compensator_every,
            record_every,
            force_reference,
            last: DynamometerSample::default(),
        };
        rig.set_compensating(compensating)?;
        Ok(rig)
    }

    /// Change Tb_r from the next compensator sample on [N·m].
    pub fn set_torque_reference(&mut self, torque_reference: f64) -> Result<()> {
        self.compensation.check_torque_reference(torque_reference)?;
        self.torque_reference = torque_reference;
        Ok(())
    }

    /// Switch the compensator on (from a reset state) or off (Fcl_r = Fcl_ff).
    pub fn set_compensating(&mut self, on: bool) -> Result<()> {
        if on && self.compensation.compensator().is_none() {
            return Err(EmbError::InvalidInput { name: "compensating", reason: "the rig has no compensator".into() });
        }
        if on && !self.compensating {
            self.compensation.restart();
        }
        self.compensating = on;
        Ok(())
    }

    pub fn compensator(&self) -> Option<&Compensator> {
        self.compensation.compensator()
    }

    /// The compensator, to retune it between chunks (e.g. the AFC's active order).
    pub fn compensator_mut(&mut self) -> Option<&mut Compensator> {
        self.compensation.compensator_mut()
    }

    #[inline]
    fn clamp_force(&self) -> f64 {
        match &self.emb {
            EmbModel::Linear(l) => l.clamp_force(),
            EmbModel::ClosedLoop(c) => c.clamp_force(),
        }
    }

    #[inline]
    fn compensator_sample(&mut self, time: f64) {
        let force = self.clamp_force();
        self.last = self.dyno.sample(time, force);
        let disc = DiscMeasurement { angle: self.last.disc.angle, speed: self.last.measured_wheel_speed };
        self.force_reference =
            self.compensation.force_reference(self.compensating, self.last.measured_brake_torque, self.torque_reference, &disc);
    }
}

impl System for JudderRig {
    type Task = Task;

    fn base_period(&self) -> f64 {
        self.base_period
    }

    fn tasks(&self) -> Vec<(Task, u64)> {
        let mut tasks = vec![(Task::Compensator, self.compensator_every)];
        if let EmbModel::ClosedLoop(c) = &self.emb {
            tasks.push((Task::Control, c.control_every()));
        }
        tasks.push((Task::Record, self.record_every));
        tasks
    }

    fn column_names(&self) -> &'static [&'static str] {
        &COLUMNS
    }

    fn rows_in(&self, periods: u64) -> u64 {
        periods / self.record_every + 1
    }

    #[inline]
    fn run_task(&mut self, task: Task, _step: u64, time: f64, out: &mut Columns) -> Result<()> {
        match task {
            Task::Compensator => self.compensator_sample(time),
            Task::Control => {
                if let EmbModel::ClosedLoop(c) = &mut self.emb {
                    c.control(&ForceReference { clamp_force: self.force_reference, rate: 0.0, acceleration: 0.0 });
                }
            }
            Task::Record => self.record(time, out)?,
        }
        Ok(())
    }

    #[inline]
    fn advance(&mut self, periods: u64, poll: &mut Poll<'_>) -> Result<()> {
        match &mut self.emb {
            // Base period = compensator period: one exact step each.
            EmbModel::Linear(l) => {
                for _ in 0..periods {
                    l.advance(self.force_reference);
                }
                Ok(())
            }
            EmbModel::ClosedLoop(c) => c.advance(periods, poll),
        }
    }

    fn record(&mut self, time: f64, out: &mut Columns) -> Result<()> {
        let (force, theta, omega, torque, electrical) = match &self.emb {
            EmbModel::Linear(l) => (l.clamp_force(), l.motor_angle(), l.motor_speed(), l.motor_torque(self.force_reference), f64::NAN),
            EmbModel::ClosedLoop(c) => {
                let s = c.sample();
                let electrical = match (s.voltage, s.current) {
                    (Some(v), Some(i)) => v * i,
                    _ => f64::NAN,
                };
                (s.clamp_force, s.motor_angle, s.motor_speed, s.motor_torque, electrical)
            }
        };
        let disc = self.dyno.disc(time);
        let (brake_torque, variation) = self.dyno.brake_torque(disc.angle, force);
        let estimated = if self.compensating { self.compensation.wheel_acceleration() } else { f64::NAN };
        out.push(&[
            time,
            disc.angle,
            disc.speed,
            disc.acceleration,
            estimated,
            brake_torque,
            self.last.measured_brake_torque,
            self.torque_reference,
            brake_torque - self.torque_reference,
            variation,
            force,
            self.force_reference,
            theta,
            omega,
            torque,
            torque * omega,
            electrical,
            if self.compensating { 1.0 } else { 0.0 },
        ]);
        Ok(())
    }

    fn records_at(&self, step: u64) -> bool {
        step % self.record_every == 0
    }
}

/// Run a rig for `duration` seconds and return its columns (with a final row).
pub fn simulate_rig(rig: JudderRig, duration: f64) -> Result<Columns> {
    Scheduler::new(rig).simulate(duration)
}

#[cfg(test)]
mod tests {
    use super::super::corner::{closed_loop_gains, BrakeCorner};
    use super::super::disc::{BtvScaling, FourierBtv, WheelSpeedProfile};
    use super::super::lpv::{Discretisation, LpvCompensator, LpvGains};
    use super::super::linear_emb::LinearEmb;
    use super::*;
    use crate::params::EmbParams;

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
        // Floors sqrt(Σ_{k>n} a_k² / Σ a_k²) = 33.8 / 12.5 / 0 % (docs/modelling/readings.md#steady-state-floor).
        let reference = simulate_rig(rig(None, Discretisation::Tustin, 1e-3, 5.0), 20.0).unwrap();
        let window = 16_000..20_000;
        let base = ac_rms(&reference.column("brake_torque_error").unwrap()[window.clone()]);
        for method in [Discretisation::Tustin, Discretisation::TustinPrewarped] {
            for (order, floor) in [(1, 0.338), (2, 0.1255), (3, 0.0)] {
                let out = simulate_rig(rig(Some(order), method, 1e-3, 5.0), 20.0).unwrap();
                let e = &out.column("brake_torque_error").unwrap()[window.clone()];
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
        let out = simulate_rig(rig(Some(2), Discretisation::ForwardEuler, 1e-3, 5.0), 8.0).unwrap();
        let late = ac_rms(&out.column("brake_torque_error").unwrap()[7000..8000]);
        let early = ac_rms(&out.column("brake_torque_error").unwrap()[2000..3000]);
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
