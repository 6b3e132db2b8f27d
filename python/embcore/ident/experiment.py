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

import os
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore._arrays import as_vector
from embcore.control import Ntoc, Sensors, friction_eps_for, start_run
from embcore.control.controllers import ClampForceController
from embcore.control.reference import Samples
from embcore.errors import InputError, LogExistsError, RecordingError
from embcore.params import Params

from .design import ExperimentDesign
from .model import simulate_identification_model

if TYPE_CHECKING:
    from embcore.io.recording import Recording
    import polars as pl

__all__ = [
    "Experiment", "SensorNoise", "designed_force", "experiment_from_log", "experiment_from_recording", "model_experiment", "run_experiment", "segment_experiment",
    "simulate_experiment_logs", "step_force",
]

FloatArray = NDArray[np.float64]
_CURRENT_LOOP_RATE = 5000
#: The fewest samples a recording must hold to be identified from.
_MIN_SAMPLES = 50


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
    log_path: str | os.PathLike[str] | None = None,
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
    log_path : path-like, optional
        Also write the run (5 kHz rows) to this MCAP log, with the ``ident.*`` metadata that
        :func:`experiment_from_log` needs to rebuild this experiment exactly.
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
    metadata = {
        "ident.experiment": name, "ident.seed": str(seed), "ident.sample_time": repr(sample_time),
        "ident.torque_noise_std": repr(s.torque_std),
    }  # fmt: skip
    run = start_run(
        truth, controller, Samples(list(reference), sample_time), control_rate=1.0 / sample_time,
        record_rate=float(_CURRENT_LOOP_RATE), sensors=sensors,
        log_path=None if log_path is None else os.fspath(log_path), scenario=name, metadata=metadata,
    )  # fmt: skip
    # One record period past the last sample, so the log itself holds the row at t_n.
    columns = run.advance(n * sample_time + 1.0 / _CURRENT_LOOP_RATE, final_row=False)
    run.finish()
    return _sampled(name, columns, sample_time, s.torque_std, seed)


def _sampled(name: str, columns: Mapping[str, FloatArray], sample_time: float, torque_std: float, seed: int) -> Experiment:
    """Resample closed-loop columns (record period dividing ``sample_time``) to the samples."""
    time = np.asarray(columns["time"], dtype=np.float64)
    if time.size < 3:
        raise InputError(f"the run has {time.size} rows; need ≥ 3")
    period = float(np.median(np.diff(time)))
    per_sample = int(round(sample_time / period))
    if per_sample < 1 or abs(per_sample * period - sample_time) > 1e-6 * sample_time:
        raise InputError(f"input `sample_time` = {sample_time} s is not a whole multiple of the record period {period:g} s")
    n = (time.size - 1) // per_sample
    at_samples = slice(0, n * per_sample + 1, per_sample)
    current = np.asarray(columns["motor_torque"], dtype=np.float64)[: n * per_sample + 1]
    true_torque = (current[:-1].reshape(n, per_sample).sum(axis=1) + 0.5 * (current[per_sample::per_sample] - current[:-1:per_sample])) / per_sample
    rng = np.random.default_rng([seed, 1])
    torque = true_torque + rng.normal(0.0, torque_std, n) if torque_std > 0 else true_torque.copy()
    def column(key: str) -> FloatArray:
        return np.asarray(columns[key], dtype=np.float64)[at_samples]

    measurements = np.column_stack([column("measured_clamp_force"), column("measured_motor_speed")])
    true_outputs = np.column_stack([column("clamp_force"), column("motor_speed")])
    return Experiment(name, column("time") - time[0], torque, measurements, column("clamp_force_reference"), true_torque,
                      true_outputs, sample_time, seed)  # fmt: skip


def experiment_from_log(
    path: str | os.PathLike[str],
    *,
    sample_time: float | None = None,
    torque_noise_std: float | None = None,
    seed: int | None = None,
) -> Experiment:
    """An experiment from a closed-loop MCAP log (``run_experiment(log_path=…)``, ``embcore
    run`` or a recorded unit with the same channels).

    The torque of each sample is the trapezoidal mean of ``motor_torque`` over the sample;
    force and speed are ``measured_clamp_force`` and ``measured_motor_speed`` at the sample
    instants. ``sample_time``, ``torque_noise_std`` and ``seed`` default to the log's
    ``ident.*`` metadata (a simulated log records exact torque, and the torque sensor's noise
    is re-drawn from the seed, reproducing the original experiment), else to 1 ms, 0 (the
    logged torque is already a measurement) and 0.
    """
    from embcore.io import log_info, read_log

    info = log_info(path)
    meta = info.metadata
    needed = ["time", "clamp_force_reference", "clamp_force", "measured_clamp_force", "motor_speed", "measured_motor_speed", "motor_torque"]
    missing = [c for c in needed if c not in info.channels]
    if missing:
        raise InputError(f"log {os.fspath(path)!r} lacks the channels {', '.join(missing)} an identification experiment needs")
    frame = read_log(path, needed)
    columns = {c: frame[c].to_numpy() for c in needed}
    ts = sample_time if sample_time is not None else float(meta.get("ident.sample_time", "1e-3"))
    noise = torque_noise_std if torque_noise_std is not None else float(meta.get("ident.torque_noise_std", "0"))
    s = seed if seed is not None else int(meta.get("ident.seed", "0"))
    return _sampled(meta.get("ident.experiment", os.path.basename(os.fspath(path))), columns, ts, noise, s)


def segment_experiment(experiment: Experiment, start: float, end: float) -> Experiment:
    """The samples of ``experiment`` from ``start`` to ``end`` [s], time re-zeroed (the torque of
    the last kept sample's interval dropped, as a record has n torques for n + 1 outputs)."""
    time = experiment.time
    if not (0.0 <= start < end):
        raise InputError(f"segment {start}:{end} s; allowed 0 ≤ T0 < T1")
    if end > time[-1] + 1e-9:
        raise InputError(f"segment {start}:{end} s ends after the record ({time[-1]:.6g} s)")
    keep = np.flatnonzero((time >= start - 1e-9) & (time <= end + 1e-9))
    first, last = int(keep[0]), int(keep[-1])
    if last - first < _MIN_SAMPLES:
        raise InputError(f"segment {start}:{end} s holds {last - first} samples; identification needs ≥ {_MIN_SAMPLES}")
    rows = slice(first, last + 1)
    return replace(experiment, time=time[rows] - time[first], torque=experiment.torque[first:last], measurements=experiment.measurements[rows],
                   clamp_force_reference=experiment.clamp_force_reference[rows], true_torque=experiment.true_torque[first:last], true_outputs=experiment.true_outputs[rows])  # fmt: skip


def experiment_from_recording(
    recording: Recording,
    *,
    sample_time: float = 1e-3,
    segment: tuple[float, float] | None = None,
    torque: str = "mean",
    name: str | None = None,
) -> Experiment:
    """An experiment from a rig recording (:func:`embcore.io.read_recording`): the mapped
    ``motor_torque`` (or Kt·current), ``clamp_force`` and ``motor_speed`` as the measurements,
    ``clamp_force_reference`` where mapped.

    ``torque = "mean"``: the torque of each sample is the trapezoidal mean over the sample, as
    for logs (a torque or current recorded faster than the samples); ``"held"``: the value
    recorded at the sample instant, held over the sample (a controller's command logged at its
    own rate). The recording's rate must be a whole multiple of 1/``sample_time``.
    ``segment`` = (t0, t1) [s] keeps that stretch (from t0 on, re-zeroed). A gap inside the
    segment is an error: choose a segment without one.
    """
    frame = recording.frame
    missing = [c for c in ("clamp_force", "motor_speed", "motor_torque") if c not in frame.columns]
    if missing:
        raise RecordingError(f"the recording lacks {', '.join(missing)} (map them, or current for the torque); "
                             f"it has {', '.join(frame.columns)}")  # fmt: skip
    time = frame["time"].to_numpy()
    if segment is not None:
        t0, t1 = segment
        if not (0.0 <= t0 < t1):
            raise RecordingError(f"segment {t0}:{t1} s; allowed 0 ≤ T0 < T1")
        if t1 > time[-1] + 1e-9:
            raise RecordingError(f"segment {t0}:{t1} s ends after the recording ({time[-1]:.6g} s)")
        keep = (time >= t0 - 1e-9) & (time <= t1 + 1e-9)
        frame = frame.filter(keep)
        time = frame["time"].to_numpy()
    columns = {c: frame[c].to_numpy() for c in ("clamp_force", "motor_speed", "motor_torque")}
    for c, v in columns.items():
        if np.any(~np.isfinite(v)):
            at = time[np.flatnonzero(~np.isfinite(v))[0]]
            raise RecordingError(f"channel {c} has no value at {at:.6g} s (a gap in the recording); choose a --segment without it")
    if time.size < 2 or (time[-1] - time[0]) < _MIN_SAMPLES * sample_time:
        span = time[-1] - time[0] if time.size else 0.0
        raise RecordingError(f"the recording{' segment' if segment else ''} is too short: {span:.4g} s; "
                             f"identification needs ≥ {_MIN_SAMPLES} samples of {sample_time:g} s")  # fmt: skip
    reference = frame["clamp_force_reference"].to_numpy() if "clamp_force_reference" in frame.columns else np.full(time.size, np.nan)
    sampled = {"time": time, "motor_torque": columns["motor_torque"], "clamp_force_reference": reference,
               "measured_clamp_force": columns["clamp_force"], "clamp_force": columns["clamp_force"],
               "measured_motor_speed": columns["motor_speed"], "motor_speed": columns["motor_speed"]}  # fmt: skip
    if torque not in ("mean", "held"):
        raise RecordingError(f"input `torque` = {torque!r}; allowed mean, held")
    experiment = _sampled(name or recording.metadata.get("file", "recording"), sampled, sample_time, 0.0, 0)
    if torque == "mean":
        return experiment
    held = np.interp(experiment.time[:-1], time - time[0], columns["motor_torque"])
    return replace(experiment, torque=held, true_torque=held.copy())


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


def simulate_experiment_logs(
    count: int,
    folder: str | os.PathLike[str],
    *,
    seed: int = 0,
    truth: Params | None = None,
    duration: float = 0.3,
) -> list[str]:
    """Design the D-optimal experiment of ``duration`` on the Table 3.1 model, run it ``count``
    times (seeds ``seed``, ``seed + 1``, …) on ``truth`` (Table 4.3 by default) and log each run
    to ``folder/ident-<seed>.mcap``, as a test rig would record them (none of them may exist: a
    log is never overwritten). Returns the paths."""
    from .design import design_experiment

    if count < 1:
        raise InputError(f"input `count` = {count}; allowed ≥ 1")
    paths = [os.path.join(os.fspath(folder), f"ident-{s}.mcap") for s in range(seed, seed + count)]
    taken = [p for p in paths if os.path.exists(p)]
    if taken:
        raise LogExistsError(f"log file `{taken[0]}`: exists already (a log is never overwritten; choose another folder or seed)")
    os.makedirs(folder, exist_ok=True)
    design = design_experiment(Params.nominal(), duration, seed=0)
    reference = designed_force(design, Params.nominal())
    for s, path in zip(range(seed, seed + count), paths):
        run_experiment(truth if truth is not None else Params.optimised(), reference, seed=s, name=f"ident-{s}", log_path=path)
    return paths
