"""Beyond Chapter 6: the LPV compensator with Tustin computed online at 1 kHz (``lpv.online``),
switching it on and off (``lpv.switching``) and production-car sensing (``lpv.sensing``).

Scenario as :mod:`embcore.reproduce.ch6` (Tb_r = 100 N·m, μ̂ = 0.9·μ, ``reference`` BTV).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from embcore import judder
from embcore.judder import JudderResult, ProductionSensing, QuarterVehicle, VehicleResult

from . import Reproduction, register
from .ch5 import P
from .ch6 import PROFILE, WINDOW, corner, designs, force_bounds_item, run
from .figure import figure

#: The issue's goal for the online Tustin step, order 2 [ns].
GOAL_NS = 2000.0


@register("lpv.online")
def lpv_online(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("lpv.online", "Orders 2 and 3 with Tustin (6.41) recomputed online every 1 ms step: cost and normalised RMSE")
    ds = designs(corner(), (2, 3))
    steps = 20_000 if quick else 1_000_000
    base = run(None, model="full")
    ramp = judder.Dynamometer(wheel=judder.WheelSpeed.ramp(initial_hz=6.0, acceleration=-2.0))
    ramp_base = judder.simulate_judder(P, ramp, None, 12.0, model="full")
    costs: dict[str, list[float]] = {}
    for n, d in ds.items():
        floor = PROFILE.unmodelled_share(n)
        for method in ("tustin", "tustin-prewarped", "euler"):
            cost = min(d.compensator(method, 1e-3).time_steps(steps) for _ in range(3))
            costs.setdefault(method, []).append(cost)
            if method == "tustin" and n == 2:
                rep.add("order 2 Tustin: cost per step [ns]", None, cost, f"≤ {GOAL_NS:.0f} (issue goal)", cost <= GOAL_NS)
            else:
                rep.add(f"order {n} {method}: cost per step [ns]", None, cost, "reported", None)
        rep.add(f"order {n} Tustin: share of the 1 ms period", None, costs["tustin"][-1] * 1e-6, "reported", None)
        gated = "tustin" if n == 2 else "tustin-prewarped"
        for method in ("tustin", "tustin-prewarped"):
            r = run(d, method=method, model="full")
            value = judder.judder_metrics(r, base, window=WINDOW).normalised_rmse
            tolerance = f"floor {floor:.4f} ± 0.02" if method == gated else "reported (order 3 literal: frequency warping, see table6.1)"
            rep.add(f"order {n} {method}, 5 Hz, full plant: normalised RMSE", None, value, tolerance,
                    abs(value - floor) <= 0.02 if method == gated else None)
            online = d.compensator(method, 1e-3)  # type: ignore[arg-type]
            r = judder.simulate_judder(P, ramp, online, 12.0, model="full")
            value = judder.judder_metrics(r, ramp_base, window=(8.0, 12.0)).normalised_rmse
            rep.add(f"order {n} {method}, 6 Hz at −2 rad/s², full plant: normalised RMSE 8–12 s", None, value,
                    tolerance, abs(value - floor) <= 0.02 if method == gated else None)
    rep.notes.append(
        "Cost: LpvCompensator.time_steps — the whole run-time step in Rust (acceleration estimator (6.35), Ac and Cc "
        "rebuilt from (ω_d, α̂_d), the Tustin solve of (6.41), output limits) on a decelerating 5 Hz wheel, best of 3; "
        "machine shared with other jobs. benchmarks/judder.py gives the same figures with a numpy baseline."
    )
    with figure(folder, "lpv.online.png", rep) as fig:
        ax = fig.subplots()
        for method, values in costs.items():
            ax.plot(list(ds), values, "o-", label=method)
        ax.axhline(GOAL_NS, color="k", ls="--", label="goal (order 2 Tustin)")
        ax.set_yscale("log")
        ax.set_xlabel("order")
        ax.set_ylabel("ns per step")
        ax.legend()
    return rep


def _jump(r: JudderResult, at: float, span: float = 0.1) -> tuple[float, float]:
    """Largest |ΔTm| per record step and largest |Tm| within ``span`` s after ``at`` [N·m]."""
    part = r.window(at - 0.002, at + span)
    return float(np.max(np.abs(np.diff(part.motor_torque)))), float(np.max(np.abs(part.motor_torque)))


@register("lpv.switching")
def lpv_switching(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("lpv.switching", "Switching the LPV compensator on (4 s) and off (14 s): motor-torque jump, full plant, 5 Hz")
    ds = designs(corner(), (1, 2, 3))
    on, off, end = 4.0, 14.0, 18.0
    runs = {}
    for n, d in ds.items():
        rig = judder.start_judder(P, judder.Dynamometer(), d.compensator("tustin", 1e-3), model="full", compensating=False, record_rate=5000.0)
        first = rig.advance(on)
        rig.set_compensating(True)
        second = rig.advance(off - on)
        rig.set_compensating(False)
        r = JudderResult.concatenate([first, second, rig.advance(end - off, final_row=True)])
        runs[n] = r
        steady = r.window(off - 4.0, off)
        steady_jump = float(np.max(np.abs(np.diff(steady.motor_torque))))
        steady_peak = float(np.max(np.abs(steady.motor_torque)))
        rep.add(f"order {n}: steady compensated max |ΔTm| per 0.2 ms / max |Tm| [N·m]", None, f"{steady_jump:.4f} / {steady_peak:.4f}", "reported", None)
        for label, at in (("on", on), ("off", off)):
            jump, peak = _jump(r, at)
            i = int(np.searchsorted(r.time, at))
            force_step = float(abs(r.clamp_force_reference[i] - r.clamp_force_reference[i - 1]))
            rep.add(f"order {n} switch {label}: max |ΔTm| per 0.2 ms within 0.1 s [N·m]", None, jump, "reported", None)
            rep.add(f"order {n} switch {label}: Fcl_r step [N]", None, force_step, "reported", None)
            rep.add(f"order {n} switch {label}: max |Tm| within 0.1 s [N·m]", None, peak, f"≤ Tm_max = {P.Tm_max:g}", peak <= P.Tm_max)
    force_bounds_item(rep, list(runs.values()))
    rep.notes.append(
        "Switching on starts the compensator from a reset state (its output is Fcl_ff plus the Tustin feed-through "
        "Dd·e_b); switching off returns Fcl_r to Fcl_ff = Tb_r/(2·μ̂·rd), a step of the compensating force present at "
        "that instant. Motor torque recorded at 5 kHz (the current-loop rate)."
    )
    with figure(folder, "lpv.switching.png", rep) as fig:
        axes = fig.subplots(2, 2)
        for j, at in enumerate((on, off)):
            for n, r in runs.items():
                part = r.window(at - 0.3, at + 0.5)
                axes[0][j].plot(part.time, part.clamp_force_reference, lw=0.7, label=f"order {n}")
                axes[1][j].plot(part.time, part.motor_torque, lw=0.7)
            axes[0][j].axvline(at, color="k", lw=0.5)
            axes[1][j].axvline(at, color="k", lw=0.5)
            axes[1][j].set_xlabel("t [s]")
        axes[0][0].set_ylabel("Fcl_r [N]")
        axes[1][0].set_ylabel("Tm [N·m]")
        axes[0][0].legend(fontsize=7)
    return rep


#: (label, sensing) of the production-car cases; defaults: 3 mg noise, 2 mg bias, 50 Hz; 48 teeth, 0.5 % pitch error.
SENSING_CASES = (
    ("ideal torque sensor and wheel speed", ProductionSensing()),
    ("torque from deceleration", ProductionSensing(torque="deceleration")),
    ("torque from deceleration, no bias", ProductionSensing(torque="deceleration", accelerometer_bias=0.0)),
    ("torque from deceleration, 10× noise (0.3 m/s²)", ProductionSensing(torque="deceleration", accelerometer_noise_std=0.3)),
    ("torque from deceleration, 10 Hz low-pass", ProductionSensing(torque="deceleration", accelerometer_bandwidth=10.0)),
    ("tone wheel (48 teeth, 0.5 % pitch error)", ProductionSensing(speed="tone-wheel")),
    ("tone wheel, 2 % pitch error", ProductionSensing(speed="tone-wheel", pitch_error=0.02)),
    ("deceleration torque and tone wheel", ProductionSensing(torque="deceleration", speed="tone-wheel")),
)


def _vehicle_nrmse(r: VehicleResult, base: VehicleResult) -> float:
    return judder.normalised_rmse(r.window(*WINDOW).brake_torque_error, base.window(*WINDOW).brake_torque_error)


@register("lpv.sensing")
def lpv_sensing(folder: Path, quick: bool) -> Reproduction:
    vehicle = QuarterVehicle()
    rep = Reproduction("lpv.sensing", "Production-car sensing: no torque sensor, no disc encoder (quarter vehicle on a "
                       f"{100 * vehicle.grade(100.0):.1f} % descent at 5 Hz, Tb_r = 100 N·m)")
    c = corner()
    ds = designs(c, (2, 3))
    base = judder.simulate_vehicle_judder(P, c, None, 20.0, vehicle=vehicle)
    gain = 1.0 - vehicle.wheel_inertia / vehicle.equivalent_inertia
    results: dict[str, VehicleResult] = {}
    for n, method in ((2, "tustin"), (3, "tustin-prewarped")):
        ideal = float("nan")
        for label, sensing in SENSING_CASES:
            comp = ds[n].compensator(method, 1e-3)  # type: ignore[arg-type]
            r = judder.simulate_vehicle_judder(P, c, comp, 20.0, vehicle=vehicle, sensing=sensing)
            value = _vehicle_nrmse(r, base)
            tail = r.window(*WINDOW)
            mean = float(np.mean(tail.brake_torque_error))
            name = f"order {n} {method}, {label}"
            if sensing == ProductionSensing():
                ideal = value
                floor = PROFILE.unmodelled_share(n)
                rep.add(f"{name}: normalised RMSE", None, value, f"floor {floor:.4f} ± 0.02", abs(value - floor) <= 0.02)
                rep.add(f"{name}: mean e_b [N·m]", None, mean, "|·| ≤ 0.5", abs(mean) <= 0.5)
                continue
            rep.add(f"{name}: normalised RMSE (penalty vs ideal, points)", None, f"{value:.4f} ({100 * (value - ideal):+.2f})", "reported", None)
            if sensing.accelerometer_noise_std > 0.1 and sensing.torque == "deceleration":
                rep.add(f"{name}: mean e_b [N·m]", None, mean, "reported (noise-dominated)", None)
            elif sensing.torque == "deceleration":
                # The loop drives the estimate's mean to Tb_r: the true mean is off by m·r·bias/(1 − J_w/J_eq).
                expected = vehicle.mass * vehicle.wheel_radius * sensing.accelerometer_bias / gain
                rep.add(f"{name}: mean e_b [N·m]", None, mean, f"m·r·bias/(1 − J_w/J_eq) = {expected:.3f} ± 0.1", abs(mean - expected) <= 0.1)
            else:
                rep.add(f"{name}: mean e_b [N·m]", None, mean, "|·| ≤ 0.5", abs(mean) <= 0.5)
            if sensing.speed == "tone-wheel":
                drift = float(tail.integrated_disc_angle[-1] - tail.disc_angle[-1])
                rep.add(f"{name}: integrated disc-angle drift at 20 s [rad]", None, drift, "reported (an AFC would need it)", None)
            if n == 2:
                results[label] = r
    rep.notes += [
        "Vehicle: one corner, m = 400 kg, r = 0.3 m, J_w = 1 kg·m², rolling without slip down a grade whose downhill "
        "torque equals Tb_r, so the compensated mean speed holds; EMB = the closed-loop model (6.1); compensator at 1 kHz.",
        "Torque estimate: T̂b = −m·r·f̃ from a body accelerometer (specific force, so the grade drops out), first-order "
        "low-pass; it sees the BTV scaled by 1 − J_w/J_eq and shifts the mean by its bias. Not modelled: tyre slip and "
        "compliance, suspension pitch, the other corners' BTV in the same accelerometer.",
        "Wheel speed: ABS tone wheel, speed = pitch / time between the last two edges, held between edges. The LPV needs "
        "no disc angle; the integrated-angle drift is reported here, its cost to the AFC of Ch. 7 in afc.sensing.",
        "Penalty = normalised RMSE with production sensing − with ideal sensors, same seed (0), 16–20 s of 20 s.",
    ]
    with figure(folder, "lpv.sensing.png", rep) as fig:
        a, b = fig.subplots(2, 1, sharex=True)
        for label, r in results.items():
            if label.startswith(("ideal", "deceleration torque and")):
                tail = r.window(*WINDOW)
                a.plot(tail.time, tail.brake_torque, lw=0.6, label=label)
                b.plot(tail.time, tail.measured_brake_torque - tail.brake_torque, lw=0.6)
        a.set_ylabel("Tb [N·m]")
        b.set_ylabel("T̂b − Tb [N·m]")
        b.set_xlabel("t [s]")
        a.legend(fontsize=7)
    return rep
