"""What another calliper model costs: each stiffness and friction kind against the thesis' model,
measured in the same run.

What it measures
----------------
On the 1 s ``clamp_release_cycle`` and ``clamp_hold_cycle`` at 1 ms (``benchmarks/profiles.py``):

* ``simulate_open_loop`` of the full-order model (Karnopp, and smooth) and of the
  control-oriented model for Table 4.3 with its cubic stiffness (the baseline), with a 16-point
  press table (PCHIP), with a quartic polynomial, and with LuGre friction (σ0 = 10⁴ N·m/rad) on
  the cubic and on the table;
* one NMPC solve (Problem 5.3, ``MpcSettings()``) over 200 random states for the cubic, the
  table and the table with LuGre;
* one pass of the prediction-error method's EKF with its exact gradient (``run_ekf(...,
  gradient=True)``) over 0.3 s of the clamp/release profile, each model on its own structure:
  the cubic's 7 parameters, the table's 20, the table with LuGre's 22 and its third state.

Every case is timed in interleaved rounds (baseline, case, baseline, case, …) and the figure is
the median over rounds of each one's best of ``--repeats``; the printed factor is case/baseline
(1.0 = as fast as the thesis' model). The last line printed is one JSON object.

Usage (from the repository root)::

    python benchmarks/models.py            # about a minute
    python benchmarks/models.py --quick    # fewer rounds (smoke test)
"""

from __future__ import annotations

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"
os.environ["OMP_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from embcore import Friction, Params, Stiffness, simulate_open_loop  # noqa: E402
from embcore.control import MpcSettings, nmpc_solve  # noqa: E402
from embcore.ident import run_ekf, simulate_identification_model  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from profiles import clamp_hold_cycle, clamp_release_cycle  # noqa: E402

BASE = Params.optimised()


def press_table() -> Stiffness:
    """Table 4.3's cubic 30 % stiffer in angle, sampled at 16 points up to 45 kN."""
    angles = np.linspace(0.0, float(BASE.stiffness_curve.angle(45e3)) / 1.3, 16)
    return Stiffness.table(angles, BASE.clamp_force(angles * 1.3))


LUGRE = Friction.lugre(1e4, 0.3)
MODELS = {
    "cubic": BASE,
    "table": BASE.replace(stiffness=press_table()),
    "quartic": BASE.replace(stiffness=Stiffness.polynomial([150.0, 25.0, 0.2, -0.003])),
    "lugre": BASE.replace(friction=LUGRE),
    "table+lugre": BASE.replace(stiffness=press_table(), friction=LUGRE),
}


def best(run: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


def interleaved(baseline: Callable[[], object], case: Callable[[], object], rounds: int, repeats: int) -> tuple[float, float]:
    """Median over rounds of the best-of-``repeats`` times [s] of the baseline and the case."""
    a, b = [], []
    for _ in range(rounds):
        a.append(best(baseline, repeats))
        b.append(best(case, repeats))
    return statistics.median(a), statistics.median(b)


def nmpc_states(params: Params, count: int, seed: int) -> list[dict[str, float]]:
    rng = np.random.default_rng(seed)
    forces = rng.uniform(200.0, 29e3, count)
    return [
        dict(reference=float(rng.uniform(0.0, 30e3)), motor_angle=float(params.motor_angle(f)),
             motor_speed=float(rng.uniform(-100.0, 100.0)), previous_torque=float(rng.uniform(-2.0, 2.0)))
        for f in forces
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 rounds instead of 7")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    rounds = 3 if args.quick else 7
    out: dict[str, dict[str, float]] = {}
    print(f"{'case':44s} {'baseline':>10s} {'case':>10s} {'factor':>7s}")
    profiles = {"release": clamp_release_cycle(1.0), "hold": clamp_hold_cycle(1.0)}
    settings = [("full", "karnopp"), ("full", "smooth"), ("reduced", "smooth")]
    for profile, torque in profiles.items():
        for model, friction in settings:
            def run(p: Params, model: str = model, friction: str = friction, torque: np.ndarray = torque) -> Callable[[], object]:
                return lambda: simulate_open_loop(p, torque, 1e-3, model=model, friction=friction)  # type: ignore[arg-type]

            for name, params in MODELS.items():
                if name == "cubic" or (friction == "smooth" and "lugre" in name and model == "full"):
                    continue  # a LuGre plant ignores the Karnopp/smooth choice: timed once
                base_s, case_s = interleaved(run(BASE), run(params), rounds, args.repeats)
                key = f"{model}.{friction}.{profile}.{name}"
                out[key] = {"baseline_ms": base_s * 1e3, "case_ms": case_s * 1e3, "factor": case_s / base_s}
                print(f"{key:44s} {base_s * 1e3:9.3f}ms {case_s * 1e3:9.3f}ms {case_s / base_s:7.2f}")
    mpc = MpcSettings()
    for name in ("table", "table+lugre"):
        params = MODELS[name]
        base_states, case_states = nmpc_states(BASE, 200, 1), nmpc_states(params, 200, 1)

        def solves(p: Params, states: list[dict[str, float]]) -> Callable[[], object]:
            return lambda: [nmpc_solve(p, mpc, s["reference"], motor_angle=s["motor_angle"], motor_speed=s["motor_speed"],
                                       previous_torque=s["previous_torque"]) for s in states]

        base_s, case_s = interleaved(solves(BASE, base_states), solves(params, case_states), rounds, 1)
        key = f"nmpc.{name}"
        out[key] = {"baseline_us": base_s / 200 * 1e6, "case_us": case_s / 200 * 1e6, "factor": case_s / base_s}
        print(f"{key:44s} {base_s / 200 * 1e6:8.1f}µs {case_s / 200 * 1e6:8.1f}µs {case_s / base_s:7.2f}")
    pem_torque = clamp_release_cycle(1.0)[:300]
    noise = np.random.default_rng(2).standard_normal((301, 2)) * [20.0, 1.0]

    def filter_pass(p: Params) -> Callable[[], object]:
        measured = simulate_identification_model(p, pem_torque).outputs / [1e-4, 1e-2] + noise
        return lambda: run_ekf(p, pem_torque, measured, torque_noise_variance=0.014**2, output_noise_std=(20.0, 1.0), gradient=True)

    for name in ("table", "table+lugre"):
        base_s, case_s = interleaved(filter_pass(BASE), filter_pass(MODELS[name]), rounds, args.repeats)
        key = f"pem_filter.{name}"
        out[key] = {"baseline_ms": base_s * 1e3, "case_ms": case_s * 1e3, "factor": case_s / base_s}
        print(f"{key:44s} {base_s * 1e3:9.3f}ms {case_s * 1e3:9.3f}ms {case_s / base_s:7.2f}")
    print(json.dumps({"benchmark": "models", "rounds": rounds, "cases": out}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
