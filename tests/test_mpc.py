"""Online NMPC (Sec. 5.3): settings, the Rust solver against the independent scipy reference,
batched solves, and the controller in closed loop on the full-order plant at 250 Hz."""

from __future__ import annotations

import numpy as np
import pytest

import embcore
from embcore import metrics
from embcore.control import (
    MpcSettings,
    Nmpc,
    Step,
    nmpc_cost,
    nmpc_solve,
    nmpc_solve_batch,
    simulate_closed_loop,
)
from embcore.validation import reference_cost, reference_solve
from embcore.errors import InputError, OutOfRangeError, ParameterError

P = embcore.Params.optimised()
S = MpcSettings()
START = 400.0
X0 = (float(P.motor_angle(START)), 0.0)
RATE = 250.0


def random_states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Fcl_r, Fcl ∈ U[0, 30 kN], ω ∈ U[−300, 300] rad/s, Tm(k−1) ∈ U[−3, 3] N·m."""
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(0.0, 30e3, n),
        rng.uniform(0.0, 30e3, n),
        rng.uniform(-300.0, 300.0, n),
        rng.uniform(-3.0, 3.0, n),
    )


def test_settings_are_validated_with_the_field_named() -> None:
    assert MpcSettings().hp == 10
    for kwargs, field in [
        ({"hu": 0}, "settings.hu"),
        ({"hu": 4}, "settings.hu"),
        ({"hp": 1, "hu": 2}, "settings.hu"),
        ({"hp": 0}, "settings.hp"),
        ({"w_r": -1.0}, "settings.w_r"),
        ({"w_q": -0.5}, "settings.w_q"),
        ({"w_p": float("nan")}, "settings.w_p"),
        ({"ts": 0.0}, "settings.ts"),
        ({"force_scale": -100.0}, "settings.force_scale"),
        ({"seed_levels": 1}, "settings.seed_levels"),
        ({"max_iterations": 0}, "settings.max_iterations"),
    ]:
        with pytest.raises(ParameterError, match=field):
            MpcSettings(**kwargs)  # type: ignore[arg-type]


def test_bad_states_are_clear_errors() -> None:
    with pytest.raises(InputError, match="state"):
        nmpc_solve(P, S, 1e3, clamp_force=500.0, motor_speed=float("nan"), previous_torque=0.0)
    with pytest.raises(OutOfRangeError, match="clamp_force"):
        nmpc_solve(P, S, 1e3, clamp_force=float("nan"), motor_speed=0.0, previous_torque=0.0)
    with pytest.raises(InputError, match="exactly one"):
        nmpc_solve(P, S, 1e3, motor_speed=0.0, previous_torque=0.0)
    with pytest.raises(InputError, match="warm_start"):
        nmpc_solve(P, S, 1e3, motor_angle=1.0, motor_speed=0.0, previous_torque=0.0, warm_start=[0.0])
    with pytest.raises(InputError, match="motor_speed"):
        nmpc_solve_batch(P, S, [1e3, 2e3], motor_angle=[1.0, 2.0], motor_speed=[0.0, np.nan], previous_torque=[0.0, 0.0])
    with pytest.raises(InputError, match="previous_torque"):
        nmpc_solve_batch(P, S, [1e3, 2e3], motor_angle=[1.0, 2.0], motor_speed=[0.0, 0.0], previous_torque=[0.0])
    c = Nmpc(P)
    with pytest.raises(InputError, match="measurement"):
        c.step(float("nan"), 0.0, 0.0, 1e3)


def test_reference_gradient_and_model_agree_with_rust() -> None:
    x = np.array([1.3, -0.2])
    args = (P, S, 12e3, 12.0, 40.0, 0.4)
    cost, grad = reference_cost(*args, x)
    h = 1e-6
    fd = [(reference_cost(*args, x + h * e)[0] - reference_cost(*args, x - h * e)[0]) / (2 * h) for e in np.eye(2)]
    assert grad == pytest.approx(fd, rel=1e-6)
    rust = nmpc_cost(P, S, 12e3, motor_angle=12.0, motor_speed=40.0, previous_torque=0.4, torque=x)
    assert rust == pytest.approx(cost, rel=1e-12)


def _agreement(reference: np.ndarray, force: np.ndarray, speed: np.ndarray, previous: np.ndarray) -> dict[str, np.ndarray]:
    rust = nmpc_solve_batch(P, S, reference, clamp_force=force, motor_speed=speed, previous_torque=previous, threads=1)
    rel, move, unique, model = [], [], [], []
    for i in range(reference.size):
        ref = reference_solve(
            P, S, float(reference[i]), motor_angle=float(rust.motor_angle[i]), motor_speed=float(speed[i]),
            previous_torque=float(previous[i]),
        )
        rel.append((rust.cost[i] - ref.cost) / ref.cost)
        move.append(abs(rust.first_move[i] - ref.first_move))
        unique.append(ref.unique)
        at_ref = nmpc_cost(
            P, S, float(reference[i]), motor_angle=float(rust.motor_angle[i]), motor_speed=float(speed[i]),
            previous_torque=float(previous[i]), torque=ref.torque,
        )
        model.append(abs(at_ref - ref.cost) / ref.cost)
    assert np.all(rust.status == 0)
    return {"rel": np.array(rel), "move": np.array(move), "unique": np.array(unique), "model": np.array(model)}


def test_rust_nmpc_agrees_with_the_scipy_reference_on_random_states() -> None:
    # 300 here (≈ 10 s); benchmarks/nmpc.py runs the acceptance set of 1000.
    a = _agreement(*random_states(300, seed=6))
    assert a["model"].max() < 1e-10  # the same problem, to round-off
    assert a["rel"].max() <= 1e-6  # Rust never worse than the reference's best
    same = a["unique"] & (np.abs(a["rel"]) <= 1e-6)  # where Rust is better, the reference missed
    assert same.sum() >= 250
    assert a["move"][same].max() <= 1e-3


def test_rust_nmpc_agrees_on_closed_loop_states() -> None:
    # Hold phases at the friction edge, the flat start, the speed limit: the hard states.
    states = []
    for target, start in [(2e3, 0.0), (20e3, START), (13e3, 0.0)]:
        r = simulate_closed_loop(P, Nmpc(P), Step(target, initial=start), 0.2, control_rate=RATE, x0=(float(P.motor_angle(start)), 0.0))
        previous = np.concatenate([[0.0], r.torque_reference[:-1]])
        idx = np.arange(0, r.time.size, 3)
        states.append((np.full(idx.size, target), r.measured_clamp_force[idx], r.measured_motor_speed[idx], previous[idx]))
    reference, force, speed, previous = (np.concatenate(column) for column in zip(*states, strict=True))
    a = _agreement(reference, force, speed, previous)
    assert a["rel"].max() <= 1e-6
    same = a["unique"] & (np.abs(a["rel"]) <= 1e-6)
    assert a["move"][same].max() <= 1e-3


def test_rust_nmpc_agrees_near_rest() -> None:
    # At rest the stick band |Tm − N·Fcl| < Ts makes "do not move" a local minimum; the
    # correction's basin starts just past the band edge.
    rng = np.random.default_rng(11)
    n = 150
    reference = rng.uniform(500.0, 30e3, n)
    force = np.clip(reference + rng.uniform(-200.0, 200.0, n), 0.0, 30e3)
    speed = rng.uniform(-5.0, 5.0, n)
    static = P.Ts0 + P.mu_s * force
    previous = P.N * force + rng.uniform(-1.0, 1.0, n) * static
    a = _agreement(reference, force, speed, previous)
    assert a["rel"].max() <= 1e-6
    same = a["unique"] & (np.abs(a["rel"]) <= 1e-6)
    assert same.sum() >= 100
    assert a["move"][same].max() <= 1e-3


def test_batch_is_deterministic_and_matches_single_solves() -> None:
    reference, force, speed, previous = random_states(1500, seed=3)
    one = nmpc_solve_batch(P, S, reference, clamp_force=force, motor_speed=speed, previous_torque=previous, threads=1)
    two = nmpc_solve_batch(P, S, reference, clamp_force=force, motor_speed=speed, previous_torque=previous, threads=2)
    np.testing.assert_array_equal(one.torque, two.torque)
    np.testing.assert_array_equal(one.cost, two.cost)
    assert one.torque.shape == (1500, 2)
    assert np.all(np.abs(one.torque) <= P.Tm_max)
    for i in (0, 777, 1499):
        single = nmpc_solve(P, S, reference[i], clamp_force=force[i], motor_speed=speed[i], previous_torque=previous[i])
        assert single.cost == one.cost[i]
        assert single.first_move == pytest.approx(one.torque[i, 0] - previous[i], abs=1e-15)
    warm = nmpc_solve_batch(
        P, S, reference[:50], clamp_force=force[:50], motor_speed=speed[:50], previous_torque=previous[:50], warm_start=one.torque[:50]
    )
    np.testing.assert_allclose(warm.cost, one.cost[:50], rtol=1e-12)
    above = nmpc_solve(P, S, 30e3, clamp_force=33e3, motor_speed=0.0, previous_torque=0.0)  # the thesis grid reaches 33 kN
    assert above.constraints_active and above.force_excess > 2.9e3


def test_standalone_controller_step_and_reset() -> None:
    c = Nmpc(P)
    assert c.last_solution() is None
    u = c.step(START, 0.0, 0.0, 20e3)
    assert u == pytest.approx(3.0)
    s = c.last_solution()
    assert s is not None and s.status == "converged" and s.first_move == pytest.approx(u)
    c.reset()
    assert c.last_solution() is None
    assert c.control_rate == pytest.approx(250.0)


@pytest.mark.parametrize(("target", "start", "max_overshoot"), [(20e3, START, 0.01), (2e3, START, 0.05), (20e3, 0.0, 0.01), (2e3, 0.0, 0.05)])
def test_closed_loop_steps_at_250_hz(target: float, start: float, max_overshoot: float) -> None:
    x0 = (float(P.motor_angle(start)), 0.0)
    r = simulate_closed_loop(P, Nmpc(P), Step(target, initial=start), 0.25, control_rate=RATE, x0=x0)
    m = metrics.step_metrics(r.time, r.clamp_force, start, target, motor_speed=r.motor_speed)
    assert m.overshoot <= max_overshoot
    assert np.all(np.abs(r.torque_reference) <= P.Tm_max)
    assert abs(r.clamp_force[-1] - target) <= 0.01 * target
    assert m.peak_speed <= P.omega_max + 1.0  # the speed constraint (penalty) holds on the plant
    assert m.rise_time < 0.12


def test_control_horizon_one_slows_as_the_prediction_horizon_grows() -> None:
    def rise(hp: int, hu: int) -> float:
        r = simulate_closed_loop(P, Nmpc(P, MpcSettings(hp=hp, hu=hu)), Step(2e3, initial=START), 0.3, control_rate=RATE, x0=X0)
        return metrics.rise_time(r.time, r.clamp_force, START, 2e3)

    assert rise(10, 1) > 1.2 * rise(10, 2)
    assert rise(20, 1) > 1.5 * rise(10, 1)


def test_the_loop_rate_must_match_the_prediction_model() -> None:
    with pytest.raises(InputError, match="control_rate"):
        simulate_closed_loop(P, Nmpc(P), Step(2e3), 0.01)  # default 1 kHz against ts = 4 ms
    r = simulate_closed_loop(P, Nmpc(P, MpcSettings(ts=1e-3, hp=40)), Step(2e3), 0.01, control_rate=1000.0)
    assert r.time.size == 11
