"""Compare two ``embcore reproduce all --quick --json`` outputs item by item.

Usage::

    embcore reproduce all --quick --json --out /tmp/report > after.json
    python tests/regression/compare_reproductions.py tests/regression/reproduce_quick_64c6e23.json after.json

Every item must have the same ``ours`` value (numbers to ``--rtol``, 1e-9 relative by default;
strings and ``null`` exactly) and the same ``pass``, except wall-time items (timings, throughput
and the ratios built from them), which are listed but not compared. Items present on one side
only are errors. Exits 1 on any difference.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

# Items whose value is a wall-clock measurement or a ratio of such (they change run to run).
WALL_TIME = re.compile(
    r"computation time|solve time|seconds per fit|\[ms\]|\[ns\]|\[µs\]|cost per step|share of the 1 ms period"
    r"|/ no controller|faster than real time|real-time factor|wall",
)


def items(payload: dict) -> dict[tuple[str, str], dict]:
    """(reproduction id, item name) → item, for every item of an ``all --json`` payload."""
    out: dict[tuple[str, str], dict] = {}
    for reproduction in payload["reproductions"]:
        for item in reproduction["items"]:
            out[(reproduction["id"], item["name"])] = item
    return out


def same(a: object, b: object, rtol: float) -> bool:
    """Numbers equal to ``rtol`` relative (NaN equals NaN); anything else exactly."""
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return a == b or abs(a - b) <= rtol * max(abs(a), abs(b))
    return a == b


def compare(before: dict, after: dict, rtol: float) -> list[str]:
    """Every difference between the two payloads, one line each."""
    a, b = items(before), items(after)
    problems = [f"only before: {k}" for k in a.keys() - b.keys()]
    problems += [f"only after: {k}" for k in b.keys() - a.keys()]
    for key in sorted(a.keys() & b.keys()):
        if WALL_TIME.search(key[1]):
            continue
        x, y = a[key], b[key]
        if not same(x["ours"], y["ours"], rtol):
            problems.append(f"{key}: ours {x['ours']!r} → {y['ours']!r}")
        if x["pass"] != y["pass"]:
            problems.append(f"{key}: pass {x['pass']!r} → {y['pass']!r}")
    return problems


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--rtol", type=float, default=1e-9)
    args = parser.parse_args()
    before, after = (json.loads(p.read_text()) for p in (args.before, args.after))
    problems = compare(before, after, args.rtol)
    total = len(items(before))
    skipped = sum(1 for k in items(before) if WALL_TIME.search(k[1]))
    print(f"{total} items, {skipped} wall-time items not compared, {len(problems)} differences")
    for line in problems:
        print("  " + line)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
