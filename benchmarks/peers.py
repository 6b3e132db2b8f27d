"""embcore against CasADi, the compiled peer a user would pick instead, on every workload of the
comparison, in one run.

Rows (each module says exactly what it measures and runs alone too):

* ``peers_reduced``: the control-oriented model (3.22), smooth friction: time–error fronts of
  embcore and of CasADi's JIT-compiled RK4 and CVODES against a scipy Radau reference;
* ``peers_full``: the full-order model (3.6) with smooth friction and the 5 kHz PI current loop,
  the same fronts; and embcore's Karnopp model beside CasADi's smooth one (CasADi has no
  stick–slip counterpart: two models, each against its own reference);
* ``peers_nmpc``: Problem 5.3 by IPOPT, ``sqpmethod`` + ``qrqp`` and fatrop, cold on the 1000
  random states of benchmarks/nmpc.py and warm-started in the 13 kN closed loop, against
  ``nmpc_solve``: time per solve, failures, worse optima;
* ``peers_lookup``: the explicit-MPC table lookup against ``casadi.interpolant`` (linear) on the
  thesis grid.

Ratios are CasADi time / embcore time at equal error (plants) or per solve / per point (> 1:
embcore ahead). The last line printed is one JSON object with every row. Needs
``pip install casadi`` and a C compiler (CasADi's JIT).

Usage (from the repository root)::

    python benchmarks/peers.py            # every row, full size (a few minutes)
    python benchmarks/peers.py --quick    # every row, small (under a minute)
    python benchmarks/peers.py --only nmpc
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
import peers_full  # noqa: E402
import peers_lookup  # noqa: E402
import peers_nmpc  # noqa: E402
import peers_reduced  # noqa: E402

ROWS = ("reduced", "full", "nmpc", "lookup")


def summary(name: str, out: Any) -> list[str]:
    """One line per comparison: what, the two sides, the ratio."""
    if name in ("reduced", "full"):
        return [
            f"{name:8s} at {r['error_N']:6.2f} N RMS: embcore {r['embcore_s'] * 1e3:8.3f} ms, CasADi RK4 {r['casadi_rk4_s'] * 1e3:8.3f} ms, ratio {r['ratio']:6.2f}"
            for r in out["equal_error"]
        ]
    if name == "nmpc":
        return [
            f"nmpc     {r['case']:4s} {r['solver']:34s} embcore {r['embcore_median_us']:7.1f} µs, CasADi {r['casadi_median_us']:8.1f} µs, "
            f"ratio {r['ratio']:6.1f}, CasADi fails {r['casadi_failures']}, worse optima {r['worse']}, better {r['better']}"
            for r in out if "note" not in r
        ]
    return [
        f"lookup   {r['case']:10s} {r['casadi']:26s} embcore {r['embcore_ns']:7.1f} ns, CasADi {r['casadi_ns']:8.1f} ns, ratio {r['ratio']:6.1f}"
        + ("" if r["agree"] else "  (CasADi's values wrong: not a comparison)")
        for r in out if "note" not in r
    ]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="every row, small")
    parser.add_argument("--only", choices=ROWS, action="append", help="run only these rows (repeatable)")
    args = parser.parse_args()
    start, results = time.perf_counter(), {}
    for name in args.only or ROWS:
        if name == "reduced":
            results[name] = peers_reduced.reduced_rows(args.quick)
            peers_reduced.print_front_table("control-oriented model (3.22), smooth friction", results[name])
        elif name == "full":
            results[name] = peers_full.full_rows(args.quick)
            peers_reduced.print_front_table("full-order model (3.6), smooth friction, 5 kHz PI current loop", results[name])
        elif name == "nmpc":
            results[name] = peers_nmpc.nmpc_rows(args.quick)
        else:
            results[name] = peers_lookup.lookup_rows(args.quick)
    print(f"\nembcore against CasADi ({time.perf_counter() - start:.0f} s):")
    for name, out in results.items():
        for line in summary(name, out):
            print("  " + line)
    print(json.dumps({"benchmark": "peers", "quick": args.quick, "seconds": time.perf_counter() - start, "rows": results}, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
