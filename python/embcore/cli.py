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


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``embcore`` command."""
    parser = argparse.ArgumentParser(prog="embcore", description=__doc__)
    parser.add_argument("--version", action="version", version=f"embcore {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    demo = commands.add_parser("demo", help="run an open-loop clamp/hold/release manoeuvre and summarise it")
    demo.add_argument("--parquet", type=Path, default=None, help="also write the trajectory to this parquet file")
    demo.set_defaults(handler=_demo)
    args = parser.parse_args(argv)
    return int(args.handler(args))


if __name__ == "__main__":
    sys.exit(main())
