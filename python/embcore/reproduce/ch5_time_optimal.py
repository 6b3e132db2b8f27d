"""Chapter 5 reproductions built on the time-optimal solution (Sec. 5.1): fig5.1, fig5.2, the gain
studies fig5.13 and fig5.14, and the rise-time comparison fig5.20."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from embcore import metrics
from embcore.control import CascadedPi, Ntoc, NtocGains, ScheduledLayer, TimeOptimalFeedback, ntoc_gains_from_lqr, tune_baseline_pi
from embcore.errors import ParameterError
from embcore.control.time_optimal import AngleRamp, time_optimal

from . import Reproduction, register
from .ch5 import START, P, closed_loop_step, step_metrics
from .figure import figure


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
    with figure(folder, "fig5.1.png", rep) as fig:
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
    with figure(folder, "fig5.2.png", rep) as fig:
        a, b = fig.subplots(2, 1, sharex=True)
        a.plot(r.time, r.motor_angle, label="θ")
        a.plot(r.time, r.reference_angle, "--", label="θ_r")
        a.legend()
        b.plot(r.time, r.motor_speed, label="ω")
        b.plot(r.time, r.motor_torque * 100, label="100·Tm")
        b.legend()
        b.set_xlabel("t [s]")
    return rep


def _gain_set(rho: float, gamma: float) -> NtocGains | None:
    try:
        return ntoc_gains_from_lqr(P, rho, gamma)
    except ParameterError:
        return None


@register("fig5.13")
def fig5_13(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.13", "2 kN set-point responses of the simplified NTOC for LQR-tuned gains (from contact)")
    sweeps = [("rho", [0.1e-8, 2.5e-8, 5e-8, 10e-8], 0.05), ("gamma", [0.001, 0.02, 0.03, 0.05], 5e-8)]
    with figure(folder, "fig5.13.png", rep) as fig:
        axes = fig.subplots(1, 2, sharey=True)
        for ax, (kind, values, fixed) in zip(axes, sweeps):
            rises = []
            for v in values:
                rho, gamma = (v, fixed) if kind == "rho" else (fixed, v)
                g = _gain_set(rho, gamma)
                if g is None:
                    rep.add(f"rho={rho:.2g}, gamma={gamma:g}: gains", "invalid (oscillates)", "rejected (omega_sat < 0)", "must be rejected", True)
                    continue
                r = closed_loop_step(Ntoc(P, g), 2e3, start=0.0)
                m = step_metrics(r, 0.0, 2e3)
                rises.append((v, m.rise_time))
                label = f"rho={rho:.2g}, gamma={gamma:g} (s_sat {g.s_sat:.2f}, omega_sat {g.omega_sat:.0f})"
                rep.add(f"{label}: rise [s] / overshoot", None, f"{m.rise_time:.4f} / {m.overshoot:.4f}", "reported", None)
                ax.plot(r.time, r.clamp_force, label=f"{kind} = {v:g}")
            ax.set_xlabel("t [s]")
            ax.set_title(f"{'gamma' if kind == 'rho' else 'rho'} = {fixed:g}")
            ax.legend()
            if kind == "rho":
                slower = all(a[1] <= b[1] for a, b in zip(rises, rises[1:]))
                rep.add("rise time grows with rho", "yes", "yes" if slower else "no", "monotone", slower)
        axes[0].set_ylabel("Fcl [N]")
    return rep


def _energy_window(r, start: float = 0.0, end: float = 0.15) -> float:  # type: ignore[no-untyped-def]
    keep = (r.time >= start) & (r.time <= end)
    return metrics.energy(r.time[keep], r.voltage[keep], r.current[keep])


@register("fig5.14")
def fig5_14(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.14", "Rise time and energy of a 2 kN step (from contact): time-optimal vs NTOC over rho")
    rhos = np.linspace(1e-8, 10e-8, 4 if quick else 10)
    toc = closed_loop_step(TimeOptimalFeedback(P), 2e3, start=0.0)
    optimal_rise = metrics.rise_time(*_time_optimal_2kn())
    rep.add("time-optimal rise time [s] (shooting)", None, optimal_rise, "reported", None)
    rep.add("time-optimal feedback energy, first 0.15 s [J]", None, _energy_window(toc), "reported", None)
    curves = {}
    for gamma in (0.02, 0.03):
        rises, energies = [], []
        for rho in rhos:
            g = _gain_set(float(rho), gamma)
            assert g is not None
            r = closed_loop_step(Ntoc(P, g), 2e3, start=0.0)
            rises.append(step_metrics(r, 0.0, 2e3).rise_time)
            energies.append(_energy_window(r))
        curves[gamma] = (np.array(rises), np.array(energies))
        rep.add(f"gamma={gamma}: rise time over rho [s]", "0.045–0.075", f"{min(rises):.4f}–{max(rises):.4f}", "reported", None)
        rep.add(f"gamma={gamma}: energy over rho [J]", "10–25", f"{min(energies):.2f}–{max(energies):.2f}", "reported", None)
        above = bool(np.all(np.array(rises) >= optimal_rise))
        rep.add(f"gamma={gamma}: NTOC never faster than time-optimal", "yes", "yes" if above else "no", "must hold", above)
        trade = bool(rises[-1] > rises[0] and energies[-1] < energies[0])
        rep.add(f"gamma={gamma}: larger rho is slower and uses less energy", "yes", "yes" if trade else "no", "trend of Fig. 5.14", trade)
    rep.notes.append("Energy: ∫ max(vq·iq, 0) dt over the first 0.15 s of the step (embcore.metrics); the thesis does not define its energy.")
    with figure(folder, "fig5.14.png", rep) as fig:
        a, b = fig.subplots(2, 1, sharex=True)
        for gamma, (rise_curve, energy_curve) in curves.items():
            a.plot(rhos, rise_curve, "o-", label=f"NTOC gamma = {gamma}")
            b.plot(rhos, energy_curve, "o-", label=f"NTOC gamma = {gamma}")
        a.axhline(optimal_rise, color="k", ls="--", label="time-optimal")
        a.set_ylabel("rise time [s]")
        b.set_ylabel("energy [J]")
        b.set_xlabel("rho")
        a.legend()
    return rep


def _time_optimal_2kn() -> tuple[np.ndarray, np.ndarray, float, float]:
    r = time_optimal(P, (0.0, 0.0), (float(P.motor_angle(2e3)), 0.0))
    return r.time, r.clamp_force, 0.0, 2e3


@register("fig5.20")
def fig5_20(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.20", "Rise time of steps from 0.4 kN: time-optimal, NTOC (1 kHz, 250 Hz), baseline PI, scheduled-layer NTOC")
    targets = [1e3, 2e3, 5e3, 10e3, 20e3, 30e3]
    pi = CascadedPi(tune_baseline_pi(P))
    thesis_ntoc, scheduled = Ntoc(P), Ntoc(P, boundary_layer=ScheduledLayer())
    curves: dict[str, list[float]] = {k: [] for k in ("time-optimal", "NTOC 1000 Hz", "NTOC 250 Hz", "baseline PI", "scheduled NTOC")}
    for target in targets:
        optimal = time_optimal_rise_time(START, target)
        curves["time-optimal"].append(optimal)
        label = f"{START / 1e3:.1f}→{target / 1e3:.0f} kN"
        for rate in (1000.0, 250.0):
            m = step_metrics(closed_loop_step(thesis_ntoc, target, rate=rate), START, target)
            curves[f"NTOC {rate:.0f} Hz"].append(m.rise_time)
            ratio = m.rise_time / optimal
            name = f"{rate:.0f} Hz {label}"
            if rate == 1000.0 and target >= 5e3:
                limit = 1.05 if target >= 10e3 else 1.10
                rep.add(f"{name} NTOC rise / time-optimal", {5e3: 1.05}.get(target, 1.0), ratio, f"≤ {limit}", ratio <= limit)
            else:
                rep.add(f"{name} NTOC rise / time-optimal", {1e3: 5.5, 2e3: 2.9}.get(target) if rate == 1000.0 else None, ratio, "reported", None)
            rep.add(f"{name} NTOC overshoot", None, m.overshoot, "< 0.03" if rate == 1000.0 else "reported", m.overshoot < 0.03 if rate == 1000.0 else None)
            rep.add(f"{name} NTOC hold chatter [1/s]", 0.0, m.hold_chatter_rate, "= 0", m.hold_chatter_rate == 0)
            rep.add(f"{name} NTOC peak speed [rad/s]", 300.0, m.peak_speed, "reported", None)
        curves["baseline PI"].append(step_metrics(closed_loop_step(pi, target), START, target).rise_time)
        rs = closed_loop_step(scheduled, target)
        ms = step_metrics(rs, START, target)
        curves["scheduled NTOC"].append(ms.rise_time)
        if target < 5e3:
            ratio = ms.rise_time / optimal
            rep.add(f"{label} scheduled NTOC rise / time-optimal", 1.12 if target == 1e3 else 1.17, ratio, "≤ 1.25", ratio <= 1.25)
            rep.add(f"{label} scheduled NTOC overshoot", None, ms.overshoot, "< 0.02", ms.overshoot < 0.02)
            hold = rs.torque_reference[rs.time > 0.3]
            saturated = bool(np.any(np.abs(hold) >= P.Tm_max - 1e-9))
            rep.add(f"{label} scheduled NTOC hold torque reaches ±Tm_max", "no", "yes" if saturated else "no", "no", not saturated)
        else:
            mt = step_metrics(closed_loop_step(thesis_ntoc, target), START, target)
            same = abs(ms.rise_time - mt.rise_time) < 1e-9 and abs(ms.overshoot - mt.overshoot) < 1e-9
            rep.add(f"{label} scheduled NTOC identical to the thesis NTOC", "yes", "yes" if same else "no", "identical", same)
    rep.notes.append("'thesis' column for ratios: the cross-check values of docs/modelling/readings.md#rise-time-against-time-optimal (5.5 / 2.9 / 1.05 / 0.98–1.00; scheduled 1.12 / 1.17).")
    with figure(folder, "fig5.20.png", rep) as fig:
        ax = fig.subplots()
        for name, values in curves.items():
            ax.plot(np.array(targets) / 1e3, values, "o-", label=name)
        ax.set_xlabel("Fcl_r [kN]")
        ax.set_ylabel("rise time 0–95 % [s]")
        ax.legend()
    return rep
