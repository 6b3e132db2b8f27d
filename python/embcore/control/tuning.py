"""Controller tuning: NTOC gains by LQR (5.35)–(5.39) and the baseline PI tuning rule."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.linalg  # type: ignore[import-untyped]

from embcore.errors import ParameterError
from embcore.metrics import overshoot
from embcore.params import Params

from .controllers import CascadedPi, NtocGains, PiGains
from .reference import Step
from .switching import fit_switching_curve

__all__ = ["lqr_gains", "ntoc_gains_from_lqr", "tune_baseline_pi"]


def lqr_gains(params: Params, rho: float, gamma: float) -> tuple[float, float]:
    """LQR on θ̈ = Tm/J with cost ∫ (θ + γ·ω)² + ρ·Tm² dt (5.35)–(5.36).

    Returns
    -------
    kp, kd : float
        Tm = −kp·θ − kd·ω + kp·θ_r [N·m/rad, N·m·s/rad].
    """
    if not (np.isfinite(rho) and rho > 0):
        raise ParameterError(f"parameter `rho` = {rho} is invalid: allowed finite and > 0")
    if not (np.isfinite(gamma) and gamma >= 0):
        raise ParameterError(f"parameter `gamma` = {gamma} is invalid: allowed finite and ≥ 0 [s]")
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0], [1.0 / params.J]])
    c = np.array([[1.0, gamma]])
    p = scipy.linalg.solve_continuous_are(a, b, c.T @ c, np.array([[rho]]))
    k = (b.T @ p) / rho
    return float(k[0, 0]), float(k[0, 1])


def ntoc_gains_from_lqr(
    params: Params, rho: float, gamma: float, ks: float = 2.0, *, xi0: float | None = None
) -> NtocGains:
    """(ρ, γ, ks) → NtocGains by the literal mapping of (5.37)–(5.39) (docs/modelling/readings.md#gain-mapping).

    s_sat = b·ks/kp and ω_sat = (kd/b + ks·ξ(0)/s_sat)⁻¹ with b = Tm_max/J. This reproduces the
    published s_sat = 4.12 rad at ρ = 4e-8, and gives ω_sat ≈ 88 rad/s at γ = 0.03 (the thesis
    prints 50; no reading reproduces both that and "γ = 0.001 → negative", docs/modelling/readings.md#gain-mapping), so the
    experimental ``NtocGains()`` defaults remain the recommended gains.

    Raises
    ------
    ParameterError
        If the mapping gives ω_sat ≤ 0 (the closed loop would oscillate), e.g. γ = 0.001.
    """
    kp, kd = lqr_gains(params, rho, gamma)
    xi = fit_switching_curve(params).xi0 if xi0 is None else xi0
    b = params.Tm_max / params.J
    s_sat = b * ks / kp
    inverse = kd / b + ks * xi / s_sat
    if inverse <= 0:
        raise ParameterError(
            f"parameter `gamma` = {gamma} is invalid: the LQR mapping gives omega_sat = "
            f"{1.0 / inverse if inverse != 0 else float('inf'):.1f} rad/s; allowed omega_sat > 0 "
            "(raise gamma or rho)"
        )
    return NtocGains(ks=ks, s_sat=s_sat, omega_sat=1.0 / inverse)


def _worst_overshoot(params: Params, gains: PiGains, period: float, steps: Sequence[float], duration: float) -> float:
    from embcore.sim.closed_loop import simulate_closed_loop

    worst = 0.0
    for target in steps:
        run = simulate_closed_loop(params, CascadedPi(gains, period), Step(target), duration, control_rate=1.0 / period)
        worst = max(worst, overshoot(run.clamp_force, 0.0, target))
    return worst


def tune_baseline_pi(
    params: Params,
    *,
    control_rate: float = 1000.0,
    steps: Sequence[float] = (2e3, 20e3, 30e3),
    max_overshoot: float = 0.01,
    speed_bandwidth: float = 150.0,
    gain_range: tuple[float, float] = (0.005, 0.5),
    duration: float = 0.4,
    iterations: int = 30,
) -> PiGains:
    """The baseline PI tuning rule (docs/modelling/readings.md#baseline-pi-tuning-rule, the thesis' "full torque, no wind-up").

    Force P loop with its speed command clipped to ±omega_max, speed PI with a double pole at
    ``speed_bandwidth`` and clamping anti-wind-up, torque clipped to ±Tm_max; the force gain is
    the largest (bisection over ``gain_range``) that keeps the overshoot ≤ ``max_overshoot`` on
    every step in ``steps`` (from 0 N, full-order plant, ideal sensors).
    """
    period = 1.0 / control_rate
    lo, hi = gain_range

    def worst(gain: float) -> float:
        return _worst_overshoot(params, PiGains.from_speed_bandwidth(params, gain, speed_bandwidth), period, steps, duration)

    if worst(lo) > max_overshoot:
        raise ParameterError(f"parameter `gain_range` = {gain_range} is invalid: even {lo} rad/s/N overshoots")
    if worst(hi) <= max_overshoot:
        return PiGains.from_speed_bandwidth(params, hi, speed_bandwidth)
    for _ in range(iterations):
        mid = np.sqrt(lo * hi)
        if worst(mid) <= max_overshoot:
            lo = mid
        else:
            hi = mid
    return PiGains.from_speed_bandwidth(params, float(lo), speed_bandwidth)
