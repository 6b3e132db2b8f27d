"""Acceptance checks of the LPV BTV compensator (issue 7, Ch. 6) on the `reference` profile.

Scenario unless stated: Table 4.3 truth, Tb_r = 100 N·m, μ = 0.607, μ̂ = 0.9·μ, NTOC gains
(2, 4 rad, 50 rad/s), design Q = I, R = 1, Bw = Dw = 1 over 0.5–10 Hz, fixed-amplitude BTV
(the gates are defined on a fixed profile). Steady state: 16–20 s of a 20 s run (the harmonic
observer modes decay at σ ≈ 0.5 s⁻¹, so e^{−8} of the start transient is left).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import embcore
from embcore import judder
from embcore.errors import InputError, ParameterError

PARAMS = embcore.Params.optimised()
TWO_PI = 2.0 * math.pi
WINDOW = (16.0, 20.0)
DURATION = 20.0
FLOORS = {1: 0.338, 2: 0.1255, 3: 0.0}  # sqrt(Σ_{k>n} a_k²/Σ a_k²)
PLANT_GAIN = 1.0 / 0.9  # μ/μ̂


@pytest.fixture(scope="module")
def corner() -> judder.BrakeCorner:
    return judder.BrakeCorner.from_ntoc(PARAMS, 100.0)


@pytest.fixture(scope="module")
def designs(corner: judder.BrakeCorner) -> dict[int, judder.LpvDesign]:
    return {n: judder.design_lpv(corner, n) for n in (1, 2, 3)}


@pytest.fixture(scope="module")
def baseline_5hz() -> judder.JudderResult:
    return judder.simulate_judder(PARAMS, judder.Dynamometer(), None, DURATION)


def _normalised(run: judder.JudderResult, base: judder.JudderResult) -> float:
    return judder.judder_metrics(run, base, window=WINDOW).normalised_rmse


# --- profiles and the brake corner -------------------------------------------------------


def test_floors_of_the_reference_profile() -> None:
    profile = judder.BtvProfile.reference()
    shares = [profile.unmodelled_share(n) for n in (1, 2, 3)]
    assert shares == pytest.approx([0.33790, 0.12549, 0.0], abs=5e-5)


def test_fig6_2_fit_spans_the_plotted_range() -> None:
    profile = judder.BtvProfile.fig6_2()
    theta = np.linspace(0.0, TWO_PI, 100_001)
    values = profile.torque_variation(theta)
    assert values.max() == pytest.approx(45.0, abs=0.01)
    assert values.min() == pytest.approx(-5.0, abs=0.01)
    assert profile.amplitudes == pytest.approx((20.97, 6.99, 2.80), abs=0.01)
    assert profile.amplitudes[0] == pytest.approx(20.0, abs=1.5)


def test_closed_loop_gains_use_the_derived_kd_sign(corner: judder.BrakeCorner) -> None:
    b = PARAMS.Tm_max / PARAMS.J
    xi0 = embcore.control.fit_switching_curve(PARAMS, acceleration_discount=0.97).xi0
    assert corner.kp == pytest.approx(b * 2.0 / 4.0)
    assert corner.kd == pytest.approx(b / 50.0 - b * 2.0 * xi0 / 4.0)
    assert corner.kd > b / 50.0  # ξ(0) < 0 adds damping
    assert corner.k_bar * corner.operating_angle == pytest.approx(corner.feed_forward())
    assert corner.feed_forward() == pytest.approx(100.0 / (2 * 0.9 * 0.607 * 0.127))


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize(("speed", "acceleration"), [(TWO_PI * 0.5, 0.0), (TWO_PI * 5.0, -2.0), (TWO_PI * 10.0, 5.0), (TWO_PI * 3.0, -5.0)])
def test_pi_gamma_solve_the_regulator_equations(corner: judder.BrakeCorner, order: int, speed: float, acceleration: float) -> None:
    state, output = corner.regulator_residual(order, speed, acceleration)
    assert state <= 1e-9
    assert output <= 1e-9


def test_the_pi_rate_term_matters_for_a_changing_speed(corner: judder.BrakeCorner) -> None:
    w, a = TWO_PI * 5.0, -2.0
    pi = corner.pi(2, w)
    frozen = pi @ corner.exosystem(2, w) - corner.a @ pi - corner.bu @ corner.gamma(2, w, a)
    assert np.max(np.abs(frozen)) > 1e-3
    assert np.max(np.abs(frozen + corner.pi_rate(2, a))) <= 1e-9


# --- LPV at 5 Hz, Tustin 1 ms ------------------------------------------------------------------


@pytest.mark.parametrize("method", ["tustin-prewarped", "tustin"])
def test_tustin_1ms_5hz_normalised_rmse_and_offset(
    designs: dict[int, judder.LpvDesign], baseline_5hz: judder.JudderResult, method: str
) -> None:
    dyno = judder.Dynamometer()
    ratios = {}
    for order, design in designs.items():
        run = judder.simulate_judder(PARAMS, dyno, design.compensator(method, 1e-3), DURATION)  # type: ignore[arg-type]
        m = judder.judder_metrics(run, baseline_5hz, window=WINDOW)
        ratios[order] = m.normalised_rmse
        assert abs(m.mean_error) <= 0.5, (order, m.mean_error)
        # The simulation agrees with the sampled loop's sensitivity at the harmonics.
        predicted = design.predicted_normalised_rmse(judder.BtvProfile.reference().amplitudes, TWO_PI * 5, 1e-3, method, plant_gain=PLANT_GAIN)  # type: ignore[arg-type]
        assert m.normalised_rmse == pytest.approx(predicted, abs=2e-4), order
        if method == "tustin" and order == 3:
            # Literal (6.41): frequency warping puts the internal model of harmonic 3 at
            # 2·atan(Ω·ts/2)/ts = Ω − 0.07 rad/s, leaving 2.04 % (just outside the ±2-point gate).
            assert 0.019 < m.normalised_rmse < 0.022
        else:
            assert m.normalised_rmse == pytest.approx(FLOORS[order], abs=0.02), order
    assert ratios[1] > ratios[2] > ratios[3]


def test_uncompensated_run_has_the_mismatch_offset(baseline_5hz: judder.JudderResult) -> None:
    e = baseline_5hz.window(*WINDOW).brake_torque_error
    assert float(np.mean(e)) == pytest.approx(100.0 / 0.9 - 100.0, abs=1e-6)
    assert judder.rmse_without_mean(e) == pytest.approx(math.sqrt((15**2 + 5**2 + 2**2) / 2), rel=1e-4)


def test_full_order_plant_under_ntoc(designs: dict[int, judder.LpvDesign]) -> None:
    dyno = judder.Dynamometer()
    base = judder.simulate_judder(PARAMS, dyno, None, DURATION, model="full")
    for order, design in designs.items():
        run = judder.simulate_judder(PARAMS, dyno, design.compensator("tustin-prewarped", 1e-3), DURATION, model="full")
        m = judder.judder_metrics(run, base, window=WINDOW)
        assert m.normalised_rmse == pytest.approx(FLOORS[order], abs=0.02), order
        assert abs(m.mean_error) <= 0.5
        assert np.all(np.isfinite(run.electrical_power))


# --- observer decay and tuning trends -----------------------------------------------------------


@pytest.mark.parametrize("order", [1, 2, 3])
def test_harmonic_observer_modes_decay_at_half_per_second(designs: dict[int, judder.LpvDesign], order: int) -> None:
    for hz in (1.0, 5.0, 10.0):
        decay = designs[order].decay_rates(TWO_PI * hz)
        assert decay.harmonics == pytest.approx([0.5] * order, abs=0.05), (order, hz)
        assert decay.offset == pytest.approx(1.0, abs=0.05)
        # The regulator modes are the plant's (LQR barely moves them).
    eig = np.linalg.eigvals(designs[order].closed_loop_matrix(TWO_PI * 5))
    assert np.all(eig.real < 0)


def test_tuning_trends(corner: judder.BrakeCorner) -> None:
    w = TWO_PI * 5

    def sigma(noise: judder.ObserverNoise) -> float:
        return min(judder.design_lpv(corner, 2, noise=noise).decay_rates(w).harmonics)

    by_dw = [sigma(judder.ObserverNoise(measurement=dw)) for dw in (1.0, 2.0, 10.0)]
    by_nu = [sigma(judder.ObserverNoise(harmonic=nu)) for nu in (0.1, 1.0, 5.0)]
    assert by_dw[0] > by_dw[1] > by_dw[2]  # Fig. 6.5: larger Dw, slower
    assert by_nu[0] < by_nu[1] < by_nu[2]  # Fig. 6.6: larger ν, faster
    # σ ≈ ν/(2·Dw) (lpv module docs).
    assert by_dw == pytest.approx([0.5, 0.25, 0.05], rel=0.05)
    assert by_nu == pytest.approx([0.05, 0.5, 2.5], rel=0.05)
    # Fig. 6.4: a larger Q/R gives a larger controller gain.
    norms = [float(np.linalg.norm(judder.lqr_gain(corner, q, 1.0))) for q in (1.0, 1e3, 1e6)]
    assert norms[0] < norms[1] < norms[2]


# --- discretisation (Figs. 6.7, 6.8) ------------------------------------------------------------

DISCRETISATION = [
    # order, Hz, ts, method, stable
    (2, 3.0, 1e-3, "euler", False),
    (2, 5.0, 1e-3, "euler", False),
    (2, 10.0, 1e-3, "euler", False),
    (2, 3.0, 1e-4, "euler", True),
    (2, 5.0, 1e-4, "euler", True),
    (2, 3.0, 1e-3, "tustin", True),
    (2, 5.0, 1e-3, "tustin", True),
    (2, 10.0, 1e-3, "tustin", True),
    (1, 3.0, 1e-3, "euler", True),
    (1, 10.0, 1e-3, "euler", False),
]


@pytest.mark.parametrize(("order", "hz", "ts", "method", "stable"), DISCRETISATION)
def test_discretisation_stability(
    designs: dict[int, judder.LpvDesign], order: int, hz: float, ts: float, method: str, stable: bool
) -> None:
    design = designs[order]
    rho = design.spectral_radius(TWO_PI * hz, ts, method, plant_gain=PLANT_GAIN)  # type: ignore[arg-type]
    assert (rho < 1.0) == stable, rho
    # Confirmed in simulation (30 s, recorded at 1 kHz): stable runs stay below the uncompensated
    # variation and never touch the force limits; unstable ones grow until Fcl_r saturates.
    dyno = judder.Dynamometer(wheel=judder.WheelSpeed.constant(hz=hz))
    run = judder.simulate_judder(PARAMS, dyno, design.compensator(method, ts), 30.0, record_rate=1000.0)  # type: ignore[arg-type]
    late = judder.rmse_without_mean(run.window(28.0, 30.0).brake_torque_error)
    saturated = bool(np.any((run.clamp_force_reference <= 0.0) | (run.clamp_force_reference >= PARAMS.Fcl_max)))
    uncompensated = math.sqrt((15**2 + 5**2 + 2**2) / 2)
    if stable:
        assert late < uncompensated and not saturated, late
    else:
        assert late > 10 * uncompensated and saturated, late


def test_euler_growth_rate_matches_the_spectral_radius(designs: dict[int, judder.LpvDesign]) -> None:
    # Order 2, Euler, 1 ms, 5 Hz: ln ρ/ts ≈ 1.48 s⁻¹; before saturation the simulated envelope grows so.
    design = designs[2]
    rate = math.log(design.spectral_radius(TWO_PI * 5, 1e-3, "euler", plant_gain=PLANT_GAIN)) / 1e-3
    dyno = judder.Dynamometer()
    run = judder.simulate_judder(PARAMS, dyno, design.compensator("euler", 1e-3), 3.0, record_rate=1000.0)
    rms = [judder.rmse_without_mean(run.window(t, t + 0.4).brake_torque_error) for t in (1.0, 1.8)]
    assert math.log(rms[1] / rms[0]) / 0.8 == pytest.approx(rate, rel=0.15)


# --- varying speed, standalone use, scaling -----------------------------------------------------


def test_decelerating_wheel_with_the_acceleration_estimator(designs: dict[int, judder.LpvDesign]) -> None:
    # 6 Hz decelerating at 2 rad/s² (Fig. 6.11); the estimator (6.35) supplies α_d.
    dyno = judder.Dynamometer(wheel=judder.WheelSpeed.ramp(initial_hz=6.0, acceleration=-2.0))
    base = judder.simulate_judder(PARAMS, dyno, None, 12.0)
    run = judder.simulate_judder(PARAMS, dyno, designs[2].compensator("tustin", 1e-3), 12.0)
    m = judder.judder_metrics(run, base, window=(8.0, 12.0))
    assert abs(m.mean_error) <= 0.5
    assert m.normalised_rmse < FLOORS[2] + 0.03
    tail = run.window(8.0, 12.0)
    assert np.allclose(tail.estimated_wheel_acceleration, -2.0, atol=1e-6)
    amplitudes = judder.harmonic_amplitudes(tail.disc_angle, tail.brake_torque_error, 3)
    assert amplitudes[0] < 0.05 * 15 and amplitudes[1] < 0.05 * 5
    assert amplitudes[2] == pytest.approx(2.0, rel=0.05)  # not modelled by order 2


def test_standalone_compensator_matches_the_rig(designs: dict[int, judder.LpvDesign]) -> None:
    lpv = designs[1].compensator("tustin", 1e-3)
    dyno = judder.Dynamometer(torque_noise_std=0.5, seed=3)
    run = judder.simulate_judder(PARAMS, dyno, lpv, 0.2)
    out = [lpv.step(tb, 100.0, w) for tb, w in zip(run.measured_brake_torque[:-1], run.wheel_speed[:-1])]
    assert out == pytest.approx(list(run.clamp_force_reference[:-1]), rel=1e-12, abs=1e-9)
    # The run used a copy: the same seed gives the same noise.
    again = judder.simulate_judder(PARAMS, dyno, lpv, 0.2)
    assert np.array_equal(again.measured_brake_torque, run.measured_brake_torque)
    assert np.std(run.measured_brake_torque - run.brake_torque) == pytest.approx(0.5, rel=0.2)


def test_switching_on_later_and_chunked_runs(designs: dict[int, judder.LpvDesign]) -> None:
    dyno = judder.Dynamometer()
    lpv = designs[2].compensator("tustin", 1e-3)
    run = judder.simulate_judder(PARAMS, dyno, lpv, 6.0, compensate_from=2.0)
    assert run.compensating[run.time < 2.0].max() == 0.0 and run.compensating[run.time >= 2.0].min() == 1.0
    # Switching on from zero state does not step the command.
    i = int(np.searchsorted(run.time, 2.0))
    assert abs(run.clamp_force_reference[i] - run.clamp_force_reference[i - 1]) < 1.0
    rig = judder.start_judder(PARAMS, dyno, lpv, compensating=False)
    first = rig.advance(2.0)
    rig.set_compensating(True)
    second = rig.advance(4.0, final_row=True)
    joined = judder.JudderResult.concatenate([first, second])
    assert np.allclose(joined.brake_torque, run.brake_torque)


def test_force_scalings(designs: dict[int, judder.LpvDesign]) -> None:
    # Mean-force reduction (−) and harmonic mixing by the compensator's own modulation (+)
    # compete; measured: stiffness 34.3 / 14.0 / 0.9 %, proportional 34.7 / 15.4 / 2.2 %.
    expected = {"stiffness": (0.343, 0.140, 0.009), "proportional": (0.347, 0.154, 0.022)}
    for scaling, values in expected.items():
        dyno = judder.Dynamometer(scaling=scaling)  # type: ignore[arg-type]
        base = judder.simulate_judder(PARAMS, dyno, None, DURATION)
        for order, value in zip((1, 2, 3), values):
            run = judder.simulate_judder(PARAMS, dyno, designs[order].compensator("tustin-prewarped", 1e-3), DURATION)
            m = judder.judder_metrics(run, base, window=WINDOW)
            assert m.normalised_rmse == pytest.approx(value, abs=0.003), (scaling, order)
            assert abs(m.mean_error) <= 0.5
        tail = run.window(*WINDOW)
        assert judder.harmonic_amplitudes(tail.disc_angle, tail.brake_torque_error, 6)[3] > 0.1  # 1 + 3, 2 + 2
    dyno = judder.Dynamometer(scaling="stiffness")
    at_reference = dyno.torque_variation([0.0], [judder.MEASURED_FORCE])[0]
    assert at_reference == pytest.approx(float(judder.BtvProfile.reference().torque_variation(0.0)), rel=1e-9)
    # ≈ √(F/F_ref) for the quadratic calliper (the cubic term lowers it): ×1.89 at 4·F_ref.
    assert dyno.torque_variation([0.0], [4 * judder.MEASURED_FORCE])[0] == pytest.approx(1.894 * at_reference, rel=0.005)
    assert dyno.torque_variation([0.0], [0.0])[0] == 0.0


def test_wheel_profiles() -> None:
    ramp = judder.Dynamometer(wheel=judder.WheelSpeed.ramp(initial_hz=6.0, acceleration=-2.0))
    s = ramp.disc_state([0.0, 1.0, 100.0])
    assert s.speed == pytest.approx([TWO_PI * 6, TWO_PI * 6 - 2.0, 0.0])
    assert s.acceleration == pytest.approx([-2.0, -2.0, 0.0])
    sampled = judder.Dynamometer(wheel=judder.WheelSpeed.samples(0.5, [10.0, 20.0, 20.0]))
    s = sampled.disc_state([0.25, 2.0])
    assert s.angle == pytest.approx([0.25 * 10 + 0.5 * 20 * 0.25**2, 0.5 * 15 + 0.5 * 20 + 1.0 * 20])
    assert s.speed == pytest.approx([15.0, 20.0])


# --- bad inputs -----------------------------------------------------------------------------------


def test_bad_inputs_name_the_parameter(corner: judder.BrakeCorner, designs: dict[int, judder.LpvDesign]) -> None:
    with pytest.raises(ParameterError, match="order"):
        judder.design_lpv(corner, 4)
    with pytest.raises(ParameterError, match="order"):
        corner.pi(0, 10.0)
    with pytest.raises(ParameterError, match="wheel_speed"):
        corner.gamma(1, float("nan"))
    with pytest.raises(ParameterError, match="wheel_speed_range"):
        judder.design_lpv(corner, 1, wheel_speed_range=(-1.0, 10.0))
    with pytest.raises(ParameterError, match="speed"):
        judder.WheelSpeed.constant(-3.0)
    with pytest.raises(InputError, match="speeds"):
        judder.WheelSpeed.samples(1e-3, [1.0, -1.0])
    with pytest.raises(InputError, match="speeds"):
        judder.WheelSpeed.samples(1e-3, [[1.0, 2.0]])
    with pytest.raises(InputError, match="phases"):
        judder.BtvProfile((1.0, 2.0), (0.0,))
    with pytest.raises(ParameterError, match="torque_reference"):
        judder.BrakeCorner.from_ntoc(PARAMS, -5.0)
    with pytest.raises(ParameterError, match="mu_hat"):
        judder.BrakeCorner.from_ntoc(PARAMS, 100.0, mu_hat=float("nan"))
    with pytest.raises(InputError, match="scaling"):
        judder.Dynamometer(scaling="cubic")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="sample_time"):
        designs[1].compensator("tustin", -1e-3)
    with pytest.raises(InputError, match="method"):
        designs[1].compensator("trapezoid", 1e-3)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="acceleration_bandwidth"):
        designs[1].compensator("euler", 1e-3, acceleration_bandwidth=5000.0)
    with pytest.raises(InputError, match="step inputs"):
        designs[1].compensator().step(float("nan"), 100.0, 31.4)
    with pytest.raises(InputError, match="compensator_period"):
        judder.simulate_judder(PARAMS, judder.Dynamometer(), designs[1].compensator("euler", 1e-4), 1.0, model="full")
    with pytest.raises(InputError, match="q"):
        judder.lqr_gain(corner, np.eye(3))
