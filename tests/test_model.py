"""Stiffness, friction and brake torque against the thesis and independent numpy formulas."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import embcore
from embcore import InputError, OutOfRangeError, Params

P = Params.optimised()


def test_published_check_point() -> None:
    # docs/modelling/plant.md#stiffness-and-load-torque, docs/modelling/readings.md#which-parameter-set-the-later-chapters-use: Fcl(5.12 rad) = 822.5 N with Table 4.3.
    assert P.clamp_force(5.12) == pytest.approx(822.5, abs=0.5)


def test_air_gap_has_no_force() -> None:
    np.testing.assert_array_equal(P.clamp_force([-3.0, -1e-9, 0.0]), [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(embcore.clamp_force_slope(P, [-1.0, 0.0]), [0.0, 0.0])


def test_slope_is_the_derivative() -> None:
    theta = np.linspace(0.1, 37.0, 50)
    h = 1e-6
    numeric = (P.clamp_force(theta + h) - P.clamp_force(theta - h)) / (2 * h)
    np.testing.assert_allclose(embcore.clamp_force_slope(P, theta), numeric, rtol=1e-7)


def test_inverse_round_trips_over_the_whole_range() -> None:
    theta_max = P.motor_angle(P.Fcl_max)
    theta = np.linspace(0.0, theta_max, 20_001)
    back = P.motor_angle(P.clamp_force(theta))
    assert np.max(np.abs(back - theta)) < 1e-9
    force = np.linspace(0.0, 30_000.0, 20_001)
    np.testing.assert_allclose(P.clamp_force(P.motor_angle(force)), force, rtol=1e-12, atol=1e-9)


@given(st.floats(0.0, 30_000.0))
def test_inverse_round_trips_property(force: float) -> None:
    theta = P.motor_angle(force)
    assert isinstance(theta, float) and theta >= 0.0
    assert abs(P.motor_angle(P.clamp_force(theta)) - theta) < 1e-9


@pytest.mark.parametrize("force", [-1.0, 30_000.5, 1e9])
def test_force_outside_the_envelope_is_rejected(force: float) -> None:
    with pytest.raises(OutOfRangeError, match=r"clamp_force.*\[0, Fcl_max = 30000\] N"):
        P.motor_angle([0.0, force])
    with pytest.raises(ValueError):
        P.motor_angle(force)


def test_shapes_are_preserved() -> None:
    grid = np.linspace(0.0, 30.0, 12).reshape(3, 4)
    assert P.clamp_force(grid).shape == (3, 4)
    assert isinstance(P.clamp_force(3), float)
    out = embcore.karnopp_friction(P, grid, 0.0, np.zeros((1, 4)))
    assert out.shape == (3, 4)


def _stribeck(p: Params, theta: np.ndarray, omega: np.ndarray) -> np.ndarray:
    force = np.where(theta > 0, p.k1 * theta**3 + p.k2 * theta**2, 0.0)
    ts = p.Ts0 + p.mu_s * force
    return p.TC + (ts - p.TC) / (1 + (omega / p.omega_s) ** 2)


def test_smooth_friction_formula() -> None:
    rng = np.random.default_rng(1)
    theta, omega = rng.uniform(-5, 37, 200), rng.uniform(-300, 300, 200)
    omega[:20] = rng.uniform(-0.01, 0.01, 20)
    expected = P.Tv * omega + _stribeck(P, theta, omega) * np.tanh(P.eps * omega)
    np.testing.assert_allclose(embcore.smooth_friction(P, theta, omega), expected, rtol=1e-13, atol=1e-15)
    expected_10 = P.Tv * omega + _stribeck(P, theta, omega) * np.tanh(10 * omega)
    np.testing.assert_allclose(embcore.smooth_friction(P, theta, omega, eps=10), expected_10, rtol=1e-13, atol=1e-15)


def test_karnopp_friction_formula() -> None:
    rng = np.random.default_rng(2)
    theta, torque = rng.uniform(-5, 37, 300), rng.uniform(-3, 3, 300)
    omega = np.concatenate([rng.uniform(-300, 300, 200), rng.uniform(-P.eps_v, P.eps_v, 100)])
    force = np.where(theta > 0, P.k1 * theta**3 + P.k2 * theta**2, 0.0)
    ts = P.Ts0 + P.mu_s * force
    external = torque - P.N * force
    slipping = P.Tv * omega + _stribeck(P, theta, omega) * np.sign(omega)
    sticking = np.sign(external) * np.minimum(np.abs(external), ts)
    expected = np.where(np.abs(omega) > P.eps_v, slipping, sticking)
    np.testing.assert_allclose(embcore.karnopp_friction(P, theta, omega, torque), expected, rtol=1e-13, atol=1e-15)


def test_static_friction_exceeds_load_torque_everywhere() -> None:
    # docs/modelling/readings.md#self-locking: mu_s > N, so Ts > N·Fcl at every force.
    theta = np.linspace(0.0, P.motor_angle(30_000.0), 500)
    assert np.all(embcore.static_friction(P, theta) > P.N * P.clamp_force(theta))


def test_brake_torque_fourier_series() -> None:
    angle = np.linspace(0, 4 * np.pi, 1000)
    force = np.full_like(angle, 732.28)
    a, phi = [15.0, 5.0, 2.0], [0.4, -1.1, 2.0]
    tb = embcore.brake_torque(force, angle, a, phi)
    expected = 2 * 0.607 * 0.127 * force + sum(
        ak * np.cos((k + 1) * angle + pk) for k, (ak, pk) in enumerate(zip(a, phi))
    )
    np.testing.assert_allclose(tb, expected, rtol=1e-13)
    # Sec. 3.4: mean 112.85 N·m at 732.28 N (mu = 0.607 is rounded: ±0.1 N·m).
    assert np.mean(tb[:-1]) == pytest.approx(112.85, abs=0.1)
    assert embcore.brake_torque(1000.0, 0.3, [], [], mu=0.5, disc_radius=0.1) == pytest.approx(100.0)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: P.clamp_force([0.0, np.nan]), r"`motor_angle`.*element 1 is NaN"),
        (lambda: P.motor_angle(np.inf), r"`clamp_force`.*inf"),
        (lambda: P.clamp_force(["a", "b"]), r"`motor_angle`.*not real-valued"),
        (lambda: P.clamp_force([1 + 2j]), r"`motor_angle`.*not real-valued"),
        (lambda: embcore.karnopp_friction(P, [1, 2], [1, 2, 3], 0.0), r"do not broadcast"),
        (lambda: embcore.brake_torque(1.0, 0.0, [1.0, 2.0], [0.0]), r"`phases`.*one phase per harmonic"),
        (lambda: embcore.brake_torque(1.0, 0.0, [[1.0]], [[0.0]]), r"`amplitudes`.*1-D"),
        (lambda: embcore.brake_torque(1.0, 0.0, mu=-1.0), r"`mu`"),
        (lambda: embcore.smooth_friction(P, 0.0, 0.0, eps=0.0), r"`eps`"),
    ],
)
def test_bad_inputs_raise_clear_errors(call: object, message: str) -> None:
    with pytest.raises(InputError, match=message):
        call()  # type: ignore[operator]


def test_a_non_params_object_is_a_type_error() -> None:
    with pytest.raises(TypeError, match="embcore.Params"):
        embcore.clamp_force(object(), 1.0)  # type: ignore[arg-type]
