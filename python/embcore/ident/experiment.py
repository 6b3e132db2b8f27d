"""Identification experiments on the simulator (Sec. 4.3): the designed clamp-force trajectory
tracked in closed loop by an existing controller on the full-order model, as on the hardware,
with noisy measured torque, clamp force and speed; or data from the identification model itself
(exact torque, output noise only) for checking an estimator without model mismatch.

Sampling: everything is sampled at ``sample_time`` (1 ms). The controller runs at that rate on
the measured force and speed. The measured torque of sample k is the mean of Kt·iq over
[t_k, t_k+1) (trapezoidal rule over the 5 kHz current samples; the identification model holds
the torque over the sample, and a plain sample of iq at t_k lags by half a sample, which costs
the fit 0.6 rad/s of speed residual) plus white noise of ``torque_std``; clamp force and speed are the values the
controller saw at t_k, with white noise of ``force_std`` and ``speed_std``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore._arrays import as_vector
from embcore.control import Ntoc, Sensors, friction_eps_for, simulate_closed_loop
from embcore.control.controllers import ClampForceController
from embcore.control.references import Samples
from embcore.errors import InputError
from embcore.params import Params

from .design import ExperimentDesign
from .model import simulate_identification_model

if TYPE_CHECKING:
    import polars as pl

__all__ = ["Experiment", "SensorNoise", "designed_force", "model_experiment", "run_experiment", "step_force"]

FloatArray = NDArray[np.float64]
_CURRENT_LOOP_RATE = 5000


@dataclass(frozen=True)
class SensorNoise:
    """White measurement noise (standard deviations).

    Attributes
    ----------
    force_std : float
        Clamp force [N].
    speed_std : float
        Motor speed [rad/s].
    torque_std : float
        Measured motor torque [N·m] (the thesis' PEM found 0.0142).
    """

    force_std: float = 20.0
    speed_std: float = 1.0
    torque_std: float = 0.014

    def __post_init__(self) -> None:
        for name in ("force_std", "speed_std", "torque_std"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise InputError(f"input `{name}` = {value} is invalid: must be finite and ≥ 0")


@dataclass(frozen=True)
class Experiment:
    """One identification experiment: n torque samples, n + 1 output samples.

    Attributes
    ----------
    name : str
    time : ndarray (n + 1,)
        Sample instants [s].
    torque : ndarray (n,)
        Measured motor torque, sample k held over [t_k, t_k+1) [N·m].
    measurements : ndarray (n + 1, 2)
        Measured [clamp force N, motor speed rad/s].
    clamp_force_reference : ndarray (n + 1,)
        What the controller tracked [N] (NaN for open-loop data).
    true_torque : ndarray (n,)
        Torque without noise [N·m].
    true_outputs : ndarray (n + 1, 2)
        [Fcl, ω] without noise.
    sample_time : float
    seed : int
    """

    name: str
    time: FloatArray
    torque: FloatArray
    measurements: FloatArray
    clamp_force_reference: FloatArray
    true_torque: FloatArray
    true_outputs: FloatArray
    sample_time: float
    seed: int

    def to_polars(self) -> pl.DataFrame:
        """One row per sample; the torque columns repeat their last value on the final row."""
        import polars as pl

        def padded(u: FloatArray) -> FloatArray:
            return np.append(u, u[-1])

        return pl.DataFrame({
            "time": self.time,
            "clamp_force_reference": self.clamp_force_reference,
            "measured_clamp_force": self.measurements[:, 0],
            "measured_motor_speed": self.measurements[:, 1],
            "measured_motor_torque": padded(self.torque),
            "clamp_force": self.true_outputs[:, 0],
            "motor_speed": self.true_outputs[:, 1],
            "motor_torque": padded(self.true_torque),
        })  # fmt: skip


def designed_force(design: ExperimentDesign, model: Params, *, sample_time: float = 1e-3) -> FloatArray:
    """The clamp-force trajectory of ``design`` on the identification model ``model`` (the one
    it was designed on), clipped to [0, Fcl_max]: the reference the controller tracks [N]."""
    run = simulate_identification_model(model, design.torque, sample_time=sample_time)
    return np.asarray(np.clip(run.outputs[:, 0] * 1e4, 0.0, model.Fcl_max), dtype=np.float64)


def step_force(level: float, duration: float, *, sample_time: float = 1e-3, delay: float = 0.0) -> FloatArray:
    """A clamp-force step to ``level`` [N] at ``delay`` [s], sampled over ``duration`` [s]."""
    n = _samples("duration", duration, sample_time)
    time = np.arange(n + 1) * sample_time
    return np.where(time >= delay - 1e-12, float(level), 0.0)


def _samples(name: str, duration: float, sample_time: float) -> int:
    if not (np.isfinite(sample_time) and sample_time > 0):
        raise InputError(f"input `sample_time` = {sample_time} is invalid: must be finite and > 0 [s]")
    n = int(round(duration / sample_time))
    if not np.isfinite(duration) or n < 2:
        raise InputError(f"input `{name}` = {duration} s is invalid: allowed ≥ {2 * sample_time} s")
    return n


def run_experiment(
    truth: Params,
    clamp_force_reference: ArrayLike,
    *,
    controller: ClampForceController | None = None,
    noise: SensorNoise | None = None,
    seed: int = 0,
    sample_time: float = 1e-3,
    name: str = "experiment",
) -> Experiment:
    """Track ``clamp_force_reference`` in closed loop on the full-order model ``truth``.

    Parameters
    ----------
    truth : Params
        The unit under test (full-order model, Karnopp friction).
    clamp_force_reference : array_like (n + 1,)
        Force reference at the sample instants [N], within [0, Fcl_max].
    controller : ClampForceController, optional
        Default: the general NTOC on the Table 3.1 model (what is known before identifying),
        with its friction feed-forward smoothed for 1 rad/s speed noise (``friction_eps_for``),
        whatever ``noise`` says, so a noise-free run tracks the same way.
    noise : SensorNoise, optional
        Default :class:`SensorNoise` (20 N, 1 rad/s, 0.014 N·m).
    seed : int
        Seeds the sensor noise of the loop and of the torque measurement.
    sample_time : float
        Control and sampling period [s], a whole number of 200 µs current-loop periods.
    """
    reference = as_vector("clamp_force_reference", clamp_force_reference)
    n = reference.size - 1
    if n < 2:
        raise InputError(f"input `clamp_force_reference` has {reference.size} samples; allowed ≥ 3")
    per_sample = int(round(sample_time * _CURRENT_LOOP_RATE))
    if per_sample < 1 or abs(per_sample - sample_time * _CURRENT_LOOP_RATE) > 1e-9:
        raise InputError(f"input `sample_time` = {sample_time} s; allowed a whole multiple of 200 µs")
    s = noise if noise is not None else SensorNoise()
    if controller is None:
        controller = Ntoc(Params.nominal(), law="general", friction_eps=friction_eps_for(1.0))
    sensors = Sensors(force_noise_std=s.force_std, speed_noise_std=s.speed_std, seed=seed)
    run = simulate_closed_loop(
        truth, controller, Samples(list(reference), sample_time), n * sample_time,
        control_rate=1.0 / sample_time, record_rate=float(_CURRENT_LOOP_RATE), sensors=sensors,
    )  # fmt: skip
    at_samples = slice(0, n * per_sample + 1, per_sample)
    current = run.motor_torque[: n * per_sample + 1]
    true_torque = (current[:-1].reshape(n, per_sample).sum(axis=1) + 0.5 * (current[per_sample::per_sample] - current[:-1:per_sample])) / per_sample
    rng = np.random.default_rng([seed, 1])
    torque = true_torque + rng.normal(0.0, s.torque_std, n)
    measurements = np.column_stack([run.measured_clamp_force[at_samples], run.measured_motor_speed[at_samples]])
    true_outputs = np.column_stack([run.clamp_force[at_samples], run.motor_speed[at_samples]])
    return Experiment(name, run.time[at_samples], torque, measurements, reference, true_torque, true_outputs, sample_time, seed)


def model_experiment(
    params: Params,
    torque: ArrayLike,
    *,
    noise: SensorNoise | None = None,
    seed: int = 0,
    sample_time: float = 1e-3,
    substeps: int = 8,
    eps: float = 10.0,
    name: str = "model",
) -> Experiment:
    """Data from the identification model itself: exact torque, output noise only (no model
    mismatch), for checking an estimator against its Cramér–Rao bound. ``substeps`` and ``eps``
    must be the estimator's (8 and 10 by default) for there to be no mismatch."""
    u = as_vector("torque", torque)
    s = noise if noise is not None else SensorNoise()
    run = simulate_identification_model(params, u, sample_time=sample_time, substeps=substeps, eps=eps)
    outputs = run.outputs / np.array([1e-4, 1e-2])
    rng = np.random.default_rng([seed, 2])
    measured = outputs + rng.normal(0.0, 1.0, outputs.shape) * np.array([s.force_std, s.speed_std])
    time = np.arange(u.size + 1, dtype=np.float64) * sample_time
    return Experiment(name, time, u.copy(), measured, np.full(u.size + 1, np.nan), u.copy(), outputs, sample_time, seed)
