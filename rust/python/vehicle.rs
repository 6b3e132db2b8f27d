//! The braked quarter vehicle with production-car sensing (`crate::judder::quarter_vehicle`), as one function.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::columns_dict;
use super::errors::{guarded_polled, InputError};
use super::judder::compensator_from;
use super::params::params_from;
use crate::judder::rig::LinearEmb;
use crate::judder::quarter_vehicle::{AngleSensing, Brake, QuarterVehicle, Sensing, SpeedSensing, TorqueSensing, VehicleJudder};
use crate::judder::disc::FourierBtv;
use crate::error::EmbError;

/// Simulate `duration` [s] of the braked quarter vehicle; the columns as float64 arrays.
#[pyfunction]
#[pyo3(signature = (params, amplitudes, phases, mu, disc_radius, mass, wheel_radius, wheel_inertia, grade_torque,
    kp, kd, k_bar, torque_reference, mu_hat, sample_time, duration, initial_speed, compensator=None, compensate_from=0.0,
    torque_sensing="sensor", torque_noise_std=0.0, accelerometer_noise_std=0.0, accelerometer_bias=0.0,
    accelerometer_bandwidth=50.0, speed_sensing="ideal", speed_noise_std=0.0, teeth=48, pitch_error=0.0, speed_bias=0.0, angle_sensing="encoder", seed=0))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_vehicle_judder<'py>(
    py: Python<'py>,
    params: &Bound<'_, PyAny>,
    amplitudes: Vec<f64>,
    phases: Vec<f64>,
    mu: f64,
    disc_radius: f64,
    mass: f64,
    wheel_radius: f64,
    wheel_inertia: f64,
    grade_torque: f64,
    kp: f64,
    kd: f64,
    k_bar: f64,
    torque_reference: f64,
    mu_hat: f64,
    sample_time: f64,
    duration: f64,
    initial_speed: f64,
    compensator: Option<&Bound<'_, PyAny>>,
    compensate_from: f64,
    torque_sensing: &str,
    torque_noise_std: f64,
    accelerometer_noise_std: f64,
    accelerometer_bias: f64,
    accelerometer_bandwidth: f64,
    speed_sensing: &str,
    speed_noise_std: f64,
    teeth: usize,
    pitch_error: f64,
    speed_bias: f64,
    angle_sensing: &str,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let p = params_from(params)?;
    let torque = match torque_sensing {
        "sensor" => TorqueSensing::Sensor { noise_std: torque_noise_std },
        "deceleration" => TorqueSensing::Deceleration { noise_std: accelerometer_noise_std, bias: accelerometer_bias, bandwidth: accelerometer_bandwidth },
        other => return Err(InputError::new_err(format!("input `torque_sensing` = {other:?} is invalid: allowed \"sensor\" or \"deceleration\""))),
    };
    let speed = match speed_sensing {
        "ideal" => SpeedSensing::Ideal { noise_std: speed_noise_std },
        "tone-wheel" => SpeedSensing::ToneWheel { teeth, pitch_error },
        other => return Err(InputError::new_err(format!("input `speed_sensing` = {other:?} is invalid: allowed \"ideal\" or \"tone-wheel\""))),
    };
    let angle = match angle_sensing {
        "encoder" => AngleSensing::Encoder,
        "integrated" => AngleSensing::Integrated,
        other => return Err(InputError::new_err(format!("input `angle_sensing` = {other:?} is invalid: allowed \"encoder\" or \"integrated\""))),
    };
    let sensing = Sensing { torque, speed, speed_bias, angle };
    let compensator = compensator_from(compensator)?;
    let columns = guarded_polled(py, |poll| {
            for (name, v) in [("duration", duration), ("compensate_from", compensate_from)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(EmbError::InvalidParameter { name, value: v, allowed: "finite and ≥ 0 [s]".into() });
                }
            }
            let btv = FourierBtv::new(&amplitudes, &phases)?;
            let brake = Brake { btv, mu, disc_radius };
            let emb = LinearEmb::new(p, kp, kd, k_bar, sample_time, torque_reference / (2.0 * mu_hat * disc_radius))?;
            let vehicle = QuarterVehicle { mass, wheel_radius, wheel_inertia, grade_torque };
            let mut sim = VehicleJudder::new(
                vehicle, brake, emb, compensator, sensing, torque_reference, mu_hat, p.fcl_max, sample_time, initial_speed, seed,
            )?;
            let steps = (duration / sample_time).round() as usize;
            let from = (compensate_from / sample_time).round() as usize;
            sim.run_polled(steps, from, poll)
    })?;
    columns_dict(py, columns.into_named())
}
