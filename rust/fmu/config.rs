//! What an FMU simulates, as written by the exporter and read by the FMU at instantiation
//! (`resources/embcore.config`): the parameter set, the unit (a plant, a closed loop or a
//! controller alone) with every object already built, and the token that ties the file to its
//! `modelDescription.xml`.

use serde::{Deserialize, Serialize};

use crate::control::controller::Controller;
use crate::error::{EmbError, Result};
use crate::judder::Compensator;
use crate::params::EmbParams;
use crate::plant::full::FrictionModel;
use crate::plant::integrate::StepScheme;
use crate::plant::open_loop::ModelKind;
use crate::sim::rates::whole_multiple;
use crate::sim::sensors::SensorConfig;

/// The version of this file's layout; an FMU refuses a configuration of another.
pub const CONFIG_FORMAT: u32 = 1;

/// The full-order model's numerical options (Σemb,sim with its 5 kHz current loop).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantModel {
    pub friction: FrictionModel,
    pub substeps: usize,
    pub scheme: StepScheme,
}

impl PlantModel {
    pub fn kind(&self) -> ModelKind {
        ModelKind::Full { friction: self.friction, substeps: self.substeps, scheme: self.scheme }
    }
}

/// What drives a plant FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum PlantInput {
    /// The motor-torque reference of the PI current loop (3.13)–(3.14).
    #[default]
    TorqueReference,
    /// The amplifier voltage vq, the current loop off (for a current controller of one's own).
    Voltage,
}

/// What the FMU is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Unit {
    /// The full-order plant driven by a motor-torque reference or a voltage.
    Plant { model: PlantModel, input: PlantInput },
    /// The plant under `controller`, sampled every `control_period` [s] through `sensors`.
    ClosedLoop { model: PlantModel, controller: Controller, control_period: f64, sensors: SensorConfig },
    /// `controller` alone, sampled every `control_period` [s], for someone else's loop.
    Controller { controller: Controller, control_period: f64 },
    /// A brake-judder compensator (Ch. 6–7) alone, sampled every its own sample time.
    Compensator { compensator: Compensator },
}

impl Unit {
    pub fn name(&self) -> &'static str {
        match self {
            Unit::Plant { .. } => "plant",
            Unit::ClosedLoop { .. } => "closed-loop",
            Unit::Controller { .. } => "controller",
            Unit::Compensator { .. } => "compensator",
        }
    }
}

/// The exported configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FmuConfig {
    pub format: u32,
    /// FMI's instantiationToken (3.0) or guid (2.0); the host passes it back at instantiation.
    pub token: String,
    /// The parameter set; its scalar fields are the FMU's parameters' start values.
    pub params: EmbParams,
    pub unit: Unit,
}

impl FmuConfig {
    /// A checked configuration (the parameters, the rates and the plant's options).
    pub fn new(token: String, params: EmbParams, unit: Unit) -> Result<Self> {
        let config = Self { format: CONFIG_FORMAT, token, params, unit };
        config.validate()?;
        Ok(config)
    }

    pub fn validate(&self) -> Result<()> {
        if self.format != CONFIG_FORMAT {
            return Err(EmbError::InvalidInput {
                name: "format",
                reason: format!("configuration format {}; this FMU reads format {CONFIG_FORMAT}", self.format),
            });
        }
        self.params.validate()?;
        if let Unit::ClosedLoop { control_period, .. } = &self.unit {
            whole_multiple("control_period", *control_period, self.params.current_loop_period)?;
        }
        if let Unit::Controller { control_period, .. } = &self.unit {
            if !(control_period.is_finite() && *control_period > 0.0) {
                return Err(EmbError::InvalidParameter { name: "control_period", value: *control_period, allowed: "finite and > 0 [s]".into() });
            }
        }
        Ok(())
    }

    /// The period every communication step must be a whole multiple of [s]: the current loop's
    /// for a plant, the sample period of a controller or compensator alone.
    pub fn base_period(&self) -> f64 {
        match &self.unit {
            Unit::Plant { .. } | Unit::ClosedLoop { .. } => self.params.current_loop_period,
            Unit::Controller { control_period, .. } => *control_period,
            Unit::Compensator { compensator } => compensator.sample_time(),
        }
    }

    /// The configuration as bytes (postcard: compact, and every f64 to the bit, NaN included).
    pub fn to_bytes(&self) -> Vec<u8> {
        postcard::to_allocvec(self).expect("the configuration is plain data")
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let config: Self = postcard::from_bytes(bytes)
            .map_err(|e| EmbError::InvalidInput { name: "configuration", reason: format!("is not an embcore FMU configuration: {e}") })?;
        config.validate()?;
        Ok(config)
    }
}
