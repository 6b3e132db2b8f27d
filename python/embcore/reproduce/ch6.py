"""Chapter 6 reproductions, simulation part (Sec. 6.3.1): compensator order (Fig. 6.3, Table 6.1),
gain tuning (Figs. 6.4–6.6) and discretisation (Figs. 6.7–6.8).

Scenario (docs/modelling/judder.md#simulation-scenarios, docs/modelling/readings.md#steady-state-floor): Table 4.3, Tb_r = 100 N·m, μ = 0.607, μ̂ = 0.9·μ, NTOC gains (2, 4 rad,
50 rad/s), design Q = I, R = 1, Bw = Dw = 1 over 0.5–10 Hz, BTV profile ``reference`` (15 / 5 / 2 N·m)
with fixed amplitude. The thesis never published its BTV coefficients nor its averaging window, so
its percentages are reported beside ours; the gates are what a correct implementation must reach:
the steady normalised RMSE is the share of the unmodelled harmonics sqrt(Σ_{k>n} a_k²/Σ a_k²)
(33.8 / 12.5 / 0 %), reached in steady state (16–20 s of a 20 s run; the harmonic observer modes
decay at σ ≈ 0.5 s⁻¹, so the thesis' 4 s runs are still in their transient).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from embcore import judder
from embcore.judder import BrakeCorner, JudderResult, LpvDesign

from . import Reproduction, register
from .ch5 import P
from .figure import figure

TWO_PI = 2.0 * math.pi
TORQUE_REFERENCE = 100.0
WINDOW = (16.0, 20.0)
DURATION = 20.0
#: μ/μ̂: the true output gain against the design's (the sampled-loop analyses use it).
PLANT_GAIN = 1.0 / 0.9
PROFILE = judder.BtvProfile.reference()
#: Table 6.1: normalised RMSE, average and peak power [W] by order.
TABLE_6_1 = {1: (0.264, 5.1, 13.5), 2: (0.100, 11.1, 47.4), 3: (0.071, 12.4, 50.7)}


def corner() -> BrakeCorner:
    """The brake corner of every Ch. 6 scenario (Tb_r = 100 N·m, μ̂ = 0.9·μ)."""
    return BrakeCorner.from_ntoc(P, TORQUE_REFERENCE)


def designs(c: BrakeCorner, orders: tuple[int, ...] = (1, 2, 3)) -> dict[int, LpvDesign]:
    """The nominal designs (Q = I, R = 1, Bw = Dw = 1) by order."""
    return {n: judder.design_lpv(c, n) for n in orders}


def run(
    design: LpvDesign | None,
    hz: float = 5.0,
    duration: float = DURATION,
    method: str = "tustin",
    sample_time: float = 1e-3,
    **kwargs: object,
) -> JudderResult:
    """One rig run at a constant wheel speed ``hz`` [Hz] (``kwargs`` to :func:`simulate_judder`)."""
    dyno = judder.Dynamometer(wheel=judder.WheelSpeed.constant(hz=hz))
    comp = design.compensator(method, sample_time) if design is not None else None  # type: ignore[arg-type]
    return judder.simulate_judder(P, dyno, comp, duration, **kwargs)  # type: ignore[arg-type]


def force_bounds_item(rep: Reproduction, runs: list[JudderResult]) -> None:
    """Gate: no compensator drives Fcl_r below 0 or beyond Fcl_max (30 kN)."""
    low = min(float(np.min(r.clamp_force_reference)) for r in runs)
    high = max(float(np.max(r.clamp_force_reference)) for r in runs)
    ok = low >= 0.0 and high <= P.Fcl_max
    rep.add("Fcl_r range over all runs [N]", None, f"{low:.1f} … {high:.1f}", f"within [0, {P.Fcl_max:.0f}]", ok)


def _nrmse(r: JudderResult, base: JudderResult, window: tuple[float, float] = WINDOW) -> float:
    return judder.judder_metrics(r, base, window=window).normalised_rmse


def _orders(folder: Path, quick: bool, identifier: str) -> Reproduction:
    rep = Reproduction(identifier, "Compensator order at 5 Hz, Tb_r = 100 N·m: normalised RMSE and electrical power (Fig. 6.3, Table 6.1)")
    c = corner()
    ds = designs(c)
    base = run(None)
    literal = {n: run(d) for n, d in ds.items()}
    warped = {n: run(d, method="tustin-prewarped") for n, d in ds.items()}
    for n in ds:
        floor = PROFILE.unmodelled_share(n)
        thesis = TABLE_6_1[n][0]
        ours = _nrmse(literal[n], base)
        if n < 3:
            rep.add(f"order {n} normalised RMSE, Tustin (6.41) 1 ms", thesis, ours, f"floor {floor:.4f} ± 0.02", abs(ours - floor) <= 0.02)
        else:
            rep.add(
                "order 3 normalised RMSE, literal Tustin (6.41) 1 ms", thesis, ours,
                "reported: frequency warping puts the 15 Hz internal model at 2·atan(Ω·ts/2)/ts = Ω − 0.07 rad/s", None,
            )
        ours_w = _nrmse(warped[n], base)
        rep.add(f"order {n} normalised RMSE, prewarped Tustin 1 ms", thesis, ours_w, f"floor {floor:.4f} ± 0.02", abs(ours_w - floor) <= 0.02)
        mean = judder.judder_metrics(literal[n], base, window=WINDOW).mean_error
        rep.add(f"order {n} mean e_b (DC offset), Tustin [N·m]", 0.0, mean, "|·| ≤ 0.5", abs(mean) <= 0.5)
        predicted = ds[n].predicted_normalised_rmse(PROFILE.amplitudes, TWO_PI * 5, 1e-3, "tustin", plant_gain=PLANT_GAIN)
        rep.add(f"order {n} Tustin: simulation vs sampled-loop sensitivity", None, ours - predicted, "|·| ≤ 2e-4", abs(ours - predicted) <= 2e-4)
        early = _nrmse(literal[n], base, (3.0, 4.0))
        rep.add(f"order {n} normalised RMSE over 3–4 s (five revolutions of a 4 s run, transient)", thesis, early, "reported", None)
    ratios = [_nrmse(literal[n], base) for n in ds]
    rep.add("ordering order 1 > 2 > 3 (Tustin)", "1 > 2 > 3", " > ".join(f"{v:.4f}" for v in ratios), "strict", ratios[0] > ratios[1] > ratios[2])
    for n, d in ds.items():
        rates = [h for hz in (1.0, 5.0, 10.0) for h in d.decay_rates(TWO_PI * hz).harmonics]
        worst = max(rates, key=lambda s: abs(s - 0.5))
        rep.add(f"order {n} harmonic observer decay σ, 1/5/10 Hz (worst) [1/s]", None, worst, "0.5 ± 0.05", abs(worst - 0.5) <= 0.05)

    # Power on the full-order plant under NTOC (the thesis simulated the nonlinear EMB).
    full_base = run(None, model="full")
    full = {n: run(d, method="tustin-prewarped", model="full") for n, d in ds.items()}
    power = {}
    for n in ds:
        m = judder.judder_metrics(full[n], full_base, window=WINDOW)
        floor = PROFILE.unmodelled_share(n)
        rep.add(f"order {n} normalised RMSE, full-order plant + NTOC, prewarped", TABLE_6_1[n][0], m.normalised_rmse,
                f"floor {floor:.4f} ± 0.02", abs(m.normalised_rmse - floor) <= 0.02)
        rep.add(f"order {n} average electrical power max(vq·iq, 0) [W]", TABLE_6_1[n][1], m.mean_electrical_power, "reported", None,
                erratum="the thesis defines neither its power nor its BTV; ours is max(vq·iq, 0) for the `reference` profile (15/5/2 N·m)")
        rep.add(f"order {n} peak electrical power [W]", TABLE_6_1[n][2], m.peak_electrical_power, "reported", None)
        rep.add(f"order {n} average / peak mechanical |Tm·ω| [W]", None, f"{m.mean_mechanical_power:.3f} / {m.peak_mechanical_power:.3f}", "reported", None)
        power[n] = m.mean_electrical_power
    m0 = judder.judder_metrics(full_base, window=WINDOW)
    rep.add("uncompensated average / peak electrical power [W]", "0 / 0", f"{m0.mean_electrical_power:.3f} / {m0.peak_electrical_power:.3f}", "reported", None)
    rep.add("average electrical power rises with order", "rises", " < ".join(f"{power[n]:.3f}" for n in ds), "strict", power[1] < power[2] < power[3])
    force_bounds_item(rep, [*literal.values(), *warped.values(), *full.values()])
    rep.notes += [
        "Steady state = 16–20 s of a 20 s run; the thesis averaged 'over five wheel revolutions' of a 4 s run, "
        "which our 3–4 s item mimics (still in the observer transient, σ ≈ 0.5 s⁻¹).",
        "Power: electrical input power P = max(vq·iq, 0) (embcore.metrics.electrical_power) on the full-order plant "
        "(5 kHz current loop, NTOC at 1 kHz). The thesis does not define its power, nor its BTV; its watts are beside ours.",
        "Order 3 is gated on the prewarped Tustin; the literal (6.41) value is reported with its reason.",
    ]
    with figure(folder, f"{identifier}.png", rep) as fig:
        axes = fig.subplots(3, 1)
        for label, r in (("uncomp.", full_base), *((f"order {n}", full[n]) for n in ds)):
            head = r.window(0.0, 4.0)
            axes[0].plot(head.time, head.brake_torque, label=label, lw=0.8)
            axes[1].plot(head.time, head.clamp_force, lw=0.8)
            tail = r.window(16.0, 17.0)
            axes[2].plot(tail.time, tail.brake_torque, lw=0.8)
        axes[0].set_ylabel("Tb [N·m] (0–4 s)")
        axes[1].set_ylabel("Fcl [N]")
        axes[2].set_ylabel("Tb [N·m] (16–17 s)")
        axes[2].set_xlabel("t [s]")
        axes[0].legend(ncol=4, fontsize=8)
    return rep


@register("fig6.3")
def fig6_3(folder: Path, quick: bool) -> Reproduction:
    return _orders(folder, quick, "fig6.3")


@register("table6.1")
def table6_1(folder: Path, quick: bool) -> Reproduction:
    return _orders(folder, quick, "table6.1")


def _tuning_figure(folder: Path, name: str, rep: Reproduction, runs: dict[str, JudderResult]) -> None:
    with figure(folder, name, rep) as fig:
        a, b = fig.subplots(2, 1, sharex=True)
        for label, r in runs.items():
            head = r.window(0.0, 4.0)
            a.plot(head.time, head.brake_torque, label=label, lw=0.8)
            b.plot(head.time, head.clamp_force, lw=0.8)
        a.set_ylabel("Tb [N·m]")
        b.set_ylabel("Fcl [N]")
        b.set_xlabel("t [s]")
        a.legend(ncol=3, fontsize=8)


@register("fig6.4")
def fig6_4(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig6.4", "Gain tuning: Q/R = 1, 1e3, 1e6 (order 2, 5 Hz)")
    c = corner()
    base = run(None)
    ratios = (1.0, 1e3, 1e6)
    runs: dict[str, JudderResult] = {}
    norms, feeds = [], []
    for q in ratios:
        d = judder.design_lpv(c, 2, q=q)
        norms.append(float(np.linalg.norm(d.kx)))
        feed = c.gamma(2, TWO_PI * 5) - d.kx.reshape(1, 2) @ c.pi(2, TWO_PI * 5)
        feeds.append(float(np.linalg.norm(feed)))
        r = run(d)
        runs[f"Q/R = {q:g}"] = r
        rep.add(f"Q/R = {q:g}: normalised RMSE 3–4 s / 16–20 s", None, f"{_nrmse(r, base, (3.0, 4.0)):.4f} / {_nrmse(r, base):.4f}", "reported", None)
    rep.add("‖Kx‖ grows with Q/R", "grows", " < ".join(f"{v:.4g}" for v in norms), "strict", norms[0] < norms[1] < norms[2])
    rep.add("‖Γ − Kx·Π‖ at 5 Hz (feed-forward gain)", "decreases", " → ".join(f"{v:.5g}" for v in feeds), "reported", None,
            erratum="a larger Q/R raises ‖Kx‖ and with it the feed-forward gain Γ − Kx·Π; the steady error does not change")
    rep.notes.append(
        "The thesis says a larger Q/R lowers the feed-forward gain Γ − Kx·Π and the compensation; here ‖Γ − Kx·Π‖ "
        "grows with ‖Kx‖ and the steady normalised RMSE does not change (the regulator solution cancels every modelled "
        "harmonic for any stabilising Kx); Q/R only reshapes the transient."
    )
    force_bounds_item(rep, list(runs.values()))
    rep.notes.append("Linear closed-loop model (6.1); Tustin (6.41) at 1 ms.")
    _tuning_figure(folder, "fig6.4.png", rep, runs)
    return rep


def _sigma(d: LpvDesign) -> float:
    return min(d.decay_rates(TWO_PI * 5).harmonics)


@register("fig6.5")
def fig6_5(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig6.5", "Gain tuning: measurement noise Dw = 1, 2, 10 (order 2, 5 Hz)")
    c = corner()
    base = run(None)
    runs: dict[str, JudderResult] = {}
    sigmas, early = [], []
    for dw in (1.0, 2.0, 10.0):
        d = judder.design_lpv(c, 2, noise=judder.ObserverNoise(measurement=dw))
        sigmas.append(_sigma(d))
        r = run(d)
        runs[f"Dw = {dw:g}"] = r
        early.append(_nrmse(r, base, (3.0, 4.0)))
        rep.add(f"Dw = {dw:g}: harmonic decay σ [1/s]", None, sigmas[-1], f"ν/(2·Dw) = {0.5 / dw:g} ± 5 %", abs(sigmas[-1] / (0.5 / dw) - 1) <= 0.05)
    rep.add("σ falls as Dw grows", "slower", " > ".join(f"{s:.4f}" for s in sigmas), "strict", sigmas[0] > sigmas[1] > sigmas[2])
    rep.add("normalised RMSE 3–4 s rises with Dw", "slower", " < ".join(f"{v:.4f}" for v in early), "strict", early[0] < early[1] < early[2])
    force_bounds_item(rep, list(runs.values()))
    _tuning_figure(folder, "fig6.5.png", rep, runs)
    return rep


@register("fig6.6")
def fig6_6(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig6.6", "Gain tuning: process noise ν on the harmonics, Bw = [0, 1, 1, 0, ν, 0, ν]ᵀ (order 2, 5 Hz)")
    c = corner()
    base = run(None)
    runs: dict[str, JudderResult] = {}
    sigmas = []
    for nu in (0.1, 1.0, 5.0):
        d = judder.design_lpv(c, 2, noise=judder.ObserverNoise(harmonic=nu))
        sigmas.append(_sigma(d))
        r = run(d)
        runs[f"ν = {nu:g}"] = r
        rep.add(f"ν = {nu:g}: harmonic decay σ [1/s]", None, sigmas[-1], f"ν/2 = {nu / 2:g} ± 5 %", abs(sigmas[-1] / (nu / 2) - 1) <= 0.05)
        head = r.window(0.0, 4.0)
        peak = float(np.max(np.abs(head.brake_torque_error - np.mean(r.window(*WINDOW).brake_torque_error))))
        rep.add(f"ν = {nu:g}: peak |e_b − steady mean| over 0–4 s [N·m]", None, peak, "reported (overshoot at ν = 5)", None)
        rep.add(f"ν = {nu:g}: peak |Fcl − Fcl_ff| over 0–4 s [N]", None, float(np.max(np.abs(head.clamp_force - c.feed_forward()))), "reported", None)
    rep.add("σ rises with ν", "faster", " < ".join(f"{s:.4f}" for s in sigmas), "strict", sigmas[0] < sigmas[1] < sigmas[2])
    force_bounds_item(rep, list(runs.values()))
    _tuning_figure(folder, "fig6.6.png", rep, runs)
    return rep


#: (order, Hz, ts, method, stable) of the acceptance list (Figs. 6.7, 6.8).
DISCRETISATION_GATES = [
    (2, 3.0, 1e-3, "euler", False), (2, 5.0, 1e-3, "euler", False), (2, 10.0, 1e-3, "euler", False),
    (2, 3.0, 1e-4, "euler", True), (2, 5.0, 1e-4, "euler", True),
    (2, 3.0, 1e-3, "tustin", True), (2, 5.0, 1e-3, "tustin", True), (2, 10.0, 1e-3, "tustin", True),
    (1, 3.0, 1e-3, "euler", True), (1, 10.0, 1e-3, "euler", False),
]


def _discretisation(folder: Path, quick: bool, order: int) -> Reproduction:
    identifier = "fig6.7" if order == 2 else "fig6.8"
    rep = Reproduction(identifier, f"Discretisation and sampling, order {order}: Euler (6.40) vs Tustin (6.41) at 0.1 and 1 ms, 3/5/10 Hz")
    d = designs(corner(), (order,))[order]
    uncompensated = math.sqrt(sum(a * a for a in PROFILE.amplitudes) / 2)  # RMS of the uncompensated BTV
    checked = [g for g in DISCRETISATION_GATES if g[0] == order]
    cases = {(hz, ts, m) for hz in (3.0, 5.0, 10.0) for ts in (1e-4, 1e-3) for m in ("euler", "tustin")}
    for hz, ts, method in sorted(cases):
        rho = d.spectral_radius(TWO_PI * hz, ts, method, plant_gain=PLANT_GAIN)  # type: ignore[arg-type]
        gate = next((g[4] for g in checked if g[1:4] == (hz, ts, method)), None)
        label = f"{method} ts = {ts:g} s at {hz:g} Hz: spectral radius"
        value = f"{rho:.7f} (ln ρ/ts = {math.log(rho) / ts:+.3f} 1/s)"
        if gate is None:
            rep.add(label, None, value, "reported", None)
            continue
        rep.add(label, "stable" if gate else "unstable", value, "< 1" if gate else "> 1", (rho < 1.0) == gate)
        # Confirmed in simulation: stable runs stay below the uncompensated variation, unstable ones
        # grow until Fcl_r saturates (30 s; growth ≈ ts·W²/2 − σ can be as slow as 0.2 s⁻¹).
        r = run(d, hz, 30.0, method, ts, record_rate=1000.0)
        late = judder.rmse_without_mean(r.window(28.0, 30.0).brake_torque_error)
        saturated = bool(np.any((r.clamp_force_reference <= 0.0) | (r.clamp_force_reference >= P.Fcl_max)))
        ok = (late < uncompensated and not saturated) if gate else (late > 10 * uncompensated and saturated)
        rep.add(f"{method} ts = {ts:g} s at {hz:g} Hz: simulated RMS e_b 28–30 s [N·m], Fcl_r saturated", None,
                f"{late:.4g}, {saturated}", f"< {uncompensated:.2f}, no" if gate else f"> {10 * uncompensated:.1f}, yes", ok)
    rep.notes.append(
        "Judged by the spectral radius of the sampled closed loop (exact ZOH plant (6.1) with μ/μ̂ = 1/0.9 under the "
        "discrete compensator at fixed ω_d) and confirmed by 30 s simulations. Forward Euler moves each compensated "
        "mode −σ ± jW to growth ≈ ts·W²/2 − σ; Tustin keeps the internal model on the unit circle."
    )
    with figure(folder, f"{identifier}.png", rep) as fig:
        axes = fig.subplots(2, 2)
        for i, ts in enumerate((1e-4, 1e-3)):
            for j, (hz, span) in enumerate(((3.0, 6.0), (10.0, 2.0))):
                ax = axes[i][j]
                base = run(None, hz, span, record_rate=1000.0)
                for method, label in (("tustin-prewarped", "cont. time (1e-5 s)"), ("tustin", "Tustin"), ("euler", "Euler")):
                    step = 1e-5 if label.startswith("cont") else ts
                    if quick and step < 1e-4:
                        continue
                    r = run(d, hz, span, method, step, record_rate=1000.0)
                    ax.plot(r.time, r.brake_torque, lw=0.7, label=label)
                ax.plot(base.time, base.brake_torque, color="0.6", lw=0.5, label="uncompensated")
                ax.set_ylim(60, 180)
                ax.set_title(f"ts = {ts:g} s, ωd = {hz:g} Hz", fontsize=9)
                ax.set_ylabel("Tb [N·m]")
        axes[0][0].legend(fontsize=7)
    return rep


@register("fig6.7")
def fig6_7(folder: Path, quick: bool) -> Reproduction:
    return _discretisation(folder, quick, 2)


@register("fig6.8")
def fig6_8(folder: Path, quick: bool) -> Reproduction:
    return _discretisation(folder, quick, 1)
