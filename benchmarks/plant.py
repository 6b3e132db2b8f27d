"""Plant benchmark: the Rust full-order EMB integrator against scipy's Radau.

What it measures
----------------
For torque profiles sampled every ``dt = 1 ms`` (see ``benchmarks/profiles.py``):

* the wall time of ``embcore.simulate_open_loop(..., model="full", friction="karnopp")``
  (integrator="auto": explicit RK4 on the non-stiff Karnopp slip phases, L-stable SDIRK3 elsewhere,
  one step per 200 µs current-loop period), best of ``--repeats`` runs;
* the wall time of ``embcore.validation.simulate_full_order_scipy`` on the same equations
  (``solve_ivp(method="Radau")``, one call per period, Karnopp stick/slip by terminal events)
  at a tolerance whose accuracy is comparable to ours;
* their ratio (scipy / ours) and our real-time factor (simulated s / wall s; printed as
  information: an absolute figure of this machine, not judged).

The scipy tolerance is chosen, not assumed: on the 1 s ``clamp_release_cycle`` the RMS
clamp-force error of ours and of Radau at a ladder of tolerances is measured against a tight
Radau reference (rtol=1e-10, atol=1e-12), and the loosest (cheapest) tolerance whose error is
still no larger than ours is used for every timed scipy run.

Two profiles are timed: ``clamp_release_cycle`` (bang-bang, the motor slips almost all the
time: the worst case for our integrator) and ``clamp_hold_cycle`` (the brake is held
self-locked for most of each 1 s cycle: stick phases dominate).

Goals, both ratios against scipy Radau at the chosen tolerance, measured in the same run (the
baseline), printed beside each value as pass/FAIL; nothing is asserted:

* ``GOAL_RATIO``: ≥ 1000× faster than scipy Radau (the issue's ratio goal);
* ``GOAL_REALTIME_RATIO``: ≥ 6500× faster than scipy Radau, the issue's "≥ 2000× real time on
  one core" expressed against the same baseline. On the reference run recorded in
  benchmarks/README.md (2026-12-18) scipy Radau took 3.13 s per simulated second (1 s case) and
  3.25 s (10 s case), so 2000× real time (0.5 ms per simulated second) was 6260× and 6490× that
  baseline; the goal takes the stricter figure, rounded up. The real-time factor itself moves
  with the machine and is no longer judged.

In the JSON both verdicts refer to the worst-case profile (``clamp_release_cycle``).

Usage (from the repository root)::

    python benchmarks/plant.py            # 1 s and 10 s cases (under a minute)
    python benchmarks/plant.py --quick    # 1 s cases only (smoke test, about 25 s)

The last line printed is one JSON object with the headline figures.
"""

from __future__ import annotations

import os

# One core: keep scipy's BLAS from spawning threads that steal the core the timing runs on.
# Must happen before numpy is imported.
os.environ["OPENBLAS_NUM_THREADS"] = "1"
os.environ["OMP_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import importlib.metadata  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, Final, TypeVar  # noqa: E402

import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

import embcore  # noqa: E402
from embcore.validation import simulate_full_order_scipy  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from profiles import clamp_hold_cycle, clamp_release_cycle  # noqa: E402

FloatArray = NDArray[np.float64]
T = TypeVar("T")

#: Torque sample time [s].
DT = 1e-3
#: Friction model timed (the default of the simulation).
FRICTION: Final = "karnopp"
#: Tolerances of the scipy reference the errors are measured against.
TIGHT = (1e-10, 1e-12)
#: Candidate (rtol, atol) for the timed scipy runs, tightest first.
LADDER = ((1e-6, 1e-9), (1e-5, 1e-8), (1e-4, 1e-7), (1e-3, 1e-6))
#: Goals, as scipy Radau wall time / ours in the same run: the issue's ratio goal, and its
#: "≥ 2000× real time" at the reference run's scipy speed (3.13–3.25 s per simulated second,
#: benchmarks/README.md, 2026-12-18: 6260–6490×, rounded up).
GOAL_RATIO = 1000.0
GOAL_REALTIME_RATIO = 6500.0

PROFILES: dict[str, Callable[[float, float], FloatArray]] = {
    "clamp_release_cycle": clamp_release_cycle,
    "clamp_hold_cycle": clamp_hold_cycle,
}


@dataclass(frozen=True)
class Timing:
    """One timed case.

    Attributes
    ----------
    profile : str
        Name of the torque profile.
    duration : float
        Simulated time [s].
    ours : float
        Best wall time of the Rust integrator [s].
    scipy : float or None
        Wall time of scipy Radau at the chosen tolerance [s], if it was run.
    stuck : float
        Fraction of samples in which the motor is stuck (ω = 0) in our trajectory.
    """

    profile: str
    duration: float
    ours: float
    scipy: float | None
    stuck: float

    @property
    def ratio(self) -> float | None:
        """scipy wall time / ours."""
        return None if self.scipy is None else self.scipy / self.ours

    @property
    def realtime(self) -> float:
        """Simulated seconds per wall second of ours."""
        return self.duration / self.ours


def best_time(run: Callable[[], T], repeats: int) -> tuple[float, T]:
    """Best wall time of ``repeats`` calls of ``run`` (``time.perf_counter``) and its last result.

    Parameters
    ----------
    run : callable
        The work to time, without arguments.
    repeats : int
        Number of timed calls (at least 1).

    Returns
    -------
    seconds : float
        Shortest wall time [s].
    result
        What the last call returned.
    """
    best = float("inf")
    result: T | None = None
    for _ in range(max(1, repeats)):
        start = time.perf_counter()
        result = run()
        best = min(best, time.perf_counter() - start)
    assert result is not None
    return best, result


def rms(a: FloatArray, b: FloatArray) -> float:
    """Root-mean-square difference of two equally long arrays."""
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def run_ours(params: embcore.Params, torque: FloatArray, substeps: int = 1) -> embcore.OpenLoopResult:
    """Our full-order simulation of ``torque`` (Karnopp friction)."""
    return embcore.simulate_open_loop(params, torque, DT, "full", friction=FRICTION, substeps=substeps)


def run_scipy(params: embcore.Params, torque: FloatArray, tol: tuple[float, float]) -> dict[str, FloatArray]:
    """The scipy Radau reference of ``torque`` (Karnopp friction) at ``tol = (rtol, atol)``."""
    return simulate_full_order_scipy(
        params, torque, DT, friction=FRICTION, method="Radau", rtol=tol[0], atol=tol[1]
    )


@dataclass(frozen=True)
class Accuracy:
    """RMS clamp-force errors [N] against the tight reference, and the chosen scipy tolerance.

    Attributes
    ----------
    ours : float
        Error of our integrator (substeps=1).
    ladder : list of (rtol, atol, error [N], wall time [s])
        One row per scipy tolerance tried.
    chosen : int
        Index in ``ladder`` of the tolerance used for the timed runs.
    reference_time : float
        Wall time of the tight reference run [s].
    """

    ours: float
    ladder: list[tuple[float, float, float, float]]
    chosen: int
    reference_time: float

    @property
    def tolerance(self) -> tuple[float, float]:
        """The chosen (rtol, atol)."""
        rtol, atol, _, _ = self.ladder[self.chosen]
        return rtol, atol

    @property
    def scipy(self) -> float:
        """Error of scipy at the chosen tolerance [N]."""
        return self.ladder[self.chosen][2]


def measure_accuracy(params: embcore.Params, torque: FloatArray) -> Accuracy:
    """Measure the errors of ours and of the scipy ladder; choose the scipy tolerance.

    The choice is the loosest tolerance whose error does not exceed ours (comparable accuracy
    at the lowest scipy cost); if every tolerance is less accurate than ours, the tightest.
    """
    start = time.perf_counter()
    reference = run_scipy(params, torque, TIGHT)["clamp_force"]
    reference_time = time.perf_counter() - start
    ours = rms(run_ours(params, torque).clamp_force, reference)
    ladder = []
    for tol in LADDER:
        start = time.perf_counter()
        result = run_scipy(params, torque, tol)
        seconds = time.perf_counter() - start
        ladder.append((tol[0], tol[1], rms(result["clamp_force"], reference), seconds))
    good = [i for i, (_, _, error, _) in enumerate(ladder) if error <= ours]
    return Accuracy(ours, ladder, good[-1] if good else 0, reference_time)


def time_case(
    params: embcore.Params,
    profile: str,
    duration: float,
    repeats: int,
    tol: tuple[float, float] | None,
    earlier_scipy: float | None = None,
) -> Timing:
    """Time one case.

    Parameters
    ----------
    params : Params
    profile : str
        Key of :data:`PROFILES`.
    duration : float
        Simulated time [s].
    repeats : int
        Timed runs of ours; the best is kept (after one untimed warm-up run).
    tol : (rtol, atol) or None
        Tolerance of one timed scipy run; ``None`` skips scipy.
    earlier_scipy : float, optional
        Wall time of an identical scipy run made before [s]; the best of it and the new run
        is kept.
    """
    torque = PROFILES[profile](duration, DT)
    run_ours(params, torque)  # warm-up
    ours, result = best_time(lambda: run_ours(params, torque), repeats)
    stuck = float(np.mean(result.motor_speed == 0.0))
    scipy_time = None
    if tol is not None:
        scipy_time, _ = best_time(lambda: run_scipy(params, torque, tol), 1)
        if earlier_scipy is not None:
            scipy_time = min(scipy_time, earlier_scipy)
    return Timing(profile, duration, ours, scipy_time, stuck)


def verdict(value: float | None, goal: float) -> str:
    """``"pass"``/``"FAIL"`` for ``value ≥ goal``; ``"-"`` if not measured."""
    if value is None:
        return "-"
    return "pass" if value >= goal else "FAIL"


def print_accuracy(name: str, acc: Accuracy) -> None:
    """Print the accuracy table of one profile."""
    print(f"Accuracy: {name}, 1 s; RMS clamp-force error against scipy Radau "
          f"rtol={TIGHT[0]:g}, atol={TIGHT[1]:g} (which took {acc.reference_time:.1f} s)")
    print(f"  {'integrator':<40} {'RMS error [N]':>14} {'wall [s]':>10}")
    print(f"  {'embcore auto (RK4 slip), substeps=1':<40} {acc.ours:>14.3e} {'':>10}")
    for i, (rtol, atol, error, seconds) in enumerate(acc.ladder):
        label = f"scipy Radau rtol={rtol:g}, atol={atol:g}"
        mark = "  <- used for timing" if i == acc.chosen else ""
        print(f"  {label:<40} {error:>14.3e} {seconds:>10.2f}{mark}")
    print()


def print_timings(rows: list[Timing], tol: tuple[float, float]) -> None:
    """Print the timing table."""
    print(f"Timing: friction={FRICTION}, dt = {DT * 1e3:g} ms; scipy Radau at rtol={tol[0]:g}, "
          f"atol={tol[1]:g}; goals (baseline scipy Radau, same run): scipy/ours >= {GOAL_RATIO:g}x, "
          f"and >= {GOAL_REALTIME_RATIO:g}x (the real-time goal as a ratio); real time: not judged")
    header = (f"  {'profile':<20} {'sim [s]':>7} {'stuck':>6} {'ours [ms]':>10} {'scipy [s]':>10} "
              f"{'scipy/ours':>11} {f'>={GOAL_RATIO:g}x':>7} {f'>={GOAL_REALTIME_RATIO:g}x':>7} {'real-time':>10}")
    print(header)
    print("  " + "-" * (len(header) - 2))
    for r in rows:
        scipy_s = "-" if r.scipy is None else f"{r.scipy:.2f}"
        ratio = "-" if r.ratio is None else f"{r.ratio:.0f}x"
        print(f"  {r.profile:<20} {r.duration:>7g} {r.stuck:>6.1%} {r.ours * 1e3:>10.3f} {scipy_s:>10} "
              f"{ratio:>11} {verdict(r.ratio, GOAL_RATIO):>7} {verdict(r.ratio, GOAL_REALTIME_RATIO):>7} "
              f"{r.realtime:>9.0f}x")
    print()


def _round(value: float | None, digits: int = 1) -> float | None:
    return None if value is None else round(value, digits)


def summary(rows: list[Timing], acc: Accuracy, quick: bool) -> dict[str, Any]:
    """The headline figures as one JSON-serialisable dict."""

    def find(profile: str, duration: float) -> Timing | None:
        return next((r for r in rows if r.profile == profile and r.duration == duration), None)

    release_1, release_10 = find("clamp_release_cycle", 1.0), find("clamp_release_cycle", 10.0)
    hold_1, hold_10 = find("clamp_hold_cycle", 1.0), find("clamp_hold_cycle", 10.0)
    assert release_1 is not None and hold_1 is not None
    worst = [r for r in (release_1, release_10) if r is not None]
    return {
        "benchmark": "plant",
        "quick": quick,
        "ratio_vs_scipy_radau_1s": _round(release_1.ratio),
        "ratio_vs_scipy_radau_10s": _round(release_10.ratio) if release_10 else None,
        "realtime_factor_1s": _round(release_1.realtime),
        "realtime_factor_10s": _round(release_10.realtime) if release_10 else None,
        "realtime_factor_hold_profile": _round(hold_1.realtime),
        "realtime_factor_hold_profile_10s": _round(hold_10.realtime) if hold_10 else None,
        "ratio_vs_scipy_radau_hold_profile_1s": _round(hold_1.ratio),
        "rms_error_ours_N": float(f"{acc.ours:.4g}"),
        "rms_error_scipy_N": float(f"{acc.scipy:.4g}"),
        "scipy_rtol": acc.tolerance[0],
        "scipy_atol": acc.tolerance[1],
        "ours_wall_s_1s": float(f"{release_1.ours:.4g}"),
        "scipy_wall_s_1s": float(f"{release_1.scipy:.4g}") if release_1.scipy else None,
        "goal_ratio": GOAL_RATIO,
        "goal_realtime_as_ratio_vs_scipy_radau": GOAL_REALTIME_RATIO,
        "ratio_goal_met": all(r.ratio is not None and r.ratio >= GOAL_RATIO for r in worst),
        "realtime_as_ratio_goal_met": all(r.ratio is not None and r.ratio >= GOAL_REALTIME_RATIO for r in worst),
    }


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print the tables and, last, one JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="run the 1 s cases only")
    parser.add_argument("--repeats", type=int, default=30, help="timed runs of ours (best is kept)")
    args = parser.parse_args(argv)

    params = embcore.Params.optimised()
    print(f"embcore {embcore.__version__} plant benchmark: full-order model vs scipy Radau")
    print(f"python {platform.python_version()}, numpy {np.__version__}, scipy {importlib.metadata.version('scipy')}; "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}; "
          f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}, "
          f"OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}")
    print()

    acc = measure_accuracy(params, clamp_release_cycle(1.0, DT))
    print_accuracy("clamp_release_cycle", acc)
    tol = acc.tolerance

    # Release cycle at 1 s: best of 2 scipy runs, the ladder's run at this tolerance being one.
    rows = [time_case(params, "clamp_release_cycle", 1.0, args.repeats, tol, acc.ladder[acc.chosen][3])]
    if not args.quick:
        rows.append(time_case(params, "clamp_release_cycle", 10.0, args.repeats, tol))
    rows.append(time_case(params, "clamp_hold_cycle", 1.0, args.repeats, tol))
    if not args.quick:
        rows.append(time_case(params, "clamp_hold_cycle", 10.0, args.repeats, None))
    print_timings(rows, tol)
    print("stuck: samples with the motor stuck (omega = 0). Ours: best of "
          f"{args.repeats} runs; scipy: best of 2 (release, 1 s) or a single run.")
    print("Shared machine: ratios are the evidence, absolute times are noise.")
    print(json.dumps(summary(rows, acc, args.quick)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
