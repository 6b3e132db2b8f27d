"""Step 3c of Procedure 3.1: the constant-velocity tests in the air gap and the fit of the
friction curve (3.9) to their steady-state points (:func:`fit_friction_curve`)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares  # type: ignore[import-untyped]

from embcore._arrays import as_vector
from embcore.errors import EmbcoreError, InputError
from embcore.params import Params

from .result import ConstantVelocityData
from .rig import GAP_MARGIN, Rig, SpeedLoop
from .schedule import SAMPLE_RATE, ClassicSchedule, check_number

__all__ = ["constant_velocity_test", "fit_friction_curve", "required_stroke"]

FloatArray = NDArray[np.float64]

_VELOCITY_BANDWIDTH = (25.0, 12.5, 150.0)  # speed-loop ω_n = min(max, a + b·v) [rad/s]
_MIN_WINDOW = 10  # shortest steady window used [samples]


def required_stroke(s: ClassicSchedule) -> float:
    """Air-gap travel the fastest run of ``s`` needs [rad]: accelerating, braking, settling and
    one shortest steady window (with its two end samples)."""
    fastest = max(s.velocity_speeds)
    return fastest**2 / s.velocity_acceleration + fastest * (s.velocity_settle + (_MIN_WINDOW + 2) / SAMPLE_RATE)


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
    check_number("static_friction", static_friction, "finite and ≥ 0 [N·m]", lambda v: v >= 0.0)
    p = start if start is not None else Params.nominal()
    scale = np.array([p.TC, p.Tv, p.omega_s])

    def residual(x: FloatArray) -> FloatArray:
        return _friction_curve(w, x[0] * scale[0], float(static_friction), x[1] * scale[1], x[2] * scale[2]) - t

    fit = least_squares(residual, np.ones(3), bounds=([1e-9, 0.0, 1e-6], [np.inf, np.inf, np.inf]),
                        xtol=1e-14, ftol=1e-14, gtol=1e-14)  # fmt: skip
    tc, tv, omega_s = (float(v) for v in fit.x * scale)
    return tc, tv, omega_s


class _SteadyWindows:
    """The steady windows (cruises past their settling time) of one speed: the open window's
    encoder angles, with the sample before it, and measured torques; per direction the totals
    ``[samples, Σ samples·mean speed, Σ samples·friction, Σ samples·J·α, windows]``."""

    def __init__(self, inertia: float, dt: float) -> None:
        self.inertia = inertia
        self.dt = dt
        self.angles: list[float] = []
        self.torques: list[float] = []
        self.totals = {1: [0.0, 0.0, 0.0, 0.0, 0.0], -1: [0.0, 0.0, 0.0, 0.0, 0.0]}

    def add(self, previous_angle: float, angle: float, torque: float) -> None:
        """Extend the open window by one sample (``previous_angle``: the sample before it)."""
        if not self.angles:
            self.angles.append(previous_angle)
        self.angles.append(angle)
        self.torques.append(torque)

    def least(self, direction: int) -> float:
        """Steady samples of the direction with fewer, the open window counted in ``direction``."""
        open_samples = len(self.torques)
        return min(self.totals[1][0] + (open_samples if direction > 0 else 0),
                   self.totals[-1][0] + (open_samples if direction < 0 else 0))  # fmt: skip

    def close(self, direction: int, after: float) -> None:
        """End the open window, adding it to ``direction``'s totals if long enough (``after``: the
        encoder angle one sample after it)."""
        # A steady window of n samples at t_1…t_n (angles[0] is t_0, ``after`` is t_n+1). Its mean
        # speed is the encoder displacement over it; J·ω̇ = Kt·iq − Tf in the air gap, so the mean
        # friction is the mean torque (trapezoidal, over [t_1, t_n]) minus J·(ω(t_n) − ω(t_1))/T,
        # the end speeds by centred encoder differences.
        angles, torques, dt = self.angles, self.torques, self.dt
        n = len(torques)
        if n >= _MIN_WINDOW:
            duration = (n - 1) * dt
            mean_speed = (angles[n] - angles[1]) / duration
            mean_torque = (sum(torques) - 0.5 * (torques[0] + torques[-1])) / (n - 1)
            first = (angles[2] - angles[0]) / (2.0 * dt)
            last = (after - angles[n - 1]) / (2.0 * dt)
            correction = self.inertia * (last - first) / duration
            t = self.totals[direction]
            t[0] += n
            t[1] += n * mean_speed
            t[2] += n * (mean_torque - correction)
            t[3] += n * correction
            t[4] += 1
        angles.clear()
        torques.clear()

    def rows(self) -> list[tuple[float, ...]]:
        """Per direction: (direction, mean speed, friction torque, inertia correction, samples,
        windows)."""
        rows: list[tuple[float, ...]] = []
        for sign in (1, -1):
            count, speed_sum, friction_sum, correction_sum, windows = self.totals[sign]
            rows.append((float(sign), speed_sum / count, friction_sum / count, correction_sum / count, count, windows))
        return rows


def _cruise(truth: Params, nominal: Params, s: ClassicSchedule, speed: float, air_gap: float,
            rng: np.random.Generator, sigma: tuple[float, float, float]) -> tuple[list[tuple[float, ...]], float]:  # fmt: skip
    """Back-and-forth constant-speed runs at ``speed``: per direction (mean speed, friction
    torque, inertia correction, samples, windows), and the simulated time."""
    low, high = -air_gap + GAP_MARGIN, -GAP_MARGIN
    rig = Rig(truth, low, rng, sigma)
    dt = rig.dt
    a, b, top = _VELOCITY_BANDWIDTH
    bandwidth = min(top, a + b * speed)
    loop = SpeedLoop(nominal, bandwidth, dt)
    acceleration = s.velocity_acceleration
    braking = speed * speed / (2.0 * acceleration)
    needed = round(s.velocity_measure * SAMPLE_RATE)
    # Settling discarded at the start of each cruise: five loop time constants where the cruise
    # is long enough (low speeds, slow loop), at least ``velocity_settle``.
    cruise = (high - low - 2.0 * braking) / speed
    settle = round(max(s.velocity_settle, min(5.0 / bandwidth, 0.25 * cruise)) * SAMPLE_RATE)
    windows = _SteadyWindows(nominal.J, dt)
    direction = 1
    reference = 0.0
    previous_angle = low
    cruising = 0
    limit = 50.0 * (2.0 * s.velocity_measure + (high - low) / speed + 1.0)
    sample, advance, noise = rig.plant.sample, rig.plant.advance, rig.noise
    command, collected = loop.step, windows.least
    step_change = acceleration * dt
    steps = 0
    max_steps = round(limit * SAMPLE_RATE)
    while True:
        if steps > max_steps:
            raise EmbcoreError(f"constant-velocity test at {speed} rad/s: no steady state within {limit:.0f} s")
        n = noise()
        x = sample(0.0)
        angle = x["motor_angle"]
        measured_speed = x["motor_speed"] + n[1]
        if angle >= 0.0 or angle <= -air_gap:
            raise EmbcoreError(f"constant-velocity test at {speed} rad/s left the air gap (θ = {angle:.2f} rad)")
        # The trapezoidal reference reverses when the remaining gap equals its braking distance.
        turn = (direction > 0 and angle >= high - braking) or (direction < 0 and angle <= low + braking)
        if turn or collected(direction) >= needed:
            windows.close(direction, angle)
            if not turn:
                break
            direction = -direction
            cruising = 0
        target = direction * speed
        if reference == target:
            change = 0.0
            cruising += 1
            if cruising > settle:
                windows.add(previous_angle, angle, x["motor_torque"] + n[2])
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
        advance(command(reference, change, measured_speed), dt)
        steps += 1
    rig.samples += steps
    return windows.rows(), rig.simulated


def constant_velocity_test(truth: Params, nominal: Params, s: ClassicSchedule, ts0: float, air_gap: float,
                           rng: np.random.Generator, sigma: tuple[float, float, float],
                           tick: Callable[[], None]) -> tuple[ConstantVelocityData, tuple[float, float, float], float]:  # fmt: skip
    """Constant-velocity runs at each speed of ``s`` (Step 3c), each on a fresh rig at the low
    end of the gap, and the fit of (3.9) with ``Ts0`` fixed at ``ts0``.

    Returns
    -------
    (data, (TC, Tv, omega_s), simulated)
        The points, the fitted friction parameters and the simulated time [s].
    """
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
    return data, fit_friction_curve(data.speed, data.torque, ts0, start=nominal), simulated
