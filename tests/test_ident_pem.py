"""Prediction-error method: model-data correctness, full-order tiers, the pooled noise model."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import embcore
from embcore.errors import InputError
from embcore.ident import design_experiment
from embcore.ident.experiment import Experiment, designed_force, model_experiment, run_experiment
from embcore.ident.pem import PemResult, estimate_pem, estimate_pem_pooled
from embcore.ident.study import Study, normalised, run_study

NOMINAL, TRUTH = embcore.Params.nominal(), embcore.Params.optimised()
P_TRUE = normalised(TRUTH)
INJECTED_TORQUE_NOISE = 0.014  # N·m, SensorNoise default


@pytest.fixture(scope="module")
def experiments() -> list[Experiment]:
    design = design_experiment(NOMINAL, 0.3, seed=0)
    reference = designed_force(design, NOMINAL)
    return [run_experiment(TRUTH, reference, seed=s) for s in range(20)]


@pytest.fixture(scope="module")
def pooled(experiments: list[Experiment]) -> PemResult:
    return estimate_pem_pooled([(e.torque, e.measurements) for e in experiments], output_noise_std=(20.0, 1.0))


def _quiet(f):  # type: ignore[no-untyped-def]
    def wrapped(e: Experiment) -> PemResult:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return f(e)  # type: ignore[no-any-return]

    return wrapped


def test_pooled_pem_estimates_the_torque_noise(pooled: PemResult) -> None:
    ratio = pooled.torque_noise_std / INJECTED_TORQUE_NOISE
    assert 1 / 1.5 < ratio < 1.5, ratio
    assert pooled.x0.shape == (20, 2) and pooled.at_bound == []


def test_single_record_pem_reports_an_unidentifiable_noise_level(experiments: list[Experiment]) -> None:
    # One 0.3 s record cannot pin Q down (the parameters absorb the noise drift): say so.
    with pytest.warns(RuntimeWarning, match="torque-noise variance Q at its lower bound"):
        result = estimate_pem(experiments[0].torque, experiments[0].measurements, output_noise_std=(20.0, 1.0))
    assert result.torque_noise_std < 1e-3


def test_pem_tiers_on_full_order_truth(experiments: list[Experiment], pooled: PemResult) -> None:
    q = pooled.torque_noise_std
    fit = _quiet(lambda e: estimate_pem(e.torque, e.measurements, output_noise_std=(20.0, 1.0), torque_noise_std=q, estimate_torque_noise=False))
    study: Study = run_study(experiments, fit, truth=P_TRUE, weak=["Ts0"], progress=False)
    relative = study.mean / P_TRUE - 1
    tiers = {"k1": 0.03, "k2": 0.03, "TC": 0.05, "Tv": 0.05, "mu_s": 0.10, "omega_s": 0.15}
    for i, name in enumerate(embcore.ident.IDENTIFIED):
        if name in tiers:
            assert abs(relative[i]) < tiers[name], (name, relative[i])
    assert np.isfinite(relative[3])  # Ts0: reported (weak)


def test_pem_is_unbiased_and_efficient_on_model_data(experiments: list[Experiment]) -> None:
    # The identification model's own data (exact torque, output noise only); Q is estimated
    # (it goes to its bound, as it should with no torque noise).
    torque = experiments[0].true_torque
    fit = _quiet(lambda e: estimate_pem(e.torque, e.measurements, output_noise_std=(20.0, 1.0)))
    study = run_study((model_experiment(TRUTH, torque, seed=s) for s in range(20)), fit, truth=P_TRUE, progress=False)
    sem = np.sqrt(study.variance / 20)
    spread = np.sqrt(study.variance) / study.standard_errors.mean(axis=0)
    for i, name in enumerate(embcore.ident.IDENTIFIED):
        assert abs(study.mean[i] / P_TRUE[i] - 1) < 0.03 or abs(study.mean[i] - P_TRUE[i]) < 3 * sem[i], name
        assert 0.6 <= spread[i] <= 1.6, (name, spread[i])


def test_pem_bad_inputs(experiments: list[Experiment]) -> None:
    e = experiments[0]
    with pytest.raises(InputError, match="measurements"):
        estimate_pem(e.torque, e.measurements[:-1])
    with pytest.raises(InputError, match="torque_noise_std"):
        estimate_pem(e.torque, e.measurements, torque_noise_std=-1.0)
    with pytest.raises(InputError, match="bounds"):
        estimate_pem(e.torque, e.measurements, bounds=(2.0, 3.0))
    with pytest.raises(InputError, match="output_noise_std"):
        estimate_pem(e.torque, e.measurements, output_noise_std=(0.0, 1.0))
    with pytest.raises(InputError, match="records"):
        estimate_pem_pooled([])
    assert estimate_pem(e.torque, e.measurements, output_noise_std=(20.0, 1.0), torque_noise_std=0.014,
                        estimate_torque_noise=False).to_polars().height == 7  # fmt: skip
