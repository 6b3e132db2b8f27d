//! Vectorised model pieces: stiffness, friction, brake torque.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::python::convert::{same_length, slice};
use crate::python::errors::guarded;
use crate::python::params::{params_from, stiffness_from};
use crate::judder::disc::FourierBtv;
use crate::error::{EmbError, Result};
use crate::plant::{friction, stiffness};

type Array<'py> = Bound<'py, PyArray1<f64>>;

fn map1<'py>(
    py: Python<'py>,
    name: &'static str,
    x: PyReadonlyArray1<'_, f64>,
    f: impl Fn(f64) -> Result<f64> + Send + Sync,
) -> PyResult<Array<'py>> {
    let xs = guarded(|| slice(name, &x))?;
    let out = py.detach(|| guarded(|| xs.iter().map(|&v| f(v)).collect::<Result<Vec<f64>>>()))?;
    Ok(PyArray1::from_vec(py, out))
}

#[pyfunction]
pub fn clamp_force<'py>(py: Python<'py>, params: &Bound<'py, PyAny>, motor_angle: PyReadonlyArray1<'py, f64>) -> PyResult<Array<'py>> {
    let p = params_from(params)?;
    map1(py, "motor_angle", motor_angle, |t| Ok(stiffness::clamp_force(&p, t)))
}

#[pyfunction]
pub fn clamp_force_slope<'py>(py: Python<'py>, params: &Bound<'py, PyAny>, motor_angle: PyReadonlyArray1<'py, f64>) -> PyResult<Array<'py>> {
    let p = params_from(params)?;
    map1(py, "motor_angle", motor_angle, |t| Ok(stiffness::clamp_force_slope(&p, t)))
}

#[pyfunction]
pub fn motor_angle<'py>(py: Python<'py>, params: &Bound<'py, PyAny>, clamp_force: PyReadonlyArray1<'py, f64>) -> PyResult<Array<'py>> {
    let p = params_from(params)?;
    map1(py, "clamp_force", clamp_force, |f| stiffness::motor_angle(&p, f))
}

#[pyfunction]
pub fn static_friction<'py>(py: Python<'py>, params: &Bound<'py, PyAny>, motor_angle: PyReadonlyArray1<'py, f64>) -> PyResult<Array<'py>> {
    let p = params_from(params)?;
    map1(py, "motor_angle", motor_angle, |t| Ok(friction::static_friction(&p, t)))
}

#[pyfunction]
#[pyo3(signature = (params, motor_angle, motor_speed, eps=None))]
pub fn smooth_friction<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    motor_angle: PyReadonlyArray1<'py, f64>,
    motor_speed: PyReadonlyArray1<'py, f64>,
    eps: Option<f64>,
) -> PyResult<Array<'py>> {
    let p = params_from(params)?;
    let eps = eps.unwrap_or(p.eps);
    let (theta, omega) = guarded(|| {
        if !(eps.is_finite() && eps > 0.0) {
            return Err(EmbError::InvalidInput { name: "eps", reason: format!("{eps}; must be finite and > 0") });
        }
        let theta = slice("motor_angle", &motor_angle)?;
        let omega = slice("motor_speed", &motor_speed)?;
        same_length(["motor_angle", "motor_speed"], theta, omega)?;
        Ok((theta, omega))
    })?;
    let out: Vec<f64> = py.detach(|| {
        theta.iter().zip(omega).map(|(&t, &w)| friction::smooth_friction_with(&p, eps, t, w)).collect()
    });
    Ok(PyArray1::from_vec(py, out))
}

#[pyfunction]
pub fn karnopp_friction<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    motor_angle: PyReadonlyArray1<'py, f64>,
    motor_speed: PyReadonlyArray1<'py, f64>,
    motor_torque: PyReadonlyArray1<'py, f64>,
) -> PyResult<Array<'py>> {
    let p = params_from(params)?;
    let (theta, omega, torque) = guarded(|| {
        let theta = slice("motor_angle", &motor_angle)?;
        let omega = slice("motor_speed", &motor_speed)?;
        let torque = slice("motor_torque", &motor_torque)?;
        same_length(["motor_angle", "motor_speed"], theta, omega)?;
        same_length(["motor_angle", "motor_torque"], theta, torque)?;
        Ok((theta, omega, torque))
    })?;
    let out: Vec<f64> = py.detach(|| {
        (0..theta.len()).map(|i| friction::karnopp_friction(&p, theta[i], omega[i], torque[i])).collect()
    });
    Ok(PyArray1::from_vec(py, out))
}

#[pyfunction]
pub fn brake_torque<'py>(
    py: Python<'py>,
    clamp_force: PyReadonlyArray1<'py, f64>,
    disc_angle: PyReadonlyArray1<'py, f64>,
    amplitudes: PyReadonlyArray1<'py, f64>,
    phases: PyReadonlyArray1<'py, f64>,
    mu: f64,
    disc_radius: f64,
) -> PyResult<Array<'py>> {
    let (force, angle, btv) = guarded(|| {
        for (name, v) in [("mu", mu), ("disc_radius", disc_radius)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EmbError::InvalidInput { name, reason: format!("{v}; must be finite and > 0") });
            }
        }
        let force = slice("clamp_force", &clamp_force)?;
        let angle = slice("disc_angle", &disc_angle)?;
        same_length(["clamp_force", "disc_angle"], force, angle)?;
        let btv = FourierBtv::new(slice("amplitudes", &amplitudes)?, slice("phases", &phases)?)?;
        Ok((force, angle, btv))
    })?;
    let out: Vec<f64> = py.detach(|| force.iter().zip(angle).map(|(&f, &a)| btv.brake_torque(f, a, mu, disc_radius)).collect());
    Ok(PyArray1::from_vec(py, out))
}

/// Fcl(θ) (order 0), its slope (1) or curvature (2) of an `embcore.Stiffness` alone.
#[pyfunction]
pub fn stiffness_curve<'py>(py: Python<'py>, stiffness: &Bound<'py, PyAny>, motor_angle: PyReadonlyArray1<'py, f64>, order: usize) -> PyResult<Array<'py>> {
    let s = stiffness_from(stiffness)?;
    match order {
        0 => map1(py, "motor_angle", motor_angle, |t| Ok(s.clamp_force(t))),
        1 => map1(py, "motor_angle", motor_angle, |t| Ok(s.slope(t))),
        2 => map1(py, "motor_angle", motor_angle, |t| Ok(s.curvature(t))),
        _ => Err(pyo3::exceptions::PyValueError::new_err(format!("order = {order}; allowed 0, 1 or 2"))),
    }
}

/// The inverse θ(F) of an `embcore.Stiffness` alone, on its whole rising branch.
#[pyfunction]
pub fn stiffness_inverse<'py>(py: Python<'py>, stiffness: &Bound<'py, PyAny>, clamp_force: PyReadonlyArray1<'py, f64>) -> PyResult<Array<'py>> {
    let s = stiffness_from(stiffness)?;
    map1(py, "clamp_force", clamp_force, |f| s.inverse(f))
}

/// Check an `embcore.Stiffness` on its own: its points or coefficients, and that it rises from
/// contact; returns its peak (angle [rad], force [N]), ∞ when it rises for ever.
#[pyfunction]
pub fn check_stiffness(stiffness: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
    let s = stiffness_from(stiffness)?;
    guarded(|| s.validate(0.0))?;
    Ok((s.peak_angle(), s.peak_force()))
}
