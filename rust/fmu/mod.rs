//! Co-simulation units for the Functional Mock-up Interface: what an exported FMU holds (its
//! configuration, written to the FMU's `resources/`), the variables it exposes and the instance a
//! host steps through FMI's life cycle. Pure Rust; the C ABI of FMI 2.0 and 3.0 is the
//! `embcore-fmi` crate (`rust/fmi/`), the same code behind both standards.

pub mod config;
pub mod instance;
pub mod variables;

pub use config::{FmuConfig, PlantInput, PlantModel, Unit};
pub use instance::{Instance, Phase};
pub use variables::{Causality, Slot, Variable, Variability};

#[cfg(test)]
mod tests;
