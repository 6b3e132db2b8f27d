"""Integrator accuracy against scipy Radau, convergence order, and the Fig. 3.14 model overlap."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import embcore
from embcore import Params, Plant, simulate_open_loop
from embcore.validation import simulate_full_order_scipy

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from profiles import clamp_release_cycle  # noqa: E402

P = Params.optimised()


@pytest.mark.parametrize(("friction", "integrator"), [("karnopp", "auto"), ("karnopp", "sdirk3"), ("smooth", "auto")])
def test_full_order_matches_scipy_radau_on_a_bang_bang_profile(friction: str, integrator: str) -> None:
    # 0.3 s: full torque in and out, a hold (Karnopp sticks), release through the air gap.
    torque = clamp_release_cycle(0.3)
    ours = simulate_open_loop(P, torque, 1e-3, friction=friction, integrator=integrator)  # type: ignore[arg-type]
    ref = simulate_full_order_scipy(P, torque, 1e-3, friction=friction, rtol=1e-10, atol=1e-12)  # type: ignore[arg-type]
    force_range = np.ptp(ref["clamp_force"])
    assert force_range > 5_000.0
    rms = np.sqrt(np.mean((ours.clamp_force - ref["clamp_force"]) ** 2))
    assert rms < 2e-3 * force_range, f"RMS {rms:.3g} N over a {force_range:.0f} N range"
    speed_rms = np.sqrt(np.mean((ours.motor_speed - ref["motor_speed"]) ** 2))
    assert speed_rms < 2e-3 * np.ptp(ref["motor_speed"])
    assert np.max(np.abs(ours.voltage - ref["voltage"])) < 0.5  # type: ignore[operator]


def _reduced_radau(torque: np.ndarray) -> np.ndarray:
    """Clamp force after each sample of the control-oriented model by scipy Radau (rtol 1e-10)."""

    def rhs(_t: float, x: np.ndarray, tm: float) -> list[float]:
        friction = embcore.smooth_friction(P, x[0], x[1])
        return [x[1], (-P.N * P.clamp_force(x[0]) - friction + tm) / P.J]

    x = np.zeros(2)
    forces = [0.0]
    for tm in torque:
        x = solve_ivp(rhs, (0.0, 1e-3), x, method="Radau", rtol=1e-10, atol=1e-12, args=(tm,)).y[:, -1]
        forces.append(P.clamp_force(x[0]))
    return np.asarray(forces)


def test_reduced_model_matches_scipy_radau() -> None:
    # 0.3 s with every phase of the smooth friction's stiff layer at ω = 0: break-away from rest,
    # a reversal under full torque, coming to rest in the clamp, creeping in static friction.
    # The layered steps (RK4 outside the layer, located entries, error-controlled SDIRK3 in it)
    # are within 0.1 N at 1 ms steps and 10⁻⁴ N at 100 µs; fixed SDIRK3 steps at 200 µs are
    # newtons off (order reduction where the tanh turns).
    torque = clamp_release_cycle(0.3)
    reference = _reduced_radau(torque)

    def rms(**options: object) -> float:
        ours = simulate_open_loop(P, torque, 1e-3, model="reduced", **options)  # type: ignore[arg-type]
        return float(np.sqrt(np.mean((ours.clamp_force - reference) ** 2)))

    assert np.ptp(reference) > 5_000.0
    assert rms(substeps=2) < 1e-4
    assert rms(max_step=1e-3) < 0.1
    assert rms(max_step=1e-3) > 4.0 * rms(max_step=5e-4)
    assert rms(substeps=1, integrator="sdirk3") > 1.0


def test_full_order_smooth_friction_converges_to_scipy_radau() -> None:
    # The full model with smooth friction (the current limit in play): the layered steps converge
    # fast to Radau; fixed SDIRK3 steps stay near 2 N at 1–4 steps per current-loop period.
    torque = clamp_release_cycle(0.3)
    ref = simulate_full_order_scipy(P, torque, 1e-3, friction="smooth", rtol=1e-10, atol=1e-12)

    def rms(substeps: int, integrator: str) -> float:
        ours = simulate_open_loop(P, torque, 1e-3, friction="smooth", substeps=substeps, integrator=integrator)  # type: ignore[arg-type]
        return float(np.sqrt(np.mean((ours.clamp_force - ref["clamp_force"]) ** 2)))

    assert rms(2, "auto") < 5e-3
    assert rms(4, "auto") < 2e-4
    assert rms(4, "sdirk3") > 0.5


def test_fixed_rk4_steps_trade_accuracy_for_speed_on_smooth_friction() -> None:
    # integrator="rk4": fixed RK4 steps throughout, the stiff layer at ω = 0 included. One step per
    # sample of the control-oriented model is the discrete model with RK4, bit for bit; against
    # Radau the error stays bounded (newtons, not divergence) and is far above the layered steps'.
    torque = clamp_release_cycle(0.3)
    reference = _reduced_radau(torque)
    rk4 = simulate_open_loop(P, torque, 1e-3, model="reduced", friction="smooth", integrator="rk4", max_step=1e-3)
    discrete = simulate_open_loop(P, torque, 1e-3, model="discrete", method="rk4")
    assert rk4.clamp_force.view(np.uint64).tolist() == discrete.clamp_force.view(np.uint64).tolist()
    for step in (1e-3, 2e-4):
        force = simulate_open_loop(P, torque, 1e-3, model="reduced", integrator="rk4", max_step=step).clamp_force
        error = float(np.sqrt(np.mean((force - reference) ** 2)))
        assert 0.1 < error < 30.0, (step, error)
    full = simulate_open_loop(P, torque, 1e-3, friction="smooth", integrator="rk4")
    ref = simulate_full_order_scipy(P, torque, 1e-3, friction="smooth", rtol=1e-10, atol=1e-12)
    assert np.all(np.isfinite(full.clamp_force)) and np.all(full.clamp_force >= 0.0)
    assert float(np.sqrt(np.mean((full.clamp_force - ref["clamp_force"]) ** 2))) < 30.0


def test_max_step_is_validated() -> None:
    torque = np.ones(3)
    with pytest.raises(embcore.InputError, match="max_step"):
        simulate_open_loop(P, torque, 1e-3, model="reduced", max_step=0.0)
    with pytest.raises(embcore.InputError, match="max_step"):
        simulate_open_loop(P, torque, 1e-3, model="reduced", max_step=float("nan"))
    with pytest.raises(embcore.InputError, match="max_step applies to model=\"reduced\""):
        simulate_open_loop(P, torque, 1e-3, model="full", max_step=1e-4)


@pytest.mark.parametrize(
    ("model", "integrator", "order"),
    [("full", "sdirk3", 3.0), ("full", "auto", 4.0), ("full", "rk4", 4.0), ("reduced", "sdirk3", 3.0), ("reduced", "auto", 4.0), ("reduced", "rk4", 4.0)],
)
def test_global_error_converges_at_the_scheme_order(model: str, integrator: str, order: float) -> None:
    # A smooth case: clamping from 150 rad/s with no stop (no friction switch, no air gap), so
    # both models slip throughout: SDIRK3 (order 3), or explicit RK4 with "auto" (order 4).
    # The reduced model has no electrical mode, so it is tested on longer steps (1 ms at n = 1)
    # to stay clear of the Newton-tolerance floor.
    torque = np.r_[np.full(10, 2.0), np.full(10, -1.0)]
    x0 = [5.0, 150.0]
    params = P if model == "full" else P.replace(current_loop_period=1e-3)

    def run(substeps: int) -> np.ndarray:
        r = simulate_open_loop(params, torque, 1e-3, model=model, x0=x0, substeps=substeps, integrator=integrator)  # type: ignore[arg-type]
        assert np.all(r.motor_speed > 0)
        return r.clamp_force

    reference = run(512)
    substeps = np.array([1, 2, 4, 8, 16])
    errors = np.array([np.max(np.abs(run(int(n)) - reference)) for n in substeps])
    # Fitted above 10⁻¹⁰ N, where the Newton tolerance and round-off take over (RK4 reaches it).
    above = errors > 1e-10
    assert above.sum() >= 3, f"errors {errors}"
    slope = np.polyfit(np.log(params.current_loop_period / substeps[above]), np.log(errors[above]), 1)[0]
    assert abs(slope - order) < 0.3, f"observed order {slope:.2f}, errors {errors}"


def _tracking(model: str, reference: np.ndarray, **options: str) -> np.ndarray:
    """Clamp force under a PD-plus-load-feed-forward torque law at 1 kHz (not a thesis controller)."""
    plant = Plant(P, model, **options)  # type: ignore[arg-type]
    forces = []
    for force_ref in reference:
        s = plant.sample()
        theta_ref = P.motor_angle(force_ref)
        torque = P.N * force_ref + 3.0 * (theta_ref - s["motor_angle"]) - 0.05 * s["motor_speed"]
        forces.append(s["clamp_force"])
        plant.advance(float(np.clip(torque, -P.Tm_max, P.Tm_max)), 1e-3)
    return np.asarray(forces)


_T = np.arange(600) * 1e-3
_MANOEUVRES = {
    "10 kN step": np.full_like(_T, 10e3),
    "20 kN step": np.full_like(_T, 20e3),
    "30 kN step": np.full_like(_T, 30e3),
    "10 + sin(20πt) kN": 10e3 + 1e3 * np.sin(20 * np.pi * _T),
    "20 + sin(20πt) kN": 20e3 + 1e3 * np.sin(20 * np.pi * _T),
}


@pytest.mark.parametrize("name", list(_MANOEUVRES))
def test_the_three_models_overlap_as_in_fig_3_14(name: str) -> None:
    # Metric: RMS clamp-force difference between each pair of models over 0.6 s, relative to
    # the manoeuvre's peak reference; tolerance 2 %. Discrete model: forward Euler at 1 ms.
    reference = _MANOEUVRES[name]
    responses = {
        "full": _tracking("full", reference),
        "reduced": _tracking("reduced", reference),
        "discrete": _tracking("discrete", reference, method="euler"),
    }
    scale = reference.max()
    assert responses["full"][-1] > 0.9 * reference[-1]
    for a, b in [("full", "reduced"), ("full", "discrete"), ("reduced", "discrete")]:
        rms = np.sqrt(np.mean((responses[a] - responses[b]) ** 2))
        assert rms < 0.02 * scale, f"{a} vs {b}: {100 * rms / scale:.2f} %"
