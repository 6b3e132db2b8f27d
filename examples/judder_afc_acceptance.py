"""The adaptive feed-forward compensator's acceptance figures (issue 7, Ch. 7), as a table and JSON.

Scenario: Table 4.3, full-order plant (5 kHz current loop, Karnopp friction) under the simplified
NTOC at 1 kHz, Tb_r = 150 N·m, μ = 0.607, μ̂ = 0.9·μ (initial offset 16.7 N·m), profile
``reference`` (15 / 5 / 2 N·m) with fixed amplitude, AFC with g = 3 by forward Euler at 250 Hz
(and at 1 kHz for comparison); metrics over the last 4 s of a 12 s run, torque metrics from the
250 Hz samples, input power max(vq·iq, 0) from the 5 kHz records. Also: the linear design model
against the sampled-loop prediction, the gain choice for orders 2–3, and the sampled loop's spectral
radius over the speed range.

Usage: ``python examples/judder_afc_acceptance.py``; the last line is one JSON object.
"""

from __future__ import annotations

import json
import math

import embcore
import numpy as np
from embcore import judder
from embcore.reproduce.ch7 import at_samples, input_power, run_afc

P = embcore.Params.optimised()
TWO_PI = 2.0 * math.pi
TB_R = 150.0
WINDOW = (8.0, 12.0 + 1e-9)
GATES = {1: 0.45, 2: 0.18, 3: 0.05}
WHEELS = {
    "1 Hz": judder.WheelSpeed.constant(hz=1.0),
    "7 Hz": judder.WheelSpeed.constant(hz=7.0),
    "6 Hz at -2 rad/s^2": judder.WheelSpeed.ramp(initial_hz=6.0, acceleration=-2.0),
}


def acceptance(profile: judder.BtvProfile) -> list[dict[str, object]]:
    rows: list[dict[str, object]] = []
    print(f"{'wheel':19} {'order':>5} {'nRMSE 250Hz %':>13} {'1 kHz %':>8} {'gate %':>6} {'mean e_b':>9} "
          f"{'h1..h3 left':>20} {'P mean W':>9} {'P peak W':>9} {'Fcl_r min..max N':>17}")
    for name, wheel in WHEELS.items():
        base_full = run_afc(wheel, profile, TB_R, None, 12.0)
        base = at_samples(base_full)
        initial = float(np.mean(base.window(0.0, 1.0).brake_torque_error))
        p0 = input_power(base_full.window(*WINDOW))
        rows.append({"wheel": name, "order": 0, "initial_offset": initial, "power_mean": p0[0], "power_peak": p0[1]})
        print(f"{name:19} {'none':>5} {'':>13} {'':>8} {'':>6} {initial:9.3f} {'':>20} {p0[0]:9.3f} {p0[1]:9.2f}")
        for n in (1, 2, 3):
            full = run_afc(wheel, profile, TB_R, n, 12.0)
            run = at_samples(full)
            fast = at_samples(run_afc(wheel, profile, TB_R, n, 12.0, sample_time=1e-3), 1e-3)
            m = judder.judder_metrics(run, base, window=WINDOW)
            m_fast = judder.judder_metrics(fast, at_samples(base_full, 1e-3), window=WINDOW)
            tail = run.window(*WINDOW)
            left = judder.harmonic_amplitudes(tail.disc_angle, tail.brake_torque_error, 3) / np.array(profile.amplitudes)
            mean_p, peak_p = input_power(full.window(*WINDOW))
            f = full.clamp_force_reference
            rows.append({
                "wheel": name, "order": n, "normalised_rmse": m.normalised_rmse, "normalised_rmse_1khz": m_fast.normalised_rmse,
                "gate": GATES[n], "mean_error": m.mean_error, "harmonics_left": left.tolist(), "power_mean": mean_p,
                "power_peak": peak_p, "force_reference_min": float(f.min()), "force_reference_max": float(f.max()),
                "pass": bool(m.normalised_rmse <= GATES[n] and abs(m.mean_error) <= 0.5 and np.all(left[:n] <= 0.05)
                             and abs(m.normalised_rmse - m_fast.normalised_rmse) <= 0.01 and f.min() > 0 and f.max() < P.Fcl_max),
            })
            print(f"{name:19} {n:5d} {100 * m.normalised_rmse:13.2f} {100 * m_fast.normalised_rmse:8.2f} {100 * GATES[n]:6.0f} "
                  f"{m.mean_error:9.4f} {np.array2string(left, precision=4):>20} {mean_p:9.3f} {peak_p:9.2f} {f.min():8.0f}..{f.max():.0f}")
    return rows


def linear_model(corner: judder.BrakeCorner, profile: judder.BtvProfile) -> list[dict[str, object]]:
    print("\nlinear design model (6.1) vs the sampled-loop prediction (constant speed, 12-16 s of 16 s)")
    rows: list[dict[str, object]] = []
    for hz in (1.0, 7.0):
        dyno = judder.Dynamometer(profile, judder.WheelSpeed.constant(hz=hz))
        base = judder.simulate_judder(P, dyno, None, 16.0, torque_reference=TB_R, compensator_rate=250.0)
        for n in (1, 2, 3):
            design = judder.AfcDesign.with_gain(corner, n, 3.0)
            run = judder.simulate_judder(P, dyno, design.compensator(), 16.0, torque_reference=TB_R)
            sim = judder.judder_metrics(run, base, window=(12.0, 16.0 + 1e-9)).normalised_rmse
            pred = design.predicted_normalised_rmse(profile.amplitudes, TWO_PI * hz, 4e-3, plant_gain=1 / 0.9)
            rows.append({"hz": hz, "order": n, "simulated": sim, "predicted": pred})
            print(f"  {hz:g} Hz order {n}: simulated {100 * sim:6.3f} %, predicted {100 * pred:6.3f} %")
    return rows


def gain_choice(corner: judder.BrakeCorner) -> dict[str, object]:
    print("\ngain choice: decay-rate LMI (7.14) at g = 3, frozen decay and sampled-loop radius over 0.5-10 Hz, -5..0 rad/s^2")
    out: dict[str, object] = {}
    speeds = TWO_PI * np.linspace(0.5, 10.0, 20)
    for n in (1, 2, 3):
        full = judder.DecayRateLmi(corner, n).bound(3.0, tolerance=1e-3).alpha
        narrow = judder.DecayRateLmi(corner, n, (TWO_PI, TWO_PI * 7.0)).bound(3.0, tolerance=1e-3).alpha
        design = judder.AfcDesign.with_gain(corner, n, 3.0)
        frozen = min(design.frozen_decay_rate(w, a) for w in speeds for a in (-5.0, 0.0))
        radius = max(design.spectral_radius(w, 4e-3, plant_gain=1 / 0.9) for w in speeds)
        out[f"order{n}"] = {"alpha_0.5_10hz": full, "alpha_1_7hz": narrow, "min_frozen_decay": frozen, "max_spectral_radius_250hz": radius}
        print(f"  order {n}: α(0.5-10 Hz) = {full:.4f}, α(1-7 Hz) = {narrow:.4f} 1/s; slowest frozen decay {frozen:.3f} 1/s; "
              f"max spectral radius at 250 Hz {radius:.5f}")
    return out


def main() -> None:
    profile = judder.BtvProfile.reference()
    corner = judder.BrakeCorner.from_ntoc(P, TB_R)
    out: dict[str, object] = {"acceptance": acceptance(profile)}
    out["linear_model"] = linear_model(corner, profile)
    out["gain_choice"] = gain_choice(corner)
    print(json.dumps(out, default=float))


if __name__ == "__main__":
    main()
