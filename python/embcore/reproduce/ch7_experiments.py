"""Chapter 7 reproductions of the experiments (Sec. 7.3.2) in simulation: Table 7.1 with its order
switching, the amplitude spectra of Fig. 7.7 and the decelerating wheel of Fig. 7.8.

Scenario as :mod:`embcore.reproduce.ch7`, with the acceptance profile ``reference`` (15 / 5 / 2 N·m)
at Tb_r = 150 N·m (the thesis' hardware BTV is not published). The thesis' numbers are hardware
measurements, so only their trends are checked.

**Table 7.1 sequence.** One run of an order-3 AFC (g = 3): uncompensated for 0–4 s, then harmonics
switched on one by one at 4, 8 and 12 s (``set_compensator_order``: a harmonic switched on starts
from zero), and, beyond the thesis, compensation switched off at 16 s. Each order's figures are over
the last 2 s of its 4 s segment, from the 250 Hz samples (the torque sensor's rate).
"""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import numpy as np

from embcore.judder import (
    AfcDesign,
    BrakeCorner,
    BtvProfile,
    Dynamometer,
    JudderResult,
    WheelSpeed,
    harmonic_amplitudes,
    judder_metrics,
    rmse_without_mean,
    start_judder,
)

from . import Reproduction, register
from .ch7 import AFC_PERIOD, P, at_samples, input_power, run_afc
from .figure import figure

TB_R = 150.0
SWITCHES = (4.0, 8.0, 12.0)
OFF = 16.0
#: Table 7.1 (hardware): (RMSE, RMSE w/o DC, normalised) by speed [Hz] and order (0: none).
THESIS = {
    1.0: {1: (6.85, 6.84, 0.631), 2: (4.06, 4.06, 0.374), 3: (3.66, 3.65, 0.337), 0: (13.0, 10.8, 1.0)},
    7.0: {1: (11.0, 10.4, 0.669), 2: (5.61, 5.52, 0.355), 3: (5.34, 5.33, 0.343), 0: (45.9, 15.5, 1.0)},
}


def switching_run(hz: float) -> JudderResult:
    """The Table 7.1 sequence at ``hz`` (module docs), recorded at the 5 kHz base rate."""
    corner = BrakeCorner.from_ntoc(P, TB_R)
    afc = AfcDesign.with_gain(corner, 3, 3.0).compensator(AFC_PERIOD)
    dyno = Dynamometer(BtvProfile.reference(), WheelSpeed.constant(hz=hz))
    rig = start_judder(P, dyno, afc, torque_reference=TB_R, model="full", compensating=False, record_rate=5000.0)
    parts = [rig.advance(SWITCHES[0])]
    for order, (start, end) in enumerate(zip(SWITCHES, (*SWITCHES[1:], OFF)), start=1):
        rig.set_compensator_order(order)
        rig.set_compensating(True)
        parts.append(rig.advance(end - start))
    rig.set_compensating(False)
    parts.append(rig.advance(1.0, final_row=True))
    return JudderResult.concatenate(parts)


def _segments(run: JudderResult) -> dict[int, JudderResult]:
    """Order → its steady window (the last 2 s of its 4 s segment), at the 250 Hz samples."""
    samples = at_samples(run)
    return {order: samples.window(end - 2.0, end) for order, end in zip((0, 1, 2, 3), (*SWITCHES, OFF))}


def _switch_figures(run: JudderResult, switch: float) -> tuple[float, float, float, float]:
    """(|ΔFcl_r| at the switch, largest per-sample |ΔFcl_r| in the second before [N], peak |ΔTm|
    between 5 kHz records in the 0.2 s after, and in the second before [N·m])."""
    s = at_samples(run)
    i = int(np.searchsorted(s.time, switch - 1e-9))
    before = (s.time >= switch - 1.0) & (s.time < switch)
    typical = float(np.max(np.abs(np.diff(s.clamp_force_reference[before]))))
    t, dtm = run.time[1:], np.abs(np.diff(run.motor_torque))
    after_tm = float(np.max(dtm[(t > switch) & (t <= switch + 0.2)]))
    before_tm = float(np.max(dtm[(t > switch - 1.0) & (t <= switch)]))
    return float(abs(s.clamp_force_reference[i] - s.clamp_force_reference[i - 1])), typical, after_tm, before_tm


@register("table7.1")
def table7_1(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("table7.1", "AFC orders switched on at 4, 8, 12 s (off at 16 s), 1 and 7 Hz, Tb_r = 150 N·m, g = 3, 250 Hz")
    runs = {hz: switching_run(hz) for hz in (1.0, 7.0)}
    for hz, run in runs.items():
        segments = _segments(run)
        base = segments[0].brake_torque_error
        ratios = []
        for order, seg in segments.items():
            e = seg.brake_torque_error
            rmse, no_dc = float(np.sqrt(np.mean(e**2))), rmse_without_mean(e)
            ratio = no_dc / rmse_without_mean(base)
            ratios.append(ratio)
            label = f"{hz:g} Hz, {'none' if order == 0 else f'order {order}'}"
            thesis = THESIS[hz][order]
            rep.add(f"{label}: RMSE [N·m]", thesis[0], rmse, "reported (hardware)", None)
            rep.add(f"{label}: RMSE w/o DC [N·m]", thesis[1], no_dc, "reported (hardware)", None)
            rep.add(f"{label}: normalised RMSE", thesis[2], ratio, "reported (hardware)", None,
                    erratum="hardware measurement (unmodelled higher harmonics, sensor noise); in simulation the AFC leaves only the unmodelled harmonics"
                    if order == 3 and ratio < 0.5 * thesis[2] else None)
            if order:
                rep.add(f"{label}: |mean e_b| [N·m]", 0.0, abs(float(np.mean(e))), "≤ 0.5 (DC removed)", abs(float(np.mean(e))) <= 0.5)
            mean, peak = input_power(run, (seg.time[0], seg.time[-1]))
            rep.add(f"{label}: input power mean / peak [W]", None, f"{mean:.2f} / {peak:.2f}", "reported", None)
        rep.add(f"{hz:g} Hz: normalised RMSE falls with each order", "yes", str([round(r, 4) for r in ratios]), "decreasing",
                all(a > b for a, b in pairwise(ratios)))
        for order, switch in enumerate(SWITCHES, start=1):
            jump, typical, after_tm, before_tm = _switch_figures(run, switch)
            rep.add(f"{hz:g} Hz, order {order} on at {switch:g} s: |ΔFcl_r| [N]", None, jump,
                    f"≤ largest per-sample change before ({typical:.2f} N)", jump <= typical + 1e-9)
            rep.add(f"{hz:g} Hz, order {order} on at {switch:g} s: peak |ΔTm| after / before [N·m]", None, f"{after_tm:.3f} / {before_tm:.3f}",
                    "reported", None)
        jump, typical, after_tm, before_tm = _switch_figures(run, OFF)
        rep.add(f"{hz:g} Hz, off at {OFF:g} s: |ΔFcl_r| [N] (the removed ū)", None, jump, "reported", None)
        rep.add(f"{hz:g} Hz, off at {OFF:g} s: peak |ΔTm| after / before [N·m]", None, f"{after_tm:.3f} / {before_tm:.3f}", "reported", None)
        f = run.clamp_force_reference
        rep.add(f"{hz:g} Hz: Fcl_r within (0, 30 kN)", "yes", f"{f.min():.0f}–{f.max():.0f} N", "inside", bool(np.all((f > 0) & (f < P.Fcl_max))))
    rep.notes.append(
        "Hardware figures (thesis) beside simulation on the `reference` profile: the thesis' residual after order 3 "
        "(34 %) comes from harmonics and noise the simulation does not have; the trend (each order lowers the error, "
        "the DC offset is removed) is what is checked."
    )
    with figure(folder, "table7.1.png", rep) as fig:
        axes = fig.subplots(2, 1, sharex=True)
        for ax, (hz, run) in zip(axes, runs.items()):
            s = at_samples(run)
            ax.plot(s.time, s.brake_torque, lw=0.6)
            for x in (*SWITCHES, OFF):
                ax.axvline(x, color="k", lw=0.5)
            ax.set_ylabel(f"Tb at {hz:g} Hz [N·m]")
        axes[-1].set_xlabel("t [s]")
    return rep


@register("fig7.7")
def fig7_7(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig7.7", "Amplitude spectra of Tb per order (Table 7.1 sequence): compensated harmonics removed")
    spectra = {}
    for hz in (1.0, 7.0):
        segments = _segments(switching_run(hz))
        reference = harmonic_amplitudes(segments[0].disc_angle, segments[0].brake_torque_error, 3)
        for order, seg in segments.items():
            tb = seg.brake_torque - np.mean(seg.brake_torque)
            spectra[(hz, order)] = (np.fft.rfftfreq(tb.size, AFC_PERIOD), 2.0 * np.abs(np.fft.rfft(tb)) / tb.size)
            if order == 0:
                continue
            ratio = harmonic_amplitudes(seg.disc_angle, seg.brake_torque_error, 3) / reference
            for k in range(1, 4):
                name = f"{hz:g} Hz, order {order}: harmonic {k} remaining"
                if k <= order:
                    rep.add(name, "removed", float(ratio[k - 1]), "≤ 0.10 (2–4 s after switch-on)", ratio[k - 1] <= 0.10)
                else:
                    rep.add(name, "unchanged", float(ratio[k - 1]), "reported (AFC sensitivity there)", None)
    rep.notes.append(
        "The windows are 2–4 s after each switch-on: the slowest error mode decays at ≈ 1.2 s⁻¹ at 1 Hz "
        "(−Re λ(A_e) = 1.16 s⁻¹ for order 1, g = 3), so a few percent of a newly compensated harmonic is still "
        "decaying there; in steady state (fig7.4, the acceptance runs) every compensated harmonic is ≥ 99 % removed."
    )
    with figure(folder, "fig7.7.png", rep) as fig:
        axes = fig.subplots(2, 1)
        for ax, hz in zip(axes, (1.0, 7.0)):
            for order in (0, 1, 2, 3):
                f, a = spectra[(hz, order)]
                ax.plot(f, a, lw=0.8, label="uncomp." if order == 0 else f"order {order}")
            ax.set_xlim(0, 4 * hz)
            ax.set_ylabel(f"|Tb| at {hz:g} Hz [N·m]")
            ax.legend()
        axes[-1].set_xlabel("frequency [Hz]")
    return rep


@register("fig7.8")
def fig7_8(folder: Path, quick: bool) -> Reproduction:
    rep = Reproduction("fig7.8", "Wheel decelerating from 6 Hz at 2 rad/s², AFC order 2, g = 3, Tb_r = 150 N·m; metrics over 8–12 s")
    wheel = WheelSpeed.ramp(initial_hz=6.0, acceleration=-2.0)
    profile = BtvProfile.reference()
    window = (8.0, 12.0 + 1e-9)
    base = run_afc(wheel, profile, TB_R, None, 12.0)
    runs = {n: run_afc(wheel, profile, TB_R, n, 12.0) for n in (1, 2, 3)}
    rep.add("uncompensated mean e_b [N·m]", None, float(np.mean(at_samples(base).window(*window).brake_torque_error)), "reported", None)
    for n, r in runs.items():
        m = judder_metrics(at_samples(r), at_samples(base), window=window)
        checked = n == 2
        rep.add(f"order {n}: normalised RMSE", 0.56 if checked else None, m.normalised_rmse, "≤ 0.56 (thesis: 44 % reduction)" if checked else "reported",
                m.normalised_rmse <= 0.56 if checked else None)
        rep.add(f"order {n}: |mean e_b| [N·m]", 0.0 if checked else None, abs(m.mean_error), "≤ 0.5", abs(m.mean_error) <= 0.5)
        mean, peak = input_power(r, window)
        rep.add(f"order {n}: input power mean / peak [W]", None, f"{mean:.2f} / {peak:.2f}", "reported", None)
    estimate = at_samples(runs[2]).window(*window).estimated_wheel_acceleration
    worst = float(np.max(np.abs(estimate + 2.0)))
    rep.add("order 2: max |α̂_d + 2| over 8–12 s [rad/s²]", None, worst, "≤ 0.05", worst <= 0.05)
    with figure(folder, "fig7.8.png", rep) as fig:
        a, b = fig.subplots(2, 1, sharex=True)
        for label, r in (("uncomp.", base), ("order 2", runs[2])):
            s = at_samples(r)
            a.plot(s.time, s.brake_torque, lw=0.6, label=label)
        a.set_ylabel("Tb [N·m]")
        a.legend()
        s = at_samples(base)
        b.plot(s.time, s.wheel_speed / (2 * np.pi))
        b.set_ylabel("wheel speed [Hz]")
        b.set_xlabel("t [s]")
    return rep
