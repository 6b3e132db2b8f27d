//! The controller enum the loops run: every clamp-force law of Ch. 5 behind one type (enum
//! dispatch: no allocation or vtable in the loop).

use super::mpc::lookup::LookupController;
use super::mpc::nmpc::NmpcController;
use super::reference::ForceReference;
use super::{ntoc, pi, toc, ClampForceController, Measurement};

/// Every controller the simulator runs (enum dispatch: no allocation or vtable in the loop).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Controller {
    Pi(pi::CascadedPi),
    TimeOptimal(toc::TimeOptimalFeedback),
    Ntoc(ntoc::Ntoc),
    /// The explicit MPC (5.43): a table lookup (`mpc::lookup`).
    ExplicitMpc(LookupController),
    /// Online NMPC (Sec. 5.3), solving Problem 5.3 at every sample.
    Nmpc(NmpcController),
}

impl ClampForceController for Controller {
    fn step(&mut self, measurement: &Measurement, reference: &ForceReference) -> f64 {
        match self {
            Controller::Pi(c) => c.step(measurement, reference),
            Controller::TimeOptimal(c) => c.step(measurement, reference),
            Controller::Ntoc(c) => c.step(measurement, reference),
            Controller::ExplicitMpc(c) => c.step(measurement, reference),
            Controller::Nmpc(c) => c.step(measurement, reference),
        }
    }

    fn reset(&mut self) {
        match self {
            Controller::Pi(c) => c.reset(),
            Controller::TimeOptimal(c) => c.reset(),
            Controller::Ntoc(c) => c.reset(),
            Controller::ExplicitMpc(c) => c.reset(),
            Controller::Nmpc(c) => c.reset(),
        }
    }
}
