//! The plant (`crate::plant`) from Python: open-loop simulation, the standalone plant stepper, and
//! (in [`model`]) the vectorised stiffness, friction and brake-torque functions.

pub mod model;

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::python::errors::{guarded, guarded_polled, InputError};
use crate::python::params::params_from;
use crate::error::check_finite;
use crate::plant::full::FrictionModel;
use crate::plant::integrate::StepScheme;
use crate::plant::open_loop::{self, ModelKind, Plant};
use crate::plant::reduced::DiscreteMethod;

pub(super) fn model_kind(model: &str, friction: &str, method: &str, substeps: usize, integrator: &str, max_step: Option<f64>) -> PyResult<ModelKind> {
    let friction = match friction {
        "karnopp" => FrictionModel::Karnopp,
        "smooth" => FrictionModel::Smooth,
        other => return Err(InputError::new_err(format!("friction = {other:?}; allowed \"karnopp\" or \"smooth\""))),
    };
    let method = match method {
        "euler" => DiscreteMethod::Euler,
        "rk4" => DiscreteMethod::Rk4,
        other => return Err(InputError::new_err(format!("method = {other:?}; allowed \"euler\" or \"rk4\""))),
    };
    let scheme = match integrator {
        "auto" => StepScheme::Auto,
        "sdirk3" => StepScheme::Implicit,
        "rk4" => StepScheme::Explicit,
        other => return Err(InputError::new_err(format!("integrator = {other:?}; allowed \"auto\", \"sdirk3\" or \"rk4\""))),
    };
    if max_step.is_some() && model != "reduced" {
        return Err(InputError::new_err(format!(
            "max_step applies to model=\"reduced\" only, not {model:?} (the full model steps within its current-loop periods: use substeps)"
        )));
    }
    match model {
        "full" => Ok(ModelKind::Full { friction, substeps, scheme }),
        "reduced" => Ok(ModelKind::Reduced { substeps, max_step, scheme }),
        "discrete" => Ok(ModelKind::Discrete { method }),
        other => Err(InputError::new_err(format!(
            "model = {other:?}; allowed \"full\", \"reduced\" or \"discrete\""
        ))),
    }
}

/// Run `torque` (held `dt` each) through a model; returns a dict of 1-D float64 columns.
#[pyfunction]
#[pyo3(signature = (params, torque, dt, *, model="full", x0=None, friction="karnopp", method="euler", substeps=1, integrator="auto", max_step=None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_open_loop<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    torque: PyReadonlyArray1<'py, f64>,
    dt: f64,
    model: &str,
    x0: Option<Vec<f64>>,
    friction: &str,
    method: &str,
    substeps: usize,
    integrator: &str,
    max_step: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = params_from(params)?;
    let kind = model_kind(model, friction, method, substeps, integrator, max_step)?;
    let x0 = x0.unwrap_or_else(|| vec![0.0, 0.0]);
    let torque = torque
        .as_slice()
        .map_err(|_| InputError::new_err("input `torque` is invalid: must be a contiguous 1-D float64 array"))?;
    let trajectory = guarded_polled(py, |poll| {
        let mut plant = Plant::new(p, kind, &x0)?;
        open_loop::simulate_open_loop_polled(&mut plant, torque, dt, poll)
    })?;
    let out = PyDict::new(py);
    out.set_item("time", PyArray1::from_vec(py, trajectory.time))?;
    out.set_item("motor_angle", PyArray1::from_vec(py, trajectory.motor_angle))?;
    out.set_item("motor_speed", PyArray1::from_vec(py, trajectory.motor_speed))?;
    out.set_item("clamp_force", PyArray1::from_vec(py, trajectory.clamp_force))?;
    out.set_item("motor_torque", PyArray1::from_vec(py, trajectory.motor_torque))?;
    out.set_item("torque_reference", PyArray1::from_vec(py, trajectory.torque_reference))?;
    if let Some(bristle) = trajectory.bristle {
        out.set_item("bristle", PyArray1::from_vec(py, bristle))?;
    }
    if let Some(current) = trajectory.current {
        out.set_item("current", PyArray1::from_vec(py, current))?;
    }
    if let Some(voltage) = trajectory.voltage {
        out.set_item("voltage", PyArray1::from_vec(py, voltage))?;
    }
    Ok(out)
}

/// A plant model stepped from Python, for a user's own control loop.
#[pyclass(module = "embcore._core", name = "Plant")]
pub struct PyPlant {
    plant: Plant,
    initial: Plant,
    time: f64,
}

#[pymethods]
impl PyPlant {
    #[new]
    #[pyo3(signature = (params, model="full", *, x0=None, friction="karnopp", method="euler", substeps=1, integrator="auto", max_step=None))]
    fn new(
        params: &Bound<'_, PyAny>,
        model: &str,
        x0: Option<Vec<f64>>,
        friction: &str,
        method: &str,
        substeps: usize,
        integrator: &str,
        max_step: Option<f64>,
    ) -> PyResult<Self> {
        let p = params_from(params)?;
        let kind = model_kind(model, friction, method, substeps, integrator, max_step)?;
        let x0 = x0.unwrap_or_else(|| vec![0.0, 0.0]);
        let plant = guarded(|| Plant::new(p, kind, &x0))?;
        Ok(Self { initial: plant.clone(), plant, time: 0.0 })
    }

    /// Hold `torque_reference` [N·m] for `dt` [s].
    fn advance(&mut self, py: Python<'_>, torque_reference: f64, dt: f64) -> PyResult<()> {
        let before = self.plant.clone();
        let plant = &mut self.plant;
        if let Err(error) = guarded_polled(py, |poll| plant.advance_polled(torque_reference, dt, poll)) {
            self.plant = before; // interrupted or failed: the plant stays where it was
            return Err(error);
        }
        self.time += dt;
        Ok(())
    }

    /// Outputs now: motor angle/speed, clamp force, motor torque, and (full model) current and
    /// the voltage the current loop applies for `torque_reference`.
    #[pyo3(signature = (torque_reference=0.0))]
    fn sample<'py>(&self, py: Python<'py>, torque_reference: f64) -> PyResult<Bound<'py, PyDict>> {
        guarded(|| check_finite("torque_reference", &[torque_reference]))?;
        let s = self.plant.sample(torque_reference);
        let out = PyDict::new(py);
        out.set_item("time", self.time)?;
        out.set_item("motor_angle", s.motor_angle)?;
        out.set_item("motor_speed", s.motor_speed)?;
        out.set_item("clamp_force", s.clamp_force)?;
        out.set_item("motor_torque", s.motor_torque)?;
        if let (Some(c), Some(v)) = (s.current, s.voltage) {
            out.set_item("current", c)?;
            out.set_item("voltage", v)?;
        }
        if let Some(z) = s.bristle {
            out.set_item("bristle", z)?;
        }
        Ok(out)
    }

    /// Back to the initial state and t = 0.
    fn reset(&mut self) {
        self.plant = self.initial.clone();
        self.time = 0.0;
    }

    #[getter]
    fn time(&self) -> f64 {
        self.time
    }

    /// Whether the Karnopp friction holds the motor stuck (full model only; False otherwise).
    #[getter]
    fn is_stuck(&self) -> bool {
        matches!(&self.plant, Plant::Full(p) if p.is_stuck())
    }
}

