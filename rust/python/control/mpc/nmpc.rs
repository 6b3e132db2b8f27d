//! Online NMPC (Sec. 5.3): settings, the controller, single and batched solves.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::solution::{solution_tuple, SolutionTuple};
use crate::python::control::controller::PyController;
use crate::python::errors::{guarded, InputError};
use crate::python::params::params_from;
use crate::control::controller::Controller;
use crate::error::{check_finite, Result};
use crate::control::mpc::nmpc::{Nmpc, NmpcController, NmpcSolution};
use crate::control::mpc::prediction::MpcState;
use crate::control::mpc::{state_angle, MpcSettings, MAX_CONTROL_HORIZON};
use crate::params::EmbParams;

/// Read an `embcore.control.MpcSettings` (any object with its attribute names).
pub fn settings_from(obj: &Bound<'_, PyAny>) -> PyResult<MpcSettings> {
    let missing = |name: &str, kind: &str| {
        PyTypeError::new_err(format!("settings must be an embcore.control.MpcSettings (field `{name}` missing or not {kind})"))
    };
    let real = |name: &str| -> PyResult<f64> { obj.getattr(name).and_then(|v| v.extract::<f64>()).map_err(|_| missing(name, "a float")) };
    let count = |name: &str| -> PyResult<usize> {
        let v: i64 = obj.getattr(name).and_then(|v| v.extract::<i64>()).map_err(|_| missing(name, "an integer"))?;
        // Negative counts become 0, which validation rejects with the field's range.
        Ok(v.max(0) as usize)
    };
    let s = MpcSettings {
        hp: count("hp")?,
        hu: count("hu")?,
        ts: real("ts")?,
        w_p: real("w_p")?,
        w_q: real("w_q")?,
        w_r: real("w_r")?,
        force_scale: real("force_scale")?,
        force_limit: real("force_limit")?,
        speed_limit: real("speed_limit")?,
        friction_eps: real("friction_eps")?,
        constraint_weight: real("constraint_weight")?,
        seed_levels: count("seed_levels")?,
        local_starts: count("local_starts")?,
        max_iterations: count("max_iterations")?,
    };
    guarded(|| s.validate())?;
    Ok(s)
}

/// Validate MPC settings; raises ParameterError naming the field.
#[pyfunction]
pub fn check_mpc_settings(settings: &Bound<'_, PyAny>) -> PyResult<()> {
    settings_from(settings).map(|_| ())
}

/// The default MPC settings (the thesis' choice, `MpcSettings::default`) as (field, value) pairs
/// in field order, counts as floats: the one place they are written.
#[pyfunction]
pub fn mpc_settings_defaults() -> Vec<(&'static str, f64)> {
    let s = MpcSettings::default();
    vec![
        ("hp", s.hp as f64),
        ("hu", s.hu as f64),
        ("ts", s.ts),
        ("w_p", s.w_p),
        ("w_q", s.w_q),
        ("w_r", s.w_r),
        ("force_scale", s.force_scale),
        ("force_limit", s.force_limit),
        ("speed_limit", s.speed_limit),
        ("friction_eps", s.friction_eps),
        ("constraint_weight", s.constraint_weight),
        ("seed_levels", s.seed_levels as f64),
        ("local_starts", s.local_starts as f64),
        ("max_iterations", s.max_iterations as f64),
    ]
}

#[pyfunction]
pub fn nmpc_controller(params: &Bound<'_, PyAny>, settings: &Bound<'_, PyAny>, contact_force: f64) -> PyResult<PyController> {
    let p = params_from(params)?;
    let s = settings_from(settings)?;
    let inner = guarded(|| NmpcController::new(p, s, contact_force))?;
    Ok(PyController { inner: Controller::Nmpc(inner) })
}

/// (first_move, levels, cost, iterations, evaluations, status, force_excess, speed_excess).
fn angle_of(p: &EmbParams, clamp_force: Option<f64>, motor_angle: Option<f64>) -> PyResult<f64> {
    match (clamp_force, motor_angle) {
        (Some(f), None) => guarded(|| state_angle(p, f)),
        (None, Some(a)) => Ok(a),
        _ => Err(InputError::new_err("give exactly one of `clamp_force` [N] and `motor_angle` [rad]")),
    }
}

/// Solve Problem 5.3 once from (reference, θ or Fcl, ω, Tm(k−1)).
#[pyfunction]
#[pyo3(signature = (params, settings, reference, motor_speed, previous_torque, *, clamp_force=None, motor_angle=None, warm_start=None))]
#[allow(clippy::too_many_arguments)]
pub fn nmpc_solve(
    params: &Bound<'_, PyAny>,
    settings: &Bound<'_, PyAny>,
    reference: f64,
    motor_speed: f64,
    previous_torque: f64,
    clamp_force: Option<f64>,
    motor_angle: Option<f64>,
    warm_start: Option<Vec<f64>>,
) -> PyResult<SolutionTuple> {
    let p = params_from(params)?;
    let s = settings_from(settings)?;
    let solver = guarded(|| Nmpc::new(p, s))?;
    let theta = angle_of(&p, clamp_force, motor_angle)?;
    let state = MpcState { reference, motor_angle: theta, motor_speed, previous_torque };
    let solution = guarded(|| solver.solve(&state, warm_start.as_deref()))?;
    Ok(solution_tuple(&solution))
}

/// The cost (5.42) with the penalty at given torque levels (for cross-checks).
#[pyfunction]
#[pyo3(signature = (params, settings, reference, motor_angle, motor_speed, previous_torque, levels))]
pub fn nmpc_cost(
    params: &Bound<'_, PyAny>,
    settings: &Bound<'_, PyAny>,
    reference: f64,
    motor_angle: f64,
    motor_speed: f64,
    previous_torque: f64,
    levels: Vec<f64>,
) -> PyResult<f64> {
    let p = params_from(params)?;
    let s = settings_from(settings)?;
    let solver = guarded(|| Nmpc::new(p, s))?;
    let state = MpcState { reference, motor_angle, motor_speed, previous_torque };
    guarded(|| solver.cost(&state, &levels))
}

fn column<'a>(name: &'static str, a: &'a PyReadonlyArray1<'_, f64>, n: Option<usize>) -> PyResult<&'a [f64]> {
    let s = a
        .as_slice()
        .map_err(|_| InputError::new_err(format!("input `{name}` is invalid: must be a contiguous 1-D float64 array")))?;
    if let Some(n) = n {
        if s.len() != n {
            return Err(InputError::new_err(format!("input `{name}` has {} elements; the reference has {n}", s.len())));
        }
    }
    guarded(|| check_finite(name, s))?;
    Ok(s)
}

/// Solve many independent problems with the GIL released, on `threads` threads (default: all
/// cores). Returns columns: first_move, torque (n, hu), cost, iterations, evaluations, status
/// (0 converged, 1 iteration limit, 2 stalled, 3 failed), force_excess, speed_excess, motor_angle,
/// solve_time [s].
#[pyfunction]
#[pyo3(signature = (params, settings, reference, motor_speed, previous_torque, *, clamp_force=None, motor_angle=None, warm_start=None, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn nmpc_solve_batch<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    settings: &Bound<'py, PyAny>,
    reference: PyReadonlyArray1<'py, f64>,
    motor_speed: PyReadonlyArray1<'py, f64>,
    previous_torque: PyReadonlyArray1<'py, f64>,
    clamp_force: Option<PyReadonlyArray1<'py, f64>>,
    motor_angle: Option<PyReadonlyArray1<'py, f64>>,
    warm_start: Option<PyReadonlyArray2<'py, f64>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = params_from(params)?;
    let s = settings_from(settings)?;
    let solver = guarded(|| Nmpc::new(p, s))?;
    let reference = column("reference", &reference, None)?;
    let n = reference.len();
    let speed = column("motor_speed", &motor_speed, Some(n))?;
    let previous = column("previous_torque", &previous_torque, Some(n))?;
    let angles: Vec<f64> = match (&clamp_force, &motor_angle) {
        (Some(f), None) => {
            let f = column("clamp_force", f, Some(n))?;
            py.detach(|| guarded(|| f.iter().map(|&x| state_angle(&p, x)).collect::<Result<Vec<f64>>>()))?
        }
        (None, Some(a)) => column("motor_angle", a, Some(n))?.to_vec(),
        _ => return Err(InputError::new_err("give exactly one of `clamp_force` [N] and `motor_angle` [rad]")),
    };
    let warm: Option<Vec<[f64; MAX_CONTROL_HORIZON]>> = match &warm_start {
        None => None,
        Some(w) => {
            if w.shape() != [n, s.hu] {
                return Err(InputError::new_err(format!(
                    "input `warm_start` has shape {:?}; allowed ({n}, hu = {})",
                    w.shape(),
                    s.hu
                )));
            }
            let flat = w
                .as_slice()
                .map_err(|_| InputError::new_err("input `warm_start` is invalid: must be a C-contiguous float64 array"))?;
            Some(
                flat.chunks_exact(s.hu)
                    .map(|row| {
                        let mut levels = [0.0; MAX_CONTROL_HORIZON];
                        levels[..s.hu].copy_from_slice(row);
                        levels
                    })
                    .collect(),
            )
        }
    };
    let states: Vec<MpcState> = (0..n)
        .map(|i| MpcState { reference: reference[i], motor_angle: angles[i], motor_speed: speed[i], previous_torque: previous[i] })
        .collect();
    let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map(|c| c.get()).unwrap_or(1));
    let out = py.detach(|| guarded(|| solver.solve_batch(&states, warm.as_deref(), threads)))?;
    let sols = &out.solutions;
    let pick = |f: &dyn Fn(&NmpcSolution) -> f64| sols.iter().map(f).collect::<Vec<f64>>();
    let dict = PyDict::new(py);
    dict.set_item("first_move", PyArray1::from_vec(py, pick(&|x| x.first_move)))?;
    let torque: Vec<f64> = sols.iter().flat_map(|x| x.levels().to_vec()).collect();
    dict.set_item("torque", PyArray1::from_vec(py, torque).reshape([n, s.hu])?)?;
    dict.set_item("cost", PyArray1::from_vec(py, pick(&|x| x.cost)))?;
    dict.set_item("iterations", PyArray1::from_vec(py, sols.iter().map(|x| x.iterations as i64).collect::<Vec<_>>()))?;
    dict.set_item("evaluations", PyArray1::from_vec(py, sols.iter().map(|x| x.evaluations as i64).collect::<Vec<_>>()))?;
    dict.set_item("status", PyArray1::from_vec(py, sols.iter().map(|x| x.status.code()).collect::<Vec<u8>>()))?;
    dict.set_item("force_excess", PyArray1::from_vec(py, pick(&|x| x.excess.force)))?;
    dict.set_item("speed_excess", PyArray1::from_vec(py, pick(&|x| x.excess.speed)))?;
    dict.set_item("motor_angle", PyArray1::from_vec(py, angles))?;
    dict.set_item("solve_time", PyArray1::from_vec(py, out.solve_seconds))?;
    Ok(dict)
}
