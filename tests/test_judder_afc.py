"""The adaptive feed-forward BTV compensator (issue 7, Ch. 7): decay-rate LMI, analytic steady
state, sampled-loop prediction, and the acceptance scenarios on the full-order plant.

Scenario unless stated: Table 4.3 truth, Tb_r = 150 N·m, μ = 0.607, μ̂ = 0.9·μ (initial offset
150/0.9 − 150 = 16.7 N·m), profile ``reference`` (15 / 5 / 2 N·m, fixed amplitude), NTOC gains
(2, 4 rad, 50 rad/s), g = 3, forward Euler at 250 Hz; metrics over 8–12 s of a 12 s run.
"""

from __future__ import annotations

import math

import embcore
import numpy as np
import pytest
import scipy.linalg  # type: ignore[import-untyped]
from embcore import judder
from embcore.errors import EmbcoreError, InputError, ParameterError
from hypothesis import given, settings
from hypothesis import strategies as st

PARAMS = embcore.Params.optimised()
TWO_PI = 2.0 * math.pi
TB_R = 150.0
WINDOW = (8.0, 12.0 + 1e-9)
PLANT_GAIN = 1.0 / 0.9  # μ/μ̂
GATES = {1: 0.45, 2: 0.18, 3: 0.05}
WHEELS = {
    "1 Hz": judder.WheelSpeed.constant(hz=1.0),
    "7 Hz": judder.WheelSpeed.constant(hz=7.0),
    "6 Hz at -2 rad/s²": judder.WheelSpeed.ramp(initial_hz=6.0, acceleration=-2.0),
}


@pytest.fixture(scope="module")
def corner() -> judder.BrakeCorner:
    return judder.BrakeCorner.from_ntoc(PARAMS, TB_R)


@pytest.fixture(scope="module")
def thesis_lmi(corner: judder.BrakeCorner) -> judder.DecayRateLmi:
    """Order 1 over 0.5–10 Hz and −5…0 rad/s² (Fig. 7.2)."""
    return judder.DecayRateLmi(corner, 1)


def _run(corner: judder.BrakeCorner, wheel: judder.WheelSpeed, order: int | None, **kw: object) -> judder.JudderResult:
    dyno = judder.Dynamometer(judder.BtvProfile.reference(), wheel)
    comp = None if order is None else judder.AfcDesign.with_gain(corner, order, 3.0).compensator(float(kw.pop("sample_time", 4e-3)))  # type: ignore[arg-type]
    rate = None if comp is not None else 250.0
    return judder.simulate_judder(PARAMS, dyno, comp, 12.0, torque_reference=TB_R, compensator_rate=rate, **kw)  # type: ignore[arg-type]


# --- the decay-rate LMI (7.14) -------------------------------------------------------------------


def test_single_point_bound_equals_the_frozen_eigenvalue_decay(corner: judder.BrakeCorner) -> None:
    # With one (ω_d, α_d) the largest α of (7.14) is the spectral abscissa of A_e (Lyapunov).
    w = TWO_PI * 5.0
    lmi = judder.DecayRateLmi(corner, 1, (w, w), (-2.0, -2.0))
    for g in (1.0, 3.0):
        bound = lmi.bound(g, tolerance=1e-4)
        assert bound.alpha == pytest.approx(judder.frozen_decay_rate(corner, 1, g, w, -2.0), abs=2e-3)


def test_fig7_2_shape(thesis_lmi: judder.DecayRateLmi, corner: judder.BrakeCorner) -> None:
    bounds = {g: thesis_lmi.bound(g, tolerance=1e-3) for g in (0.0, 3.0, 4.75, 6.0, 10.0)}
    assert bounds[0.0].alpha == 0.0 and bounds[10.0].alpha == 0.0
    assert 0.07 <= bounds[4.75].alpha <= 0.11
    assert bounds[4.75].alpha > bounds[3.0].alpha and bounds[4.75].alpha > bounds[6.0].alpha
    # The common bound never exceeds the decay of any single vertex.
    for g, b in bounds.items():
        worst = min(judder.frozen_decay_rate(corner, 1, g, w, a) for w, a in thesis_lmi.points)
        assert b.alpha <= max(worst, 0.0) + 1e-9


def test_orders_two_and_three_are_infeasible_over_the_full_speed_range(corner: judder.BrakeCorner) -> None:
    lmi = judder.DecayRateLmi(corner, 2)
    assert lmi.bound(3.0, tolerance=1e-2).alpha == 0.0
    with pytest.raises(EmbcoreError, match="infeasible"):
        judder.tune_gain(lmi, (2.0, 3.0, 4.0), tolerance=1e-2)
    # Over the experiments' 1–7 Hz it is feasible (docs/modelling/readings.md#orders-2-and-3: α = 0.19 at g = 3).
    narrow = judder.DecayRateLmi(corner, 2, (TWO_PI * 1.0, TWO_PI * 7.0))
    assert narrow.bound(3.0, tolerance=1e-3).alpha == pytest.approx(0.19, abs=0.01)


@settings(max_examples=25, deadline=None)
@given(
    state=st.lists(st.floats(-1.0, 1.0), min_size=5, max_size=5),
    schedule=st.lists(st.tuples(st.integers(0, 3), st.floats(0.05, 2.0)), min_size=1, max_size=6),
)
def test_lyapunov_decay_under_arbitrary_switching(thesis_lmi: judder.DecayRateLmi, state: list[float], schedule: list[tuple[int, float]]) -> None:
    # The LMI's P is a common Lyapunov function: V = ξᵀPξ decays at least as e^{−2αt} along any
    # switching among the four vertices (here integrated exactly with expm, independent of the SDP).
    bound = thesis_lmi.bound(4.75, tolerance=1e-3)
    assert bound.lyapunov is not None
    p = bound.lyapunov
    vertices = thesis_lmi.vertex_matrices(4.75)
    xi = np.array(state) * np.array([10.0, 300.0, 10.0, 10.0, 10.0])
    v0 = float(xi @ p @ xi)
    elapsed = 0.0
    for index, dwell in schedule:
        xi = scipy.linalg.expm(vertices[index] * dwell) @ xi
        elapsed += dwell
        assert float(xi @ p @ xi) <= v0 * math.exp(-2.0 * bound.alpha * elapsed) * (1 + 1e-6) + 1e-9


def test_diagonal_gains_do_not_lower_the_bound(thesis_lmi: judder.DecayRateLmi) -> None:
    scalar = thesis_lmi.bound(4.75, tolerance=1e-3)
    diagonal = judder.tune_gain(thesis_lmi, (4.75,), diagonal=True, tolerance=1e-3)
    assert diagonal.alpha >= scalar.alpha
    assert diagonal.gain.shape == (2,)


# --- steady state: analytic cancellation and the sampled-loop prediction --------------------------


def test_steady_state_is_the_analytic_cancellation(corner: judder.BrakeCorner) -> None:
    # e_b → 0 at the samples needs the true plant to cancel the BTV: Fcl = Tb_r/(2μ·rd) −
    # Σ a_k/(2μ·rd)·cos(kθd + φ_k); the offset estimate settles at ŵ_0 = Tb_r·(1 − μ̂/μ) = 15 N·m.
    profile = judder.BtvProfile.reference()
    dyno = judder.Dynamometer(profile, WHEELS["7 Hz"])
    afc = judder.AfcDesign.with_gain(corner, 3, 3.0).compensator()
    run = judder.simulate_judder(PARAMS, dyno, afc, 12.0, torque_reference=TB_R).window(*WINDOW)
    k2 = 2.0 * judder.MU * judder.DISC_RADIUS
    expected = TB_R / k2 - profile.torque_variation(run.disc_angle) / k2
    assert np.max(np.abs(run.clamp_force - expected)) < 0.01 * max(profile.amplitudes) / k2
    # The rig ran a copy; replaying its measurements through the standalone compensator gives
    # the same commands, and the offset estimate.
    assert np.all(afc.parameters() == 0.0)
    full = judder.simulate_judder(PARAMS, dyno, afc, 12.0, torque_reference=TB_R)
    replay = [afc.step(tb, TB_R, theta, w) for tb, theta, w in zip(full.measured_brake_torque[:-1], full.disc_angle[:-1], full.wheel_speed[:-1])]
    assert replay == pytest.approx(list(full.clamp_force_reference[:-1]), rel=1e-12, abs=1e-9)
    assert afc.parameters()[0] == pytest.approx(TB_R * (1 - 0.9), abs=1e-3)


@pytest.mark.parametrize("hz", [1.0, 7.0])
@pytest.mark.parametrize("order", [1, 2])
def test_linear_rig_matches_the_sampled_loop_prediction(corner: judder.BrakeCorner, hz: float, order: int) -> None:
    profile = judder.BtvProfile.reference()
    dyno = judder.Dynamometer(profile, judder.WheelSpeed.constant(hz=hz))
    design = judder.AfcDesign.with_gain(corner, order, 3.0)
    base = judder.simulate_judder(PARAMS, dyno, None, 16.0, torque_reference=TB_R, compensator_rate=250.0)
    run = judder.simulate_judder(PARAMS, dyno, design.compensator(), 16.0, torque_reference=TB_R)
    measured = judder.judder_metrics(run, base, window=(12.0, 16.0 + 1e-9)).normalised_rmse
    predicted = design.predicted_normalised_rmse(profile.amplitudes, TWO_PI * hz, 4e-3, plant_gain=PLANT_GAIN)
    assert measured == pytest.approx(predicted, abs=1e-3)
    s = design.sensitivity(TWO_PI * hz * np.arange(1, order + 1), TWO_PI * hz, 4e-3, plant_gain=PLANT_GAIN)
    assert np.all(np.abs(s) < 1e-6)  # exact internal model
    assert design.spectral_radius(TWO_PI * hz, 4e-3, plant_gain=PLANT_GAIN) < 1.0


# --- acceptance on the full-order plant under NTOC ------------------------------------------------


@pytest.mark.parametrize("wheel_name", list(WHEELS))
def test_acceptance_full_order_plant(corner: judder.BrakeCorner, wheel_name: str) -> None:
    wheel = WHEELS[wheel_name]
    base = _run(corner, wheel, None, model="full")
    assert float(np.mean(base.window(0.0, 1.0).brake_torque_error)) == pytest.approx(16.67, abs=0.5)
    amplitudes = judder.BtvProfile.reference().amplitudes
    for order in (1, 2, 3):
        ratios = {}
        for ts in (4e-3, 1e-3):
            run = _run(corner, wheel, order, model="full", sample_time=ts)
            m = judder.judder_metrics(run, base, window=WINDOW)
            ratios[ts] = m.normalised_rmse
            assert abs(m.mean_error) <= 0.5, (order, ts, m.mean_error)
            f = run.clamp_force_reference
            assert np.all((f > 0.0) & (f < PARAMS.Fcl_max))
        assert ratios[4e-3] <= GATES[order], (order, ratios)
        assert abs(ratios[4e-3] - ratios[1e-3]) <= 0.01, (order, ratios)
        tail = run.window(*WINDOW)
        left = judder.harmonic_amplitudes(tail.disc_angle, tail.brake_torque_error, 3)
        assert np.all(left[:order] <= 0.05 * np.array(amplitudes[:order])), (order, left)


def test_input_power_rises_with_order_at_7_hz(corner: judder.BrakeCorner) -> None:
    # Electrical input power max(vq·iq, 0), averaged over 8–12 s from 5 kHz records.
    power = []
    for order in (None, 1, 2, 3):
        tail = _run(corner, WHEELS["7 Hz"], order, model="full", record_rate=5000.0).window(*WINDOW)
        power.append(float(np.mean(np.maximum(tail.electrical_power, 0.0))))
    assert power[0] < power[1] < power[2] < power[3]


# --- switching ------------------------------------------------------------------------------------


def test_switching_orders_on_adds_no_step_and_off_removes_the_command(corner: judder.BrakeCorner) -> None:
    dyno = judder.Dynamometer(judder.BtvProfile.reference(), WHEELS["7 Hz"])
    afc = judder.AfcDesign.with_gain(corner, 3, 3.0).compensator()
    rig = judder.start_judder(PARAMS, dyno, afc, torque_reference=TB_R, compensating=False)
    parts = [rig.advance(4.0)]
    rig.set_compensator_order(1)
    rig.set_compensating(True)
    parts.append(rig.advance(4.0))
    for order in (2, 3):
        rig.set_compensator_order(order)
        parts.append(rig.advance(4.0))
    rig.set_compensating(False)
    parts.append(rig.advance(1.0, final_row=True))
    run = judder.JudderResult.concatenate(parts)
    f, t = run.clamp_force_reference, run.time
    for switch in (4.0, 8.0, 12.0):
        i = int(np.searchsorted(t, switch - 1e-9))
        typical = np.max(np.abs(np.diff(f[(t >= switch - 1.0) & (t < switch)])))
        # A harmonic switched on starts from zero: the command moves no more than in normal running.
        assert abs(f[i] - f[i - 1]) <= max(typical, 1e-9) * (1 + 1e-9), switch
    i = int(np.searchsorted(t, 16.0 - 1e-9))
    assert f[i] == pytest.approx(corner.feed_forward(TB_R))  # off: Fcl_r = Fcl_ff in one step
    assert abs(f[i] - f[i - 1]) > 50.0  # the removed ū (≈ 160 N here), reported by table7.1
    assert np.array_equal(run.compensating[t < 4.0], np.zeros(int(np.sum(t < 4.0))))


# --- bad inputs -------------------------------------------------------------------------------------


def test_bad_inputs_name_the_parameter(corner: judder.BrakeCorner) -> None:
    with pytest.raises(ParameterError, match="order"):
        judder.AfcDesign.with_gain(corner, 4, 3.0)
    with pytest.raises(InputError, match="gain"):
        judder.AfcDesign.with_gain(corner, 2, [1.0, 2.0])
    with pytest.raises(ParameterError, match="gain"):
        judder.AfcDesign.with_gain(corner, 1, -1.0)
    with pytest.raises(ParameterError, match="gain"):
        judder.AfcDesign.with_gain(corner, 1, [3.0, 0.0])
    design = judder.AfcDesign.with_gain(corner, 2, [3.0, 2.0, 1.0])
    with pytest.raises(ParameterError, match="sample_time"):
        design.compensator(0.0)
    with pytest.raises(ParameterError, match="acceleration_bandwidth"):
        design.compensator(4e-3, acceleration_bandwidth=300.0)
    afc = design.compensator()
    with pytest.raises(ParameterError, match="active_order"):
        afc.set_active_order(3)
    with pytest.raises(InputError, match="step inputs"):
        afc.step(float("nan"), TB_R, 0.0, 10.0)
    with pytest.raises(ParameterError, match="wheel_speed_range"):
        judder.DecayRateLmi(corner, 1, (-1.0, 10.0))
    with pytest.raises(ParameterError, match="wheel_acceleration_range"):
        judder.DecayRateLmi(corner, 1, wheel_acceleration_range=(0.0, -5.0))
    with pytest.raises(ParameterError, match="speed_points"):
        judder.DecayRateLmi(corner, 1, speed_points=1)
    lpv_rig = judder.start_judder(PARAMS, judder.Dynamometer(), judder.design_lpv(judder.BrakeCorner.from_ntoc(PARAMS), 1).compensator())
    with pytest.raises(InputError, match="AfcCompensator"):
        lpv_rig.set_compensator_order(1)
