//! Clamp-force controllers (`crate::control`) from Python: the NTOC, PI and time-optimal laws, switching curves, force references; the controller class, the MPC and the time-optimal arcs in the sub-modules.

pub mod controller;
pub mod mpc;
pub mod time_optimal;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::{guarded, InputError};
use super::params::params_from;
use super::timing::mean_step_ns;
use controller::PyController;
use crate::control::ntoc::{BoundaryLayer, Ntoc, NtocGains, NtocLaw};
use crate::control::pi::{CascadedPi, PiGains};
use crate::control::switching::{ExactSwitchingCurve, SwitchingPolynomial};
use crate::control::toc::TimeOptimalFeedback;
use crate::control::controller::Controller;
use crate::control::{ClampForceController, ControlModel, Measurement};
use crate::error::check_finite;
use crate::control::reference::{ForceReference, ReferenceProfile};


/// `embcore.control.NtocGains`, read by attribute.
#[derive(FromPyObject)]
pub struct NtocGainsArg {
    ks: f64,
    s_sat: f64,
    omega_sat: f64,
    kc: f64,
    velocity_band: f64,
}

fn control_model(params: &Bound<'_, PyAny>, friction_eps: f64, contact_force: f64, clearance: f64) -> PyResult<ControlModel> {
    let p = params_from(params)?;
    guarded(|| ControlModel::new(p, friction_eps, contact_force, clearance))
}

#[pyfunction]
#[pyo3(signature = (params, gains, coefficients, *, law, friction_eps, contact_force, clearance, schedule=None))]
#[allow(clippy::too_many_arguments)]
pub fn ntoc_controller(
    params: &Bound<'_, PyAny>,
    gains: NtocGainsArg,
    coefficients: [f64; 5],
    law: &str,
    friction_eps: f64,
    contact_force: f64,
    clearance: f64,
    schedule: Option<(f64, f64, f64, f64, f64)>,
) -> PyResult<PyController> {
    let model = control_model(params, friction_eps, contact_force, clearance)?;
    let law = match law {
        "general" => NtocLaw::General,
        "simplified" => NtocLaw::Simplified,
        other => return Err(InputError::new_err(format!("law = {other:?}; allowed \"general\" or \"simplified\""))),
    };
    let layer = match schedule {
        None => BoundaryLayer::Fixed,
        Some((divisor, min_s_sat, max_s_sat, jump, damping)) => {
            BoundaryLayer::Scheduled { divisor, min_s_sat, max_s_sat, jump, damping }
        }
    };
    let NtocGainsArg { ks, s_sat, omega_sat, kc, velocity_band } = gains;
    let gains = NtocGains { ks, s_sat, omega_sat, kc, velocity_band };
    let curve = SwitchingPolynomial { coefficients };
    let inner = guarded(|| {
        check_finite("coefficients", &coefficients)?;
        Ntoc::new(model, gains, curve, law, layer)
    })?;
    Ok(PyController { inner: Controller::Ntoc(inner) })
}

#[pyfunction]
pub fn pi_controller(force_gain: f64, speed_kp: f64, speed_ki: f64, speed_limit: f64, torque_limit: f64, period: f64) -> PyResult<PyController> {
    let gains = PiGains { force_gain, speed_kp, speed_ki, speed_limit, torque_limit };
    let inner = guarded(|| CascadedPi::new(gains, period))?;
    Ok(PyController { inner: Controller::Pi(inner) })
}

#[pyfunction]
pub fn toc_controller(params: &Bound<'_, PyAny>, friction_eps: f64, contact_force: f64, clearance: f64) -> PyResult<PyController> {
    let model = control_model(params, friction_eps, contact_force, clearance)?;
    let inner = guarded(|| TimeOptimalFeedback::new(model))?;
    Ok(PyController { inner: Controller::TimeOptimal(inner) })
}

/// The exact switching curve through (final_angle, 0) as (omega, theta) arrays.
#[pyfunction]
pub fn switching_curve<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    eps: f64,
    final_angle: f64,
    speed_extent: f64,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
    let p = params_from(params)?;
    let (omega, theta) = guarded(|| {
        check_finite("final_angle", &[final_angle, eps])?;
        Ok(ExactSwitchingCurve::new(&p, eps, final_angle, speed_extent)?.points())
    })?;
    Ok((PyArray1::from_vec(py, omega), PyArray1::from_vec(py, theta)))
}

/// 5th-order fit φa(e2) = Σ c_k e2^k of the exact curve for x_f = (0, 0) over |e2| ≤ speed_extent.
#[pyfunction]
pub fn fit_switching_polynomial(params: &Bound<'_, PyAny>, eps: f64, speed_extent: f64) -> PyResult<[f64; 5]> {
    let p = params_from(params)?;
    Ok(guarded(|| SwitchingPolynomial::for_model(&p, eps, speed_extent))?.coefficients)
}

pub(super) fn reference_from(spec: &Bound<'_, PyDict>) -> PyResult<ReferenceProfile> {
    let get = |key: &str| -> PyResult<f64> {
        spec.get_item(key)?
            .ok_or_else(|| InputError::new_err(format!("reference.{key} is missing")))?
            .extract::<f64>()
            .map_err(|_| InputError::new_err(format!("reference.{key} must be a float")))
    };
    let get_vec = |key: &str| -> PyResult<Vec<f64>> {
        spec.get_item(key)?
            .ok_or_else(|| InputError::new_err(format!("reference.{key} is missing")))?
            .extract::<Vec<f64>>()
            .map_err(|_| InputError::new_err(format!("reference.{key} must be a sequence of floats")))
    };
    let kind: String = spec
        .get_item("kind")?
        .ok_or_else(|| InputError::new_err("reference.kind is missing"))?
        .extract()?;
    Ok(match kind.as_str() {
        "step" => ReferenceProfile::Step { initial: get("initial")?, target: get("target")?, at: get("at")? },
        "ramp" => ReferenceProfile::Ramp { initial: get("initial")?, target: get("target")?, at: get("at")?, slope: get("slope")? },
        "triangle" => ReferenceProfile::Triangle { low: get("low")?, high: get("high")?, frequency: get("frequency")? },
        "sine" => ReferenceProfile::Sine { mean: get("mean")?, amplitude: get("amplitude")?, frequency: get("frequency")?, phase: get("phase")? },
        "piecewise" => ReferenceProfile::Piecewise { times: get_vec("times")?, values: get_vec("values")? },
        "samples" => ReferenceProfile::Samples { dt: get("dt")?, values: get_vec("values")? },
        other => {
            return Err(InputError::new_err(format!(
                "reference.kind = {other:?}; allowed step, ramp, triangle, sine, piecewise, samples"
            )))
        }
    })
}

/// Mean cost of one controller step [ns] over `steps` calls on a deterministic sweep of states
/// (for benchmarks; the controller is copied, so the caller's state is untouched).
#[pyfunction]
pub fn time_controller_steps(py: Python<'_>, controller: &PyController, steps: usize) -> PyResult<f64> {
    let mut inner = controller.inner.clone();
    Ok(mean_step_ns(py, steps, |k| {
        let phase = (k % 1000) as f64 * 1e-3;
        let m = Measurement { clamp_force: 20e3 * phase, motor_angle: 30.0 * phase, motor_speed: 600.0 * phase - 300.0 };
        let r = ForceReference { clamp_force: 15e3, rate: 0.0, acceleration: 0.0 };
        inner.step(std::hint::black_box(&m), std::hint::black_box(&r))
    }))
}
