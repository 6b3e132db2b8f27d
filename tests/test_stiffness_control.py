"""Controllers and the time-optimal law on a calliper whose stiffness is a press-measured table
30 % stiffer than Table 4.3 at 20 kN (``press_curve`` of ``test_stiffness``)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from embcore import Friction, Params
from embcore.control import MpcSettings, NtocGains, nmpc_cost, nmpc_solve
from embcore.control.controllers import Ntoc
from embcore.control.reference import Step
from embcore.control.time_optimal import time_optimal
from embcore.metrics import overshoot, rise_time
from embcore.sim.closed_loop import simulate_closed_loop
from embcore.validation import ReferenceCurve

from test_stiffness import press_curve

PRESS = Params.optimised().replace(stiffness=press_curve())
#: The same calliper with LuGre friction (σ0 = 10⁴ N·m/rad, σ1 = 0.3 N·m·s/rad).
PRESS_LUGRE = PRESS.replace(friction=Friction.lugre(1e4, 0.3))


def _shooting(params: Params, theta0: float, theta_r: float) -> tuple[float, float]:
    """Bang–bang (+Tm_max, then −Tm_max) from rest at θ0 to rest at θ_r on the control-oriented
    model with smooth friction, written here: (switch time, final time) by ``fsolve``."""
    p, curve = params, ReferenceCurve(params)

    def rhs(_t: float, x: np.ndarray, tm: float) -> list[float]:
        force = curve.force(x[0])
        level = p.TC + (p.Ts0 + p.mu_s * force - p.TC) / (1.0 + (x[1] / p.omega_s) ** 2)
        return [x[1], (tm - p.N * force - p.Tv * x[1] - level * np.tanh(p.eps * x[1])) / p.J]

    def miss(times: np.ndarray) -> list[float]:
        t1, tf = float(times[0]), float(times[1])
        a = solve_ivp(rhs, (0.0, t1), [theta0, 0.0], method="Radau", rtol=1e-11, atol=1e-12, args=(p.Tm_max,)).y[:, -1]
        b = solve_ivp(rhs, (t1, tf), a, method="Radau", rtol=1e-11, atol=1e-12, args=(-p.Tm_max,)).y[:, -1]
        return [b[0] - theta_r, b[1] / 100.0]

    delta = theta_r - theta0
    guess = np.sqrt(delta * p.J / p.Tm_max)
    t1, tf = fsolve(miss, [guess, 2.0 * guess], xtol=1e-13)
    assert np.max(np.abs(miss(np.array([t1, tf])))) < 1e-8
    return float(t1), float(tf)


def test_time_optimal_on_the_press_curve_matches_an_independent_shooting_solution() -> None:
    theta0, theta_r = (float(v) for v in PRESS.motor_angle([2e3, 5e3]))
    ours = time_optimal(PRESS, (theta0, 0.0), (theta_r, 0.0))
    assert [mode for *_, mode in ours.arc_times] == ["max_torque", "min_torque"]
    t1, tf = _shooting(PRESS, theta0, theta_r)
    assert abs(ours.switch_times[0] - t1) < 1e-6 * tf
    assert abs(ours.final_time - tf) < 1e-6 * tf
    # The stiffer calliper needs less travel, so a shorter manoeuvre than Table 4.3's cubic.
    cubic = Params.optimised()
    a0, a_r = (float(v) for v in cubic.motor_angle([2e3, 5e3]))
    assert ours.final_time < time_optimal(cubic, (a0, 0.0), (a_r, 0.0)).final_time


@pytest.mark.parametrize("target", [5e3, 15e3])
def test_ntoc_built_for_the_press_curve_tracks_it(target: float) -> None:
    ntoc = Ntoc(PRESS, NtocGains())
    run = simulate_closed_loop(PRESS, ntoc, Step(target=target, initial=500.0, at=0.01), 0.3)
    force = np.asarray(run.clamp_force)
    final = float(np.mean(force[-50:]))
    assert abs(final - target) < 0.02 * target  # Karnopp stiction holds it within 1.3 % on the cubic too
    assert np.max(force) < target * 1.05 + 50.0
    assert np.max(np.abs(run.motor_torque)) <= PRESS.Tm_max * (1 + 1e-12)
    # Within 30 % of the time-optimal rise of the same plant (the lower bound).
    theta0, theta_r = (float(v) for v in PRESS.motor_angle([500.0, target]))
    optimum = time_optimal(PRESS, (theta0, 0.0), (theta_r, 0.0))
    optimal_rise = rise_time(optimum.time, optimum.clamp_force, 500.0, target)
    ours = rise_time(np.asarray(run.time), force, 500.0, target, start=0.01)
    assert optimal_rise <= ours < 1.3 * optimal_rise, f"{ours * 1e3:.2f} ms vs optimal {optimal_rise * 1e3:.2f} ms"


@pytest.mark.parametrize("target", [5e3, 10e3, 20e3, 28e3])
def test_ntoc_built_for_the_lugre_press_plant_rises_within_5_percent_of_time_optimal(target: float) -> None:
    # The thesis' boundary layer (4 rad, 50 rad/s) narrowed for a calliper that needs 1/1.3 the
    # angle: 2 rad, 35 rad/s (chosen by a sweep; 4 rad is 17 % slow at 5 kN, 3 rad 8 %).
    ntoc = Ntoc(PRESS_LUGRE, NtocGains(s_sat=2.0, omega_sat=35.0))
    run = simulate_closed_loop(PRESS_LUGRE, ntoc, Step(target=target, initial=500.0, at=0.01), 0.3, record_rate=5000.0)
    force = np.asarray(run.clamp_force)
    theta0, theta_r = (float(v) for v in PRESS_LUGRE.motor_angle([500.0, target]))
    optimum = time_optimal(PRESS_LUGRE, (theta0, 0.0), (theta_r, 0.0))
    optimal_rise = rise_time(optimum.time, optimum.clamp_force, 500.0, target)
    ours = rise_time(np.asarray(run.time), force, 500.0, target, start=0.01)
    assert ours < 1.05 * optimal_rise, f"{ours * 1e3:.2f} ms vs time-optimal {optimal_rise * 1e3:.2f} ms"
    assert overshoot(force, 500.0, target) < 0.03
    assert abs(float(np.mean(force[-250:])) - target) < 0.01 * target


@pytest.mark.parametrize("plant", [PRESS, PRESS_LUGRE], ids=["press", "press+lugre"])
def test_nmpc_on_the_press_curve_has_exact_derivatives_and_converges(plant: Params) -> None:
    settings = MpcSettings()
    state = dict(motor_angle=float(plant.motor_angle(9e3)), motor_speed=40.0, previous_torque=0.4)
    solution = nmpc_solve(plant, settings, 12e3, **state)
    assert solution.status == "converged"
    # The optimum is a stationary point of the cost: central differences of the f64 cost at the
    # levels off the torque bounds (the solver's Newton steps use the exact derivatives).
    u = np.asarray(solution.torque)
    h = 1e-5
    for i, level in enumerate(u):
        if abs(level) >= plant.Tm_max - 1e-9:
            continue
        up, down = u.copy(), u.copy()
        up[i] += h
        down[i] -= h
        slope = (nmpc_cost(plant, settings, 12e3, **state, torque=up) - nmpc_cost(plant, settings, 12e3, **state, torque=down)) / (2 * h)
        assert abs(slope) < 1e-4 * max(1.0, solution.cost), f"level {i}: dV/du = {slope}"
    # The cubic's optimum differs: the prediction uses the curve in force.
    cubic = nmpc_solve(Params.optimised(), settings, 12e3, **state)
    assert np.max(np.abs(cubic.torque - solution.torque)) > 1e-3


def test_explicit_mpc_table_and_judder_corner_use_the_calliper_in_use() -> None:
    from embcore.control.mpc import build_nmpc_table
    from embcore.judder.corner import BrakeCorner
    from test_mpc_table import small_layout

    def build(params: Params):  # type: ignore[no-untyped-def]
        return build_nmpc_table(params, MpcSettings(), layout=small_layout(), progress=False)

    table, thesis = build(PRESS_LUGRE), build(Params.optimised())
    assert table.parameter_hash != thesis.parameter_hash  # the hash carries the curve and the friction
    # the tabulated law differs from the thesis calliper's where the curves differ
    assert np.max(np.abs(table.values - thesis.values)) > 0.1
    corner = BrakeCorner.from_ntoc(PRESS_LUGRE)
    force = float(PRESS_LUGRE.clamp_force(corner.operating_angle))
    assert abs(corner.k_bar - force / corner.operating_angle) < 1e-9 * corner.k_bar  # (6.3): the secant
    assert abs(force - 100.0 / (2 * corner.mu_hat * corner.disc_radius)) < 1e-6 * force  # (6.17)
