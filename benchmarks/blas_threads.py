"""The OEM's least-squares solves with one BLAS thread against the BLAS's own thread count.

``embcore.ident.oem`` runs each ``scipy.optimize.least_squares`` solve under
``threadpoolctl.threadpool_limits(1, "blas")``: its SVDs are small (a few thousand rows, ten
columns), and a threaded OpenBLAS spins its threads, which costs most when the other cores are
busy. The baseline, measured in the same run, is the same fit with that limit replaced by a no-op
(the BLAS's default thread count, as before the change). The workload is
``compare_structures`` on two training records and one validation record of the 0.3 s design
(press-table stiffness against the thesis' cubic), the case where the fit was slowest.

Usage (from the repository root)::

    python benchmarks/blas_threads.py            # 3 alternating rounds
    python benchmarks/blas_threads.py --load     # with a busy-looping process on another core

The last line is one JSON object.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import multiprocessing
import time
from collections.abc import Iterator
from unittest import mock

import numpy as np

from embcore import Params, Stiffness
from embcore.ident import compare_structures, design_experiment, run_experiment
from embcore.ident.experiment import designed_force


def _spin() -> None:
    while True:
        pass


@contextlib.contextmanager
def _default_threads(*_: object, **__: object) -> Iterator[None]:
    yield


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--load", action="store_true", help="keep another core busy while timing")
    args = parser.parse_args()
    angle = np.linspace(0.0, 36.0, 10)
    truth = Params.optimised().replace(stiffness=Stiffness.table(angle, 20e3 * (angle / 26.0) ** 2.5))
    guess = Params.nominal().replace(stiffness=Stiffness.table(angle, Params.nominal().clamp_force(angle)))
    design = design_experiment(guess, 0.3, seed=0, starts=1, max_iterations=20, candidates=16)
    records = [run_experiment(truth, designed_force(design, guess), seed=s) for s in (0, 1, 2)]

    def fit() -> tuple[float, str]:
        start = time.perf_counter()
        result = compare_structures(records[:2], {"table": guess, "cubic": Params.nominal()}, validation=[records[2]],
                                    estimate_initial_state=False, progress=False)  # fmt: skip
        return time.perf_counter() - start, result.best.name

    load = multiprocessing.Process(target=_spin, daemon=True) if args.load else None
    if load is not None:
        load.start()
    one, default = [], []
    try:
        for _ in range(args.rounds):
            with mock.patch("embcore.ident.oem.threadpool_limits", _default_threads):
                default.append(fit())
            one.append(fit())
    finally:
        if load is not None:
            load.terminate()
    best_default, best_one = min(t for t, _ in default), min(t for t, _ in one)
    print(f"compare_structures, 2 training records, load {'on' if args.load else 'off'}: "
          f"default BLAS threads {best_default:.2f} s (best of {args.rounds}), one BLAS thread {best_one:.2f} s: "
          f"{best_default / best_one:.2f}x; same ranking: {all(n == 'table' for _, n in one + default)}")  # fmt: skip
    print(json.dumps({
        "benchmark": "blas_threads", "load": args.load, "rounds": args.rounds,
        "default_threads_s": [t for t, _ in default], "one_thread_s": [t for t, _ in one],
        "speedup": best_default / best_one, "same_ranking": all(n == "table" for _, n in one + default),
    }))  # fmt: skip


if __name__ == "__main__":
    main()
