"""Channels at their own rates put on one time base.

Each channel's time must increase strictly (a repeated or backward step is an error naming the
channel and the sample). The common base runs over the span every channel covers, from 0, at
the chosen rate. A channel recorded slower than the base is interpolated linearly; one recorded
faster is low-pass filtered first (zero-phase FIR at 0.8 of the base's Nyquist frequency,
``scipy.signal.firwin`` and ``filtfilt``), so decimation does not alias (a stretch between
gaps shorter than three filter lengths is too short to filter and is taken as it is). A gap — a step longer
than 2.5 of the channel's median periods, i.e. at least two samples missing — is reported and
left as NaN on the base, never bridged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import signal  # type: ignore[import-untyped]

from embcore.errors import RecordingError

__all__ = ["Gap", "check_time", "gaps", "median_rate", "nice_rate", "on_time_base"]

FloatArray = NDArray[np.float64]
_GAP = 2.5


@dataclass(frozen=True)
class Gap:
    """Samples missing from a channel: ``start`` and ``end`` [s] on the recording's time base."""

    channel: str
    start: float
    end: float

    @property
    def duration(self) -> float:
        return self.end - self.start


def check_time(name: str, time: FloatArray) -> None:
    """Errors unless ``time`` is finite and strictly increasing, with ≥ 2 samples."""
    if time.size < 2:
        raise RecordingError(f"channel {name} has {time.size} sample(s); need ≥ 2")
    if not np.all(np.isfinite(time)):
        k = int(np.flatnonzero(~np.isfinite(time))[0])
        raise RecordingError(f"channel {name}: time is not finite at sample {k}")
    step = np.diff(time)
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0])
        kind = "repeats" if step[k] == 0 else "goes backwards"
        raise RecordingError(f"channel {name}: time {kind} at sample {k + 1} ({time[k]:.9g} s → {time[k + 1]:.9g} s); "
                             "time must increase strictly")  # fmt: skip


def _period(step: FloatArray) -> float:
    """The median sample period, of at most 65536 evenly spread steps (a long recording's full
    median costs a sort of millions for no better answer)."""
    return float(np.median(step[:: max(1, step.size // 65536)]))


def median_rate(time: FloatArray) -> float:
    """The channel's rate [Hz] from its median sample period."""
    return 1.0 / _period(np.diff(time))


def gaps(name: str, time: FloatArray, period: float | None = None) -> list[Gap]:
    """Where more than 2.5 median periods pass between two samples."""
    step = np.diff(time)
    where = np.flatnonzero(step > _GAP * (period if period is not None else _period(step)))
    return [Gap(name, float(time[k]), float(time[k + 1])) for k in where]


def nice_rate(rate: float) -> float:
    """A measured rate rounded to whole Hz where it is within 0.1 % of them (999.98 → 1000)."""
    whole = round(rate)
    return float(whole) if whole > 0 and abs(rate - whole) <= 1e-3 * rate else rate


def _low_pass(time: FloatArray, values: FloatArray, rate: float, target: float, breaks: list[Gap]) -> FloatArray:
    """Zero-phase FIR low-pass at 0.8 of ``target``'s Nyquist frequency, per gap-free segment."""
    taps = int(8 * rate / target) | 1
    fir = signal.firwin(taps, 0.4 * target, fs=rate)
    out = values.copy()
    edges = [0, *(int(np.searchsorted(time, g.end)) for g in breaks), time.size]
    for a, b in zip(edges[:-1], edges[1:]):
        if b - a > 3 * taps:
            out[a:b] = signal.filtfilt(fir, [1.0], values[a:b])
    return out


def on_time_base(channels: dict[str, tuple[FloatArray, FloatArray]], rate: float | None) -> tuple[FloatArray, dict[str, FloatArray], list[Gap], dict[str, float]]:
    """(time from 0, values per channel, gaps, each channel's own rate) on one base at ``rate``
    [Hz] (by default the fastest channel's, rounded to whole Hz within 0.1 %) over the span every
    channel covers."""
    bases: dict[int, tuple[float, list[Gap]]] = {}  # per distinct time array (an MDF group's, shared)
    for t, _ in channels.values():
        if id(t) not in bases:
            period = _period(np.diff(t))
            bases[id(t)] = (1.0 / period, gaps("", t, period))
    rates = {name: bases[id(t)][0] for name, (t, _) in channels.items()}
    base_rate = rate if rate is not None else nice_rate(max(rates.values()))
    start = max(float(t[0]) for t, _ in channels.values())
    end = min(float(t[-1]) for t, _ in channels.values())
    if not end > start:
        spans = ", ".join(f"{n} {t[0]:.6g}–{t[-1]:.6g} s" for n, (t, _) in channels.items())
        raise RecordingError(f"the mapped channels cover no common time span ({spans})")
    count = int(np.floor((end - start) * base_rate * (1 + 1e-12))) + 1
    base = start + np.arange(count) / base_rate
    out: dict[str, FloatArray] = {}
    found: list[Gap] = []
    on_base: dict[int, bool] = {}
    for name, (t, v) in channels.items():
        holes = [Gap(name, g.start, g.end) for g in bases[id(t)][1]]
        found.extend(holes)
        if id(t) not in on_base:  # recorded at the base's instants already: no interpolation
            on_base[id(t)] = t.size == base.size and bool(np.max(np.abs(t - base)) <= 1e-9 / base_rate)
        smooth = _low_pass(t, v, rates[name], base_rate, holes) if rates[name] > 1.01 * base_rate else v
        values = smooth if on_base[id(t)] else np.interp(base, t, smooth)  # smooth: the caller's converted copy
        for g in holes:
            values[(base > g.start) & (base < g.end)] = np.nan
        out[name] = values
    shifted = [Gap(g.channel, g.start - start, g.end - start) for g in found]
    return base - start, out, shifted, rates
