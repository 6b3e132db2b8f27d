"""Identification benchmark: the Rust sensitivity kernel against numpy, one OEM fit, one design.

What it measures
----------------
* **Kernel**: outputs and exact sensitivities of the identification model (backward Euler, 4
  substeps per 1 ms sample) over a 0.3 s experiment — ours, ``embcore.ident`` (Rust), against the
  same recursion written with numpy (``numpy_sensitivities`` below: the same Newton iteration and
  sensitivity update per substep, 2×2 and 2×7 arrays). Ratio = numpy / ours.
* **OEM fit**: one ``estimate_oem`` on 0.3 s of noisy data from the model itself, from Table 3.1.
* **Design**: one ``design_experiment`` of 0.3 s (D criterion, 2 starts).

Goals of the issue: OEM fit < 0.2 s, design < 30 s, kernels ≥ 50× the pure-Python version (the
PEM goal waits for the PEM). The last line printed is one JSON object.
"""

from __future__ import annotations

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"

import json
import math
import time
import warnings

import numpy as np

import embcore
from embcore.ident import IDENTIFIED, design_experiment, estimate_oem, simulate_identification_model

TRUTH = embcore.Params.optimised()
NOMINAL = embcore.Params.nominal()
TORQUE = np.repeat([3.0, 1.0, -1.0, 0.5, -3.0, 0.8, 0.2, -0.5, 2.0, -2.0, 0.0, 1.5, -1.5, 0.3, -3.0], 20)


def numpy_sensitivities(p: embcore.Params, torque: np.ndarray, eps: float = 10.0, substeps: int = 4) -> np.ndarray:
    """The identification model's outputs and ∂h̄/∂p̄ with numpy (the baseline)."""
    nom = np.array([getattr(NOMINAL, n) for n in IDENTIFIED])
    k1, k2, tc, ts0, tv, mu, ws = (getattr(p, n) for n in IDENTIFIED)
    h = 1e-3 / substeps

    def f_and_partials(x: np.ndarray, u: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        th, w = x
        fcl = k1 * th**3 + k2 * th**2 if th > 0 else 0.0
        slope = 3 * k1 * th**2 + 2 * k2 * th if th > 0 else 0.0
        cube, sq = (th**3, th**2) if th > 0 else (0.0, 0.0)
        r = w / ws
        inv = 1 / (1 + r * r)
        t = math.tanh(eps * w)
        ts = ts0 + mu * fcl
        level = tc + (ts - tc) * inv
        tf = tv * w + level * t
        f = np.array([w, (u - p.N * fcl - tf) / p.J])
        dlevel_dw = -(ts - tc) * 2 * r / ws * inv * inv
        jx = np.array([[0.0, 1.0], [-(p.N * slope + mu * slope * inv * t) / p.J, -(tv + dlevel_dw * t + level * eps * (1 - t * t)) / p.J]])
        dtf = np.array([mu * cube * inv * t, mu * sq * inv * t, (1 - inv) * t, inv * t, w, fcl * inv * t, (ts - tc) * 2 * r * r / ws * inv * inv * t])
        dload = np.array([p.N * cube, p.N * sq, 0, 0, 0, 0, 0])
        jp = np.zeros((2, 7))
        jp[1] = -(dload + dtf) / p.J
        return f, jx, jp

    x = np.zeros(2)
    s = np.zeros((2, 7))
    out = np.zeros((torque.size + 1, 2, 8))
    for k, u in enumerate(torque):
        for _ in range(substeps):
            y = x + h * f_and_partials(x, u)[0]
            for _ in range(50):
                f, jx, _ = f_and_partials(y, u)
                delta = np.linalg.solve(np.eye(2) - h * jx, y - x - h * f)
                y = y - delta
                if abs(delta[0]) <= 1e-13 * (1 + abs(y[0])) and abs(delta[1]) <= 1e-13 * (1 + abs(y[1])):
                    break
            _, jx, jp = f_and_partials(y, u)
            s = np.linalg.solve(np.eye(2) - h * jx, s + h * jp * nom)
            x = y
        out[k + 1, :, 0] = x
        out[k + 1, :, 1:] = s
    return out


def best_of(n: int, f: object) -> float:
    times = []
    for _ in range(n):
        start = time.perf_counter()
        f()  # type: ignore[operator]
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    ours = best_of(20, lambda: simulate_identification_model(TRUTH, TORQUE, nominal=NOMINAL))
    baseline = best_of(2, lambda: numpy_sensitivities(TRUTH, TORQUE))
    run = simulate_identification_model(TRUTH, TORQUE, nominal=NOMINAL)
    ref = numpy_sensitivities(TRUTH, TORQUE)
    agreement = float(np.max(np.abs(ref[:, 1, 1:] * 1e-2 - run.d_params[:, 1, :])) / np.max(np.abs(run.d_params)))
    data = run.outputs / np.array([1e-4, 1e-2]) + np.random.default_rng(0).normal(size=run.outputs.shape) * [20.0, 1.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        oem = best_of(3, lambda: estimate_oem(TORQUE, data))
    start = time.perf_counter()
    design_experiment(TRUTH, 0.3, starts=2, seed=0)
    design = time.perf_counter() - start
    print("Identification benchmark (0.3 s experiments, 1 ms samples, 4 backward-Euler substeps)")
    print(f"  kernel (outputs + 7 sensitivities)  ours {ours * 1e3:8.3f} ms   numpy {baseline * 1e3:8.1f} ms   "
          f"ratio {baseline / ours:6.0f}x ({'pass' if baseline / ours >= 50 else 'FAIL'} >= 50x); "
          f"speed-sensitivity agreement {agreement:.1e}")
    print(f"  OEM fit                              {oem:8.3f} s ({'pass' if oem < 0.2 else 'FAIL'} < 0.2 s)")
    print(f"  D-optimal design, 0.3 s, 2 starts    {design:8.2f} s ({'pass' if design < 30 else 'FAIL'} < 30 s)")
    print(json.dumps({"benchmark": "ident", "kernel_ms": round(ours * 1e3, 3), "numpy_kernel_ms": round(baseline * 1e3, 1),
                      "ratio_vs_numpy_kernel": round(baseline / ours, 1), "kernel_agreement": agreement,
                      "oem_fit_s": round(oem, 3), "design_s": round(design, 2)}))


if __name__ == "__main__":
    main()
