"""Explicit MPC, the issue's summary benchmark: NMPC table build, per-point cost against the scipy
reference, lookup, online NMPC solve, memory.

What it measures (each against a baseline run here, in the same process)
------------------------------------------------------------------------
* **Table build** [s]: the full thesis grid (630,292 points) and the compact error table
  (122,500 points) from the NMPC (``build_nmpc_table``: a cold solve of Problem 5.3 per point)
  on all cores; goal < 2 min for the thesis grid on 2 cores.
* **Per-point cost** [µs]: build wall time × threads / points, beside the scipy SLSQP reference
  (``embcore.validation.reference_solve``) on 50 random states of the same problem.
* **Lookup** [ns/query]: single and batched, multilinear, 100,000 random queries, thesis f64 and
  compact i16 tables; baseline scipy ``RegularGridInterpolator`` on the same queries (goal < 200 ns).
* **Online NMPC** [µs/solve]: 1,000 random states, cold (median, p99, max; goal median ≤ 50 µs),
  and the warm-started solves of a closed-loop 13 kN step.
* **Memory** per storage option (f64 / f32 / i16) of both tables.

Deeper dives: ``benchmarks/nmpc.py`` (agreement with the reference on 1,000 states, batch
scaling) and ``benchmarks/empc_table.py`` (lookup sets and modes, the C export, the build
machinery on an analytic law). Shared 2-core machine: absolute figures vary with load.

Usage: ``python benchmarks/empc.py [--quick]`` (quick: no thesis-grid build); the last line is one JSON object.
"""

from __future__ import annotations

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"  # scipy on tiny problems: see embcore.validation.nmpc

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from empc_table import best, random_queries, scipy_ns  # noqa: E402
from nmpc import stats  # noqa: E402

import embcore  # noqa: E402
from embcore import _core  # noqa: E402
from embcore.control import MpcSettings, Nmpc, build_nmpc_table, nmpc_solve_batch  # noqa: E402
from embcore.control.mpc import Table, error_layout, thesis_layout  # noqa: E402
from embcore.validation import reference_solve  # noqa: E402

P = embcore.Params.optimised()
S = MpcSettings()


def timed_build(name: str, layout: object, cores: int) -> tuple[Table, float]:
    start = time.perf_counter()
    table = build_nmpc_table(P, S, layout=layout, workers=cores, progress=False)  # type: ignore[arg-type]
    seconds = time.perf_counter() - start
    print(f"  {name:22s} {table.layout.points:9,} points  {seconds:7.1f} s on {cores} threads  "
          f"{seconds * cores / table.layout.points * 1e6:6.1f} µs/point·thread")
    return table, seconds


def random_states(n: int, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    return rng.uniform(0, 30e3, n), rng.uniform(0, 30e3, n), rng.uniform(-300, 300, n), rng.uniform(-3, 3, n)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="skip the thesis-grid build")
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    result: dict[str, object] = {"benchmark": "empc", "cores": cores, "load": os.getloadavg()[0]}
    print(f"load average {os.getloadavg()[0]:.1f} on {cores} cores")

    print("\ntable build from the NMPC (Hp 10, Hu 2)")
    tables = {"compact": timed_build("compact error table", error_layout(), cores)}
    if not args.quick:
        tables["thesis"] = timed_build("thesis grid", thesis_layout(), cores)
    result["build_s"] = {k: v[1] for k, v in tables.items()}
    per_point = {k: v[1] * cores / v[0].layout.points * 1e6 for k, v in tables.items()}
    result["build_us_per_point_thread"] = per_point

    reference, force, speed, previous = random_states(50, 7)
    reference_ms = []
    for i in range(50):
        angle = float(P.motor_angle(float(force[i])))
        reference_ms.append(reference_solve(P, S, float(reference[i]), motor_angle=angle, motor_speed=float(speed[i]), previous_torque=float(previous[i])).solve_time * 1e3)
    ref = float(np.median(reference_ms))
    ours = min(per_point.values())
    print(f"  per point: {ours:.1f} µs (Rust, cold) vs scipy reference median {ref:.1f} ms → {ref * 1e3 / ours:.0f}×")
    result["reference_ms_per_state"] = stats(np.array(reference_ms))
    if "thesis" in tables:
        seconds = tables["thesis"][1]
        print(f"  goal thesis grid < 2 min on {cores} cores: {seconds:.0f} s → {'pass' if seconds < 120 else 'FAIL'}")
        print(f"  the scipy reference would take {630_292 * ref / 1e3 / cores / 3600:.1f} h for it on {cores} cores")

    print("\nmemory (values + knots)")
    memory = {}
    for name, (table, _) in tables.items():
        for storage in ("f64", "f32", "i16"):
            t = table.with_storage(storage)  # type: ignore[arg-type]
            memory[f"{name}_{storage}"] = t.nbytes + t.axes_nbytes
            print(f"  {name:8s} {storage}  {(t.nbytes + t.axes_nbytes) / 1024:9.1f} KiB")
    result["memory_bytes"] = memory

    print("\nlookup, 100,000 random queries, multilinear [ns/query]")
    q = random_queries(100_000)
    lookups = {}
    for name, table in (("thesis_f64", tables["thesis"][0] if "thesis" in tables else None), ("compact_i16", tables["compact"][0].with_storage("i16"))):
        if table is None:
            continue
        for batched in (False, True):
            lookups[f"{name}_{'batched' if batched else 'single'}"] = best(lambda: table.time_lookup(q, "linear", batched=batched, repeats=1))
        baseline = scipy_ns(table, q)
        lookups[f"{name}_scipy"] = baseline
        print(f"  {name:12s} single {lookups[f'{name}_single']:6.1f}  batched {lookups[f'{name}_batched']:6.1f}  "
              f"scipy RegularGridInterpolator {baseline:6.1f} → {baseline / lookups[f'{name}_batched']:.0f}×")
    worst = max(v for k, v in lookups.items() if not k.endswith("scipy"))
    print(f"  goal lookup < 200 ns: worst {worst:.0f} ns → {'pass' if worst < 200 else 'FAIL'}")
    result["lookup_ns"] = lookups

    print("\nonline NMPC solve [µs]")
    reference, force, speed, previous = random_states(1000, 2026)
    runs = [nmpc_solve_batch(P, S, reference, clamp_force=force, motor_speed=speed, previous_torque=previous, threads=1) for _ in range(3)]
    cold = np.min([r.solve_time for r in runs], axis=0) * 1e6
    plant, controller, u, warm = _core.Plant(P, "full"), Nmpc(P), 0.0, []
    for _ in range(50):
        s = plant.sample(u)
        start = time.perf_counter_ns()
        u = controller.step(s["clamp_force"], s["motor_angle"], s["motor_speed"], 13e3)
        warm.append((time.perf_counter_ns() - start) / 1e3)
        plant.advance(u, S.ts)
    c, w = stats(cold), stats(np.array(warm))
    print(f"  cold, 1,000 random states  median {c['median']:6.1f}  p99 {c['p99']:6.1f}  max {c['max']:6.1f}  "
          f"(scipy reference median {ref * 1e3:.0f} → {ref * 1e3 / c['median']:.0f}×)")
    print(f"  warm, 13 kN step, 50 steps median {w['median']:6.1f}  p99 {w['p99']:6.1f}  max {w['max']:6.1f}")
    print(f"  goal median ≤ 50 µs: {'pass' if c['median'] <= 50 else 'FAIL'}")
    result["nmpc_us"] = {"cold": c, "warm_step": w}
    print(json.dumps(result))


if __name__ == "__main__":
    main()
