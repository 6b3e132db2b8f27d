//! The adaptive feed-forward compensator of Ch. 7 (`crate::judder::afc`).

use numpy::PyArray1;
use pyo3::prelude::*;

use super::super::errors::guarded;
use super::super::timing::mean_step_ns;
use super::corner::PyBrakeCorner;
use crate::error::check_finite;
use crate::judder::afc::AfcCompensator;

/// The adaptive feed-forward compensator (7.2), forward Euler; usable standalone.
#[pyclass(module = "embcore._core", name = "AfcCompensator")]
#[derive(Clone)]
pub struct PyAfcCompensator {
    pub(in crate::python) inner: AfcCompensator,
}

#[pymethods]
impl PyAfcCompensator {
    #[new]
    fn new(corner: &PyBrakeCorner, order: usize, gain: Vec<f64>, sample_time: f64, acceleration_bandwidth: f64, fcl_max: f64) -> PyResult<Self> {
        let inner = guarded(|| AfcCompensator::new(corner.inner, order, &gain, sample_time, acceleration_bandwidth, fcl_max))?;
        Ok(Self { inner })
    }

    /// Fcl_r [N] from the measured brake torque [N·m], Tb_r [N·m], disc angle [rad] and wheel speed [rad/s].
    fn step(&mut self, measured_brake_torque: f64, torque_reference: f64, disc_angle: f64, wheel_speed: f64) -> PyResult<f64> {
        guarded(|| check_finite("step inputs", &[measured_brake_torque, torque_reference, disc_angle, wheel_speed]))?;
        Ok(self.inner.step_measured(measured_brake_torque, torque_reference, disc_angle, wheel_speed))
    }

    /// ū [N] from e_b [N·m] for a known (θd [rad], ω_d [rad/s], α_d [rad/s²]) (no estimator, no limits).
    fn step_scheduled(&mut self, brake_torque_error: f64, disc_angle: f64, wheel_speed: f64, wheel_acceleration: f64) -> PyResult<f64> {
        guarded(|| check_finite("step inputs", &[brake_torque_error, disc_angle, wheel_speed, wheel_acceleration]))?;
        Ok(self.inner.step_scheduled(brake_torque_error, disc_angle, wheel_speed, wheel_acceleration))
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    fn set_active_order(&mut self, active_order: usize) -> PyResult<()> {
        guarded(|| self.inner.set_active_order(active_order))
    }

    /// γ̂ (2n + 1).
    fn parameters<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.parameters().to_vec())
    }

    /// ŵ = Φ(θd)·γ̂ at `disc_angle` [rad].
    fn estimate<'py>(&self, py: Python<'py>, disc_angle: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded(|| check_finite("disc_angle", &[disc_angle]))?;
        Ok(PyArray1::from_vec(py, self.inner.estimate(disc_angle)))
    }

    #[getter]
    fn gain(&self) -> Vec<f64> {
        self.inner.gains().to_vec()
    }
    #[getter]
    fn order(&self) -> usize {
        self.inner.order()
    }
    #[getter]
    fn active_order(&self) -> usize {
        self.inner.active_order()
    }
    #[getter]
    fn sample_time(&self) -> f64 {
        self.inner.sample_time()
    }
    #[getter]
    fn acceleration_estimate(&self) -> f64 {
        self.inner.acceleration_estimate()
    }
    #[getter]
    fn saturated_steps(&self) -> u64 {
        self.inner.saturated_steps()
    }

    /// Mean cost of one `step` [ns] over `steps` calls (a copy; this compensator is untouched).
    fn time_steps(&self, py: Python<'_>, steps: usize) -> f64 {
        let mut c = self.inner.clone();
        mean_step_ns(py, steps, |k| {
            let t = (k % 1000) as f64 * 4e-3;
            let speed = 31.4 - 2.0 * t;
            let angle = 31.4 * t - t * t;
            let torque = 150.0 + 15.0 * angle.cos();
            c.step_measured(std::hint::black_box(torque), 150.0, std::hint::black_box(angle), std::hint::black_box(speed))
        })
    }
}

