//! Drive cycles (`crate::drive`): a run advanced in chunks from Python, optionally streamed to an
//! MCAP log with the drive layout.

use std::collections::{BTreeMap, HashMap};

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
use crate::error::{EmbError, Result};
use crate::io::schema::DRIVE;
use crate::plant::open_loop::Plant;
use crate::sim::emb::Emb;
use crate::drive::vehicle_corner::{Tyre, VehicleCorner, VehicleParams};

/// `table[key]`, or an error naming `group.key`.
fn key(table: &HashMap<String, f64>, group: &str, name: &'static str) -> Result<f64> {
    table.get(name).copied().ok_or_else(|| EmbError::InvalidInput { name, reason: format!("{group}.{name} is missing") })
}

fn vehicle_from(t: &HashMap<String, f64>) -> Result<VehicleParams> {
    let k = |name| key(t, "vehicle", name);
    Ok(VehicleParams {
        mass: k("mass")?,
        wheel_radius: k("wheel_radius")?,
        wheel_inertia: k("wheel_inertia")?,
        drag_area: k("drag_area")?,
        air_density: k("air_density")?,
        rolling_resistance: k("rolling_resistance")?,
        tyre: Tyre { peak_friction: k("peak_friction")?, stiffness_factor: k("stiffness_factor")?, shape_factor: k("shape_factor")? },
    })
}

fn driver_from(t: &HashMap<String, f64>) -> Result<DriverGains> {
    let k = |name| key(t, "driver", name);
    Ok(DriverGains {
        speed_gain: k("speed_gain")?,
        integral_gain: k("integral_gain")?,
        preview: k("preview")?,
        max_drive_torque: k("max_drive_torque")?,
        max_brake_torque: k("max_brake_torque")?,
        hold_torque: k("hold_torque")?,
        standstill_speed: k("standstill_speed")?,
    })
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
        vehicle: HashMap<String, f64>,
        driver: HashMap<String, f64>,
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
        let kind = model_kind(model, friction, "euler", substeps, "auto")?;
        let sensors = sensors.config();
        let controller = controller.inner.clone();
        let compensator = compensator.map(|c| Compensator::Lpv(c.inner.clone()));
        let disc = disc.inner.clone();
        guarded(|| {
            let vehicle_params = vehicle_from(&vehicle)?;
            let corner = VehicleCorner::new(vehicle_params, initial_speed)?;
            let driver = Driver::new(driver_from(&driver)?, vehicle_params)?;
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
