//! The time-optimal arc integrator (Sec. 5.1), called by the shooting solver in
//! `embcore/control/time_optimal.py`.

use nalgebra::Vector4;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::python::errors::{guarded, InputError};
use crate::python::params::params_from;
use crate::control::time_optimal::{integrate_arc, Arc, ArcMode, ArcSettings, Samples};

/// Integrate one arc of [θ, ω, p1, p2]; returns (end time, end state, stopped on the speed
/// limit, sampled columns or None when `record_every` is 0).
#[pyfunction]
#[pyo3(signature = (params, mode, start, duration, *, eps, step, speed_limit, start_time=0.0, stop_at_speed_limit=false, record_every=0))]
#[allow(clippy::too_many_arguments)]
pub fn time_optimal_arc<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    mode: &str,
    start: [f64; 4],
    duration: f64,
    eps: f64,
    step: f64,
    speed_limit: f64,
    start_time: f64,
    stop_at_speed_limit: bool,
    record_every: usize,
) -> PyResult<(f64, [f64; 4], bool, Option<Bound<'py, PyDict>>)> {
    let p = params_from(params)?;
    let mode = match mode {
        "max_torque" => ArcMode::MaxTorque,
        "min_torque" => ArcMode::MinTorque,
        "singular" => ArcMode::Singular,
        other => {
            return Err(InputError::new_err(format!(
                "mode = {other:?}; allowed \"max_torque\", \"min_torque\" or \"singular\""
            )))
        }
    };
    let settings = ArcSettings { eps, step, speed_limit };
    let arc = Arc { mode, duration, stop_at_speed_limit };
    let (end, samples) = py.detach(|| {
        guarded(|| {
            let mut samples = match record_every {
                0 => None,
                every => Some(Samples::for_arc(&settings, &arc, every)?),
            };
            let end = integrate_arc(&p, &settings, &arc, start_time, &Vector4::from(start), samples.as_mut())?;
            Ok((end, samples))
        })
    })?;
    let columns = match samples {
        None => None,
        Some(s) => {
            let out = PyDict::new(py);
            out.set_item("time", PyArray1::from_vec(py, s.time))?;
            out.set_item("motor_angle", PyArray1::from_vec(py, s.motor_angle))?;
            out.set_item("motor_speed", PyArray1::from_vec(py, s.motor_speed))?;
            out.set_item("motor_torque", PyArray1::from_vec(py, s.motor_torque))?;
            out.set_item("costate_angle", PyArray1::from_vec(py, s.costate_angle))?;
            out.set_item("costate_speed", PyArray1::from_vec(py, s.costate_speed))?;
            Some(out)
        }
    };
    Ok((end.time, end.state.into(), end.at_speed_limit, columns))
}
