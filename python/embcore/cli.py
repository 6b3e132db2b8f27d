"""The ``embcore`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from embcore import __version__


def _demo(args: argparse.Namespace) -> int:
    from embcore.demo import clamp_hold_release

    result, summary = clamp_hold_release()
    print("embcore demo: open-loop clamp / hold / release on the full-order EMB model (Table 4.3)")
    for line in summary.lines():
        print("  " + line)
    if args.parquet is not None:
        args.parquet.parent.mkdir(parents=True, exist_ok=True)
        result.to_polars().write_parquet(args.parquet)
        print(f"  trajectory written to {args.parquet}")
    return 0


def _run(args: argparse.Namespace) -> int:
    from embcore.run import run_demo

    runs, wall = run_demo()
    print("embcore run: closed-loop NTOC demo on the full-order EMB (Table 4.3, force loop 1 kHz)")
    for run in runs:
        print("  " + run.line())
    simulated = sum(float(r.result.time[-1]) for r in runs)
    print(f"  simulated {simulated:.1f} s in {wall:.2f} s of wall time")
    if args.parquet is not None:
        import polars as pl

        args.parquet.parent.mkdir(parents=True, exist_ok=True)
        frames = [r.result.to_polars().with_columns(pl.lit(r.name).alias("run")) for r in runs]
        pl.concat(frames).write_parquet(args.parquet)
        print(f"  trajectories written to {args.parquet}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    import json

    from embcore.reproduce import REGISTRY, reproduce
    from embcore.reproduce import ch5, ch5_bandwidth, ch5_time_optimal  # noqa: F401

    ids = sorted(REGISTRY) if args.id == "all" else [args.id]
    results = [reproduce(i, args.out, quick=args.quick) for i in ids]
    if args.json:
        payload = results[0].to_dict() if len(results) == 1 else {"id": "all", "reproductions": [r.to_dict() for r in results]}
        print(json.dumps(payload, default=float))
    else:
        for r in results:
            print(r.markdown())
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``embcore`` command."""
    parser = argparse.ArgumentParser(prog="embcore", description=__doc__)
    parser.add_argument("--version", action="version", version=f"embcore {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    demo = commands.add_parser("demo", help="run an open-loop clamp/hold/release manoeuvre and summarise it")
    demo.add_argument("--parquet", type=Path, default=None, help="also write the trajectory to this parquet file")
    demo.set_defaults(handler=_demo)
    run = commands.add_parser("run", help="run the built-in closed-loop NTOC demo and print its metrics")
    run.add_argument("--parquet", type=Path, default=None, help="also write the trajectories to this parquet file")
    run.set_defaults(handler=_run)
    rep = commands.add_parser("reproduce", help="regenerate a thesis figure or table (e.g. fig5.10, table5.2, all)")
    rep.add_argument("id", help="reproduction id, or 'all'")
    rep.add_argument("--json", action="store_true", help="print the numbers as one JSON object")
    rep.add_argument("--quick", action="store_true", help="smaller sweeps (for CI)")
    rep.add_argument("--out", type=Path, default=Path("logs/report"), help="report folder (default logs/report)")
    rep.set_defaults(handler=_reproduce)
    args = parser.parse_args(argv)
    return int(args.handler(args))


if __name__ == "__main__":
    sys.exit(main())
