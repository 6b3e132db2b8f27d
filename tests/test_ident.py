"""Identification model: sensitivities against central differences, Fisher information."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import embcore
from embcore.errors import InputError
from embcore.ident import fisher_information, simulate_identification_model

TRUTH = embcore.Params.optimised()
TORQUE = np.repeat([3.0, 1.0, -1.0, 0.5, -3.0, 0.8, 0.2, -0.5, 2.0, -2.0, 0.0, 1.5, -1.5, 0.3, -3.0], 20)


def test_python_sensitivities_match_central_differences() -> None:
    run = simulate_identification_model(TRUTH, TORQUE)
    p_bar = np.array([getattr(TRUTH, n) / getattr(embcore.Params.nominal(), n) for n in embcore.ident.IDENTIFIED])
    scale = np.max(np.abs(run.d_params))
    for i in range(7):
        d = 1e-6
        up, down = p_bar.copy(), p_bar.copy()
        up[i] += d
        down[i] -= d
        a = simulate_identification_model(TRUTH, TORQUE, p_bar=up).outputs
        b = simulate_identification_model(TRUTH, TORQUE, p_bar=down).outputs
        fd = (a - b) / (2 * d)
        assert np.max(np.abs(fd - run.d_params[:, :, i])) <= 1e-5 * scale, i


def test_fisher_information_is_symmetric_positive_definite() -> None:
    run = simulate_identification_model(TRUTH, TORQUE)
    m = fisher_information(run, [20.0, 1.0])
    assert np.allclose(m, m.T)
    eigenvalues = np.linalg.eigvalsh(m)
    assert eigenvalues.min() > 0
    # Cramér–Rao: the static-friction level (Ts0, mu_s) is the weakest direction (docs/modelling/readings.md#identifiability).
    weakest = np.linalg.eigh(m)[1][:, 0]
    assert set(np.argsort(np.abs(weakest))[-2:]) & {3, 5}


def test_bad_inputs() -> None:
    with pytest.raises(InputError, match="p_bar"):
        simulate_identification_model(TRUTH, TORQUE, p_bar=[1.0, 1.0])
    with pytest.raises(InputError, match="torque"):
        simulate_identification_model(TRUTH, [0.0, np.nan])
    with pytest.raises(InputError, match="output_noise_std"):
        fisher_information(simulate_identification_model(TRUTH, TORQUE), [0.0, 1.0])


EXCITATION = np.repeat(
    [3.0, 1.0, -1.0, 0.5, -3.0, 0.8, 0.2, -0.5, 2.0, -2.0, 0.0, 1.5, -1.5, 0.3, -3.0, 0.6, 0.45, 0.35, -0.4, -0.6], 20
)
NOISE = np.array([20.0, 1.0])  # N, rad/s


def _truth() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    nominal = embcore.Params.nominal()
    run = simulate_identification_model(TRUTH, EXCITATION, nominal=nominal, substeps=8)  # as estimate_oem
    p_true = np.array([getattr(TRUTH, n) / getattr(nominal, n) for n in embcore.ident.IDENTIFIED])
    # The estimator also estimates x0: its bound is that of the 9-vector (p̄, x0).
    crb = np.sqrt(np.diag(np.linalg.inv(fisher_information(run, NOISE, include_initial_state=True))))[:7]
    return run.outputs / np.array([1e-4, 1e-2]), p_true, crb


def test_oem_recovers_noise_free_data_exactly() -> None:
    clean, p_true, _ = _truth()
    result = embcore.ident.estimate_oem(EXCITATION, clean, x0=(0.3, 2.0))
    assert np.allclose(result.p_bar, p_true, rtol=1e-6)
    assert np.allclose(result.x0, 0.0, atol=1e-6)
    assert result.at_bound == []
    assert result.to_polars().height == 7


def test_oem_is_unbiased_and_efficient_without_model_mismatch() -> None:
    # Data from the identification model itself (exact torque, output noise only), 20 seeds,
    # estimation from Table 3.1 (x0 estimated too). Parameters whose Cramér–Rao bound is below
    # 20 % of their value must be unbiased (within 3 %, or 3 standard errors of the mean) and
    # spread like the bound. A designed experiment (not yet here) is needed for the weak ones.
    clean, p_true, crb = _truth()
    rng = np.random.default_rng(2024)
    estimates = []
    for _ in range(20):
        noisy = clean + rng.normal(size=clean.shape) * NOISE
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            estimates.append(embcore.ident.estimate_oem(EXCITATION, noisy).p_bar)
    e = np.array(estimates)
    identifiable = crb / p_true < 0.2
    # Only the static-friction level (Ts0, mu_s: the weakest direction, docs/modelling/readings.md#identifiability) is weak here.
    assert {embcore.ident.IDENTIFIED[i] for i in np.flatnonzero(~identifiable)} <= {"Ts0", "mu_s"}
    mean, spread = e.mean(axis=0), e.std(axis=0, ddof=1)
    for i in np.flatnonzero(identifiable):
        name = embcore.ident.IDENTIFIED[i]
        assert abs(mean[i] / p_true[i] - 1) < 0.03 or abs(mean[i] - p_true[i]) < 3 * crb[i] / np.sqrt(20), name
        assert 0.6 <= spread[i] / crb[i] <= 1.6, (name, spread[i] / crb[i])


def test_designed_experiments_improve_with_length_and_beat_a_step() -> None:
    from embcore.ident import design_experiment

    short = design_experiment(TRUTH, 0.1, starts=2, seed=1)
    long = design_experiment(TRUTH, 0.2, starts=1, seed=1, warm_start=short)
    assert long.value <= short.value  # −log det M never gets worse with length
    for design in (short, long):
        assert design.constraint_violation <= 0.01
        assert abs(design.torque).max() <= TRUTH.Tm_max
    step = simulate_identification_model(TRUTH, np.full(long.torque.size, 3.0))
    _, step_log_det = np.linalg.slogdet(fisher_information(step, NOISE))
    assert long.log_det > step_log_det
