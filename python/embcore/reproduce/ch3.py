"""Chapter 3 reproduction: proc3.1, the steady-state identification of Procedure 3.1 (Sec. 3.2.2).

The thesis' tests took "over four hours" (break-away without clamping), "over four hours" (with
clamping) and "approximately half an hour" (constant velocity): nine hours of data collection
(Sec. 4.4), against one minute for the optimal transient of Ch. 4. Here they run on the
full-order Table 4.3 truth with sensor noise (:func:`embcore.ident.classic.classic_procedure`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from embcore.ident.classic import THESIS_DURATIONS, ClassicResult, classic_procedure
from embcore.ident.model import IDENTIFIED
from embcore.params import Params

from . import Reproduction, register
from .figure import figure

# Within what an estimate of the steady-state method must land (relative): the stiffness points
# are static and exact; the friction parameters carry the torque-increment quantisation and the
# Ts0 bias it passes on to ωs (module docstring of embcore.ident.classic).
_TOLERANCE = {"k1": 5e-3, "k2": 5e-3, "TC": 0.03, "Ts0": 0.03, "Tv": 0.03, "mu_s": 0.03, "omega_s": 0.03}


@register("proc3.1")
def proc3_1(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("proc3.1", "Procedure 3.1: steady-state identification (stiffness, break-away, constant velocity)")
    truth = Params.optimised()
    r = classic_procedure(truth, quick=quick, seed=0, progress=False)
    for d in r.durations:
        hours = d.total / 3600.0
        thesis = None if d.thesis is None else d.thesis / 3600.0
        if quick or thesis is None:
            rep.add(f"{d.test} (Step {d.step}) experiment time [h]", thesis, hours, "reported", None)
        else:
            rep.add(f"{d.test} (Step {d.step}) experiment time [h]", thesis, hours, "within ×2", 0.5 <= hours / thesis <= 2.0)
        rep.add(f"{d.test}: simulated share of it", None, d.simulated / d.total, "reported", None)
    total, thesis_total = r.total_duration / 3600.0, float(THESIS_DURATIONS["total"] or 0.0) / 3600.0
    if quick:
        rep.add("total experiment time [h]", thesis_total, total, "reported (quick schedule)", None)
    else:
        rep.add("total experiment time [h]", thesis_total, total, "within ×2", 0.5 <= total / thesis_total <= 2.0)
    for name, error in zip(IDENTIFIED, r.relative_error):
        tol = _TOLERANCE[name]
        rep.add(f"{name}: estimate / truth (Table 4.3)", 1.0, 1.0 + float(error), f"±{tol:g}", abs(float(error)) <= tol)
    ts0 = float(r.estimate[IDENTIFIED.index("Ts0")])
    clamped = r.checks["Ts0_clamped"]
    rep.add("Ts0 from the clamped fit's intercept / air-gap Ts0 (coarser increments)", 4.95 / 4.68, clamped / ts0,
            "> 1 (thesis: 4.95 vs 4.68 ×10⁻² N·m)", clamped > ts0)  # fmt: skip
    rep.add("gear ratio from apply and release break-aways / N", 1.0, r.checks["gear_ratio"] / truth.N, "±0.05",
            abs(r.checks["gear_ratio"] / truth.N - 1.0) <= 0.05)  # fmt: skip
    rep.add("computation time [s]", None, r.wall_time, "reported", None)
    rep.notes.append(
        "Simulated: every approach, dwell, torque increment and cruise on the full-order model; scheduled (counted, "
        "not simulated): the dead time between trials (5 s per air-gap trial, 10 s per clamped trial, 30 s per speed). "
        "The estimates are biased by the torque increments (Ts0 high by up to two increments), not by the noise."
    )
    _plot(folder, rep, r, truth)
    return rep


def _plot(folder: Path, rep: Reproduction, r: ClassicResult, truth: Params) -> None:
    est = r.params
    with figure(folder, "proc3.1.png", rep) as fig:
        (a, b), (c, d) = fig.subplots(2, 2)
        s = r.stiffness
        theta = np.linspace(0.0, float(s.motor_angle.max()), 200)
        a.plot(s.motor_angle, s.clamp_force / 1e3, "o", ms=3, label="dwell means")
        a.plot(theta, est.clamp_force(theta) / 1e3, label="fit (3.8)")
        a.set(xlabel="θ [rad]", ylabel="Fcl [kN]", title="Step 2: stiffness (Fig. 3.6)")
        a.legend(fontsize=7)
        torque = np.abs(r.breakaway_air_gap.torque)
        b.hist(torque * 1e3, bins=30)
        b.axvline(truth.Ts0 * 1e3, color="k", lw=0.8, label="truth Ts0")
        b.set(xlabel="break-away torque [mN·m]", ylabel="trials", title="Step 3a: air gap (Fig. 3.7)")
        b.legend(fontsize=7)
        k = r.breakaway_clamped.level_means()
        for direction, label in ((1.0, "apply"), (-1.0, "release")):
            sel = k.filter(k["direction"] == direction)
            c.plot(sel["clamp_force"] / 1e3, sel["torque"], "o", ms=3, label=label)
        force = np.linspace(0.0, float(r.breakaway_clamped.clamp_force.max()), 50)
        for direction in (1.0, -1.0):
            c.plot(force / 1e3, truth.N * force + direction * (est.Ts0 + est.mu_s * force), "k-", lw=0.7)
        c.set(xlabel="Fcl [kN]", ylabel="Tm [N·m]", title="Step 3b: with clamping (Fig. 3.8)")
        c.legend(fontsize=7)
        v = r.constant_velocity
        w = np.linspace(0.0, float(np.abs(v.speed).max()), 300)
        curve = est.Tv * w + est.TC + (est.Ts0 - est.TC) / (1.0 + (w / est.omega_s) ** 2)
        d.plot(np.abs(v.speed), np.abs(v.torque), "o", ms=3, label="steady means")
        d.plot(w, curve, label="fit (3.9)")
        d.set(xlabel="|ω| [rad/s]", ylabel="Tf [N·m]", title="Step 3c: constant velocity (Fig. 3.10)")
        d.legend(fontsize=7)
