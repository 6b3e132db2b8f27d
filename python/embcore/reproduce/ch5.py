"""Chapter 5 reproductions: time-optimal control, NTOC, the baseline PI (docs/modelling/control.md#published-behaviour,
docs/modelling/readings.md#chapter-5-clamp-force-control)."""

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
from .figure import figure

P = Params.optimised()
START = 400.0


def closed_loop_step(controller: ClampForceController, target: float, rate: float = 1000.0, params: Params = P, start: float = START):  # type: ignore[no-untyped-def]
    """A 0.4 s closed-loop step from ``start`` to ``target`` [N] (at rest) at ``rate`` [Hz]."""
    x0 = (float(params.motor_angle(start)), 0.0) if start > 0 else (0.0, 0.0)
    return simulate_closed_loop(params, controller, Step(target, initial=start), 0.4, x0=x0, control_rate=rate)


def step_metrics(r, start: float, target: float) -> metrics.StepMetrics:  # type: ignore[no-untyped-def]
    """The step metrics of a :func:`closed_loop_step` run, held from 0.3 s."""
    return metrics.step_metrics(
        r.time, r.clamp_force, start, target, voltage=r.voltage, current=r.current,
        motor_speed=r.motor_speed, torque=r.torque_reference, hold_from=0.3,
    )


@register("gains")
def gains(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("gains", "NTOC gains from LQR (5.35)–(5.39), Sec. 5.2.4")
    g = ntoc_gains_from_lqr(P, 4e-8, 0.03)
    rep.add("s_sat at rho = 4e-8 [rad]", 4.12, g.s_sat, "±0.01", abs(g.s_sat - 4.12) <= 0.01)
    rep.add("omega_sat at gamma = 0.03 [rad/s]", 50.0, g.omega_sat, "reported (docs/modelling/readings.md#gain-mapping: the literal mapping gives ≈ 88)", None,
            erratum="the printed mapping (5.37) gives this; no reading gives both 50 rad/s at γ = 0.03 and a negative ω_sat at γ = 0.001")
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
    rep.add("xi(0) [s]", -0.0067, fit.xi0, "±3e-4 (docs/modelling/readings.md#switching-curve-slope-at-the-origin)", abs(fit.xi0 + 0.0067) <= 3e-4)
    rep.add("e2_delta [rad/s]", 29.0, fit.e2_delta, "±1.5", abs(fit.e2_delta - 29.0) <= 1.5)
    for name in ("sc1", "sc2", "sc3", "sc4"):
        rep.add(name.upper().replace("SC", "SC-"), "holds", "holds" if getattr(fit, name) else "violated", "must hold", getattr(fit, name))
    rep.add("max |fit − exact| over 700 rad/s [rad]", None, fit.max_fit_error, "reported", None)
    omega, theta = exact_switching_curve(P, 0.0, 700.0)
    grid = np.linspace(-650, 650, 1301)
    with figure(folder, "fig5.10.png", rep) as fig:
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
    toc, ntoc = closed_loop_step(TimeOptimalFeedback(P), 20e3), closed_loop_step(Ntoc(P), 20e3)
    mt, mn = step_metrics(toc, START, 20e3), step_metrics(ntoc, START, 20e3)
    rep.add("TOC hold chatter [sign changes/s]", "chatters", mt.hold_chatter_rate, "> 100", mt.hold_chatter_rate > 100)
    rep.add("NTOC hold chatter [sign changes/s]", "none", mn.hold_chatter_rate, "= 0", mn.hold_chatter_rate == 0)
    rep.add("TOC hold torque total variation [N·m/s]", None,
            metrics.torque_total_variation(toc.time[toc.time > 0.3], toc.torque_reference[toc.time > 0.3]), "reported", None)
    with figure(folder, "fig5.5.png", rep) as fig:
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


#: Table 5.2 entries that simulation does not reproduce, and why (docs/modelling/readings.md#tracking-errors-on-the-hardware-trajectories).
TABLE_5_2_ERRATA = {
    ("simplified NTOC", "triangle"): "(5.31) is a set-point law (a ≈ 46 ms first-order lag here); 5.79 % cannot come from it as written",
    ("general NTOC", "sine"): "hardware figure; on the simulated plant the general NTOC (5.26) tracks the 1 Hz sine almost exactly",
}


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
        reason = TABLE_5_2_ERRATA.get(key)
        rep.add(f"{key[0]} {key[1]} %nIAE", thesis.get(key), value, "reported (hardware numbers)", None, erratum=reason)
    for ref in ("triangle", "sine"):
        ratio = scores[("general NTOC", ref)] / scores[("PI", ref)]
        rep.add(f"general NTOC / PI, {ref}", None, ratio, "≤ 0.25", ratio <= 0.25)
    ratio = scores[("simplified NTOC", "sine")] / scores[("PI", "sine")]
    rep.add("simplified NTOC / PI, sine", 9.71 / 28.19, ratio, "≤ 1.2", ratio <= 1.2)
    rep.notes.append("docs/modelling/readings.md#tracking-errors-on-the-hardware-trajectories: the thesis' triangle figure for the simplified NTOC (5.79 %) cannot come from (5.31) as written.")
    return rep


def _robustness_figures(plant: Params, controller: ClampForceController) -> tuple[float, float, float, float]:
    """Worst overshoot (of the step), worst |steady-state error| of the set-point and of the step,
    and the ripple, of 0 → 2 kN then → 20 kN."""
    r = simulate_closed_loop(plant, controller, Piecewise([0.0, 0.4, 0.4001], [2e3, 2e3, 20e3]), 0.8)
    first, second = r.time < 0.4, r.time >= 0.4
    overshoot = max(metrics.overshoot(r.clamp_force[first], 0.0, 2e3), metrics.overshoot(r.clamp_force[second], 2e3, 20e3))
    errors = [
        max(
            abs(metrics.steady_state_error(r.time[first], r.clamp_force[first], 0.0, 2e3, relative_to=base)),
            abs(metrics.steady_state_error(r.time, r.clamp_force, 2e3, 20e3, relative_to=base)),
        )
        for base in ("target", "step")
    ]
    return overshoot, errors[0], errors[1], metrics.ripple(r.time, r.clamp_force)


@register("fig5.17")
def fig5_17(folder: Path, quick: bool) -> Reproduction:
    n = 40 if quick else 1000
    rep = Reproduction("fig5.17", f"Robustness: {n} seeded plants, stiffness and friction ×U[0.5, 1.5], controller on the nominal model")
    rng = np.random.default_rng(517)
    controllers = {"NTOC": Ntoc(P), "scheduled NTOC": Ntoc(P, boundary_layer=ScheduledLayer())}
    scales: list[float] = []
    rows: dict[str, list[tuple[float, float, float, float]]] = {name: [] for name in controllers}
    rejected = 0
    while len(scales) < n:
        s = rng.uniform(0.5, 1.5, size=6)
        try:
            plant = P.replace(k1=P.k1 * s[0], k2=P.k2 * s[0], TC=P.TC * s[1], Ts0=P.Ts0 * s[2], Tv=P.Tv * s[3],
                              mu_s=P.mu_s * s[4], omega_s=P.omega_s * s[5])
        except ParameterError:
            rejected += 1  # a draw that fails validation (curve peaks below Fcl_max) is redrawn
            continue
        scales.append(float(s[0]))
        for name, controller in controllers.items():
            rows[name].append(_robustness_figures(plant, controller))
    stiffness = np.array(scales)
    stiff_ok = stiffness <= 1.15
    rep.add("plants simulated (invalid draws redrawn)", 25.0, float(n), "reported", None)
    rep.add("draws rejected by parameter validation", None, float(rejected), "reported", None)
    for name, values in rows.items():
        data = np.array(values)
        checked = name == "NTOC"
        worst_os, worst_sse = float(data[:, 0].max()), float(data[:, 1].max())
        worst_ok = max(float(data[stiff_ok, 0].max()), float(data[stiff_ok, 1].max()))
        rep.add(f"{name}: worst overshoot (all)", 0.05 if checked else None, worst_os, "< 0.12", worst_os < 0.12 if checked else None,
                erratum="the stiffness scale drives the overshoot; all plants stay < 5 % only for stiffness ≤ ≈ 1.15 ×, so the thesis' 25 plants were a lucky draw" if checked and worst_os > 0.05 else None)
        rep.add(f"{name}: worst steady-state error, % of set-point (all)", 0.05 if checked else None, worst_sse, "< 0.07", worst_sse < 0.07 if checked else None)
        rep.add(f"{name}: worst steady-state error, % of the step (all)", None, float(data[:, 2].max()), "reported", None)
        rep.add(f"{name}: worst overshoot/ss error, stiffness ≤ 1.15", 0.05 if checked else None, worst_ok, "< 0.05", worst_ok < 0.05 if checked else None)
        rep.add(f"{name}: worst ripple over the last 50 ms", None, float(data[:, 3].max()), "< 0.015 (no limit cycle)", bool(data[:, 3].max() < 0.015))
        rep.add(f"{name}: overshoot median / 95th percentile", None, f"{np.median(data[:, 0]):.4f} / {np.percentile(data[:, 0], 95):.4f}", "reported", None)
    rep.notes.append(
        "The thesis' claim (25 plants, all < 5 %) is beside ours. The stiffness scale drives the overshoot "
        "(the nominal force→angle map makes the feedback angle move faster than the controller expects); "
        "the brake's self-locking then holds most of an overshoot as steady-state error."
    )
    with figure(folder, "fig5.17.png", rep) as fig:
        ax = fig.subplots()
        data = np.array(rows["NTOC"])
        ax.scatter(stiffness, 100 * data[:, 0], s=6, label="overshoot")
        ax.scatter(stiffness, 100 * data[:, 1], s=6, label="|steady-state error|")
        ax.set_xlabel("stiffness scale")
        ax.set_ylabel("%")
        ax.legend()
    return rep
