//! One interface over the three plant models, and the open-loop runner that drives a plant with
//! a motor-torque-reference sequence and records a trajectory into preallocated columns.

use nalgebra::Vector2;

use super::full::{FrictionModel, FullOrderPlant, FullState, SlipScheme};
use super::reduced::{DiscreteMethod, DiscretePlant, ReducedPlant};
use super::stiffness::clamp_force;
use crate::error::{check_finite, EmbError, Result};
use crate::params::EmbParams;

/// Which model to simulate, with its numerical options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModelKind {
    /// Σemb,sim with the discrete current loop; `substeps` steps per loop period.
    Full { friction: FrictionModel, substeps: usize, scheme: SlipScheme },
    /// Σemb with SDIRK3, `substeps` steps per current-loop period.
    Reduced { substeps: usize },
    /// Σemb,d, one explicit step per torque sample.
    Discrete { method: DiscreteMethod },
}

/// What a plant reports at a sample instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantSample {
    pub motor_angle: f64,
    pub motor_speed: f64,
    pub clamp_force: f64,
    /// Motor torque actually produced (Kt·iq for the full model, the limited reference otherwise).
    pub motor_torque: f64,
    /// iq and the PI output vq computed now (full model only).
    pub current: Option<f64>,
    pub voltage: Option<f64>,
}

/// Any of the three models behind one stepping interface (enum dispatch, no allocation).
#[derive(Debug, Clone)]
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
        let pair = Vector2::new(x0[0], x0[1]);
        Ok(match model {
            ModelKind::Full { friction, substeps, scheme } => {
                let initial = FullState {
                    motor_angle: x0[0],
                    motor_speed: x0[1],
                    current: x0.get(2).copied().unwrap_or(0.0),
                    integrator: x0.get(3).copied().unwrap_or(0.0),
                };
                Plant::Full(FullOrderPlant::new(params, friction, substeps, initial)?.with_scheme(scheme))
            }
            ModelKind::Reduced { substeps } => Plant::Reduced(ReducedPlant::new(params, substeps, pair)?),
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
        match self {
            Plant::Full(p) => p.advance(torque_reference, dt),
            Plant::Reduced(p) => p.advance(torque_reference, dt),
            Plant::Discrete(p) => p.advance(torque_reference, dt),
        }
    }

    /// Hold `torque_reference` for `periods` current-loop periods (no float step check).
    pub fn advance_periods(&mut self, torque_reference: f64, periods: usize) -> Result<()> {
        match self {
            Plant::Full(p) => p.advance_periods(torque_reference, periods),
            Plant::Reduced(_) | Plant::Discrete(_) => {
                let period = self.params().current_loop_period;
                self.advance(torque_reference, periods as f64 * period)
            }
        }
    }

    /// The plant's outputs now, with the command about to be applied.
    pub fn sample(&self, torque_reference: f64) -> PlantSample {
        let limit = self.params().tm_max;
        let (theta, omega, torque, current, voltage) = match self {
            Plant::Full(p) => {
                let s = p.state();
                let kt = p.params().kt;
                (s.motor_angle, s.motor_speed, kt * s.current, Some(s.current), Some(p.voltage_for(torque_reference)))
            }
            Plant::Reduced(p) => {
                let x = p.state();
                (x[0], x[1], torque_reference.clamp(-limit, limit), None, None)
            }
            Plant::Discrete(p) => {
                let x = p.state();
                (x[0], x[1], torque_reference.clamp(-limit, limit), None, None)
            }
        };
        PlantSample {
            motor_angle: theta,
            motor_speed: omega,
            clamp_force: clamp_force(self.params(), theta),
            motor_torque: torque,
            current,
            voltage,
        }
    }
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
}

impl Trajectory {
    fn with_capacity(rows: usize, electrical: bool) -> Self {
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
    }
}

/// Drive `plant` with `torque[k]` held for `dt` each and record every sample instant.
pub fn simulate_open_loop(plant: &mut Plant, torque: &[f64], dt: f64) -> Result<Trajectory> {
    check_finite("torque", torque)?;
    if torque.is_empty() {
        return Err(EmbError::InvalidInput { name: "torque", reason: "is empty; give at least one sample".into() });
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(EmbError::InvalidInput { name: "dt", reason: format!("{dt} s; must be finite and > 0") });
    }
    let electrical = matches!(plant, Plant::Full(_));
    let mut out = Trajectory::with_capacity(torque.len() + 1, electrical);
    for (k, &tm) in torque.iter().enumerate() {
        out.push(k as f64 * dt, tm, &plant.sample(tm));
        plant.advance(tm, dt)?;
    }
    let last = torque[torque.len() - 1];
    out.push(torque.len() as f64 * dt, last, &plant.sample(last));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_n_plus_one_rows() {
        let p = EmbParams::optimised();
        let model = ModelKind::Full { friction: FrictionModel::Karnopp, substeps: 1, scheme: SlipScheme::Auto };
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
        let model = ModelKind::Reduced { substeps: 1 };
        assert!(Plant::new(p, model, &[0.0, 0.0, 0.0]).is_err());
        assert!(Plant::new(p, model, &[f64::NAN, 0.0]).is_err());
        let mut plant = Plant::new(p, model, &[0.0, 0.0]).unwrap();
        assert!(simulate_open_loop(&mut plant, &[1.0, f64::INFINITY], 1e-3).is_err());
        assert!(simulate_open_loop(&mut plant, &[], 1e-3).is_err());
        assert!(simulate_open_loop(&mut plant, &[1.0], -1e-3).is_err());
    }
}
