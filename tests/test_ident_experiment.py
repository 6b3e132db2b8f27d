"""Identification experiments: the designed trajectory tracked on the full-order model, 20-run
studies with and without model mismatch, optimal against a plain step (issue 5 acceptance)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import embcore
from embcore.errors import InputError
from embcore.ident import design_experiment, estimate_oem, fisher_information, simulate_identification_model
from embcore.ident.experiment import SensorNoise, designed_force, model_experiment, run_experiment, step_force
from embcore.ident.study import Study, identifiability, normalised, run_study

NOMINAL, TRUTH = embcore.Params.nominal(), embcore.Params.optimised()
P_TRUE = normalised(TRUTH)
NON_WEAK = [0, 1, 2, 4, 5, 6]  # all but Ts0
#: The best −log det M known for the 0.3 s D-optimal design on Table 3.1 with R = diag(20 N,
#: 1 rad/s)²: `design_experiment(Params.nominal(), 0.3, starts=12, candidates=1024,
#: max_iterations=600, seed=101).value` (96 s; seeds 100 and 102 of that search gave −92.80 and
#: less). Local optima of Problem 4.1 span −40 … −96; the default search (4 local searches)
#: reaches −92.42 with seed 0 (converged: max_iterations=400 gives the identical value), −87.20,
#: −93.33, −91.19 with seeds 1–3 (the estimator gates below hold with each of those). A design
#: within BEST_KNOWN_MARGIN of the best known has a geometric-mean Cramér–Rao std within
#: e^(5/14) = 1.43× the best known's.
BEST_KNOWN_D = -96.34068453630678
BEST_KNOWN_MARGIN = 5.0


@pytest.fixture(scope="module")
def design() -> embcore.ident.ExperimentDesign:
    # Designed on what is known before identification: the Table 3.1 model.
    return design_experiment(NOMINAL, 0.3, seed=0)


@pytest.fixture(scope="module")
def optimal_study(design: embcore.ident.ExperimentDesign) -> Study:
    return _full_order_study(designed_force(design, NOMINAL), "optimal")


def _oem(experiment: embcore.ident.experiment.Experiment) -> embcore.ident.OemResult:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return estimate_oem(experiment.torque, experiment.measurements)


def _full_order_study(reference: np.ndarray, name: str) -> Study:
    experiments = (run_experiment(TRUTH, reference, seed=s) for s in range(20))
    return run_study(experiments, _oem, name=name, truth=P_TRUE, weak=["Ts0"], progress=False)


def test_design_is_near_the_best_known_and_meets_its_constraints(design: embcore.ident.ExperimentDesign) -> None:
    assert BEST_KNOWN_D - BEST_KNOWN_MARGIN <= design.value <= BEST_KNOWN_D + BEST_KNOWN_MARGIN
    assert design.criterion == "D" and design.value == -design.log_det
    assert design.constraint_violation <= 0.01
    assert np.abs(design.levels).max() <= NOMINAL.Tm_max and design.torque.size == 300
    # the reported criterion and peaks are those of the returned input, recomputed with numpy
    run = simulate_identification_model(NOMINAL, design.torque)
    sign, log_det = np.linalg.slogdet(fisher_information(run, (20.0, 1.0)))
    assert sign > 0 and abs(log_det - design.log_det) <= 1e-9 * abs(log_det)
    assert design.peak_force == pytest.approx(run.outputs[:, 0].max() * 1e4, rel=1e-12)
    assert design.peak_speed == pytest.approx(np.abs(run.outputs[:, 1]).max() * 1e2, rel=1e-12)


def test_design_arguments_are_checked() -> None:
    with pytest.raises(InputError, match="starts"):
        design_experiment(NOMINAL, 0.1, starts=0)
    with pytest.raises(InputError, match="candidates"):
        design_experiment(NOMINAL, 0.1, starts=4, candidates=2)
    with pytest.raises(InputError, match="criterion"):
        design_experiment(NOMINAL, 0.1, criterion="E")  # type: ignore[arg-type]


def test_estimator_is_unbiased_and_efficient_on_model_data(design: embcore.ident.ExperimentDesign) -> None:
    # No model mismatch: exact torque, output noise only. Every parameter: mean within 3 % or
    # 3 standard errors of the mean; spread 0.6–1.6 × the mean Cramér–Rao bound.
    study = run_study((model_experiment(TRUTH, design.torque, seed=s) for s in range(20)), _oem, truth=P_TRUE, progress=False)
    summary = study.summary()
    sem = np.sqrt(study.variance / 20)
    for i, name in enumerate(embcore.ident.IDENTIFIED):
        assert abs(study.mean[i] / P_TRUE[i] - 1) < 0.03 or abs(study.mean[i] - P_TRUE[i]) < 3 * sem[i], name
        assert 0.6 <= summary["spread_over_bound"][i] <= 1.6, name


def test_full_order_truth_tiers_and_weak_flag(design: embcore.ident.ExperimentDesign, optimal_study: Study) -> None:
    study = optimal_study
    relative = study.mean / P_TRUE - 1
    tiers = {"k1": 0.03, "k2": 0.03, "TC": 0.05, "Tv": 0.05, "mu_s": 0.10, "omega_s": 0.15}
    for i, name in enumerate(embcore.ident.IDENTIFIED):
        if name in tiers:
            assert abs(relative[i]) < tiers[name], (name, relative[i])
    # Ts0 is reported, and the least determined: the largest relative bound (above 15 %, "weak",
    # with poorer designs), leading the weakest direction.
    clean = run_experiment(TRUTH, designed_force(design, NOMINAL), noise=SensorNoise(0.0, 0.0, 0.0))
    analysis = identifiability(TRUTH, clean.true_torque)  # the experiment as run
    assert embcore.ident.IDENTIFIED[int(np.argmax(analysis.relative_bound))] == "Ts0"
    assert set(analysis.weak) <= {"Ts0"}
    assert analysis.dominant(1) == ["Ts0"]
    assert np.isfinite(study.mean[3])
    assert study.summary().height == 7 and study.to_polars().height == 140


def test_noise_free_full_order_fit_residuals_are_below_a_fifth_of_the_noise(design: embcore.ident.ExperimentDesign) -> None:
    noise = SensorNoise()
    clean = run_experiment(TRUTH, designed_force(design, NOMINAL), noise=SensorNoise(0.0, 0.0, 0.0))
    fit = _oem(clean)
    model = simulate_identification_model(fit.params, clean.torque, x0=fit.x0, substeps=8).outputs / np.array([1e-4, 1e-2])
    rms = np.sqrt(np.mean((model - clean.measurements) ** 2, axis=0))
    assert rms[0] < 0.2 * noise.force_std and rms[1] < 0.2 * noise.speed_std, rms
    assert fit.at_bound == []


def test_optimal_design_beats_a_ten_kilonewton_step(optimal_study: Study) -> None:
    optimal = optimal_study
    step = _full_order_study(step_force(10e3, 0.3), "10 kN step")
    assert optimal.log_det_covariance() < step.log_det_covariance()
    assert optimal.sum_of_variances() < step.sum_of_variances()


def test_experiments_are_reproducible_and_checked() -> None:
    reference = step_force(5e3, 0.05, delay=0.005)
    a, b = run_experiment(TRUTH, reference, seed=3), run_experiment(TRUTH, reference, seed=3)
    assert np.array_equal(a.measurements, b.measurements) and np.array_equal(a.torque, b.torque)
    c = run_experiment(TRUTH, reference, seed=4)
    assert not np.array_equal(a.torque, c.torque)
    assert a.torque.shape == (50,) and a.measurements.shape == (51, 2)
    assert a.to_polars().height == 51
    # the measured torque is the current loop's mean torque plus the stated noise
    assert abs(np.std(a.torque - a.true_torque) - 0.014) < 0.006
    with pytest.raises(InputError, match="sample_time"):
        run_experiment(TRUTH, reference, sample_time=3e-4)
    with pytest.raises(InputError, match="torque_std"):
        SensorNoise(torque_std=-1.0)
    with pytest.raises(InputError, match="duration"):
        step_force(1e3, 0.0)


def test_logged_experiments_round_trip_and_identify_from_the_cli(
    design: embcore.ident.ExperimentDesign, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import json

    from embcore.cli import main
    from embcore.ident.experiment import experiment_from_log

    reference = designed_force(design, NOMINAL)
    paths, direct = [], []
    for seed in (11, 12):
        path = tmp_path / f"ident-{seed}.mcap"
        experiment = run_experiment(TRUTH, reference, seed=seed, log_path=path)
        again = experiment_from_log(path)
        for name in ("time", "torque", "measurements", "clamp_force_reference", "true_outputs"):
            assert np.array_equal(getattr(experiment, name), getattr(again, name)), name
        paths.append(str(path))
        direct.append(_oem(experiment).p_bar)
    assert main(["identify", *paths, "--json", "--parquet", str(tmp_path / "estimates.parquet")]) == 0
    payload = json.loads(capsys.readouterr().out)
    for estimate, expected in zip(payload["estimates"], direct):
        assert np.allclose([estimate["p_bar"][n] for n in embcore.ident.IDENTIFIED], expected, rtol=1e-12)
    assert len(payload["summary"]) == 7
    assert (tmp_path / "estimates.parquet").stat().st_size > 0
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(b"not an mcap file")
    assert main(["identify", str(broken)]) == 2
    assert main(["identify"]) == 2
