"""Procedure 3.1 on the simulator (embcore.ident.classic): what the steady-state tests recover,
how long they take, reproducibility and input errors.

Tolerances (noise off, full-order Karnopp truth = Table 4.3):

* k1, k2 to 1e-6: the brake is stuck during each dwell, so every (θ, Fcl) point lies exactly on
  the cubic (3.8) and the linear least-squares fit is exact up to rounding.
* Ts0 within [−0.1, 2]·increment of the truth: the torque that initiated the motion is quantised
  by the increment, a level just above Ts0 only creeps (Ts0 < TC in the air gap), which the
  encoder may not see within one hold, and the current loop overshoots each increment by 10 %
  for one 200 µs period.
* Each clamped break-away torque within [−0.1, 1] increment of N·Fcl ± Ts (late side), and mu_s
  within 1.2·max(clamped increment, 2·air-gap increment)·ΣF/ΣF² (≈ 1.2 %): with Ts0 fixed, the
  quantisation offsets move into the slope by at most that (the 1.2 allows for the apply and
  release forces not being exactly equal).
* Each constant-velocity point within 0.3 % of Tf(ω) (the measured error is ≤ 0.12 %, the
  residual of the ≈ 20 ms windows at 250 rad/s); the curve fit with the true Ts0 then gives TC,
  Tv, ωs to 0.5 %; end to end ωs inherits the Ts0 bias (its sensitivity is ≈ 1), so 2.5 %.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import embcore
from embcore.errors import InputError
from embcore.reproduce import reproduce
from embcore.ident.classic import (
    TESTS,
    THESIS_DURATIONS,
    ClassicResult,
    ClassicSchedule,
    classic_procedure,
    fit_friction_curve,
)

TRUTH = embcore.Params.optimised()
QUIET = {"force_noise_std": 0.0, "speed_noise_std": 0.0, "torque_noise_std": 0.0, "progress": False}
NAMES = ("k1", "k2", "TC", "Ts0", "Tv", "mu_s", "omega_s")


def _error(result: ClassicResult, name: str) -> float:
    return float(result.relative_error[NAMES.index(name)])


@pytest.fixture(scope="module")
def clean() -> ClassicResult:
    return classic_procedure(TRUTH, quick=True, seed=0, **QUIET)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def full() -> ClassicResult:
    # The default full schedule with the default sensor noise (≈ 9 s).
    return classic_procedure(TRUTH, seed=0, progress=False)


def _friction(speed: np.ndarray) -> np.ndarray:
    w = np.abs(speed)
    return np.asarray(TRUTH.Tv * w + TRUTH.TC + (TRUTH.Ts0 - TRUTH.TC) / (1.0 + (w / TRUTH.omega_s) ** 2))


def test_stiffness_is_exact_without_noise(clean: ClassicResult) -> None:
    assert abs(_error(clean, "k1")) < 1e-6
    assert abs(_error(clean, "k2")) < 1e-6
    s = clean.stiffness
    assert np.allclose(s.clamp_force, TRUTH.clamp_force(s.motor_angle), rtol=1e-9)
    # The force controller reached each level within a few per cent (it runs on Table 3.1).
    assert np.all(np.abs(s.clamp_force / s.reference - 1.0) < 0.05)


def test_air_gap_breakaway_is_quantised_above_ts0(clean: ClassicResult) -> None:
    increment = ClassicSchedule.quick().air_gap_increment
    excess = np.abs(clean.breakaway_air_gap.torque) - TRUTH.Ts0
    assert np.all(excess >= -0.1 * increment)
    assert np.all(excess <= 2.0 * increment)
    assert set(clean.breakaway_air_gap.direction) == {1.0, -1.0}
    ts0 = clean.estimate[NAMES.index("Ts0")] - TRUTH.Ts0
    assert -0.1 * increment <= ts0 <= 2.0 * increment


def test_clamped_breakaway_matches_load_plus_static_friction(clean: ClassicResult) -> None:
    s = ClassicSchedule.quick()
    c = clean.breakaway_clamped
    # Apply: Tm = N·Fcl + Ts; release: Tm = N·Fcl − Ts (< 0: the brake self-locks).
    predicted = TRUTH.N * c.clamp_force + c.direction * (TRUTH.Ts0 + TRUTH.mu_s * c.clamp_force)
    late = (c.torque - predicted) * c.direction
    assert np.all(late >= -0.1 * s.clamped_increment)
    assert np.all(late <= 1.01 * s.clamped_increment)
    assert np.all(c.torque[c.direction < 0] < 0.0)
    f = c.clamp_force
    bound = 1.2 * max(s.clamped_increment, 2.0 * s.air_gap_increment) * f.sum() / (f**2).sum() / TRUTH.mu_s
    assert abs(_error(clean, "mu_s")) <= bound
    assert bound < 0.02
    # The two directions give the gear ratio without the data sheet (quantisation: a few %).
    assert clean.checks["gear_ratio"] == pytest.approx(TRUTH.N, rel=0.05)
    assert len(clean.breakaway_clamped.level_means()) == 2 * len(s.clamped_levels)


def test_constant_velocity_points_and_fit(clean: ClassicResult) -> None:
    v = clean.constant_velocity
    assert np.all(np.abs(np.abs(v.torque) / _friction(v.speed) - 1.0) < 3e-3)
    assert np.all(np.sign(v.speed) == v.direction)
    assert np.allclose(np.abs(v.speed), v.speed_reference, rtol=0.01)
    tc, tv, omega_s = fit_friction_curve(v.speed, v.torque, TRUTH.Ts0)
    assert tc == pytest.approx(TRUTH.TC, rel=5e-3)
    assert tv == pytest.approx(TRUTH.Tv, rel=5e-3)
    assert omega_s == pytest.approx(TRUTH.omega_s, rel=5e-3)
    assert abs(_error(clean, "TC")) < 5e-3
    assert abs(_error(clean, "Tv")) < 5e-3
    assert abs(_error(clean, "omega_s")) < 0.025


def test_apply_only_uses_the_data_sheet_gear_ratio() -> None:
    s = dataclasses.replace(ClassicSchedule.quick(), clamped_directions="apply", air_gap_trials=2)
    r = classic_procedure(TRUTH, schedule=s, **{**QUIET, "progress": True})  # type: ignore[arg-type]
    assert set(r.breakaway_clamped.direction) == {1.0}
    assert np.isnan(r.checks["gear_ratio"])
    f = r.breakaway_clamped.clamp_force
    bound = 1.2 * max(s.clamped_increment, 2.0 * s.air_gap_increment) * f.sum() / (f**2).sum() / TRUTH.mu_s
    assert abs(_error(r, "mu_s")) <= bound


def test_same_seed_same_result_different_seed_differs() -> None:
    s = dataclasses.replace(ClassicSchedule.quick(), air_gap_trials=6, velocity_speeds=(2.0, 10.0, 50.0))
    a = classic_procedure(TRUTH, schedule=s, seed=3, progress=False)
    b = classic_procedure(TRUTH, schedule=s, seed=3, progress=False)
    c = classic_procedure(TRUTH, schedule=s, seed=4, progress=False)
    assert np.array_equal(a.estimate, b.estimate)
    assert np.array_equal(a.constant_velocity.torque, b.constant_velocity.torque)
    assert np.array_equal(a.breakaway_clamped.torque, b.breakaway_clamped.torque)
    assert a.durations == b.durations
    assert not np.array_equal(a.estimate, c.estimate)
    assert not np.array_equal(a.breakaway_air_gap.torque, c.breakaway_air_gap.torque)
    # With noise every clamped trial still starts at rest: its break-away torque is within the
    # quantisation band, widened by 5σ of the hold-averaged torque noise (0.014/√200 N·m).
    for r in (a, c):
        k = r.breakaway_clamped
        late = (k.torque - TRUTH.N * k.clamp_force) * k.direction - (TRUTH.Ts0 + TRUTH.mu_s * k.clamp_force)
        band = 5.0 * 0.014 / np.sqrt(s.clamped_hold * 1000.0)
        assert np.all(late >= -0.1 * s.clamped_increment - band), late
        assert np.all(late <= s.clamped_increment + band), late


def test_durations_are_accounted(clean: ClassicResult) -> None:
    s = ClassicSchedule.quick()
    assert [d.test for d in clean.durations] == [t for t, _ in TESTS]
    stiffness = clean.duration("stiffness")
    # Approach (+ up to 1 s waiting for the brake to be still) + zero-torque settling (0.05 s) +
    # dwell, all simulated.
    per_level = s.stiffness_approach + 0.05 + s.stiffness_dwell
    assert len(s.stiffness_levels) * per_level <= stiffness.simulated + 1e-9
    assert stiffness.simulated <= len(s.stiffness_levels) * (per_level + 1.0)
    assert stiffness.dead_time == 0.0
    air = clean.duration("breakaway_air_gap")
    assert air.dead_time == pytest.approx(s.air_gap_trials * s.air_gap_reset)
    # Each trial: a resting hold, k increments (the last stops at the motion check), settling.
    increments = clean.breakaway_air_gap.increments
    assert (increments.sum() - len(increments)) * s.air_gap_hold < air.simulated < (increments.sum() + len(increments)) * s.air_gap_hold + 1.0
    assert clean.total_duration == pytest.approx(sum(d.simulated + d.dead_time for d in clean.durations))
    table = clean.durations_to_polars()
    assert table["test"].to_list()[-1] == "total"
    assert table["total"][-1] == pytest.approx(clean.total_duration)
    with pytest.raises(InputError, match="test"):
        clean.duration("nonsense")


def test_full_schedule_takes_hours_and_is_accurate(full: ClassicResult) -> None:
    hours = {d.test: d.total / 3600.0 for d in full.durations}
    # The thesis: > 4 h, > 4 h, ≈ 0.5 h, ≈ 9 h in all.
    assert 5.0 < full.total_duration / 3600.0 < 10.0
    assert 2.5 < hours["breakaway_air_gap"] < 5.0
    assert 2.5 < hours["breakaway_clamped"] < 5.0
    assert 0.2 < hours["constant_velocity"] < 1.0
    assert hours["stiffness"] < 0.5
    assert full.simulated_duration > 0.6 * full.total_duration
    assert THESIS_DURATIONS["total"] == 9 * 3600.0
    assert full.breakaway_air_gap.torque.size == 1000
    # With noise (σ 20 N, 1 rad/s, 0.014 N·m): stiffness to 0.01 %, the rest within 3 %.
    assert np.all(np.abs(full.relative_error[:2]) < 1e-4)
    assert np.all(np.abs(full.relative_error) < 0.03), full.to_polars()
    frame = full.to_polars()
    assert frame.height == 7 and frame["parameter"].to_list() == list(NAMES)
    assert frame["p_bar"].to_list() == pytest.approx(list(full.estimate / full.nominal))
    assert full.params.k2 == full.estimate[1]
    assert full.warnings == []


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"force_noise_std": -1.0}, "force_noise_std"),
        ({"torque_noise_std": float("nan")}, "torque_noise_std"),
        ({"seed": -1}, "seed"),
        ({"seed": True}, "seed"),
        ({"air_gap": 8.0}, "air_gap"),
        ({"motion_threshold": 0.0}, "motion_threshold"),
        ({"truth": "optimised"}, "truth"),
        ({"schedule": "quick"}, "schedule"),
        ({"schedule": ClassicSchedule(stiffness_levels=(1000.0, 31000.0))}, "schedule.stiffness_levels"),
        ({"schedule": ClassicSchedule(velocity_speeds=(1.0, 10.0, 300.0))}, "schedule.velocity_speeds"),
    ],
)
def test_bad_arguments_are_named(kwargs: dict[str, object], name: str) -> None:
    with pytest.raises(InputError, match=f"`{name}`"):
        classic_procedure(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("air_gap_trials", 0),
        ("clamped_trials", 1.5),
        ("air_gap_hold", 0.0),
        ("air_gap_hold", 1e-4),
        ("clamped_increment", -0.01),
        ("velocity_setup", -1.0),
        ("clamped_levels", (5000.0,)),
        ("stiffness_levels", ()),
        ("velocity_speeds", (1.0, float("inf"), 3.0)),
        ("clamped_directions", "release"),
    ],
)
def test_bad_schedule_is_named(field: str, value: object) -> None:
    with pytest.raises(InputError, match=f"`schedule.{field}`"):
        ClassicSchedule(**{field: value})  # type: ignore[arg-type]


def test_friction_fit_bad_inputs() -> None:
    with pytest.raises(InputError, match="speed"):
        fit_friction_curve([1.0, 2.0], [0.1, 0.1], 0.04)
    with pytest.raises(InputError, match="static_friction"):
        fit_friction_curve([1.0, 2.0, 3.0], [0.1, 0.1, 0.1], -0.04)


def test_reproduction_proc3_1(tmp_path: Path) -> None:
    result = reproduce("proc3.1", tmp_path, quick=True)
    failed = [i.name for i in result.items if i.passed is False]
    assert not failed, failed
    assert sum(1 for i in result.items if i.passed) >= 9
    assert (tmp_path / "proc3.1" / "proc3.1.png").stat().st_size > 1000
