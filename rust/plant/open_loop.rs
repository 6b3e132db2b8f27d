//! One interface over the three plant models, and the open-loop runner that drives a plant with
//! a motor-torque-reference sequence and records a trajectory into preallocated columns.

use nalgebra::Vector2;

use super::full::{periods_in, FrictionModel, FullOrderPlant, FullState};
use super::integrate::StepScheme;
use super::reduced::{DiscreteMethod, DiscretePlant, ReducedPlant};
use super::stiffness::{clamp_force, motor_angle};
use crate::error::{check_finite, EmbError, Result};
use crate::params::EmbParams;
use crate::sim::resources::{check_rows, never, Poll, POLL_EVERY};

/// Which model to simulate, with its numerical options.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ModelKind {
    /// Σemb,sim with the discrete current loop; `substeps` steps per loop period.
    Full { friction: FrictionModel, substeps: usize, scheme: StepScheme },
    /// Σemb, `substeps` steps per current-loop period or steps of at most `max_step` [s].
    Reduced { substeps: usize, max_step: Option<f64>, scheme: StepScheme },
    /// Σemb,d, one explicit step per torque sample.
    Discrete { method: DiscreteMethod },
}

/// What a plant reports at a sample instant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlantSample {
    pub motor_angle: f64,
    pub motor_speed: f64,
    pub clamp_force: f64,
    /// Motor torque actually produced (Kt·iq for the full model, the limited reference otherwise).
    pub motor_torque: f64,
    /// iq and the PI output vq computed now (full model only).
    pub current: Option<f64>,
    pub voltage: Option<f64>,
    /// z, the LuGre bristle deflection [rad] (plants with LuGre friction only).
    pub bristle: Option<f64>,
}

/// Any of the three models behind one stepping interface (enum dispatch, no allocation).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum Plant {
    Full(FullOrderPlant),
    Reduced(ReducedPlant),
    Discrete(DiscretePlant),
}

impl Plant {
    /// Build a plant; `x0` is [θ, ω] or, for the full model, [θ, ω, iq, e0].
    pub fn new(params: EmbParams, model: ModelKind, x0: &[f64]) -> Result<Self> {
        check_finite("x0", x0)?;
        let full_len = matches!(model, ModelKind::Full { .. });
        let ok_len = x0.len() == 2 || (full_len && x0.len() == 4);
        if !ok_len {
            let allowed = if full_len { "2 ([θ, ω]) or 4 ([θ, ω, iq, e0])" } else { "2 ([θ, ω])" };
            return Err(EmbError::InvalidInput {
                name: "x0",
                reason: format!("has {} elements; allowed {allowed}", x0.len()),
            });
        }
        check_envelope(&params, x0)?;
        let pair = Vector2::new(x0[0], x0[1]);
        Ok(match model {
            ModelKind::Full { friction, substeps, scheme } => {
                let initial = FullState {
                    motor_angle: x0[0],
                    motor_speed: x0[1],
                    current: x0.get(2).copied().unwrap_or(0.0),
                    integrator: x0.get(3).copied().unwrap_or(0.0),
                    bristle: 0.0,
                };
                Plant::Full(FullOrderPlant::new(params, friction, substeps, initial)?.with_scheme(scheme))
            }
            ModelKind::Reduced { substeps, max_step, scheme } => Plant::Reduced(ReducedPlant::new(params, substeps, max_step, scheme, pair)?),
            ModelKind::Discrete { method } => Plant::Discrete(DiscretePlant::new(params, method, pair)?),
        })
    }

    pub fn params(&self) -> &EmbParams {
        match self {
            Plant::Full(p) => p.params(),
            Plant::Reduced(p) => p.params(),
            Plant::Discrete(p) => p.params(),
        }
    }

    /// Hold `torque_reference` for `dt` seconds.
    pub fn advance(&mut self, torque_reference: f64, dt: f64) -> Result<()> {
        self.advance_polled(torque_reference, dt, &mut never())
    }

    /// [`Self::advance`], calling `poll` every [`POLL_EVERY`] steps.
    pub fn advance_polled(&mut self, torque_reference: f64, dt: f64, poll: &mut Poll<'_>) -> Result<()> {
        match self {
            Plant::Full(p) => {
                if !torque_reference.is_finite() {
                    return Err(EmbError::InvalidInput { name: "torque", reason: format!("{torque_reference} is not finite") });
                }
                let periods = periods_in(dt, p.params().current_loop_period)?;
                p.advance_periods_polled(torque_reference, periods, poll)
            }
            Plant::Reduced(p) => p.advance_polled(torque_reference, dt, poll),
            Plant::Discrete(p) => p.advance(torque_reference, dt),
        }
    }

    /// Hold `torque_reference` for `periods` current-loop periods (no float step check).
    pub fn advance_periods(&mut self, torque_reference: f64, periods: usize) -> Result<()> {
        self.advance_periods_polled(torque_reference, periods, &mut never())
    }

    /// [`Self::advance_periods`], calling `poll` every [`POLL_EVERY`] steps.
    pub fn advance_periods_polled(&mut self, torque_reference: f64, periods: usize, poll: &mut Poll<'_>) -> Result<()> {
        match self {
            Plant::Full(p) => p.advance_periods_polled(torque_reference, periods, poll),
            Plant::Reduced(_) | Plant::Discrete(_) => {
                let period = self.params().current_loop_period;
                self.advance_polled(torque_reference, periods as f64 * period, poll)
            }
        }
    }

    /// Hold the amplifier voltage `voltage` for `periods` current-loop periods, the current loop
    /// off (the full-order model only: the others have no armature).
    pub fn advance_periods_voltage(&mut self, voltage: f64, periods: usize) -> Result<()> {
        match self {
            Plant::Full(p) => p.advance_periods_voltage(voltage, periods),
            _ => Err(EmbError::Unsupported { name: "model", reason: "a voltage input needs the full-order model (its armature)".into() }),
        }
    }

    /// θ [rad], ω [rad/s] and Fcl(θ) [N] now, as in [`Self::sample`] but without the current
    /// loop's output (what the sensors read).
    #[inline]
    pub fn mechanics(&self) -> (f64, f64, f64) {
        let (theta, omega) = match self {
            Plant::Full(p) => {
                let s = p.state();
                (s.motor_angle, s.motor_speed)
            }
            Plant::Reduced(p) => {
                let x = p.state();
                (x[0], x[1])
            }
            Plant::Discrete(p) => {
                let x = p.state();
                (x[0], x[1])
            }
        };
        (theta, omega, clamp_force(self.params(), theta))
    }

    /// The plant's outputs now, with the command about to be applied.
    pub fn sample(&self, torque_reference: f64) -> PlantSample {
        let limit = self.params().tm_max;
        let (theta, omega, torque, current, voltage, bristle) = match self {
            Plant::Full(p) => {
                let s = p.state();
                let kt = p.params().kt;
                (s.motor_angle, s.motor_speed, kt * s.current, Some(s.current), Some(p.voltage_for(torque_reference)), s.bristle)
            }
            Plant::Reduced(p) => {
                let x = p.state();
                (x[0], x[1], torque_reference.clamp(-limit, limit), None, None, p.bristle())
            }
            Plant::Discrete(p) => {
                let x = p.state();
                (x[0], x[1], torque_reference.clamp(-limit, limit), None, None, 0.0)
            }
        };
        PlantSample {
            motor_angle: theta,
            motor_speed: omega,
            clamp_force: clamp_force(self.params(), theta),
            motor_torque: torque,
            current,
            voltage,
            bristle: self.params().friction.is_lugre().then_some(bristle),
        }
    }
}

/// Deepest air gap an initial state may start from [rad].
const MAX_AIR_GAP: f64 = 100.0;

/// The initial states the models are defined for: θ from a [`MAX_AIR_GAP`] air gap up to the
/// angle of Fcl_max, |ω| up to the no-load speed at full voltage, vq_max/Kb.
fn check_envelope(p: &EmbParams, x0: &[f64]) -> Result<()> {
    p.validate()?;
    let top = motor_angle(p, p.fcl_max)?;
    if !(-MAX_AIR_GAP..=top * (1.0 + 1e-9)).contains(&x0[0]) {
        return Err(EmbError::OutOfRange {
            name: "x0 (motor_angle)",
            value: x0[0],
            allowed: format!(
                "[-{MAX_AIR_GAP}, {top:.4}] rad: from a {MAX_AIR_GAP} rad air gap to the angle of Fcl_max = {} N",
                p.fcl_max
            ),
        });
    }
    let no_load = p.vq_max / p.kb;
    if x0[1].abs() > no_load {
        return Err(EmbError::OutOfRange {
            name: "x0 (motor_speed)",
            value: x0[1],
            allowed: format!("[-{no_load:.0}, {no_load:.0}] rad/s, the no-load speed at vq_max"),
        });
    }
    Ok(())
}

/// Recorded open-loop trajectory: n + 1 rows at t = 0, dt, …, n·dt.
///
/// Row k holds the state at t_k and the command computed there (`torque_reference[k]` is the
/// sample held over [t_k, t_k+1); the last row repeats the last sample).
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    pub time: Vec<f64>,
    pub motor_angle: Vec<f64>,
    pub motor_speed: Vec<f64>,
    pub clamp_force: Vec<f64>,
    pub motor_torque: Vec<f64>,
    pub torque_reference: Vec<f64>,
    pub current: Option<Vec<f64>>,
    pub voltage: Option<Vec<f64>>,
    /// z [rad] (LuGre friction only).
    pub bristle: Option<Vec<f64>>,
}

impl Trajectory {
    fn with_capacity(rows: usize, electrical: bool, bristle: bool) -> Self {
        let column = || Vec::with_capacity(rows);
        Self {
            time: column(),
            motor_angle: column(),
            motor_speed: column(),
            clamp_force: column(),
            motor_torque: column(),
            torque_reference: column(),
            current: electrical.then(column),
            voltage: electrical.then(column),
            bristle: bristle.then(column),
        }
    }

    fn push(&mut self, time: f64, reference: f64, s: &PlantSample) {
        self.time.push(time);
        self.motor_angle.push(s.motor_angle);
        self.motor_speed.push(s.motor_speed);
        self.clamp_force.push(s.clamp_force);
        self.motor_torque.push(s.motor_torque);
        self.torque_reference.push(reference);
        if let (Some(c), Some(v)) = (self.current.as_mut(), s.current) {
            c.push(v);
        }
        if let (Some(c), Some(v)) = (self.voltage.as_mut(), s.voltage) {
            c.push(v);
        }
        if let (Some(c), Some(v)) = (self.bristle.as_mut(), s.bristle) {
            c.push(v);
        }
    }
}

/// Drive `plant` with `torque[k]` held for `dt` each and record every sample instant.
pub fn simulate_open_loop(plant: &mut Plant, torque: &[f64], dt: f64) -> Result<Trajectory> {
    simulate_open_loop_polled(plant, torque, dt, &mut never())
}

/// [`simulate_open_loop`], calling `poll` between units of work; a state that leaves the
/// finite numbers (an unstable explicit step) is an error, never a NaN row.
pub fn simulate_open_loop_polled(plant: &mut Plant, torque: &[f64], dt: f64, poll: &mut Poll<'_>) -> Result<Trajectory> {
    check_finite("torque", torque)?;
    if torque.is_empty() {
        return Err(EmbError::InvalidInput { name: "torque", reason: "is empty; give at least one sample".into() });
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(EmbError::InvalidInput { name: "dt", reason: format!("{dt} s; must be finite and > 0") });
    }
    let electrical = matches!(plant, Plant::Full(_));
    let bristle = plant.params().friction.is_lugre();
    let columns: u64 = 6 + (if electrical { 2 } else { 0 }) + u64::from(bristle);
    let rows = check_rows("torque", torque.len() as u64 + 1, 8 * columns)?;
    let mut out = Trajectory::with_capacity(rows, electrical, bristle);
    for (k, &tm) in torque.iter().enumerate() {
        out.push(k as f64 * dt, tm, &finite_sample(plant.sample(tm), k as f64 * dt)?);
        plant.advance_polled(tm, dt, poll)?;
        if (k as u64 + 1) % POLL_EVERY == 0 {
            poll()?;
        }
    }
    let last = torque[torque.len() - 1];
    let end = torque.len() as f64 * dt;
    out.push(end, last, &finite_sample(plant.sample(last), end)?);
    Ok(out)
}

/// `sample`, or an integration error if its state is not finite.
pub fn finite_sample(sample: PlantSample, time: f64) -> Result<PlantSample> {
    if sample.motor_angle.is_finite() && sample.motor_speed.is_finite() && sample.current.is_none_or(f64::is_finite) {
        return Ok(sample);
    }
    Err(EmbError::Integration {
        time,
        reason: "the state left the finite numbers (an explicit step too long for the model's dynamics?)".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_n_plus_one_rows() {
        let p = EmbParams::optimised();
        let model = ModelKind::Full { friction: FrictionModel::Karnopp, substeps: 1, scheme: StepScheme::Auto };
        let mut plant = Plant::new(p, model, &[0.0, 0.0]).unwrap();
        let t = simulate_open_loop(&mut plant, &[1.0; 10], 1e-3).unwrap();
        assert_eq!(t.time.len(), 11);
        assert_eq!(t.voltage.as_ref().unwrap().len(), 11);
        assert!((t.time[10] - 0.01).abs() < 1e-15);
        assert!(t.clamp_force[10] > 0.0);
    }

    #[test]
    fn rejects_bad_inputs() {
        let p = EmbParams::optimised();
        let model = ModelKind::Reduced { substeps: 1, max_step: None, scheme: StepScheme::Auto };
        assert!(Plant::new(p, model, &[0.0, 0.0, 0.0]).is_err());
        assert!(Plant::new(p, model, &[f64::NAN, 0.0]).is_err());
        let mut plant = Plant::new(p, model, &[0.0, 0.0]).unwrap();
        assert!(simulate_open_loop(&mut plant, &[1.0, f64::INFINITY], 1e-3).is_err());
        assert!(simulate_open_loop(&mut plant, &[], 1e-3).is_err());
        assert!(simulate_open_loop(&mut plant, &[1.0], -1e-3).is_err());
        for x0 in [[1e6, 0.0], [0.0, 1e12], [1000.0, 0.0], [-1e3, 0.0]] {
            assert!(matches!(Plant::new(p, model, &x0), Err(EmbError::OutOfRange { .. })), "{x0:?}");
        }
    }

    #[test]
    fn an_unstable_step_is_an_error_not_nan() {
        let p = EmbParams::optimised();
        let mut plant = Plant::new(p, ModelKind::Discrete { method: DiscreteMethod::Euler }, &[5.0, 0.0]).unwrap();
        let error = simulate_open_loop(&mut plant, &[3.0; 50], 1.0).unwrap_err();
        assert!(matches!(error, EmbError::Integration { .. }), "{error}");
    }

    #[test]
    fn a_poll_stops_a_long_hold() {
        let p = EmbParams::optimised();
        let model = ModelKind::Full { friction: FrictionModel::Karnopp, substeps: 1, scheme: StepScheme::Auto };
        let mut plant = Plant::new(p, model, &[0.0, 0.0]).unwrap();
        let mut calls = 0;
        let mut poll = || {
            calls += 1;
            if calls == 3 {
                Err(EmbError::Interrupted)
            } else {
                Ok(())
            }
        };
        let error = simulate_open_loop_polled(&mut plant, &[1.0; 3], 1e9, &mut poll).unwrap_err();
        assert_eq!(error, EmbError::Interrupted);
    }
}
