//! FMU export (`crate::fmu`) from Python: the configuration an FMU carries, its variables, and the
//! C library (built from `rust/fmi/` by build.rs) that the exporter packs into the FMU.

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use super::control::controller::PyController;
use super::judder::afc::PyAfcCompensator;
use super::judder::lpv::PyLpvCompensator;
use super::errors::{guarded, InputError};
use super::params::params_from;
use super::plant::model_kind;
use super::sim::SensorsArg;
use crate::fmu::variables::UNITS;
use crate::fmu::{FmuConfig, Instance, PlantInput, PlantModel, Unit};
use crate::judder::Compensator;
use crate::plant::open_loop::ModelKind;

/// The FMUs' shared library: FMI 2.0 and 3.0 co-simulation, no Python inside.
static LIBRARY: &[u8] = include_bytes!(env!("EMBCORE_FMI_LIBRARY"));

fn plant_model(friction: &str, substeps: usize, integrator: &str) -> PyResult<PlantModel> {
    match model_kind("full", friction, "euler", substeps, integrator, None)? {
        ModelKind::Full { friction, substeps, scheme } => Ok(PlantModel { friction, substeps, scheme }),
        _ => unreachable!("model_kind(\"full\", …) is the full model"),
    }
}

/// A judder compensator of the bindings (LPV or AFC).
fn compensator_from(any: &Bound<'_, PyAny>) -> PyResult<Compensator> {
    if let Ok(c) = any.extract::<PyRef<'_, PyLpvCompensator>>() {
        return Ok(Compensator::Lpv(c.inner.clone()));
    }
    if let Ok(c) = any.extract::<PyRef<'_, PyAfcCompensator>>() {
        return Ok(Compensator::Afc(c.inner.clone()));
    }
    Err(InputError::new_err("compensator: expected an LPV or AFC compensator (embcore.judder)"))
}

/// The configuration of an FMU of `kind` ("plant", "closed-loop", "controller" or
/// "compensator"), as bytes.
#[pyfunction]
#[pyo3(signature = (kind, params, token, friction="karnopp", substeps=1, integrator="auto", controller=None, control_period=1e-3, sensors=None, compensator=None, input="torque"))]
#[allow(clippy::too_many_arguments)]
pub fn fmu_config<'py>(
    py: Python<'py>,
    kind: &str,
    params: &Bound<'py, PyAny>,
    token: String,
    friction: &str,
    substeps: usize,
    integrator: &str,
    controller: Option<PyRef<'py, PyController>>,
    control_period: f64,
    sensors: Option<SensorsArg>,
    compensator: Option<&Bound<'py, PyAny>>,
    input: &str,
) -> PyResult<Bound<'py, PyBytes>> {
    let params = params_from(params)?;
    let controller = || controller.as_ref().map(|c| c.inner.clone()).ok_or_else(|| InputError::new_err(format!("kind = {kind:?} needs a controller")));
    let unit = match kind {
        "plant" => {
            let input = match input {
                "torque" => PlantInput::TorqueReference,
                "voltage" => PlantInput::Voltage,
                other => return Err(InputError::new_err(format!("input = {other:?}; allowed \"torque\" or \"voltage\""))),
            };
            Unit::Plant { model: plant_model(friction, substeps, integrator)?, input }
        }
        "closed-loop" => Unit::ClosedLoop {
            model: plant_model(friction, substeps, integrator)?,
            controller: controller()?,
            control_period,
            sensors: sensors.map(|s| s.config()).unwrap_or_default(),
        },
        "controller" => Unit::Controller { controller: controller()?, control_period },
        "compensator" => {
            let any = compensator.ok_or_else(|| InputError::new_err("kind = \"compensator\" needs a compensator"))?;
            Unit::Compensator { compensator: compensator_from(any)? }
        }
        other => return Err(InputError::new_err(format!("kind = {other:?}; allowed \"plant\", \"closed-loop\", \"controller\" or \"compensator\""))),
    };
    let config = guarded(|| FmuConfig::new(token, params, unit))?;
    Ok(PyBytes::new(py, &config.to_bytes()))
}

/// The variables of a configuration: one dict per variable, in value-reference order.
#[pyfunction]
pub fn fmu_variables<'py>(py: Python<'py>, config: &[u8]) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let config = guarded(|| FmuConfig::from_bytes(config))?;
    Instance::new(config)
        .variables()
        .iter()
        .map(|v| {
            let d = PyDict::new(py);
            d.set_item("name", &v.name)?;
            d.set_item("value_reference", v.value_reference)?;
            d.set_item("causality", v.causality.name())?;
            d.set_item("variability", v.variability.name())?;
            d.set_item("unit", v.unit)?;
            d.set_item("start", v.start)?;
            d.set_item("description", &v.description)?;
            d.set_item("feedthrough", v.feedthrough)?;
            Ok(d)
        })
        .collect()
}

/// The base period of a configuration: every communication step is a whole multiple of it [s].
#[pyfunction]
pub fn fmu_base_period(config: &[u8]) -> PyResult<f64> {
    Ok(guarded(|| FmuConfig::from_bytes(config))?.base_period())
}

/// Every unit the variables may use, with its exponents of kg, m, s, A and rad.
#[pyfunction]
pub fn fmu_units() -> Vec<(&'static str, [i32; 5])> {
    UNITS.to_vec()
}

/// The FMUs' shared library, built for the platform of this extension.
#[pyfunction]
pub fn fmu_library(py: Python<'_>) -> Bound<'_, PyBytes> {
    PyBytes::new(py, LIBRARY)
}

/// The library's platform folders (FMI 3.0's; FMI 2.0's or None where 2.0 names none) and its
/// file extension.
#[pyfunction]
pub fn fmu_platform() -> (&'static str, Option<&'static str>, &'static str) {
    let fmi2 = env!("EMBCORE_FMI_PLATFORM2");
    (env!("EMBCORE_FMI_PLATFORM3"), (!fmi2.is_empty()).then_some(fmi2), env!("EMBCORE_FMI_EXTENSION"))
}
