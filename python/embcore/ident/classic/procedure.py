"""The driver of Procedure 3.1: :func:`classic_procedure` checks its inputs, runs the four tests
in order on fresh rigs, each with its own noise stream, and assembles a :class:`ClassicResult`."""

from __future__ import annotations

import time
import warnings

import numpy as np

from embcore.control.controllers import Ntoc, friction_eps_for
from embcore.errors import InputError
from embcore.params import Params

from ..model import IDENTIFIED, parameter_names
from .breakaway import air_gap_test, clamped_test
from .result import ClassicResult
from .rig import GAP_MARGIN, Rig
from .schedule import ClassicSchedule, check_integer, check_number, experiment_time
from .stiffness import stiffness_test
from .velocity import constant_velocity_test, required_stroke

__all__ = ["classic_procedure"]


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
        The simulated brake (default ``Params.optimised()``, Table 4.3), with Karnopp friction; any
        calliper (another stiffness curve: its k1, k2 truth is NaN; LuGre: simulated as such).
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
    if parameter_names(base) != IDENTIFIED:
        raise InputError(
            "input `nominal` is invalid: Procedure 3.1 fits the cubic stiffness (3.8) and the thesis' friction, "
            f"not {base.stiffness_curve.describe()} with {base.friction_model.kind} friction; identify that "
            "structure with estimate_oem_pooled"
        )
    if schedule is not None and not isinstance(schedule, ClassicSchedule):
        raise InputError(f"input `schedule` = {schedule!r} is invalid: allowed a ClassicSchedule")
    s = schedule if schedule is not None else (ClassicSchedule.quick() if quick else ClassicSchedule.full())
    for name, value in (("force_noise_std", force_noise_std), ("speed_noise_std", speed_noise_std),
                        ("torque_noise_std", torque_noise_std)):  # fmt: skip
        check_number(name, value, "finite and ≥ 0", lambda v: v >= 0.0)
    check_number("air_gap", air_gap, "finite and > 0 [rad]", lambda v: v > 2.0 * GAP_MARGIN)
    check_number("motion_threshold", motion_threshold, "finite and > 0 [rad]", lambda v: v > 0.0)
    seed = check_integer("seed", seed, 0)
    for name in ("stiffness_levels", "clamped_levels"):
        top = max(getattr(s, name))
        if top > truth.Fcl_max:
            raise InputError(f"input `schedule.{name}` is invalid: {top} N exceeds Fcl_max = {truth.Fcl_max} N")
    fastest = max(s.velocity_speeds)
    if fastest >= truth.omega_max:
        raise InputError(f"input `schedule.velocity_speeds` is invalid: {fastest} rad/s is not below omega_max = {truth.omega_max} rad/s")
    stroke = air_gap - 2.0 * GAP_MARGIN
    needed = required_stroke(s)
    if stroke < needed:
        raise InputError(f"input `air_gap` = {air_gap} rad is invalid: the {fastest} rad/s runs need at least "
                         f"{needed + 2.0 * GAP_MARGIN:.2f} rad (raise it, or lower the speeds)")  # fmt: skip
    if motion_threshold >= 0.5 * stroke:
        raise InputError(f"input `motion_threshold` = {motion_threshold} rad is invalid: allowed < {0.5 * stroke} rad")

    sigma = (float(force_noise_std), float(speed_noise_std), float(torque_noise_std))
    rngs = [np.random.default_rng(child) for child in np.random.SeedSequence(seed).spawn(4)]
    controller = Ntoc(base, friction_eps=friction_eps_for(sigma[1]))
    units = len(s.stiffness_levels) + s.air_gap_trials + len(s.clamped_levels) + len(s.velocity_speeds)
    tick = _Tick(units, progress)
    notes: list[str] = []
    try:
        tick.stage("stiffness")
        rig = Rig(truth, -GAP_MARGIN, rngs[0], sigma)
        stiffness, k1, k2, more = stiffness_test(controller, s, rig, tick)
        notes += more
        t_stiffness = rig.simulated

        tick.stage("break-away in the air gap")
        rig = Rig(truth, -0.5 * air_gap, rngs[1], sigma)
        air, ts0, ts0_std = air_gap_test(truth, s, rig, air_gap, motion_threshold, tick)
        t_air = rig.simulated

        tick.stage("break-away with clamping")
        rig = Rig(truth, -GAP_MARGIN, rngs[2], sigma)
        clamped, mu_s, checks = clamped_test(truth, base, controller, s, rig, ts0, motion_threshold, tick)
        t_clamped = rig.simulated

        tick.stage("constant velocity")
        velocity, (tc, tv, omega_s), t_velocity = constant_velocity_test(truth, base, s, ts0, air_gap, rngs[3], sigma, tick)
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
    speeds = len(s.velocity_speeds)
    durations = (
        experiment_time("stiffness", len(s.stiffness_levels), t_stiffness, 0.0),
        experiment_time("breakaway_air_gap", s.air_gap_trials, t_air, s.air_gap_trials * s.air_gap_reset),
        experiment_time("breakaway_clamped", trials_clamped, t_clamped, trials_clamped * s.clamped_reset),
        experiment_time("constant_velocity", speeds, t_velocity, speeds * s.velocity_setup),
    )
    for note in notes:
        warnings.warn(note, RuntimeWarning, stacklevel=2)
    return ClassicResult(
        estimate=estimate,
        p_bar=estimate / nominal_vector,
        # a unit under test with another stiffness curve has no true k1, k2
        truth=np.array([np.nan if n in ("k1", "k2") and truth.stiffness is not None else getattr(truth, n) for n in IDENTIFIED]),
        nominal=nominal_vector,
        params=params,
        stiffness=stiffness,
        breakaway_air_gap=air,
        breakaway_clamped=clamped,
        constant_velocity=velocity,
        durations=durations,
        checks=checks,
        seed=seed,
        wall_time=time.perf_counter() - started,
        warnings=notes,
    )
