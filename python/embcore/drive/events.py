"""Braking events of a drive cycle, detected while the run streams, with metrics per event.

An event is where the brake is asked for (``braking``) and the body moves faster than
``EventRules.min_speed``; gaps shorter than ``merge_gap`` join events, events shorter than
``min_duration`` are dropped. Only the open event's rows are kept, so memory is bounded by the
longest event, not the run.

Metrics per event (SI units; one row of :meth:`BrakingEvents.table`):

- ``start``, ``end``, ``duration`` [s]; ``initial_speed``, ``final_speed`` [m/s], ``distance`` [m];
- ``mean_torque_reference``, ``peak_torque_reference`` [N·m];
- tracking: ``torque_rmse`` = RMS(Tb − Tb_r) [N·m], ``force_rmse`` = RMS(Fcl − Fcl_r) [N];
- judder at wheel order k = 1, 2, 3: ``judder_order1`` … [N·m], the amplitude of the
  cos/sin(k·θd) terms of a least-squares fit of Tb − Tb_r on them plus a quadratic trend in
  time (NaN for events shorter than one wheel revolution); ``revolutions``,
  ``mean_wheel_frequency`` [Hz];
- energy: ``brake_energy`` = ∫Tb·ω dt [J] (heat in the brake), ``emb_energy`` = ∫vq·iq dt [J]
  (electrical energy into the EMB motor; NaN without the electrical model), at the record rate;
- ``compensated_fraction``: share of the event's records with the compensator running.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .scenario import EventRules

if TYPE_CHECKING:
    import polars as pl

__all__ = ["EVENT_CHANNELS", "BrakingEvents", "event_metrics", "order_amplitudes", "order_spectrum"]

FloatArray = NDArray[np.float64]

EVENT_CHANNELS = (
    "time", "vehicle_speed", "wheel_speed", "disc_angle", "brake_torque", "brake_torque_reference", "clamp_force",
    "clamp_force_reference", "current", "voltage", "compensating", "braking",
)  # fmt: skip
ORDERS = 3


def _trapezoid(y: FloatArray, t: FloatArray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t))) if t.size > 1 else 0.0


def order_amplitudes(time: FloatArray, disc_angle: FloatArray, signal: FloatArray, orders: int = ORDERS) -> FloatArray:
    """Amplitudes of cos/sin(k·θd), k = 1…orders, in a least-squares fit of ``signal`` that
    also has a quadratic trend in time (NaN if θd spans less than one revolution)."""
    if disc_angle.size < 2 * orders + 4 or disc_angle[-1] - disc_angle[0] < 2 * math.pi:
        return np.full(orders, np.nan)
    tau = (time - time[0]) / max(time[-1] - time[0], 1e-12)
    columns = [np.ones_like(tau), tau, tau**2]
    for k in range(1, orders + 1):
        columns += [np.cos(k * disc_angle), np.sin(k * disc_angle)]
    coefficients, *_ = np.linalg.lstsq(np.column_stack(columns), signal, rcond=None)
    harmonics = coefficients[3:].reshape(orders, 2)
    return np.asarray(np.hypot(harmonics[:, 0], harmonics[:, 1]), dtype=np.float64)


def order_spectrum(disc_angle: FloatArray, signal: FloatArray, *, samples_per_revolution: int = 64) -> tuple[FloatArray, FloatArray]:
    """(order, amplitude) of ``signal`` over whole revolutions of ``disc_angle``.

    The signal is resampled on a uniform angle grid (linear interpolation; θd must increase),
    its linear trend removed, and its single-sided amplitude spectrum taken; order k is k cycles
    per wheel revolution, resolution 1/revolutions.
    """
    revolutions = math.floor((disc_angle[-1] - disc_angle[0]) / (2 * math.pi))
    if revolutions < 1:
        return np.zeros(0), np.zeros(0)
    n = revolutions * samples_per_revolution
    grid = disc_angle[0] + np.arange(n) * (2 * math.pi / samples_per_revolution)
    keep = np.concatenate([[True], np.diff(disc_angle) > 0])
    values = np.interp(grid, disc_angle[keep], signal[keep])
    x = np.arange(n)
    values = values - np.polyval(np.polyfit(x, values, 1), x)
    amplitude = 2.0 * np.abs(np.fft.rfft(values)) / n
    amplitude[0] /= 2.0
    return np.arange(amplitude.size) / revolutions, amplitude


def event_metrics(rows: dict[str, FloatArray]) -> dict[str, float]:
    """The metrics of one event (module docs) from its rows."""
    t = rows["time"]
    error = rows["brake_torque"] - rows["brake_torque_reference"]
    angle = rows["disc_angle"]
    amplitudes = order_amplitudes(t, angle, error)
    revolutions = float((angle[-1] - angle[0]) / (2 * math.pi))
    duration = float(t[-1] - t[0])
    power = rows["voltage"] * rows["current"]
    out = {
        "start": float(t[0]),
        "end": float(t[-1]),
        "duration": duration,
        "initial_speed": float(rows["vehicle_speed"][0]),
        "final_speed": float(rows["vehicle_speed"][-1]),
        "distance": _trapezoid(rows["vehicle_speed"], t),
        "mean_torque_reference": float(np.mean(rows["brake_torque_reference"])),
        "peak_torque_reference": float(np.max(rows["brake_torque_reference"])),
        "torque_rmse": float(np.sqrt(np.mean(error**2))),
        "force_rmse": float(np.sqrt(np.mean((rows["clamp_force"] - rows["clamp_force_reference"]) ** 2))),
        "revolutions": revolutions,
        "mean_wheel_frequency": revolutions / duration if duration > 0 else float("nan"),
        "brake_energy": _trapezoid(rows["brake_torque"] * rows["wheel_speed"], t),
        "emb_energy": _trapezoid(power, t) if np.all(np.isfinite(power)) else float("nan"),
        "compensated_fraction": float(np.mean(rows["compensating"])),
    }
    out.update({f"judder_order{k + 1}": float(a) for k, a in enumerate(amplitudes)})
    return out


class BrakingEvents:
    """Detect braking events in streamed chunks and tabulate their metrics.

    Feed every chunk of the run in order (:meth:`feed`), then :meth:`close`; :meth:`table` gives
    one row per event as a polars DataFrame.
    """

    def __init__(self, rules: EventRules | None = None) -> None:
        self.rules = rules or EventRules()
        self._open: list[dict[str, FloatArray]] = []
        self._last_active: float | None = None
        self._rows: list[dict[str, float]] = []

    def _active(self, c: dict[str, FloatArray]) -> NDArray[np.bool_]:
        return (c["braking"] > 0.5) & (c["vehicle_speed"] > self.rules.min_speed)

    def feed(self, columns: dict[str, FloatArray]) -> None:
        """One chunk of rows (the run's column dict; extra columns are ignored)."""
        c = {k: np.asarray(columns[k], dtype=np.float64) for k in EVENT_CHANNELS}
        t = c["time"]
        if t.size == 0:
            return
        active = np.flatnonzero(self._active(c))
        times = t[active]
        before = -np.inf if self._last_active is None else self._last_active
        starts = np.flatnonzero(times - np.concatenate([[before], times[:-1]]) > self.rules.merge_gap)
        if self._last_active is not None and not starts.size:  # the whole chunk continues the open event
            self._open.append(c)
            if active.size:
                self._last_active = float(times[-1])
        elif self._last_active is not None:  # it ends before the first new start
            first = int(starts[0])
            if first > 0:
                self._open.append({k: v[: active[first - 1] + 1] for k, v in c.items()})
                self._last_active = float(times[first - 1])
            self._finish()
        for m, start in enumerate(starts):
            first = int(start)
            last = int(starts[m + 1]) - 1 if m + 1 < starts.size else active.size - 1
            stop = active[last] + 1 if m + 1 < starts.size else t.size
            self._open.append({k: v[active[first] : stop] for k, v in c.items()})
            self._last_active = float(times[last])
            if m + 1 < starts.size:
                self._finish()
        if self._last_active is not None and t[-1] - self._last_active > self.rules.merge_gap:
            self._finish()

    def _finish(self) -> None:
        """Close the open event at its last active row."""
        parts = [p for p in self._open if p]
        last = self._last_active
        self._open, self._last_active = [], None
        if not parts or last is None:
            return
        rows = {k: np.concatenate([p[k] for p in parts]) for k in EVENT_CHANNELS}
        keep = rows["time"] <= last
        rows = {k: v[keep] for k, v in rows.items()}
        if rows["time"].size >= 2 and rows["time"][-1] - rows["time"][0] >= self.rules.min_duration:
            self._rows.append(event_metrics(rows))

    def close(self) -> None:
        """End of the run: close an open event."""
        self._finish()

    def table(self) -> pl.DataFrame:
        """One row per event, in time order (module docs for the columns)."""
        import polars as pl

        if not self._rows:
            return pl.DataFrame(schema={name: pl.Float64 for name in _COLUMNS})
        return pl.DataFrame(self._rows).select(_COLUMNS)


_COLUMNS = (
    "start", "end", "duration", "initial_speed", "final_speed", "distance", "mean_torque_reference",
    "peak_torque_reference", "torque_rmse", "force_rmse", "judder_order1", "judder_order2", "judder_order3",
    "revolutions", "mean_wheel_frequency", "brake_energy", "emb_energy", "compensated_fraction",
)  # fmt: skip
