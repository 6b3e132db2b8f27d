"""embcore against CasADi, the compiled peer a user would pick instead: the control-oriented
model's time–error fronts (the first row of the peers comparison; the full-order model, the NMPC
and the table lookup are not measured by this script yet).

What it measures
----------------
The control-oriented model (3.22) with smooth friction (3.12), driven by ``--seconds`` of
``profiles.clamp_release_cycle`` sampled at 1 ms (the torque held over each sample), from rest:

* **reference**: scipy ``solve_ivp(method="Radau", rtol=1e-10, atol=1e-12)`` per sample, on the
  equations written here;
* **embcore**: ``simulate_open_loop(P, torque, 1e-3, model="reduced", friction="smooth",
  substeps=s)``, s = 1, 2, 4, 8, 16 (SDIRK3 steps per 200 µs current-loop period);
* **CasADi RK4**: the same equations as an SX graph, ``k`` classical RK4 steps per sample,
  ``mapaccum`` over the samples, JIT-compiled with ``-O3`` (k = 1, 2, 5, 10, 20);
* **CasADi CVODES**: ``integrator("cvodes")`` per sample in ``mapaccum`` (reltol 1e-6, 1e-8).

Each point is (wall time of one run, best of ``--repeats``; RMS clamp-force error against the
reference). The time at an error is each front's cost of reaching it: the least time of its
points with at most that error; ratio = CasADi RK4 time / embcore time (> 1: embcore ahead). The last
line printed is one JSON object. Needs ``pip install casadi`` and a C compiler (CasADi's JIT).

Usage (from the repository root)::

    python benchmarks/peers.py            # 1 s of drive
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from profiles import clamp_release_cycle  # noqa: E402

from embcore import Params, simulate_open_loop  # noqa: E402

F64 = NDArray[np.float64]
DT = 1e-3


def best(run: Callable[[], F64], repeats: int) -> tuple[float, F64]:
    times, out = [], np.empty(0)
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = run()
        times.append(time.perf_counter() - t0)
    return min(times), out


def clamp_force(p: Params, theta: F64) -> F64:
    return np.where(theta > 0.0, p.k1 * theta**3 + p.k2 * theta**2, 0.0)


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


def time_at(front: list[tuple[float, float]], error: float) -> float:
    """The cost of reaching `error` on a front of (time, error) points: the least time of a point
    whose error is at most that (NaN if none is)."""
    reach = [t for t, e in front if e <= error]
    return float(min(reach)) if reach else float("nan")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args()
    p = Params.optimised()
    torque = clamp_release_cycle(args.seconds)
    truth = clamp_force(p, reference(p, torque))

    def rms(force: F64) -> float:
        return float(np.sqrt(np.mean((force[1:] - truth[1:]) ** 2)))

    fronts: dict[str, list[tuple[float, float]]] = {"embcore": [], "casadi_rk4": [], "casadi_cvodes": []}
    rows = []
    for substeps in (1, 2, 4, 8, 16):
        run = lambda s=substeps: simulate_open_loop(p, torque, DT, model="reduced", friction="smooth", substeps=s).clamp_force  # noqa: E731
        seconds, force = best(run, args.repeats)
        fronts["embcore"].append((seconds, rms(force)))
        rows.append((f"embcore SDIRK3, {substeps} per 200 µs", seconds, rms(force)))
    for steps in (1, 2, 5, 10, 20):
        simulate = casadi_rk4(p, torque.size, steps)
        seconds, theta = best(lambda: simulate(torque), args.repeats)
        fronts["casadi_rk4"].append((seconds, rms(clamp_force(p, theta))))
        rows.append((f"CasADi RK4 JIT -O3, {steps} per 1 ms", seconds, rms(clamp_force(p, theta))))
    for tol in (1e-6, 1e-8):
        simulate = casadi_cvodes(p, torque.size, tol)
        seconds, theta = best(lambda: simulate(torque), max(1, args.repeats // 5))
        fronts["casadi_cvodes"].append((seconds, rms(clamp_force(p, theta))))
        rows.append((f"CasADi CVODES, reltol {tol:g}", seconds, rms(clamp_force(p, theta))))
    print(f"control-oriented model (3.22), smooth friction, {args.seconds:g} s of clamp/release cycles at 1 ms")
    for name, seconds, error in rows:
        print(f"  {name:38s} {seconds * 1e3:9.3f} ms   RMS force error {error:9.3f} N")
    equal = []
    for error in (10.0, 2.0, 1.0, 0.8):
        ours, theirs = time_at(fronts["embcore"], error), time_at(fronts["casadi_rk4"], error)
        equal.append({"error_N": error, "embcore_s": ours, "casadi_rk4_s": theirs, "ratio": theirs / ours})
        print(f"  at {error:5.2f} N: embcore {ours * 1e3:8.3f} ms, CasADi RK4 {theirs * 1e3:8.3f} ms, ratio {theirs / ours:5.2f}")
    print(json.dumps({"benchmark": "peers", "seconds": args.seconds, "fronts": fronts, "equal_error": equal}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
