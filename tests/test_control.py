"""Clamp-force control: switching curve, gain mapping, controllers standalone and in closed loop."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import embcore
from embcore import metrics
from embcore.control import (
    CascadedPi,
    Ntoc,
    NtocGains,
    ScheduledLayer,
    Sensors,
    Sine,
    Step,
    TimeOptimalFeedback,
    Triangle,
    fit_switching_curve,
    lqr_gains,
    ntoc_gains_from_lqr,
    simulate_closed_loop,
    tune_baseline_pi,
)
from embcore.errors import InputError, OutOfRangeError, ParameterError

P = embcore.Params.optimised()
START = 400.0
X0 = (float(P.motor_angle(START)), 0.0)


@pytest.fixture(scope="module")
def pi_baseline() -> CascadedPi:
    return CascadedPi(tune_baseline_pi(P))


def step_run(controller: embcore.control.ClampForceController, target: float, **kwargs: object) -> metrics.StepMetrics:
    r = simulate_closed_loop(P, controller, Step(target, initial=START), 0.4, x0=X0, **kwargs)  # type: ignore[arg-type]
    return metrics.step_metrics(
        r.time, r.clamp_force, START, target, motor_speed=r.motor_speed, torque=r.torque_reference, hold_from=0.3
    )


def test_switching_curve_fit_matches_the_thesis() -> None:
    fit = fit_switching_curve(P)
    assert fit.xi0 == pytest.approx(-0.0067, abs=3e-4)  # docs/modelling/readings.md#switching-curve-slope-at-the-origin
    assert fit.e2_delta == pytest.approx(29.5, abs=1.5)  # thesis: 29 rad/s
    assert fit.sc1 and fit.sc2 and fit.sc3 and fit.sc4


def test_lqr_mapping() -> None:
    kp, _ = lqr_gains(P, 4e-8, 0.03)
    assert kp == pytest.approx(1 / np.sqrt(4e-8), rel=1e-6)
    gains = ntoc_gains_from_lqr(P, 4e-8, 0.03)
    assert gains.s_sat == pytest.approx(4.12, abs=0.01)
    assert gains.omega_sat == pytest.approx(86.6, rel=0.03)  # the literal mapping (docs/modelling/readings.md#gain-mapping)
    with pytest.raises(ParameterError, match="omega_sat"):
        ntoc_gains_from_lqr(P, 4e-8, 0.001)
    with pytest.raises(ParameterError, match="gains.omega_sat"):
        NtocGains(omega_sat=-1.0)


def test_baseline_pi_rule_is_reproducible(pi_baseline: CascadedPi) -> None:
    assert 0.05 < pi_baseline.gains.force_gain < 0.09  # docs/modelling/readings.md#baseline-pi-tuning-rule: ≈ 0.07 rad/s per N
    for target in (2e3, 20e3, 30e3):
        r = simulate_closed_loop(P, pi_baseline, Step(target), 0.4)
        assert metrics.overshoot(r.clamp_force, 0.0, target) <= 0.01


def test_standalone_step_and_reset() -> None:
    c = Ntoc(P, boundary_layer=ScheduledLayer())
    assert c.step(START, 0.0, 0.0, 1000.0) == pytest.approx(3.0)
    assert c.active_layer()[0] == pytest.approx(0.3)
    c.reset()
    assert c.active_layer() == (4.0, pytest.approx(1 / 50))
    with pytest.raises(InputError, match="measurement"):
        c.step(float("nan"), 0.0, 0.0, 1000.0)


@pytest.mark.parametrize("target", [10e3, 20e3, 30e3])
def test_ntoc_large_steps_match_time_optimal_feedback(target: float) -> None:
    ntoc = step_run(Ntoc(P), target)
    toc = step_run(TimeOptimalFeedback(P), target)
    assert ntoc.rise_time <= 1.05 * toc.rise_time
    assert ntoc.hold_chatter_rate == 0.0
    assert toc.hold_chatter_rate > 100.0  # Fig. 5.5: TOC chatters at the target
    assert ntoc.peak_speed < 310.0


def test_pi_matches_ntoc_on_large_steps_and_loses_on_small(pi_baseline: CascadedPi) -> None:
    ntoc, pi = Ntoc(P), pi_baseline
    big = [metrics.rise_time(r.time, r.clamp_force, 0.0, 20e3) for r in
           (simulate_closed_loop(P, c, Step(20e3), 0.4) for c in (ntoc, pi))]
    assert big[1] == pytest.approx(big[0], rel=0.15)
    small = [metrics.rise_time(r.time, r.clamp_force, 0.0, 2e3) for r in
             (simulate_closed_loop(P, c, Step(2e3), 0.4) for c in (ntoc, pi))]
    assert small[0] <= 0.5 * small[1]


def test_table_5_2_ratios(pi_baseline: CascadedPi) -> None:
    def score(controller: embcore.control.ClampForceController, reference: Triangle | Sine) -> float:
        r = simulate_closed_loop(P, controller, reference, 2.0)
        keep = r.time >= 0.5
        return metrics.niae(r.time[keep], r.clamp_force_reference[keep], r.clamp_force[keep])

    triangle, sine = Triangle(0.0, 20e3, 1.0), Sine(1e3, 500.0, 1.0)
    general = Ntoc(P, law="general")
    for reference in (triangle, sine):
        assert score(general, reference) <= 0.25 * score(pi_baseline, reference)
    assert score(Ntoc(P), sine) <= 1.2 * score(pi_baseline, sine)


def test_noisy_speed_hold_is_quiet() -> None:
    # The controller's friction smoothing is set from the sensor noise (eps·σ = 0.1).
    eps = embcore.control.friction_eps_for(0.5)
    assert eps == pytest.approx(0.2)
    r = simulate_closed_loop(P, Ntoc(P, friction_eps=eps), Step(30e3), 1.0, sensors=Sensors(speed_noise_std=0.5, seed=3))
    assert np.std(r.torque_reference[r.time > 0.5]) < 0.3
    # With the plant's steep eps the feed-forward flips ±Ts on the noise (docs/modelling/readings.md#friction-feed-forward-with-noisy-speed: 1.6 N·m).
    r = simulate_closed_loop(P, Ntoc(P, friction_eps=P.eps), Step(30e3), 1.0, sensors=Sensors(speed_noise_std=0.5, seed=3))
    assert np.std(r.torque_reference[r.time > 0.5]) > 1.0


def test_same_seed_same_run() -> None:
    sensors = Sensors(force_noise_std=20.0, speed_noise_std=0.5, seed=11)
    a = simulate_closed_loop(P, Ntoc(P), Step(5e3), 0.1, sensors=sensors)
    b = simulate_closed_loop(P, Ntoc(P), Step(5e3), 0.1, sensors=sensors)
    assert np.array_equal(a.torque_reference, b.torque_reference)
    c = simulate_closed_loop(P, Ntoc(P), Step(5e3), 0.1, sensors=Sensors(force_noise_std=20.0, seed=12))
    assert not np.array_equal(a.measured_clamp_force, c.measured_clamp_force)


def test_encoder_speed_and_air_gap_release() -> None:
    sensors = Sensors(counts_per_revolution=4096, force_noise_std=10.0, seed=1)
    reference = embcore.control.Piecewise([0.0, 0.2, 0.2001, 0.5], [5e3, 5e3, 0.0, 0.0])
    r = simulate_closed_loop(P, Ntoc(P, clearance=2.0), reference, 0.5, sensors=sensors, x0=(-3.0, 0.0))
    assert abs(r.clamp_force[(r.time > 0.1) & (r.time < 0.2)] - 5e3).max() < 0.05 * 5e3
    assert r.motor_angle[-1] == pytest.approx(-2.0, abs=0.3)  # back at the clearance
    assert r.clamp_force[-1] == 0.0


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    target=st.floats(500.0, 30e3),
    law=st.sampled_from(["simplified", "general"]),
    rate=st.sampled_from([250.0, 1000.0, 5000.0]),
    record_rate=st.sampled_from([1000.0, 5000.0]),
    noisy=st.booleans(),
    seed=st.integers(0, 2**32 - 1),
)
def test_limits_are_never_exceeded(target: float, law: str, rate: float, record_rate: float, noisy: bool, seed: int) -> None:
    # Torque, current and voltage limits at every recorded sample, also with sensor noise: before
    # the amplifier's current limit the current loop's overshoot took Kt·iq to 3.30 N·m here.
    sensors = Sensors(force_noise_std=20.0, counts_per_revolution=4096, speed_noise_std=1.0, seed=seed) if noisy else None
    r = simulate_closed_loop(P, Ntoc(P, law=law), Step(target), 0.2, control_rate=rate, record_rate=max(rate, record_rate),  # type: ignore[arg-type]
                             sensors=sensors)  # fmt: skip
    assert np.max(np.abs(r.torque_reference)) <= P.Tm_max
    assert np.max(np.abs(r.current)) <= P.current_limit
    assert np.max(np.abs(r.motor_torque)) <= P.Tm_max * (1 + 1e-12)
    assert np.max(np.abs(r.voltage)) <= P.vq_max
    assert np.all(r.clamp_force >= 0.0)
    assert np.max(np.abs(r.motor_speed)) < 1.1 * P.omega_max


def test_the_amplifier_limits_the_current() -> None:
    # Noise-free 30 kN step recorded at 5 kHz: the current loop's overshoot reached Kt·iq = 3.30 N·m
    # without the limit; with it the torque stays at Tm_max, and a lower limit is obeyed too.
    unlimited = simulate_closed_loop(P.replace(i_max=1e3), Ntoc(P), Step(30e3), 0.2, record_rate=5000)
    assert np.max(np.abs(unlimited.motor_torque)) > 1.05 * P.Tm_max
    limited = simulate_closed_loop(P, Ntoc(P), Step(30e3), 0.2, record_rate=5000)
    assert np.max(np.abs(limited.motor_torque)) == pytest.approx(P.Tm_max, rel=1e-12)
    low = P.replace(i_max=0.8 * P.Tm_max / P.Kt)
    slow = simulate_closed_loop(low, Ntoc(low), Step(30e3), 0.2, record_rate=5000)
    assert np.max(np.abs(slow.current)) <= low.current_limit
    rise = [metrics.rise_time(r.time, r.clamp_force, r.clamp_force[0], 30e3) for r in (limited, slow)]
    assert rise[1] > rise[0]
    assert P.current_limit == P.Tm_max / P.Kt and P.replace(Tm_max=2.0).current_limit == 2.0 / P.Kt
    with pytest.raises(ParameterError, match="i_max"):
        P.replace(i_max=-1.0)


def test_bad_inputs_are_named() -> None:
    with pytest.raises(OutOfRangeError, match="reference.target"):
        simulate_closed_loop(P, Ntoc(P), Step(31e3), 0.1)
    with pytest.raises(InputError, match="control_period"):
        simulate_closed_loop(P, Ntoc(P), Step(1e3), 0.1, control_rate=3000.0)
    with pytest.raises(InputError, match="control_rate"):
        simulate_closed_loop(P, Ntoc(P), Step(1e3), 0.1, control_rate=-1.0)
    with pytest.raises(ParameterError, match="sensors.force_noise_std"):
        simulate_closed_loop(P, Ntoc(P), Step(1e3), 0.1, sensors=Sensors(force_noise_std=-1.0))
