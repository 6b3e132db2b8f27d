"""Step-response and tracking metrics (Ch. 5), on plain numpy arrays.

Definitions used throughout embcore:

- **rise time**: from the step instant until the response first reaches 95 % of the step
  (0–95 %), as the thesis reports it;
- **overshoot**: largest excursion beyond the target, as a fraction of the step;
- **settling time**: from the step instant until the response stays within ±band·|step| of
  the target;
- **steady-state error**: mean response over the last ``window`` seconds minus the target,
  as a fraction of the step (default) or of the target (``relative_to="target"``, the usual
  "percent of set-point");
- **electrical power**: P = max(vq·iq, 0), the electrical input power drawn by the motor [W]
  (regenerated power is not credited, as a brake amplifier without storage would);
- **energy**: ∫ P dt with P the electrical power above [J];
- **%nIAE** (5.40): 100/(T·mean(F_r))·∫|F − F_r| dt;
- **chatter**: sign changes per second of the torque-command increments larger than
  ``tolerance`` (0 for a smooth hold, about the loop rate for bang–bang chatter), and the
  torque total variation per second Σ|ΔTm|/T [N·m/s].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from embcore._arrays import as_float_array
from embcore.errors import InputError

__all__ = [
    "StepMetrics",
    "chatter_rate",
    "electrical_power",
    "energy",
    "niae",
    "overshoot",
    "ripple",
    "rise_time",
    "settling_time",
    "steady_state_error",
    "step_metrics",
    "torque_total_variation",
]


def _pair(time: ArrayLike, values: ArrayLike, name: str) -> tuple[np.ndarray, np.ndarray]:
    t = as_float_array("time", time)
    v = as_float_array(name, values)
    if t.ndim != 1 or t.shape != v.shape or t.size < 2:
        raise InputError(f"input `{name}` is invalid: needs the shape of `time`, 1-D with ≥ 2 samples")
    return t, v


def rise_time(time: ArrayLike, response: ArrayLike, initial: float, target: float, *, start: float = 0.0, fraction: float = 0.95) -> float:
    """0–``fraction`` rise time [s] after ``start``; inf if never reached."""
    t, y = _pair(time, response, "response")
    level = initial + fraction * (target - initial)
    after = t >= start
    reached = (y >= level) if target >= initial else (y <= level)
    hits = np.flatnonzero(after & reached)
    return float(t[hits[0]] - start) if hits.size else float("inf")


def overshoot(response: ArrayLike, initial: float, target: float) -> float:
    """Largest excursion beyond ``target`` as a fraction of the step (≥ 0)."""
    y = as_float_array("response", response)
    step = target - initial
    if step == 0:
        raise InputError("input `target` is invalid: equals `initial` (no step)")
    beyond = (y - target) / step
    return float(max(0.0, np.max(beyond)))


def settling_time(time: ArrayLike, response: ArrayLike, initial: float, target: float, *, start: float = 0.0, band: float = 0.02) -> float:
    """Time [s] after ``start`` from which |y − target| ≤ band·|step| holds to the end."""
    t, y = _pair(time, response, "response")
    outside = np.flatnonzero((t >= start) & (np.abs(y - target) > band * abs(target - initial)))
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    return float(t[last + 1] - start) if last + 1 < t.size else float("inf")


def steady_state_error(
    time: ArrayLike,
    response: ArrayLike,
    initial: float,
    target: float,
    *,
    window: float = 0.05,
    relative_to: Literal["step", "target"] = "step",
) -> float:
    """(mean of y over the last ``window`` s − target) / (target − initial) or / target."""
    t, y = _pair(time, response, "response")
    tail = y[t >= t[-1] - window]
    scale = target - initial if relative_to == "step" else target
    return float((np.mean(tail) - target) / scale)


def ripple(time: ArrayLike, response: ArrayLike, *, window: float = 0.05) -> float:
    """(max − min)/|mean| of y over the last ``window`` s (limit-cycle check)."""
    t, y = _pair(time, response, "response")
    tail = y[t >= t[-1] - window]
    return float((np.max(tail) - np.min(tail)) / max(abs(float(np.mean(tail))), 1e-12))


def electrical_power(voltage: ArrayLike, current: ArrayLike) -> np.ndarray:
    """Electrical input power P = max(vq·iq, 0) [W], elementwise (NaN stays NaN)."""
    v = as_float_array("voltage", voltage)
    i = as_float_array("current", current)
    if v.shape != i.shape:
        raise InputError(f"input `current` is invalid: shape {i.shape} differs from `voltage` {v.shape}")
    return np.asarray(np.maximum(v * i, 0.0))


def energy(time: ArrayLike, voltage: ArrayLike, current: ArrayLike) -> float:
    """∫ P dt [J] (trapezoid), P = :func:`electrical_power`."""
    t, v = _pair(time, voltage, "voltage")
    _, i = _pair(time, current, "current")
    return float(np.trapezoid(electrical_power(v, i), t))


def niae(time: ArrayLike, reference: ArrayLike, response: ArrayLike) -> float:
    """%nIAE (5.40) = 100/(T·mean(F_r))·∫|F − F_r| dt [%]."""
    t, r = _pair(time, reference, "reference")
    _, y = _pair(time, response, "response")
    span = t[-1] - t[0]
    mean_reference = float(np.mean(r))
    if mean_reference <= 0:
        raise InputError("input `reference` is invalid: its mean must be > 0 for %nIAE")
    return float(100.0 / (span * mean_reference) * np.trapezoid(np.abs(y - r), t))


def chatter_rate(time: ArrayLike, torque: ArrayLike, *, tolerance: float = 1e-3) -> float:
    """Sign changes per second of torque increments larger than ``tolerance`` [N·m]."""
    t, u = _pair(time, torque, "torque")
    du = np.diff(u)
    significant = du[np.abs(du) > tolerance]
    changes = np.count_nonzero(np.diff(np.sign(significant)) != 0)
    return float(changes / (t[-1] - t[0]))


def torque_total_variation(time: ArrayLike, torque: ArrayLike) -> float:
    """Σ|ΔTm| / T [N·m/s]."""
    t, u = _pair(time, torque, "torque")
    return float(np.sum(np.abs(np.diff(u))) / (t[-1] - t[0]))


@dataclass(frozen=True)
class StepMetrics:
    """The step-response figures of one run (SI units, fractions not percent)."""

    rise_time: float
    overshoot: float
    settling_time: float
    steady_state_error: float
    energy: float
    peak_speed: float
    hold_chatter_rate: float

    def to_dict(self) -> dict[str, float]:
        """The metrics by name."""
        return dict(self.__dict__)


def step_metrics(
    time: ArrayLike,
    clamp_force: ArrayLike,
    initial: float,
    target: float,
    *,
    start: float = 0.0,
    voltage: ArrayLike | None = None,
    current: ArrayLike | None = None,
    motor_speed: ArrayLike | None = None,
    torque: ArrayLike | None = None,
    hold_from: float | None = None,
) -> StepMetrics:
    """All step figures at once; ``hold_from`` [s] starts the chatter window (default: settled)."""
    t, y = _pair(time, clamp_force, "clamp_force")
    settle = settling_time(t, y, initial, target, start=start)
    hold_start = hold_from if hold_from is not None else start + (settle if np.isfinite(settle) else 0.0)
    chatter = 0.0
    if torque is not None:
        u = as_float_array("torque", torque)
        mask = t >= hold_start
        chatter = chatter_rate(t[mask], u[mask]) if np.count_nonzero(mask) > 2 else 0.0
    return StepMetrics(
        rise_time=rise_time(t, y, initial, target, start=start),
        overshoot=overshoot(y[t >= start], initial, target),
        settling_time=settle,
        steady_state_error=steady_state_error(t, y, initial, target),
        energy=energy(t, voltage, current) if voltage is not None and current is not None else float("nan"),
        peak_speed=float(np.max(np.abs(as_float_array("motor_speed", motor_speed)))) if motor_speed is not None else float("nan"),
        hold_chatter_rate=chatter,
    )
