"""Time-optimal control (Sec. 5.1): Fig. 5.1 and 5.2, Pontryagin's conditions, invariants, errors."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
import pytest

from embcore import InputError, OutOfRangeError, Params
from embcore.control import AngleRamp, TimeOptimalResult, time_optimal

P = Params.optimised()  # Table 4.3, as Ch. 5 (docs/modelling/readings.md#which-parameter-set-the-later-chapters-use)


@pytest.fixture(scope="module")
def fig_5_1() -> TimeOptimalResult:
    return time_optimal(P, (0.0, 10.0), (5.12, 0.0))


@pytest.fixture(scope="module")
def fig_5_2() -> TimeOptimalResult:
    return time_optimal(P, (0.0, 10.0), AngleRamp(1.92, 185.0), velocity_limit=300.0)


def at_time(result: TimeOptimalResult, time: float) -> int:
    """Index of the last sample at ``time`` (the end of the arc that finishes there)."""
    return int(np.flatnonzero(result.time == time)[0])


def test_fig_5_1_one_switch(fig_5_1: TimeOptimalResult) -> None:
    r = fig_5_1
    assert [mode for _, _, mode in r.arc_times] == ["max_torque", "min_torque"]
    assert len(r.switch_times) == 1
    assert r.switch_times[0] == pytest.approx(0.0232, rel=0.01)
    assert r.final_time == pytest.approx(0.0436, rel=0.01)
    # docs/modelling/readings.md#which-parameter-set-the-later-chapters-use, re-derived: 0.02323 s, 0.04363 s, 228.9 rad/s at the switch.
    assert r.switch_times[0] == pytest.approx(0.02323, abs=1e-5)
    assert r.final_time == pytest.approx(0.04363, abs=1e-5)
    assert r.motor_speed[at_time(r, r.switch_times[0])] == pytest.approx(228.9, rel=0.01)
    assert abs(r.terminal_error[0]) < 1e-8 and abs(r.terminal_error[1]) < 1e-6
    assert r.clamp_force[-1] == pytest.approx(822.5, abs=0.5)


def test_fig_5_2_singular_arc_on_the_velocity_limit(fig_5_2: TimeOptimalResult) -> None:
    r = fig_5_2
    assert [mode for _, _, mode in r.arc_times] == ["max_torque", "singular", "min_torque"]
    entry, exit_ = r.switch_times
    assert entry == pytest.approx(0.0312, rel=0.02)
    assert exit_ == pytest.approx(0.0506, rel=0.02)
    assert r.final_time == pytest.approx(0.060, rel=0.02)
    on_arc = (r.time >= entry) & (r.time <= exit_)
    singular = on_arc & (np.abs(r.motor_torque) < P.Tm_max)
    np.testing.assert_array_equal(r.motor_speed[singular], 300.0)
    # Tm_cv (5.15) rises with the clamp force along the arc: 0.48–0.55 N·m.
    assert r.motor_torque[singular].min() == pytest.approx(0.48, abs=0.01)
    assert r.motor_torque[singular].max() == pytest.approx(0.55, abs=0.01)
    theta_r, omega_r = AngleRamp(1.92, 185.0)(r.final_time)
    assert r.motor_angle[-1] == pytest.approx(theta_r, abs=1e-8)
    assert r.motor_speed[-1] == pytest.approx(omega_r, abs=1e-6)


def test_costate_p2_changes_sign_at_the_switch(fig_5_1: TimeOptimalResult) -> None:
    r = fig_5_1
    switch = at_time(r, r.switch_times[0])
    p2 = r.costates[:, 1]
    assert abs(p2[switch]) < 1e-12
    assert np.all(p2[:switch] < 0.0) and np.all(p2[switch + 2 :] > 0.0)
    # Tm = −Tm_max·sgn(p2) (5.11) on every sample but the switch.
    off_switch = np.abs(p2) > 1e-12
    np.testing.assert_array_equal(r.motor_torque[off_switch], -P.Tm_max * np.sign(p2[off_switch]))
    # Set-point: H = 0 all along (free final time, fixed target).
    assert np.max(np.abs(r.hamiltonian)) < 1e-8
    assert r.pontryagin.satisfied() and r.pontryagin.multiplier is None


def test_costates_on_the_singular_arc(fig_5_2: TimeOptimalResult) -> None:
    r = fig_5_2
    entry, exit_ = r.switch_times
    on_arc = (r.time >= entry) & (r.time <= exit_)
    p1, p2 = r.costates[on_arc, 0], r.costates[on_arc, 1]
    assert np.max(np.abs(p2)) < 1e-12
    assert np.ptp(p1) < 1e-14 and p1[0] < 0.0  # (5.12)–(5.13): p1 = −µ constant, µ > 0
    # Moving target: H(tf) = p(tf)·ẋ_r(tf) = p1(tf)·185, constant along the trajectory.
    np.testing.assert_allclose(r.hamiltonian, r.costates[-1, 0] * 185.0, rtol=0, atol=1e-9)
    check = r.pontryagin
    assert check.satisfied() and check.multiplier is not None and check.multiplier > 0.0


def _sine(time: float) -> tuple[float, float]:
    w = 20.0 * math.pi
    return 8.0 + 2.0 * math.sin(w * time), 2.0 * w * math.cos(w * time)


THETA_20KN = float(P.motor_angle(20_000.0))


@pytest.mark.parametrize(
    ("x0", "target", "limit"),
    [
        ((0.0, 0.0), (float(P.motor_angle(1_000.0)), 0.0), None),  # short step, bang–bang
        ((-2.0, 0.0), (THETA_20KN, 0.0), None),  # from the air gap, singular arc
        ((THETA_20KN, 0.0), (0.0, 0.0), None),  # release: −Tm_max first
        ((0.0, 300.0), (THETA_20KN, 0.0), None),  # starts on the limit
        ((0.0, 0.0), _sine, None),  # a reference function
        ((0.0, 10.0), (5.12, 0.0), 150.0),  # Fig. 5.1 with a lower limit
    ],
)
def test_invariants(
    x0: tuple[float, float],
    target: tuple[float, float] | Callable[[float], tuple[float, float]],
    limit: float | None,
) -> None:
    r = time_optimal(P, x0, target, velocity_limit=limit)
    speed_limit = P.omega_max if limit is None else limit
    assert np.max(np.abs(r.motor_torque)) <= P.Tm_max
    assert np.max(np.abs(r.motor_speed)) <= speed_limit * (1 + 1e-12)
    assert np.all(np.diff(r.time) >= 0.0) and r.time[0] == 0.0 and r.time[-1] == r.final_time
    starts = [a for a, _, _ in r.arc_times]
    ends = [b for _, b, _ in r.arc_times]
    assert starts[0] == 0.0 and starts[1:] == ends[:-1] == r.switch_times and ends[-1] == r.final_time
    theta_r, omega_r = (target if callable(target) else lambda _: target)(r.final_time)
    assert r.motor_angle[-1] == pytest.approx(theta_r, abs=1e-7)
    assert r.motor_speed[-1] == pytest.approx(omega_r, abs=1e-5)
    assert r.pontryagin.satisfied(), r.pontryagin


def test_lower_velocity_limit_adds_a_singular_arc_and_time() -> None:
    free = time_optimal(P, (0.0, 10.0), AngleRamp(1.92, 185.0), velocity_limit=math.inf)
    assert [mode for _, _, mode in free.arc_times] == ["max_torque", "min_torque"]
    limited = time_optimal(P, (0.0, 10.0), AngleRamp(1.92, 185.0), velocity_limit=300.0)
    assert limited.final_time > free.final_time
    assert np.max(free.motor_speed) > 300.0


def test_reference_function_matches_the_ramp(fig_5_2: TimeOptimalResult) -> None:
    r = time_optimal(P, (0.0, 10.0), lambda t: (1.92 + 185.0 * t, 185.0), velocity_limit=300.0)
    np.testing.assert_allclose(r.switch_times, fig_5_2.switch_times, rtol=0, atol=1e-9)
    assert r.final_time == pytest.approx(fig_5_2.final_time, abs=1e-9)
    assert r.pontryagin.satisfied()


def test_final_time_barely_depends_on_eps(fig_5_1: TimeOptimalResult) -> None:
    # docs/modelling/readings.md#slope-of-the-smooth-friction: tf changes by ≈ 2e-6 s over eps = 1…1e4.
    for eps in (10.0, 1e4):
        r = time_optimal(P, (0.0, 10.0), (5.12, 0.0), eps=eps)
        assert abs(r.final_time - fig_5_1.final_time) < 5e-6
        assert r.pontryagin.satisfied()


def test_result_table_and_immutability(fig_5_2: TimeOptimalResult) -> None:
    df = fig_5_2.to_polars()
    assert df.columns == [
        "time",
        "motor_angle",
        "motor_speed",
        "motor_torque",
        "clamp_force",
        "costate_angle",
        "costate_speed",
        "hamiltonian",
        "reference_angle",
        "reference_speed",
    ]
    assert df.height == len(fig_5_2.time) and fig_5_2.costates.shape == (df.height, 2)
    np.testing.assert_allclose(df["reference_angle"].to_numpy(), 1.92 + 185.0 * fig_5_2.time)
    with pytest.raises(dataclasses.FrozenInstanceError):
        fig_5_2.final_time = 0.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("x0", "target", "options", "error"),
    [
        ((math.nan, 0.0), (5.0, 0.0), {}, InputError),
        ((0.0, 0.0, 0.0), (5.0, 0.0), {}, InputError),
        ((0.0, 0.0), (5.0, math.inf), {}, InputError),
        ((0.0, 0.0), "ab", {}, InputError),
        ((0.0, 0.0), lambda t: (1.0, 2.0, 3.0), {}, InputError),
        ((5.0, 0.0), (5.0, 0.0), {}, InputError),
        ((0.0, 10.0), (5.12, 0.0), {"eps": 0.0}, InputError),
        ((0.0, 10.0), (5.12, 0.0), {"step": -1e-6}, InputError),
        ((0.0, 10.0), (5.12, 0.0), {"velocity_limit": math.nan}, InputError),
        ((0.0, 0.0), (50.0, 0.0), {}, OutOfRangeError),  # above Fcl_max
        ((0.0, 0.0), (5.0, 400.0), {}, OutOfRangeError),  # above the speed limit
        ((0.0, 400.0), (5.0, 0.0), {}, OutOfRangeError),
        ((0.0, 0.0), AngleRamp(1.0, 300.0), {}, OutOfRangeError),  # can never be caught
        ((0.0, 0.0), AngleRamp(35.0, 100.0), {}, OutOfRangeError),  # caught beyond Fcl_max
    ],
)
def test_bad_input_raises(
    x0: tuple[float, ...],
    target: object,
    options: dict[str, float],
    error: type[Exception],
) -> None:
    with pytest.raises(error) as raised:
        time_optimal(P, x0, target, **options)  # type: ignore[arg-type]
    assert isinstance(raised.value, ValueError)
