"""The incumbent identification, Procedure 3.1 (Sec. 3.2.2), emulated on the simulator.

The thesis identified the stiffness and friction of Table 3.1 from four steady-state tests, which
took about nine hours of data collection ("the break-away tests without clamping and with clamping
each took over four hours to complete, while the constant velocity tests required approximately
half an hour"). :func:`classic_procedure` runs the same four tests on the full-order truth model
(Σemb,sim (3.6) with its 5 kHz current loop and Karnopp friction (3.9)–(3.10)), with sensor noise,
and fits the same models, so the package can compare them with the one-minute optimal transient of
Ch. 4 in experiment time and in accuracy.

The tests (Procedure 3.1, Steps 2 and 3):

``stiffness`` (Step 2)
    The existing clamp-force controller (NTOC on the prior model, Table 3.1) steps the clamp force
    through a staircase of levels up to 30 kN; at each level, once the encoder is still, the torque
    is released (the brake is self-locking, ``mu_s > N``, SPEC §6), and the encoder angle and the
    mean measured clamp force are recorded over a dwell. ``Fcl = k1·θ³ + k2·θ²`` (3.8) is fitted
    by linear least squares, contact at θ = 0 (the encoder is assumed zeroed at contact).
``breakaway_air_gap`` (Step 3a)
    From rest in the air gap (θ < 0, Fcl = 0) the torque is raised in small increments, each held,
    until the encoder shows motion. The break-away torque is the level that initiated the motion
    (the thesis' definition), measured as the mean measured torque of the last hold at rest plus
    the increment (during the hold in which the motor moves, the current loop is disturbed by the
    back-EMF). Trials alternate in direction, so the motor stays in the gap, and ``Ts0`` is the
    mean of their magnitudes (the thesis: 1000 observations, Fig. 3.7).
``breakaway_clamped`` (Step 3b)
    At each clamp-force level, from rest, the torque is stepped from zero until motion. Increasing
    the force (``apply``) breaks away at ``Tm = N·Fcl + Ts``; decreasing it (``release``) at
    ``Tm = N·Fcl − Ts``, which is negative because the brake self-locks. With both directions,
    ``T = N·Fcl + d·(Ts0 + mu_s·Fcl)`` (d = ±1) is linear in (N, Ts0, mu_s); the thesis' final
    ``mu_s`` is the fit with ``Ts0`` fixed at the air-gap value (its "constrained linear fit",
    Fig. 3.8), here with both directions, so that the gear ratio need not be known. With
    ``clamped_directions="apply"`` the thesis' own reduction ``Ts = Tm − N·Fcl`` (N from the data
    sheet) is used. The force is the mean measured force at rest before the ramp. Trials
    alternate apply/release. A release break-away lets the brake unwind (sliding, its friction
    falls towards the Coulomb level and N·Fcl drives it open), so before each trial the brake must
    be at rest within 15 % of the level, else the force controller re-clamps it.
``constant_velocity`` (Step 3c)
    In the air gap a speed PI on the measured speed (feed-forward ``J·ω̇_ref`` and the
    nominal-model friction; one integrator per direction, which learns the rest of the friction at
    the test speed; bandwidth ``min(150, 25 + 12.5·v)`` rad/s) follows a trapezoidal speed
    reference (``velocity_acceleration``) back and forth through the gap: the reference reverses
    when the remaining gap equals its braking distance. Each cruise, after a settling time
    (``velocity_settle``, or five loop time constants where the cruise is long enough), is a
    steady window: its mean speed is the encoder displacement over it, its friction the mean
    measured torque minus ``J·(mean acceleration)``, from centred encoder differences at its ends
    (in the air gap J·ω̇ = Kt·iq − Tf exactly). A speed is done when each direction has
    ``velocity_measure`` seconds of steady data. ``Tf(ω) = Tv·ω + TC + (Ts0 − TC)/(1 +
    (ω/ωs)²)`` (3.9) is fitted to the magnitudes by scipy ``least_squares`` with ``Ts0`` fixed at
    the air-gap value (:func:`fit_friction_curve`; the thesis took TC, Tv and ωs from this test).

Sensors (1 kHz): encoder angle exact; clamp force, motor speed and motor torque (``Kt·iq``) with
additive Gaussian noise, σ = 20 N, 1 rad/s and 0.014 N·m by default (SPEC §6).

**Simulated vs scheduled time.** Every second in which the procedure takes data or moves the brake
is simulated on the full-order model: each approach, dwell and wait for rest, each torque increment
of every break-away trial (1000 in the air gap by default, as the thesis), every cruise and
reversal of the constant-velocity runs. What is not simulated is the dead time between trials and
tests (returning to the start, waiting for currents and temperatures to settle, logging), which is
*scheduled*: ``air_gap_reset`` per air-gap trial, ``clamped_reset`` per clamped trial,
``velocity_setup`` per speed. :class:`ExperimentTime` reports both; the experiment time is their
sum. Inside a hold in which the brake is stuck (break-away increments, stiffness dwells) the
signals are constant but for a few milliseconds of current-loop transient, so the 1 kHz samples
are not generated one by one: the plant is integrated through the hold in a few chunks (with
motion checks after 2 ms, 10 ms and three more times), the true torque averaged at the chunk ends,
and the mean of the hold's n i.i.d. noise samples drawn exactly, as one N(0, σ²/n) value. The
approaches and the constant-velocity runs are simulated sample by sample, the controllers seeing
the noisy measurements.

**Inherent biases of the steady-state method** (visible with noise off; the tests check them):

* Break-away torques are quantised by the torque increment: the level that initiated motion lies
  up to one increment above the true static friction, up to two when the motion just above it is
  a creep too slow for the encoder to see within one hold (in the air gap ``Ts0 < TC``, so
  friction rises with speed and the motor creeps at ω ≈ (Tm − Ts0)/Tv), and up to 0.1 increment
  below it (the current loop overshoots each increment by 10 % for one 200 µs period). So
  ``Ts0`` comes out high by 0…2 increments (+0.9 % with 0.5 mN·m), and the unconstrained
  intercept of the clamped fit by about half its increment (+12 % with 10 mN·m; the thesis saw the
  same: 4.95 vs 4.68 × 10⁻² N·m, "larger torque increments … could possibly have resulted in a
  slightly larger" value). With ``Ts0`` fixed, the offset moves into ``mu_s``, by at most
  ``increment·ΣF/ΣF²`` (+0.5 %, bound 1.1 %).
* On the Karnopp model the break-away torque is exactly ``Ts`` (3.10); a smooth (tanh) model has
  no stiction and would creep below it. The truth here is Karnopp.
* The ``Ts0`` error enters the Stribeck amplitude ``Ts0 − TC`` of the velocity fit, mainly ωs
  (its sensitivity is ≈ 1: +0.9 % in Ts0 gives ≈ +1 % in ωs).
* The air gap limits the constant-velocity runs (``air_gap``, 20 rad by default; the thesis'
  1 rad/s run of Fig. 3.9 lasted 18 s in one direction, so its gap was at least ≈ 18 rad): at
  250 rad/s a pass cruises ≈ 30 ms and its steady window is ≈ 20 ms, in which the speed has not
  quite settled; the inertia correction (2.9 % of the torque there) leaves ≤ 0.12 %.
* Speed-sensor noise drives the loop: at 0.5 rad/s a 150 rad/s loop pushes the speed through
  zero and lowers the mean friction by ≈ 14 %; hence the bandwidth schedule (≈ 0.3 % left).
* Noise matters little: with the default sensors and schedule the estimates move by ≤ 0.5 % from
  their noise-free values; the spread of the air-gap break-away torques (≈ 1.4 mN·m, the torque
  noise averaged over one hold) is far below the thesis' 9 mN·m (Fig. 3.7), which came from the
  hardware, not from its sensors.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares  # type: ignore[import-untyped]

from embcore import _core
from embcore._arrays import as_vector
from embcore.control.controllers import Ntoc, friction_eps_for
from embcore.errors import EmbcoreError, InputError
from embcore.params import Params

from .model import IDENTIFIED

if TYPE_CHECKING:
    import polars as pl

__all__ = [
    "THESIS_DURATIONS",
    "TESTS",
    "AirGapBreakawayData",
    "ClampedBreakawayData",
    "ClassicResult",
    "ClassicSchedule",
    "ConstantVelocityData",
    "ExperimentTime",
    "StiffnessData",
    "classic_procedure",
    "fit_friction_curve",
]

FloatArray = NDArray[np.float64]

#: The four tests of Procedure 3.1, in the order they run, with their step numbers.
TESTS = (
    ("stiffness", "2"),
    ("breakaway_air_gap", "3a"),
    ("breakaway_clamped", "3b"),
    ("constant_velocity", "3c"),
)

#: The thesis' experiment times [s] (Sec. 3.2.2: "each took over four hours", "approximately half
#: an hour"; "nine hours of data collection" in all, Sec. 4.4). The stiffness test's is not stated.
THESIS_DURATIONS: dict[str, float | None] = {
    "stiffness": None,
    "breakaway_air_gap": 4.0 * 3600.0,
    "breakaway_clamped": 4.0 * 3600.0,
    "constant_velocity": 0.5 * 3600.0,
    "total": 9.0 * 3600.0,
}

#: Which test determines which parameter.
_SOURCE = {
    "k1": "stiffness", "k2": "stiffness", "Ts0": "breakaway_air_gap", "mu_s": "breakaway_clamped",
    "TC": "constant_velocity", "Tv": "constant_velocity", "omega_s": "constant_velocity",
}  # fmt: skip
_STEP = dict(TESTS)

_SAMPLE_RATE = 1000.0  # sensors and controllers [Hz]
_HOLD_CHUNKS = 4  # integration chunks per stuck hold (see the module docstring)
_SETTLE = 0.05  # zero-torque settling after an approach or a break-away [s]
_GAP_MARGIN = 1.0  # kept free at each end of the air gap [rad]
_DRIFT = 0.15  # re-approach a clamped level when the force drifts this far (relative)
_STILL = 1e-5  # encoder change that counts as still [rad]
_APPROACH_WAIT = 1.0  # longest wait for the brake to come to rest after an approach [s]
_APPROACH_ATTEMPTS = 5
_VELOCITY_BANDWIDTH = (25.0, 12.5, 150.0)  # speed-loop ω_n = min(max, a + b·v) [rad/s]
_MIN_WINDOW = 10  # shortest steady window used [samples]


def _default_speeds() -> tuple[float, ...]:
    # Fig. 3.10 covers 0–250 rad/s, densely at low speed where the Stribeck term lives.
    return (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.5, 15.0, 20.0, 25.0, 30.0,
            40.0, 50.0, 75.0, 100.0, 125.0, 150.0, 175.0, 200.0, 225.0, 250.0)  # fmt: skip


@dataclass(frozen=True)
class ClassicSchedule:
    """The test schedule of Procedure 3.1 (defaults: the full schedule, ≈ 7.5 h of experiment).

    Durations are in seconds and are rounded to whole 1 kHz samples; torques in N·m, forces in N,
    speeds in rad/s. "Simulated" times are integrated on the truth model, "scheduled" dead times
    are only counted (see the module docstring).

    Attributes
    ----------
    stiffness_levels : tuple of float
        Clamp-force references of the staircase [N] (each in (0, Fcl_max]).
    stiffness_approach : float
        Closed-loop time to reach each level [s] (simulated).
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
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise InputError(f"input `schedule.{name}` = {value!r} is invalid: allowed an integer ≥ 1")
            object.__setattr__(self, name, int(value))
        positive = ("stiffness_approach", "stiffness_dwell", "air_gap_increment", "air_gap_hold", "clamped_increment",
                    "clamped_hold", "velocity_measure", "velocity_acceleration")  # fmt: skip
        for name in positive:
            _check(f"schedule.{name}", getattr(self, name), "finite and > 0", lambda v: v > 0.0)
        for name in ("air_gap_reset", "clamped_reset", "velocity_setup", "velocity_settle"):
            _check(f"schedule.{name}", getattr(self, name), "finite and ≥ 0", lambda v: v >= 0.0)
        for name in ("stiffness_approach", "stiffness_dwell", "air_gap_hold", "clamped_hold", "velocity_measure"):
            if round(getattr(self, name) * _SAMPLE_RATE) < 1:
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


def _check(name: str, value: object, allowed: str, ok: Callable[[float], bool]) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"input `{name}` = {value!r} is invalid: allowed {allowed}")
    v = float(value)
    if not (math.isfinite(v) and ok(v)):
        raise InputError(f"input `{name}` = {value!r} is invalid: allowed {allowed}")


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
        import polars as pl

        return pl.DataFrame({"reference": self.reference, "motor_angle": self.motor_angle,
                             "clamp_force": self.clamp_force, "samples": self.samples})  # fmt: skip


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
        import polars as pl

        return pl.DataFrame({"direction": self.direction, "torque": self.torque, "increments": self.increments})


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
        import polars as pl

        return pl.DataFrame({"level": self.level, "direction": self.direction,
                             "clamp_force": self.clamp_force, "torque": self.torque})  # fmt: skip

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
        import polars as pl

        return pl.DataFrame({
            "speed_reference": self.speed_reference, "direction": self.direction, "speed": self.speed,
            "torque": self.torque, "inertia_correction": self.inertia_correction, "samples": self.samples,
            "windows": self.windows,
        })  # fmt: skip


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
        free intercept), ``gear_ratio`` (N from the two directions; NaN for ``"apply"``),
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
            "step": [_STEP[_SOURCE[n]] for n in IDENTIFIED],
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


# --------------------------------------------------------------------------------------------
# The test bench: the truth plant, its sensors and the experiment clock.


class _Bench:
    """The full-order truth plant sampled at 1 kHz with noisy sensors and a simulated-time clock."""

    def __init__(self, truth: Params, angle: float, rng: np.random.Generator, sigma: tuple[float, float, float]) -> None:
        # The Rust stepper behind :class:`embcore.Plant` (full order, Karnopp friction, default
        # integrator), called directly: these loops make millions of calls.
        self.plant = _core.Plant(truth, "full", [angle, 0.0], "karnopp", "euler", 1, "auto")
        self.rng = rng
        self.sigma = sigma
        self.sigma_force, self.sigma_speed, self.sigma_torque = sigma
        self.dt = 1.0 / _SAMPLE_RATE
        self.samples = 0
        self._noise: list[list[float]] = []
        self._next = 0

    @property
    def simulated(self) -> float:
        """Simulated time so far [s]."""
        return self.samples * self.dt

    def noise(self) -> list[float]:
        """The next [force, speed, torque] sensor-noise sample [N, rad/s, N·m]."""
        if self._next >= len(self._noise):
            self._noise = (self.rng.standard_normal((4096, 3)) * np.asarray(self.sigma)).tolist()
            self._next = 0
        self._next += 1
        return self._noise[self._next - 1]

    def read(self) -> tuple[float, float, float, float, float]:
        """One sample: (angle, true speed, measured force, measured speed, measured torque)."""
        n = self.noise()
        s = self.plant.sample(0.0)
        speed = s["motor_speed"]
        return s["motor_angle"], speed, s["clamp_force"] + n[0], speed + n[1], s["motor_torque"] + n[2]

    def step(self, torque: float) -> None:
        """Hold ``torque`` for one sample period."""
        self.plant.advance(torque, self.dt)
        self.samples += 1

    def state(self) -> tuple[float, float]:
        """True (angle, clamp force) now."""
        s = self.plant.sample(0.0)
        return s["motor_angle"], s["clamp_force"]

    def hold(self, torque: float, duration: float, watch: tuple[float, float] | None = None) -> tuple[float, float, int, bool]:
        """Hold ``torque`` for ``duration``: (final angle, mean true torque, samples simulated, moved).

        With ``watch = (start angle, threshold)`` the hold stops at the first check at which the
        encoder has moved more than the threshold from the start (checks after 2 ms, 10 ms and
        at three more instants: a Karnopp break-away happens as the current rises, and the
        motor is stopped before it runs far)."""
        n = max(1, round(duration * _SAMPLE_RATE))
        sizes = [2, 8] + _split(n - 10, _HOLD_CHUNKS - 1) if n >= 20 else _split(n, min(n, _HOLD_CHUNKS))
        mean = 0.0
        done = 0
        angle = 0.0
        moved = False
        for size in sizes:
            self.plant.advance(torque, size * self.dt)
            s = self.plant.sample(0.0)
            mean += s["motor_torque"] * size
            done += size
            angle = s["motor_angle"]
            if watch is not None and abs(angle - watch[0]) > watch[1]:
                moved = True
                break
        self.samples += done
        return angle, mean / done, done, moved

    def mean_noise(self, sigma: float, samples: int) -> float:
        """The mean of ``samples`` i.i.d. N(0, σ²) sensor samples, drawn as one value."""
        return sigma * float(self.rng.standard_normal()) / math.sqrt(samples)

    def at_rest(self) -> bool:
        """Hold zero torque for the settling time: whether the encoder stayed still."""
        start, _ = self.state()
        return not self.hold(0.0, _SETTLE, (start, _STILL))[3]

    def approach(self, controller: Ntoc, force: float, duration: float) -> None:
        """Drive to the clamp force ``force`` with the force controller, keep it on until the
        encoder has been still for 20 ms, then release the torque (the brake self-locks).

        Releasing a brake that still moves backwards would let it unwind: sliding, its friction
        drops to the Coulomb level and the load torque N·Fcl drives it open. If that happens the
        approach is repeated.
        """
        steps = max(1, round(duration * _SAMPLE_RATE))
        for _ in range(_APPROACH_ATTEMPTS):
            controller.reset()
            still = 0
            last = float("nan")
            for k in range(steps + round(_APPROACH_WAIT * _SAMPLE_RATE)):
                angle, _, measured_force, measured_speed, _ = self.read()
                still = still + 1 if abs(angle - last) <= _STILL else 0
                last = angle
                if k >= steps and still >= 20:
                    break
                self.step(controller.step(measured_force, angle, measured_speed, force))
            if self.at_rest():
                return
        raise EmbcoreError(f"the force controller did not bring the brake to rest at {force:.0f} N")


# --------------------------------------------------------------------------------------------
# The four tests.


def _stiffness(controller: Ntoc, s: ClassicSchedule, bench: _Bench,
               tick: _Tick) -> tuple[StiffnessData, float, float, list[str]]:  # fmt: skip
    notes: list[str] = []
    angles, forces, samples = [], [], []
    for level in s.stiffness_levels:
        bench.approach(controller, level, s.stiffness_approach)
        start, _ = bench.state()
        angle, _, n, _ = bench.hold(0.0, s.stiffness_dwell)
        _, force = bench.state()
        if abs(angle - start) > 1e-6:
            notes.append(f"stiffness: the brake moved {angle - start:.3g} rad during the dwell at {level:.0f} N")
        angles.append(angle)
        forces.append(force + bench.mean_noise(bench.sigma_force, n))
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


def _split(n: int, parts: int) -> list[int]:
    return [n // parts + (1 if i < n % parts else 0) for i in range(parts)]


def _breakaway(bench: _Bench, direction: float, increment: float, hold: float, threshold: float,
               limit: float, what: str) -> tuple[float, int, int]:  # fmt: skip
    """Step the torque from rest until the encoder moves: (break-away torque, increments, samples
    at rest before the motion).

    The trial starts with a zero-torque hold. The break-away torque is the level that initiated
    the motion, measured as the mean measured torque of the last hold at rest plus the increment:
    once the motor moves, the current loop follows the back-EMF and the torque of that hold is no
    longer the break-away torque.
    """
    start, _ = bench.state()
    _, mean, rest, _ = bench.hold(0.0, hold)
    last = mean + bench.mean_noise(bench.sigma_torque, rest)
    k = 0
    while True:
        k += 1
        torque = direction * k * increment
        if abs(torque) > limit:
            raise EmbcoreError(f"{what}: no break-away up to the torque limit {limit} N·m")
        _, mean, n, moved = bench.hold(torque, hold, (start, threshold))
        if moved:
            bench.hold(0.0, _SETTLE)
            return last + direction * increment, k, rest
        last = mean + bench.mean_noise(bench.sigma_torque, n)
        rest += n


def _air_gap(truth: Params, s: ClassicSchedule, bench: _Bench, air_gap: float, threshold: float,
             tick: _Tick) -> tuple[AirGapBreakawayData, float, float]:  # fmt: skip
    directions, torques, increments = [], [], []
    for i in range(s.air_gap_trials):
        direction = 1.0 if i % 2 == 0 else -1.0
        torque, k, _ = _breakaway(bench, direction, s.air_gap_increment, s.air_gap_hold, threshold,
                                  truth.Tm_max, "break-away test without clamping")  # fmt: skip
        angle, _ = bench.state()
        if not (-air_gap < angle < 0.0):
            raise EmbcoreError(f"break-away test without clamping: the motor left the air gap (θ = {angle:.3f} rad)")
        directions.append(direction)
        torques.append(torque)
        increments.append(k)
        tick()
    data = AirGapBreakawayData(np.array(directions), np.array(torques), np.array(increments, dtype=np.float64))
    magnitudes = np.abs(data.torque)
    return data, float(np.mean(magnitudes)), float(np.std(magnitudes))


def _clamped(truth: Params, nominal: Params, controller: Ntoc, s: ClassicSchedule, bench: _Bench, ts0: float,
             threshold: float, tick: _Tick) -> tuple[ClampedBreakawayData, float, dict[str, float]]:  # fmt: skip
    levels, directions, forces, torques = [], [], [], []
    pattern = (1.0, -1.0) if s.clamped_directions == "both" else (1.0,)
    for level in s.clamped_levels:
        bench.approach(controller, level, s.stiffness_approach)
        for _ in range(s.clamped_trials):
            for direction in pattern:
                # At rest near the level? (A release break-away lets the brake unwind.)
                _, _, reading, _, _ = bench.read()
                if abs(reading - level) > _DRIFT * level or not bench.at_rest():
                    bench.approach(controller, level, s.stiffness_approach)
                _, force = bench.state()
                torque, _, rest = _breakaway(bench, direction, s.clamped_increment, s.clamped_hold, threshold,
                                             truth.Tm_max, f"break-away test with clamping at {level:.0f} N")  # fmt: skip
                levels.append(level)
                directions.append(direction)
                forces.append(force + bench.mean_noise(bench.sigma_force, rest))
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


def _friction_curve(speed: FloatArray, tc: float, ts0: float, tv: float, omega_s: float) -> FloatArray:
    # (3.9) in the air gap (Ts = Ts0), ω > 0.
    return np.asarray(tv * speed + tc + (ts0 - tc) / (1.0 + (speed / omega_s) ** 2), dtype=np.float64)


def fit_friction_curve(speed: ArrayLike, torque: ArrayLike, static_friction: float, *,
                       start: Params | None = None) -> tuple[float, float, float]:  # fmt: skip
    """Fit the air-gap friction curve (3.9) to constant-velocity points (Step 3c).

    ``|T| = Tv·|ω| + TC + (Ts0 − TC)/(1 + (ω/ωs)²)`` with ``Ts0`` fixed, by scipy
    ``least_squares`` (unweighted, as the thesis; TC > 0, Tv ≥ 0, ωs > 0).

    Parameters
    ----------
    speed, torque : array_like
        Mean motor speed [rad/s] and friction torque [N·m] of each point, signed (the fit uses
        magnitudes, so both directions enter).
    static_friction : float
        ``Ts0`` [N·m], from the break-away tests without clamping.
    start : Params, optional
        Start of the iteration (default Table 3.1).

    Returns
    -------
    (TC, Tv, omega_s) : tuple of float
        [N·m, N·m·s/rad, rad/s].
    """
    w = np.abs(as_vector("speed", speed))
    t = np.abs(as_vector("torque", torque))
    if w.shape != t.shape or np.unique(w).size < 3:
        raise InputError(f"inputs `speed` {w.shape} and `torque` {t.shape} are invalid: allowed equal lengths with ≥ 3 distinct speeds")
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(t))):
        raise InputError("inputs `speed` and `torque` hold NaN or inf")
    _check("static_friction", static_friction, "finite and ≥ 0 [N·m]", lambda v: v >= 0.0)
    p = start if start is not None else Params.nominal()
    scale = np.array([p.TC, p.Tv, p.omega_s])

    def residual(x: FloatArray) -> FloatArray:
        return _friction_curve(w, x[0] * scale[0], float(static_friction), x[1] * scale[1], x[2] * scale[2]) - t

    fit = least_squares(residual, np.ones(3), bounds=([1e-9, 0.0, 1e-6], [np.inf, np.inf, np.inf]),
                        xtol=1e-14, ftol=1e-14, gtol=1e-14)  # fmt: skip
    tc, tv, omega_s = (float(v) for v in fit.x * scale)
    return tc, tv, omega_s


def _cruise(truth: Params, nominal: Params, s: ClassicSchedule, speed: float, air_gap: float,
            rng: np.random.Generator, sigma: tuple[float, float, float]) -> tuple[list[tuple[float, ...]], float]:  # fmt: skip
    """Back-and-forth constant-speed runs at ``speed``: per direction (mean speed, friction
    torque, inertia correction, samples, windows), and the simulated time."""
    low, high = -air_gap + _GAP_MARGIN, -_GAP_MARGIN
    bench = _Bench(truth, low, rng, sigma)
    dt = bench.dt
    a, b, top = _VELOCITY_BANDWIDTH
    bandwidth = min(top, a + b * speed)
    kp, ki = 2.0 * bandwidth * nominal.J, bandwidth**2 * nominal.J
    acceleration = s.velocity_acceleration
    braking = speed * speed / (2.0 * acceleration)
    tc, ts0, tv, omega_s = nominal.TC, nominal.Ts0, nominal.Tv, nominal.omega_s
    integrator = {1: 0.0, -1: 0.0}
    needed = round(s.velocity_measure * _SAMPLE_RATE)
    # Settling discarded at the start of each cruise: five loop time constants where the cruise
    # is long enough (low speeds, slow loop), at least ``velocity_settle``.
    cruise = (high - low - 2.0 * braking) / speed
    settle = round(max(s.velocity_settle, min(5.0 / bandwidth, 0.25 * cruise)) * _SAMPLE_RATE)
    # Per direction: [samples, Σ samples·mean speed, Σ samples·friction, Σ samples·J·α, windows]
    totals = {1: [0.0, 0.0, 0.0, 0.0, 0.0], -1: [0.0, 0.0, 0.0, 0.0, 0.0]}
    angles: list[float] = []  # the window's encoder angles, with one sample before it
    torques: list[float] = []  # its measured torques
    direction = 1
    reference = 0.0
    previous_angle = low
    cruising = 0
    limit = 50.0 * (2.0 * s.velocity_measure + (high - low) / speed + 1.0)
    tm_max = nominal.Tm_max

    def close(after: float) -> None:
        # A steady window of n samples at t_1…t_n (angles[0] is t_0, ``after`` is t_n+1). Its mean
        # speed is the encoder displacement over it; J·ω̇ = Kt·iq − Tf in the air gap, so the mean
        # friction is the mean torque (trapezoidal, over [t_1, t_n]) minus J·(ω(t_n) − ω(t_1))/T,
        # the end speeds by centred encoder differences.
        n = len(torques)
        if n >= _MIN_WINDOW:
            duration = (n - 1) * dt
            mean_speed = (angles[n] - angles[1]) / duration
            mean_torque = (sum(torques) - 0.5 * (torques[0] + torques[-1])) / (n - 1)
            first = (angles[2] - angles[0]) / (2.0 * dt)
            last = (after - angles[n - 1]) / (2.0 * dt)
            correction = nominal.J * (last - first) / duration
            t = totals[direction]
            t[0] += n
            t[1] += n * mean_speed
            t[2] += n * (mean_torque - correction)
            t[3] += n * correction
            t[4] += 1
        angles.clear()
        torques.clear()

    sample, advance, noise = bench.plant.sample, bench.plant.advance, bench.noise
    step_change = acceleration * dt
    inertia = nominal.J
    steps = 0
    max_steps = round(limit * _SAMPLE_RATE)
    while True:
        if steps > max_steps:
            raise EmbcoreError(f"constant-velocity test at {speed} rad/s: no steady state within {limit:.0f} s")
        n = noise()
        x = sample(0.0)
        angle = x["motor_angle"]
        measured_speed = x["motor_speed"] + n[1]
        if angle >= 0.0 or angle <= -air_gap:
            raise EmbcoreError(f"constant-velocity test at {speed} rad/s left the air gap (θ = {angle:.2f} rad)")
        turn = (direction > 0 and angle >= high - braking) or (direction < 0 and angle <= low + braking)
        if turn or min(totals[1][0] + (len(torques) if direction > 0 else 0),
                       totals[-1][0] + (len(torques) if direction < 0 else 0)) >= needed:  # fmt: skip
            close(angle)
            if not turn:
                break
            direction = -direction
            cruising = 0
        target = direction * speed
        if reference == target:
            change = 0.0
            cruising += 1
            if cruising > settle:
                if not angles:
                    angles.append(previous_angle)
                angles.append(angle)
                torques.append(x["motor_torque"] + n[2])
        else:
            change = target - reference
            if change > step_change:
                change = step_change
                reference += change
            elif change < -step_change:
                change = -step_change
                reference += change
            else:
                reference = target
            cruising = 0
        previous_angle = angle
        error = reference - measured_speed
        sign = 1 if reference >= 0.0 else -1
        # Feed-forward: J·ω̇_ref and the nominal friction (3.9) at the reference speed; one
        # integrator per direction learns the rest.
        w = abs(reference)
        friction = math.copysign(tv * w + tc + (ts0 - tc) / (1.0 + (w / omega_s) ** 2), reference) if w > 0.0 else 0.0
        command = inertia * change / dt + friction + integrator[sign] + kp * error
        if command > tm_max:
            command = tm_max
        elif command < -tm_max:
            command = -tm_max
        else:
            integrator[sign] += ki * error * dt
        advance(command, dt)
        steps += 1
    bench.samples += steps
    rows: list[tuple[float, ...]] = []
    for sign in (1, -1):
        count, speed_sum, friction_sum, correction_sum, windows = totals[sign]
        rows.append((float(sign), speed_sum / count, friction_sum / count, correction_sum / count, count, windows))
    return rows, bench.simulated


def _constant_velocity(truth: Params, nominal: Params, s: ClassicSchedule, ts0: float, air_gap: float,
                       rng: np.random.Generator, sigma: tuple[float, float, float],
                       tick: _Tick) -> tuple[ConstantVelocityData, tuple[float, float, float], float]:  # fmt: skip
    rows: list[list[float]] = []
    simulated = 0.0
    for speed in s.velocity_speeds:
        points, seconds = _cruise(truth, nominal, s, speed, air_gap, rng, sigma)
        simulated += seconds
        rows.extend([speed, *p] for p in points)
        tick()
    table = np.array(rows)
    data = ConstantVelocityData(
        speed_reference=table[:, 0], direction=table[:, 1], speed=table[:, 2], torque=table[:, 3],
        inertia_correction=table[:, 4], samples=table[:, 5], windows=table[:, 6],
    )  # fmt: skip
    tc, tv, omega_s = fit_friction_curve(data.speed, data.torque, ts0, start=nominal)
    return data, (tc, tv, omega_s), simulated


class _Tick:
    """Progress: a tqdm bar over the units of work, or nothing."""

    def __init__(self, total: int, progress: bool | None) -> None:
        from tqdm import tqdm  # type: ignore[import-untyped]

        self._bar = tqdm(total=total, desc="Procedure 3.1", unit="step", disable=None if progress is None else not progress, leave=False)

    def stage(self, name: str) -> None:
        self._bar.set_description(f"Procedure 3.1: {name}")

    def __call__(self) -> None:
        self._bar.update(1)

    def close(self) -> None:
        self._bar.close()


# --------------------------------------------------------------------------------------------


def classic_procedure(
    truth: Params | None = None,
    *,
    schedule: ClassicSchedule | None = None,
    quick: bool = False,
    nominal: Params | None = None,
    force_noise_std: float = 20.0,
    speed_noise_std: float = 1.0,
    torque_noise_std: float = 0.014,
    air_gap: float = 20.0,
    motion_threshold: float = 2e-3,
    seed: int = 0,
    progress: bool | None = None,
) -> ClassicResult:
    """Run Procedure 3.1 (stiffness stepping, two break-away tests, constant-velocity tests) on the
    full-order truth model and fit Table 3.1's stiffness and friction parameters.

    Parameters
    ----------
    truth : Params, optional
        The simulated brake (default ``Params.optimised()``, Table 4.3), with Karnopp friction.
    schedule : ClassicSchedule, optional
        Levels, trials, increments, holds and dead times; default :meth:`ClassicSchedule.full`
        (≈ 7.5 h of experiment, ≈ 10 s of computation), or :meth:`ClassicSchedule.quick` with
        ``quick=True``.
    quick : bool
        Use the quick schedule (ignored when ``schedule`` is given).
    nominal : Params, optional
        The operator's prior (default Table 3.1): the normalisation of ``p_bar``, the model of the
        force controller and of the speed loop's feed-forward, J and N (data sheet).
    force_noise_std, speed_noise_std, torque_noise_std : float
        Sensor noise std of the clamp force [N], motor speed [rad/s] and motor torque
        ``Kt·iq`` [N·m], each ≥ 0 (0 switches it off).
    air_gap : float
        Free travel behind the contact point [rad]: the motor may use θ ∈ (−air_gap, 0).
    motion_threshold : float
        Encoder displacement that counts as motion in the break-away tests [rad].
    seed : int
        Seed of the sensor noise (≥ 0): the same seed gives the same result.
    progress : bool, optional
        Show a tqdm progress bar; None: when stderr is a terminal.

    Returns
    -------
    ClassicResult

    Raises
    ------
    InputError
        For a bad argument, naming it (a level above Fcl_max, a speed at or above omega_max, an
        air gap too short for the fastest constant-velocity run, …).
    EmbcoreError
        If a test cannot complete (no break-away below Tm_max, the motor leaves the air gap).

    Examples
    --------
    >>> r = classic_procedure(quick=True, seed=0, progress=False)  # doctest: +SKIP
    >>> r.to_polars().select("parameter", "truth", "estimate", "relative_error")  # doctest: +SKIP
    >>> r.durations_to_polars()  # simulated, dead and total time per test [s]  # doctest: +SKIP
    """
    started = time.perf_counter()
    truth = Params.optimised() if truth is None else truth
    if not isinstance(truth, Params):
        raise InputError(f"input `truth` = {truth!r} is invalid: allowed a Params")
    base = Params.nominal() if nominal is None else nominal
    if not isinstance(base, Params):
        raise InputError(f"input `nominal` = {base!r} is invalid: allowed a Params")
    if schedule is not None and not isinstance(schedule, ClassicSchedule):
        raise InputError(f"input `schedule` = {schedule!r} is invalid: allowed a ClassicSchedule")
    s = schedule if schedule is not None else (ClassicSchedule.quick() if quick else ClassicSchedule.full())
    for name, value in (("force_noise_std", force_noise_std), ("speed_noise_std", speed_noise_std),
                        ("torque_noise_std", torque_noise_std)):  # fmt: skip
        _check(name, value, "finite and ≥ 0", lambda v: v >= 0.0)
    _check("air_gap", air_gap, "finite and > 0 [rad]", lambda v: v > 2.0 * _GAP_MARGIN)
    _check("motion_threshold", motion_threshold, "finite and > 0 [rad]", lambda v: v > 0.0)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"input `seed` = {seed!r} is invalid: allowed an integer ≥ 0")
    for name in ("stiffness_levels", "clamped_levels"):
        top = max(getattr(s, name))
        if top > truth.Fcl_max:
            raise InputError(f"input `schedule.{name}` is invalid: {top} N exceeds Fcl_max = {truth.Fcl_max} N")
    fastest = max(s.velocity_speeds)
    if fastest >= truth.omega_max:
        raise InputError(f"input `schedule.velocity_speeds` is invalid: {fastest} rad/s is not below omega_max = {truth.omega_max} rad/s")
    stroke = air_gap - 2.0 * _GAP_MARGIN
    needed = fastest**2 / s.velocity_acceleration + fastest * (s.velocity_settle + (_MIN_WINDOW + 2) / _SAMPLE_RATE)
    if stroke < needed:
        raise InputError(f"input `air_gap` = {air_gap} rad is invalid: the {fastest} rad/s runs need at least "
                         f"{needed + 2.0 * _GAP_MARGIN:.2f} rad (raise it, or lower the speeds)")  # fmt: skip
    if motion_threshold >= 0.5 * stroke:
        raise InputError(f"input `motion_threshold` = {motion_threshold} rad is invalid: allowed < {0.5 * stroke} rad")

    sigma = (float(force_noise_std), float(speed_noise_std), float(torque_noise_std))
    rngs = [np.random.default_rng(child) for child in np.random.SeedSequence(int(seed)).spawn(4)]
    controller = Ntoc(base, friction_eps=friction_eps_for(sigma[1]))
    units = len(s.stiffness_levels) + s.air_gap_trials + len(s.clamped_levels) + len(s.velocity_speeds)
    tick = _Tick(units, progress)
    notes: list[str] = []
    try:
        tick.stage("stiffness")
        bench = _Bench(truth, -_GAP_MARGIN, rngs[0], sigma)
        stiffness, k1, k2, more = _stiffness(controller, s, bench, tick)
        notes += more
        t_stiffness = bench.simulated

        tick.stage("break-away in the air gap")
        bench = _Bench(truth, -0.5 * air_gap, rngs[1], sigma)
        air, ts0, ts0_std = _air_gap(truth, s, bench, air_gap, motion_threshold, tick)
        t_air = bench.simulated

        tick.stage("break-away with clamping")
        bench = _Bench(truth, -_GAP_MARGIN, rngs[2], sigma)
        clamped, mu_s, checks = _clamped(truth, base, controller, s, bench, ts0, motion_threshold, tick)
        t_clamped = bench.simulated

        tick.stage("constant velocity")
        velocity, (tc, tv, omega_s), t_velocity = _constant_velocity(truth, base, s, ts0, air_gap, rngs[3], sigma, tick)
    finally:
        tick.close()
    checks["Ts0_trial_std"] = ts0_std

    values = {"k1": k1, "k2": k2, "TC": tc, "Ts0": ts0, "Tv": tv, "mu_s": mu_s, "omega_s": omega_s}
    estimate = np.array([values[n] for n in IDENTIFIED])
    nominal_vector = np.array([getattr(base, n) for n in IDENTIFIED])
    try:
        params = base.replace(**values)
    except ValueError as error:
        notes.append(f"estimated parameters are not a valid parameter set: {error}")
        params = base
    trials_clamped = len(s.clamped_levels) * s.clamped_trials * (2 if s.clamped_directions == "both" else 1)
    durations = (
        ExperimentTime("stiffness", "2", len(s.stiffness_levels), t_stiffness, 0.0, THESIS_DURATIONS["stiffness"]),
        ExperimentTime("breakaway_air_gap", "3a", s.air_gap_trials, t_air, s.air_gap_trials * s.air_gap_reset,
                       THESIS_DURATIONS["breakaway_air_gap"]),
        ExperimentTime("breakaway_clamped", "3b", trials_clamped, t_clamped, trials_clamped * s.clamped_reset,
                       THESIS_DURATIONS["breakaway_clamped"]),
        ExperimentTime("constant_velocity", "3c", len(s.velocity_speeds), t_velocity,
                       len(s.velocity_speeds) * s.velocity_setup, THESIS_DURATIONS["constant_velocity"]),
    )  # fmt: skip
    for note in notes:
        warnings.warn(note, RuntimeWarning, stacklevel=2)
    return ClassicResult(
        estimate=estimate,
        p_bar=estimate / nominal_vector,
        truth=np.array([getattr(truth, n) for n in IDENTIFIED]),
        nominal=nominal_vector,
        params=params,
        stiffness=stiffness,
        breakaway_air_gap=air,
        breakaway_clamped=clamped,
        constant_velocity=velocity,
        durations=durations,
        checks=checks,
        seed=int(seed),
        wall_time=time.perf_counter() - started,
        warnings=notes,
    )

