"""Plant behaviour: Karnopp sticking, self-locking, invariants, the stepper and bad input."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import embcore
from embcore import InputError, ParameterError, Params, Plant, simulate_open_loop

P = Params.optimised()


def test_result_columns_and_polars() -> None:
    r = simulate_open_loop(P, np.full(20, 1.0), 1e-3)
    df = r.to_polars()
    assert df.columns == [
        "time", "motor_angle", "motor_speed", "clamp_force", "motor_torque",
        "torque_reference", "current", "voltage",
    ]
    assert len(r) == df.height == 21
    np.testing.assert_allclose(r.time, np.arange(21) * 1e-3, atol=1e-15)
    reduced = simulate_open_loop(P, np.full(20, 1.0), 1e-3, model="reduced")
    assert reduced.current is None and "voltage" not in reduced.to_polars().columns


def test_output_arrays_are_not_copied() -> None:
    r = simulate_open_loop(P, np.full(10, 1.0), 1e-3)
    # Each column owns its buffer (handed over from Rust), none is a view of another array.
    for column in r.columns().values():
        assert column.flags.c_contiguous and column.base is not None
        assert not isinstance(column.base, np.ndarray)


@pytest.mark.parametrize("angle", [-2.0, 10.0])
def test_torque_below_breakaway_leaves_the_motor_still(angle: float) -> None:
    # In the air gap Ts = Ts0; clamped, the load torque adds to the external torque Te.
    load = P.N * P.clamp_force(angle)
    breakaway = embcore.static_friction(P, angle)
    for torque in (load + 0.8 * breakaway, load - 0.8 * breakaway):
        r = simulate_open_loop(P, np.full(1000, torque), 1e-3, x0=[angle, 0.0])
        assert np.max(np.abs(r.motor_angle - angle)) < 1e-9
        assert np.all(r.motor_speed == 0.0)
    moving = simulate_open_loop(P, np.full(100, load + 1.5 * breakaway), 1e-3, x0=[angle, 0.0])
    assert moving.motor_angle[-1] > angle + 0.1


def test_self_locking_holds_the_clamp_force_at_zero_torque() -> None:
    # docs/modelling/readings.md#self-locking: mu_s > N, so static friction holds 10 kN with no motor torque ...
    theta = P.motor_angle(10_000.0)
    r = simulate_open_loop(P, np.zeros(1000), 1e-3, x0=[theta, 0.0])
    assert np.max(np.abs(r.clamp_force - 10_000.0)) < 1e-6
    # ... and a small negative torque: releasing needs |Tm + Tl| > Ts.
    plant = Plant(P, x0=[theta, 0.0])
    plant.advance(-0.2, 0.5)
    assert plant.is_stuck and plant.sample()["clamp_force"] == pytest.approx(10_000.0, abs=1e-6)
    plant.advance(-1.0, 0.05)
    assert plant.sample()["clamp_force"] < 9_000.0


def test_smooth_friction_creeps_where_karnopp_sticks() -> None:
    theta = P.motor_angle(10_000.0)
    r = simulate_open_loop(P, np.zeros(200), 1e-3, x0=[theta, 0.0], friction="smooth")
    assert r.clamp_force[-1] < 10_000.0 - 1e-3  # the tanh model cannot hold the load


def test_stepper_matches_open_loop_and_resets() -> None:
    torque = np.concatenate([np.full(30, 3.0), np.full(20, -3.0)])
    r = simulate_open_loop(P, torque, 1e-3)
    plant = Plant(P)
    forces = []
    for tm in torque:
        forces.append(plant.sample(tm)["clamp_force"])
        plant.advance(tm, 1e-3)
    np.testing.assert_array_equal(forces, r.clamp_force[:-1])
    assert plant.time == pytest.approx(0.05)
    plant.reset()
    assert plant.time == 0.0 and plant.sample()["motor_angle"] == 0.0


def test_the_run_releases_the_gil() -> None:
    # While the Rust run (~0.1 s of wall time) holds no GIL, a Python thread keeps counting;
    # with the GIL held it could not run a single bytecode until the call returned.
    ticks = 0
    done = threading.Event()

    def count() -> None:
        nonlocal ticks
        while not done.is_set():
            ticks += 1

    worker = threading.Thread(target=count)
    worker.start()
    try:
        time.sleep(0.02)
        before = ticks
        simulate_open_loop(P, np.tile(np.r_[np.full(50, 3.0), np.full(50, -3.0)], 800), 1e-3)
        during = ticks - before
    finally:
        done.set()
        worker.join()
    assert during > 1000


_SCALED = ["J", "Kt", "Lm", "Rm", "k1", "k2", "TC", "Ts0", "Tv", "mu_s", "omega_s"]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    torque=st.lists(st.floats(-6.0, 6.0), min_size=1, max_size=40),
    scales=st.lists(st.floats(0.5, 1.5), min_size=len(_SCALED), max_size=len(_SCALED)),
    x0=st.tuples(st.floats(-5.0, 30.0), st.floats(-300.0, 300.0), st.floats(-1.0, 1.0)),
    friction=st.sampled_from(["karnopp", "smooth"]),
)
def test_invariants_for_random_inputs(
    torque: list[float], scales: list[float], x0: tuple[float, float, float], friction: str
) -> None:
    try:
        params = P.replace(**{name: getattr(P, name) * s for name, s in zip(_SCALED, scales)})
    except ParameterError:
        assume(False)  # a ±50 % stiffness that is no longer increasing up to 30 kN
        raise
    theta0 = min(x0[0], params.motor_angle(params.Fcl_max))
    current0 = x0[2] * params.current_limit  # any current the amplifier allows
    r = simulate_open_loop(params, torque, 1e-3, x0=[theta0, x0[1], current0, 0.0], friction=friction)  # type: ignore[arg-type]
    for name, column in r.columns().items():
        assert np.all(np.isfinite(column)), name
    assert r.voltage is not None
    assert np.max(np.abs(r.voltage)) <= params.vq_max
    assert r.current is not None and np.max(np.abs(r.current)) <= params.current_limit
    assert np.all(r.clamp_force >= 0.0)
    assert np.max(np.abs(r.torque_reference)) <= 6.0


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"torque": [0.0, np.nan]}, InputError, r"`torque`.*element 1 is NaN"),
        ({"torque": np.zeros((2, 3))}, InputError, r"`torque`.*1-D"),
        ({"torque": ["x"]}, InputError, r"`torque`.*not real-valued"),
        ({"torque": []}, InputError, r"`torque`.*empty"),
        ({"dt": -1e-3}, InputError, r"`dt`"),
        ({"dt": 3e-4}, InputError, r"`dt`.*integer multiple of the current-loop period"),
        ({"dt": np.inf, "model": "reduced"}, InputError, r"`dt`"),
        ({"x0": [0.0, 0.0, 0.0]}, InputError, r"`x0`.*3 elements"),
        ({"x0": [0.0, np.inf]}, InputError, r"`x0`.*inf"),
        ({"x0": [0.0, 0.0, 1.0, 0.0], "model": "reduced"}, InputError, r"`x0`.*allowed 2"),
        ({"model": "quarter-car"}, InputError, r"model.*allowed \"full\""),
        ({"friction": "lugre"}, InputError, r"friction.*karnopp"),
        ({"method": "rk45"}, InputError, r"method.*rk4"),
        ({"substeps": 0}, InputError, r"`substeps`"),
    ],
)
def test_bad_inputs_raise_clear_errors(kwargs: dict[str, object], error: type, message: str) -> None:
    args: dict[str, object] = {"torque": np.ones(5), "dt": 1e-3, **kwargs}
    with pytest.raises(error, match=message):
        simulate_open_loop(P, **args)  # type: ignore[arg-type]


def test_invalid_calls_raise_instead_of_aborting() -> None:
    # Run in a child process, so that an abort (Rust panic across FFI) would show as a crash.
    script = textwrap.dedent(
        """
        import numpy as np
        from embcore import _core, Params
        p = Params.optimised()
        calls = [
            lambda: _core.simulate_open_loop(p, np.zeros(3, dtype=np.int64), 1e-3),
            lambda: _core.simulate_open_loop(p, np.zeros(3)[::2], 1e-3),
            lambda: _core.simulate_open_loop(object(), np.zeros(3), 1e-3),
            lambda: _core.motor_angle(p, np.array([-1.0])),
            lambda: _core.Plant(p, "full", x0=[0.0] * 7),
            lambda: _core.simulate_open_loop(p, np.zeros(3), 1e-3, substeps=-1),
        ]
        for call in calls:
            try:
                call()
            except Exception as exc:
                print(type(exc).__name__)
            else:
                print("no error")
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == [
        "TypeError", "InputError", "TypeError", "OutOfRangeError", "InputError", "OverflowError",
    ]
