"""Chapter 5 reproductions that need the time-optimal solution (Sec. 5.1): fig5.1, fig5.2, fig5.13."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from embcore import metrics
from embcore.control import Ntoc
from embcore.control.time_optimal import AngleRamp, time_optimal

from . import Reproduction, register
from .ch5 import START, P, _figure, _metrics, _step


def time_optimal_rise_time(start: float, target: float) -> float:
    """0–95 % clamp-force rise time of the time-optimal set-point manoeuvre [s]."""
    theta0 = float(P.motor_angle(start))
    result = time_optimal(P, (theta0, 0.0), (float(P.motor_angle(target)), 0.0))
    return metrics.rise_time(result.time, result.clamp_force, start, target)


@register("fig5.1")
def fig5_1(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.1", "Time-optimal set-point control from (0, 10) to (5.12, 0)")
    r = time_optimal(P, (0.0, 10.0), (5.12, 0.0))
    switch = r.switch_times[0]
    rep.add("switch time [s]", 0.0232, switch, "±1 %", abs(switch / 0.0232 - 1) <= 0.01)
    rep.add("final time [s]", 0.0436, r.final_time, "±1 %", abs(r.final_time / 0.0436 - 1) <= 0.01)
    rep.add("number of switches", 1.0, float(len(r.switch_times)), "= 1", len(r.switch_times) == 1)
    rep.add("Pontryagin conditions", "hold", "hold" if r.pontryagin.satisfied(1e-4) else "violated", "residual ≤ 1e-4", r.pontryagin.satisfied(1e-4))
    with _figure(folder, "fig5.1.png", rep) as fig:
        a, b, c = fig.subplots(3, 1, sharex=True)
        a.plot(r.time, r.motor_angle)
        a.set_ylabel("θ [rad]")
        b.plot(r.time, r.motor_speed)
        b.set_ylabel("ω [rad/s]")
        c.plot(r.time, r.motor_torque)
        c.set_ylabel("Tm [N·m]")
        c.set_xlabel("t [s]")
    return rep


@register("fig5.2")
def fig5_2(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.2", "Time-optimal tracking of (1.92 + 185 t, 185) from (0, 10), velocity limit 300 rad/s")
    r = time_optimal(P, (0.0, 10.0), AngleRamp(1.92, 185.0), velocity_limit=300.0)
    singular = [a for a in r.arc_times if a[2] == "singular"]
    entry, leave = (singular[0][0], singular[0][1]) if singular else (float("nan"), float("nan"))
    for name, thesis, ours in (("velocity limit reached [s]", 0.0312, entry), ("singular arc ends [s]", 0.0506, leave), ("final time [s]", 0.060, r.final_time)):
        rep.add(name, thesis, ours, "±2 %", bool(abs(ours / thesis - 1) <= 0.02))
    on_arc = (r.time > entry) & (r.time < leave)
    tm = r.motor_torque[on_arc]
    rep.add("Tm_cv on the arc [N·m]", "0.48–0.55", f"{tm.min():.3f}–{tm.max():.3f}", "within 0.46–0.57", bool(tm.size and tm.min() >= 0.46 and tm.max() <= 0.57))
    with _figure(folder, "fig5.2.png", rep) as fig:
        a, b = fig.subplots(2, 1, sharex=True)
        a.plot(r.time, r.motor_angle, label="θ")
        a.plot(r.time, r.reference_angle, "--", label="θ_r")
        a.legend()
        b.plot(r.time, r.motor_speed, label="ω")
        b.plot(r.time, r.motor_torque * 100, label="100·Tm")
        b.legend()
        b.set_xlabel("t [s]")
    return rep


@register("fig5.13")
def fig5_13(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.13", "Simplified NTOC vs time-optimal rise time, steps from 0.4 kN, full-order plant")
    targets = [1e3, 2e3, 5e3, 10e3, 20e3, 30e3]
    rows = []
    for rate in (1000.0, 250.0):
        for target in targets:
            optimal = time_optimal_rise_time(START, target)
            ntoc = _step(Ntoc(P), target, rate=rate)
            m = _metrics(ntoc, START, target)
            ratio = m.rise_time / optimal
            label = f"{rate:.0f} Hz {START / 1e3:.1f}→{target / 1e3:.0f} kN"
            rows.append((rate, target, ratio))
            if rate == 1000.0 and target >= 10e3:
                rep.add(f"{label} rise / time-optimal", 1.0, ratio, "≤ 1.05", ratio <= 1.05)
            elif rate == 1000.0 and target == 5e3:
                rep.add(f"{label} rise / time-optimal", 1.0, ratio, "≤ 1.10", ratio <= 1.10)
            else:
                rep.add(f"{label} rise / time-optimal", None, ratio, "reported", None)
            if rate == 1000.0:
                rep.add(f"{label} overshoot", None, m.overshoot, "< 0.03", m.overshoot < 0.03)
            else:
                rep.add(f"{label} overshoot", None, m.overshoot, "reported", None)
            rep.add(f"{label} hold chatter [1/s]", None, m.hold_chatter_rate, "= 0", m.hold_chatter_rate == 0)
            rep.add(f"{label} peak speed [rad/s]", 300.0, m.peak_speed, "reported", None)
    data = np.array(rows)
    with _figure(folder, "fig5.13.png", rep) as fig:
        ax = fig.subplots()
        for rate in (1000.0, 250.0):
            sel = data[:, 0] == rate
            ax.semilogx(data[sel, 1] / 1e3, data[sel, 2], "o-", label=f"NTOC at {rate:.0f} Hz")
        ax.axhline(1.0, color="k", lw=0.5)
        ax.set_xlabel("target [kN]")
        ax.set_ylabel("rise time / time-optimal")
        ax.legend()
    return rep
