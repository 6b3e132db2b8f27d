"""Identification model: sensitivities against central differences, Fisher information."""

from __future__ import annotations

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
    # Cramér–Rao: the static-friction level (Ts0, mu_s) is the weakest direction (SPEC §6).
    weakest = np.linalg.eigh(m)[1][:, 0]
    assert set(np.argsort(np.abs(weakest))[-2:]) & {3, 5}


def test_bad_inputs() -> None:
    with pytest.raises(InputError, match="p_bar"):
        simulate_identification_model(TRUTH, TORQUE, p_bar=[1.0, 1.0])
    with pytest.raises(InputError, match="torque"):
        simulate_identification_model(TRUTH, [0.0, np.nan])
    with pytest.raises(InputError, match="output_noise_std"):
        fisher_information(simulate_identification_model(TRUTH, TORQUE), [0.0, 1.0])
