"""Time-optimal clamp-force control by Pontryagin's minimum principle (Sec. 5.1).

Away from the velocity limit the optimal motor torque is bang–bang, ``Tm = −Tm_max·sgn(p2)``
(5.11); on the limit a singular arc holds the speed with ``Tm_cv = N·Fcl + T̄f`` (5.15). A
target reachable with one switch is therefore met by

    σ·Tm_max  →  [singular arc at ω = σ·ω_max]  →  −σ·Tm_max,      σ = ±1,

where the singular arc appears only if the first arc reaches the limit. The shooting unknowns
are the time ``lead`` at which the last arc starts (the switch, or the end of the singular arc)
and the length ``last`` of the last arc; ``scipy.optimize.least_squares`` finds them from
``x(tf) = x_r(tf)`` for both signs σ, and the faster admissible solution is kept. The Rust core
integrates the control-oriented model (5.1)–(5.2) and the costates (5.9) arc by arc.

The costates are then recovered and the necessary conditions checked. Along a fixed state
trajectory (5.9) is linear in ``p``, so two integrations from unit initial costates give
``p(t) = Φ(t)·p(0)``; ``p(0)`` follows from ``p2 = 0`` at the first switch and the
transversality condition of the free final time with a moving target,
``H(tf) = p(tf)·ẋ_r(tf)`` (``H = 0`` for a set-point). What is left to hold, and is reported in
:class:`PontryaginCheck`: ``H`` constant, the minimum condition ``Tm·p2 ≤ 0`` on the bang arcs
and a non-negative velocity-constraint multiplier ``µ = −sgn(ω)·p1`` on the singular arc.

The thesis scales its costates differently (its Fig. 5.1 shows ``p1 ≈ −1.41``); the control
depends only on the sign of ``p2``, so any positive multiple is an equally valid costate. Here
the cost multiplier is 1, so ``H = 1 + p·f`` is in units of the cost (dimensionless).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore._arrays import as_vector
from embcore.errors import InputError, OutOfRangeError
from embcore.model import clamp_force, smooth_friction
from embcore.params import Params

if TYPE_CHECKING:
    import polars as pl

__all__ = [
    "ArcMode",
    "PontryaginCheck",
    "AngleRamp",
    "ReferenceFunction",
    "Target",
    "TimeOptimalResult",
    "time_optimal",
]

ArcMode = Literal["max_torque", "min_torque", "singular"]
ReferenceFunction = Callable[[float], tuple[float, float]]
Target = Sequence[float] | ReferenceFunction

FloatArray = NDArray[np.float64]

# Central-difference half step for the rate of a reference function [s].
_RATE_STEP = 1e-6


@dataclass(frozen=True)
class AngleRamp:
    """Affine tracking reference ``θ_r(t) = motor_angle + motor_speed·t``, ``ω_r = motor_speed``.

    Fig. 5.2 uses ``AngleRamp(1.92, 185.0)``. Instances are reference functions.

    Attributes
    ----------
    motor_angle : float
        θ_r at t = 0 [rad].
    motor_speed : float
        Constant ω_r [rad/s].
    """

    motor_angle: float
    motor_speed: float

    def __call__(self, time: float) -> tuple[float, float]:
        """``(θ_r, ω_r)`` at ``time`` [s]."""
        return self.motor_angle + self.motor_speed * time, self.motor_speed


@dataclass(frozen=True)
class PontryaginCheck:
    """Residuals of the necessary conditions not imposed when recovering the costates.

    All in units of the Hamiltonian ``H = 1 + p1·ω + p2·ω'`` (dimensionless).

    Attributes
    ----------
    hamiltonian_drift : float
        ``max |H(t) − H(tf)|``: zero on an extremal of the autonomous problem.
    minimum_condition : float
        ``max(0, Tm·p2/J)`` over the bang arcs: positive where ``Tm ≠ −Tm_max·sgn(p2)`` (5.11).
    multiplier : float or None
        Smallest velocity-constraint multiplier ``µ = −sgn(ω)·p1`` on the singular arcs
        (must be ≥ 0, Proposition 5.2); None without a singular arc.
    """

    hamiltonian_drift: float
    minimum_condition: float
    multiplier: float | None

    def satisfied(self, tolerance: float = 1e-6) -> bool:
        """Whether every residual is within ``tolerance``."""
        multiplier_ok = self.multiplier is None or self.multiplier >= -tolerance
        return self.hamiltonian_drift <= tolerance and self.minimum_condition <= tolerance and multiplier_ok


@dataclass(frozen=True)
class TimeOptimalResult:
    """A time-optimal trajectory of the control-oriented model.

    Arrays are sampled every ``output_step`` on each arc plus at both ends of every arc, so a
    switch time appears twice (once with each torque).

    Attributes
    ----------
    switch_times : list of float
        Instants where the control law changes [s] (bang–bang switches, singular-arc entry
        and exit).
    arc_times : list of (float, float, str)
        ``(start, end, mode)`` of each arc [s]; mode ``"max_torque"``, ``"min_torque"`` or
        ``"singular"``.
    final_time : float
        ``tf`` where the state meets the target [s].
    time, motor_angle, motor_speed, motor_torque, clamp_force : ndarray
        t [s], θ [rad], ω [rad/s], Tm [N·m], Fcl(θ) [N].
    costates : ndarray, shape (n, 2)
        ``(p1, p2)`` of (5.9) [s/rad, s²/rad], normalised by a unit cost multiplier.
    hamiltonian : ndarray
        ``H`` (5.6) along the trajectory.
    reference_angle, reference_speed : ndarray
        The target ``(θ_r, ω_r)`` at the sample times [rad, rad/s].
    terminal_error : (float, float)
        ``x(tf) − x_r(tf)`` [rad, rad/s].
    pontryagin : PontryaginCheck
    """

    switch_times: list[float]
    arc_times: list[tuple[float, float, ArcMode]]
    final_time: float
    time: FloatArray
    motor_angle: FloatArray
    motor_speed: FloatArray
    motor_torque: FloatArray
    clamp_force: FloatArray
    costates: FloatArray
    hamiltonian: FloatArray
    reference_angle: FloatArray
    reference_speed: FloatArray
    terminal_error: tuple[float, float]
    pontryagin: PontryaginCheck

    def to_polars(self) -> pl.DataFrame:
        """The trajectory, one column per signal; ``costate_angle``/``costate_speed`` are p1/p2."""
        import polars as pl

        return pl.DataFrame(
            {
                "time": self.time,
                "motor_angle": self.motor_angle,
                "motor_speed": self.motor_speed,
                "motor_torque": self.motor_torque,
                "clamp_force": self.clamp_force,
                "costate_angle": self.costates[:, 0],
                "costate_speed": self.costates[:, 1],
                "hamiltonian": self.hamiltonian,
                "reference_angle": self.reference_angle,
                "reference_speed": self.reference_speed,
            }
        )


@dataclass(frozen=True)
class _Reference:
    """The target as ``x_r(t)`` and its rate ``ẋ_r(t)``."""

    state: Callable[[float], tuple[float, float]]
    rate: Callable[[float], tuple[float, float]]


def _as_reference(target: Target) -> _Reference:
    if isinstance(target, AngleRamp):
        ramp = AngleRamp(*_finite_pair("target", (target.motor_angle, target.motor_speed)))
        return _Reference(ramp, lambda _: (ramp.motor_speed, 0.0))
    if callable(target):
        function = target

        def state(time: float) -> tuple[float, float]:
            return _finite_pair(f"target({time:.6g})", function(time))

        def rate(time: float) -> tuple[float, float]:
            ahead, behind = state(time + _RATE_STEP), state(time - _RATE_STEP)
            return ((ahead[0] - behind[0]) / (2 * _RATE_STEP), (ahead[1] - behind[1]) / (2 * _RATE_STEP))

        return _Reference(state, rate)
    fixed = _finite_pair("target", target)
    return _Reference(lambda _: fixed, lambda _: (0.0, 0.0))


def _finite_pair(name: str, value: ArrayLike) -> tuple[float, float]:
    try:
        array = as_vector(name, value)
    except InputError:
        raise InputError(
            f"input `{name}` is invalid: {value!r}; allowed a (motor_angle, motor_speed) pair, "
            "a AngleRamp or a function of time returning such a pair"
        ) from None
    if array.shape != (2,) or not np.all(np.isfinite(array)):
        raise InputError(f"input `{name}` is invalid: {value!r}; must be two finite numbers (θ [rad], ω [rad/s])")
    return float(array[0]), float(array[1])


def _positive(name: str, value: float, *, allow_inf: bool = False) -> float:
    value = float(value)
    if not (value > 0.0 and (allow_inf or math.isfinite(value))):
        allowed = "> 0 (inf for none)" if allow_inf else "finite and > 0"
        raise InputError(f"input `{name}` is invalid: {value}; must be {allowed}")
    return value


@dataclass(frozen=True)
class _Flight:
    """One flight through σ·Tm_max → [singular] → −σ·Tm_max; zero-length arcs are left out."""

    arcs: list[tuple[float, float, ArcMode]]
    ends: list[list[float]]  # [θ, ω, p1, p2] at each arc's end
    samples: list[dict[str, FloatArray]]

    def final_time(self) -> float:
        return self.arcs[-1][1] if self.arcs else 0.0


@dataclass(frozen=True)
class _Problem:
    params: Params
    x0: tuple[float, float]
    reference: _Reference
    eps: float
    speed_limit: float
    step: float

    def fly(self, sign: float, lead: float, last: float, costate: tuple[float, float], record_every: int = 0) -> _Flight:
        """Integrate the arcs for shooting unknowns (lead, last) from costate ``p(0)``."""
        flight = _Flight([], [], [])
        z = [self.x0[0], self.x0[1], costate[0], costate[1]]
        first: ArcMode = "max_torque" if sign > 0 else "min_torque"
        t, z, at_limit = self._arc(flight, first, z, lead, 0.0, record_every, stop_at_speed_limit=True)
        if at_limit and lead > t:
            t, z, _ = self._arc(flight, "singular", z, lead - t, t, record_every)
        final: ArcMode = "min_torque" if sign > 0 else "max_torque"
        self._arc(flight, final, z, last, t, record_every)
        return flight

    def _arc(
        self,
        flight: _Flight,
        mode: ArcMode,
        z: list[float],
        duration: float,
        start_time: float,
        record_every: int,
        *,
        stop_at_speed_limit: bool = False,
    ) -> tuple[float, list[float], bool]:
        end, z, at_limit, columns = _core.time_optimal_arc(
            self.params,
            mode,
            z,
            duration,
            eps=self.eps,
            step=self.step,
            speed_limit=self.speed_limit,
            start_time=start_time,
            stop_at_speed_limit=stop_at_speed_limit,
            record_every=record_every,
        )
        if end > start_time:
            flight.arcs.append((start_time, end, mode))
            flight.ends.append(z)
            if columns is not None:
                flight.samples.append(columns)
        return end, z, at_limit

    def miss(self, flight: _Flight) -> tuple[float, float]:
        """``x(tf) − x_r(tf)`` at the end of a flight."""
        end = flight.ends[-1] if flight.ends else [self.x0[0], self.x0[1]]
        target = self.reference.state(flight.final_time())
        return end[0] - target[0], end[1] - target[1]


def _double_integrator_guess(problem: _Problem, sign: float, linearised_at: float) -> tuple[float, float] | None:
    """(lead, last) for a double integrator with acceleration ±Tm_max/J and the target
    linearised at ``linearised_at`` as ``θ_r ≈ θ_0 + v·t``, ``ω_r ≈ ω_f``; None if this sign
    cannot reach it."""
    p = problem.params
    a = sign * p.Tm_max / p.J
    theta0, w0 = problem.x0
    theta_r, w_f = problem.reference.state(linearised_at)
    v = problem.reference.rate(linearised_at)[0]
    theta_r0 = theta_r - v * linearised_at
    # Peak speed w1 from θ(tf) = θ_r(tf), tf = (2·w1 − w0 − w_f)/a.
    discriminant = v * v - v * (w0 + w_f) + 0.5 * (w0 * w0 + w_f * w_f) + a * (theta_r0 - theta0)
    if discriminant < 0.0:
        return None
    w1 = v + sign * math.sqrt(discriminant)
    coast = 0.0
    if abs(w1) > problem.speed_limit:
        w1 = sign * problem.speed_limit
        ramps = (2.0 * w1 - w0 - w_f) / a
        travel = (2.0 * w1 * w1 - w0 * w0 - w_f * w_f) / (2.0 * a)
        coast = (theta_r0 + v * ramps - theta0 - travel) / (w1 - v)
    rise, fall = (w1 - w0) / a, (w1 - w_f) / a
    if min(rise, fall, coast) < 0.0:
        return None
    return rise + coast, fall


def _solve_sign(problem: _Problem, sign: float, tolerance: float) -> tuple[float, float] | str:
    """Shoot (lead, last) for one sign; the solution, or why there is none."""
    from scipy.optimize import least_squares  # type: ignore[import-untyped]

    guess = _double_integrator_guess(problem, sign, 0.0)
    if guess is not None:  # re-linearise a moving target where the guess meets it
        guess = _double_integrator_guess(problem, sign, sum(guess)) or guess
    if guess is None:
        return "no double-integrator estimate reaches the target"
    p = problem.params
    accel = p.Tm_max / p.J
    horizon = max(sum(guess), problem.step)
    scale: FloatArray = np.array([accel * horizon * horizon, accel * horizon], dtype=np.float64)

    def residual(unknowns: FloatArray) -> FloatArray:
        flight = problem.fly(sign, float(unknowns[0]), float(unknowns[1]), (0.0, 0.0))
        miss: FloatArray = np.asarray(problem.miss(flight), dtype=np.float64) / scale
        return miss

    fit = least_squares(
        residual, np.asarray(guess), bounds=(0.0, np.inf), x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15
    )
    worst = float(np.max(np.abs(fit.fun)))
    if not worst <= tolerance:
        miss = fit.fun * scale
        return f"shooting stopped at a terminal error of ({miss[0]:.3g} rad, {miss[1]:.3g} rad/s)"
    return float(fit.x[0]), float(fit.x[1])


def _column(flight: _Flight, name: str) -> FloatArray:
    return np.concatenate([samples[name] for samples in flight.samples])


def _assemble(problem: _Problem, sign: float, lead: float, last: float, output_step: float) -> TimeOptimalResult:
    """Integrate the solved arcs with unit costates, recover p(0) and check the conditions."""
    p = problem.params
    record_every = max(1, round(output_step / problem.step))
    basis = [problem.fly(sign, lead, last, unit, record_every) for unit in ((1.0, 0.0), (0.0, 1.0))]
    arcs = basis[0].arcs
    time, theta, omega, torque = (_column(basis[0], n) for n in ("time", "motor_angle", "motor_speed", "motor_torque"))
    singular = np.concatenate(
        [np.full(len(samples["time"]), mode == "singular") for samples, (_, _, mode) in zip(basis[0].samples, arcs)]
    )
    # ω' (5.2); exactly zero on a singular arc, where Tm_cv balances load and friction.
    load_and_friction = p.N * clamp_force(p, theta) + smooth_friction(p, theta, omega, eps=problem.eps)
    accel = np.where(singular, 0.0, (torque - load_and_friction) / p.J)
    # Φ(t)[i, j] = p_i(t) of the flight started from the unit costate e_j: p(t) = Φ(t)·p(0).
    phi = np.stack([np.stack([_column(b, "costate_angle"), _column(b, "costate_speed")], axis=1) for b in basis], axis=2)
    tf = arcs[-1][1]
    # Transversality (free tf, moving target): H(tf) = p(tf)·ẋ_r(tf), i.e. 1 + p(tf)·c = 0.
    c = np.array([omega[-1], accel[-1]]) - np.asarray(problem.reference.rate(tf))
    if len(arcs) > 1:  # and p2 = 0 at the first switch
        switch_p2 = [b.ends[0][3] for b in basis]  # row of Φ(t_switch) for p2
        conditions = np.array([switch_p2, c @ phi[-1]])
        costate0 = np.linalg.solve(conditions, np.array([0.0, -1.0]))
    else:  # no switch: the smallest p(tf) meeting the transversality condition
        costate0 = np.linalg.solve(phi[-1], -c / float(c @ c))
    costates = phi @ costate0
    hamiltonian = 1.0 + costates[:, 0] * omega + costates[:, 1] * accel
    bang_products = torque[~singular] * costates[~singular, 1] / p.J
    multipliers = -np.sign(omega[singular]) * costates[singular, 0]
    check = PontryaginCheck(
        hamiltonian_drift=float(np.max(np.abs(hamiltonian - hamiltonian[-1]))),
        minimum_condition=max(0.0, float(np.max(bang_products, initial=0.0))),
        multiplier=float(np.min(multipliers)) if multipliers.size else None,
    )
    reference = np.array([problem.reference.state(float(t)) for t in time])
    return TimeOptimalResult(
        switch_times=[start for start, _, _ in arcs[1:]],
        arc_times=arcs,
        final_time=tf,
        time=time,
        motor_angle=theta,
        motor_speed=omega,
        motor_torque=torque,
        clamp_force=np.asarray(clamp_force(p, theta)),
        costates=costates,
        hamiltonian=hamiltonian,
        reference_angle=reference[:, 0],
        reference_speed=reference[:, 1],
        terminal_error=problem.miss(basis[0]),
        pontryagin=check,
    )


def _inadmissible(problem: _Problem, result: TimeOptimalResult) -> str | None:
    """Why a trajectory leaves X × U (5.3)–(5.4), or None."""
    p = problem.params
    if np.max(np.abs(result.motor_speed)) > problem.speed_limit * (1.0 + 1e-9):
        return f"|ω| reaches {np.max(np.abs(result.motor_speed)):.6g} rad/s > {problem.speed_limit} rad/s"
    if np.max(np.abs(result.motor_torque)) > p.Tm_max * (1.0 + 1e-12):
        return f"the holding torque Tm_cv reaches {np.max(np.abs(result.motor_torque)):.6g} N·m > Tm_max"
    if np.max(result.clamp_force) > p.Fcl_max * (1.0 + 1e-9):
        return f"the clamp force reaches {np.max(result.clamp_force):.6g} N > Fcl_max = {p.Fcl_max} N"
    return None


def time_optimal(
    params: Params,
    x0: ArrayLike,
    target: Target,
    *,
    eps: float | None = None,
    velocity_limit: float | None = None,
    step: float = 1e-5,
    output_step: float = 1e-5,
    tolerance: float = 1e-10,
) -> TimeOptimalResult:
    """Time-optimal motor-torque trajectory from ``x0`` to a set-point or a moving reference.

    Solves Problem 5.1 for the control-oriented model by shooting on the arc structure
    bang → [singular arc on the velocity limit] → bang, then recovers the costates (5.9) and
    checks Pontryagin's conditions (see the module docstring).

    Parameters
    ----------
    params : Params
        Model parameters (Ch. 5 uses ``Params.optimised()``, Table 4.3).
    x0 : array_like, shape (2,)
        Initial ``(θ [rad], ω [rad/s])``.
    target : (float, float), AngleRamp or callable
        A set-point ``(θ_r [rad], ω_r [rad/s])``; a :class:`AngleRamp`; or a function of time
        ``t [s] -> (θ_r, ω_r)`` (its rate is taken by central differences).
    eps : float, optional
        Slope of tanh in the smooth friction (3.12) [s/rad]; default ``params.eps``.
    velocity_limit : float, optional
        Speed limit ω_max of (5.3) [rad/s]; default ``params.omega_max``; ``math.inf`` for none.
    step : float
        RK4 step [s]. Steps that can reach the tanh band near ω = 0, where the friction is
        stiff (docs/modelling/readings.md#slope-of-the-smooth-friction), are split by the core; elsewhere the dynamics are slow, and 1 µs and
        100 µs give switch times within 1e-12 s of each other for Fig. 5.1–5.2.
    output_step : float
        Spacing of the returned samples [s] (rounded to a multiple of ``step``).
    tolerance : float
        Largest accepted terminal error, scaled by ``a·T²`` (angle) and ``a·T`` (speed) with
        ``a = Tm_max/J`` and ``T`` the estimated final time.

    Returns
    -------
    TimeOptimalResult

    Raises
    ------
    InputError
        Non-finite or mis-shaped ``x0``/``target``, ``x0`` already on the target, or a bad
        numerical option.
    OutOfRangeError
        ``x0`` or the target outside the admissible states (force above Fcl_max, speed above
        the limit, a ramp at or above the limit), or no admissible trajectory of this structure
        reaches the target (shooting fails for both signs).

    Examples
    --------
    Fig. 5.1, from (0, 10) to the set-point (5.12 rad, 0):

    >>> from embcore import Params
    >>> result = time_optimal(Params.optimised(), (0.0, 10.0), (5.12, 0.0))
    >>> [round(t, 4) for t in result.switch_times], round(result.final_time, 4)
    ([0.0232], 0.0436)
    """
    eps = _positive("eps", params.eps if eps is None else eps)
    speed_limit = _positive("velocity_limit", params.omega_max if velocity_limit is None else velocity_limit, allow_inf=True)
    step = _positive("step", step)
    output_step = _positive("output_step", output_step)
    tolerance = _positive("tolerance", tolerance)
    start = _finite_pair("x0", x0)
    reference = _as_reference(target)
    angle_limit = float(params.motor_angle(params.Fcl_max))
    if abs(start[1]) > speed_limit:
        raise OutOfRangeError(f"input `x0` speed = {start[1]} rad/s is above the velocity limit {speed_limit} rad/s")
    if start[0] > angle_limit:
        raise OutOfRangeError(f"input `x0` angle = {start[0]} rad gives a clamp force above Fcl_max = {params.Fcl_max} N")
    if isinstance(target, AngleRamp) and abs(target.motor_speed) >= speed_limit:
        raise OutOfRangeError(
            f"input `target` ramp speed = {target.motor_speed} rad/s: a reference at or above the velocity "
            f"limit {speed_limit} rad/s cannot be caught"
        )
    if not callable(target):
        angle, speed = reference.state(0.0)
        if abs(speed) > speed_limit or angle > angle_limit:
            raise OutOfRangeError(
                f"input `target` = ({angle}, {speed}) is outside the admissible states: "
                f"θ ≤ {angle_limit:.6g} rad (Fcl_max), |ω| ≤ {speed_limit} rad/s"
            )
    if reference.state(0.0) == start:
        raise InputError(f"input `x0` = {start} already meets the target at t = 0: nothing to optimise")
    problem = _Problem(params, start, reference, eps, speed_limit, step)
    results: list[TimeOptimalResult] = []
    failures: list[str] = []
    for sign in (1.0, -1.0):
        solved = _solve_sign(problem, sign, tolerance)
        if isinstance(solved, str):
            failures.append(f"first torque {sign * params.Tm_max:+g} N·m: {solved}")
            continue
        result = _assemble(problem, sign, *solved, output_step)
        reason = _inadmissible(problem, result)
        if reason is None:
            results.append(result)
        else:
            failures.append(f"first torque {sign * params.Tm_max:+g} N·m: {reason}")
    if not results:
        raise OutOfRangeError(
            "no admissible time-optimal trajectory (bang → [singular] → bang) reaches the target: "
            + "; ".join(failures)
        )
    return min(results, key=lambda r: r.final_time)
