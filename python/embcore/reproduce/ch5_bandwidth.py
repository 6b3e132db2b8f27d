"""Chapter 5 bandwidth reproductions: fig5.15 (NTOC) and fig5.16 (baseline PI)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from embcore.control import CascadedPi, ClampForceController, Ntoc, Sine, simulate_closed_loop, tune_baseline_pi

from . import Reproduction, register
from .ch5 import P
from .figure import figure

LEVELS = [1e3, 5e3, 10e3, 20e3, 30e3]


def _frequencies(quick: bool) -> np.ndarray:
    return np.array([2.0, 5.0, 10.0, 16.0, 25.0, 40.0]) if quick else np.geomspace(1.0, 60.0, 14)


# The 30 kN level peaks at 33 kN: this study lets references reach 33 kN (the MPC grid's force
# axis also ends there); the stiffness curve stays increasing far beyond.
P_BANDWIDTH = P.replace(Fcl_max=33e3)


def _sine_gain(controller: ClampForceController, level: float, frequency: float) -> float:
    periods = 6
    duration = round((1.0 + periods / frequency) / 2e-4) * 2e-4
    r = simulate_closed_loop(P_BANDWIDTH, controller, Sine(level, 0.1 * level, frequency), duration, record_rate=5000.0, control_rate=1000.0)
    keep = r.time >= duration - periods / frequency
    t, y = r.time[keep], r.clamp_force[keep]
    basis = np.column_stack([np.sin(2 * np.pi * frequency * t), np.cos(2 * np.pi * frequency * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return float(20 * np.log10(np.hypot(coef[0], coef[1]) / (0.1 * level)))


def _minus3(freqs: np.ndarray, gain: np.ndarray) -> float:
    below = np.flatnonzero(gain < -3.0)
    if below.size == 0:
        return float("inf")
    i = below[0]
    if i == 0:
        return float(freqs[0])
    x0, x1 = np.log(freqs[i - 1]), np.log(freqs[i])
    return float(np.exp(x0 + (-3.0 - gain[i - 1]) / (gain[i] - gain[i - 1]) * (x1 - x0)))


def _first_order_lag(controller: ClampForceController, level: float) -> float:
    freqs = np.array([1.0, 2.0, 4.0])
    g = np.array([10 ** (_sine_gain(controller, level, f) / 20) for f in freqs])
    w = 2 * np.pi * freqs
    tau = np.sqrt(np.maximum(1 / g**2 - 1, 0)) / w
    return float(np.median(tau))


def _sweep(make: Callable[[], ClampForceController], freqs: np.ndarray) -> dict[float, np.ndarray]:
    return {level: np.array([_sine_gain(make(), level, f) for f in freqs]) for level in LEVELS}


def _plot(folder: Path, name: str, rep: Reproduction, freqs: np.ndarray, gains: dict[float, np.ndarray]) -> None:
    with figure(folder, name, rep) as fig:
        ax = fig.subplots()
        for level in LEVELS:
            ax.semilogx(freqs, gains[level], "o-", label=f"{level / 1e3:.0f} kN")
        ax.axhline(-3, color="k", lw=0.5)
        ax.set_xlabel("f [Hz]")
        ax.set_ylabel("|Fcl/Fcl_r| [dB]")
        ax.legend()


@register("fig5.15")
def fig5_15(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.15", "Closed-loop bandwidth of the general NTOC (10 % amplitude sines)")
    freqs = _frequencies(quick)
    gains = _sweep(lambda: Ntoc(P_BANDWIDTH, law="general"), freqs)
    for level in LEVELS:
        below = gains[level][freqs < 10.0]
        worst = float(np.max(np.abs(below)))
        rep.add(f"{level / 1e3:.0f} kN: max |gain| below 10 Hz [dB]", 0.0, worst, "≤ 1 dB", worst <= 1.0)
    f3 = {level: _minus3(freqs, gains[level]) for level in LEVELS}
    for level in LEVELS:
        rep.add(f"{level / 1e3:.0f} kN: −3 dB frequency [Hz]", {1e3: 25.0, 30e3: 10.0}.get(level), f3[level], "reported", None)
    rep.add("−3 dB at 30 kN in 10–16 Hz", 10.0, f3[30e3], "10–16 Hz", 10.0 <= f3[30e3] <= 16.0)
    rep.add("−3 dB at 1 kN above 30 Hz", 25.0, f3[1e3], "> 30 Hz", f3[1e3] > 30.0)
    falls = all(f3[a] >= f3[b] for a, b in zip(LEVELS[1:], LEVELS[2:]))
    rep.add("−3 dB falls as the level rises (5→30 kN)", "yes", "yes" if falls else "no", "monotone", falls)
    lag = _first_order_lag(Ntoc(P), 10e3)
    rep.add("simplified NTOC effective first-order lag [s]", None, lag, "reported (docs/modelling/readings.md#bandwidth: ≈ 0.046)", None)
    _plot(folder, "fig5.15.png", rep, freqs, gains)
    return rep


@register("fig5.16")
def fig5_16(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.16", "Closed-loop bandwidth of the baseline PI (10 % amplitude sines)")
    freqs = _frequencies(quick)
    pi_gains = tune_baseline_pi(P)
    gains = _sweep(lambda: CascadedPi(pi_gains), freqs)
    ntoc = _sweep(lambda: Ntoc(P_BANDWIDTH, law="general"), freqs)
    for level in LEVELS:
        f_pi, f_ntoc = _minus3(freqs, gains[level]), _minus3(freqs, ntoc[level])
        rep.add(f"{level / 1e3:.0f} kN: PI −3 dB frequency [Hz]", None, f_pi, "reported", None)
        if level <= 5e3:
            rep.add(f"{level / 1e3:.0f} kN: PI bandwidth < general NTOC's ({f_ntoc:.3g} Hz)", "yes", "yes" if f_pi < f_ntoc else "no", "thesis: NTOC tracks better", f_pi < f_ntoc)
        else:
            rep.add(f"{level / 1e3:.0f} kN: PI / general NTOC bandwidth", "< 1", f_pi / f_ntoc, "reported", None)
    small_worse = _minus3(freqs, gains[1e3]) <= _minus3(freqs, gains[30e3])
    rep.add("PI bandwidth at 1 kN ≤ at 30 kN", "yes", "yes" if small_worse else "no", "thesis: worse at small forces", small_worse)
    rep.notes.append(
        "The PI tuned by the rule (full torque, no wind-up, ≤ 1 % overshoot) matches NTOC's bandwidth at "
        "large forces in simulation; the thesis' hardware PI was weaker everywhere."
    )
    _plot(folder, "fig5.16.png", rep, freqs, gains)
    return rep
