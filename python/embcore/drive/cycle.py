"""Standard speed–time drive cycles, read from the package's data files at run time.

Tables (``data/SOURCES.md`` states where each comes from and its licence): ``"wltc3b"`` (WLTC
class 3b, 1800 s), ``"udds"`` (EPA UDDS, 1369 s), ``"hwfet"`` (EPA HWFET, 765 s), ``"us06"``
(EPA US06, 600 s). All are sampled at 1 Hz in m/s.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from importlib import resources

import numpy as np
from numpy.typing import NDArray

from embcore.errors import InputError

__all__ = ["CYCLES", "DriveCycle", "load_cycle"]

CYCLES: dict[str, str] = {
    "wltc3b": "wltc3b.csv",
    "udds": "udds.csv",
    "hwfet": "hwfet.csv",
    "us06": "us06.csv",
}

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class DriveCycle:
    """A speed table sampled every ``dt`` [s], linearly interpolated between samples.

    Attributes
    ----------
    name : str
    dt : float
        Sample period [s].
    speeds : ndarray
        Speeds [m/s], ≥ 0.
    """

    name: str
    dt: float
    speeds: FloatArray

    def __post_init__(self) -> None:
        speeds = np.asarray(self.speeds, dtype=np.float64).reshape(-1)
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise InputError(f"input `dt` = {self.dt} is invalid: allowed finite and > 0 [s]")
        if speeds.size < 2 or not np.all(np.isfinite(speeds)) or np.any(speeds < 0):
            raise InputError("input `speeds` is invalid: needs ≥ 2 finite samples, all ≥ 0 [m/s]")
        object.__setattr__(self, "speeds", speeds)

    @property
    def duration(self) -> float:
        """Length [s]."""
        return float((self.speeds.size - 1) * self.dt)

    @property
    def distance(self) -> float:
        """Distance driven when followed exactly [m]."""
        return float(np.sum(0.5 * (self.speeds[1:] + self.speeds[:-1])) * self.dt)

    @property
    def time(self) -> FloatArray:
        """Sample instants [s]."""
        return np.arange(self.speeds.size, dtype=np.float64) * self.dt

    def repeat(self, times: int) -> DriveCycle:
        """The cycle driven ``times`` times back to back (it starts and ends at rest)."""
        if isinstance(times, bool) or not isinstance(times, int) or times < 1:
            raise InputError(f"input `repeat` = {times!r} is invalid: allowed an integer ≥ 1")
        if times == 1:
            return self
        speeds = np.concatenate([self.speeds] + [self.speeds[1:]] * (times - 1))
        return DriveCycle(f"{self.name}x{times}", self.dt, speeds)

    def speed_at(self, time: FloatArray) -> FloatArray:
        """Interpolated speed at ``time`` [s] (the last speed after the end)."""
        return np.asarray(np.interp(np.asarray(time, dtype=np.float64), self.time, self.speeds), dtype=np.float64)


def load_cycle(name: str) -> DriveCycle:
    """A standard cycle by name (see :data:`CYCLES`), read from the package data."""
    if name not in CYCLES:
        raise InputError(f"input `cycle` = {name!r} is invalid: allowed {', '.join(map(repr, CYCLES))}")
    text = resources.files("embcore.drive").joinpath("data", CYCLES[name]).read_text()
    rows = list(csv.reader(text.splitlines()))
    if rows[0] != ["time_s", "speed_mps"]:
        raise InputError(f"cycle table {CYCLES[name]} has header {rows[0]}; expected time_s,speed_mps")
    table = np.array(rows[1:], dtype=np.float64)
    steps = np.diff(table[:, 0])
    if not np.allclose(steps, steps[0]):
        raise InputError(f"cycle table {CYCLES[name]} is not evenly sampled")
    return DriveCycle(name, float(steps[0]), table[:, 1])
