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


#: Phases of :func:`clamp_hold_cycle`: (end time within the 1 s cycle [s], torque [N·m], what).
_HOLD_PHASES: tuple[tuple[float, float, str], ...] = (
    (0.040, 3.0, "apply: cross the air gap and clamp"),
    (0.065, -3.0, "brake the motor: it comes to rest in the clamp"),
    (0.830, 0.0, "hold at 0 N·m: the mechanism self-locks (Karnopp stick)"),
    (0.850, -3.0, "release"),
    (0.925, 0.0, "coast out of the clamp into the air gap"),
    (0.937, 3.0, "brake the return"),
    (1.000, 0.0, "rest in the air gap (stick)"),
)


def clamp_hold_cycle(duration: float, dt: float = 1e-3) -> NDArray[np.float64]:
    """Repeated 1 s cycles that hold the brake clamped with no torque for most of the cycle.

    Each cycle applies 3 N·m for 40 ms and brakes with −3 N·m for 25 ms, so the motor comes to
    rest in the clamp at about 6 kN; it then holds 0 N·m until 0.83 s, where the Karnopp
    model self-locks (the clamp force cannot back-drive the motor); it releases with −3 N·m
    for 20 ms, coasts out into the air gap, brakes the return with +3 N·m for 12 ms and rests
    in the air gap until the next cycle.

    With ``Params.optimised()`` and Karnopp friction the motor is stuck (ω = 0) in about 76 %
    of the 1 ms samples, against under 1 % for :func:`clamp_release_cycle`: this is the
    profile where stick phases dominate. After a few cycles the trajectory settles on a limit
    cycle (rest position ≈ −0.37 rad, hold force ≈ 5.9 kN), so any duration is representative.

    Parameters
    ----------
    duration : float
        Length of the profile [s]; ``round(duration / dt)`` samples.
    dt : float
        Sample time [s]; should divide the 1 ms phase boundaries.

    Returns
    -------
    ndarray, shape (n,)
        Motor-torque reference [N·m], sample k held over ``[k·dt, (k+1)·dt)``.
    """
    ends = np.array([end for end, _, _ in _HOLD_PHASES])
    torques = np.array([torque for _, torque, _ in _HOLD_PHASES])
    # Classify each sample by the midpoint of its interval: safe against rounding at the edges.
    t = (np.arange(int(round(duration / dt))) + 0.5) * dt % 1.0
    return torques[np.searchsorted(ends, t, side="right")].astype(np.float64)
