"""Two builds of embcore side by side: each benchmark run alternately on an old and a new build in
one session (old, new, old, new, …), and every timing figure of its last-line JSON compared.

Usage (from the repository root)::

    # the old build: a checkout of the old commit (for its benchmark scripts) and its wheel unpacked
    git worktree add /tmp/old <commit>
    (cd /tmp/old && maturin build --release -o /tmp/old-wheel)
    python -m zipfile -e /tmp/old-wheel/*.whl /tmp/old-pkg
    maturin develop --release   # the new build, in this environment
    python benchmarks/compare_builds.py --old-checkout /tmp/old --old-package /tmp/old-pkg

Each side runs its own copy of the benchmark script (module paths may differ between the
commits) with the same arguments. Times (keys ending in ``_ns``, ``_us``, ``_ms``, ``_s``) are
compared as new/old, rates (``realtime``, ``per_s``, ``ratio``, ``speedup``) as old/new, so that
every printed factor is "new cost / old cost": below 1 the new build is faster. The factor of a
figure is the geometric mean over the rounds; the last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: Benchmarks and the arguments that keep each to a minute or two.
BENCHMARKS = {
    "plant": ["--quick"],
    "control": ["--quick"],
    "nmpc": ["--states", "300"],
    "empc_table": ["--quick"],
    "judder": ["--quick"],
    "scale": ["--quick"],
}

TIME = re.compile(r"(_ns|_us|_ms|_s)($|\.|_\d)|wall_s")
RATE = re.compile(r"realtime_factor|per_s|ratio_vs|speedup")
#: Figures that are not embcore's cost: the baselines each script measures beside it, simulated
#: durations and results.
BASELINE = re.compile(r"scipy|python|numpy|reference|lmi|rms_error|goal|rise|sim_time|error|diff|cpu_per_wall|steps\.")


def last_json(text: str) -> dict:
    """The last line of ``text`` that parses as a JSON object."""
    for line in reversed(text.strip().splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    raise ValueError("no JSON line in the benchmark's output")


def flatten(values: dict, prefix: str = "") -> dict[str, float]:
    """Nested JSON as ``a.b.c`` → number (booleans and strings dropped)."""
    out: dict[str, float] = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        elif isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            out[name] = float(value)
    return out


def run(script_root: Path, package: Path | None, name: str, arguments: list[str]) -> dict[str, float]:
    """One run of ``benchmarks/<name>.py`` from ``script_root``, with ``package`` first on the path."""
    env = dict(os.environ)
    if package is not None:
        env["PYTHONPATH"] = str(package)
    done = subprocess.run(
        [sys.executable, str(script_root / "benchmarks" / f"{name}.py"), *arguments],
        cwd=script_root, env=env, capture_output=True, text=True, timeout=3600,
    )  # fmt: skip
    if done.returncode != 0:
        raise RuntimeError(f"{name} on {script_root} failed:\n{done.stderr[-2000:]}")
    return flatten(last_json(done.stdout))


def cost_factors(old: list[dict[str, float]], new: list[dict[str, float]]) -> dict[str, float]:
    """New cost / old cost of every embcore timing figure, geometric mean over the rounds."""
    factors: dict[str, float] = {}
    for key in old[0]:
        if BASELINE.search(key) or not all(key in o and key in n for o, n in zip(old, new)):
            continue
        pairs = [(o[key], n[key]) for o, n in zip(old, new)]
        if any(a <= 0 or b <= 0 for a, b in pairs):
            continue
        if RATE.search(key):
            ratios = [a / b for a, b in pairs]
        elif TIME.search(key):
            ratios = [b / a for a, b in pairs]
        else:
            continue
        factors[key] = math.exp(sum(map(math.log, ratios)) / len(ratios))
    return factors


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old-checkout", type=Path, required=True, help="checkout of the old commit (its benchmarks/)")
    parser.add_argument("--old-package", type=Path, required=True, help="folder holding the old build's embcore package")
    parser.add_argument("--rounds", type=int, default=2, help="old/new pairs per benchmark")
    parser.add_argument("benchmarks", nargs="*", default=list(BENCHMARKS), help=f"default: {' '.join(BENCHMARKS)}")
    args = parser.parse_args()
    unknown = sorted(set(args.benchmarks) - set(BENCHMARKS))
    if unknown:
        parser.error(f"unknown benchmark(s) {', '.join(unknown)}; allowed: {', '.join(BENCHMARKS)}")
    summary: dict[str, dict[str, float]] = {}
    for name in args.benchmarks:
        old, new = [], []
        for _ in range(args.rounds):
            old.append(run(args.old_checkout, args.old_package, name, BENCHMARKS[name]))
            new.append(run(ROOT, None, name, BENCHMARKS[name]))
        factors = cost_factors(old, new)
        summary[name] = factors
        print(f"{name}: new cost / old cost ({args.rounds} rounds, geometric mean)")
        for key, factor in factors.items():
            print(f"  {factor:6.3f}  {key}")
    worst = max((f, f"{n}: {k}") for n, fs in summary.items() for k, f in fs.items())
    print(f"worst: {worst[0]:.3f} ({worst[1]})")
    print(json.dumps({"benchmark": "compare_builds", "rounds": args.rounds, "worst": worst[0], "factors": summary}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
