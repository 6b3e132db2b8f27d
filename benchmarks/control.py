"""Control benchmark: per-step controller cost and the closed-loop real-time factor.

What it measures
----------------
* **Per-step cost** of each Rust controller [ns]: ``embcore._core.time_controller_steps`` runs
  ``--steps`` calls in Rust on a deterministic sweep of measurements (force 0–20 kN, speed
  ±300 rad/s) and divides the elapsed time by the count. Baseline in the same run: the same
  simplified NTOC law (5.30)–(5.31) written in pure Python (``python_ntoc_step`` below, with
  ``scipy.optimize.brentq`` for the force→angle inverse), timed per call.
* **Closed loop**: 10 s of a mixed reference (steps, ramp, 2 Hz sine) at force loop 1 kHz /
  current loop 5 kHz on the full-order plant with the simplified NTOC. Ours: one
  ``simulate_closed_loop`` call (the loop runs in Rust). Baseline: the same plant and the same
  Rust controller driven from a Python loop (``embcore.Plant.advance`` + ``Controller.step``
  once per force-loop period). Reported: both real-time factors and their ratio.
* **The loop's own cost**: ``simulate_closed_loop(P, ntoc, Step(2 or 20 kN), 2.0,
  control_rate=1000, record_rate=1000)`` against ``simulate_open_loop(P, its torque_reference,
  1e-3)``, the same plant driven by the same torque (their clamp forces are checked equal), best
  of 20 each, the controller built once outside the timing (``Ntoc(P)`` alone costs ≈ 0.5 ms,
  more than the 2 s open-loop run: its switching-curve fit).

Goal (issue 18): the closed loop ≤ 1.3× the open-loop plant, a ratio measured in one run
(absolute step times and real-time factors move with the machine: they are printed, not judged).
Printed as pass/fail, nothing asserted.

Usage: ``python benchmarks/control.py [--quick]``; the last line is one JSON object.
"""

from __future__ import annotations

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"

import argparse
import json
import math
import time

import numpy as np
from scipy.optimize import brentq

import embcore
from embcore import _core
from embcore.control import (
    CascadedPi,
    Ntoc,
    PiGains,
    Piecewise,
    ScheduledLayer,
    TimeOptimalFeedback,
    Step,
    simulate_closed_loop,
)

P = embcore.Params.optimised()


def python_ntoc_step(coefficients: tuple[float, ...], force: float, omega: float, target: float) -> float:
    """The simplified NTOC (5.30)–(5.31) in pure Python (the per-step baseline)."""
    p = P
    fcl = lambda th: p.k1 * th**3 + p.k2 * th**2 if th > 0 else 0.0  # noqa: E731
    theta = brentq(lambda th: fcl(th) - force, 0.0, 40.0) if force > 0 else 0.0
    theta_r = brentq(lambda th: fcl(th) - target, 0.0, 40.0)
    phi = sum(c * omega ** (k + 1) for k, c in enumerate(coefficients))
    s_a = theta - theta_r - phi
    ts = p.Ts0 + p.mu_s * fcl(theta)
    level = p.TC + (ts - p.TC) / (1 + (omega / p.omega_s) ** 2)
    hold = p.N * fcl(theta) + p.Tv * omega + level * math.tanh(0.2 * omega)
    sat = lambda x: max(-1.0, min(1.0, x))  # noqa: E731
    if abs(omega) >= p.omega_max and s_a * omega <= 0:
        return max(-p.Tm_max, min(p.Tm_max, hold))
    return -p.Tm_max * sat(2.0 * sat(s_a / 4.0) + sat(omega / 50.0) - hold / p.Tm_max)


def mixed_reference(duration: float) -> Piecewise:
    times = [0.0, 0.5, 0.5001, 1.5, 1.5001, 2.5, 3.5, 4.0, 4.0001, 5.0]
    values = [2e3, 2e3, 20e3, 20e3, 5e3, 5e3, 25e3, 25e3, 1e3, 1e3]
    t = np.arange(5.0, duration, 0.01)
    return Piecewise(times + list(t[1:]), values + list(15e3 + 10e3 * np.sin(4 * np.pi * (t[1:] - 5.0))))


def python_loop(duration: float) -> float:
    plant = embcore.Plant(P)
    controller = Ntoc(P)
    reference = mixed_reference(duration)
    times, values = np.asarray(reference.times), np.asarray(reference.values)
    start = time.perf_counter()
    for k in range(round(duration / 1e-3)):
        s = plant.sample()
        target = float(np.interp(k * 1e-3, times, values))
        torque = controller.step(s["clamp_force"], s["motor_angle"], s["motor_speed"], target)
        plant.advance(torque, 1e-3)
    return time.perf_counter() - start


def closed_over_open(controller: object, target: float, repeats: int = 20) -> float:
    """Best-of wall time of the 2 s closed loop at `target` over that of the open-loop plant
    driven by the closed loop's own torque sequence."""
    run = lambda: simulate_closed_loop(P, controller, Step(target), 2.0, control_rate=1000, record_rate=1000)  # noqa: E731
    torque = np.ascontiguousarray(run().torque_reference[:-1])
    assert np.array_equal(embcore.simulate_open_loop(P, torque, 1e-3).clamp_force, run().clamp_force)
    closed = min(_timed(run) for _ in range(repeats))
    opened = min(_timed(lambda: embcore.simulate_open_loop(P, torque, 1e-3)) for _ in range(repeats))
    return closed / opened


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    args = parser.parse_args()
    steps = 200_000 if args.quick else 5_000_000
    duration = 2.0 if args.quick else 10.0

    controllers = {
        "simplified NTOC (5.31)": Ntoc(P),
        "general NTOC (5.26)": Ntoc(P, law="general"),
        "scheduled-layer NTOC": Ntoc(P, boundary_layer=ScheduledLayer()),
        "time-optimal feedback (5.18)": TimeOptimalFeedback(P),
        "cascaded PI": CascadedPi(PiGains.from_speed_bandwidth(P, 0.07)),
    }
    per_step = {name: min(_core.time_controller_steps(c.rust, steps) for _ in range(3)) for name, c in controllers.items()}
    coefficients = Ntoc(P).curve.coefficients
    calls = 2000 if args.quick else 20000
    start = time.perf_counter()
    for k in range(calls):
        phase = (k % 1000) * 1e-3
        python_ntoc_step(coefficients, 20e3 * phase + 1.0, 600 * phase - 300, 15e3)
    python_ns = (time.perf_counter() - start) / calls * 1e9

    print("Per-step controller cost (Rust, batch-timed, best of 3)")
    for name, ns in per_step.items():
        print(f"  {name:<30} {ns:8.1f} ns")
    ntoc_ns = per_step["simplified NTOC (5.31)"]
    print(f"  {'pure-Python simplified NTOC':<30} {python_ns:8.1f} ns   ratio {python_ns / ntoc_ns:,.0f}x")

    reference, ntoc = mixed_reference(duration), Ntoc(P)
    simulate_closed_loop(P, ntoc, reference, 0.1)
    ours = min(_timed(lambda: simulate_closed_loop(P, ntoc, reference, duration)) for _ in range(3))
    baseline = python_loop(duration)
    print(f"\nClosed loop, {duration:g} s mixed reference, force loop 1 kHz, current loop 5 kHz, full-order plant")
    print(f"  Rust loop (simulate_closed_loop)     {ours:8.3f} s   real time {duration / ours:8.0f}x")
    print(f"  Python loop over Plant + Controller  {baseline:8.3f} s   real time {duration / baseline:8.0f}x")
    print(f"  ratio {baseline / ours:.1f}x")
    loop_cost = {f"{target / 1e3:g} kN": closed_over_open(ntoc, target) for target in (2e3, 20e3)}
    print("\nThe loop's own cost: closed loop / open-loop plant on the same torque (2 s, 1 kHz)")
    for name, ratio in loop_cost.items():
        print(f"  {name:6s} step: {ratio:5.2f}x")
    worst = max(loop_cost.values())
    print(f"  goal <= 1.3x: {'pass' if worst <= 1.3 else 'FAIL'}")
    print(json.dumps({
        "benchmark": "control",
        "quick": args.quick,
        "ntoc_step_ns": round(ntoc_ns, 1),
        "controller_step_ns": {k: round(v, 1) for k, v in per_step.items()},
        "python_ntoc_step_ns": round(python_ns, 1),
        "ratio_vs_python_ntoc_step": round(python_ns / ntoc_ns, 1),
        "closed_loop_realtime_factor": round(duration / ours, 1),
        "python_loop_realtime_factor": round(duration / baseline, 1),
        "ratio_vs_python_loop": round(baseline / ours, 2),
        "closed_over_open_loop": {k: round(v, 3) for k, v in loop_cost.items()},
        "goal_closed_over_open_met": worst <= 1.3,
    }))


def _timed(f: object) -> float:
    start = time.perf_counter()
    f()  # type: ignore[operator]
    return time.perf_counter() - start


if __name__ == "__main__":
    main()
