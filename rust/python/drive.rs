//! Drive cycles (`crate::drive`): a run advanced in chunks from Python, optionally streamed to an
//! MCAP log with the drive layout.

use std::collections::BTreeMap;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::control::controller::PyController;
use super::io::LogArguments;
use super::sim::{chunked_run_methods, Chunked, SensorsArg};
use super::errors::guarded;
use super::judder::disc::PyDynamometer;
use super::judder::lpv::PyLpvCompensator;
use super::params::params_from;
use super::plant::model_kind;
use crate::judder::Compensator;
use crate::drive::run::{CompensationGate, DrivePeriods, DriveRun};
use crate::drive::driver::{DriveCycle, Driver, DriverGains};
use crate::io::schema::DRIVE;
use crate::plant::open_loop::Plant;
use crate::sim::emb::Emb;
use crate::drive::vehicle_corner::{Tyre, VehicleCorner, VehicleParams};

/// `embcore.drive.scenario.VehicleParams`, read by attribute.
#[derive(FromPyObject)]
pub struct VehicleArg {
    mass: f64,
    wheel_radius: f64,
    wheel_inertia: f64,
    drag_area: f64,
    air_density: f64,
    rolling_resistance: f64,
    peak_friction: f64,
    stiffness_factor: f64,
    shape_factor: f64,
}

impl From<VehicleArg> for VehicleParams {
    fn from(v: VehicleArg) -> Self {
        VehicleParams {
            mass: v.mass,
            wheel_radius: v.wheel_radius,
            wheel_inertia: v.wheel_inertia,
            drag_area: v.drag_area,
            air_density: v.air_density,
            rolling_resistance: v.rolling_resistance,
            tyre: Tyre { peak_friction: v.peak_friction, stiffness_factor: v.stiffness_factor, shape_factor: v.shape_factor },
        }
    }
}

/// `embcore.drive.scenario.DriverGains`, read by attribute.
#[derive(FromPyObject)]
pub struct DriverArg {
    speed_gain: f64,
    integral_gain: f64,
    preview: f64,
    max_drive_torque: f64,
    max_brake_torque: f64,
    hold_torque: f64,
    standstill_speed: f64,
}

impl From<DriverArg> for DriverGains {
    fn from(d: DriverArg) -> Self {
        DriverGains {
            speed_gain: d.speed_gain,
            integral_gain: d.integral_gain,
            preview: d.preview,
            max_drive_torque: d.max_drive_torque,
            max_brake_torque: d.max_brake_torque,
            hold_torque: d.hold_torque,
            standstill_speed: d.standstill_speed,
        }
    }
}

/// A drive cycle advanced chunk by chunk; with a log path, each chunk is appended to the MCAP log.
#[pyclass(module = "embcore._core", name = "DriveRun")]
pub struct PyDriveRun {
    chunked: Chunked<DriveRun>,
}

#[pymethods]
impl PyDriveRun {
    #[new]
    #[pyo3(signature = (params, controller, disc, cycle_dt, cycle_speeds, vehicle, driver, sensors, *, compensator=None,
        initial_speed=0.0, mu_hat=0.607, gate_min_torque=10.0, gate_min_wheel_speed=std::f64::consts::PI,
        model="full", friction="karnopp", substeps=1, control_period=1e-3, compensator_period=1e-3,
        vehicle_period=1e-3, driver_period=1e-2, record_period=2e-3, log_path=None, scenario="", metadata=None,
        rows_per_block=500, preview_every=25, flush_period=1.0, channels=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        params: &Bound<'_, PyAny>,
        controller: &PyController,
        disc: &PyDynamometer,
        cycle_dt: f64,
        cycle_speeds: Vec<f64>,
        vehicle: VehicleArg,
        driver: DriverArg,
        sensors: SensorsArg,
        compensator: Option<&PyLpvCompensator>,
        initial_speed: f64,
        mu_hat: f64,
        gate_min_torque: f64,
        gate_min_wheel_speed: f64,
        model: &str,
        friction: &str,
        substeps: usize,
        control_period: f64,
        compensator_period: f64,
        vehicle_period: f64,
        driver_period: f64,
        record_period: f64,
        log_path: Option<String>,
        scenario: &str,
        metadata: Option<BTreeMap<String, String>>,
        rows_per_block: usize,
        preview_every: usize,
        flush_period: f64,
        channels: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let p = params_from(params)?;
        let kind = model_kind(model, friction, "euler", substeps, "auto", None)?;
        let sensors = sensors.config();
        let controller = controller.inner.clone();
        let compensator = compensator.map(|c| Compensator::Lpv(c.inner.clone()));
        let disc = disc.inner.clone();
        guarded(|| {
            let vehicle_params = VehicleParams::from(vehicle);
            let corner = VehicleCorner::new(vehicle_params, initial_speed)?;
            let driver = Driver::new(DriverGains::from(driver), vehicle_params)?;
            let cycle = DriveCycle::new(cycle_dt, &cycle_speeds)?;
            let emb = Emb::new(Plant::new(p, kind, &[0.0, 0.0])?, controller, sensors, control_period)?;
            let gate = CompensationGate { min_torque: gate_min_torque, min_wheel_speed: gate_min_wheel_speed };
            let periods = DrivePeriods {
                control: control_period,
                compensator: compensator_period,
                vehicle: vehicle_period,
                driver: driver_period,
                record: record_period,
            };
            let run = DriveRun::new(corner, driver, cycle, emb, disc, compensator, gate, mu_hat, periods)?;
            let log = LogArguments { path: log_path, scenario, metadata, rows_per_block, preview_every, flush_period, channels }
                .open(DRIVE)?;
            Ok(Self { chunked: Chunked::new(run, log) })
        })
    }

    /// The cycle table's length [s].
    #[getter]
    fn cycle_duration(&self) -> f64 {
        self.chunked.run.system().cycle_duration()
    }

    /// The corner's energy ledger and kinetic energy [J].
    fn energy(&self) -> BTreeMap<&'static str, f64> {
        let e = self.chunked.run.system().energy();
        BTreeMap::from([
            ("drive", e.drive),
            ("brake", e.brake),
            ("resistance", e.resistance),
            ("tyre_slip", e.tyre_slip),
            ("kinetic", self.chunked.run.system().vehicle().kinetic_energy()),
        ])
    }
}

chunked_run_methods!(PyDriveRun);
