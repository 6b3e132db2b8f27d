"""The braked quarter vehicle with production-car sensing (beyond the thesis) and the electrical
power metric. References: rigid-body kinematics, the sampled-loop sensitivity of the design, and
the closed forms of the deceleration-based torque estimate (judder.quarter_vehicle module docs)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import embcore
from embcore import judder, metrics
from embcore.errors import InputError, ParameterError

PARAMS = embcore.Params.optimised()
TWO_PI = 2.0 * math.pi
WINDOW = (16.0, 20.0)
VEHICLE = judder.QuarterVehicle()
J_EQ = 1.0 + 400.0 * 0.3**2  # J_w + m·r²
GAIN = 1.0 - 1.0 / J_EQ  # 1 − J_w/J_eq


@pytest.fixture(scope="module")
def corner() -> judder.BrakeCorner:
    return judder.BrakeCorner.from_ntoc(PARAMS, 100.0)


@pytest.fixture(scope="module")
def design(corner: judder.BrakeCorner) -> judder.LpvDesign:
    return judder.design_lpv(corner, 2)


@pytest.fixture(scope="module")
def baseline(corner: judder.BrakeCorner) -> judder.VehicleResult:
    return judder.simulate_vehicle_judder(PARAMS, corner, None, 20.0)


def test_electrical_power_is_the_positive_part_of_vq_iq() -> None:
    p = metrics.electrical_power([1.0, -2.0, 3.0, 0.5], [2.0, 1.0, -1.0, 4.0])
    assert p.tolist() == [2.0, 0.0, 0.0, 2.0]
    t = np.array([0.0, 1.0, 2.0, 3.0])
    assert metrics.energy(t, [1.0, -2.0, 3.0, 0.5], [2.0, 1.0, -1.0, 4.0]) == pytest.approx(0.5 * (2 + 0) + 0 + 0.5 * (0 + 2))
    with pytest.raises(InputError, match="current"):
        metrics.electrical_power([1.0, 2.0], [1.0])


def test_uncompensated_vehicle_decelerates_as_rigid_body_kinematics(baseline: judder.VehicleResult) -> None:
    # Mean Tb = Tb_r/0.9 (the μ̂ mismatch) against a grade torque Tb_r: ω̇ = (100 − 111.1)/J_eq.
    expected = (100.0 - 100.0 / 0.9) / J_EQ
    slope = np.polyfit(baseline.time, baseline.wheel_speed, 1)[0]
    assert slope == pytest.approx(expected, rel=2e-3)
    # The angle is the integral of the speed.
    assert baseline.disc_angle[-1] == pytest.approx(np.trapezoid(baseline.wheel_speed, baseline.time), rel=1e-4)


def test_ideal_sensing_matches_the_sampled_loop_sensitivity(
    corner: judder.BrakeCorner, design: judder.LpvDesign, baseline: judder.VehicleResult
) -> None:
    run = judder.simulate_vehicle_judder(PARAMS, corner, design.compensator("tustin", 1e-3), 20.0)
    tail = run.window(*WINDOW)
    ratio = judder.normalised_rmse(tail.brake_torque_error, baseline.window(*WINDOW).brake_torque_error)
    predicted = design.predicted_normalised_rmse(judder.BtvProfile.reference().amplitudes, TWO_PI * 5.0, 1e-3, "tustin", plant_gain=1 / 0.9)
    assert ratio == pytest.approx(predicted, abs=3e-3)
    assert abs(float(np.mean(tail.brake_torque_error))) < 0.05
    # Balanced grade: the compensated mean speed holds.
    assert float(np.mean(tail.wheel_speed)) == pytest.approx(TWO_PI * 5.0, rel=0.02)


def test_deceleration_estimate_closed_forms(corner: judder.BrakeCorner, design: judder.LpvDesign) -> None:
    clean = judder.ProductionSensing(torque="deceleration", accelerometer_noise_std=0.0, accelerometer_bias=0.0, accelerometer_bandwidth=1e7)
    run = judder.simulate_vehicle_judder(PARAMS, corner, None, 2.0, sensing=clean)
    # T̂b = −m·r·f with r·F_b = Tb + J_w·ω̇: T̂b = T_g + (1 − J_w/J_eq)·(Tb − T_g).
    assert np.allclose(run.measured_brake_torque, 100.0 + GAIN * (run.brake_torque - 100.0), atol=1e-9)
    # With a bias the loop drives the estimate's mean to Tb_r: true mean e_b = m·r·bias/(1 − J_w/J_eq).
    biased = judder.ProductionSensing(torque="deceleration", accelerometer_noise_std=0.0, accelerometer_bias=0.05)
    run = judder.simulate_vehicle_judder(PARAMS, corner, design.compensator("tustin", 1e-3), 20.0, sensing=biased)
    assert float(np.mean(run.window(*WINDOW).brake_torque_error)) == pytest.approx(400 * 0.3 * 0.05 / GAIN, abs=0.02)


def test_tone_wheel_speed_and_angle(corner: judder.BrakeCorner) -> None:
    exact = judder.simulate_vehicle_judder(PARAMS, corner, None, 4.0, sensing=judder.ProductionSensing(speed="tone-wheel", pitch_error=0.0))
    tail = exact.window(1.0, 4.0)
    # Mean of pitch/Δt over many edges is the mean speed (lag ≈ one pitch time of deceleration).
    assert float(np.mean(tail.measured_wheel_speed)) == pytest.approx(float(np.mean(tail.wheel_speed)), rel=2e-3)
    assert abs(tail.integrated_disc_angle[-1] - tail.disc_angle[-1]) < TWO_PI / 48
    rough = judder.ProductionSensing(speed="tone-wheel", pitch_error=0.02, seed=7)
    a = judder.simulate_vehicle_judder(PARAMS, corner, None, 1.0, sensing=rough)
    b = judder.simulate_vehicle_judder(PARAMS, corner, None, 1.0, sensing=rough)
    c = judder.simulate_vehicle_judder(PARAMS, corner, None, 1.0, sensing=judder.ProductionSensing(speed="tone-wheel", pitch_error=0.02, seed=8))
    assert np.array_equal(a.measured_wheel_speed, b.measured_wheel_speed)
    assert not np.array_equal(a.measured_wheel_speed, c.measured_wheel_speed)
    # 2 % pitch errors: the per-edge speed scatters by ≈ √2·2 % of the speed.
    scatter = np.std(a.measured_wheel_speed[200:] / a.wheel_speed[200:] - 1.0)
    assert 0.01 < scatter < 0.05


def test_bad_vehicle_inputs_name_the_parameter(corner: judder.BrakeCorner, design: judder.LpvDesign) -> None:
    with pytest.raises(ParameterError, match="teeth"):
        judder.ProductionSensing(teeth=2)
    with pytest.raises(InputError, match="sensing.torque"):
        judder.ProductionSensing(torque="strain")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="vehicle.mass"):
        judder.QuarterVehicle(mass=-1.0)
    with pytest.raises(ParameterError, match="accelerometer_bandwidth"):
        judder.simulate_vehicle_judder(PARAMS, corner, None, 1.0, sensing=judder.ProductionSensing(torque="deceleration", accelerometer_bandwidth=0.0))
    with pytest.raises(InputError, match="compensator"):
        judder.simulate_vehicle_judder(PARAMS, corner, design.compensator("tustin", 1e-4), 1.0, sample_time=1e-3)
    with pytest.raises(ParameterError, match="pitch_error"):
        judder.simulate_vehicle_judder(PARAMS, corner, None, 1.0, sensing=judder.ProductionSensing(speed="tone-wheel", pitch_error=0.5))


# --- the AFC (Ch. 7) in the vehicle: encoder or integrated disc angle ------------------------------

AFC_TB_R = 150.0
AFC_SPEED = TWO_PI * 7.0
AFC_WINDOW = (8.0, 12.0)


@pytest.fixture(scope="module")
def afc_corner() -> judder.BrakeCorner:
    return judder.BrakeCorner.from_ntoc(PARAMS, AFC_TB_R)


@pytest.fixture(scope="module")
def afc_baseline(afc_corner: judder.BrakeCorner) -> judder.VehicleResult:
    return judder.simulate_vehicle_judder(PARAMS, afc_corner, None, 12.0, initial_speed=AFC_SPEED, sample_time=4e-3)


def _afc_run(corner: judder.BrakeCorner, order: int, sensing: judder.ProductionSensing | None = None) -> judder.VehicleResult:
    comp = judder.AfcDesign.with_gain(corner, order, 3.0).compensator(4e-3)
    return judder.simulate_vehicle_judder(PARAMS, corner, comp, 12.0, sensing=sensing, initial_speed=AFC_SPEED)


def _afc_nrmse(run: judder.VehicleResult, base: judder.VehicleResult) -> float:
    return judder.normalised_rmse(run.window(*AFC_WINDOW).brake_torque_error, base.window(*AFC_WINDOW).brake_torque_error)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_afc_in_the_vehicle_matches_the_afc_on_the_dynamometer(
    afc_corner: judder.BrakeCorner, afc_baseline: judder.VehicleResult, order: int
) -> None:
    # Same EMB model (6.1) at 250 Hz, same AFC; the vehicle's speed ripples by ≈ 15/(J_eq·ω) = 0.01 rad/s
    # and sags ≈ 1 % while the offset adapts, the dynamometer holds 7 Hz: within 0.2 points.
    dyno = judder.Dynamometer(judder.BtvProfile.reference(), judder.WheelSpeed.constant(hz=7.0))
    comp = judder.AfcDesign.with_gain(afc_corner, order, 3.0).compensator(4e-3)
    rig = judder.simulate_judder(PARAMS, dyno, comp, 12.0, torque_reference=AFC_TB_R)
    rig_base = judder.simulate_judder(PARAMS, dyno, None, 12.0, torque_reference=AFC_TB_R, compensator_rate=250.0)
    on_rig = judder.normalised_rmse(rig.window(*AFC_WINDOW).brake_torque_error, rig_base.window(*AFC_WINDOW).brake_torque_error)
    run = _afc_run(afc_corner, order)
    assert _afc_nrmse(run, afc_baseline) == pytest.approx(on_rig, abs=2e-3)
    assert abs(float(np.mean(run.window(*AFC_WINDOW).brake_torque_error))) < 0.05


@pytest.mark.parametrize("speed", ["ideal", "tone-wheel"])
def test_afc_on_an_undrifting_integrated_angle_equals_the_encoder(
    afc_corner: judder.BrakeCorner, afc_baseline: judder.VehicleResult, speed: str
) -> None:
    exact = judder.ProductionSensing(speed=speed, pitch_error=0.0)  # type: ignore[arg-type]
    encoder = _afc_run(afc_corner, 2, exact)
    integrated = _afc_run(afc_corner, 2, judder.ProductionSensing(speed=speed, pitch_error=0.0, angle="integrated"))  # type: ignore[arg-type]
    assert _afc_nrmse(integrated, afc_baseline) == pytest.approx(_afc_nrmse(encoder, afc_baseline), abs=1e-4)
    assert np.max(np.abs(integrated.brake_torque_error - encoder.brake_torque_error)) < 0.01  # measured ≤ 0.004 N·m
    assert abs(integrated.integrated_disc_angle[-1] - integrated.disc_angle[-1]) < TWO_PI / 48


def test_afc_with_a_biased_speed_is_the_loop_with_its_internal_model_moved(
    afc_corner: judder.BrakeCorner, afc_baseline: judder.VehicleResult
) -> None:
    # θ̂ = θd + b·t: harmonic k's model turns at k·(ω_d + b); the sampled-loop sensitivity at k·ω_d
    # with the model at ω_d + b predicts the residual, harmonic k losing ≈ k× as much.
    bias, design = 0.2, judder.AfcDesign.with_gain(afc_corner, 3, 3.0)
    run = _afc_run(afc_corner, 3, judder.ProductionSensing(speed_bias=bias, angle="integrated"))
    assert run.integrated_disc_angle[-1] - run.disc_angle[-1] == pytest.approx(bias * 12.0, abs=0.01)
    w = float(np.mean(run.window(*AFC_WINDOW).wheel_speed))
    a = np.array(judder.BtvProfile.reference().amplitudes)
    s = np.abs(design.sensitivity(w * np.arange(1, 4), w + bias, 4e-3, plant_gain=1 / 0.9))
    assert _afc_nrmse(run, afc_baseline) == pytest.approx(float(np.sqrt(np.sum(s**2 * a**2) / np.sum(a**2))), abs=5e-3)
    assert s[1] / s[0] == pytest.approx(2.0, rel=0.1) and s[2] / s[0] == pytest.approx(3.0, rel=0.2)


def test_afc_penalty_of_an_integrated_angle_grows_with_pitch_error(afc_corner: judder.BrakeCorner, afc_baseline: judder.VehicleResult) -> None:
    values = [
        _afc_nrmse(_afc_run(afc_corner, 3, judder.ProductionSensing(speed="tone-wheel", pitch_error=p, angle="integrated")), afc_baseline)
        for p in (0.0, 0.005, 0.02)
    ]
    assert values[0] < 1e-3 < values[1] < values[2]


def test_bad_afc_sensing_inputs_are_named(afc_corner: judder.BrakeCorner) -> None:
    comp = judder.AfcDesign.with_gain(afc_corner, 1, 3.0).compensator(4e-3)
    with pytest.raises(InputError, match="sensing.angle"):
        judder.ProductionSensing(angle="gyro")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="sensing.speed_bias"):
        judder.simulate_vehicle_judder(PARAMS, afc_corner, comp, 1.0, sensing=judder.ProductionSensing(speed_bias=math.nan, angle="integrated"))
    with pytest.raises(InputError, match="compensator"):
        judder.simulate_vehicle_judder(PARAMS, afc_corner, comp, 1.0, sample_time=1e-3)
    with pytest.raises(InputError, match="compensator"):
        judder.simulate_vehicle_judder(PARAMS, afc_corner, "afc", 1.0)  # type: ignore[arg-type]
