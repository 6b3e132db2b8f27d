"""Judder metrics (Sec. 6.3, docs/modelling/judder.md#metrics).

- **RMSE w/o DC**: RMS of e_b = Tb − Tb_r with its mean removed, over a steady-state window;
- **normalised RMSE**: compensated RMSE w/o DC / uncompensated RMSE w/o DC (Table 6.1);
- **power**: mean and peak over the window of the electrical input power P = max(vq·iq, 0)
  (:func:`embcore.metrics.electrical_power`, full model only; the thesis does not define its power)
  and, beside it, of the mechanical |Tm·ω|;
- **harmonic amplitudes**: least-squares fit of a_0 + Σ_k (c_k·cos kθd + s_k·sin kθd) to a signal
  over the window, amplitude √(c_k² + s_k²): exact for whole or partial revolutions and varying speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore._arrays import as_vector
from embcore.errors import InputError

from .rig import JudderResult

__all__ = ["JudderMetrics", "harmonic_amplitudes", "judder_metrics", "normalised_rmse", "rmse_without_mean"]


def rmse_without_mean(values: ArrayLike) -> float:
    """RMS of ``values`` minus their mean."""
    v = as_vector("values", values)
    if v.size == 0:
        raise InputError("input `values` is invalid: is empty")
    return float(np.sqrt(np.mean((v - np.mean(v)) ** 2)))


def normalised_rmse(compensated_error: ArrayLike, uncompensated_error: ArrayLike) -> float:
    """RMSE w/o DC of the compensated e_b over that of the uncompensated one (a fraction)."""
    base = rmse_without_mean(uncompensated_error)
    if base == 0:
        raise InputError("input `uncompensated_error` is invalid: has no variation to normalise by")
    return rmse_without_mean(compensated_error) / base


def harmonic_amplitudes(disc_angle: ArrayLike, signal: ArrayLike, orders: int = 6) -> NDArray[np.float64]:
    """Amplitudes of harmonics 1…``orders`` of ``signal`` in disc angle (least squares) [signal units]."""
    theta = as_vector("disc_angle", disc_angle)
    y = as_vector("signal", signal)
    if theta.shape != y.shape or theta.size < 2 * orders + 1:
        raise InputError(f"input `signal` is invalid: needs the shape of `disc_angle` and ≥ {2 * orders + 1} samples")
    columns = [np.ones_like(theta)]
    for k in range(1, orders + 1):
        columns += [np.cos(k * theta), np.sin(k * theta)]
    coef, *_ = np.linalg.lstsq(np.column_stack(columns), y, rcond=None)
    return np.asarray(np.hypot(coef[1::2], coef[2::2]), dtype=np.float64)


@dataclass(frozen=True)
class JudderMetrics:
    """Steady-state figures over a window (fractions, not percent).

    Attributes
    ----------
    normalised_rmse : float
        RMSE w/o DC compensated / uncompensated (NaN without a baseline).
    rmse, rmse_without_mean : float
        Of e_b [N·m].
    mean_error : float
        Mean e_b [N·m] (the DC offset).
    mean_mechanical_power, peak_mechanical_power : float
        Of |Tm·ω| [W].
    mean_electrical_power, peak_electrical_power : float
        Of P = max(vq·iq, 0) [W] (NaN for the linear model).
    window : (float, float)
        [s].
    """

    normalised_rmse: float
    rmse: float
    rmse_without_mean: float
    mean_error: float
    mean_mechanical_power: float
    peak_mechanical_power: float
    mean_electrical_power: float
    peak_electrical_power: float
    window: tuple[float, float]

    def to_dict(self) -> dict[str, object]:
        """The metrics by name."""
        return dict(self.__dict__)


def judder_metrics(result: JudderResult, baseline: JudderResult | None = None, *, window: tuple[float, float] | None = None) -> JudderMetrics:
    """Steady-state metrics of ``result`` over ``window`` [s] (default its last 4 s), normalised by
    ``baseline`` (an uncompensated run) over the same window."""
    t = result.time
    if t.size < 2:
        raise InputError("input `result` is invalid: has fewer than 2 rows")
    start, end = window if window is not None else (max(float(t[-1]) - 4.0, float(t[0])), float(t[-1]) + 1e-12)
    if not (math.isfinite(start) and math.isfinite(end) and end > start):
        raise InputError(f"input `window` = {window} is invalid: allowed (start, end) with end > start [s]")
    part = result.window(start, end)
    if part.time.size < 2:
        raise InputError(f"input `window` = ({start}, {end}) is invalid: holds fewer than 2 rows")
    e = part.brake_torque_error
    ratio = float("nan")
    if baseline is not None:
        base = baseline.window(start, end)
        if base.time.size < 2:
            raise InputError(f"input `baseline` is invalid: holds fewer than 2 rows in ({start}, {end})")
        ratio = normalised_rmse(e, base.brake_torque_error)
    mech = np.abs(part.mechanical_power)
    elec = np.maximum(part.electrical_power, 0.0)  # the column is vq·iq; P as metrics.electrical_power
    has_elec = bool(np.all(np.isfinite(elec)))
    return JudderMetrics(
        normalised_rmse=ratio,
        rmse=float(np.sqrt(np.mean(e**2))),
        rmse_without_mean=rmse_without_mean(e),
        mean_error=float(np.mean(e)),
        mean_mechanical_power=float(np.mean(mech)),
        peak_mechanical_power=float(np.max(mech)),
        mean_electrical_power=float(np.mean(elec)) if has_elec else float("nan"),
        peak_electrical_power=float(np.max(elec)) if has_elec else float("nan"),
        window=(start, end),
    )
