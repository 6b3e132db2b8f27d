//! Drive cycles (`crate::drive`): a run advanced in chunks from Python, optionally streamed to an
//! MCAP log with the drive layout.

use std::collections::{BTreeMap, HashMap};

use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::control::PyController;
use super::convert::{columns_dict, sensor_config, LogArguments};
use super::errors::{guarded, guarded_polled, Interrupted};
use super::judder::{PyDynamometer, PyLpvCompensator};
use super::params::params_from;
use super::simulate::model_kind;
use crate::judder::Compensator;
use crate::drive::run::{CompensationGate, DriveColumns, DrivePeriods, DriveRun, Emb};
use crate::drive::driver::{DriveCycle, Driver, DriverGains};
use crate::error::{EmbError, Result};
use crate::io::mcap::LogWriter;
use crate::io::schema::DRIVE;
use crate::plant::open_loop::Plant;
use crate::sim::sensors::Sensors;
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
    run: DriveRun,
    log: Option<LogWriter>,
    interrupted: Interrupted,
}

#[pymethods]
impl PyDriveRun {
    #[new]
    #[pyo3(signature = (params, controller, disc, cycle_dt, cycle_speeds, vehicle, driver, *, compensator=None,
        initial_speed=0.0, mu_hat=0.607, gate_min_torque=10.0, gate_min_wheel_speed=std::f64::consts::PI,
        model="full", friction="karnopp", substeps=1, control_period=1e-3, compensator_period=1e-3,
        vehicle_period=1e-3, driver_period=1e-2, record_period=2e-3, force_noise_std=0.0, force_quantum=0.0,
        counts_per_revolution=None, speed_noise_std=0.0, seed=0, log_path=None, scenario="", metadata=None,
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
        force_noise_std: f64,
        force_quantum: f64,
        counts_per_revolution: Option<f64>,
        speed_noise_std: f64,
        seed: u64,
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
        let sensors = sensor_config(force_noise_std, force_quantum, counts_per_revolution, speed_noise_std, seed);
        let controller = controller.inner.clone();
        let compensator = compensator.map(|c| Compensator::Lpv(c.inner.clone()));
        let disc = disc.inner.clone();
        guarded(|| {
            let vehicle_params = vehicle_from(&vehicle)?;
            let corner = VehicleCorner::new(vehicle_params, initial_speed)?;
            let driver = Driver::new(driver_from(&driver)?, vehicle_params)?;
            let cycle = DriveCycle::new(cycle_dt, &cycle_speeds)?;
            let emb = Emb { plant: Plant::new(p, kind, &[0.0, 0.0])?, controller, sensors: Sensors::new(sensors, control_period)? };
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
            Ok(Self { run, log, interrupted: Interrupted::default() })
        })
    }

    /// Advance `duration` [s]; this chunk's rows as float64 columns (with `final_row`, also the
    /// state at the end, not logged).
    #[pyo3(signature = (duration, final_row=false))]
    fn advance<'py>(&mut self, py: Python<'py>, duration: f64, final_row: bool) -> PyResult<Bound<'py, PyDict>> {
        self.interrupted.check()?;
        let interrupted = &mut self.interrupted;
        let run = &mut self.run;
        let log = &mut self.log;
        let columns = interrupted.note(py, guarded_polled(py, |poll| {
            let periods = run.periods_in(duration)?;
            let mut out = DriveColumns::with_capacity(run.rows_for(periods)?);
            run.run_polled(periods, &mut out, poll)?;
            if let Some(log) = log.as_mut() {
                let slices: Vec<&[f64]> = out.columns.iter().map(|c| c.as_slice()).collect();
                log.append_columns(&slices)?;
            }
            if final_row {
                let t = run.time();
                run.record(t, &mut out);
            }
            Ok(out)
        }))?;
        columns_dict(py, columns.into_named())
    }

    /// Complete the log (remaining rows, summary); idempotent.
    fn finish(&mut self, py: Python<'_>) -> PyResult<()> {
        let log = &mut self.log;
        py.detach(|| guarded(|| log.as_mut().map_or(Ok(()), |l| l.finish())))
    }

    /// Simulated time so far [s].
    #[getter]
    fn time(&self) -> f64 {
        self.run.time()
    }

    /// The cycle table's length [s].
    #[getter]
    fn cycle_duration(&self) -> f64 {
        self.run.cycle_duration()
    }

    /// Rows handed to the log so far.
    #[getter]
    fn logged_rows(&self) -> u64 {
        self.log.as_ref().map_or(0, |l| l.rows())
    }

    /// The corner's energy ledger and kinetic energy [J].
    fn energy(&self) -> BTreeMap<&'static str, f64> {
        let e = self.run.energy();
        BTreeMap::from([
            ("drive", e.drive),
            ("brake", e.brake),
            ("resistance", e.resistance),
            ("tyre_slip", e.tyre_slip),
            ("kinetic", self.run.vehicle().kinetic_energy()),
        ])
    }
}
