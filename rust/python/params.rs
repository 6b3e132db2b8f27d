//! Reading an `embcore.Params` (any object with the thesis-named attributes) into `EmbParams`,
//! and an `embcore.Stiffness` into the core's curve.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use super::errors::{guarded, InputError};
use crate::params::EmbParams;
use crate::plant::friction::Friction;
use crate::plant::stiffness::{Polynomial, Stiffness, Table};

/// An `embcore.Stiffness` (attributes `kind`, `coefficients`, `motor_angle`, `clamp_force`).
pub fn stiffness_from(obj: &Bound<'_, PyAny>) -> PyResult<Stiffness> {
    let attribute = |name: &str| -> PyResult<Vec<f64>> {
        obj.getattr(name).and_then(|v| v.extract::<Vec<f64>>()).map_err(|_| {
            PyTypeError::new_err(format!("stiffness must be an embcore.Stiffness (field `{name}` missing or not a list of floats)"))
        })
    };
    let kind: String = obj
        .getattr("kind")
        .and_then(|v| v.extract())
        .map_err(|_| PyTypeError::new_err("stiffness must be an embcore.Stiffness (field `kind` missing or not a str)"))?;
    match kind.as_str() {
        "cubic" => match attribute("coefficients")?[..] {
            [k1, k2] => Ok(Stiffness::Cubic { k1, k2 }),
            _ => Err(crate::python::errors::ParameterError::new_err("parameter `stiffness.coefficients`: the cubic has two, (k1, k2)")),
        },
        "polynomial" => {
            let c = attribute("coefficients")?;
            guarded(|| Polynomial::new(&c)).map(Stiffness::Polynomial)
        }
        "table" => {
            let (angle, force) = (attribute("motor_angle")?, attribute("clamp_force")?);
            guarded(|| Table::new(&angle, &force)).map(Stiffness::Table)
        }
        other => Err(InputError::new_err(format!(
            "stiffness.kind = {other:?}; allowed \"cubic\", \"polynomial\" or \"table\""
        ))),
    }
}

/// The friction of a parameter object: its `friction` when set (an `embcore.Friction` with
/// `kind` "thesis" or "lugre" and `sigma0`, `sigma1`), else the thesis' (3.9)–(3.12).
fn params_friction(obj: &Bound<'_, PyAny>) -> PyResult<Friction> {
    let friction = match obj.getattr("friction") {
        Ok(f) if !f.is_none() => f,
        _ => return Ok(Friction::Thesis),
    };
    let kind: String = friction
        .getattr("kind")
        .and_then(|v| v.extract())
        .map_err(|_| PyTypeError::new_err("friction must be an embcore.Friction (field `kind` missing or not a str)"))?;
    let get = |name: &str| -> PyResult<f64> {
        friction.getattr(name).and_then(|v| v.extract::<f64>()).map_err(|_| {
            PyTypeError::new_err(format!("friction must be an embcore.Friction (field `{name}` missing or not a float)"))
        })
    };
    match kind.as_str() {
        "thesis" => Ok(Friction::Thesis),
        "lugre" => Ok(Friction::LuGre { sigma0: get("sigma0")?, sigma1: get("sigma1")? }),
        other => Err(InputError::new_err(format!("friction.kind = {other:?}; allowed \"thesis\" or \"lugre\""))),
    }
}

/// The curve of a parameter object: its `stiffness` when set (not None), else the cubic (3.8)
/// on its `k1`, `k2`.
fn params_stiffness(obj: &Bound<'_, PyAny>, k1: f64, k2: f64) -> PyResult<Stiffness> {
    match obj.getattr("stiffness") {
        Ok(s) if !s.is_none() => stiffness_from(&s),
        _ => Ok(Stiffness::Cubic { k1, k2 }),
    }
}

pub fn params_from(obj: &Bound<'_, PyAny>) -> PyResult<EmbParams> {
    let get = |name: &str| -> PyResult<f64> {
        obj.getattr(name).and_then(|v| v.extract::<f64>()).map_err(|_| {
            PyTypeError::new_err(format!(
                "params must be an embcore.Params (field `{name}` missing or not a float)"
            ))
        })
    };
    let p = EmbParams {
        j: get("J")?,
        kt: get("Kt")?,
        kb: get("Kb")?,
        lm: get("Lm")?,
        n: get("N")?,
        rm: get("Rm")?,
        stiffness: params_stiffness(obj, get("k1")?, get("k2")?)?,
        friction: params_friction(obj)?,
        tc: get("TC")?,
        ts0: get("Ts0")?,
        tv: get("Tv")?,
        mu_s: get("mu_s")?,
        omega_s: get("omega_s")?,
        eps: get("eps")?,
        eps_v: get("eps_v")?,
        kcp: get("kcp")?,
        kci: get("kci")?,
        current_loop_period: get("current_loop_period")?,
        fcl_max: get("Fcl_max")?,
        tm_max: get("Tm_max")?,
        vq_max: get("vq_max")?,
        omega_max: get("omega_max")?,
        i_max: current_limit(obj)?,
    };
    guarded(|| p.validate())?;
    Ok(p)
}

/// `i_max`, or Tm_max/Kt when it is None (the default: the current limit follows the torque limit).
fn current_limit(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    let missing = || PyTypeError::new_err("params must be an embcore.Params (field `i_max` missing or not a float or None)");
    let value = obj.getattr("i_max").map_err(|_| missing())?;
    if value.is_none() {
        let (tm_max, kt) = (obj.getattr("Tm_max")?.extract::<f64>()?, obj.getattr("Kt")?.extract::<f64>()?);
        return Ok(tm_max / kt);
    }
    value.extract::<f64>().map_err(|_| missing())
}

/// Validate a parameter object; raises ParameterError naming the field.
#[pyfunction]
pub fn check_params(params: &Bound<'_, PyAny>) -> PyResult<()> {
    params_from(params).map(|_| ())
}

/// A parameter set of the thesis by name — `"nominal"` (Table 3.1) or `"optimised"` (Table 4.3) —
/// as (field, value) pairs in field order: the one place their values are written.
#[pyfunction]
pub fn parameter_set(name: &str) -> PyResult<Vec<(&'static str, f64)>> {
    let p = match name {
        "nominal" => EmbParams::nominal(),
        "optimised" => EmbParams::optimised(),
        other => return Err(InputError::new_err(format!("parameter set {other:?} is unknown; allowed \"nominal\" or \"optimised\""))),
    };
    let (k1, k2) = p.stiffness.cubic_coefficients().expect("the thesis' sets use the cubic (3.8)");
    let mut fields = p.fields().to_vec();
    fields.extend([("k1", k1), ("k2", k2)]);
    Ok(fields)
}
