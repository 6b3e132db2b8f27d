"""The EKF of the prediction-error method: consistency on data from its own model, the cost's
minimum at the true torque-noise variance, the exact gradient, the open-loop limit, bad inputs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import embcore
from embcore import _core
from embcore.errors import InputError
from embcore.ident import simulate_identification_model
from embcore.ident.ekf import GRADIENT_ORDER, ekf_cost, run_ekf

TRUTH = embcore.Params.optimised()
# Within ±2.9 N·m so that torque + noise never reaches the ±3 N·m limit.
TORQUE = np.repeat([2.9, 1.0, -1.0, 0.5, -2.9, 0.8, 0.2, -0.5, 2.0, -2.0, 0.0, 1.5, -1.5, 0.3, -2.9], 20)
TORQUE_NOISE = 0.014  # N·m (docs/modelling/readings.md#sensor-noise-of-the-experiments)
OUTPUT_NOISE = np.array([20.0, 1.0])  # N, rad/s
SCALE = np.array([1e-4, 1e-2])
Q = TORQUE_NOISE**2


def _experiment(seed: int) -> np.ndarray:
    """Data from the identification model itself: the true torque is the measured one plus noise
    (the filter is given the measured one), and the outputs are measured with noise."""
    rng = np.random.default_rng(seed)
    true_torque = TORQUE + TORQUE_NOISE * rng.standard_normal(TORQUE.size)
    outputs = simulate_identification_model(TRUTH, true_torque).outputs / SCALE
    return np.asarray(outputs + OUTPUT_NOISE * rng.standard_normal(outputs.shape))


EXPERIMENTS = [_experiment(seed) for seed in range(20)]


def test_normalised_innovations_are_chi_squared_with_two_degrees_of_freedom() -> None:
    # 20 seeds × 301 samples. For a consistent filter εᵀS⁻¹ε ~ χ²(2): mean 2, std 2. The per-seed
    # means scatter by ≈ 0.115 (measured over 100 seeds; the innovations are close to white), so the
    # 20-seed mean has a standard error ≈ 0.026; the gate ±0.12 is ≈ 4.5 of them.
    runs = [run_ekf(TRUTH, TORQUE, y, torque_noise_variance=Q, output_noise_std=OUTPUT_NOISE, gradient=False) for y in EXPERIMENTS]
    statistic = np.concatenate([r.normalised_innovations for r in runs])
    assert statistic.size == 20 * (TORQUE.size + 1)
    assert abs(statistic.mean() - 2.0) < 0.12, statistic.mean()
    assert abs(statistic.std() - 2.0) < 0.3, statistic.std()
    # The check has power: a filter that overstates the output noise twofold in std is caught.
    wrong = [run_ekf(TRUTH, TORQUE, y, torque_noise_variance=Q, output_noise_std=2 * OUTPUT_NOISE, gradient=False) for y in EXPERIMENTS[:5]]
    assert np.concatenate([r.normalised_innovations for r in wrong]).mean() < 1.0


def test_cost_is_lowest_at_the_true_torque_noise_variance() -> None:
    # Over 100 seeds V(Q/10) − V(Q) = 7.6 ± 11.4 and V(10·Q) − V(Q) = 5.9 ± 2.3 (mean ± std per
    # seed): the 20-seed means sit ≈ 3 and ≈ 11 standard errors above zero.
    def cost(y: np.ndarray, factor: float) -> float:
        return ekf_cost(TRUTH, TORQUE, y, torque_noise_variance=Q * factor, output_noise_std=OUTPUT_NOISE)

    at_truth = np.array([cost(y, 1.0) for y in EXPERIMENTS])
    smaller = np.array([cost(y, 0.1) for y in EXPERIMENTS])
    larger = np.array([cost(y, 10.0) for y in EXPERIMENTS])
    assert np.mean(smaller - at_truth) > 0
    assert np.mean(larger - at_truth) > 0


def test_cost_only_path_and_result_shapes() -> None:
    y = EXPERIMENTS[0]
    n = TORQUE.size
    run = run_ekf(TRUTH, TORQUE, y, torque_noise_variance=Q, output_noise_variance=OUTPUT_NOISE**2)
    assert run.predictions.shape == run.innovations.shape == run.filtered_states.shape == (n + 1, 2)
    assert run.innovation_covariances.shape == run.filtered_covariances.shape == (n + 1, 2, 2)
    assert run.gradient is not None and run.gradient.shape == (len(GRADIENT_ORDER),) == (12,)
    plain = run_ekf(TRUTH, TORQUE, y, torque_noise_variance=Q, output_noise_std=OUTPUT_NOISE, gradient=False)
    assert plain.gradient is None
    only = ekf_cost(TRUTH, TORQUE, y, torque_noise_variance=Q, output_noise_std=OUTPUT_NOISE)
    assert only == plain.cost
    assert abs(run.cost - only) <= 1e-12 * abs(only)
    np.testing.assert_allclose(run.innovations, y * SCALE - run.predictions, rtol=0, atol=1e-15)
    np.testing.assert_allclose(run.predicted_measurements, run.predictions / SCALE)


def test_without_process_noise_the_predictions_are_the_open_loop_model() -> None:
    p_bar = np.array([1.1, 0.95, 1.6, 0.9, 2.4, 1.2, 0.4])
    run = run_ekf(TRUTH, TORQUE, EXPERIMENTS[1], p_bar=p_bar, x0=(-0.3, 2.0), torque_noise_variance=1e-30,
                  output_noise_std=OUTPUT_NOISE, gradient=False)  # fmt: skip
    open_loop = simulate_identification_model(TRUTH, TORQUE, p_bar=p_bar, x0=(-0.3, 2.0)).outputs
    np.testing.assert_allclose(run.predictions, open_loop, rtol=0, atol=1e-12)


@settings(max_examples=20, deadline=None)
@given(
    log_q=st.floats(-2.0, 2.0),
    log_r=st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)),
    index=st.integers(0, 6),
    scale=st.floats(0.9, 1.1),
)
def test_gradient_matches_central_differences(log_q: float, log_r: tuple[float, float], index: int, scale: float) -> None:
    # One parameter p̄_i and the three log-variances, against fourth-order central differences of
    # the cost; gate 1e-6 relative with a floor of 1e-9 of the largest entry (see the Rust test).
    p_bar = np.array([getattr(TRUTH, n) / getattr(embcore.Params.nominal(), n) for n in GRADIENT_ORDER[:7]])
    p_bar[index] *= scale
    y = EXPERIMENTS[2]
    base = {"p_bar": p_bar, "x0": (0.01, 0.5), "initial_covariance": np.diag([1e-3, 1e-1])}
    theta = np.concatenate([p_bar, [0.01, 0.5], [np.log(Q) + log_q], np.log(OUTPUT_NOISE**2) + np.array(log_r)])

    def cost(t: np.ndarray) -> float:
        return ekf_cost(TRUTH, TORQUE, y, p_bar=t[:7], x0=t[7:9], initial_covariance=base["initial_covariance"],
                        torque_noise_variance=float(np.exp(t[9])), output_noise_variance=np.exp(t[10:]))  # fmt: skip

    run = run_ekf(TRUTH, TORQUE, y, p_bar=theta[:7], x0=theta[7:9], initial_covariance=base["initial_covariance"],
                  torque_noise_variance=float(np.exp(theta[9])), output_noise_variance=np.exp(theta[10:]))  # fmt: skip
    assert run.gradient is not None
    largest = np.max(np.abs(run.gradient))
    for i, step in [(index, 3e-6 if index < 2 else 1e-5), (9, 1e-4), (10, 1e-4), (11, 1e-4)]:
        def at(s: float, i: int = i, step: float = step) -> float:
            t = theta.copy()
            t[i] += s * step
            return cost(t)

        def central(h: float) -> float:
            return (8 * (at(h) - at(-h)) - (at(2 * h) - at(-2 * h))) / (12 * h * step)

        fd, fd_half = central(1.0), central(0.5)
        # The differences' own error estimate (step vs half step) joins the gate: the model is only
        # C¹ at contact (θ = 0), where a stencil that straddles it loses the fourth order.
        gate = 1e-6 * abs(run.gradient[i]) + 1e-9 * largest + 2 * abs(fd - fd_half)
        assert abs(fd - run.gradient[i]) <= gate, (GRADIENT_ORDER[i], fd, run.gradient[i])


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"torque_noise_variance": 0.0}, "torque_noise_variance"),
        ({"torque_noise_variance": float("nan")}, "torque_noise_variance"),
        ({"output_noise_std": [20.0, -1.0]}, "output_noise_std"),
        ({"output_noise_std": [20.0]}, "output_noise_std"),
        ({"output_noise_std": None, "output_noise_variance": [np.inf, 1.0]}, "output_noise_variance"),
        ({"output_noise_variance": [400.0, 1.0]}, "exactly one"),
        ({"output_noise_std": None}, "exactly one"),
        ({"initial_covariance": [[1.0, 0.5], [0.4, 1.0]]}, "initial_covariance"),
        ({"initial_covariance": [[1.0, 2.0], [2.0, 1.0]]}, "initial_covariance"),
        ({"initial_covariance": [[-1.0, 0.0], [0.0, 1.0]]}, "initial_covariance"),
        ({"initial_covariance": [[np.nan, 0.0], [0.0, 1.0]]}, "initial_covariance"),
        ({"initial_covariance": [1.0, 1.0]}, "initial_covariance"),
        ({"p_bar": [1.0] * 6}, "p_bar"),
        ({"p_bar": [1.0] * 6 + [np.nan]}, "p_bar"),
        ({"x0": [0.0, np.inf]}, "x0"),
        ({"x0": [0.0]}, "x0"),
        ({"measurements": EXPERIMENTS[0][1:]}, "measurements"),
        ({"measurements": np.where(np.arange(301)[:, None] == 7, np.nan, EXPERIMENTS[0])}, "measurements"),
        ({"torque": np.where(np.arange(300) == 3, np.inf, TORQUE)}, "torque"),
        ({"substeps": 0}, "substeps"),
        ({"sample_time": -1e-3}, "sample_time"),
    ],
)
def test_bad_inputs_name_the_argument(changes: dict[str, object], name: str) -> None:
    arguments: dict[str, object] = {"torque": TORQUE, "measurements": EXPERIMENTS[0], "torque_noise_variance": Q,
                                    "output_noise_std": OUTPUT_NOISE}  # fmt: skip
    arguments.update(changes)
    torque, measurements = arguments.pop("torque"), arguments.pop("measurements")
    with pytest.raises(InputError, match=name):
        run_ekf(TRUTH, torque, measurements, **arguments)  # type: ignore[arg-type]
    with pytest.raises(InputError, match=name):
        ekf_cost(TRUTH, torque, measurements, **arguments)  # type: ignore[arg-type]


def test_core_rejects_bad_inputs_itself() -> None:
    nominal = embcore.Params.nominal()
    p_nom = [getattr(nominal, n) for n in GRADIENT_ORDER[:7]]
    good = {"params": TRUTH.replace(eps=10.0), "p_bar": [1.0] * 7, "p_nom": p_nom, "x0": [0.0, 0.0],
            "p0": [[0.0, 0.0], [0.0, 0.0]], "q": Q, "r": [4e-6, 1e-4], "torque": TORQUE,
            "measurements_scaled": np.ascontiguousarray(EXPERIMENTS[0] * SCALE)}  # fmt: skip
    for changes, name in [
        ({"q": -1.0}, "q"),
        ({"r": [0.0, 1e-4]}, "r"),
        ({"p0": [[1.0, 0.0], [0.0, -1.0]]}, "p0"),
        ({"measurements_scaled": np.zeros((300, 2))}, "measurements"),
        ({"measurements_scaled": np.zeros((301, 3))}, "measurements_scaled"),
        ({"p_bar": [1.0] * 6 + [-1.0]}, "omega_s"),
    ]:
        with pytest.raises(embcore.errors.EmbcoreError, match=name):
            _core.ident_ekf(**{**good, **changes})  # type: ignore[arg-type]
        with pytest.raises(embcore.errors.EmbcoreError, match=name):
            _core.ident_ekf_cost(**{**good, **changes})  # type: ignore[arg-type]
