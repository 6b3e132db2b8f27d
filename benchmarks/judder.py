"""Judder benchmark (issue 7): per-step cost of the LPV and AFC compensators, LMI solve times, rig speed.

What it measures
----------------
* **LPV per-step cost** [ns] for orders 1–3 and forward Euler (6.40), Tustin (6.41) and prewarped
  Tustin: ``LpvCompensator.time_steps`` runs ``--steps`` calls of the full run-time step in Rust
  (acceleration estimator, Ac/Cc rebuilt from (ω_d, α̂_d), discretisation, output limits) on a
  decelerating 5 Hz wheel and divides the elapsed time by the count. Baseline in the same run: the
  Tustin step written in numpy (Ac, Cc from :meth:`LpvDesign.compensator_matrices`, then
  ``numpy.linalg.solve``), timed per call.
* **LMI solve time** of the observer design (6.38) per order with Clarabel and SCS (cvxpy's
  ``solve`` wall time, problem construction excluded), best of ``--repeats``.
* **Rig real-time factor**: 20 s of the 5 Hz acceptance scenario with the order-2 Tustin
  compensator on the linear model (1 kHz) and on the full-order plant under NTOC (5 kHz current
  loop, 1 kHz NTOC and compensator).

* **AFC per-step cost** [ns] for orders 1–3 (Ch. 7): ``AfcCompensator.time_steps`` runs the whole
  run-time step in Rust (acceleration estimator, regressor ϖ(θd) from one ``sin_cos``, Γ·Φ·γ̂,
  the Euler update of (7.2), output limits) on a decelerating 5 Hz wheel at 250 Hz. Baseline in the
  same run: the same step in plain Python/numpy, per call.
* **Decay-rate LMI (7.14)**: set-up plus the first SDP (where cvxpy compiles the parametrised
  problem, once per region and order), one SDP solve (Clarabel, mean over the bisection) and one
  whole bisection wall time (Procedure 7.1, tolerance 1e-4, best of ``--repeats``)
  per order, at g = 3 over 1–7 Hz (orders 2–3 are infeasible over 0.5–10 Hz) and for order 1 also
  over the thesis' 0.5–10 Hz at g = 5.

Goals, ratios against the baselines measured in the same run (printed as pass/FAIL, nothing
asserted):

* LPV: the numpy Tustin step of order 2 / the Rust Tustin step of order 2 ≥ 74×;
* AFC: the Python/numpy step / the Rust step ≥ 240× at every order (1–3).

They replace the issue's absolute "LPV-Tustin 2nd order ≤ 2 µs/step" and "AFC ≤ 200 ns/step": on
the reference run recorded in benchmarks/README.md the numpy Tustin step of order 2 took 148 µs
(148 µs / 2 µs = 74×) and the Python AFC step 47–48 µs (48 µs / 200 ns = 240×, the stricter
figure). Absolute ns per step, LMI solve times and the rig's real-time factors move with the
machine: they are printed as information, not judged.

Usage: ``python benchmarks/judder.py [--quick]``; the last line is one JSON object.
"""

from __future__ import annotations

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"

import argparse
import json
import math
import time

import embcore
import numpy as np
from embcore import judder

P = embcore.Params.optimised()
#: Goals, baseline / Rust in the same run: the former 2 µs at the reference run's 148 µs numpy
#: Tustin step (order 2), the former 200 ns at its 47–48 µs Python AFC step (benchmarks/README.md).
GOAL_LPV_RATIO_VS_NUMPY = 74.0
GOAL_AFC_RATIO_VS_PYTHON = 240.0


def numpy_tustin_steps(design: judder.LpvDesign, steps: int) -> float:
    """The Tustin step (6.41) in numpy, per call [ns] (the baseline)."""
    ts = 1e-3
    h = 0.5 * ts
    d = 2 * design.order + 3
    x = np.zeros(d)
    eye = np.eye(d)
    start = time.perf_counter()
    for k in range(steps):
        phase = (k % 1000) * 1e-3
        w = 31.4 - 2.0 * phase
        e = 15.0 * math.cos(2 * math.pi * 5 * phase)
        ac, bc, cc = design.compensator_matrices(w, -2.0)
        sol = np.linalg.solve(eye - h * ac, np.column_stack([x, bc[:, 0]]))
        v, b = sol[:, 0], sol[:, 1]
        _ = float(cc[0] @ (math.sqrt(ts) * v + h * e * b))
        x = 2 * v - x + math.sqrt(ts) * e * b
    return (time.perf_counter() - start) * 1e9 / steps


def python_afc_steps(afc: judder.AfcCompensator, steps: int) -> float:
    """The AFC step (7.2) in Python/numpy, per call [ns] (the baseline; no estimator)."""
    corner, n, ts = afc.corner, afc.order, afc.sample_time
    gains = np.concatenate([[afc.gain[0]], np.repeat(afc.gain[1:], 2)])
    gamma = np.zeros(2 * n + 1)
    k = np.arange(1, n + 1)
    start = time.perf_counter()
    for i in range(steps):
        t = (i % 1000) * ts
        w, theta = 31.4 - 2.0 * t, 31.4 * t - t * t
        e = 15.0 * math.cos(theta)
        c, s = np.cos(k * theta), np.sin(k * theta)
        varpi = np.concatenate([[1.0], np.column_stack([c, s]).ravel()])
        what = np.concatenate([[gamma[0]], np.column_stack([c * gamma[1::2] + s * gamma[2::2], c * gamma[2::2] - s * gamma[1::2]]).ravel()])
        _ = float(corner.gamma(n, w, -2.0)[0] @ what)
        gamma += ts * gains * varpi * e
    return (time.perf_counter() - start) * 1e9 / steps


def afc_figures(corner: judder.BrakeCorner, steps: int, repeats: int, out: dict[str, object]) -> None:
    """AFC per-step cost and decay-rate LMI times (module docs)."""
    print("\nAFC per-step cost [ns] (Rust, whole run-time step at 250 Hz)")
    print(f"{'order':>5} {'rust':>8} {'python':>10} {'ratio':>7}")
    ratios = []
    for n in (1, 2, 3):
        afc = judder.AfcDesign.with_gain(corner, n, 3.0).compensator(4e-3)
        cost = min(afc.time_steps(steps) for _ in range(repeats))
        base = python_afc_steps(afc, max(2000, steps // 200))
        ratios.append(base / cost)
        out[f"afc_order{n}_ns"] = cost
        out[f"python_afc_order{n}_ns"] = base
        out[f"ratio_vs_python_afc_order{n}"] = base / cost
        print(f"{n:5d} {cost:8.1f} {base:10.0f} {base / cost:7.0f}")
    worst = min(ratios)
    goal = worst >= GOAL_AFC_RATIO_VS_PYTHON
    out["goal_afc_ratio_vs_python"] = GOAL_AFC_RATIO_VS_PYTHON
    out["goal_afc_ratio_vs_python_met"] = goal
    print(f"goal AFC python/rust ≥ {GOAL_AFC_RATIO_VS_PYTHON:g}× at every order (baseline: the Python step, same run): "
          f"{'pass' if goal else 'FAIL'} (worst {worst:.0f}×)")

    print("\ndecay-rate LMI (7.14), Clarabel: set-up + compile, one SDP, one bisection (tolerance 1e-4)")
    two_pi = 2.0 * math.pi
    cases = [(1, (two_pi * 0.5, two_pi * 10.0), 5.0), (1, (two_pi, two_pi * 7.0), 3.0), (2, (two_pi, two_pi * 7.0), 3.0), (3, (two_pi, two_pi * 7.0), 3.0)]
    for n, speeds, g in cases:
        start = time.perf_counter()
        lmi = judder.DecayRateLmi(corner, n, speeds)
        lmi.bound(g, tolerance=1e3)  # one SDP: cvxpy compiles the parametrised problem here
        compile_s = time.perf_counter() - start
        runs, walls = [], []
        for _ in range(repeats):
            start = time.perf_counter()
            runs.append(lmi.bound(g, tolerance=1e-4))
            walls.append(time.perf_counter() - start)
        bisection = min(walls)
        b = runs[0]
        key = f"lmi_order{n}_{speeds[0] / two_pi:g}_{speeds[1] / two_pi:g}hz"
        out[f"{key}_compile_ms"] = compile_s * 1e3
        out[f"{key}_sdp_ms"] = b.solve_time / b.solves * 1e3
        out[f"{key}_bisection_ms"] = bisection * 1e3
        out[f"{key}_alpha"] = b.alpha
        print(f"  order {n}, {speeds[0] / two_pi:g}–{speeds[1] / two_pi:g} Hz, g = {g:g}: compile {compile_s * 1e3:6.0f} ms, "
              f"SDP {b.solve_time / b.solves * 1e3:5.1f} ms × {b.solves}, bisection {bisection * 1e3:6.0f} ms, α = {b.alpha:.4f} 1/s")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    steps = 100_000 if args.quick else args.steps
    repeats = 1 if args.quick else args.repeats

    corner = judder.BrakeCorner.from_ntoc(P, 100.0)
    designs = {n: judder.design_lpv(corner, n) for n in (1, 2, 3)}
    out: dict[str, object] = {"benchmark": "judder"}

    print("LPV per-step cost [ns] (Rust, whole run-time step); baseline: the numpy Tustin step, same run")
    print(f"{'order':>5} {'euler':>8} {'tustin':>8} {'prewarped':>10} {'numpy tustin':>13} {'numpy/tustin':>13}")
    per_step: dict[str, float] = {}
    for n, d in designs.items():
        costs = {m: min(d.compensator(m, 1e-3).time_steps(steps) for _ in range(repeats)) for m in ("euler", "tustin", "tustin-prewarped")}  # type: ignore[arg-type]
        base = numpy_tustin_steps(d, max(2000, steps // 200))
        for m, c in costs.items():
            per_step[f"lpv_{m}_order{n}_ns"] = c
        per_step[f"numpy_tustin_order{n}_ns"] = base
        per_step[f"ratio_vs_numpy_tustin_order{n}"] = base / costs["tustin"]
        print(f"{n:5d} {costs['euler']:8.1f} {costs['tustin']:8.1f} {costs['tustin-prewarped']:10.1f} {base:13.0f} {base / costs['tustin']:12.0f}×")
    out.update(per_step)
    ratio2 = per_step["ratio_vs_numpy_tustin_order2"]
    goal = ratio2 >= GOAL_LPV_RATIO_VS_NUMPY
    print(f"goal LPV-Tustin order 2 numpy/rust ≥ {GOAL_LPV_RATIO_VS_NUMPY:g}× (baseline: the numpy Tustin step, same run): "
          f"{'pass' if goal else 'FAIL'} ({ratio2:.0f}×)")
    out["goal_lpv_tustin_order2_ratio_vs_numpy"] = GOAL_LPV_RATIO_VS_NUMPY
    out["goal_lpv_tustin_order2_ratio_vs_numpy_met"] = goal

    afc_figures(corner, steps, repeats, out)

    import cvxpy as cp  # type: ignore[import-untyped]

    print("\nobserver LMI (6.38) solve time [ms] (cvxpy solve wall time, best of repeats)")
    solvers = [s for s in ("CLARABEL", "SCS") if s in cp.installed_solvers()]
    for n in (1, 2, 3):
        line = [f"order {n}:"]
        for s in solvers:
            best = min(judder.observer_gain_lmi(corner, n, solver=s).solve_time for _ in range(repeats))
            out[f"lmi_{s.lower()}_order{n}_ms"] = best * 1e3
            line.append(f"{s} {best * 1e3:7.1f}")
        print("  " + "  ".join(line))

    print("\nrig: 20 s at 5 Hz, order 2 Tustin")
    dyno = judder.Dynamometer()
    lpv = designs[2].compensator("tustin", 1e-3)
    for model in ("linear", "full"):
        start = time.perf_counter()
        judder.simulate_judder(P, dyno, lpv, 20.0, model=model)  # type: ignore[arg-type]
        elapsed = time.perf_counter() - start
        out[f"rig_{model}_realtime_factor"] = 20.0 / elapsed
        print(f"  {model:6}: {elapsed * 1e3:7.1f} ms, {20.0 / elapsed:9.0f}× real time")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
