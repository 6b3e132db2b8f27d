//! The brake-corner model and the closed-loop gains it is built on (`crate::judder::corner`).

use numpy::PyArray2;
use pyo3::prelude::*;

use super::super::errors::guarded;
use super::super::params::params_from;
use super::matrix;
use crate::error::check_finite;
use crate::judder::lpv::DenseMatrix;
use crate::judder::corner::{check_order, closed_loop_gains as core_gains, BrakeCorner};

/// (kp [s⁻²], kd [s⁻¹]) of the closed-loop model (6.1) from NTOC gains by (5.37).
#[pyfunction]
pub fn closed_loop_gains(params: &Bound<'_, PyAny>, ks: f64, s_sat: f64, omega_sat: f64, xi0: f64) -> PyResult<(f64, f64)> {
    let p = params_from(params)?;
    guarded(|| core_gains(&p, ks, s_sat, omega_sat, xi0))
}

/// The brake-corner model (6.10)–(6.15) at one operating point, with Π (6.29) and Γ (6.32).
#[pyclass(module = "embcore._core", name = "BrakeCorner")]
#[derive(Clone)]
pub struct PyBrakeCorner {
    pub(in crate::python) inner: BrakeCorner,
}

macro_rules! by_order {
    ($order:expr, $w:ident => $body:expr) => {{
        match $order {
            1 => {
                const $w: usize = 3;
                $body
            }
            2 => {
                const $w: usize = 5;
                $body
            }
            _ => {
                const $w: usize = 7;
                $body
            }
        }
    }};
}

#[pymethods]
impl PyBrakeCorner {
    #[new]
    fn new(params: &Bound<'_, PyAny>, torque_reference: f64, mu_hat: f64, disc_radius: f64, kp: f64, kd: f64) -> PyResult<Self> {
        let p = params_from(params)?;
        Ok(Self { inner: guarded(|| BrakeCorner::new(&p, torque_reference, mu_hat, disc_radius, kp, kd))? })
    }

    #[getter]
    fn kp(&self) -> f64 {
        self.inner.kp
    }
    #[getter]
    fn kd(&self) -> f64 {
        self.inner.kd
    }
    #[getter]
    fn k_bar(&self) -> f64 {
        self.inner.k_bar
    }
    #[getter]
    fn operating_angle(&self) -> f64 {
        self.inner.operating_angle
    }
    #[getter]
    fn torque_reference(&self) -> f64 {
        self.inner.torque_reference
    }
    #[getter]
    fn mu_hat(&self) -> f64 {
        self.inner.mu_hat
    }
    #[getter]
    fn disc_radius(&self) -> f64 {
        self.inner.disc_radius
    }

    /// Fcl_ff(Tb_r) (6.17) [N].
    fn feed_forward(&self, torque_reference: f64) -> f64 {
        self.inner.feed_forward(torque_reference)
    }

    /// Π(ω_d) (6.29), shape (2, 2n + 1).
    fn pi<'py>(&self, py: Python<'py>, order: usize, wheel_speed: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guarded(|| {
            check_order(order)?;
            check_finite("wheel_speed", &[wheel_speed])
        })?;
        let m = by_order!(order, W => DenseMatrix::of(&self.inner.pi::<W>(wheel_speed)));
        matrix(py, m)
    }

    /// Γ(ω_d, α_d) (6.32), shape (1, 2n + 1).
    fn gamma<'py>(&self, py: Python<'py>, order: usize, wheel_speed: f64, wheel_acceleration: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guarded(|| {
            check_order(order)?;
            check_finite("wheel_speed", &[wheel_speed, wheel_acceleration])
        })?;
        let m = by_order!(order, W => DenseMatrix::of(&self.inner.gamma::<W>(wheel_speed, wheel_acceleration)));
        matrix(py, m)
    }
}

