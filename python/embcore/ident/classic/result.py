"""What Procedure 3.1 gives: the raw steady-state points of each test and :class:`ClassicResult`
(the estimate, its normalisation, the experiment times and the redundant checks), each with a
polars view."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from embcore.errors import InputError
from embcore.params import Params

from ..model import IDENTIFIED
from .schedule import STEPS, TESTS, THESIS_DURATIONS, ExperimentTime

if TYPE_CHECKING:
    import polars as pl
    from _typeshed import DataclassInstance

__all__ = ["AirGapBreakawayData", "ClampedBreakawayData", "ClassicResult", "ConstantVelocityData", "StiffnessData"]

FloatArray = NDArray[np.float64]

#: Which test determines which parameter.
_SOURCE = {
    "k1": "stiffness", "k2": "stiffness", "Ts0": "breakaway_air_gap", "mu_s": "breakaway_clamped",
    "TC": "constant_velocity", "Tv": "constant_velocity", "omega_s": "constant_velocity",
}  # fmt: skip


def _columns(points: DataclassInstance) -> pl.DataFrame:
    """The fields of ``points`` (equal-length arrays) as the columns of a DataFrame, in order."""
    import polars as pl

    return pl.DataFrame({f.name: getattr(points, f.name) for f in dataclasses.fields(points)})


@dataclass(frozen=True)
class StiffnessData:
    """Steady-state points of the stiffness staircase (Fig. 3.6).

    Attributes
    ----------
    reference : ndarray
        Clamp-force reference of each level [N].
    motor_angle : ndarray
        Encoder angle during the dwell [rad].
    clamp_force : ndarray
        Mean measured clamp force during the dwell [N].
    samples : ndarray
        1 kHz samples averaged per level.
    """

    reference: FloatArray
    motor_angle: FloatArray
    clamp_force: FloatArray
    samples: FloatArray

    def to_polars(self) -> pl.DataFrame:
        """One row per level."""
        return _columns(self)


@dataclass(frozen=True)
class AirGapBreakawayData:
    """Break-away trials without clamping (Fig. 3.7).

    Attributes
    ----------
    direction : ndarray
        +1 (torque increased) or −1 (decreased).
    torque : ndarray
        Measured break-away torque, signed [N·m].
    increments : ndarray
        Increments applied until motion.
    """

    direction: FloatArray
    torque: FloatArray
    increments: FloatArray

    def to_polars(self) -> pl.DataFrame:
        """One row per trial."""
        return _columns(self)


@dataclass(frozen=True)
class ClampedBreakawayData:
    """Break-away trials with clamping (Fig. 3.8).

    Attributes
    ----------
    level : ndarray
        Clamp-force level of the trial [N].
    direction : ndarray
        +1 apply (torque increased) or −1 release (decreased).
    clamp_force : ndarray
        Mean measured clamp force at rest before the break-away [N].
    torque : ndarray
        Measured break-away torque, signed [N·m].
    """

    level: FloatArray
    direction: FloatArray
    clamp_force: FloatArray
    torque: FloatArray

    def to_polars(self) -> pl.DataFrame:
        """One row per trial."""
        return _columns(self)

    def level_means(self) -> pl.DataFrame:
        """Mean force and torque per level and direction (the points of Fig. 3.8)."""
        import polars as pl

        return (
            self.to_polars()
            .group_by("level", "direction", maintain_order=True)
            .agg(pl.col("clamp_force").mean(), pl.col("torque").mean(), pl.len().alias("trials"))
            .sort("level", "direction")
        )


@dataclass(frozen=True)
class ConstantVelocityData:
    """Steady-state points of the constant-velocity tests (Fig. 3.10), one per speed and direction.

    Attributes
    ----------
    speed_reference : ndarray
        Cruise speed of the reference, magnitude [rad/s].
    direction : ndarray
        +1 or −1.
    speed : ndarray
        Mean speed over the steady windows (encoder), signed [rad/s].
    torque : ndarray
        Friction torque: mean measured torque minus the inertia correction, signed [N·m].
    inertia_correction : ndarray
        ``J·(mean acceleration)`` subtracted [N·m].
    samples : ndarray
        Steady 1 kHz samples.
    windows : ndarray
        Steady windows (cruises) used.
    """

    speed_reference: FloatArray
    direction: FloatArray
    speed: FloatArray
    torque: FloatArray
    inertia_correction: FloatArray
    samples: FloatArray
    windows: FloatArray

    def to_polars(self) -> pl.DataFrame:
        """One row per speed and direction."""
        return _columns(self)


@dataclass(frozen=True)
class ClassicResult:
    """What Procedure 3.1 gives on the simulator.

    Attributes
    ----------
    estimate : ndarray (7,)
        Estimated [k1, k2, TC, Ts0, Tv, mu_s, omega_s] (order :data:`~embcore.ident.IDENTIFIED`),
        SI units.
    p_bar : ndarray (7,)
        ``estimate`` normalised by the nominal set (Table 3.1), as in (4.8).
    truth : ndarray (7,)
        The simulated truth's values.
    nominal : ndarray (7,)
        The normalisation (Table 3.1 unless given).
    params : Params
        The nominal set with the estimates substituted.
    stiffness, breakaway_air_gap, breakaway_clamped, constant_velocity
        The raw steady-state points of each test.
    durations : tuple of ExperimentTime
        Per test, in the order of :data:`TESTS`.
    checks : dict
        Redundant estimates: ``Ts0_clamped`` and ``mu_s_unconstrained`` (the clamped fit with a
        free intercept), ``gear_ratio`` (N from the two directions) and
        ``gear_ratio_constrained`` (the same with ``Ts0`` fixed; both NaN for ``"apply"``),
        ``Ts0_trial_std`` (spread of the air-gap trials) [SI].
    seed : int
    wall_time : float
        Computation time [s].
    warnings : list of str
    """

    estimate: FloatArray
    p_bar: FloatArray
    truth: FloatArray
    nominal: FloatArray
    params: Params
    stiffness: StiffnessData
    breakaway_air_gap: AirGapBreakawayData
    breakaway_clamped: ClampedBreakawayData
    constant_velocity: ConstantVelocityData
    durations: tuple[ExperimentTime, ...]
    checks: dict[str, float]
    seed: int
    wall_time: float
    warnings: list[str] = field(default_factory=list)

    @property
    def relative_error(self) -> FloatArray:
        """``estimate/truth − 1`` per parameter."""
        return np.asarray(self.estimate / self.truth - 1.0, dtype=np.float64)

    @property
    def total_duration(self) -> float:
        """Experiment time of the whole procedure, simulated plus scheduled [s]."""
        return float(sum(d.total for d in self.durations))

    @property
    def simulated_duration(self) -> float:
        """The part of :attr:`total_duration` integrated on the truth model [s]."""
        return float(sum(d.simulated for d in self.durations))

    def duration(self, test: str) -> ExperimentTime:
        """The :class:`ExperimentTime` of one test (a name of :data:`TESTS`)."""
        for d in self.durations:
            if d.test == test:
                return d
        raise InputError(f"input `test` = {test!r} is unknown; allowed: {', '.join(t for t, _ in TESTS)}")

    def to_polars(self) -> pl.DataFrame:
        """One row per parameter: the test and step that determine it, truth, estimate, error."""
        import polars as pl

        return pl.DataFrame({
            "parameter": list(IDENTIFIED),
            "test": [_SOURCE[n] for n in IDENTIFIED],
            "step": [STEPS[_SOURCE[n]] for n in IDENTIFIED],
            "truth": self.truth,
            "estimate": self.estimate,
            "relative_error": self.relative_error,
            "p_bar": self.p_bar,
            "nominal": self.nominal,
        })  # fmt: skip

    def durations_to_polars(self) -> pl.DataFrame:
        """One row per test and a ``total`` row: simulated, dead and total time and the thesis' [s]."""
        import polars as pl

        rows = list(self.durations)
        return pl.DataFrame({
            "test": [d.test for d in rows] + ["total"],
            "step": [d.step for d in rows] + [""],
            "trials": [d.trials for d in rows] + [sum(d.trials for d in rows)],
            "simulated": [d.simulated for d in rows] + [self.simulated_duration],
            "dead_time": [d.dead_time for d in rows] + [self.total_duration - self.simulated_duration],
            "total": [d.total for d in rows] + [self.total_duration],
            "thesis": [d.thesis for d in rows] + [THESIS_DURATIONS["total"]],
        })  # fmt: skip
