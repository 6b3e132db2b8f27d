"""The schedule of Procedure 3.1 and its experiment time: :class:`ClassicSchedule` (levels,
trials, increments, holds, dead times), the tests in order (:data:`TESTS`), :class:`ExperimentTime`
per test and the thesis' times (:data:`THESIS_DURATIONS`); with the input checks the procedure
shares."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from embcore.errors import InputError

__all__ = [
    "SAMPLE_RATE",
    "STEPS",
    "TESTS",
    "THESIS_DURATIONS",
    "ClassicSchedule",
    "ExperimentTime",
    "check_integer",
    "check_number",
    "experiment_time",
]

#: Sample rate of the sensors and controllers [Hz]; schedule durations are whole samples.
SAMPLE_RATE = 1000.0

#: The four tests of Procedure 3.1, in the order they run, with their step numbers.
TESTS = (
    ("stiffness", "2"),
    ("breakaway_air_gap", "3a"),
    ("breakaway_clamped", "3b"),
    ("constant_velocity", "3c"),
)

#: The step of Procedure 3.1 of each test.
STEPS = dict(TESTS)

#: The thesis' experiment times [s] (Sec. 3.2.2: "each took over four hours", "approximately half
#: an hour"; "nine hours of data collection" in all, Sec. 4.4). The stiffness test's is not stated.
THESIS_DURATIONS: dict[str, float | None] = {
    "stiffness": None,
    "breakaway_air_gap": 4.0 * 3600.0,
    "breakaway_clamped": 4.0 * 3600.0,
    "constant_velocity": 0.5 * 3600.0,
    "total": 9.0 * 3600.0,
}


def check_number(name: str, value: object, allowed: str, ok: Callable[[float], bool]) -> None:
    """Raise an :class:`InputError` naming ``name`` unless ``value`` is a finite real number
    (not a bool) for which ``ok`` holds; ``allowed`` says what is."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"input `{name}` = {value!r} is invalid: allowed {allowed}")
    v = float(value)
    if not (math.isfinite(v) and ok(v)):
        raise InputError(f"input `{name}` = {value!r} is invalid: allowed {allowed}")


def check_integer(name: str, value: object, minimum: int) -> int:
    """``value`` as an int, or an :class:`InputError` naming ``name`` unless it is an integer (not
    a bool) ≥ ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"input `{name}` = {value!r} is invalid: allowed an integer ≥ {minimum}")
    return int(value)


def _default_speeds() -> tuple[float, ...]:
    # Fig. 3.10 covers 0–250 rad/s, densely at low speed where the Stribeck term lives.
    return (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.5, 15.0, 20.0, 25.0, 30.0,
            40.0, 50.0, 75.0, 100.0, 125.0, 150.0, 175.0, 200.0, 225.0, 250.0)  # fmt: skip


@dataclass(frozen=True)
class ClassicSchedule:
    """The test schedule of Procedure 3.1 (defaults: the full schedule, ≈ 7.5 h of experiment).

    Durations are in seconds and are rounded to whole 1 kHz samples; torques in N·m, forces in N,
    speeds in rad/s. "Simulated" times are integrated on the truth model, "scheduled" dead times
    are only counted (see :mod:`embcore.ident.classic`).

    Attributes
    ----------
    stiffness_levels : tuple of float
        Clamp-force references of the staircase [N] (each in (0, Fcl_max]).
    stiffness_approach : float
        Closed-loop time to reach each level [s] (simulated); also the approach time of the
        clamped break-away tests.
    stiffness_dwell : float
        Recording time at each level, torque released [s] (simulated).
    air_gap_trials : int
        Break-away trials in the air gap (the thesis: 1000), alternating direction.
    air_gap_increment : float
        Torque increment [N·m].
    air_gap_hold : float
        Hold of each increment [s] (simulated).
    air_gap_reset : float
        Dead time per trial [s] (scheduled).
    clamped_levels : tuple of float
        Clamp-force levels of the break-away tests [N].
    clamped_trials : int
        Trials per level and direction (the thesis: 20 per level, apply only).
    clamped_increment : float
        Torque increment [N·m] (larger, as the thesis did to save time).
    clamped_hold : float
        Hold of each increment, and of the zero-torque hold that starts each trial [s].
    clamped_reset : float
        Dead time per trial [s] (scheduled).
    clamped_directions : {"both", "apply"}
        Break away in both directions (the gear ratio then follows from the data) or only
        increasing the force (the thesis; N from the data sheet).
    velocity_speeds : tuple of float
        Speeds of the constant-velocity tests [rad/s], each in (0, omega_max).
    velocity_measure : float
        Steady data per speed and direction [s] (the thesis' Fig. 3.9 record: 18 s).
    velocity_settle : float
        Settling time discarded at the start of each cruise [s].
    velocity_acceleration : float
        Acceleration of the trapezoidal speed reference [rad/s²].
    velocity_setup : float
        Dead time per speed [s] (scheduled).
    """

    stiffness_levels: tuple[float, ...] = tuple(1000.0 * k for k in range(1, 31))
    stiffness_approach: float = 0.5
    stiffness_dwell: float = 10.0
    air_gap_trials: int = 1000
    air_gap_increment: float = 5e-4
    air_gap_hold: float = 0.1
    air_gap_reset: float = 5.0
    clamped_levels: tuple[float, ...] = tuple(2000.0 * k for k in range(1, 13))
    clamped_trials: int = 10
    clamped_increment: float = 0.01
    clamped_hold: float = 0.5
    clamped_reset: float = 10.0
    clamped_directions: Literal["both", "apply"] = "both"
    velocity_speeds: tuple[float, ...] = field(default_factory=_default_speeds)
    velocity_measure: float = 9.0
    velocity_settle: float = 0.01
    velocity_acceleration: float = 6000.0
    velocity_setup: float = 30.0

    def __post_init__(self) -> None:
        for name in ("stiffness_levels", "clamped_levels", "velocity_speeds"):
            values = getattr(self, name)
            try:
                converted = tuple(float(v) for v in values)
            except (TypeError, ValueError):
                raise InputError(f"input `schedule.{name}` = {values!r} is invalid: allowed a sequence of numbers") from None
            if not converted or not all(math.isfinite(v) and v > 0.0 for v in converted):
                raise InputError(f"input `schedule.{name}` = {values!r} is invalid: allowed a non-empty sequence of finite values > 0")
            minimum = {"stiffness_levels": 2, "clamped_levels": 2, "velocity_speeds": 3}[name]
            if len(set(converted)) < minimum:
                raise InputError(f"input `schedule.{name}` = {values!r} is invalid: allowed at least {minimum} distinct values")
            object.__setattr__(self, name, converted)
        for name in ("air_gap_trials", "clamped_trials"):
            object.__setattr__(self, name, check_integer(f"schedule.{name}", getattr(self, name), 1))
        positive = ("stiffness_approach", "stiffness_dwell", "air_gap_increment", "air_gap_hold", "clamped_increment",
                    "clamped_hold", "velocity_measure", "velocity_acceleration")  # fmt: skip
        for name in positive:
            check_number(f"schedule.{name}", getattr(self, name), "finite and > 0", lambda v: v > 0.0)
        for name in ("air_gap_reset", "clamped_reset", "velocity_setup", "velocity_settle"):
            check_number(f"schedule.{name}", getattr(self, name), "finite and ≥ 0", lambda v: v >= 0.0)
        for name in ("stiffness_approach", "stiffness_dwell", "air_gap_hold", "clamped_hold", "velocity_measure"):
            if round(getattr(self, name) * SAMPLE_RATE) < 1:
                raise InputError(f"input `schedule.{name}` = {getattr(self, name)} is invalid: allowed ≥ 1 ms (one sample)")
        if self.clamped_directions not in ("both", "apply"):
            raise InputError(f"input `schedule.clamped_directions` = {self.clamped_directions!r} is invalid: allowed 'both' or 'apply'")

    @classmethod
    def full(cls) -> ClassicSchedule:
        """The default schedule: the thesis' 1000 air-gap trials, 20 clamped trials per level."""
        return cls()

    @classmethod
    def quick(cls) -> ClassicSchedule:
        """A short schedule for tests (a few seconds of wall time, ≈ 20 min of experiment)."""
        return cls(
            stiffness_levels=(2000.0, 6000.0, 10000.0, 15000.0, 20000.0, 25000.0, 30000.0),
            stiffness_dwell=0.5,
            air_gap_trials=20,
            clamped_levels=(4000.0, 12000.0, 20000.0),
            clamped_trials=2,
            clamped_hold=0.2,
            velocity_speeds=(0.5, 1.0, 2.0, 4.0, 8.0, 15.0, 30.0, 60.0, 120.0, 250.0),
            velocity_measure=0.5,
        )


@dataclass(frozen=True)
class ExperimentTime:
    """Experiment time of one test of Procedure 3.1.

    Attributes
    ----------
    test, step : str
        Test name (see :data:`TESTS`) and its step in Procedure 3.1.
    trials : int
        Trials (break-away tests), levels (stiffness) or speeds (constant velocity).
    simulated : float
        Time integrated on the truth model [s].
    dead_time : float
        Scheduled, not simulated, time between trials [s].
    thesis : float or None
        The thesis' time for this test [s], where it gives one.
    """

    test: str
    step: str
    trials: int
    simulated: float
    dead_time: float
    thesis: float | None

    @property
    def total(self) -> float:
        """Experiment time: simulated plus dead time [s]."""
        return self.simulated + self.dead_time


def experiment_time(test: str, trials: int, simulated: float, dead_time: float) -> ExperimentTime:
    """The :class:`ExperimentTime` of ``test`` (a name of :data:`TESTS`), with its step and the
    thesis' time filled in."""
    return ExperimentTime(test, STEPS[test], trials, simulated, dead_time, THESIS_DURATIONS[test])
