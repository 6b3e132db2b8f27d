"""Step 2 of Procedure 3.1: the stiffness staircase and the fit of the cubic (3.8)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from embcore.control.controllers import Ntoc
from embcore.errors import EmbcoreError

from .result import StiffnessData
from .rig import Rig
from .schedule import ClassicSchedule

__all__ = ["stiffness_test"]


def stiffness_test(controller: Ntoc, s: ClassicSchedule, rig: Rig,
                   tick: Callable[[], None]) -> tuple[StiffnessData, float, float, list[str]]:  # fmt: skip
    """Step the clamp force through ``s.stiffness_levels`` and fit ``Fcl = k1·θ³ + k2·θ²`` (3.8).

    At each level the force controller approaches it, the torque is released and the encoder
    angle and the mean measured clamp force are taken over the dwell; contact is at θ = 0.

    Returns
    -------
    (data, k1, k2, notes)
        The points, the fitted coefficients [N/rad³, N/rad²] and warnings (the brake moved
        during a dwell).
    """
    notes: list[str] = []
    angles, forces, samples = [], [], []
    for level in s.stiffness_levels:
        rig.approach(controller, level, s.stiffness_approach)
        start, _ = rig.state()
        angle, _, n, _ = rig.hold(0.0, s.stiffness_dwell)
        _, force = rig.state()
        if abs(angle - start) > 1e-6:
            notes.append(f"stiffness: the brake moved {angle - start:.3g} rad during the dwell at {level:.0f} N")
        angles.append(angle)
        forces.append(force + rig.mean_noise(rig.sigma_force, n))
        samples.append(n)
        tick()
    theta = np.array(angles)
    force_mean = np.array(forces)
    contact = theta > 0.0
    if np.count_nonzero(contact) < 2:
        raise EmbcoreError("stiffness test: fewer than two levels beyond contact; raise `schedule.stiffness_levels`")
    # (3.8): Fcl = k1·θ³ + k2·θ² for θ ≥ 0, linear least squares on the dwell means.
    design = np.column_stack([theta[contact] ** 3, theta[contact] ** 2])
    (k1, k2), *_ = np.linalg.lstsq(design, force_mean[contact], rcond=None)
    data = StiffnessData(np.array(s.stiffness_levels), theta, force_mean, np.array(samples, dtype=np.float64))
    return data, float(k1), float(k2), notes
