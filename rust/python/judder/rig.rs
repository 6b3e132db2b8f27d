//! The judder rig (`crate::judder::rig`) advanced chunk by chunk from Python.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::super::control::controller::PyController;
use super::super::errors::{guarded, InputError};
use super::super::params::params_from;
use super::super::sim::{chunked_run_methods, Chunked, SensorsArg};
use super::super::plant::model_kind;
use super::disc::PyDynamometer;
use super::compensator_from;
use super::quarter_vehicle::CornerArg;
use crate::judder::compensation::feed_forward_force;
use crate::judder::linear_emb::LinearEmb;
use crate::judder::rig::{EmbModel, JudderRig, RigTiming};
use crate::judder::Compensator;
use crate::sim::emb::Emb;

/// The judder rig advanced chunk by chunk.
#[pyclass(module = "embcore._core", name = "JudderRun")]
pub struct PyJudderRun {
    chunked: Chunked<JudderRig>,
}

#[pymethods]
impl PyJudderRun {
    #[new]
    #[pyo3(signature = (params, dynamometer, torque_reference, mu_hat, sensors, *, compensator=None, compensating=true,
        model="linear", corner=None, controller=None, friction="karnopp", substeps=1, control_period=1e-3,
        compensator_period=1e-3, record_period=1e-3))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        params: &Bound<'_, PyAny>,
        dynamometer: &PyDynamometer,
        torque_reference: f64,
        mu_hat: f64,
        sensors: SensorsArg,
        compensator: Option<&Bound<'_, PyAny>>,
        compensating: bool,
        model: &str,
        corner: Option<CornerArg>,
        controller: Option<&PyController>,
        friction: &str,
        substeps: usize,
        control_period: f64,
        compensator_period: f64,
        record_period: f64,
    ) -> PyResult<Self> {
        let p = params_from(params)?;
        let compensator = compensator_from(compensator)?;
        // At rest holding the feed-forward force.
        let force = guarded(|| feed_forward_force(torque_reference, mu_hat, dynamometer.inner.disc_radius, p.fcl_max))?;
        let emb = match model {
            "linear" => {
                let c = corner.ok_or_else(|| InputError::new_err("model = \"linear\" needs the brake corner (kp, kd, k_bar)"))?;
                EmbModel::Linear(guarded(|| LinearEmb::new(p, c.kp, c.kd, c.k_bar, compensator_period, force))?)
            }
            "full" | "reduced" => {
                let kind = model_kind(model, friction, "euler", substeps, "auto", None)?;
                let controller = controller
                    .ok_or_else(|| InputError::new_err(format!("model = {model:?} needs a clamp-force controller")))?
                    .inner
                    .clone();
                let sensors = sensors.config();
                let emb = guarded(|| Emb::new(Emb::plant_holding(p, kind, force)?, controller, sensors, control_period))?;
                EmbModel::ClosedLoop(Box::new(emb))
            }
            other => return Err(InputError::new_err(format!("model = {other:?}; allowed \"linear\", \"full\" or \"reduced\""))),
        };
        let dyno = dynamometer.inner.clone();
        let rig = guarded(|| {
            JudderRig::new(emb, dyno, compensator, torque_reference, mu_hat, RigTiming { compensator_period, record_period }, compensating)
        })?;
        Ok(Self { chunked: Chunked::new(rig, None) })
    }

    /// Change Tb_r [N·m] from the next compensator sample on.
    fn set_torque_reference(&mut self, torque_reference: f64) -> PyResult<()> {
        guarded(|| self.chunked.run.system_mut().set_torque_reference(torque_reference))
    }

    /// Switch the compensator on (from a reset state) or off.
    fn set_compensating(&mut self, on: bool) -> PyResult<()> {
        guarded(|| self.chunked.run.system_mut().set_compensating(on))
    }

    /// Run the first `active_order` harmonics of the rig's AFC (harmonics switched on start from zero).
    fn set_compensator_order(&mut self, active_order: usize) -> PyResult<()> {
        match self.chunked.run.system_mut().compensator_mut() {
            Some(Compensator::Afc(c)) => guarded(|| c.set_active_order(active_order)),
            _ => Err(InputError::new_err("set_compensator_order needs a rig with an AfcCompensator")),
        }
    }
}

chunked_run_methods!(PyJudderRun);
