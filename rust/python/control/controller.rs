//! The controller the loops run (`crate::control::controller`), as one Python class.

use pyo3::prelude::*;

use super::mpc::solution::{solution_tuple, SolutionTuple};
use crate::control::controller::Controller;
use crate::control::reference::ForceReference;
use crate::control::{ClampForceController, Measurement};
use crate::error::check_finite;
use crate::python::errors::guarded;

/// A clamp-force controller: `step(measurement, reference) -> Tm_ref`, `reset()`.
#[pyclass(module = "embcore._core", name = "Controller")]
#[derive(Clone)]
pub struct PyController {
    pub(in crate::python) inner: Controller,
}

#[pymethods]
impl PyController {
    /// One force-loop step: measured force [N], encoder angle [rad], measured speed [rad/s] and
    /// the force reference with its rate [N/s] and acceleration [N/s²]; returns Tm_ref [N·m].
    #[pyo3(signature = (clamp_force, motor_angle, motor_speed, reference, reference_rate=0.0, reference_acceleration=0.0))]
    fn step(
        &mut self,
        clamp_force: f64,
        motor_angle: f64,
        motor_speed: f64,
        reference: f64,
        reference_rate: f64,
        reference_acceleration: f64,
    ) -> PyResult<f64> {
        guarded(|| {
            check_finite("measurement", &[clamp_force, motor_angle, motor_speed])?;
            check_finite("reference", &[reference, reference_rate, reference_acceleration])?;
            let m = Measurement { clamp_force, motor_angle, motor_speed };
            let r = ForceReference { clamp_force: reference, rate: reference_rate, acceleration: reference_acceleration };
            Ok(self.inner.step(&m, &r))
        })
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    /// Active NTOC boundary layer (s_sat [rad], 1/omega_sat [s/rad]); None for other laws.
    fn active_layer(&self) -> Option<(f64, f64)> {
        match &self.inner {
            Controller::Ntoc(c) => Some(c.active_layer()),
            _ => None,
        }
    }

    /// The NMPC's last solution as `nmpc_solve`'s tuple; None for other laws or before a step.
    fn last_solution(&self) -> Option<SolutionTuple> {
        match &self.inner {
            Controller::Nmpc(c) => c.last_solution().map(solution_tuple),
            _ => None,
        }
    }
}

