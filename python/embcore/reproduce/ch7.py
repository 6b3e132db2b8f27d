"""Chapter 7 reproductions, simulation part: the decay-rate bound (Fig. 7.2) and the simulated
AFC responses (Figs. 7.3–7.5)
(docs/modelling/judder.md#adaptive-feed-forward-compensator, docs/modelling/readings.md#chapter-7-adaptive-feed-forward-compensator).

Scenario unless stated: Table 4.3 truth, full-order plant (5 kHz current loop, Karnopp friction)
under the simplified NTOC (2, 4 rad, 50 rad/s) at 1 kHz, μ = 0.607, μ̂ = 0.9·μ, fixed-amplitude BTV,
AFC by forward Euler at 250 Hz with α̂_d from (6.35). Figs. 7.3–7.5 use the thesis' Fig. 6.2 profile
(our fit, :meth:`BtvProfile.fig6_2`) at Tb_r = 100 N·m and ω_d = 5 Hz (Fig. 7.5's speed; the thesis
does not state it for Figs. 7.3–7.4).

**Power** is the electrical input power max(vq·iq, 0) (the ``embcore.metrics.energy`` convention,
regenerated power not credited), mean and peak over the window, from records at the 5 kHz base rate.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from embcore.control.controllers import NtocGains
from embcore.judder import (
    AfcDesign,
    BrakeCorner,
    BtvProfile,
    DecayRateLmi,
    Dynamometer,
    JudderResult,
    WheelSpeed,
    frozen_decay_rate,
    judder_metrics,
    rmse_without_mean,
    simulate_judder,
    tune_gain,
)
from embcore.params import Params

from . import Reproduction, register
from .figure import figure

P = Params.optimised()
TWO_PI = 2.0 * math.pi
MU_HAT_RATIO = 0.9
#: Compensator period: 250 Hz (Sec. 7.3.1).
AFC_PERIOD = 4e-3


def input_power(result: JudderResult, window: tuple[float, float]) -> tuple[float, float]:
    """(mean, peak) of the electrical input power max(vq·iq, 0) over all of ``result``'s rows in
    ``window`` [s], as :func:`~embcore.judder.judder_metrics` gives it [W]."""
    m = judder_metrics(result, window=window)
    return m.mean_electrical_power, m.peak_electrical_power


def at_samples(result: JudderResult, period: float = AFC_PERIOD) -> JudderResult:
    """The rows at the compensator's sample instants (whole multiples of ``period``)."""
    k = result.time / period
    keep = np.abs(k - np.round(k)) < 1e-6
    return JudderResult(**{name: column[keep] for name, column in result.columns().items()})


def run_afc(
    wheel: WheelSpeed,
    profile: BtvProfile,
    torque_reference: float,
    order: int | None,
    duration: float,
    *,
    gain: float = 3.0,
    sample_time: float = AFC_PERIOD,
    record_rate: float = 5000.0,
) -> JudderResult:
    """One full-order-plant run with an AFC of ``order`` (None: uncompensated) from t = 0."""
    corner = BrakeCorner.from_ntoc(P, torque_reference)
    dyno = Dynamometer(profile, wheel)
    comp = None if order is None else AfcDesign.with_gain(corner, order, gain).compensator(sample_time)
    rate = None if comp is not None else 1.0 / sample_time
    return simulate_judder(
        P, dyno, comp, duration, torque_reference=torque_reference, model="full", compensator_rate=rate, record_rate=record_rate
    )


@register("fig7.2")
def fig7_2(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig7.2", "Decay-rate bound α of (7.14) vs scalar gain g: order 1, 0.5–10 Hz, −5…0 rad/s² (Procedure 7.1)")
    corner = BrakeCorner.from_ntoc(P, 100.0)
    step, tol = (0.5, 1e-3) if quick else (0.25, 1e-4)
    gains = np.arange(0.0, 10.0 + 1e-9, step)
    lmi = DecayRateLmi(corner, 1)
    bounds = lmi.sweep(gains, tolerance=tol)
    alpha = np.array([b.alpha for b in bounds])
    best = int(np.argmax(alpha))
    rep.add("gain grid step", None, float(step), "≤ 0.25 (quick run: 0.5)", None)
    rep.add("maximising g", 5.0, float(gains[best]), "in [4, 6]", 4.0 <= gains[best] <= 6.0)
    rep.add("α_max [1/s]", 0.08, float(alpha[best]), "in [0.07, 0.11]", 0.07 <= alpha[best] <= 0.11)
    rep.add("α(g = 0) [1/s]", 0.0, float(alpha[0]), "= 0", alpha[0] == 0.0)
    rep.add("α(g = 10) [1/s]", 0.0, float(alpha[-1]), "= 0", alpha[-1] == 0.0)
    zero = gains[(gains > gains[best]) & (alpha == 0.0)]
    rep.add("smallest g above the peak with α = 0", None, float(zero[0]) if zero.size else float("nan"), "reported (docs/modelling/readings.md#decay-rate-bound-against-the-gain: ≈ 7.75)", None)
    frozen = np.array([min(frozen_decay_rate(corner, 1, g, w, a) for w, a in lmi.points) for g in gains])
    rep.add("α ≤ slowest frozen vertex decay, every g", "holds", "holds" if np.all(alpha <= np.maximum(frozen, 0) + 1e-9) else "violated",
            "must hold", bool(np.all(alpha <= np.maximum(frozen, 0) + 1e-9)))
    rep.add("g = 10: slowest frozen vertex decay [1/s]", "stable in simulation", float(frozen[-1]), "> 0 (stable though α = 0)", frozen[-1] > 0)
    rep.add("SDP solves / total solve time [s]", None, f"{sum(b.solves for b in bounds)} / {sum(b.solve_time for b in bounds):.2f}", "reported", None)
    if not quick:
        _fig7_2_extras(rep, corner, float(gains[best]))
    with figure(folder, "fig7.2.png", rep) as fig:
        ax = fig.subplots()
        ax.plot(gains, alpha, "o-", ms=3, label="α of (7.14), 4 vertices")
        ax.set_xlabel("compensator gain g [1/s]")
        ax.set_ylabel("lower bound of the decay rate α [1/s]")
        ax.legend()
    return rep


def _fig7_2_extras(rep: Reproduction, corner: BrakeCorner, best: float) -> None:
    """Reported only (full run): grid vs vertices, orders 2–3, diagonal gains, (6.1)'s kd sign."""
    grid = DecayRateLmi(corner, 1, speed_points=6).bound(best)
    rep.add(f"order 1, g = {best:g}: α with 6 speeds × 2 accelerations [1/s]", None, grid.alpha, "reported (vertices do not bound ω_d²)", None)
    diagonal = tune_gain(DecayRateLmi(corner, 1), (best,), diagonal=True, tolerance=1e-3)
    rep.add("order 1, diagonal gain (g_offset, g_1) maximising α", None, str(np.round(diagonal.gain, 3).tolist()), "reported", None)
    rep.add("order 1, diagonal: α [1/s]", None, diagonal.alpha, "reported", None)
    for order in (2, 3):
        full = DecayRateLmi(corner, order).bound(3.0, tolerance=1e-3)
        narrow = DecayRateLmi(corner, order, (TWO_PI * 1.0, TWO_PI * 7.0)).bound(3.0, tolerance=1e-3)
        rep.add(f"order {order}, g = 3, 0.5–10 Hz: α [1/s]", None, full.alpha, "reported (docs/modelling/readings.md#orders-2-and-3: infeasible)", None)
        rep.add(f"order {order}, g = 3, 1–7 Hz: α [1/s]", 0.19 if order == 2 else None, narrow.alpha, "reported", None)
    printed_kd = 2.0 * P.Tm_max / P.J / NtocGains().omega_sat - corner.kd  # (6.1) as printed: b/ω_sat + b·ks·ξ(0)/s_sat
    printed = BrakeCorner.from_gains(P, 100.0, corner.kp, printed_kd)
    sweep = DecayRateLmi(printed, 1).sweep(np.arange(3.0, 7.01, 0.25), tolerance=1e-3)
    rep.add("α_max with (6.1)'s printed kd sign [1/s]", None, max(s.alpha for s in sweep), "reported (docs/modelling/readings.md#decay-rate-bound-against-the-gain: 0.061)", None)


def _settling(run: JudderResult, revolution: float, initial: float) -> tuple[float, float]:
    """(settling time [s], overshoot [fraction]) of the one-revolution moving mean of e_b against
    the initial offset ``initial``: last exit from ±5 % of it, and its largest opposite excursion."""
    n = max(1, round(revolution / float(run.time[1] - run.time[0])))
    mean = np.convolve(run.brake_torque_error, np.ones(n) / n, mode="valid")
    t = run.time[n - 1 :]
    outside = np.flatnonzero(np.abs(mean) > 0.05 * abs(initial))
    settle = float(t[outside[-1]]) if outside.size else 0.0
    return settle, max(0.0, float(np.max(-np.sign(initial) * mean))) / abs(initial)


@register("fig7.3")
def fig7_3(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig7.3", "Order-1 AFC with g = 1, 5, 10 (Fig. 6.2 profile, Tb_r = 100 N·m, 5 Hz, 250 Hz Euler)")
    profile, wheel = BtvProfile.fig6_2(), WheelSpeed.constant(hz=5.0)
    base = at_samples(run_afc(wheel, profile, 100.0, None, 4.0))
    initial = float(np.mean(base.brake_torque_error))
    rep.add("uncompensated mean e_b [N·m] (offset a_0 + μ mismatch)", None, initial, "reported", None)
    runs = {g: at_samples(run_afc(wheel, profile, 100.0, 1, 4.0, gain=g)) for g in (1.0, 5.0, 10.0)}
    figures = {g: _settling(r, 0.2, initial) for g, r in runs.items()}
    for g, (settle, overshoot) in figures.items():
        rep.add(f"g = {g:g}: settling time of the mean [s]", None, settle, "reported", None)
        rep.add(f"g = {g:g}: overshoot of the mean", None, overshoot, "reported", None)
    rep.add("g = 5 settles before g = 1", "yes", figures[5.0][0], f"< {figures[1.0][0]:.2f} s", figures[5.0][0] < figures[1.0][0])
    rep.add("overshoot g = 1 < g = 5 < g = 10", "yes", str([round(f[1], 3) for f in figures.values()]), "increasing",
            figures[1.0][1] < figures[5.0][1] < figures[10.0][1])
    corner = BrakeCorner.from_ntoc(P, 100.0)
    rho = AfcDesign.with_gain(corner, 1, 10.0).spectral_radius(TWO_PI * 5.0, AFC_PERIOD, plant_gain=1 / MU_HAT_RATIO)
    late = rmse_without_mean(runs[10.0].window(3.0, 4.0).brake_torque_error)
    rep.add("g = 10: sampled-loop spectral radius", "stable", rho, "< 1", rho < 1.0)
    rep.add("g = 10: RMS w/o DC over 3–4 s / uncompensated", "stable", late / rmse_without_mean(base.brake_torque_error), "< 1",
            late < rmse_without_mean(base.brake_torque_error))
    rep.notes.append("fig7.2 shows α(10) = 0: the bound is conservative (the thesis' point).")
    _response_figure(folder, "fig7.3.png", rep, base, {f"g={g:g}": r for g, r in runs.items()})
    return rep


def _response_figure(folder: Path, name: str, rep: Reproduction, base: JudderResult, runs: dict[str, JudderResult]) -> None:
    with figure(folder, name, rep) as fig:
        a, b = fig.subplots(2, 1, sharex=True)
        for label, r in {"uncomp.": base, **runs}.items():
            a.plot(r.time, r.brake_torque, lw=0.8, label=label)
            b.plot(r.time, r.clamp_force, lw=0.8, label=label)
        a.set_ylabel("Tb [N·m]")
        b.set_ylabel("Fcl [N]")
        b.set_xlabel("t [s]")
        a.legend(ncol=4)


@register("fig7.4")
def fig7_4(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig7.4", "AFC orders 1–3, g = 3 (Fig. 6.2 profile, Tb_r = 100 N·m, 5 Hz, 250 Hz Euler); metrics over 8–12 s")
    profile, wheel = BtvProfile.fig6_2(), WheelSpeed.constant(hz=5.0)
    base = run_afc(wheel, profile, 100.0, None, 12.0)
    runs = {n: run_afc(wheel, profile, 100.0, n, 12.0) for n in (1, 2, 3)}
    window = (8.0, 12.0 + 1e-9)
    gates = {1: 0.45, 2: 0.18, 3: 0.05}
    ratios, power = [], []
    for n, r in runs.items():
        m = judder_metrics(at_samples(r), at_samples(base), window=window)
        ratios.append(m.normalised_rmse)
        mean, peak = input_power(r, window)
        power.append(mean)
        rep.add(f"order {n}: normalised RMSE", None, m.normalised_rmse, f"≤ {gates[n]:.2f} (floor {profile.unmodelled_share(n):.3f})",
                m.normalised_rmse <= gates[n])
        rep.add(f"order {n}: |mean e_b| [N·m]", 0.0, abs(m.mean_error), "≤ 0.5", abs(m.mean_error) <= 0.5)
        rep.add(f"order {n}: input power mean / peak [W]", None, f"{mean:.2f} / {peak:.2f}", "reported", None)
    rep.add("normalised RMSE falls with order", "yes", str([round(x, 4) for x in ratios]), "decreasing", ratios[0] > ratios[1] > ratios[2])
    rep.add("input power rises with order", None, str([round(x, 3) for x in power]), "reported", None)
    rep.notes.append(
        "The thesis finds order 3 barely better than order 2; with a profile of exactly three harmonics order 3 "
        "removes the rest (the floor is 0), so the remaining gap is the plant's nonlinearity."
    )
    short = {f"order {n}": r.window(0.0, 4.0) for n, r in runs.items()}
    _response_figure(folder, "fig7.4.png", rep, base.window(0.0, 4.0), short)
    return rep


@register("fig7.5")
def fig7_5(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig7.5", "Quasi-continuous (Euler at 5 kHz) vs forward Euler at 250 Hz, orders 1–2, 5 and 12 Hz, g = 3")
    profile = BtvProfile.fig6_2()
    cases = [(5.0, 4.0), (12.0, 1.5)]
    panels = []
    for hz, duration in cases:
        wheel = WheelSpeed.constant(hz=hz)
        base = at_samples(run_afc(wheel, profile, 100.0, None, duration))
        spread = rmse_without_mean(base.brake_torque_error)
        for n in (1, 2):
            fine = at_samples(run_afc(wheel, profile, 100.0, n, duration, sample_time=2e-4))
            coarse = at_samples(run_afc(wheel, profile, 100.0, n, duration))
            diff = float(np.sqrt(np.mean((fine.brake_torque - coarse.brake_torque) ** 2))) / spread
            rep.add(f"{hz:g} Hz, order {n}: RMS(Tb_5kHz − Tb_250Hz) / uncompensated RMS", "responses match", diff, "≤ 0.1", diff <= 0.1)
            panels.append((f"{hz:g} Hz, order {n}", fine, coarse))
    with figure(folder, "fig7.5.png", rep) as fig:
        axes = fig.subplots(2, 2, sharey=True).T.ravel()
        for ax, (title, fine, coarse) in zip(axes, panels):
            ax.plot(fine.time, fine.brake_torque, lw=0.8, label="Euler 5 kHz")
            ax.plot(coarse.time, coarse.brake_torque, "--", lw=0.8, label="Euler 250 Hz")
            ax.set_title(title)
            ax.set_ylabel("Tb [N·m]")
        axes[0].legend()
    return rep
