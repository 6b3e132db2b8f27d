"""Logging benchmark: the cost of streaming a long closed-loop run to MCAP, and reading it back.

What it measures
----------------
One hour of simulated closed loop (full-order plant, current loop 5 kHz, force loop 1 kHz,
scheduled-layer NTOC on clamp/release cycles every 10 s), each case in its own subprocess:

* wall time **with** all channels logged at 1 kHz and at 5 kHz (``embcore.run.run_scenario``;
  the MCAP writer's thread encodes, compresses and writes while the simulation runs) and, as the
  baseline, **without** logging at the same record rate (the same rows still reach Python, so
  the difference is the cost of the log); each the best of ``--repeat`` runs, the logged and
  unlogged runs alternating;
* the ratio logged / unlogged, the file size, and the peak RSS of the process
  (``resource.getrusage``: ``ru_maxrss``);
* ``embcore.read_log`` of each log: wall time and throughput in samples/s (one sample = one
  channel value; 11 channels).

Goals of the issue: logging ≤ 1.5× the unlogged run, peak RSS < 300 MB, read ≥ 50 M samples/s.
Printed as pass/FAIL; nothing asserted. ``--quick`` simulates 60 s instead of an hour.
The last line printed is one JSON object.
"""

from __future__ import annotations

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"

import argparse
import json
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

CASE = textwrap.dedent("""
    import json, resource, sys, time
    from embcore.run import run_scenario
    from embcore.scenario import Scenario
    duration, rate, path = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
    log = path != ""
    times = [0.0]
    values = [1000.0]
    for k in range(int(duration // 10) + 1):
        t = 10.0 * k
        times += [t + 0.001, t + 5.0, t + 5.001, t + 10.0]
        values += [20000.0 if k % 2 else 8000.0, 20000.0 if k % 2 else 8000.0, 1000.0, 1000.0]
    scenario = Scenario.from_dict({
        "name": "bench", "duration": duration,
        "controller": {"kind": "ntoc", "boundary_layer": "scheduled"},
        "reference": {"kind": "piecewise", "times": times, "values": values},
        "log": {"rate": rate},
    })
    start = time.perf_counter()
    run_scenario(scenario, log_path=__import__("pathlib").Path(path) if log else None, log=log, progress=False)
    wall = time.perf_counter() - start
    print(json.dumps({"wall": wall, "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
""")

READ = textwrap.dedent("""
    import json, sys, time, warnings
    import polars, embcore
    start = time.perf_counter()
    frame = embcore.read_log(sys.argv[1])
    wall = time.perf_counter() - start
    print(json.dumps({"wall": wall, "samples": frame.height * frame.width}))
""")


def _child(code: str, *args: str) -> dict[str, float]:
    done = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="60 s simulated instead of 3600 s")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each case; the best is kept (default 3)")
    args = parser.parse_args()
    duration = 60.0 if args.quick else 3600.0
    with tempfile.TemporaryDirectory() as folder:
        rows = []
        for rate in (1000.0, 5000.0):
            path = str(Path(folder) / f"bench-{rate:.0f}.mcap")
            bases, logs = [], []
            for _ in range(args.repeat):
                bases.append(_child(CASE, str(duration), str(rate), ""))
                Path(path).unlink(missing_ok=True)
                logs.append(_child(CASE, str(duration), str(rate), path))
            base = min(bases, key=lambda r: r["wall"])
            logged = min(logs, key=lambda r: r["wall"])
            read = _child(READ, path)
            rows.append((rate, base, logged, os.path.getsize(path), read))
    print(f"Logging benchmark: {duration:g} s simulated, full-order plant, current loop 5 kHz, force loop 1 kHz")
    out: dict[str, object] = {"benchmark": "logging", "quick": args.quick, "simulated_s": duration}
    goals = True
    for rate, base, logged, size, read in rows:
        ratio = logged["wall"] / base["wall"]
        throughput = read["samples"] / read["wall"]
        ok = ratio <= 1.5 and logged["rss_mb"] < 300 and throughput >= 50e6
        goals &= ok
        print(f"  {rate:4.0f} Hz unlogged             wall {base['wall']:8.2f} s   peak RSS {base['rss_mb']:6.0f} MB   "
              f"real time {duration / base['wall']:6.0f}x")
        print(f"  {rate:4.0f} Hz logged               wall {logged['wall']:8.2f} s   peak RSS {logged['rss_mb']:6.0f} MB "
              f"({'pass' if logged['rss_mb'] < 300 else 'FAIL'})   ratio {ratio:4.2f}x ({'pass' if ratio <= 1.5 else 'FAIL'})   "
              f"file {size / 1e6:7.1f} MB")
        print(f"  {rate:4.0f} Hz read_log             wall {read['wall']:8.2f} s   {read['samples'] / 1e6:8.1f} M samples   "
              f"{throughput / 1e6:6.1f} M samples/s ({'pass' if throughput >= 50e6 else 'FAIL'})")
        key = f"{rate:.0f}hz"
        out.update({f"unlogged_wall_s_{key}": round(base["wall"], 3), f"logged_wall_s_{key}": round(logged["wall"], 3),
                    f"ratio_vs_unlogged_{key}": round(ratio, 3), f"peak_rss_mb_{key}": round(logged["rss_mb"], 1),
                    f"file_mb_{key}": round(size / 1e6, 2), f"read_msamples_per_s_{key}": round(throughput / 1e6, 1)})
    out["goals_met"] = bool(goals)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
