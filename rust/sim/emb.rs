//! The EMB unit every loop runs: the plant with its current loop, a clamp-force controller at its
//! own rate and the sensors it reads, the controller's command held between its samples.

use super::rates::whole_multiple;
use super::resources::Poll;
use super::sensors::{SensorConfig, Sensors};
use crate::control::controller::Controller;
use crate::control::reference::ForceReference;
use crate::control::{ClampForceController, Measurement};
use crate::error::{EmbError, Result};
use crate::params::EmbParams;
use crate::plant::open_loop::{ModelKind, Plant, PlantSample};
use crate::plant::stiffness::motor_angle;

/// A plant under a clamp-force controller, with its sensors.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Emb {
    plant: Plant,
    controller: Controller,
    sensors: Sensors,
    control_every: u64,
    measurement: Measurement,
    command: f64,
}

impl Emb {
    /// The controller samples every `control_period` [s], a whole multiple of the plant's
    /// current-loop period; the sensors differentiate over the same period.
    pub fn new(plant: Plant, controller: Controller, sensors: SensorConfig, control_period: f64) -> Result<Self> {
        let control_every = whole_multiple("control_period", control_period, plant.params().current_loop_period)?;
        let sensors = Sensors::new(sensors, control_period)?;
        Ok(Self { plant, controller, sensors, control_every, measurement: Measurement::default(), command: 0.0 })
    }

    /// A plant of `kind` at rest holding `clamp_force` [N], its current loop settled (iq = N·F/Kt).
    pub fn plant_holding(params: EmbParams, kind: ModelKind, clamp_force: f64) -> Result<Plant> {
        if !(clamp_force.is_finite() && clamp_force > 0.0 && clamp_force <= params.fcl_max) {
            return Err(EmbError::InvalidParameter {
                name: "clamp_force",
                value: clamp_force,
                allowed: format!("finite, > 0 and ≤ Fcl_max = {} [N]", params.fcl_max),
            });
        }
        let theta = motor_angle(&params, clamp_force)?;
        let current = params.n * clamp_force / params.kt;
        let x0 = [theta, 0.0, current, params.rm * current / params.kci];
        let x0: &[f64] = if matches!(kind, ModelKind::Full { .. }) { &x0 } else { &x0[..2] };
        Plant::new(params, kind, x0)
    }

    /// Controller period as a number of current-loop periods.
    pub fn control_every(&self) -> u64 {
        self.control_every
    }

    pub fn params(&self) -> &EmbParams {
        self.plant.params()
    }

    /// Sample the sensors and run the controller on `reference`; the command is held until the next call.
    #[inline]
    pub fn control(&mut self, reference: &ForceReference) {
        let (motor_angle, motor_speed, clamp_force) = self.plant.mechanics();
        self.measurement = self.sensors.measure(motor_angle, motor_speed, clamp_force);
        self.command = self.controller.step(&self.measurement, reference);
    }

    /// Advance the plant `periods` current-loop periods under the held command.
    #[inline]
    pub fn advance(&mut self, periods: u64, poll: &mut Poll<'_>) -> Result<()> {
        self.plant.advance_periods_polled(self.command, periods as usize, poll)
    }

    /// The plant's present outputs under the held command.
    #[inline]
    pub fn sample(&self) -> PlantSample {
        self.plant.sample(self.command)
    }

    #[inline]
    pub fn clamp_force(&self) -> f64 {
        self.plant.mechanics().2
    }

    /// The held torque command Tm_ref [N·m].
    pub fn command(&self) -> f64 {
        self.command
    }

    /// What the controller saw at its last sample.
    pub fn measurement(&self) -> &Measurement {
        &self.measurement
    }

    /// The motor current of a sample: iq for the full model, Tm/Kt for the others [A].
    #[inline]
    pub fn current(&self, s: &PlantSample) -> f64 {
        s.current.unwrap_or(s.motor_torque / self.plant.params().kt)
    }
}
