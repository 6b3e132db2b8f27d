//! Brake judder (Ch. 6–7): the dynamometer, the brake-corner model, the LPV and adaptive
//! feed-forward compensators and the judder rig, as thin wrappers over `crate::judder`.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::control::PyController;
use super::convert::{columns_dict, same_length, sensor_config, slice};
use super::errors::{guarded, guarded_polled, InputError, Interrupted};
use super::params::params_from;
use super::simulate::model_kind;
use super::timing::mean_step_ns;
use crate::judder::afc::AfcCompensator;
use crate::judder::corner::{check_order, closed_loop_gains as core_gains, BrakeCorner};
use crate::judder::rig::{ClosedLoopEmb, EmbModel, JudderColumns, JudderRig, LinearEmb, RigTiming};
use crate::judder::lpv::{DenseMatrix, Discretisation, LpvCompensator, LpvGains};
use crate::judder::Compensator;
use crate::judder::disc::{BtvScaling, Dynamometer, FourierBtv, WheelSpeedProfile};
use crate::error::{check_finite, EmbError};
use crate::plant::open_loop::Plant;

fn matrix<'py>(py: Python<'py>, m: DenseMatrix) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, m.values).reshape([m.rows, m.cols])
}

/// The disc on its dynamometer: kinematics, BTV (with its force scaling), sensor noise.
#[pyclass(module = "embcore._core", name = "Dynamometer")]
#[derive(Clone)]
pub struct PyDynamometer {
    pub(super) inner: Dynamometer,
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

/// (kp [s⁻²], kd [s⁻¹]) of the closed-loop model (6.1) from NTOC gains by (5.37).
#[pyfunction]
pub fn closed_loop_gains(params: &Bound<'_, PyAny>, ks: f64, s_sat: f64, omega_sat: f64, xi0: f64) -> PyResult<(f64, f64)> {
    let p = params_from(params)?;
    guarded(|| core_gains(&p, ks, s_sat, omega_sat, xi0))
}

/// The brake-corner model (6.10)–(6.15) at one operating point, with Π (6.29) and Γ (6.32).
#[pyclass(module = "embcore._core", name = "BrakeCorner")]
#[derive(Clone)]
pub struct PyBrakeCorner {
    inner: BrakeCorner,
}

macro_rules! by_order {
    ($order:expr, $w:ident => $body:expr) => {{
        match $order {
            1 => {
                const $w: usize = 3;
                $body
            }
            2 => {
                const $w: usize = 5;
                $body
            }
            _ => {
                const $w: usize = 7;
                $body
            }
        }
    }};
}

#[pymethods]
impl PyBrakeCorner {
    #[new]
    fn new(params: &Bound<'_, PyAny>, torque_reference: f64, mu_hat: f64, disc_radius: f64, kp: f64, kd: f64) -> PyResult<Self> {
        let p = params_from(params)?;
        Ok(Self { inner: guarded(|| BrakeCorner::new(&p, torque_reference, mu_hat, disc_radius, kp, kd))? })
    }

    #[getter]
    fn kp(&self) -> f64 {
        self.inner.kp
    }
    #[getter]
    fn kd(&self) -> f64 {
        self.inner.kd
    }
    #[getter]
    fn k_bar(&self) -> f64 {
        self.inner.k_bar
    }
    #[getter]
    fn operating_angle(&self) -> f64 {
        self.inner.operating_angle
    }
    #[getter]
    fn torque_reference(&self) -> f64 {
        self.inner.torque_reference
    }
    #[getter]
    fn mu_hat(&self) -> f64 {
        self.inner.mu_hat
    }
    #[getter]
    fn disc_radius(&self) -> f64 {
        self.inner.disc_radius
    }

    /// Fcl_ff(Tb_r) (6.17) [N].
    fn feed_forward(&self, torque_reference: f64) -> f64 {
        self.inner.feed_forward(torque_reference)
    }

    /// Π(ω_d) (6.29), shape (2, 2n + 1).
    fn pi<'py>(&self, py: Python<'py>, order: usize, wheel_speed: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guarded(|| {
            check_order(order)?;
            check_finite("wheel_speed", &[wheel_speed])
        })?;
        let m = by_order!(order, W => DenseMatrix::of(&self.inner.pi::<W>(wheel_speed)));
        matrix(py, m)
    }

    /// Γ(ω_d, α_d) (6.32), shape (1, 2n + 1).
    fn gamma<'py>(&self, py: Python<'py>, order: usize, wheel_speed: f64, wheel_acceleration: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guarded(|| {
            check_order(order)?;
            check_finite("wheel_speed", &[wheel_speed, wheel_acceleration])
        })?;
        let m = by_order!(order, W => DenseMatrix::of(&self.inner.gamma::<W>(wheel_speed, wheel_acceleration)));
        matrix(py, m)
    }
}

fn method_from(method: &str) -> PyResult<Discretisation> {
    match method {
        "euler" => Ok(Discretisation::ForwardEuler),
        "tustin" => Ok(Discretisation::Tustin),
        "tustin-prewarped" => Ok(Discretisation::TustinPrewarped),
        other => Err(InputError::new_err(format!(
            "method = {other:?}; allowed \"euler\", \"tustin\" or \"tustin-prewarped\""
        ))),
    }
}

/// The LPV compensator (6.33) with run-time discretisation; usable standalone.
#[pyclass(module = "embcore._core", name = "LpvCompensator")]
#[derive(Clone)]
pub struct PyLpvCompensator {
    pub(super) inner: LpvCompensator,
}

#[pymethods]
impl PyLpvCompensator {
    #[new]
    #[allow(clippy::too_many_arguments)]
    fn new(
        corner: &PyBrakeCorner,
        order: usize,
        kx: [f64; 2],
        observer_gain: Vec<f64>,
        method: &str,
        sample_time: f64,
        acceleration_bandwidth: f64,
        fcl_max: f64,
    ) -> PyResult<Self> {
        let method = method_from(method)?;
        let gains = LpvGains { kx, observer: observer_gain };
        let inner = guarded(|| LpvCompensator::new(corner.inner, order, &gains, method, sample_time, acceleration_bandwidth, fcl_max))?;
        Ok(Self { inner })
    }

    /// Fcl_r [N] from the measured brake torque [N·m], Tb_r [N·m] and wheel speed [rad/s].
    fn step(&mut self, measured_brake_torque: f64, torque_reference: f64, wheel_speed: f64) -> PyResult<f64> {
        guarded(|| check_finite("step inputs", &[measured_brake_torque, torque_reference, wheel_speed]))?;
        Ok(self.inner.step_measured(measured_brake_torque, torque_reference, wheel_speed))
    }

    /// ū [N] from e_b [N·m] for a known (ω_d [rad/s], α_d [rad/s²]) (no estimator, no limits).
    fn step_scheduled(&mut self, brake_torque_error: f64, wheel_speed: f64, wheel_acceleration: f64) -> PyResult<f64> {
        guarded(|| check_finite("step inputs", &[brake_torque_error, wheel_speed, wheel_acceleration]))?;
        Ok(self.inner.step_scheduled(brake_torque_error, wheel_speed, wheel_acceleration))
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    /// [x̂, ŵ] at the last step.
    fn estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.estimate())
    }

    #[getter]
    fn acceleration_estimate(&self) -> f64 {
        self.inner.acceleration_estimate()
    }
    #[getter]
    fn saturated_steps(&self) -> u64 {
        self.inner.saturated_steps()
    }
    #[getter]
    fn order(&self) -> usize {
        self.inner.order()
    }
    #[getter]
    fn sample_time(&self) -> f64 {
        self.inner.sample_time()
    }
    #[getter]
    fn method(&self) -> &'static str {
        match self.inner.method() {
            Discretisation::ForwardEuler => "euler",
            Discretisation::Tustin => "tustin",
            Discretisation::TustinPrewarped => "tustin-prewarped",
        }
    }

    /// (Ac, Bc, Cc) of (6.33) at (ω_d, α_d): shapes (D, D), (D, 1), (1, D).
    #[allow(clippy::type_complexity)]
    fn continuous_matrices<'py>(
        &self,
        py: Python<'py>,
        wheel_speed: f64,
        wheel_acceleration: f64,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        guarded(|| check_finite("wheel_speed", &[wheel_speed, wheel_acceleration]))?;
        let (a, b, c) = self.inner.continuous_matrices(wheel_speed, wheel_acceleration);
        Ok((matrix(py, a)?, matrix(py, b)?, matrix(py, c)?))
    }

    /// (Ad, Bd, Cd, Dd) of (6.40)/(6.41) at (ω_d, α_d).
    #[allow(clippy::type_complexity)]
    fn discrete_matrices<'py>(
        &self,
        py: Python<'py>,
        wheel_speed: f64,
        wheel_acceleration: f64,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, f64)> {
        guarded(|| check_finite("wheel_speed", &[wheel_speed, wheel_acceleration]))?;
        let (a, b, c, d) = self.inner.discrete_matrices(wheel_speed, wheel_acceleration);
        Ok((matrix(py, a)?, matrix(py, b)?, matrix(py, c)?, d))
    }

    /// Mean cost of one `step` [ns] over `steps` calls (a copy; this compensator is untouched).
    fn time_steps(&self, py: Python<'_>, steps: usize) -> f64 {
        let mut c = self.inner.clone();
        mean_step_ns(py, steps, |k| {
            let phase = (k % 1000) as f64 * 1e-3;
            let torque = 100.0 + 15.0 * (std::f64::consts::TAU * 5.0 * phase).cos();
            c.step_measured(std::hint::black_box(torque), 100.0, std::hint::black_box(31.4 - 2.0 * phase))
        })
    }
}

/// The adaptive feed-forward compensator (7.2), forward Euler; usable standalone.
#[pyclass(module = "embcore._core", name = "AfcCompensator")]
#[derive(Clone)]
pub struct PyAfcCompensator {
    inner: AfcCompensator,
}

#[pymethods]
impl PyAfcCompensator {
    #[new]
    fn new(corner: &PyBrakeCorner, order: usize, gain: Vec<f64>, sample_time: f64, acceleration_bandwidth: f64, fcl_max: f64) -> PyResult<Self> {
        let inner = guarded(|| AfcCompensator::new(corner.inner, order, &gain, sample_time, acceleration_bandwidth, fcl_max))?;
        Ok(Self { inner })
    }

    /// Fcl_r [N] from the measured brake torque [N·m], Tb_r [N·m], disc angle [rad] and wheel speed [rad/s].
    fn step(&mut self, measured_brake_torque: f64, torque_reference: f64, disc_angle: f64, wheel_speed: f64) -> PyResult<f64> {
        guarded(|| check_finite("step inputs", &[measured_brake_torque, torque_reference, disc_angle, wheel_speed]))?;
        Ok(self.inner.step_measured(measured_brake_torque, torque_reference, disc_angle, wheel_speed))
    }

    /// ū [N] from e_b [N·m] for a known (θd [rad], ω_d [rad/s], α_d [rad/s²]) (no estimator, no limits).
    fn step_scheduled(&mut self, brake_torque_error: f64, disc_angle: f64, wheel_speed: f64, wheel_acceleration: f64) -> PyResult<f64> {
        guarded(|| check_finite("step inputs", &[brake_torque_error, disc_angle, wheel_speed, wheel_acceleration]))?;
        Ok(self.inner.step_scheduled(brake_torque_error, disc_angle, wheel_speed, wheel_acceleration))
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    fn set_active_order(&mut self, active_order: usize) -> PyResult<()> {
        guarded(|| self.inner.set_active_order(active_order))
    }

    /// γ̂ (2n + 1).
    fn parameters<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.parameters().to_vec())
    }

    /// ŵ = Φ(θd)·γ̂ at `disc_angle` [rad].
    fn estimate<'py>(&self, py: Python<'py>, disc_angle: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded(|| check_finite("disc_angle", &[disc_angle]))?;
        Ok(PyArray1::from_vec(py, self.inner.estimate(disc_angle)))
    }

    #[getter]
    fn gain(&self) -> Vec<f64> {
        self.inner.gains().to_vec()
    }
    #[getter]
    fn order(&self) -> usize {
        self.inner.order()
    }
    #[getter]
    fn active_order(&self) -> usize {
        self.inner.active_order()
    }
    #[getter]
    fn sample_time(&self) -> f64 {
        self.inner.sample_time()
    }
    #[getter]
    fn acceleration_estimate(&self) -> f64 {
        self.inner.acceleration_estimate()
    }
    #[getter]
    fn saturated_steps(&self) -> u64 {
        self.inner.saturated_steps()
    }

    /// Mean cost of one `step` [ns] over `steps` calls (a copy; this compensator is untouched).
    fn time_steps(&self, py: Python<'_>, steps: usize) -> f64 {
        let mut c = self.inner.clone();
        mean_step_ns(py, steps, |k| {
            let t = (k % 1000) as f64 * 4e-3;
            let speed = 31.4 - 2.0 * t;
            let angle = 31.4 * t - t * t;
            let torque = 150.0 + 15.0 * angle.cos();
            c.step_measured(std::hint::black_box(torque), 150.0, std::hint::black_box(angle), std::hint::black_box(speed))
        })
    }
}

/// A copy of an `LpvCompensator` or `AfcCompensator` (None: none).
pub(super) fn compensator_from(compensator: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Compensator>> {
    let Some(c) = compensator else { return Ok(None) };
    if let Ok(lpv) = c.cast::<PyLpvCompensator>() {
        Ok(Some(Compensator::Lpv(lpv.borrow().inner.clone())))
    } else if let Ok(afc) = c.cast::<PyAfcCompensator>() {
        Ok(Some(Compensator::Afc(afc.borrow().inner.clone())))
    } else {
        Err(InputError::new_err("compensator must be an LpvCompensator, an AfcCompensator or None"))
    }
}

/// The judder rig advanced chunk by chunk.
#[pyclass(module = "embcore._core", name = "JudderRun")]
pub struct PyJudderRun {
    rig: JudderRig,
    interrupted: Interrupted,
}

#[pymethods]
impl PyJudderRun {
    #[new]
    #[pyo3(signature = (params, dynamometer, torque_reference, mu_hat, compensator=None, compensating=true, model="linear",
        kp=0.0, kd=0.0, k_bar=0.0, controller=None, friction="karnopp", substeps=1, control_period=1e-3,
        compensator_period=1e-3, record_period=1e-3, force_noise_std=0.0, force_quantum=0.0, counts_per_revolution=None,
        speed_noise_std=0.0, seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        params: &Bound<'_, PyAny>,
        dynamometer: &PyDynamometer,
        torque_reference: f64,
        mu_hat: f64,
        compensator: Option<&Bound<'_, PyAny>>,
        compensating: bool,
        model: &str,
        kp: f64,
        kd: f64,
        k_bar: f64,
        controller: Option<&PyController>,
        friction: &str,
        substeps: usize,
        control_period: f64,
        compensator_period: f64,
        record_period: f64,
        force_noise_std: f64,
        force_quantum: f64,
        counts_per_revolution: Option<f64>,
        speed_noise_std: f64,
        seed: u64,
    ) -> PyResult<Self> {
        let p = params_from(params)?;
        let compensator = compensator_from(compensator)?;
        let emb = match model {
            "linear" => {
                let force = torque_reference / (2.0 * mu_hat * dynamometer.inner.disc_radius);
                EmbModel::Linear(guarded(|| LinearEmb::new(p, kp, kd, k_bar, compensator_period, force))?)
            }
            "full" | "reduced" => {
                let kind = model_kind(model, friction, "euler", substeps, "auto")?;
                let controller = controller
                    .ok_or_else(|| InputError::new_err(format!("model = {model:?} needs a clamp-force controller")))?
                    .inner
                    .clone();
                let sensors = sensor_config(force_noise_std, force_quantum, counts_per_revolution, speed_noise_std, seed);
                let emb = guarded(|| {
                    if !(mu_hat.is_finite() && mu_hat > 0.0) {
                        return Err(EmbError::InvalidParameter { name: "mu_hat", value: mu_hat, allowed: "finite and > 0 [-]".into() });
                    }
                    let force = torque_reference / (2.0 * mu_hat * dynamometer.inner.disc_radius);
                    if !(force.is_finite() && force > 0.0 && force <= p.fcl_max) {
                        return Err(EmbError::InvalidParameter {
                            name: "torque_reference",
                            value: torque_reference,
                            allowed: format!("finite, > 0 and ≤ 2·mu_hat·rd·Fcl_max [N·m]"),
                        });
                    }
                    // At rest holding the feed-forward force, current loop settled.
                    let theta = crate::plant::stiffness::motor_angle(&p, force)?;
                    let current = p.n * force / p.kt;
                    let x0 = [theta, 0.0, current, p.rm * current / p.kci];
                    let x0: &[f64] = if matches!(kind, crate::plant::open_loop::ModelKind::Full { .. }) { &x0 } else { &x0[..2] };
                    let plant = Plant::new(p, kind, x0)?;
                    ClosedLoopEmb::new(plant, controller, sensors, control_period)
                })?;
                EmbModel::ClosedLoop(Box::new(emb))
            }
            other => return Err(InputError::new_err(format!("model = {other:?}; allowed \"linear\", \"full\" or \"reduced\""))),
        };
        let dyno = dynamometer.inner.clone();
        let rig = guarded(|| {
            JudderRig::new(emb, dyno, compensator, torque_reference, mu_hat, RigTiming { compensator_period, record_period }, compensating)
        })?;
        Ok(Self { rig, interrupted: Interrupted::default() })
    }

    /// Advance `duration` [s]; this chunk's rows as float64 columns (with `final_row`, also the
    /// state at the end).
    #[pyo3(signature = (duration, final_row=false))]
    fn advance<'py>(&mut self, py: Python<'py>, duration: f64, final_row: bool) -> PyResult<Bound<'py, PyDict>> {
        self.interrupted.check()?;
        let interrupted = &mut self.interrupted;
        let rig = &mut self.rig;
        let columns = interrupted.note(py, guarded_polled(py, |poll| {
            let periods = rig.periods_in(duration)?;
            let mut out = JudderColumns::with_capacity(rig.rows_for(periods)?);
            rig.run_polled(periods, &mut out, poll)?;
            if final_row {
                let t = rig.time();
                rig.record(t, &mut out);
            }
            Ok(out)
        }))?;
        columns_dict(py, columns.into_named())
    }

    /// Change Tb_r [N·m] from the next compensator sample on.
    fn set_torque_reference(&mut self, torque_reference: f64) -> PyResult<()> {
        guarded(|| self.rig.set_torque_reference(torque_reference))
    }

    /// Switch the compensator on (from a reset state) or off.
    fn set_compensating(&mut self, on: bool) -> PyResult<()> {
        guarded(|| self.rig.set_compensating(on))
    }

    /// Run the first `active_order` harmonics of the rig's AFC (harmonics switched on start from zero).
    fn set_compensator_order(&mut self, active_order: usize) -> PyResult<()> {
        match self.rig.compensator_mut() {
            Some(Compensator::Afc(c)) => guarded(|| c.set_active_order(active_order)),
            _ => Err(InputError::new_err("set_compensator_order needs a rig with an AfcCompensator")),
        }
    }

    #[getter]
    fn time(&self) -> f64 {
        self.rig.time()
    }
}
