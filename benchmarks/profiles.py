"""Torque profiles shared by the plant benchmark and tests."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def clamp_release_cycle(duration: float, dt: float = 1e-3) -> NDArray[np.float64]:
    """Repeated 0.3 s bang–bang cycles: apply, brake, hold, release, return to the air gap.

    Every phase of the EMB appears: air-gap travel, clamping, self-locked holding (Karnopp
    stick), reversal and release.
    """
    t = np.arange(int(round(duration / dt))) * dt % 0.3
    return np.select(
        [t < 0.05, t < 0.09, t < 0.15, t < 0.2],
        [3.0, -3.0, 0.5, -3.0],
        default=1.0,
    ).astype(np.float64)
