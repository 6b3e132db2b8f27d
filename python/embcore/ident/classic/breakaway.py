"""Steps 3a and 3b of Procedure 3.1: the break-away tests without clamping (static friction
``Ts0``) and with clamping (its load dependence ``mu_s``, and the gear ratio as a check)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from embcore.control.controllers import Ntoc
from embcore.errors import EmbcoreError
from embcore.params import Params

from .result import AirGapBreakawayData, ClampedBreakawayData
from .rig import Rig
from .schedule import ClassicSchedule

__all__ = ["air_gap_test", "clamped_test"]

_DRIFT = 0.15  # re-approach a clamped level when the force drifts this far (relative)


def _breakaway(rig: Rig, direction: float, increment: float, hold: float, threshold: float,
               limit: float, what: str) -> tuple[float, int, int]:  # fmt: skip
    """Step the torque from rest until the encoder moves: (break-away torque, increments, samples
    at rest before the motion).

    The trial starts with a zero-torque hold. The break-away torque is the level that initiated
    the motion, measured as the mean measured torque of the last hold at rest plus the increment:
    once the motor moves, the current loop follows the back-EMF and the torque of that hold is no
    longer the break-away torque.
    """
    start, _ = rig.state()
    _, mean, rest, _ = rig.hold(0.0, hold)
    last = mean + rig.mean_noise(rig.sigma_torque, rest)
    k = 0
    while True:
        k += 1
        torque = direction * k * increment
        if abs(torque) > limit:
            raise EmbcoreError(f"{what}: no break-away up to the torque limit {limit} N·m")
        _, mean, n, moved = rig.hold(torque, hold, (start, threshold))
        if moved:
            rig.settle()
            return last + direction * increment, k, rest
        last = mean + rig.mean_noise(rig.sigma_torque, n)
        rest += n


def air_gap_test(truth: Params, s: ClassicSchedule, rig: Rig, air_gap: float, threshold: float,
                 tick: Callable[[], None]) -> tuple[AirGapBreakawayData, float, float]:  # fmt: skip
    """Break-away trials in the air gap, alternating direction (Step 3a).

    Returns
    -------
    (data, Ts0, spread)
        The trials, and the mean and std of the break-away torque magnitudes [N·m].
    """
    directions, torques, increments = [], [], []
    for i in range(s.air_gap_trials):
        direction = 1.0 if i % 2 == 0 else -1.0
        torque, k, _ = _breakaway(rig, direction, s.air_gap_increment, s.air_gap_hold, threshold,
                                  truth.Tm_max, "break-away test without clamping")  # fmt: skip
        angle, _ = rig.state()
        if not (-air_gap < angle < 0.0):
            raise EmbcoreError(f"break-away test without clamping: the motor left the air gap (θ = {angle:.3f} rad)")
        directions.append(direction)
        torques.append(torque)
        increments.append(k)
        tick()
    data = AirGapBreakawayData(np.array(directions), np.array(torques), np.array(increments, dtype=np.float64))
    magnitudes = np.abs(data.torque)
    return data, float(np.mean(magnitudes)), float(np.std(magnitudes))


def clamped_test(truth: Params, nominal: Params, controller: Ntoc, s: ClassicSchedule, rig: Rig, ts0: float,
                 threshold: float, tick: Callable[[], None]) -> tuple[ClampedBreakawayData, float, dict[str, float]]:  # fmt: skip
    """Break-away trials at each clamp-force level, alternating apply/release (Step 3b), and the
    fit of ``mu_s`` with ``Ts0`` fixed at the air-gap value ``ts0``.

    Returns
    -------
    (data, mu_s, checks)
        The trials, ``mu_s`` [N·m/N] and the redundant estimates ``gear_ratio``,
        ``gear_ratio_constrained``, ``Ts0_clamped`` and ``mu_s_unconstrained`` (see
        :class:`ClassicResult`).
    """
    levels, directions, forces, torques = [], [], [], []
    pattern = (1.0, -1.0) if s.clamped_directions == "both" else (1.0,)
    for level in s.clamped_levels:
        rig.approach(controller, level, s.stiffness_approach)
        for _ in range(s.clamped_trials):
            for direction in pattern:
                # At rest near the level? (A release break-away lets the brake unwind.)
                _, reading, _ = rig.read()
                if abs(reading - level) > _DRIFT * level or not rig.at_rest():
                    rig.approach(controller, level, s.stiffness_approach)
                _, force = rig.state()
                torque, _, rest = _breakaway(rig, direction, s.clamped_increment, s.clamped_hold, threshold,
                                             truth.Tm_max, f"break-away test with clamping at {level:.0f} N")  # fmt: skip
                levels.append(level)
                directions.append(direction)
                forces.append(force + rig.mean_noise(rig.sigma_force, rest))
                torques.append(torque)
        tick()
    data = ClampedBreakawayData(np.array(levels), np.array(directions), np.array(forces), np.array(torques))
    f, d, t = data.clamp_force, data.direction, data.torque
    checks: dict[str, float] = {}
    if s.clamped_directions == "both":
        # T = N·F + d·(Ts0 + mu_s·F): free intercept (check), then Ts0 fixed at the air-gap value.
        (gear, intercept, slope), *_ = np.linalg.lstsq(np.column_stack([f, d, d * f]), t, rcond=None)
        (gear_fixed, mu_s), *_ = np.linalg.lstsq(np.column_stack([f, d * f]), t - d * ts0, rcond=None)
        checks.update(gear_ratio=float(gear), gear_ratio_constrained=float(gear_fixed))
    else:
        # The thesis: Ts = Tm − N·Fcl with N from the data sheet, Ts = Ts0 + mu_s·Fcl.
        static = t - nominal.N * f
        (intercept, slope), *_ = np.linalg.lstsq(np.column_stack([np.ones_like(f), f]), static, rcond=None)
        mu_s = float(np.dot(f, static - ts0) / np.dot(f, f))
        checks.update(gear_ratio=float("nan"), gear_ratio_constrained=float("nan"))
    checks.update(Ts0_clamped=float(intercept), mu_s_unconstrained=float(slope))
    return data, float(mu_s), checks
