//! The disc on its dynamometer (`crate::judder::disc`).

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use super::super::convert::{same_length, slice};
use super::super::errors::{guarded, InputError};
use super::super::params::params_from;
use crate::error::EmbError;
use crate::judder::disc::{BtvScaling, Dynamometer, FourierBtv, WheelSpeedProfile};

/// The disc on its dynamometer: kinematics, BTV (with its force scaling), sensor noise.
#[pyclass(module = "embcore._core", name = "Dynamometer")]
#[derive(Clone)]
pub struct PyDynamometer {
    pub(in crate::python) inner: Dynamometer,
}

/// `embcore.judder.BtvProfile`, read by attribute.
#[derive(FromPyObject)]
pub struct BtvProfileArg {
    offset: f64,
    amplitudes: Vec<f64>,
    phases: Vec<f64>,
    reference_force: f64,
}

/// `embcore.judder.WheelSpeed`, read by attribute.
#[derive(FromPyObject)]
pub struct WheelSpeedArg {
    kind: String,
    speed: f64,
    acceleration: f64,
    dt: f64,
    speeds: Vec<f64>,
}

#[pymethods]
impl PyDynamometer {
    #[new]
    #[pyo3(signature = (params, profile, wheel, *, scaling, mu, disc_radius, initial_angle, torque_noise_std,
        wheel_speed_noise_std, seed))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        params: &Bound<'_, PyAny>,
        profile: BtvProfileArg,
        wheel: WheelSpeedArg,
        scaling: &str,
        mu: f64,
        disc_radius: f64,
        initial_angle: f64,
        torque_noise_std: f64,
        wheel_speed_noise_std: f64,
        seed: u64,
    ) -> PyResult<Self> {
        let p = params_from(params)?;
        let BtvProfileArg { offset, amplitudes, phases, reference_force } = profile;
        let scaling = match scaling {
            "fixed" => BtvScaling::Fixed,
            "stiffness" => BtvScaling::Stiffness { reference_force },
            "proportional" => BtvScaling::Proportional { reference_force },
            other => {
                return Err(InputError::new_err(format!(
                    "scaling = {other:?}; allowed \"fixed\", \"stiffness\" or \"proportional\""
                )))
            }
        };
        let inner = guarded(|| {
            let profile = match wheel.kind.as_str() {
                "constant" => WheelSpeedProfile::Constant { speed: wheel.speed },
                "ramp" => WheelSpeedProfile::Ramp { initial_speed: wheel.speed, acceleration: wheel.acceleration },
                "samples" => WheelSpeedProfile::samples(wheel.dt, &wheel.speeds)?,
                other => {
                    return Err(EmbError::InvalidInput {
                        name: "wheel",
                        reason: format!("{other:?}; allowed \"constant\", \"ramp\" or \"samples\""),
                    })
                }
            };
            let btv = FourierBtv::with_offset(offset, &amplitudes, &phases)?;
            Dynamometer::new(p, btv, scaling, mu, disc_radius, initial_angle, profile, torque_noise_std, wheel_speed_noise_std, seed)
        })?;
        Ok(Self { inner })
    }

    /// (angle [rad], speed [rad/s], acceleration [rad/s²]) of the disc at each time [s].
    #[allow(clippy::type_complexity)]
    fn disc_state<'py>(
        &self,
        py: Python<'py>,
        time: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let t = guarded(|| slice("time", &time))?;
        let (mut a, mut s, mut c) = (Vec::with_capacity(t.len()), Vec::with_capacity(t.len()), Vec::with_capacity(t.len()));
        for &ti in t {
            let d = self.inner.disc(ti.max(0.0));
            a.push(d.angle);
            s.push(d.speed);
            c.push(d.acceleration);
        }
        Ok((PyArray1::from_vec(py, a), PyArray1::from_vec(py, s), PyArray1::from_vec(py, c)))
    }

    /// Tbtv at each (disc angle [rad], clamp force [N]) with the scaling applied [N·m].
    fn torque_variation<'py>(
        &self,
        py: Python<'py>,
        disc_angle: PyReadonlyArray1<'py, f64>,
        clamp_force: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (angle, force) = guarded(|| {
            let angle = slice("disc_angle", &disc_angle)?;
            let force = slice("clamp_force", &clamp_force)?;
            same_length(["disc_angle", "clamp_force"], angle, force)?;
            Ok((angle, force))
        })?;
        let mut dyno = self.inner.clone();
        let out: Vec<f64> = angle.iter().zip(force).map(|(&a, &f)| dyno.torque_variation(a, f)).collect();
        Ok(PyArray1::from_vec(py, out))
    }
}

