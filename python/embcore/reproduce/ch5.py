"""Chapter 5 reproductions: time-optimal control, NTOC, the baseline PI (SPEC §3, §6)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from embcore import metrics
from embcore.control import (
    CascadedPi,
    ClampForceController,
    Ntoc,
    Piecewise,
    ScheduledLayer,
    Sine,
    Step,
    TimeOptimalFeedback,
    Triangle,
    exact_switching_curve,
    fit_switching_curve,
    ntoc_gains_from_lqr,
    simulate_closed_loop,
    tune_baseline_pi,
)
from embcore.errors import ParameterError
from embcore.params import Params

from . import Reproduction, register

P = Params.optimised()
START = 400.0


def _figure(folder: Path, name: str, rep: Reproduction):  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    class Saver:
        def __enter__(self):  # type: ignore[no-untyped-def]
            self.fig = plt.figure(figsize=(8, 5))
            return self.fig

        def __exit__(self, *exc: object) -> None:
            self.fig.tight_layout()
            self.fig.savefig(folder / name, dpi=110)
            plt.close(self.fig)
            rep.files.append(name)

    return Saver()


def _step(controller: ClampForceController, target: float, rate: float = 1000.0, params: Params = P, start: float = START):  # type: ignore[no-untyped-def]
    x0 = (float(params.motor_angle(start)), 0.0) if start > 0 else (0.0, 0.0)
    return simulate_closed_loop(params, controller, Step(target, initial=start), 0.4, x0=x0, control_rate=rate)


def _metrics(r, start: float, target: float) -> metrics.StepMetrics:  # type: ignore[no-untyped-def]
    return metrics.step_metrics(
        r.time, r.clamp_force, start, target, voltage=r.voltage, current=r.current,
        motor_speed=r.motor_speed, torque=r.torque_reference, hold_from=0.3,
    )


@register("gains")
def gains(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("gains", "NTOC gains from LQR (5.35)–(5.39), Sec. 5.2.4")
    g = ntoc_gains_from_lqr(P, 4e-8, 0.03)
    rep.add("s_sat at rho = 4e-8 [rad]", 4.12, g.s_sat, "±0.01", abs(g.s_sat - 4.12) <= 0.01)
    rep.add("omega_sat at gamma = 0.03 [rad/s]", 50.0, g.omega_sat, "reported (SPEC §6: literal mapping gives 86.6)", None)
    try:
        ntoc_gains_from_lqr(P, 4e-8, 0.001)
        rejected = False
    except ParameterError:
        rejected = True
    rep.add("gamma = 0.001 rejected (omega_sat < 0)", "negative", "rejected" if rejected else "accepted", "must be rejected", rejected)
    rep.notes.append("Defaults stay the experimental gains ks = 2, s_sat = 4 rad, omega_sat = 50 rad/s.")
    return rep


@register("fig5.10")
def fig5_10(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.10", "Approximate switching curve: exact x_f = (0, 0) curve, 5th-order fit, SC-4")
    fit = fit_switching_curve(P)
    rep.add("xi(0) [s]", -0.0067, fit.xi0, "±3e-4 (SPEC §6)", abs(fit.xi0 + 0.0067) <= 3e-4)
    rep.add("e2_delta [rad/s]", 29.0, fit.e2_delta, "±1.5", abs(fit.e2_delta - 29.0) <= 1.5)
    for name in ("sc1", "sc2", "sc3", "sc4"):
        rep.add(name.upper().replace("SC", "SC-"), "holds", "holds" if getattr(fit, name) else "violated", "must hold", getattr(fit, name))
    rep.add("max |fit − exact| over 700 rad/s [rad]", None, fit.max_fit_error, "reported", None)
    omega, theta = exact_switching_curve(P, 0.0, 700.0)
    grid = np.linspace(-650, 650, 1301)
    with _figure(folder, "fig5.10.png", rep) as fig:
        a, b = fig.subplots(2, 1, sharex=True)
        a.plot(omega, theta, label="exact (backward integration)")
        a.plot(omega, fit(omega), "--", label="5th-order fit")
        a.set_ylabel("e1 = phi(e2) [rad]")
        a.legend()
        b.plot(grid, np.abs(grid) + 4300 * fit.slope(grid))
        b.axhline(0, color="k", lw=0.5)
        b.set_xlabel("e2 [rad/s]")
        b.set_ylabel("|e2| + a_r xi(e2)")
    return rep


@register("fig5.5")
def fig5_5(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.5", "Time-optimal feedback (5.18) chatters at the set-point; NTOC does not")
    toc, ntoc = _step(TimeOptimalFeedback(P), 20e3), _step(Ntoc(P), 20e3)
    mt, mn = _metrics(toc, START, 20e3), _metrics(ntoc, START, 20e3)
    rep.add("TOC hold chatter [sign changes/s]", "chatters", mt.hold_chatter_rate, "> 100", mt.hold_chatter_rate > 100)
    rep.add("NTOC hold chatter [sign changes/s]", "none", mn.hold_chatter_rate, "= 0", mn.hold_chatter_rate == 0)
    rep.add("TOC hold torque total variation [N·m/s]", None,
            metrics.torque_total_variation(toc.time[toc.time > 0.3], toc.torque_reference[toc.time > 0.3]), "reported", None)
    with _figure(folder, "fig5.5.png", rep) as fig:
        a, b = fig.subplots(2, 1, sharex=True)
        for r, label in ((toc, "TOC (5.18)"), (ntoc, "simplified NTOC")):
            a.plot(r.time, r.clamp_force / 1e3, label=label)
            b.plot(r.time, r.torque_reference, label=label)
        a.set_ylabel("Fcl [kN]")
        b.set_ylabel("Tm_ref [N·m]")
        b.set_xlabel("t [s]")
        a.legend()
    return rep


def _niae(controller: ClampForceController, reference: Triangle | Sine) -> float:
    r = simulate_closed_loop(P, controller, reference, 2.0)
    keep = r.time >= 0.5
    return metrics.niae(r.time[keep], r.clamp_force_reference[keep], r.clamp_force[keep])


@register("table5.2")
def table5_2(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("table5.2", "Tracking %nIAE (5.40): baseline PI vs NTOC, 1 Hz triangle 0–20 kN and sine 1 ± 0.5 kN")
    pi = CascadedPi(tune_baseline_pi(P))
    triangle, sine = Triangle(0.0, 20e3, 1.0), Sine(1e3, 500.0, 1.0)
    scores = {
        (name, ref_name): _niae(c, ref)
        for name, c in (("PI", pi), ("simplified NTOC", Ntoc(P)), ("general NTOC", Ntoc(P, law="general")))
        for ref_name, ref in (("triangle", triangle), ("sine", sine))
    }
    thesis = {("PI", "triangle"): 15.65, ("PI", "sine"): 28.19, ("simplified NTOC", "triangle"): 5.79,
              ("simplified NTOC", "sine"): 9.71, ("general NTOC", "sine"): 3.02}
    for key, value in scores.items():
        rep.add(f"{key[0]} {key[1]} %nIAE", thesis.get(key), value, "reported (hardware numbers)", None)
    for ref in ("triangle", "sine"):
        ratio = scores[("general NTOC", ref)] / scores[("PI", ref)]
        rep.add(f"general NTOC / PI, {ref}", None, ratio, "≤ 0.25", ratio <= 0.25)
    ratio = scores[("simplified NTOC", "sine")] / scores[("PI", "sine")]
    rep.add("simplified NTOC / PI, sine", 9.71 / 28.19, ratio, "≤ 1.2", ratio <= 1.2)
    rep.notes.append("SPEC §6: the thesis' triangle figure for the simplified NTOC (5.79 %) cannot come from (5.31) as written.")
    return rep


@register("fig5.17")
def fig5_17(folder: Path, quick: bool) -> Reproduction:
    n = 40 if quick else 1000
    rep = Reproduction("fig5.17", f"Robustness: {n} seeded plants, stiffness and friction ×U[0.5, 1.5], controller on the nominal model")
    rng = np.random.default_rng(517)
    controller = Ntoc(P)
    rows: list[tuple[float, float, float, float]] = []
    rejected = 0
    while len(rows) < n:
        s = rng.uniform(0.5, 1.5, size=6)
        try:
            plant = P.replace(k1=P.k1 * s[0], k2=P.k2 * s[0], TC=P.TC * s[1], Ts0=P.Ts0 * s[2], Tv=P.Tv * s[3],
                              mu_s=P.mu_s * s[4], omega_s=P.omega_s * s[5])
        except ParameterError:
            rejected += 1  # a draw that fails validation is redrawn
            continue
        reference = Piecewise([0.0, 0.4, 0.4001], [2e3, 2e3, 20e3])
        r = simulate_closed_loop(plant, controller, reference, 0.8)
        first, second = r.time < 0.4, r.time >= 0.4
        os2 = metrics.overshoot(r.clamp_force[first], 0.0, 2e3)
        os20 = metrics.overshoot(r.clamp_force[second], 2e3, 20e3)
        sse2 = abs(metrics.steady_state_error(r.time[first], r.clamp_force[first], 0.0, 2e3))
        sse20 = abs(metrics.steady_state_error(r.time, r.clamp_force, 2e3, 20e3))
        rip = metrics.ripple(r.time, r.clamp_force)
        rows.append((s[0], max(os2, os20), max(sse2, sse20), rip))
    data = np.array(rows)
    stiff_ok = data[:, 0] <= 1.15
    rep.add("plants simulated (invalid draws redrawn)", 25.0, float(len(data)), "reported", None)
    rep.add("draws rejected by parameter validation", None, float(rejected), "reported", None)
    rep.add("worst overshoot (all)", 0.05, float(data[:, 1].max()), "< 0.12", bool(data[:, 1].max() < 0.12))
    rep.add("worst steady-state error (all)", 0.05, float(data[:, 2].max()), "< 0.07", bool(data[:, 2].max() < 0.07))
    worst_ok = max(float(data[stiff_ok, 1].max()), float(data[stiff_ok, 2].max()))
    rep.add("worst overshoot/ss error, stiffness ≤ 1.15", 0.05, worst_ok, "< 0.05", worst_ok < 0.05)
    rep.add("worst ripple over the last 50 ms", None, float(data[:, 3].max()), "< 0.015 (no limit cycle)", bool(data[:, 3].max() < 0.015))
    rep.add("overshoot median / 95th percentile", None, f"{np.median(data[:, 1]):.4f} / {np.percentile(data[:, 1], 95):.4f}", "reported", None)
    rep.notes.append("The thesis' claim (25 plants, all < 5 %) is beside ours; the stiffness scale drives the overshoot.")
    with _figure(folder, "fig5.17.png", rep) as fig:
        ax = fig.subplots()
        ax.scatter(data[:, 0], 100 * data[:, 1], s=6, label="overshoot")
        ax.scatter(data[:, 0], 100 * data[:, 2], s=6, label="|steady-state error|")
        ax.set_xlabel("stiffness scale")
        ax.set_ylabel("%")
        ax.legend()
    return rep


@register("fig5.15")
def fig5_15(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.15", "Closed-loop bandwidth of the general NTOC (10 % amplitude sines)")
    levels = [1e3, 5e3, 10e3, 20e3, 30e3]
    freqs = np.array([2.0, 5.0, 10.0, 16.0, 25.0, 40.0]) if quick else np.geomspace(1.0, 60.0, 14)
    gains = {}
    for level in levels:
        gains[level] = np.array([_sine_gain(Ntoc(P_BANDWIDTH, law="general"), level, f) for f in freqs])
    for level in levels:
        below = gains[level][freqs < 10.0]
        rep.add(f"{level / 1e3:.0f} kN: max |gain| below 10 Hz [dB]", 0.0, float(np.max(np.abs(below))), "≤ 1 dB", bool(np.max(np.abs(below)) <= 1.0))
    f3 = {level: _minus3(freqs, gains[level]) for level in levels}
    for level in levels:
        rep.add(f"{level / 1e3:.0f} kN: −3 dB frequency [Hz]", {1e3: 25.0, 30e3: 10.0}.get(level), f3[level], "reported", None)
    rep.add("−3 dB at 30 kN in 10–16 Hz", 10.0, f3[30e3], "10–16 Hz", 10.0 <= f3[30e3] <= 16.0)
    rep.add("−3 dB at 1 kN above 30 Hz", 25.0, f3[1e3], "> 30 Hz", f3[1e3] > 30.0)
    falls = all(f3[a] >= f3[b] for a, b in zip(levels[1:], levels[2:]))
    rep.add("−3 dB falls as the level rises (5→30 kN)", "yes", "yes" if falls else "no", "monotone", falls)
    lag = _first_order_lag(Ntoc(P), 10e3)
    rep.add("simplified NTOC effective first-order lag [s]", None, lag, "reported (SPEC §6: ≈ 0.046)", None)
    with _figure(folder, "fig5.15.png", rep) as fig:
        ax = fig.subplots()
        for level in levels:
            ax.semilogx(freqs, gains[level], "o-", label=f"{level / 1e3:.0f} kN")
        ax.axhline(-3, color="k", lw=0.5)
        ax.set_xlabel("f [Hz]")
        ax.set_ylabel("|Fcl/Fcl_r| [dB]")
        ax.legend()
    return rep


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


@register("fig5.20")
def fig5_20(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig5.20", "Beyond the thesis: boundary layer scheduled on the step size")
    from .ch5_time_optimal import time_optimal_rise_time

    thesis, scheduled = Ntoc(P), Ntoc(P, boundary_layer=ScheduledLayer())
    with _figure(folder, "fig5.20.png", rep) as fig:
        ax = fig.subplots()
        for target in (1e3, 2e3, 5e3, 20e3):
            mt, ms = _metrics(_step(thesis, target), START, target), _metrics(_step(scheduled, target), START, target)
            rs = _step(scheduled, target)
            optimal = time_optimal_rise_time(START, target)
            ratio = ms.rise_time / optimal
            label = f"{START / 1e3:.1f}→{target / 1e3:.0f} kN"
            if target < 5e3:
                rep.add(f"{label} scheduled / time-optimal rise", 1.12 if target == 1e3 else 1.17, ratio, "≤ 1.25", ratio <= 1.25)
                rep.add(f"{label} scheduled overshoot", None, ms.overshoot, "< 0.02", ms.overshoot < 0.02)
                hold = rs.torque_reference[rs.time > 0.3]
                saturated = bool(np.any(np.abs(hold) >= P.Tm_max - 1e-9))
                rep.add(f"{label} hold torque reaches ±Tm_max", "no", "yes" if saturated else "no", "no", not saturated)
                rep.add(f"{label} thesis NTOC / time-optimal rise", None, mt.rise_time / optimal, "reported", None)
            else:
                same = abs(ms.rise_time - mt.rise_time) < 1e-9 and abs(ms.overshoot - mt.overshoot) < 1e-9
                rep.add(f"{label} identical to the thesis controller", "yes", "yes" if same else "no", "identical", same)
            ax.plot(rs.time, rs.clamp_force / target, label=label)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("Fcl / target")
        ax.legend()
    rep.notes.append("'thesis' column: SPEC §6's independent implementation (1.12 / 1.17); time-optimal = the shooting solution on the control-oriented model.")
    return rep
