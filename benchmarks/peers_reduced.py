"""The control-oriented model's row of the peers comparison (benchmarks/peers.py runs them all):
embcore's time–error front against CasADi's on the same equations.

What it measures
----------------
The control-oriented model (3.22) with smooth friction (3.12), driven by ``seconds`` of
``profiles.clamp_release_cycle`` sampled at 1 ms (the torque held over each sample), from rest:

* **reference**: scipy ``solve_ivp(method="Radau", rtol=1e-10, atol=1e-12)`` per sample, on the
  equations written here;
* **embcore**: ``simulate_open_loop(P, torque, 1e-3, model="reduced", friction="smooth", ...)``
  with its default integrator (RK4 outside the friction's stiff layer at ω = 0, located entries,
  error-controlled SDIRK3 in it), steps of at most ``max_step`` = 1, 0.5, 0.25 ms and the
  current-loop period over ``substeps`` = 1, 2 (200, 100 µs); the fixed RK4 steps of
  ``integrator="rk4"`` (``max_step`` 1, 0.5, 0.2, 0.1 ms: CasADi RK4's scheme, part of embcore's
  front); and the fixed SDIRK3 steps of ``integrator="sdirk3"`` (1, 4, 16 per 200 µs) for
  comparison;
* **CasADi RK4**: the same equations as an SX graph, ``k`` classical RK4 steps per sample,
  ``mapaccum`` over the samples, JIT-compiled with ``-O3`` (k = 1, 2, 5, 10, 20);
* **CasADi CVODES**: ``integrator("cvodes")`` per sample in ``mapaccum`` (reltol 1e-6, 1e-8).

Each point is (wall time of one run, best of ``repeats``; RMS clamp-force error against the
reference). The time at an error is each front's cost of reaching it: the least time of its
points with at most that error; ratio = CasADi RK4 time / embcore time (> 1: embcore ahead).
Needs ``pip install casadi`` and a C compiler (CasADi's JIT).

Usage (from the repository root): ``python benchmarks/peers_reduced.py [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peers_common import DT, F64, best, clamp_force, time_at  # noqa: E402
from profiles import clamp_release_cycle  # noqa: E402

from embcore import Params, simulate_open_loop  # noqa: E402

LEVELS = (10.0, 2.0, 1.0, 0.1, 0.01)


def reference(p: Params, torque: F64) -> F64:
    """θ at every sample by Radau, on (3.22) with (3.12) written here."""

    def rhs(_: float, x: F64, u: float) -> list[float]:
        theta, omega = x
        force = p.k1 * theta**3 + p.k2 * theta**2 if theta > 0.0 else 0.0
        level = p.TC + (p.Ts0 + p.mu_s * force - p.TC) / (1.0 + (omega / p.omega_s) ** 2)
        friction = p.Tv * omega + level * np.tanh(p.eps * omega)
        return [omega, (-p.N * force - friction + min(max(u, -p.Tm_max), p.Tm_max)) / p.J]

    x, theta = np.zeros(2), [0.0]
    for u in torque:
        x = solve_ivp(rhs, (0.0, DT), x, method="Radau", rtol=1e-10, atol=1e-12, args=(float(u),)).y[:, -1]
        theta.append(x[0])
    return np.array(theta)


def casadi_model(p: Params) -> tuple[object, object, object]:
    import casadi as ca

    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    theta, omega = x[0], x[1]
    force = ca.if_else(theta > 0, p.k1 * theta**3 + p.k2 * theta**2, 0)
    level = p.TC + (p.Ts0 + p.mu_s * force - p.TC) / (1 + (omega / p.omega_s) ** 2)
    friction = p.Tv * omega + level * ca.tanh(p.eps * omega)
    ode = ca.vertcat(omega, (-p.N * force - friction + ca.fmin(ca.fmax(u, -p.Tm_max), p.Tm_max)) / p.J)
    return ca, (x, u), ode


def casadi_rk4(p: Params, n: int, steps: int) -> Callable[[F64], F64]:
    ca, (x, u), ode = casadi_model(p)
    f = ca.Function("f", [x, u], [ode])
    h, xk = DT / steps, x
    for _ in range(steps):
        k1 = f(xk, u)
        k2 = f(xk + h / 2 * k1, u)
        k3 = f(xk + h / 2 * k2, u)
        k4 = f(xk + h * k3, u)
        xk = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    run = ca.Function("step", [x, u], [xk]).mapaccum("run", n)
    x0, us = ca.MX.sym("x0", 2), ca.MX.sym("u", 1, n)
    compiled = ca.Function("rk4", [x0, us], [run(x0, us)], {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O3"]}})
    return lambda torque: np.concatenate([[0.0], np.array(compiled([0.0, 0.0], torque[None, :]))[0]])


def casadi_cvodes(p: Params, n: int, tol: float) -> Callable[[F64], F64]:
    ca, (x, u), ode = casadi_model(p)
    step = ca.integrator("F", "cvodes", {"x": x, "p": u, "ode": ode}, 0.0, DT, {"reltol": tol, "abstol": tol * 1e-2})
    run = step.mapaccum("run", n, ["x0"], ["xf"])
    return lambda torque: np.concatenate([[0.0], np.array(run(x0=[0.0, 0.0], p=torque[None, :])["xf"])[0]])


def reduced_rows(quick: bool, seconds: float | None = None, repeats: int | None = None) -> dict[str, Any]:
    """Rows, fronts and equal-error times (quick: 0.3 s of drive, 3 repeats, CasADi k ≤ 10)."""
    seconds = seconds or (0.3 if quick else 1.0)
    repeats = repeats or (3 if quick else 10)
    p = Params.optimised()
    torque = clamp_release_cycle(seconds)
    truth = clamp_force(p, reference(p, torque))

    def rms(force: F64) -> float:
        return float(np.sqrt(np.mean((force[1:] - truth[1:]) ** 2)))

    fronts: dict[str, list[tuple[float, float]]] = {"embcore": [], "embcore_fixed_sdirk3": [], "casadi_rk4": [], "casadi_cvodes": []}
    rows: list[tuple[str, float, float]] = []

    def point(front: str, name: str, run: Callable[[], F64], count: int = repeats) -> None:
        seconds_taken, force = best(run, count)
        fronts[front].append((seconds_taken, rms(force)))
        rows.append((name, seconds_taken, rms(force)))

    def embcore(**options: Any) -> Callable[[], F64]:
        return lambda: simulate_open_loop(p, torque, DT, model="reduced", friction="smooth", **options).clamp_force

    for step in (1e-3, 5e-4, 2.5e-4):
        point("embcore", f"embcore layered, max_step {step * 1e3:g} ms", embcore(max_step=step))
    for substeps in (1, 2):
        point("embcore", f"embcore layered, {substeps} per 200 µs", embcore(substeps=substeps))
    for step in (1e-3, 5e-4, 2e-4, 1e-4):
        point("embcore", f"embcore fixed RK4, max_step {step * 1e3:g} ms", embcore(max_step=step, integrator="rk4"))
    for substeps in (1, 4, 16):
        point("embcore_fixed_sdirk3", f"embcore fixed SDIRK3, {substeps} per 200 µs", embcore(substeps=substeps, integrator="sdirk3"))
    for steps in (1, 2, 5, 10) if quick else (1, 2, 5, 10, 20):
        simulate = casadi_rk4(p, torque.size, steps)
        point("casadi_rk4", f"CasADi RK4 JIT -O3, {steps} per 1 ms", lambda s=simulate: clamp_force(p, s(torque)))
    for tol in (1e-6,) if quick else (1e-6, 1e-8):
        simulate = casadi_cvodes(p, torque.size, tol)
        point("casadi_cvodes", f"CasADi CVODES, reltol {tol:g}", lambda s=simulate: clamp_force(p, s(torque)), max(1, repeats // 5))
    equal = []
    for error in LEVELS:
        ours, theirs = time_at(fronts["embcore"], error), time_at(fronts["casadi_rk4"], error)
        equal.append({"error_N": error, "embcore_s": ours, "casadi_rk4_s": theirs, "casadi_cvodes_s": time_at(fronts["casadi_cvodes"], error), "ratio": theirs / ours})
    return {"benchmark": "peers_reduced", "seconds": seconds, "repeats": repeats, "rows": rows, "fronts": fronts, "equal_error": equal}


def print_front_table(title: str, out: dict[str, Any]) -> None:
    """The rows and the equal-error times of a plant row."""
    print(title)
    for name, seconds, error in out["rows"]:
        print(f"  {name:42s} {seconds * 1e3:9.3f} ms   RMS force error {error:10.3g} N")
    for row in out["equal_error"]:
        print(f"  at {row['error_N']:6.2f} N: embcore {row['embcore_s'] * 1e3:8.3f} ms, CasADi RK4 {row['casadi_rk4_s'] * 1e3:8.3f} ms, "
              f"ratio {row['ratio']:6.2f}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="0.3 s of drive, 3 repeats")
    parser.add_argument("--seconds", type=float, default=None)
    parser.add_argument("--repeats", type=int, default=None)
    args = parser.parse_args()
    out = reduced_rows(args.quick, args.seconds, args.repeats)
    print_front_table(f"control-oriented model (3.22), smooth friction, {out['seconds']:g} s of clamp/release cycles at 1 ms", out)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
