"""embcore's explicit-MPC table lookup against ``casadi.interpolant(..., "linear", ...)``: the
table-lookup row of the peers comparison (benchmarks/peers.py holds the plant row).

What it measures
----------------
One table on the thesis grid (``thesis_layout()``: 31 × 34 × 23 × 26 = 630,292 uniform points,
f64), filled as in benchmarks/empc_table.py by ``ProportionalLaw(load_gain=N)`` built in Rust, or
with ``--nmpc`` by ``build_nmpc_table`` (the NMPC itself, a minute or two on 2 cores; the values do
not change the lookup's cost). CasADi's linear interpolant gets the same knots and the same values
(Fortran order) and ``lookup_mode="exact"`` on every axis (floored division, valid for uniform
grids and faster here than its default linear scan or bisection). Both interpolate multilinearly
on the query's cell, so they must agree to rounding inside the grid; outside it embcore clamps to
the edges and CasADi extrapolates (checked on queries 10 % beyond every edge, also clamped first).

Queries: ``--points`` uniform random rows (Fcl_r, Fcl, ω, Tm(k−1)) inside the grid, seed 0, as in
empc_table.py. Rows (ns per point, best of ``repeats`` passes, wall clock around the Python call):

* **vectorised**: ``Table.lookup(q)`` on the (n, 4) array, one call, against CasADi on the 4 × n
  matrix through ``F.map(n)`` (the serial map; the lookup is single-threaded on both sides), the
  same map JIT-compiled with ``-O3``, and the interpolant's own ``batch_x = n`` option;
* **per point**: one Python call per query, ``Table.lookup(q[i])`` against ``F(q[i])``.

embcore is timed just before and just after CasADi (the faster counts: load drift shows on both).
``max |diff|`` is against embcore's lookup of the same queries; a row whose values disagree by more
than 1e-9 N·m is marked WRONG (its time says nothing). Ratio = CasADi / embcore (> 1: embcore
faster). Also printed: embcore's own in-Rust cost (``Table.time_lookup``, no Python). The last line
is one JSON object.

Usage: ``python benchmarks/peers_lookup.py [--quick] [--nmpc]`` (quick: 20,000 points, 3 repeats).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

import embcore
from embcore.control import MpcSettings, build_nmpc_table
from embcore.control.mpc import ProportionalLaw, Table, build_table, thesis_layout
from peers_common import best

P = embcore.Params.optimised()
F64 = NDArray[np.float64]


def thesis_table(nmpc: bool) -> Table:
    if nmpc:
        return build_nmpc_table(P, MpcSettings(), layout=thesis_layout(), progress=False)
    return build_table(thesis_layout(), ProportionalLaw(load_gain=P.N), progress=False)


def random_queries(n: int, seed: int = 0, beyond: float = 0.0) -> F64:
    """Uniform queries over the thesis grid (the ranges of empc_table.py), widened by `beyond`."""
    rng = np.random.default_rng(seed)
    ranges = [(0.0, 30e3), (0.0, 33e3), (-330.0, 330.0), (-3.0, 3.0)]
    return np.column_stack([rng.uniform(lo - beyond * (hi - lo), hi + beyond * (hi - lo), n) for lo, hi in ranges])


def lookup_rows(quick: bool, nmpc: bool = False, points: int | None = None) -> list[dict[str, Any]]:
    """Vectorised and per-point rows: ns per point on both sides, ratio, max |diff|, agreement."""
    n = points or (20_000 if quick else 100_000)
    per_point, repeats = (2_000, 3) if quick else (20_000, 5)
    start = time.perf_counter()
    table = thesis_table(nmpc and not quick)
    build_s = time.perf_counter() - start
    knots = [list(map(float, a.knots)) for a in table.layout.axes]
    flat = np.ascontiguousarray(table.values).ravel(order="F")  # CasADi: the first axis fastest
    exact = {"lookup_mode": ["exact"] * 4}  # index by floored division: valid on the uniform thesis grid, the fastest
    interp = ca.interpolant("table", "linear", knots, flat, exact)
    q = np.ascontiguousarray(random_queries(n))
    qt = np.ascontiguousarray(q.T)
    table.lookup(q)  # warm-up (CasADi's is the first of its repeats)
    t_ours, ours = best(lambda: table.lookup(q), repeats)
    casadi_runs: dict[str, Callable[[], F64]] = {}
    mapped = interp.map(n)
    casadi_runs["F.map(n)"] = lambda: np.array(mapped(qt)).ravel()
    batch = ca.interpolant("table_batch", "linear", knots, flat, {**exact, "batch_x": n})
    casadi_runs["interpolant batch_x = n"] = lambda: np.array(batch(qt)).ravel()
    cwd = os.getcwd()
    jit: Any = None  # the JIT-compiled map, when a C compiler exists
    with tempfile.TemporaryDirectory() as d:  # CasADi's JIT writes into the working directory
        if shutil.which("cc") is not None:
            os.chdir(d)
            try:
                x = ca.MX.sym("x", 4, n)
                jit = ca.Function("jit_map", [x], [mapped(x)], {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O3"]}})
            finally:
                os.chdir(cwd)
            casadi_runs["F.map(n), JIT -O3"] = lambda: np.array(jit(qt)).ravel()
        theirs = [(name, *best(run, repeats)) for name, run in casadi_runs.items()]
        casadi_runs.clear()
        jit = None  # unload the JIT library before its directory goes
    t_ours = min(t_ours, best(lambda: table.lookup(q), repeats)[0])
    in_rust = {mode: min(table.time_lookup(q, "linear", batched=mode == "batched", repeats=1) for _ in range(repeats)) for mode in ("batched", "single")}
    rows = [_row("vectorised", name, t_ours / n, t / n, values, ours, n) for name, t, values in theirs]
    m, r = min(per_point, n), max(1, repeats - 2)
    one = lambda: np.array([table.lookup(q[i])[0] for i in range(m)])
    t_one, ours_one = best(one, r)
    t_cas, cas_one = best(lambda: np.array([float(interp(q[i])) for i in range(m)]), r)
    rows.append(_row("per point", "F(q[i])", min(t_one, best(one, r)[0]) / m, t_cas / m, cas_one, ours_one, m))
    # Outside the grid: embcore clamps, CasADi's linear interpolant extrapolates.
    out = random_queries(n, seed=1, beyond=0.1)
    lo, hi = np.array([k[0] for k in knots]), np.array([k[-1] for k in knots])
    e_out = table.lookup(out)
    extrapolated = np.array(mapped(np.ascontiguousarray(out.T))).ravel()
    clamped = np.array(mapped(np.ascontiguousarray(np.clip(out, lo, hi).T))).ravel()
    rows.append({
        "note": "outside the grid (10 % beyond every edge): max |embcore − CasADi| "
                f"{np.max(np.abs(e_out - extrapolated)):.3g} N·m as called (CasADi extrapolates), "
                f"{np.max(np.abs(e_out - clamped)):.3g} N·m with the queries clamped first",
    })
    rows.append({
        "note": f"table {'NMPC' if nmpc and not quick else 'ProportionalLaw'} on the thesis grid, built in {build_s:.2f} s; "
                f"embcore in Rust (Table.time_lookup, no Python, best of {repeats}): batched {in_rust['batched']:.1f} ns, single {in_rust['single']:.1f} ns per point",
    })
    return rows


def _row(case: str, casadi: str, ours_s: float, theirs_s: float, theirs: F64, ours: F64, n: int) -> dict[str, Any]:
    diff = float(np.max(np.abs(theirs - ours)))
    return {
        "case": case, "casadi": casadi, "points": n, "embcore_ns": ours_s * 1e9, "casadi_ns": theirs_s * 1e9,
        "ratio": theirs_s / ours_s, "max_abs_diff": diff, "agree": diff <= 1e-9,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="20,000 points, 3 repeats")
    parser.add_argument("--nmpc", action="store_true", help="fill the table with the NMPC (not in --quick)")
    parser.add_argument("--points", type=int, default=None)
    args = parser.parse_args()
    start = time.perf_counter()
    rows = lookup_rows(args.quick, args.nmpc, args.points)
    print(f"thesis-grid table lookup (multilinear), embcore from {embcore.__file__}; load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'case':10s} {'CasADi call':26s} {'points':>7s} {'embcore ns':>10s} {'CasADi ns':>10s} {'ratio':>7s} {'max |diff| N·m':>15s}")
    for r in rows:
        if "note" in r:
            print(f"  note: {r['note']}")
            continue
        flag = "" if r["agree"] else "  WRONG: values disagree"
        print(f"{r['case']:10s} {r['casadi']:26s} {r['points']:7d} {r['embcore_ns']:10.1f} {r['casadi_ns']:10.1f} "
              f"{r['ratio']:7.1f} {r['max_abs_diff']:15.3g}{flag}")
    print(json.dumps({"benchmark": "peers_lookup", "quick": args.quick, "seconds": time.perf_counter() - start, "rows": rows}))


if __name__ == "__main__":
    main()
