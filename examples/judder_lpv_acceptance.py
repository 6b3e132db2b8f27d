"""The LPV compensator's acceptance figures (issue 7, first half), printed as a table and JSON.

Scenario: Table 4.3, Tb_r = 100 N·m, μ = 0.607, μ̂ = 0.9·μ, profile ``reference`` with fixed
amplitude, NTOC gains (2, 4 rad, 50 rad/s), design Q = I, R = 1, Bw = Dw = 1 over 0.5–10 Hz;
steady state = 16–20 s of a 20 s run.

Usage: ``python examples/judder_lpv_acceptance.py``; the last line is one JSON object.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np

import embcore
from embcore import judder

P = embcore.Params.optimised()
TWO_PI = 2.0 * math.pi
WINDOW = (16.0, 20.0)


def main() -> None:
    out: dict[str, object] = {}
    corner = judder.BrakeCorner.from_ntoc(P, 100.0)
    print(f"corner: kp = {corner.kp:.2f} s^-2, kd = {corner.kd:.2f} s^-1, theta_bar = {corner.operating_angle:.4f} rad, "
          f"k_bar = {corner.k_bar:.3f} N/rad, Fcl_ff = {corner.feed_forward():.2f} N")
    residual = max(max(corner.regulator_residual(n, TWO_PI * hz, a)) for n in (1, 2, 3) for hz in (0.5, 1, 5, 10) for a in (-5, -2, 0, 5))
    print(f"(6.20) worst residual over orders 1-3, 0.5-10 Hz, alpha in [-5, 5]: {residual:.2e}")
    out["regulator_residual"] = residual

    start = time.perf_counter()
    designs = {n: judder.design_lpv(corner, n) for n in (1, 2, 3)}
    print(f"designs (3 LQR + LMI): {time.perf_counter() - start:.2f} s; LMI solve "
          + ", ".join(f"order {n}: {d.lmi.solve_time * 1e3:.0f} ms ({d.lmi.solver}, {d.lmi.status})" for n, d in designs.items()))
    for n, d in designs.items():
        print(f"  order {n}: Kx = {np.array2string(d.kx, precision=5)}, L = {np.array2string(d.observer_gain, precision=4)}")

    profile = judder.BtvProfile.reference()
    rows = []
    for model in ("linear", "full"):
        dyno = judder.Dynamometer()
        base = judder.simulate_judder(P, dyno, None, 20.0, model=model)  # type: ignore[arg-type]
        for method in ("tustin", "tustin-prewarped"):
            for n, d in designs.items():
                run = judder.simulate_judder(P, dyno, d.compensator(method, 1e-3), 20.0, model=model)  # type: ignore[arg-type]
                m = judder.judder_metrics(run, base, window=WINDOW)
                rows.append({
                    "model": model, "method": method, "order": n, "normalised_rmse": m.normalised_rmse,
                    "floor": profile.unmodelled_share(n), "mean_error": m.mean_error,
                    "mean_mechanical_power": m.mean_mechanical_power, "peak_mechanical_power": m.peak_mechanical_power,
                    "mean_electrical_power": m.mean_electrical_power, "peak_electrical_power": m.peak_electrical_power,
                })
    print("\nnormalised RMSE at 5 Hz (steady 16-20 s), floors 33.8 / 12.5 / 0 %")
    print(f"{'model':7} {'method':17} {'order':>5} {'nRMSE %':>8} {'mean e_b':>9} {'|P|mech W':>10} {'peak':>6} {'|P|el W':>8} {'peak':>6}")
    for r in rows:
        print(f"{r['model']:7} {r['method']:17} {r['order']:5d} {100 * r['normalised_rmse']:8.2f} {r['mean_error']:9.2e} "
              f"{r['mean_mechanical_power']:10.2f} {r['peak_mechanical_power']:6.2f} {r['mean_electrical_power']:8.2f} {r['peak_electrical_power']:6.2f}")
    out["rmse_5hz"] = rows

    print("\nobserver decay rates from the closed-loop eigenvalues [1/s]")
    decay = {}
    for n, d in designs.items():
        for hz in (1.0, 5.0, 10.0):
            r = d.decay_rates(TWO_PI * hz)
            decay[f"order{n}_{hz:g}Hz"] = {"harmonics": list(r.harmonics), "offset": r.offset, "plant": list(r.plant)}
            print(f"  order {n} at {hz:4.1f} Hz: harmonics {np.round(r.harmonics, 4)}, offset {r.offset:.4f}, plant {np.round(r.plant, 2)}")
    out["decay"] = decay

    print("\ntuning trends (order 2, 5 Hz): min harmonic sigma")
    trends: dict[str, list[float]] = {"Dw": [], "nu": [], "kx_norm_q_over_r": []}
    for dw in (1.0, 2.0, 10.0):
        trends["Dw"].append(min(judder.design_lpv(corner, 2, noise=judder.ObserverNoise(measurement=dw)).decay_rates(TWO_PI * 5).harmonics))
    for nu in (0.1, 1.0, 5.0):
        trends["nu"].append(min(judder.design_lpv(corner, 2, noise=judder.ObserverNoise(harmonic=nu)).decay_rates(TWO_PI * 5).harmonics))
    for q in (1.0, 1e3, 1e6):
        trends["kx_norm_q_over_r"].append(float(np.linalg.norm(judder.lqr_gain(corner, q, 1.0))))
    print(f"  Dw = 1, 2, 10: {np.round(trends['Dw'], 4)}; nu = 0.1, 1, 5: {np.round(trends['nu'], 4)}; "
          f"|Kx| at Q/R = 1, 1e3, 1e6: {np.round(trends['kx_norm_q_over_r'], 4)}")
    out["trends"] = trends

    print("\ndiscretisation: spectral radius of the sampled closed loop (mu/mu_hat = 1/0.9) and 30 s simulation")
    cases = [(2, 3, 1e-3, "euler"), (2, 5, 1e-3, "euler"), (2, 10, 1e-3, "euler"), (2, 3, 1e-4, "euler"), (2, 5, 1e-4, "euler"),
             (2, 3, 1e-3, "tustin"), (2, 5, 1e-3, "tustin"), (2, 10, 1e-3, "tustin"), (1, 3, 1e-3, "euler"), (1, 10, 1e-3, "euler")]
    disc = []
    for n, hz, ts, method in cases:
        d = designs[n]
        rho = d.spectral_radius(TWO_PI * hz, ts, method, plant_gain=1 / 0.9)  # type: ignore[arg-type]
        dyno = judder.Dynamometer(wheel=judder.WheelSpeed.constant(hz=hz))
        run = judder.simulate_judder(P, dyno, d.compensator(method, ts), 30.0, record_rate=1000.0)  # type: ignore[arg-type]
        late = judder.rmse_without_mean(run.window(28.0, 30.0).brake_torque_error)
        sat = bool(np.any((run.clamp_force_reference <= 0) | (run.clamp_force_reference >= P.Fcl_max)))
        disc.append({"order": n, "hz": hz, "ts": ts, "method": method, "rho": rho, "rate": math.log(rho) / ts,
                     "late_rms": late, "saturated": sat})
        print(f"  order {n} {method:6} ts = {ts:.0e} s at {hz:2d} Hz: rho = {rho:.7f} (ln rho/ts = {math.log(rho) / ts:+.3f} 1/s), "
              f"sim RMS(28-30 s) = {late:8.2f} N·m, Fcl_r saturated: {sat}")
    out["discretisation"] = disc

    print("\nvarying speed: 6 Hz decelerating at 2 rad/s^2, Tustin 1 ms, metrics over 8-12 s")
    dyno = judder.Dynamometer(wheel=judder.WheelSpeed.ramp(initial_hz=6.0, acceleration=-2.0))
    base = judder.simulate_judder(P, dyno, None, 12.0)
    for n, d in designs.items():
        run = judder.simulate_judder(P, dyno, d.compensator("tustin", 1e-3), 12.0)
        m = judder.judder_metrics(run, base, window=(8.0, 12.0))
        print(f"  order {n}: nRMSE {100 * m.normalised_rmse:.2f} %, mean e_b {m.mean_error:.2e} N·m")
    print(json.dumps(out, default=float))


if __name__ == "__main__":
    main()
