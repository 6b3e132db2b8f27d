"""The extended Kalman filter of the prediction-error method (Procedure 4.2, (4.13)–(4.18)).

The filter runs on the identification model of :mod:`embcore.ident.model` (backward Euler,
``substeps`` per sample, the map the output-error method uses), in the Rust core. The measured
torque u_k is the true torque plus noise v_k ~ N(0, Q) [N·m²]; the noise enters the discrete map
x_{k+1} = fd(x_k, u_k + v_k) through Γ = ∂fd/∂u. The outputs are measured with noise of
covariance R = diag(r1, r2), here given in physical units [N², (rad/s)²] and scaled to h̄ = [Fcl/10⁴,
ω/10²] (4.9) inside. At sample 0 the prior is x0 with covariance P0; the Joseph form keeps the
filtered covariances symmetric positive semi-definite. The PEM cost is

    V = ½ Σ_k ε_kᵀ S_k⁻¹ ε_k + ½ Σ_k log det S_k        (4.18)

over the n + 1 innovations ε_k of the scaled outputs, and its exact gradient (forward-mode
automatic differentiation through the filter and the implicit steps) is with respect to
θ = [p̄ (np), x0 (2), log Q, log r1, log r2], see :func:`gradient_order` (:data:`GRADIENT_ORDER` for
the thesis' structure). Any model structure: with LuGre friction the filter carries the bristle
deflection z as a third state (prior z = 0 with zero variance; not measured, and not among the
recorded filtered states, which are [θ, ω]). Since log r of the scaled
and of the physical variance differ by a constant, the last two entries are the same in either
unit. :func:`ekf_cost` is the cost alone, the fast path for line searches.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore._arrays import as_float_array, as_vector
from embcore.errors import InputError
from embcore.params import Params

from .model import IDENTIFIED, model_inputs, parameter_names

__all__ = ["GRADIENT_ORDER", "EkfRun", "ekf_cost", "gradient_order", "run_ekf"]

FloatArray = NDArray[np.float64]
_SCALE = np.array([1e-4, 1e-2])

_NOISE_ORDER = ("motor_angle_0", "motor_speed_0", "log_torque_noise_variance", "log_force_noise_variance", "log_speed_noise_variance")

#: The coordinates θ of :attr:`EkfRun.gradient` for the thesis' structure: p̄ (order
#: :data:`IDENTIFIED`), the initial state [rad, rad/s], the logs of Q and of the two
#: output-noise variances.
GRADIENT_ORDER = (*IDENTIFIED, *_NOISE_ORDER)


def gradient_order(params: Params) -> tuple[str, ...]:
    """The coordinates θ of :attr:`EkfRun.gradient` for ``params``' model structure."""
    return (*parameter_names(params), *_NOISE_ORDER)


@dataclass(frozen=True)
class EkfRun:
    """One pass of the filter over n + 1 samples (outputs in the scaled units of (4.9)).

    Attributes
    ----------
    predictions : ndarray, shape (n + 1, 2)
        One-step predictions ŷ_k = h̄(x_k⁻) = [Fcl/10⁴, ω/10²].
    innovations : ndarray, shape (n + 1, 2)
        ε_k = y_k − ŷ_k, scaled.
    innovation_covariances : ndarray, shape (n + 1, 2, 2)
        S_k = C P⁻ Cᵀ + R (4.15), scaled.
    filtered_states : ndarray, shape (n + 1, 2)
        x_k⁺ = [θ rad, ω rad/s] (4.16).
    filtered_covariances : ndarray, shape (n + 1, 2, 2)
        P_k⁺ [rad², rad²/s, rad²/s²].
    cost : float
        The PEM cost V (4.18).
    gradient : ndarray, shape (np + 5,), or None
        ∂V/∂θ in the order of :func:`gradient_order` (None unless asked for).
    """

    predictions: FloatArray
    innovations: FloatArray
    innovation_covariances: FloatArray
    filtered_states: FloatArray
    filtered_covariances: FloatArray
    cost: float
    gradient: FloatArray | None

    @property
    def normalised_innovations(self) -> FloatArray:
        """ε_kᵀ S_k⁻¹ ε_k per sample (χ² with 2 degrees of freedom for a consistent filter)."""
        weighted = np.linalg.solve(self.innovation_covariances, self.innovations[:, :, None])[:, :, 0]
        return np.asarray(np.einsum("ko,ko->k", self.innovations, weighted), dtype=np.float64)

    @property
    def predicted_measurements(self) -> FloatArray:
        """The predictions in physical units [N, rad/s]."""
        return np.asarray(self.predictions / _SCALE, dtype=np.float64)


@dataclass(frozen=True)
class _CoreArguments:
    params: Params
    p_bar: list[float]
    p_nom: list[float]
    x0: list[float]
    p0: list[list[float]]
    q: float
    r: list[float]
    torque: FloatArray
    measurements_scaled: FloatArray


def _positive_pair(name: str, value: ArrayLike) -> FloatArray:
    pair = as_vector(name, value)
    if pair.shape != (2,) or not np.all(np.isfinite(pair)) or np.any(pair <= 0):
        raise InputError(f"input `{name}` = {pair.tolist()}; allowed two finite values > 0 [force N, speed rad/s]")
    return pair


def _arguments(
    params: Params,
    torque: ArrayLike,
    measurements: ArrayLike,
    p_bar: ArrayLike | None,
    nominal: Params | None,
    x0: ArrayLike,
    initial_covariance: ArrayLike,
    torque_noise_variance: float,
    output_noise_std: ArrayLike | None,
    output_noise_variance: ArrayLike | None,
    eps: float,
) -> _CoreArguments:
    """Validate the inputs (errors name the argument) and turn them into the core's arguments."""
    base, bar, p_nom, start = model_inputs(params, p_bar, nominal, x0, eps)
    p0 = as_float_array("initial_covariance", initial_covariance)
    if p0.shape != (2, 2):
        raise InputError(f"input `initial_covariance` has shape {p0.shape}; allowed (2, 2)")
    if not np.all(np.isfinite(p0)):
        raise InputError("input `initial_covariance` holds NaN or inf")
    if abs(p0[0, 1] - p0[1, 0]) > 1e-12 * np.max(np.abs(p0)):
        raise InputError(f"input `initial_covariance` = {p0.tolist()} is not symmetric")
    if p0[0, 0] < 0 or p0[1, 1] < 0 or p0[0, 1] * p0[1, 0] > p0[0, 0] * p0[1, 1] * (1 + 1e-12):
        raise InputError(f"input `initial_covariance` = {p0.tolist()} is not positive semi-definite")
    q = float(torque_noise_variance)
    if not (np.isfinite(q) and q > 0):
        raise InputError(f"input `torque_noise_variance` = {q}; allowed finite and > 0 [N·m²]")
    if (output_noise_std is None) == (output_noise_variance is None):
        raise InputError("give exactly one of `output_noise_std` [N, rad/s] and `output_noise_variance` [N², (rad/s)²]")
    if output_noise_std is not None:
        variance = _positive_pair("output_noise_std", output_noise_std) ** 2
    else:
        variance = _positive_pair("output_noise_variance", output_noise_variance if output_noise_variance is not None else ())
    r = variance * _SCALE**2
    u = as_vector("torque", torque)
    if not np.all(np.isfinite(u)):
        raise InputError("input `torque` holds NaN or inf")
    y = as_float_array("measurements", measurements)
    if y.shape != (u.size + 1, 2):
        raise InputError(f"input `measurements` has shape {y.shape}; allowed ({u.size + 1}, 2): n + 1 samples of [Fcl N, ω rad/s]")
    if not np.all(np.isfinite(y)):
        raise InputError("input `measurements` holds NaN or inf")
    target = np.ascontiguousarray(y * _SCALE)
    return _CoreArguments(base, bar.tolist(), p_nom, start.tolist(), p0.tolist(), q, r.tolist(), u, target)


def run_ekf(
    params: Params,
    torque: ArrayLike,
    measurements: ArrayLike,
    *,
    p_bar: ArrayLike | None = None,
    nominal: Params | None = None,
    x0: ArrayLike = (0.0, 0.0),
    initial_covariance: ArrayLike = ((0.0, 0.0), (0.0, 0.0)),
    torque_noise_variance: float,
    output_noise_std: ArrayLike | None = None,
    output_noise_variance: ArrayLike | None = None,
    sample_time: float = 1e-3,
    substeps: int = 4,
    eps: float = 10.0,
    gradient: bool = True,
) -> EkfRun:
    """Run the extended Kalman filter of the PEM over one experiment.

    Parameters
    ----------
    params : Params
        Supplies J, N, Tm_max and the parameters not identified (and p̄ when ``p_bar`` is None).
    torque : array_like, shape (n,)
        Measured motor torque, held for ``sample_time`` each [N·m] (limited to ±Tm_max like the
        model of the output-error method; the noise enters after the limit).
    measurements : array_like, shape (n + 1, 2)
        Measured [clamp force N, motor speed rad/s] at the n + 1 sample instants.
    p_bar : array_like, shape (np,), optional
        Normalised parameters; default: those of ``params`` relative to ``nominal``.
    nominal : Params, optional
        The normalisation p_nom, of ``params``' structure (default
        :func:`~embcore.ident.default_nominal`: Table 3.1 for the thesis' structure).
    x0 : array_like, shape (2,)
        Prior state at sample 0 [rad, rad/s].
    initial_covariance : array_like, shape (2, 2)
        P0, the covariance of the prior [rad², rad²/s, rad²/s²], symmetric positive
        semi-definite. The default 0 takes x0 as known (a PEM then estimates it).
    torque_noise_variance : float
        Q, the variance of the torque noise [N·m²] (the thesis' estimate: 2.0154e-4).
    output_noise_std, output_noise_variance : array_like, shape (2,)
        The output noise as standard deviations [N, rad/s] or variances [N², (rad/s)²]; give one.
    sample_time : float
        [s].
    substeps : int
        Backward-Euler substeps per sample.
    eps : float
        tanh slope of the identification model's smooth friction [s/rad] (docs/modelling/readings.md#identification-model uses 10);
        unused with LuGre friction, whose bristles need no smoothing.
    gradient : bool
        Also compute ∂V/∂θ (about 3–4× the time of the filter alone).

    Returns
    -------
    EkfRun
    """
    a = _arguments(params, torque, measurements, p_bar, nominal, x0, initial_covariance,
                   torque_noise_variance, output_noise_std, output_noise_variance, eps)  # fmt: skip
    predictions, innovations, covariances, states, state_covariances, cost, grad = _core.ident_ekf(
        a.params, a.p_bar, a.p_nom, a.x0, a.p0, a.q, a.r, a.torque, a.measurements_scaled, sample_time, substeps, gradient
    )
    return EkfRun(predictions, innovations, covariances, states, state_covariances, cost, grad)


def ekf_cost(
    params: Params,
    torque: ArrayLike,
    measurements: ArrayLike,
    *,
    p_bar: ArrayLike | None = None,
    nominal: Params | None = None,
    x0: ArrayLike = (0.0, 0.0),
    initial_covariance: ArrayLike = ((0.0, 0.0), (0.0, 0.0)),
    torque_noise_variance: float,
    output_noise_std: ArrayLike | None = None,
    output_noise_variance: ArrayLike | None = None,
    sample_time: float = 1e-3,
    substeps: int = 4,
    eps: float = 10.0,
) -> float:
    """The PEM cost V (4.18) alone, without recording the trajectory (for line searches).

    Arguments as :func:`run_ekf`.
    """
    a = _arguments(params, torque, measurements, p_bar, nominal, x0, initial_covariance,
                   torque_noise_variance, output_noise_std, output_noise_variance, eps)  # fmt: skip
    return _core.ident_ekf_cost(
        a.params, a.p_bar, a.p_nom, a.x0, a.p0, a.q, a.r, a.torque, a.measurements_scaled, sample_time, substeps
    )
