"""Identification of a calliper that is not the thesis': a press-measured stiffness table and
LuGre friction, on full-order truth, and the choice between model structures.

The plant: a table through a Hertz-like press curve F = A·θ^2.5, 30 % stiffer than Table 4.3 at
20 kN (10 points to 32 kN), with LuGre friction (σ0 = 10⁴ N·m/rad, σ1 = 0.3 N·m·s/rad) on Table
4.3's TC, Ts0, Tv, mu_s, omega_s. (The press table of ``test_stiffness`` is Table 4.3's cubic
stretched in angle, which a cubic model fits exactly, so it cannot tell structures apart.)
What is known before identifying: the table's angles, J and N; the guess is the thesis' cubic
at those angles, Table 3.1's friction and σ = (5·10³, 0.5).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from embcore import Friction, Params, Stiffness
from embcore.errors import InputError
from embcore.ident import (
    Experiment,
    OemResult,
    compare_structures,
    design_experiment,
    estimate_oem,
    estimate_oem_pooled,
    estimate_pem,
    estimate_pem_pooled,
    model_experiment,
    parameter_names,
    parameter_values,
    simulate_identification_model,
    with_parameter_values,
)
from embcore.ident.experiment import designed_force, run_experiment

T43 = Params.optimised()
LUGRE_TRUE, LUGRE_GUESS = Friction.lugre(1e4, 0.3), Friction.lugre(5e3, 0.5)


def hertz_press(points: int = 10, top: float = 32e3, stiffer: float = 1.3, exponent: float = 2.5) -> Stiffness:
    """F = A·θ^exponent with dF/dθ at 20 kN ``stiffer`` times Table 4.3's, tabulated to ``top``."""
    slope = float(T43.stiffness_curve.slope(T43.motor_angle(20e3)))
    theta_20 = exponent * 20e3 / (stiffer * slope)
    a = 20e3 / theta_20**exponent
    angles = np.linspace(0.0, (top / a) ** (1.0 / exponent), points)
    return Stiffness.table(angles, a * angles**exponent)


PRESS = hertz_press()
TRUTH = T43.replace(stiffness=PRESS, friction=LUGRE_TRUE)
GUESS = Params.nominal().replace(
    stiffness=Stiffness.table(PRESS.motor_angle, T43.clamp_force(np.array(PRESS.motor_angle))), friction=LUGRE_GUESS
)
CANDIDATES = {
    "table+lugre": GUESS,
    "table+thesis": GUESS.replace(friction=None),
    "cubic+lugre": Params.nominal().replace(friction=LUGRE_GUESS),
    "cubic+thesis": Params.nominal(),
}


def test_the_press_curve_is_30_percent_stiffer_at_20_kN() -> None:
    theta = float(PRESS.angle(20e3))
    ratio = float(PRESS.slope(theta)) / float(T43.stiffness_curve.slope(T43.motor_angle(20e3)))
    assert abs(ratio - 1.3) < 0.01, ratio


@pytest.fixture(scope="module")
def records() -> list[Experiment]:
    """20 noisy closed-loop records of the D-optimal experiment designed on the guess."""
    design = design_experiment(GUESS, 0.3, seed=0, starts=2, max_iterations=60, candidates=64)
    assert design.constraint_violation < 0.01
    reference = designed_force(design, GUESS)
    return [run_experiment(TRUTH, reference, seed=s) for s in range(20)]


@pytest.fixture(scope="module")
def pooled(records: list[Experiment]) -> OemResult:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return estimate_oem_pooled([(e.torque, e.measurements) for e in records], nominal=GUESS, estimate_initial_state=False)


def test_table_forces_and_friction_within_5_percent_or_3_standard_errors(pooled: OemResult) -> None:
    truth, estimate = parameter_values(TRUTH), parameter_values(pooled.params)
    standard_error = pooled.standard_error * parameter_values(GUESS)
    assert pooled.names == parameter_names(TRUTH)
    for name, t, e, se in zip(pooled.names, truth, estimate, standard_error):
        if name in ("sigma0", "sigma1"):
            continue
        assert abs(e - t) <= max(0.05 * abs(t), 3.0 * se), (name, t, e, se)
    assert pooled.params.stiffness_curve.kind == "table" and pooled.params.friction_model.kind == "lugre"


def test_bristle_parameters_are_reported_with_their_bounds(pooled: OemResult) -> None:
    bounds = dict(zip(pooled.names, pooled.relative_bound))
    for name in ("sigma0", "sigma1"):
        assert np.isfinite(bounds[name]) and bounds[name] > 0.0, (name, bounds[name])
    # σ1 (bristle damping) is not determined by 0.3 s of clamping: it ends on its bound, flagged.
    assert "sigma1" in pooled.weak
    frame = pooled.to_polars()
    assert frame["parameter"].to_list() == list(pooled.names)


def test_the_true_structure_ranks_first(records: list[Experiment]) -> None:
    comparison = compare_structures(records, CANDIDATES, estimate_initial_state=False, progress=False)
    assert comparison.best.name == "table+lugre"
    for criterion in ("rmse", "aic", "bic"):
        assert comparison.ranking(criterion)[0] == "table+lugre", (criterion, comparison.to_polars())
    table = comparison.to_polars()
    assert table["structure"].to_list()[0] == "table+lugre" and table["rank_bic"].to_list()[0] == 1
    # the cubic cannot follow the press curve: its validation force error is many times the noise
    by_name = {s.name: s for s in comparison.scores}
    assert by_name["cubic+lugre"].rmse_force > 5.0 * by_name["table+lugre"].rmse_force


def test_pem_identifies_the_press_table_with_the_thesis_friction() -> None:
    # The two-state filter of (3.22) on a table.
    truth, guess = TRUTH.replace(friction=None), GUESS.replace(friction=None)
    design = design_experiment(guess, 0.3, seed=0, starts=2, max_iterations=60, candidates=64)
    reference = designed_force(design, guess)
    records = [run_experiment(truth, reference, seed=s) for s in range(10)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        fit = estimate_pem_pooled([(e.torque, e.measurements) for e in records], nominal=guess, output_noise_std=(20.0, 1.0))
    assert fit.names == parameter_names(truth) and fit.names[0] == "F1"
    standard_error = fit.standard_error * parameter_values(guess)
    for name, t, e, se in zip(fit.names, parameter_values(truth), parameter_values(fit.params), standard_error):
        assert abs(e - t) <= max(0.05 * abs(t), 3.0 * se), (name, t, e, se)
    assert 1 / 1.5 < fit.torque_noise_std / 0.014 < 1.5, fit.torque_noise_std


def test_pem_identifies_the_press_table_and_lugre_friction(records: list[Experiment]) -> None:
    # The EKF carries the bristle deflection as a third state. Five of the records: the table
    # forces and TC, Ts0, Tv, mu_s, omega_s within 5 % or 3 standard errors; σ0 and σ1 with
    # their standard errors (σ1, the bristle damping, ends on its bound and is reported so).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        fit = estimate_pem_pooled([(e.torque, e.measurements) for e in records[:5]], nominal=GUESS, output_noise_std=(20.0, 1.0))
    assert fit.names == parameter_names(TRUTH) and fit.names[-2:] == ("sigma0", "sigma1")
    assert fit.params.friction_model.kind == "lugre"
    standard_error = fit.standard_error * parameter_values(GUESS)
    for name, t, e, se in zip(fit.names, parameter_values(TRUTH), parameter_values(fit.params), standard_error):
        if name in ("sigma0", "sigma1"):
            assert np.isfinite(se), (name, se)
            continue
        assert abs(e - t) <= max(0.05 * abs(t), 3.0 * se), (name, t, e, se)
    assert "sigma1" in fit.at_bound
    assert 1 / 1.5 < fit.torque_noise_std / 0.014 < 1.5, fit.torque_noise_std


def test_a_polynomial_structure_is_recovered_from_its_own_model_data() -> None:
    # No model mismatch (the identification model's own data, output noise only): the estimate
    # of every coefficient must lie within 4 Cramér–Rao standard errors of the truth.
    quartic = Stiffness.polynomial([150.0, 25.0, 0.2, -0.003])
    truth = T43.replace(stiffness=quartic)
    nominal = Params.nominal().replace(stiffness=Stiffness.polynomial([120.0, 30.0, 0.15, -0.002]))
    design = design_experiment(nominal, 0.3, seed=1, starts=1, max_iterations=30, candidates=32)
    data = model_experiment(truth, design.torque, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        fit = estimate_oem(data.torque, data.measurements, nominal=nominal)
    assert fit.names[:4] == ("c1", "c2", "c3", "c4")
    truth_bar = parameter_values(truth) / parameter_values(nominal)
    assert np.all(np.abs(fit.p_bar - truth_bar) <= 4.0 * fit.standard_error + 1e-9), (fit.p_bar, truth_bar, fit.standard_error)


def test_sensitivities_of_every_structure_match_central_differences() -> None:
    torque = np.repeat([2.5, -1.0, 1.5, -2.5], 30)
    for params in (GUESS, TRUTH, CANDIDATES["cubic+lugre"], CANDIDATES["table+thesis"]):
        run = simulate_identification_model(params, torque, nominal=params)  # p̄ = 1
        scale = np.abs(run.d_params).max()
        for i in range(len(parameter_names(params))):
            up, down = np.ones(run.d_params.shape[2]), np.ones(run.d_params.shape[2])
            up[i] += 1e-6
            down[i] -= 1e-6
            a = simulate_identification_model(params, torque, p_bar=up, nominal=params).outputs
            b = simulate_identification_model(params, torque, p_bar=down, nominal=params).outputs
            worst = np.max(np.abs((a - b) / 2e-6 - run.d_params[:, :, i]))
            assert worst <= 1e-4 * scale, (parameter_names(params)[i], worst, scale)


def test_structure_errors_name_the_mismatch() -> None:
    torque = np.zeros(10)
    with pytest.raises(InputError, match="model structure"):
        simulate_identification_model(TRUTH, torque, nominal=Params.nominal())
    with pytest.raises(InputError, match="p_bar"):
        simulate_identification_model(TRUTH, torque, p_bar=np.ones(7), nominal=GUESS)
    with pytest.raises(InputError, match="values"):
        with_parameter_values(GUESS, np.ones(3))
    rebuilt = with_parameter_values(GUESS, parameter_values(TRUTH))
    assert np.array_equal(parameter_values(rebuilt), parameter_values(TRUTH)) and rebuilt.friction == TRUTH.friction
    with pytest.raises(InputError, match="candidates"):
        compare_structures([], {})
    with pytest.raises(InputError, match="split"):
        compare_structures([model_experiment(T43, np.ones(20))], {"thesis": Params.nominal()})
