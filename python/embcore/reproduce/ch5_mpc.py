"""Chapter 5, Sec. 5.3 reproductions: the NMPC's law, horizons, weights, energy front and
responses (Fig. 5.24–5.28), on the full-order plant at 250 Hz
(docs/modelling/control.md#model-predictive-control, docs/modelling/readings.md#chapter-5-clamp-force-control)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from embcore import metrics
from embcore.control import (
    ClampForceController,
    MpcSettings,
    Nmpc,
    Ntoc,
    Step,
    TimeOptimalFeedback,
    nmpc_solve_batch,
    ntoc_gains_from_lqr,
    simulate_closed_loop,
)
from embcore.sim.closed_loop import ClosedLoopResult

from . import Reproduction, register
from .ch5 import START, P
from .ch5_time_optimal import time_optimal_rise_time
from .figure import figure

MPC_RATE = 250.0
RECORD_RATE = 5000.0  # 0.2 ms resolution of the rise time
ENERGY_WINDOW = 0.15  # [s], as fig5.14
NTOC_GAMMAS = (0.02, 0.03)  # the legends' 0.2 / 0.3 (docs/modelling/readings.md#legends-of-the-energy-figures)


def mpc_step(controller: ClampForceController, start: float, target: float, *, rate: float = MPC_RATE, duration: float = 0.3) -> ClosedLoopResult:
    """A step from ``start`` (0: at contact) on the full-order plant, recorded at 5 kHz."""
    x0 = (float(P.motor_angle(start)), 0.0) if start > 0 else (0.0, 0.0)
    return simulate_closed_loop(P, controller, Step(target, initial=start), duration, x0=x0, control_rate=rate, record_rate=RECORD_RATE)


def rise_and_overshoot(r: ClosedLoopResult, start: float, target: float) -> tuple[float, float]:
    """0–95 % rise time [s] and overshoot [-] of a step."""
    return metrics.rise_time(r.time, r.clamp_force, start, target), metrics.overshoot(r.clamp_force, start, target)


def step_energy(r: ClosedLoopResult) -> float:
    """∫ max(vq·iq, 0) dt over the first 0.15 s [J] (the fig5.14 definition)."""
    keep = r.time <= ENERGY_WINDOW
    return metrics.energy(r.time[keep], r.voltage[keep], r.current[keep])


@register("fig5.24")
def fig5_24(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.24", "NMPC torque deviation map ΔTm(Fcl, ω, Tm(k−1)) at Fcl_r = 13 kN (thesis grid axes)")
    reference = 13e3
    force = np.linspace(0.0, 33e3, 18 if quick else 34)
    speed = np.linspace(-330.0, 330.0, 12 if quick else 23)
    hold = P.N * reference  # the load torque at the reference
    torques = (-1.5, 0.0, hold, 1.5)
    maps = {}
    for tm in torques:
        f, w = np.meshgrid(force, speed, indexing="ij")
        s = nmpc_solve_batch(P, MpcSettings(), np.full(f.size, reference), motor_speed=w.ravel(), previous_torque=np.full(f.size, tm), clamp_force=f.ravel())
        maps[tm] = s.first_move.reshape(f.shape)
        within = bool(np.all(np.abs(tm + s.first_move) <= P.Tm_max + 1e-12))
        rep.add(f"Tm(k−1) = {tm:.2f}: |Tm(k−1) + ΔTm| ≤ Tm_max", "yes", "yes" if within else "no", "exact", within)
    at_rest = maps[hold][:, np.argmin(np.abs(speed))]
    below, above = force < reference - 1e3, force > reference + 1e3
    pushes = bool(np.all(at_rest[below] > 0) and np.all(at_rest[above] < 0))
    rep.add("at rest, holding torque: ΔTm > 0 below 12 kN and < 0 above 14 kN", "yes", "yes" if pushes else "no", "sign structure", pushes)
    rep.add("range of ΔTm over the map [N·m]", None, f"{min(m.min() for m in maps.values()):.2f} … {max(m.max() for m in maps.values()):.2f}", "reported", None)
    with figure(folder, "fig5.24.png", rep) as fig:
        axes = fig.subplots(2, 2, sharex=True, sharey=True)
        for ax, tm in zip(axes.ravel(), torques):
            im = ax.pcolormesh(force / 1e3, speed, maps[tm].T, shading="nearest", cmap="RdBu_r", vmin=-6, vmax=6)
            ax.set_title(f"Tm(k−1) = {tm:.2f} N·m")
            fig.colorbar(im, ax=ax, label="ΔTm [N·m]", use_gridspec=True)
        for ax in axes[1]:
            ax.set_xlabel("Fcl [kN]")
        for ax in axes[:, 0]:
            ax.set_ylabel("ω [rad/s]")
    return rep


@register("fig5.25")
def fig5_25(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.25", "NMPC rise time and overshoot over Hp (1–25) and Hu (1–3), steps from 0.4 kN to 2 and 20 kN")
    horizons = [2, 3, 4, 10, 20] if quick else list(range(1, 26))
    grid: dict[tuple[float, int, int], tuple[float, float]] = {}
    for target in (2e3, 20e3):
        for hu in (1, 2, 3):
            for hp in horizons:
                if hu <= hp:
                    grid[target, hu, hp] = rise_and_overshoot(mpc_step(Nmpc(P, MpcSettings(hp=hp, hu=hu)), START, target), START, target)
    for target, limit in ((20e3, 0.01), (2e3, 0.05)):
        label = f"{target / 1e3:g} kN"
        rise, over = grid[target, 2, 10]
        rep.add(f"{label}, Hp = 10, Hu = 2: overshoot", None, over, f"≤ {limit:.0%}", over <= limit)
        rep.add(f"{label}, Hp = 10, Hu = 2: rise time [s]", None, rise, "reported", None)
        rep.add(f"{label}: time-optimal rise time [s]", None, time_optimal_rise_time(START, target), "reported", None)
        short = [grid[target, 2, hp] for hp in horizons if 2 <= hp <= 4]
        more = max(o for _, o in short) > over
        faster = min(r for r, _ in short) < rise
        rep.add(f"{label}: Hp ≤ 4 overshoots more than Hp = 10 (Hu = 2)", "yes", f"max {max(o for _, o in short):.3f}", "> Hp = 10", more)
        rep.add(f"{label}: Hp ≤ 4 rises faster than Hp = 10 (Hu = 2)", "yes", f"min {min(r for r, _ in short):.4f} s", "< Hp = 10", faster)
        slow_hu1 = grid[target, 1, 20][0] / grid[target, 2, 20][0]
        grows = grid[target, 1, 20][0] / grid[target, 1, 10][0]
        gated = target == 2e3
        rep.add(f"{label}: Hu = 1 rise / Hu = 2 rise at Hp = 20", None, slow_hu1, "≥ 1.5" if gated else "reported", slow_hu1 >= 1.5 if gated else None)
        rep.add(f"{label}: Hu = 1 rise at Hp = 20 / at Hp = 10", None, grows, "≥ 1.2", grows >= 1.2)
    rep.notes.append("Force error scaled by 100 N in the cost (docs/modelling/readings.md#unit-of-the-force-error-in-the-mpc-cost); rise time 0–95 % at 0.2 ms resolution.")
    with figure(folder, "fig5.25.png", rep) as fig:
        axes = fig.subplots(2, 2, sharex=True)
        for col, target in enumerate((2e3, 20e3)):
            for hu in (1, 2, 3):
                hps = [hp for hp in horizons if (target, hu, hp) in grid]
                values = np.array([grid[target, hu, hp] for hp in hps])
                axes[0, col].plot(hps, values[:, 0], "o-", label=f"Hu = {hu}")
                axes[1, col].plot(hps, 100 * values[:, 1], "o-", label=f"Hu = {hu}")
            axes[0, col].axhline(time_optimal_rise_time(START, target), color="k", ls="--", label="time-optimal")
            axes[0, col].set_title(f"0.4 → {target / 1e3:g} kN")
            axes[1, col].set_xlabel("Hp")
        axes[0, 0].set_ylabel("rise time [s]")
        axes[1, 0].set_ylabel("overshoot [%]")
        axes[0, 0].legend()
    return rep


def _mpc_sweep(ratios: np.ndarray, w_q: float) -> tuple[np.ndarray, np.ndarray]:
    """Rise time and energy of the 2 kN step from contact over W_R/W_Q (W_P = 50, Hp 10, Hu 2)."""
    rises, energies = [], []
    for ratio in ratios:
        r = mpc_step(Nmpc(P, replace(MpcSettings(), w_q=w_q, w_r=float(w_q * ratio))), 0.0, 2e3)
        rises.append(rise_and_overshoot(r, 0.0, 2e3)[0])
        energies.append(step_energy(r))
    return np.array(rises), np.array(energies)


@register("fig5.26")
def fig5_26(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.26", "NMPC rise time and energy of a 2 kN step (from contact) over W_R/W_Q, W_Q ∈ {1, 100}")
    ratios = np.logspace(-2, 2, 5 if quick else 9)
    sweeps = {w_q: _mpc_sweep(ratios, w_q) for w_q in (1.0, 100.0)}
    for w_q, (rises, energies) in sweeps.items():
        slower = bool(rises[-1] > rises[0])
        cheaper = bool(energies[-1] < energies[0])
        rep.add(f"W_Q = {w_q:g}: rise time at W_R/W_Q = 100 vs 0.01 [s]", None, f"{rises[-1]:.4f} vs {rises[0]:.4f}", "slower", slower)
        rep.add(f"W_Q = {w_q:g}: energy at W_R/W_Q = 100 vs 0.01 [J]", None, f"{energies[-1]:.2f} vs {energies[0]:.2f}", "less", cheaper)
        rep.add(f"W_Q = {w_q:g}: energy range [J]", "5–25", f"{energies.min():.2f}–{energies.max():.2f}", "reported", None)
    heavy = ratios >= 10
    (r1, e1), (r100, e100) = sweeps[1.0], sweeps[100.0]
    faster = bool(np.mean(r100[heavy]) < np.mean(r1[heavy]))
    costlier = bool(np.mean(e100[heavy]) > np.mean(e1[heavy]))
    rep.add("W_R/W_Q ≥ 10: larger W_Q rises faster (mean)", "yes", f"{np.mean(r100[heavy]):.4f} vs {np.mean(r1[heavy]):.4f} s", "faster", faster)
    rep.add("W_R/W_Q ≥ 10: larger W_Q uses more energy (mean)", "yes", f"{np.mean(e100[heavy]):.2f} vs {np.mean(e1[heavy]):.2f} J", "more", costlier)
    rep.notes.append("Energy: ∫ max(vq·iq, 0) dt over the first 0.15 s (as fig5.14); W_P = 50, Hp = 10, Hu = 2, 250 Hz.")
    with figure(folder, "fig5.26.png", rep) as fig:
        a, b = fig.subplots(2, 1, sharex=True)
        for w_q, (rises, energies) in sweeps.items():
            a.semilogx(ratios, rises, "o-", label=f"W_Q = {w_q:g}")
            b.semilogx(ratios, energies, "o-", label=f"W_Q = {w_q:g}")
        a.set_ylabel("rise time [s]")
        b.set_ylabel("energy [J]")
        b.set_xlabel("W_R / W_Q")
        a.legend()
    return rep


def energy_at_rise(rises: np.ndarray, energies: np.ndarray, rise: float) -> float:
    """Energy interpolated at ``rise`` between the two nearest points of a front that bracket it
    (nan if none do); points that never rise (inf) are ignored."""
    order = np.argsort(rises)
    t, e = rises[order], energies[order]
    keep = np.isfinite(t)
    t, e = t[keep], e[keep]
    if t.size < 2 or not t[0] <= rise <= t[-1]:
        return float("nan")
    return float(np.interp(rise, t, e))


@register("fig5.27")
def fig5_27(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.27", "Rise time vs energy of a 2 kN step (from contact): time-optimal, NTOC and NMPC")
    target_rise, half_width = 0.07, 0.005
    toc = mpc_step(TimeOptimalFeedback(P), 0.0, 2e3, rate=1000.0)
    toc_point = (rise_and_overshoot(toc, 0.0, 2e3)[0], step_energy(toc))
    rep.add("time-optimal feedback: rise [s] / energy [J]", None, f"{toc_point[0]:.4f} / {toc_point[1]:.2f}", "reported", None)
    fronts: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for gamma in NTOC_GAMMAS:
        rises, energies = [], []
        for rho in np.linspace(1e-8, 10e-8, 5 if quick else 10):
            r = mpc_step(Ntoc(P, ntoc_gains_from_lqr(P, float(rho), gamma)), 0.0, 2e3, rate=1000.0)
            rises.append(rise_and_overshoot(r, 0.0, 2e3)[0])
            energies.append(step_energy(r))
        fronts[f"NTOC γ = {gamma}"] = (np.array(rises), np.array(energies))
    ratios = np.logspace(0, 4, 9 if quick else 17)
    for w_q in (1.0, 100.0):
        fronts[f"MPC W_Q = {w_q:g}"] = _mpc_sweep(ratios, w_q)
    best = {}
    for family in ("NTOC", "MPC"):
        at = [energy_at_rise(*front, target_rise) for name, front in fronts.items() if name.startswith(family)]
        best[family] = float(np.nanmin(at)) if np.any(np.isfinite(at)) else float("nan")
        inside = [e for name, (t, en) in fronts.items() if name.startswith(family) for e in en[np.abs(t - target_rise) <= half_width]]
        rep.add(f"{family}: energy at rise 0.07 s (interpolated, best curve) [J]", None, best[family], "reported", None)
        rep.add(f"{family}: points with rise 0.07 ± 0.005 s", None, f"{len(inside)} (min {min(inside):.2f} J)" if inside else "0", "≥ 1", bool(inside))
    lowest = min(float(np.min(e[np.isfinite(t)])) for t, e in fronts.values())
    rep.add(
        "time-optimal feedback uses the least energy", "yes", f"no: {toc_point[1]:.2f} J vs {lowest:.2f} J", "reported", None,
        erratum="sampled at 1 kHz the time-optimal feedback overshoots and chatters at the set-point; 'least energy' holds for the continuous trajectory",
    )
    rep.notes.append(
        "Sampled at 1 kHz the time-optimal feedback overshoots and chatters between ±Tm_max at the set-point "
        "(fig5.5), which costs energy inside the 0.15 s window; the thesis' 'least energy' is that of the "
        "continuous-time trajectory."
    )
    cheaper = bool(best["MPC"] <= best["NTOC"])
    rep.add("MPC energy ≤ NTOC energy at rise 0.07 s", "yes", f"{best['MPC']:.2f} vs {best['NTOC']:.2f} J", "≤", cheaper)
    for name, (t, e) in fronts.items():
        finite = np.isfinite(t)
        rep.add(f"{name}: rise range [s] / energy range [J]", None, f"{t[finite].min():.4f}–{t[finite].max():.4f} / {e[finite].min():.2f}–{e[finite].max():.2f}", "reported", None)
    rep.notes.append(
        "Energy: ∫ max(vq·iq, 0) dt over the first 0.15 s of the step (embcore.metrics.energy), the electrical input "
        "power the amplifier delivers (regeneration not credited); the thesis does not define its energy. NTOC at 1 kHz "
        "(ρ = 1–10e-8), MPC at 250 Hz (Hp 10, Hu 2, W_P = 50, W_R/W_Q = 1–1e4); tunings that never reach 95 % are left out."
    )
    with figure(folder, "fig5.27.png", rep) as fig:
        ax = fig.subplots()
        for name, (t, e) in fronts.items():
            finite = np.isfinite(t)
            ax.plot(t[finite], e[finite], "o-" if name.startswith("MPC") else "s--", label=name)
        ax.plot(*toc_point, "k*", markersize=12, label="time-optimal")
        ax.axvspan(target_rise - half_width, target_rise + half_width, color="0.9")
        ax.set_xlabel("rise time 0–95 % [s]")
        ax.set_ylabel("energy [J]")
        ax.legend()
    return rep


@register("fig5.28")
def fig5_28(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.28", "2 kN and 20 kN steps from contact: time-optimal feedback, NTOC and NMPC")
    controllers: dict[str, tuple[ClampForceController, float]] = {
        "time-optimal": (TimeOptimalFeedback(P), 1000.0),
        "NTOC": (Ntoc(P), 1000.0),
        "MPC": (Nmpc(P), MPC_RATE),
    }
    runs = {}
    for target in (2e3, 20e3):
        label = f"{target / 1e3:g} kN"
        figures = {}
        for name, (controller, rate) in controllers.items():
            r = mpc_step(controller, 0.0, target, rate=rate, duration=0.4)
            runs[target, name] = r
            figures[name] = metrics.step_metrics(r.time, r.clamp_force, 0.0, target, motor_speed=r.motor_speed, torque=r.torque_reference, hold_from=0.3)
            m = figures[name]
            rep.add(f"{label} {name}: rise [s] / overshoot / hold chatter [1/s]", None, f"{m.rise_time:.4f} / {m.overshoot:.4f} / {m.hold_chatter_rate:.0f}", "reported", None)
        quickest = figures["time-optimal"].rise_time <= min(figures["NTOC"].rise_time, figures["MPC"].rise_time)
        rep.add(f"{label}: time-optimal is the quickest", "yes", "yes" if quickest else "no", "≤ NTOC, MPC", quickest)
        chatter = figures["time-optimal"].hold_chatter_rate
        calm = chatter > 0 and max(figures["NTOC"].hold_chatter_rate, figures["MPC"].hold_chatter_rate) < 0.1 * chatter
        rep.add(f"{label}: time-optimal chatters at the set-point, NTOC and MPC do not", "yes", "yes" if calm else "no", "< 10 % of its rate", calm)
    with figure(folder, "fig5.28.png", rep) as fig:
        axes = fig.subplots(3, 2, sharex="col")
        for col, target in enumerate((2e3, 20e3)):
            for name in controllers:
                r = runs[target, name]
                axes[0, col].plot(r.time, r.clamp_force / 1e3, label=name)
                axes[1, col].plot(r.time, r.motor_speed, label=name)
                axes[2, col].plot(r.time, r.torque_reference, label=name)
            axes[0, col].set_title(f"0 → {target / 1e3:g} kN")
            axes[2, col].set_xlabel("t [s]")
        axes[0, 0].set_ylabel("Fcl [kN]")
        axes[1, 0].set_ylabel("ω [rad/s]")
        axes[2, 0].set_ylabel("Tm [N·m]")
        axes[0, 0].legend()
    return rep
