"""What the peers benchmarks share: best-of timing, the cubic clamp force, and reading a
time–error front at an error level."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from embcore import Params

F64 = NDArray[np.float64]
DT = 1e-3  # the torque samples [s]
T = TypeVar("T")


def best(run: Callable[[], T], repeats: int) -> tuple[float, T | None]:
    """The least wall time of `repeats` calls of `run` and its last result."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = run()
        times.append(time.perf_counter() - t0)
    return min(times), out


def clamp_force(p: Params, theta: F64) -> F64:
    """(3.8) on the thesis' cubic, 0 in the air gap."""
    return np.where(theta > 0.0, p.k1 * theta**3 + p.k2 * theta**2, 0.0)


def time_at(front: list[tuple[float, float]], error: float) -> float:
    """The cost of reaching `error` on a front of (time, error) points: the least time of a point
    whose error is at most that (NaN if none is)."""
    reach = [t for t, e in front if e <= error]
    return float(min(reach)) if reach else float("nan")
