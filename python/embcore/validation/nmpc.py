"""Independent Python reference for Problem 5.3 (5.42), for validating the Rust NMPC only.

Written from the equations, sharing no code with ``rust/control/mpc``: its own model step, its own
root finder for the implicit friction, its own forward sensitivities, and a general solver
(scipy's SLSQP, or L-BFGS-B, on the torque levels with bounds, multi-started from a grid).

scipy's optimisers call BLAS; with a multi-threaded OpenBLAS on a busy machine each call on
this 1–3-variable problem can cost milliseconds of thread spinning, so run with
``OPENBLAS_NUM_THREADS=1`` (the benchmarks and the test suite's ``conftest.py`` set it).

Problem (the same as :mod:`embcore.control.mpc` documents): levels u_i = Tm(k+i), i = 1..Hu,
|u_i| ≤ Tm_max, u_i = u_Hu for Hu < i ≤ Hp, u_0 = Tm(k−1). Model, for i = 1..Hp, with
F(θ) = k1·θ³ + k2·θ² (θ > 0, else 0), Ts = Ts0 + mu_s·F, L = TC + (Ts − TC)/(1 + (ω/ωs)²):

    θ_i = θ_{i−1} + ts·ω_{i−1}
    ω_i = ω_{i−1} + ts/J·(u_i − N·F(θ_{i−1}) − Tv·ω_i − L(θ_{i−1}, ω_{i−1})·tanh(eps·ω_i))

Cost: Σ_{i<Hp} W_Q·e_i² + W_P·e_Hp² + Σ_{i≤Hu} W_R·(u_i − u_{i−1})²
+ ρ·Σ_i [(max(0, F_i − F_lim)/s)² + (max(0, |ω_i| − ω_lim))²], e_i = (F(θ_i) − F_r)/s.

Pure Python floats (``math``) for the model: for 10 steps of a 2-state model this is several
times faster than numpy on tiny arrays.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from itertools import product
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize  # type: ignore[import-untyped]

from embcore.control import MpcSettings
from embcore.params import Params
from embcore.validation.plant import ReferenceCurve

__all__ = ["ReferenceSolution", "reference_cost", "reference_solve"]

FloatArray = NDArray[np.float64]


def _speed_root(p: float, q: float, eps: float, b: float) -> float:
    """The w with p·w + q·tanh(eps·w) = b (p > 0, q ≥ 0): safeguarded Newton in a bracket.

    |tanh| ≤ 1 brackets the root in [(b − q)/p, (b + q)/p]; the left side is increasing, so
    Newton iterates that leave the bracket are replaced by bisection.
    """
    lo, hi = (b - q) / p, (b + q) / p
    if q == 0.0 or eps == 0.0:
        return b / p
    w = b / (p + q * eps)  # the linearisation at w = 0
    w = min(max(w, lo), hi)
    for _ in range(200):
        t = math.tanh(eps * w)
        g = p * w + q * t - b
        if g > 0.0:
            hi = w
        elif g < 0.0:
            lo = w
        else:
            return w
        dg = p + q * eps * (1.0 - t * t)
        nxt = w - g / dg
        if not (lo < nxt < hi):
            nxt = 0.5 * (lo + hi)
        if abs(nxt - w) <= 1e-15 * max(abs(w), abs(b) / dg, 1e-300) or hi - lo <= 1e-15 * max(abs(w), 1e-300):
            return nxt
        w = nxt
    return w


def reference_cost(
    params: Params,
    settings: MpcSettings,
    reference: float,
    motor_angle: float,
    motor_speed: float,
    previous_torque: float,
    torque: FloatArray | list[float],
) -> tuple[float, FloatArray]:
    """Cost (5.42) with the state penalty and its gradient in the levels ``torque`` (length Hu).

    The gradient comes from forward sensitivities of the model; for the implicit speed update
    the implicit-function theorem gives (p + q·eps·sech²)·dω_i = db − tanh·dq.
    """
    P, S = params, settings
    hu, hp = S.hu, S.hp
    u = [float(x) for x in torque]
    ts, J = S.ts, P.J
    p = 1.0 + ts * P.Tv / J
    eps = S.friction_eps
    scale = S.force_scale
    rho = S.constraint_weight

    cost = 0.0
    grad = [0.0] * hu
    prev = previous_torque
    for i in range(hu):
        d = u[i] - prev
        cost += S.w_r * d * d
        grad[i] += 2.0 * S.w_r * d
        if i > 0:
            grad[i - 1] -= 2.0 * S.w_r * d
        prev = u[i]

    curve = ReferenceCurve(P)

    def force(theta: float) -> tuple[float, float]:
        return curve.force(theta), curve.slope(theta)

    th, om = float(motor_angle), float(motor_speed)
    d_th = [0.0] * hu
    d_om = [0.0] * hu
    for i in range(1, hp + 1):
        j = min(i, hu) - 1
        F, dF = force(th)
        r = om / P.omega_s
        den = 1.0 + r * r
        Ts = P.Ts0 + P.mu_s * F
        L = P.TC + (Ts - P.TC) / den
        dL_dth = P.mu_s * dF / den
        dL_dom = -(Ts - P.TC) * 2.0 * r / P.omega_s / (den * den)
        q = ts * L / J
        b = om + ts / J * (u[j] - P.N * F)
        w = _speed_root(p, q, eps, b)
        t = math.tanh(eps * w)
        slope = p + q * eps * (1.0 - t * t)
        th_new = th + ts * om
        new_d_th = [d_th[k] + ts * d_om[k] for k in range(hu)]
        new_d_om = []
        for k in range(hu):
            db = d_om[k] + ts / J * ((1.0 if k == j else 0.0) - P.N * dF * d_th[k])
            dq = ts / J * (dL_dth * d_th[k] + dL_dom * d_om[k])
            new_d_om.append((db - t * dq) / slope)
        th, om, d_th, d_om = th_new, w, new_d_th, new_d_om

        F, dF = force(th)
        e = (F - reference) / scale
        weight = S.w_p if i == hp else S.w_q
        cost += weight * e * e
        for k in range(hu):
            grad[k] += 2.0 * weight * e * dF * d_th[k] / scale
        if F > S.force_limit:
            x = (F - S.force_limit) / scale
            cost += rho * x * x
            for k in range(hu):
                grad[k] += 2.0 * rho * x * dF * d_th[k] / scale
        if abs(om) > S.speed_limit:
            x = abs(om) - S.speed_limit
            cost += rho * x * x
            sign = 1.0 if om > 0.0 else -1.0
            for k in range(hu):
                grad[k] += 2.0 * rho * x * sign * d_om[k]
    return cost, np.asarray(grad, dtype=np.float64)


@dataclass(frozen=True)
class ReferenceSolution:
    """The reference's answer for one state.

    Attributes
    ----------
    torque : ndarray
        Best levels u_1..u_Hu found [N·m].
    cost : float
        Their cost.
    first_move : float
        u_1 − Tm(k−1) [N·m].
    unique : bool
        Every start that ended within 1e-6 (relative) of the best cost ended within 1e-4 N·m
        of the best levels: no second local optimum, or one worse by more than 1e-6 relative.
    second_cost : float
        Best cost among the starts that ended more than 1e-4 N·m from the best levels (inf if
        none).
    starts : int
        Local solves run.
    solve_time : float
        Wall time [s].
    """

    torque: FloatArray
    cost: float
    first_move: float
    unique: bool
    second_cost: float
    starts: int
    solve_time: float


def reference_solve(
    params: Params,
    settings: MpcSettings,
    reference: float,
    *,
    motor_angle: float,
    motor_speed: float,
    previous_torque: float,
    grid_levels: int | None = None,
    starts: int = 4,
    method: Literal["SLSQP", "L-BFGS-B"] = "SLSQP",
) -> ReferenceSolution:
    """Solve Problem 5.3 with a general scipy solver, multi-started.

    A grid of ``grid_levels`` levels per dimension (default 7 for Hu ≤ 2, 5 for Hu = 3) over
    the torque box is evaluated; ``method`` (analytic gradient, bounds, tight tolerances) runs
    from the ``starts`` best grid points, from the hold point u_i = Tm(k−1) and from the
    break-away points (u_Hu, or every level, at N·F ± (Ts + 0.02 N·m)).
    """
    start_time = time.perf_counter()
    P, S = params, settings
    hu = S.hu
    tm = params.Tm_max
    levels = grid_levels if grid_levels is not None else (7 if hu <= 2 else 5)
    args = (params, S, reference, motor_angle, motor_speed, previous_torque)

    def fun(x: FloatArray) -> tuple[float, FloatArray]:
        return reference_cost(*args, x)

    grid = np.linspace(-tm, tm, levels)
    seeds = [np.asarray(point, dtype=np.float64) for point in product(grid, repeat=hu)]
    seed_costs = [fun(x)[0] for x in seeds]
    order = np.argsort(seed_costs, kind="stable")
    hold = np.full(hu, min(max(previous_torque, -tm), tm))
    # Near rest the motor sticks while |u − N·F| < Ts; a small correction's basin starts just
    # past that band, often between grid levels: start there too (last level, or all levels).
    F = ReferenceCurve(P).force(motor_angle)
    band = P.Ts0 + P.mu_s * F + 0.02
    breakaway = []
    for edge in (P.N * F + band, P.N * F - band):
        edge = min(max(edge, -tm), tm)
        breakaway.append(np.full(hu, edge))
        if hu > 1:
            breakaway.append(np.concatenate([hold[:-1], [edge]]))
    chosen = [hold] + [seeds[i] for i in order[:starts]] + breakaway
    # SLSQP's tolerances are absolute: solve for the cost in units of the best seed's (costs
    # here span 1e-3..1e9), which also keeps it from stopping at a start on the bounds.
    unit = max(float(seed_costs[order[0]]), 1e-6)

    def scaled(x: FloatArray) -> tuple[float, FloatArray]:
        c, g = fun(x)
        return c / unit, g / unit

    results: list[tuple[float, FloatArray]] = []
    for x0 in chosen:
        options: dict[str, float | int] = (
            {"ftol": 1e-15, "maxiter": 300}
            if method == "SLSQP"
            else {"ftol": 1e-15, "gtol": 1e-11, "maxiter": 500, "maxls": 60}
        )
        with warnings.catch_warnings():
            # SciPy < 1.16's SLSQP can step past a bound by round-off; SciPy clips the point and
            # says so. The result is clipped below in any case.
            warnings.filterwarnings("ignore", "Values in x were outside bounds", RuntimeWarning)
            out = minimize(scaled, x0, jac=True, method=method, bounds=[(-tm, tm)] * hu, options=options)
        x = np.clip(np.asarray(out.x, dtype=np.float64), -tm, tm)
        results.append((fun(x)[0], x))
    results.sort(key=lambda r: r[0])
    best_cost, best_x = results[0]
    tolerance = 1e-6 * max(abs(best_cost), 1e-300)
    others = [c for c, x in results[1:] if np.max(np.abs(x - best_x)) > 1e-4]
    second = min(others) if others else float("inf")
    return ReferenceSolution(
        torque=best_x,
        cost=float(best_cost),
        first_move=float(best_x[0] - previous_torque),
        unique=bool(second - best_cost > tolerance),
        second_cost=float(second),
        starts=len(chosen),
        solve_time=time.perf_counter() - start_time,
    )
