"""Beyond Chapter 7: the AFC under production-car sensing (``afc.sensing``), the further work of
Sec. 8.2 — no torque sensor (brake torque from the body accelerometer) and no disc encoder (disc
angle integrated from the ABS tone-wheel speed).

Scenario: the braked quarter vehicle of :mod:`embcore.judder.quarter_vehicle` (m = 400 kg, r = 0.3 m,
J_w = 1 kg·m², a grade balancing Tb_r) starting at 7 Hz, Tb_r = 150 N·m, μ̂ = 0.9·μ, profile
``reference`` (15 / 5 / 2 N·m), EMB = the closed-loop model (6.1), AFC orders 1–3 with g = 3 by
forward Euler at 250 Hz; normalised RMSE of the true e_b over 8–12 s of a 12 s run against the
uncompensated vehicle. Penalty = normalised RMSE with a sensing case − with ideal sensors, in points.

**Why an integrated angle hurts the AFC.** The AFC schedules its regressor ϖ and rotation Φ on the
angle it is given, θ̂ = θd + δ(t). A constant δ is harmless: γ̂ settles at Φ_k(−kδ)·γ_k and the
cancellation is the same. A drifting δ is not: harmonic k of the internal model turns at
k·(ω_d + δ̇) while the BTV turns at k·ω_d, so its phase error k·δ(t) grows without bound and the
adaptation keeps re-learning. In steady state the error at harmonic k is the loop's sensitivity at
k·ω_d with its internal-model poles moved to k·(ω_d + δ̇): ≈ k·δ̇/σ for small drift rates (σ the
adaptation decay), so harmonic k sees k× the angle error and the higher orders lose most. The
speed-bias rows (drift rate = bias exactly) check this against
:meth:`~embcore.judder.AfcDesign.sensitivity` evaluated with the model at ω_d + bias.
"""

from __future__ import annotations

from dataclasses import replace
from itertools import pairwise
from pathlib import Path

import numpy as np

from embcore.judder import (
    AfcDesign,
    BrakeCorner,
    BtvProfile,
    ProductionSensing,
    QuarterVehicle,
    VehicleResult,
    normalised_rmse,
    simulate_vehicle_judder,
)

from . import Reproduction, register
from .ch7 import AFC_PERIOD, MU_HAT_RATIO, TWO_PI, P
from .figure import figure

TB_R = 150.0
SPEED = TWO_PI * 7.0
DURATION = 12.0
WINDOW = (8.0, 12.0)
GAIN = 3.0
PROFILE = BtvProfile.reference()
#: Pitch-error stds of the sweep [fraction of a pitch].
PITCH_ERRORS = (0.0, 0.005, 0.01, 0.02)
#: Speed-sensor biases of the drift check [rad/s].
SPEED_BIASES = (0.05, 0.2)

IDEAL = ProductionSensing()
DECELERATION = ProductionSensing(torque="deceleration")
TONE_WHEEL = ProductionSensing(speed="tone-wheel")
INTEGRATED = replace(TONE_WHEEL, angle="integrated")
BOTH = replace(INTEGRATED, torque="deceleration")


def _run(design: AfcDesign | None, sensing: ProductionSensing = IDEAL) -> VehicleResult:
    corner = design.corner if design is not None else BrakeCorner.from_ntoc(P, TB_R)
    comp = design.compensator(AFC_PERIOD) if design is not None else None
    return simulate_vehicle_judder(P, corner, comp, DURATION, sensing=sensing, initial_speed=SPEED, sample_time=AFC_PERIOD)


def _drift(r: VehicleResult) -> tuple[float, float]:
    """(integrated − true angle at the end [rad], its slope over the window [rad/s])."""
    tail = r.window(*WINDOW)
    rate = float(np.polyfit(tail.time, tail.integrated_disc_angle - tail.disc_angle, 1)[0])
    return float(r.integrated_disc_angle[-1] - r.disc_angle[-1]), rate


def _with_penalty(value: float, ideal: float) -> str:
    """``value`` and its penalty against ``ideal`` in points."""
    return f"{value:.4f} ({100 * (value - ideal):+.2f})"


def predicted_with_drift(design: AfcDesign, wheel_speed: float, drift_rate: float) -> float:
    """Steady normalised RMSE when the AFC's angle drifts at ``drift_rate`` [rad/s] (and its speed
    reads ``wheel_speed`` + ``drift_rate``): the sampled-loop sensitivity at k·ω_d with the internal
    model at k·(ω_d + drift_rate) (module docs)."""
    a = np.asarray(PROFILE.amplitudes)
    s = design.sensitivity(wheel_speed * np.arange(1, a.size + 1), wheel_speed + drift_rate, AFC_PERIOD, plant_gain=1 / MU_HAT_RATIO)
    return float(np.sqrt(np.sum(np.abs(s) ** 2 * a**2) / np.sum(a**2)))


@register("afc.sensing")
def afc_sensing(folder: Path, quick: bool) -> Reproduction:
    vehicle = QuarterVehicle()
    rep = Reproduction("afc.sensing", "AFC under production-car sensing: torque from deceleration, disc angle integrated from the "
                       f"tone-wheel speed (quarter vehicle on a {100 * vehicle.grade(TB_R):.1f} % descent from 7 Hz, Tb_r = 150 N·m, "
                       "orders 1–3, g = 3, 250 Hz)")
    corner = BrakeCorner.from_ntoc(P, TB_R)
    base = _run(None).window(*WINDOW).brake_torque_error
    inertia_gain = 1.0 - vehicle.wheel_inertia / vehicle.equivalent_inertia
    seeds = range(1) if quick else range(10)

    def nrmse(r: VehicleResult) -> float:
        return normalised_rmse(r.window(*WINDOW).brake_torque_error, base)

    def over_seeds(design: AfcDesign, sensing: ProductionSensing) -> tuple[float, float, float, list[VehicleResult]]:
        """Mean normalised RMSE, end drift and drift rate over the pitch-error seeds."""
        runs = [_run(design, replace(sensing, seed=s)) for s in seeds]
        drifts = np.array([_drift(r) for r in runs])
        return float(np.mean([nrmse(r) for r in runs])), float(np.mean(drifts[:, 0])), float(np.mean(drifts[:, 1])), runs

    penalties: dict[int, list[float]] = {}
    drift_runs: dict[str, VehicleResult] = {}
    for n in (1, 2, 3):
        design = AfcDesign.with_gain(corner, n, GAIN)
        ideal_run = _run(design)
        ideal = nrmse(ideal_run)
        speed = float(np.mean(ideal_run.window(*WINDOW).wheel_speed))
        floor = PROFILE.unmodelled_share(n)
        rep.add(f"order {n}, ideal sensors: normalised RMSE", None, ideal, f"floor {floor:.4f} ± 0.02", abs(ideal - floor) <= 0.02)
        predicted = predicted_with_drift(design, speed, 0.0)
        rep.add(f"order {n}, ideal sensors: − sampled-loop prediction (points)", None, 100 * (ideal - predicted), "|·| ≤ 0.5",
                abs(ideal - predicted) <= 0.005)

        # Torque from deceleration.
        for label, sensing in (("torque from deceleration (3 mg noise, 2 mg bias, 50 Hz)", DECELERATION),
                               ("torque from deceleration, no noise", replace(DECELERATION, accelerometer_noise_std=0.0))):
            r = _run(design, sensing)
            value, mean = nrmse(r), float(np.mean(r.window(*WINDOW).brake_torque_error))
            expected = vehicle.mass * vehicle.wheel_radius * sensing.accelerometer_bias / inertia_gain
            if sensing.accelerometer_noise_std > 0:
                rep.add(f"order {n}, {label}: normalised RMSE (penalty, points)", None, _with_penalty(value, ideal), "reported", None)
                rep.add(f"order {n}, {label}: mean e_b [N·m]", None, mean, f"reported (noise-free: {expected:.3f})", None)
            else:
                rep.add(f"order {n}, {label}: penalty (points)", None, 100 * (value - ideal), "|·| ≤ 0.3 (estimate = LTI map of Tb)",
                        abs(value - ideal) <= 0.003)
                rep.add(f"order {n}, {label}: mean e_b [N·m]", None, mean, f"m·r·bias/(1 − J_w/J_eq) = {expected:.3f} ± 0.05",
                        abs(mean - expected) <= 0.05)
        # Tone-wheel speed with an encoder angle, then the angle integrated from it, then both.
        encoder, _, _, _ = over_seeds(design, TONE_WHEEL)
        integrated, drift, rate, runs = over_seeds(design, INTEGRATED)
        both, _, _, _ = over_seeds(design, BOTH)
        suffix = "" if quick else f", mean of {len(seeds)} pitch-error seeds"
        rep.add(f"order {n}, tone-wheel speed, encoder angle{suffix}: normalised RMSE (penalty, points)", None, _with_penalty(encoder, ideal), "reported", None)
        rep.add(f"order {n}, angle integrated from the tone-wheel speed{suffix}: normalised RMSE (penalty, points)", None,
                _with_penalty(integrated, ideal), "reported", None)
        rep.add(f"order {n}, angle integrated: penalty of the angle alone (vs encoder, same speed) [points]", None,
                100 * (integrated - encoder), "reported", None)
        rep.add(f"order {n}, angle integrated: drift at 12 s [rad] / drift rate over 8–12 s [rad/s]", None, f"{drift:+.4f} / {rate:+.5f}",
                "reported", None)
        rep.add(f"order {n}, angle integrated: prediction from the drift rate alone", None, predicted_with_drift(design, speed, rate),
                "reported (drift rate only: omits the speed scatter in Γ and the periodic per-tooth angle error)", None)
        rep.add(f"order {n}, torque from deceleration and integrated angle{suffix}: normalised RMSE (penalty, points)", None,
                _with_penalty(both, ideal), "reported", None)
        if n == 3:
            drift_runs["48 teeth, 0.5 % pitch error"] = runs[0]
        # Pitch-error sweep (integrated angle, torque sensor).
        sweep = []
        for pitch in PITCH_ERRORS:
            value, drift, _, runs = over_seeds(design, replace(INTEGRATED, pitch_error=pitch))
            sweep.append(100 * (value - ideal))
            if n == 3 and pitch > 0.005:
                drift_runs[f"48 teeth, {100 * pitch:g} % pitch error"] = runs[0]
            if pitch == 0.0:
                rep.add(f"order {n}, angle integrated, exact tone wheel: penalty (points)", None, sweep[-1], "|·| ≤ 0.2", abs(sweep[-1]) <= 0.2)
        penalties[n] = sweep
        pitches = ", ".join(f"{100 * p:g}" for p in PITCH_ERRORS)
        increasing = all(b > a for a, b in pairwise(sweep))
        if n == 3:
            rep.add(f"order 3, angle integrated: penalty at pitch error {pitches} % (points)", None, str([round(v, 3) for v in sweep]),
                    "increasing (floor 0: all of it is sensing)", increasing)
        else:
            rep.add(f"order {n}, angle integrated: penalty at pitch error {pitches} % (points)", None, str([round(v, 3) for v in sweep]),
                    "reported", None)
        # Speed-sensor bias: the angle drifts at exactly the bias.
        for bias in SPEED_BIASES:
            r = _run(design, ProductionSensing(speed_bias=bias, angle="integrated"))
            value, (drift, _) = nrmse(r), _drift(r)
            rep.add(f"order {n}, speed bias {bias:g} rad/s, angle integrated: normalised RMSE (penalty, points)", None, _with_penalty(value, ideal),
                    "reported", None)
            predicted = predicted_with_drift(design, speed, bias)
            rep.add(f"order {n}, speed bias {bias:g} rad/s: − prediction with the model at ω_d + bias (points)", None,
                    100 * (value - predicted), "|·| ≤ 0.5", abs(value - predicted) <= 0.005)
            rep.add(f"order {n}, speed bias {bias:g} rad/s: drift at 12 s [rad]", None, drift, f"bias·12 s = {12 * bias:.2f} ± 0.01",
                    abs(drift - 12 * bias) <= 0.01)
            if n == 3:
                drift_runs[f"ideal speed, bias {bias:g} rad/s"] = r
    rep.notes += [
        "Vehicle: one corner rolling without slip down a grade whose downhill torque equals Tb_r; EMB = the closed-loop "
        "model (6.1) at 250 Hz; the AFC as on the dynamometer (fig7.4, table7.1), starting at t = 0.",
        "Torque from deceleration: T̂b = −m·r·f̃ (body accelerometer, specific force, first-order low-pass). Its gain error "
        "1 − J_w/J_eq and its low-pass are an invertible LTI map of Tb at the BTV frequencies, so cancelling the harmonics "
        "of the estimate cancels those of Tb: without noise the penalty is ≈ 0 and the bias only moves the mean. The "
        "penalty is the accelerometer noise (3 mg ≈ 3.6 N·m per sample) fed through the adaptation. Not modelled: tyre "
        "slip and compliance, suspension pitch, the other corners' BTV in the same accelerometer.",
        "Angle integrated from the tone-wheel speed (pitch / time between the last two edges, 48 teeth, per-tooth pitch "
        "errors): it drifts by a fixed amount per revolution, since the reciprocal-time speed over-weights short pitches "
        "(Σ Δt_j/Δt_{j−1} ≥ teeth, ≈ 3σ² of a pitch per tooth: ≈ 0.0033 rad/s at σ = 0.5 %, 0.053 rad/s at 2 %, 7 Hz), "
        "plus a bounded lag under deceleration. The tone wheel's speed scatter also enters Γ(ω_d) (through ω_d²) even "
        "with an encoder angle: the 'encoder angle' rows separate that part from the angle's.",
        "Why a drifting angle hurts: see the module docs of embcore.reproduce.ch7_beyond — the internal model of harmonic "
        "k turns at k·(ω_d + δ̇), so harmonic k sees k× the angle drift rate; the speed-bias rows match the sampled-loop "
        "sensitivity with the model moved to ω_d + bias. Counting tone-wheel edges (angle = edges × pitch) would not "
        "drift; it is not modelled.",
        f"Pitch-error pattern seeded ({'seed 0' if quick else 'seeds 0–9, mean'}); accelerometer noise seed 0.",
    ]
    with figure(folder, "afc.sensing.png", rep) as fig:
        a, b = fig.subplots(1, 2)
        for label, r in drift_runs.items():
            a.plot(r.time, r.integrated_disc_angle - r.disc_angle, lw=0.8, label=label)
        a.set_xlabel("t [s]")
        a.set_ylabel("integrated − true disc angle [rad]")
        a.legend(fontsize=7)
        for n, sweep in penalties.items():
            b.plot([100 * p for p in PITCH_ERRORS], sweep, "o-", label=f"order {n}")
        b.set_xlabel("tone-wheel pitch error std [% of a pitch]")
        b.set_ylabel("penalty vs ideal: tone-wheel speed, integrated angle [points]", fontsize=8)
        b.legend()
    return rep

