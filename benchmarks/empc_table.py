"""Explicit-MPC table benchmark: lookup cost, build throughput, memory, the C export's lookup.

What it measures
----------------
* **Lookup** [ns/query], Rust, one call per query (``single``) and the batched path
  (``batched``), multilinear and nearest, on two query sets: 100,000 uniform random queries over
  the grid (every query a fresh cell: cache and branch predictors cold) and the queries of a
  closed-loop run (2 kN and 20 kN steps at 250 Hz: what a controller sees). Best of 5 passes.
  Baseline: scipy's ``RegularGridInterpolator`` on the same batch.
* **Controller step** [ns]: ``ExplicitMpc`` through ``_core.time_controller_steps`` (the same
  sweep as benchmarks/control.py).
* **Build throughput** [points/s] over the full thesis grid (630,292 points) for an analytic
  law (``ProportionalLaw``, the rate-limited PD law of ``rust/control/mpc/analytic.rs``): in Rust
  on 1 and all cores (``build_table`` with a ``RustLaw``), and the same law in numpy through
  ``build_table`` (called by the same build engine in chunks of 4096, 1 and all worker threads).
* **Memory** [bytes] of the values (+ knots) per storage option, thesis grid and the default
  error-axis grid (``error_layout()``).
* **C export**: the exported lookup compiled with ``cc -O2`` and called in a batch via ctypes.

Goal judged here (printed as pass/FAIL, nothing asserted): scipy's ``RegularGridInterpolator``
(thesis grid, random queries, batched; the baseline, same run) costs ≥ 3.4× the worst Rust
random lookup (any table, mode, single or batched). It replaces the issue's absolute "lookup
< 200 ns": on the reference run recorded in benchmarks/README.md (2026-12-13) scipy took
678 ns/query, and 678 / 200 = 3.39, rounded up. Absolute ns per query and build times move with
the machine: they are printed as information, and so is the C export against Rust on the same
lookups. The issue's other goals are not judged here: the thesis grid in < 2 min on 2 cores is
for the NMPC law (``benchmarks/empc.py``; an analytic law measures the machinery's overhead), and
the < 256 KiB table is a size, printed under memory. Shared 2-core machine: figures vary with
load.

Usage: ``python benchmarks/empc_table.py [--quick]``; the last line is one JSON object.
"""

from __future__ import annotations

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"

import argparse
import ctypes
import json
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import RegularGridInterpolator

import embcore
from embcore import _core
from embcore.control import ExplicitMpc, Step, simulate_closed_loop
from embcore.control.mpc import ProportionalLaw, Table, TableLayout, build_table, error_layout, thesis_layout

P = embcore.Params.optimised()
LAW = ProportionalLaw(load_gain=P.N)
#: Goal: scipy RegularGridInterpolator ns/query / the worst Rust random lookup, same run (the former
#: 200 ns at the reference run's 678 ns of scipy, benchmarks/README.md, 2026-12-13).
GOAL_RATIO_VS_SCIPY = 3.4


def timed_build(layout: TableLayout, law: object, workers: int) -> tuple[Table, float]:
    start = time.perf_counter()
    table = build_table(layout, law, workers=workers, progress=False)  # type: ignore[arg-type]
    return table, time.perf_counter() - start


def random_queries(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([
        rng.uniform(0.0, 30e3, n), rng.uniform(0.0, 33e3, n), rng.uniform(-330.0, 330.0, n), rng.uniform(-3.0, 3.0, n),
    ])


def closed_loop_queries(table: Table) -> np.ndarray:
    rows = []
    for target in (2e3, 20e3):
        r = simulate_closed_loop(P, ExplicitMpc(table), Step(target), 0.4, control_rate=250)
        previous = np.concatenate([[0.0], r.torque_reference[:-1]])
        rows.append(np.column_stack([r.clamp_force_reference, r.measured_clamp_force, r.measured_motor_speed, previous]))
    q = np.concatenate(rows)
    return np.ascontiguousarray(np.tile(q, (max(1, 100_000 // len(q)), 1)))


def best(f, repeats: int = 5) -> float:
    return min(f() for _ in range(repeats))


def scipy_ns(table: Table, q: np.ndarray) -> float:
    layout = table.layout
    knots = [a.knots for a in layout.axes]
    interpolator = RegularGridInterpolator(knots, table.values, method="linear")
    c = layout.coordinates(q)
    c = np.column_stack([np.clip(c[:, i], k[0], k[-1]) for i, k in enumerate(knots)])

    def once() -> float:
        start = time.perf_counter()
        interpolator(c)
        return (time.perf_counter() - start) * 1e9 / len(c)

    return best(once, 3)


def c_export_ns(table: Table, q: np.ndarray) -> float | None:
    cc = shutil.which("cc")
    if cc is None:
        return None
    with tempfile.TemporaryDirectory() as d:
        _, source = table.export_c(d, "bench_table")
        library = Path(d) / "libbench.so"
        subprocess.run([cc, "-std=c99", "-O2", "-ffp-contract=off", "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
        lib = ctypes.CDLL(str(library))
        lib.bench_table_lookup_batch.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
        out = np.empty(len(q))

        def once() -> float:
            start = time.perf_counter()
            lib.bench_table_lookup_batch(q.ctypes.data, out.ctypes.data, len(q), 0)
            return (time.perf_counter() - start) * 1e9 / len(q)

        ns = best(once)
        assert np.max(np.abs(out - table.lookup(q))) <= 1e-6
        return ns


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer queries and repeats")
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    n = 20_000 if args.quick else 100_000
    result: dict[str, object] = {"benchmark": "empc_table", "cores": cores}

    # ---- build ----
    thesis = thesis_layout()
    print(f"build: full thesis grid, {thesis.points:,} points, analytic law")
    table, t1 = timed_build(thesis, LAW, 1)  # a RustLaw: the build runs in Rust
    _, tn = timed_build(thesis, LAW, cores)
    python_1, tp1 = timed_build(thesis, lambda q: LAW(q), 1)  # the same law in numpy, chunk by chunk
    _, tpn = timed_build(thesis, lambda q: LAW(q), cores)
    assert np.allclose(python_1.values, table.values, atol=1e-12)
    for label, seconds in (("Rust, 1 thread", t1), (f"Rust, {cores} threads", tn), ("numpy via build_table, 1 worker", tp1), (f"numpy via build_table, {cores} workers", tpn)):
        print(f"  {label:38s} {seconds * 1e3:8.1f} ms  {thesis.points / seconds / 1e6:7.2f} M points/s")
    result["build_thesis_grid_s"] = {"rust_1": t1, f"rust_{cores}": tn, "python_1": tp1, f"python_{cores}": tpn}
    result["build_points_per_s_rust_all_cores"] = thesis.points / tn

    # ---- memory ----
    small = build_table(error_layout(), LAW, progress=False)
    print("\nmemory (values + knots)")
    memory: dict[str, int] = {}
    for name, t in (("thesis", table), ("error_layout", small)):
        for storage in ("f64", "f32", "i16"):
            s = t.with_storage(storage)  # type: ignore[arg-type]
            memory[f"{name}_{storage}"] = s.nbytes + s.axes_nbytes
            print(f"  {name:13s} {t.layout.points:8,} points  {storage}  {s.nbytes + s.axes_nbytes:10,} B = {(s.nbytes + s.axes_nbytes) / 1024:9.1f} KiB")
    result["memory_bytes"] = memory

    # ---- lookup ----
    print(f"\nlookup [ns/query], best of 5 (random: {n:,} uniform queries; closed loop: 2 and 20 kN steps at 250 Hz)")
    lookups: dict[str, float] = {}
    for name, t in (("thesis_f64", table), ("thesis_f32", table.with_storage("f32")), ("error_f32", small.with_storage("f32")), ("error_i16", small.with_storage("i16"))):
        sets = {"random": random_queries(n), "closed_loop": closed_loop_queries(t)}
        for qname, q in sets.items():
            row = []
            for mode in ("linear", "nearest"):
                for batched in (False, True):
                    ns = best(lambda: t.time_lookup(q, mode, batched=batched, repeats=1 if not args.quick else 1))  # type: ignore[arg-type]
                    key = f"{name}_{qname}_{mode}_{'batched' if batched else 'single'}"
                    lookups[key] = ns
                    row.append(f"{mode[:3]}/{'batch' if batched else 'single'} {ns:6.1f}")
            print(f"  {name:11s} {qname:11s} " + "  ".join(row))
    result["lookup_ns"] = lookups
    q = random_queries(n)
    scipy = scipy_ns(table, q)
    c_ns = c_export_ns(table.with_storage("f32"), q)
    print(f"  scipy RegularGridInterpolator (thesis, random, batched): {scipy:7.1f} ns/query"
          f"  → Rust batched is {scipy / lookups['thesis_f64_random_linear_batched']:.0f}× faster")
    if c_ns is not None:
        print(f"  C export (thesis f32, random, batched, cc -O2):        {c_ns:7.1f} ns/query")
    result["scipy_rgi_ns"] = scipy
    result["c_export_ns"] = c_ns

    controller = ExplicitMpc(table)
    step_ns = best(lambda: _core.time_controller_steps(controller.rust, 200_000))
    print(f"\ncontroller step (ExplicitMpc, thesis f64, Rust sweep): {step_ns:.1f} ns")
    result["controller_step_ns"] = step_ns
    worst = max(v for k, v in lookups.items() if "random" in k)
    ratio = scipy / worst
    goal_met = ratio >= GOAL_RATIO_VS_SCIPY
    if c_ns is not None:
        rust_f32 = lookups["thesis_f32_random_linear_batched"]
        print(f"C export / Rust on the same lookups (thesis f32, random, linear, batched): {c_ns / rust_f32:.2f}× (information)")
    print(f"goal: scipy RegularGridInterpolator / worst Rust random lookup ({worst:.0f} ns) ≥ {GOAL_RATIO_VS_SCIPY:g}× "
          f"(same run): {ratio:.1f}× → {'pass' if goal_met else 'FAIL'}")
    result["worst_random_lookup_ns"] = worst
    result["ratio_scipy_rgi_over_worst_random"] = ratio
    result["goal_ratio_vs_scipy_rgi"] = GOAL_RATIO_VS_SCIPY
    result["goal_ratio_vs_scipy_rgi_met"] = goal_met
    print(json.dumps(result))


if __name__ == "__main__":
    main()
