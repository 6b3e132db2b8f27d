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

#[pymethods]
impl PyDynamometer {
    #[new]
    #[pyo3(signature = (params, offset, amplitudes, phases, scaling, reference_force, mu, disc_radius, initial_angle,
        wheel, wheel_speed, wheel_acceleration, wheel_dt, wheel_speeds, torque_noise_std, wheel_speed_noise_std, seed))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        params: &Bound<'_, PyAny>,
        offset: f64,
        amplitudes: Vec<f64>,
        phases: Vec<f64>,
        scaling: &str,
        reference_force: f64,
        mu: f64,
        disc_radius: f64,
        initial_angle: f64,
        wheel: &str,
        wheel_speed: f64,
        wheel_acceleration: f64,
        wheel_dt: f64,
        wheel_speeds: Vec<f64>,
        torque_noise_std: f64,
        wheel_speed_noise_std: f64,
        seed: u64,
    ) -> PyResult<Self> {
        let p = params_from(params)?;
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
            let profile = match wheel {
                "constant" => WheelSpeedProfile::Constant { speed: wheel_speed },
                "ramp" => WheelSpeedProfile::Ramp { initial_speed: wheel_speed, acceleration: wheel_acceleration },
                "samples" => WheelSpeedProfile::samples(wheel_dt, &wheel_speeds)?,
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

