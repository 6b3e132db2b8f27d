"""Identification benchmark: Rust kernels against numpy, the OEM and PEM fits, the 20-repetition
studies and one design.

What it measures
----------------
* **Kernel**: outputs and exact sensitivities of the identification model (backward Euler, 4
  substeps per 1 ms sample) over a 0.3 s experiment — ours, ``embcore.ident`` (Rust), against the
  same recursion written with numpy (``numpy_sensitivities`` below: the same Newton iteration and
  sensitivity update per substep, 2×2 and 2×7 arrays). Ratio = numpy / ours.
* **EKF**: one pass of the PEM's filter and its cost (4.18), Rust ``ekf_cost`` against
  ``numpy_ekf_cost`` below (the same map, A, Γ and Joseph update); and the Rust pass with the
  exact 12-entry gradient at the estimators' 8 substeps.
* **Fits** on full-order experiments (Table 4.3 truth, the 0.3 s D-optimal design tracked by the
  general NTOC, σ = 20 N, 1 rad/s, 0.014 N·m): one OEM fit; one PEM fit with Q estimated; one
  with Q held at the pooled estimate; the pooled PEM over 20 records; the 20-repetition studies.
* **Design**: one ``design_experiment`` of 0.3 s on the Table 3.1 model (D criterion, the default search).

Goals of the issue: OEM fit < 0.2 s, PEM fit < 1 s, design < 30 s, kernels ≥ 50× the
pure-Python version. The last line printed is one JSON object.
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
from embcore.ident import IDENTIFIED, design_experiment, ekf_cost, estimate_oem, estimate_pem, estimate_pem_pooled, run_ekf, simulate_identification_model
from embcore.ident.experiment import designed_force, run_experiment
from embcore.ident.study import normalised, run_study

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


def numpy_ekf_cost(p: embcore.Params, torque: np.ndarray, y: np.ndarray, q: float, r: np.ndarray, eps: float = 10.0, substeps: int = 4) -> float:
    """The EKF and its PEM cost (4.18) with numpy (the baseline of the Rust filter): the same
    backward-Euler map, A = ∂fd/∂x and Γ = ∂fd/∂u per sample, Joseph-form update."""
    k1, k2, tc, ts0, tv, mu, ws = (getattr(p, n) for n in IDENTIFIED)
    h = 1e-3 / substeps
    scale = np.array([1e-4, 1e-2])
    ys, rs = y * scale, np.diag(r * scale**2)

    def f_and_jacobian(x: np.ndarray, u: float) -> tuple[np.ndarray, np.ndarray]:
        th, w = x
        fcl = k1 * th**3 + k2 * th**2 if th > 0 else 0.0
        slope = 3 * k1 * th**2 + 2 * k2 * th if th > 0 else 0.0
        ratio = w / ws
        inv = 1 / (1 + ratio * ratio)
        t = math.tanh(eps * w)
        level = tc + (ts0 + mu * fcl - tc) * inv
        f = np.array([w, (u - p.N * fcl - tv * w - level * t) / p.J])
        dlevel_dw = -(ts0 + mu * fcl - tc) * 2 * ratio / ws * inv * inv
        jx = np.array([[0.0, 1.0], [-(p.N * slope + mu * slope * inv * t) / p.J, -(tv + dlevel_dw * t + level * eps * (1 - t * t)) / p.J]])
        return f, jx

    def output(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        th = x[0]
        fcl = k1 * th**3 + k2 * th**2 if th > 0 else 0.0
        slope = 3 * k1 * th**2 + 2 * k2 * th if th > 0 else 0.0
        return np.array([fcl, x[1]]) * scale, np.array([[slope * scale[0], 0.0], [0.0, scale[1]]])

    x, cov, cost = np.zeros(2), np.zeros((2, 2)), 0.0
    for k in range(torque.size + 1):
        predicted, c = output(x)
        e = ys[k] - predicted
        s_k = c @ cov @ c.T + rs
        gain = cov @ c.T @ np.linalg.inv(s_k)
        cost += 0.5 * (e @ np.linalg.solve(s_k, e) + np.log(np.linalg.det(s_k)))
        x = x + gain @ e
        joseph = np.eye(2) - gain @ c
        cov = joseph @ cov @ joseph.T + gain @ rs @ gain.T
        if k == torque.size:
            break
        u = float(np.clip(torque[k], -p.Tm_max, p.Tm_max))
        a, gamma = np.eye(2), np.zeros(2)
        for _ in range(substeps):
            z = x + h * f_and_jacobian(x, u)[0]
            for _ in range(50):
                f, jx = f_and_jacobian(z, u)
                delta = np.linalg.solve(np.eye(2) - h * jx, z - x - h * f)
                z = z - delta
                if abs(delta[0]) <= 1e-13 * (1 + abs(z[0])) and abs(delta[1]) <= 1e-13 * (1 + abs(z[1])):
                    break
            m = np.linalg.inv(np.eye(2) - h * f_and_jacobian(z, u)[1])
            a, gamma = m @ a, m @ (gamma + h * np.array([0.0, 1.0 / p.J]))
            x = z
        cov = a @ cov @ a.T + q * np.outer(gamma, gamma)
    return float(cost)


def best_of(n: int, f: object) -> float:
    times = []
    for _ in range(n):
        start = time.perf_counter()
        f()  # type: ignore[operator]
        times.append(time.perf_counter() - start)
    return min(times)


def timed(f: object) -> tuple[float, object]:
    start = time.perf_counter()
    value = f()  # type: ignore[operator]
    return time.perf_counter() - start, value


def main() -> None:
    warnings.simplefilter("ignore", RuntimeWarning)
    ours = best_of(20, lambda: simulate_identification_model(TRUTH, TORQUE, nominal=NOMINAL))
    baseline = best_of(2, lambda: numpy_sensitivities(TRUTH, TORQUE))
    run = simulate_identification_model(TRUTH, TORQUE, nominal=NOMINAL)
    ref = numpy_sensitivities(TRUTH, TORQUE)
    agreement = float(np.max(np.abs(ref[:, 1, 1:] * 1e-2 - run.d_params[:, 1, :])) / np.max(np.abs(run.d_params)))

    design_s, design = timed(lambda: design_experiment(NOMINAL, 0.3, seed=0))
    reference = designed_force(design, NOMINAL)  # type: ignore[arg-type]
    experiments = [run_experiment(TRUTH, reference, seed=s) for s in range(20)]
    e = experiments[0]
    p_bar = normalised(TRUTH)
    ekf_ours = best_of(20, lambda: ekf_cost(NOMINAL, e.torque, e.measurements, p_bar=p_bar, nominal=NOMINAL, torque_noise_variance=2e-4, output_noise_std=(20.0, 1.0)))
    ekf_numpy = best_of(2, lambda: numpy_ekf_cost(TRUTH, e.torque, e.measurements, 2e-4, np.array([400.0, 1.0])))
    ekf_rust = ekf_cost(NOMINAL, e.torque, e.measurements, p_bar=p_bar, nominal=NOMINAL, torque_noise_variance=2e-4, output_noise_std=(20.0, 1.0))
    ekf_agreement = abs(ekf_rust - numpy_ekf_cost(TRUTH, e.torque, e.measurements, 2e-4, np.array([400.0, 1.0]))) / abs(ekf_rust)
    ekf_gradient = best_of(10, lambda: run_ekf(NOMINAL, e.torque, e.measurements, p_bar=p_bar, nominal=NOMINAL, torque_noise_variance=2e-4, output_noise_std=(20.0, 1.0), substeps=8))

    oem = best_of(3, lambda: estimate_oem(e.torque, e.measurements))
    pem_q = best_of(3, lambda: estimate_pem(e.torque, e.measurements, output_noise_std=(20.0, 1.0)))
    records = [(x.torque, x.measurements) for x in experiments]
    pooled_s, pooled = timed(lambda: estimate_pem_pooled(records, output_noise_std=(20.0, 1.0)))
    q = pooled.torque_noise_std  # type: ignore[attr-defined]
    pem_held = best_of(3, lambda: estimate_pem(e.torque, e.measurements, output_noise_std=(20.0, 1.0), torque_noise_std=q, estimate_torque_noise=False))
    oem_study = run_study(experiments, lambda x: estimate_oem(x.torque, x.measurements), progress=False).seconds
    pem_study = run_study(experiments, lambda x: estimate_pem(x.torque, x.measurements, output_noise_std=(20.0, 1.0), torque_noise_std=q,
                                                               estimate_torque_noise=False), progress=False).seconds  # fmt: skip

    def verdict(ok: bool) -> str:
        return "pass" if ok else "FAIL"

    print("Identification benchmark (0.3 s experiments, 1 ms samples; fits on full-order experiments of the D-optimal design)")
    print(f"  kernel (outputs + 7 sensitivities, 4 substeps)  ours {ours * 1e3:8.3f} ms   numpy {baseline * 1e3:8.1f} ms   "
          f"ratio {baseline / ours:6.0f}x ({verdict(baseline / ours >= 50)} >= 50x); agreement {agreement:.1e}")
    print(f"  EKF pass (cost, 4 substeps)                     ours {ekf_ours * 1e3:8.3f} ms   numpy {ekf_numpy * 1e3:8.1f} ms   "
          f"ratio {ekf_numpy / ekf_ours:6.0f}x ({verdict(ekf_numpy / ekf_ours >= 50)} >= 50x); agreement {ekf_agreement:.1e}")
    print(f"  EKF pass with the exact 12-entry gradient, 8 substeps  {ekf_gradient * 1e3:8.2f} ms")
    print(f"  OEM fit                                   {oem:8.3f} s ({verdict(oem < 0.2)} < 0.2 s)")
    print(f"  PEM fit, Q estimated                      {pem_q:8.3f} s ({verdict(pem_q < 1.0)} < 1 s)")
    print(f"  PEM fit, Q held at the pooled estimate    {pem_held:8.3f} s ({verdict(pem_held < 1.0)} < 1 s)")
    print(f"  pooled PEM over 20 records (√Q = {q:.4f})  {pooled_s:8.2f} s")
    print(f"  20-repetition studies: OEM {oem_study:6.2f} s, PEM {pem_study:6.2f} s (PEM/OEM per fit {pem_study / oem_study:.1f}x; thesis ≈ 10x)")
    print(f"  D-optimal design, 0.3 s, default search   {design_s:8.2f} s ({verdict(design_s < 30)} < 30 s)")
    print(json.dumps({"benchmark": "ident", "kernel_ms": round(ours * 1e3, 3), "numpy_kernel_ms": round(baseline * 1e3, 1),
                      "ratio_vs_numpy_kernel": round(baseline / ours, 1), "kernel_agreement": agreement,
                      "ekf_ms": round(ekf_ours * 1e3, 3), "numpy_ekf_ms": round(ekf_numpy * 1e3, 1),
                      "ratio_vs_numpy_ekf": round(ekf_numpy / ekf_ours, 1), "ekf_agreement": ekf_agreement,
                      "ekf_gradient_ms": round(ekf_gradient * 1e3, 2), "oem_fit_s": round(oem, 3), "pem_fit_s": round(pem_q, 3),
                      "pem_fit_q_held_s": round(pem_held, 3), "pooled_pem_s": round(pooled_s, 2), "pooled_sqrt_q": q,
                      "oem_study_s": round(oem_study, 2), "pem_study_s": round(pem_study, 2), "design_s": round(design_s, 2)}))


if __name__ == "__main__":
    main()
