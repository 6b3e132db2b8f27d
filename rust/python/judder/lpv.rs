//! The LPV compensator of Ch. 6 (`crate::judder::lpv`).

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use super::super::errors::{guarded, InputError};
use super::super::timing::mean_step_ns;
use super::corner::PyBrakeCorner;
use super::matrix;
use crate::error::check_finite;
use crate::judder::lpv::{Discretisation, LpvCompensator, LpvGains};

fn method_from(method: &str) -> PyResult<Discretisation> {
    match method {
        "euler" => Ok(Discretisation::ForwardEuler),
        "tustin" => Ok(Discretisation::Tustin),
        "tustin-prewarped" => Ok(Discretisation::TustinPrewarped),
        other => Err(InputError::new_err(format!(
            "method = {other:?}; allowed \"euler\", \"tustin\" or \"tustin-prewarped\""
        ))),
    }
}

/// The LPV compensator (6.33) with run-time discretisation; usable standalone.
#[pyclass(module = "embcore._core", name = "LpvCompensator")]
#[derive(Clone)]
pub struct PyLpvCompensator {
    pub(in crate::python) inner: LpvCompensator,
}

#[pymethods]
impl PyLpvCompensator {
    #[new]
    #[allow(clippy::too_many_arguments)]
    fn new(
        corner: &PyBrakeCorner,
        order: usize,
        kx: [f64; 2],
        observer_gain: Vec<f64>,
        method: &str,
        sample_time: f64,
        acceleration_bandwidth: f64,
        fcl_max: f64,
    ) -> PyResult<Self> {
        let method = method_from(method)?;
        let gains = LpvGains { kx, observer: observer_gain };
        let inner = guarded(|| LpvCompensator::new(corner.inner, order, &gains, method, sample_time, acceleration_bandwidth, fcl_max))?;
        Ok(Self { inner })
    }

    /// Fcl_r [N] from the measured brake torque [N·m], Tb_r [N·m] and wheel speed [rad/s].
    fn step(&mut self, measured_brake_torque: f64, torque_reference: f64, wheel_speed: f64) -> PyResult<f64> {
        guarded(|| check_finite("step inputs", &[measured_brake_torque, torque_reference, wheel_speed]))?;
        Ok(self.inner.step_measured(measured_brake_torque, torque_reference, wheel_speed))
    }

    /// ū [N] from e_b [N·m] for a known (ω_d [rad/s], α_d [rad/s²]) (no estimator, no limits).
    fn step_scheduled(&mut self, brake_torque_error: f64, wheel_speed: f64, wheel_acceleration: f64) -> PyResult<f64> {
        guarded(|| check_finite("step inputs", &[brake_torque_error, wheel_speed, wheel_acceleration]))?;
        Ok(self.inner.step_scheduled(brake_torque_error, wheel_speed, wheel_acceleration))
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    /// [x̂, ŵ] at the last step.
    fn estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.estimate())
    }

    #[getter]
    fn acceleration_estimate(&self) -> f64 {
        self.inner.acceleration_estimate()
    }
    #[getter]
    fn saturated_steps(&self) -> u64 {
        self.inner.saturated_steps()
    }
    #[getter]
    fn order(&self) -> usize {
        self.inner.order()
    }
    #[getter]
    fn sample_time(&self) -> f64 {
        self.inner.sample_time()
    }
    #[getter]
    fn method(&self) -> &'static str {
        match self.inner.method() {
            Discretisation::ForwardEuler => "euler",
            Discretisation::Tustin => "tustin",
            Discretisation::TustinPrewarped => "tustin-prewarped",
        }
    }

    /// (Ac, Bc, Cc) of (6.33) at (ω_d, α_d): shapes (D, D), (D, 1), (1, D).
    #[allow(clippy::type_complexity)]
    fn continuous_matrices<'py>(
        &self,
        py: Python<'py>,
        wheel_speed: f64,
        wheel_acceleration: f64,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        guarded(|| check_finite("wheel_speed", &[wheel_speed, wheel_acceleration]))?;
        let (a, b, c) = self.inner.continuous_matrices(wheel_speed, wheel_acceleration);
        Ok((matrix(py, a)?, matrix(py, b)?, matrix(py, c)?))
    }

    /// (Ad, Bd, Cd, Dd) of (6.40)/(6.41) at (ω_d, α_d).
    #[allow(clippy::type_complexity)]
    fn discrete_matrices<'py>(
        &self,
        py: Python<'py>,
        wheel_speed: f64,
        wheel_acceleration: f64,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, f64)> {
        guarded(|| check_finite("wheel_speed", &[wheel_speed, wheel_acceleration]))?;
        let (a, b, c, d) = self.inner.discrete_matrices(wheel_speed, wheel_acceleration);
        Ok((matrix(py, a)?, matrix(py, b)?, matrix(py, c)?, d))
    }

    /// Mean cost of one `step` [ns] over `steps` calls (a copy; this compensator is untouched).
    fn time_steps(&self, py: Python<'_>, steps: usize) -> f64 {
        let mut c = self.inner.clone();
        mean_step_ns(py, steps, |k| {
            let phase = (k % 1000) as f64 * 1e-3;
            let torque = 100.0 + 15.0 * (std::f64::consts::TAU * 5.0 * phase).cos();
            c.step_measured(std::hint::black_box(torque), 100.0, std::hint::black_box(31.4 - 2.0 * phase))
        })
    }
}

