//! The braked quarter vehicle on a grade (`crate::judder::quarter_vehicle`), simulated from Python;
//! its configuration read from the Python objects that describe it.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::super::convert::columns_dict;
use super::super::errors::{guarded_polled, InputError};
use super::super::params::params_from;
use super::compensator_from;
use crate::error::EmbError;
use crate::judder::compensation::feed_forward_force;
use crate::judder::disc::FourierBtv;
use crate::judder::linear_emb::LinearEmb;
use crate::judder::quarter_vehicle::{AngleSensing, Brake, QuarterVehicle, Sensing, SpeedSensing, TorqueSensing, VehicleJudder};

/// `embcore.judder.BrakeCorner`, read by attribute: the EMB model (6.1) and the feed-forward.
#[derive(FromPyObject)]
pub struct CornerArg {
    pub kp: f64,
    pub kd: f64,
    pub k_bar: f64,
    pub torque_reference: f64,
    pub mu_hat: f64,
}

/// `embcore.judder.QuarterVehicle`, read by attribute (its grade torque is resolved in Python).
#[derive(FromPyObject)]
pub struct VehicleArg {
    mass: f64,
    wheel_radius: f64,
    wheel_inertia: f64,
}

/// `embcore.judder.ProductionSensing`, read by attribute.
#[derive(FromPyObject)]
pub struct SensingArg {
    torque: String,
    torque_noise_std: f64,
    accelerometer_noise_std: f64,
    accelerometer_bias: f64,
    accelerometer_bandwidth: f64,
    speed: String,
    speed_noise_std: f64,
    teeth: usize,
    pitch_error: f64,
    speed_bias: f64,
    angle: String,
    seed: u64,
}

impl SensingArg {
    fn sensing(&self) -> PyResult<Sensing> {
        let torque = match self.torque.as_str() {
            "sensor" => TorqueSensing::Sensor { noise_std: self.torque_noise_std },
            "deceleration" => TorqueSensing::Deceleration {
                noise_std: self.accelerometer_noise_std,
                bias: self.accelerometer_bias,
                bandwidth: self.accelerometer_bandwidth,
            },
            other => return Err(InputError::new_err(format!("input `sensing.torque` = {other:?} is invalid: allowed \"sensor\" or \"deceleration\""))),
        };
        let speed = match self.speed.as_str() {
            "ideal" => SpeedSensing::Ideal { noise_std: self.speed_noise_std },
            "tone-wheel" => SpeedSensing::ToneWheel { teeth: self.teeth, pitch_error: self.pitch_error },
            other => return Err(InputError::new_err(format!("input `sensing.speed` = {other:?} is invalid: allowed \"ideal\" or \"tone-wheel\""))),
        };
        let angle = match self.angle.as_str() {
            "encoder" => AngleSensing::Encoder,
            "integrated" => AngleSensing::Integrated,
            other => return Err(InputError::new_err(format!("input `sensing.angle` = {other:?} is invalid: allowed \"encoder\" or \"integrated\""))),
        };
        Ok(Sensing { torque, speed, speed_bias: self.speed_bias, angle })
    }
}

/// `embcore.judder.BtvProfile`, read by attribute (its offset is not used).
#[derive(FromPyObject)]
pub struct BtvArg {
    amplitudes: Vec<f64>,
    phases: Vec<f64>,
}

/// Simulate `duration` [s] of the braked quarter vehicle; the columns as float64 arrays.
#[pyfunction]
#[pyo3(signature = (params, corner, vehicle, sensing, profile, *, compensator, duration, grade_torque, initial_speed,
    mu, disc_radius, sample_time, compensate_from))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_vehicle_judder<'py>(
    py: Python<'py>,
    params: &Bound<'_, PyAny>,
    corner: CornerArg,
    vehicle: VehicleArg,
    sensing: SensingArg,
    profile: BtvArg,
    compensator: Option<&Bound<'_, PyAny>>,
    duration: f64,
    grade_torque: f64,
    initial_speed: f64,
    mu: f64,
    disc_radius: f64,
    sample_time: f64,
    compensate_from: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let p = params_from(params)?;
    let sensing_seed = sensing.seed;
    let sensing = sensing.sensing()?;
    let compensator = compensator_from(compensator)?;
    let columns = guarded_polled(py, |poll| {
        for (name, v) in [("duration", duration), ("compensate_from", compensate_from)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(EmbError::InvalidParameter { name, value: v, allowed: "finite and ≥ 0 [s]".into() });
            }
        }
        let brake = Brake { btv: FourierBtv::new(&profile.amplitudes, &profile.phases)?, mu, disc_radius };
        let force = feed_forward_force(corner.torque_reference, corner.mu_hat, disc_radius, p.fcl_max)?;
        let emb = LinearEmb::new(p, corner.kp, corner.kd, corner.k_bar, sample_time, force)?;
        let v = QuarterVehicle { mass: vehicle.mass, wheel_radius: vehicle.wheel_radius, wheel_inertia: vehicle.wheel_inertia, grade_torque };
        let sim = VehicleJudder::new(
            v, brake, emb, compensator, sensing, corner.torque_reference, corner.mu_hat, p.fcl_max, sample_time, initial_speed, sensing_seed,
        )?;
        let steps = (duration / sample_time).round() as u64;
        let from = (compensate_from / sample_time).round() as u64;
        sim.simulate(steps, from, poll)
    })?;
    columns_dict(py, columns.into_named())
}
