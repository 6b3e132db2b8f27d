"""Prediction-error method (Procedure 4.2, (4.13)–(4.18)).

Minimises the EKF's negative log-likelihood V = ½ Σ εᵀS⁻¹ε + ½ Σ log det S (4.18) over the
normalised parameters p̄, the initial state x0, the torque-noise variance Q and, unless given, the
output-noise variances R = diag(r1, r2). The filter and the exact gradient of V come from the Rust
kernel (:mod:`embcore.ident.ekf`); scipy L-BFGS-B does the bounded minimisation, in coordinates
scaled by the OEM's standard errors (the OEM fit is the starting point, as is usual for PEM).
Standard errors come from the observed information: central differences of the exact gradient.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize  # type: ignore[import-untyped]

from embcore._arrays import as_float_array, as_vector
from embcore.errors import InputError
from embcore.params import Params

from .ekf import run_ekf
from .model import parameter_names, parameter_table, parameter_values, with_parameter_values
from .oem import estimate_oem

if TYPE_CHECKING:
    import polars as pl

__all__ = ["PemResult", "estimate_pem", "estimate_pem_pooled"]

FloatArray = NDArray[np.float64]
_X0_BOUNDS = ((-10.0, 60.0), (-500.0, 500.0))
#: log-variances may move this far (e¹⁴ ≈ 10⁶) from their starting values either way.
_LOG_VARIANCE_RANGE = 14.0


@dataclass(frozen=True)
class PemResult:
    """A prediction-error estimate.

    Attributes
    ----------
    p_bar : ndarray (np,)
        Normalised estimate (relative to ``nominal``), order :attr:`names`.
    standard_error : ndarray (np,)
        Standard errors of p̄ from the observed information at the optimum.
    x0 : ndarray (2,) or (records, 2)
        Estimated (or given) initial state [rad, rad/s]; one row per record when pooled.
    params : Params
        ``nominal`` with the estimate substituted.
    torque_noise_variance : float
        Q [N·m²].
    output_noise_variance : ndarray (2,)
        R = diag(r1, r2) [N², (rad/s)²], estimated or as given.
    cost : float
        V at the optimum (4.18).
    at_bound : list of str
        Parameters that ended on a bound.
    condition_number : float
        Of the observed information (scaled coordinates).
    iterations : int
        L-BFGS-B iterations.
    warnings : list of str
    names : tuple of str
        The identified parameters (:func:`~embcore.ident.parameter_names` of the structure).
    """

    p_bar: FloatArray
    standard_error: FloatArray
    x0: FloatArray
    params: Params
    torque_noise_variance: float
    output_noise_variance: FloatArray
    cost: float
    at_bound: list[str]
    condition_number: float
    iterations: int
    warnings: list[str] = field(default_factory=list)
    names: tuple[str, ...] = ()

    @property
    def torque_noise_std(self) -> float:
        """√Q [N·m]."""
        return float(np.sqrt(self.torque_noise_variance))

    def to_polars(self) -> pl.DataFrame:
        """One row per parameter: normalised estimate, its standard error, the physical value."""
        return parameter_table(self.p_bar, self.standard_error, self.params, self.at_bound)


def estimate_pem(
    torque: ArrayLike,
    measurements: ArrayLike,
    *,
    nominal: Params | None = None,
    x0: ArrayLike = (0.0, 0.0),
    estimate_initial_state: bool = True,
    output_noise_std: ArrayLike | None = None,
    torque_noise_std: float = 0.01,
    estimate_torque_noise: bool = True,
    bounds: tuple[float, float] = (0.1, 10.0),
    sample_time: float = 1e-3,
    substeps: int = 8,
    eps: float = 10.0,
    max_iterations: int = 300,
) -> PemResult:
    """Estimate the friction and stiffness parameters and the torque noise from one experiment.

    The parameters are those of ``nominal``'s structure (any stiffness curve: a table's forces,
    a polynomial's coefficients; with LuGre friction also σ0, σ1, the filter then carrying the
    bristle deflection as a third state).

    From one 0.3 s record Q is barely identifiable (its Cramér–Rao std in log Q is ≈ 1.3 at
    20 N / 1 rad/s sensor noise) and the parameters absorb much of the noise-driven drift, so
    Q̂ often collapses towards 0; estimate Q from repeated experiments with
    :func:`estimate_pem_pooled` and pass it here with ``estimate_torque_noise=False``.

    Parameters
    ----------
    torque : array_like (n,)
        Measured motor torque, held for ``sample_time`` each [N·m].
    measurements : array_like (n + 1, 2)
        Measured [clamp force N, motor speed rad/s] at the n + 1 sample instants.
    nominal : Params, optional
        Table 3.1 by default: the normalisation and the known J, N.
    x0 : array_like (2,)
        Initial state (or its starting guess with ``estimate_initial_state``).
    output_noise_std : array_like (2,), optional
        Known sensor noise [N, rad/s]; None estimates R as well.
    torque_noise_std : float
        Starting guess of √Q [N·m] (its value with ``estimate_torque_noise=False``).
    bounds : (float, float)
        Bounds of every p̄_i.
    substeps, eps
        The identification model, as :func:`~embcore.ident.estimate_oem`.
    """
    return _estimate([(torque, measurements)], nominal, x0, estimate_initial_state, output_noise_std, torque_noise_std,
                     estimate_torque_noise, bounds, sample_time, substeps, eps, max_iterations)  # fmt: skip


def estimate_pem_pooled(
    records: Sequence[tuple[ArrayLike, ArrayLike]],
    *,
    nominal: Params | None = None,
    x0: ArrayLike = (0.0, 0.0),
    estimate_initial_state: bool = False,
    output_noise_std: ArrayLike | None = None,
    torque_noise_std: float = 0.01,
    bounds: tuple[float, float] = (0.1, 10.0),
    sample_time: float = 1e-3,
    substeps: int = 8,
    eps: float = 10.0,
    max_iterations: int = 500,
) -> PemResult:
    """PEM over repeated experiments on one unit: shared p̄, Q (and R), the likelihood summed.

    Each record gets its own parameters in :func:`estimate_pem`, and those nuisance parameters
    absorb part of the torque-noise drift, which biases Q̂ low in every record alike (a
    Neyman–Scott effect that pooling separate fits does not remove). Sharing p̄ across the
    records removes it: on 10 full-order records this gives √Q within 1 % of the injected
    0.014 N·m. ``x0`` (each record's initial state) is known by default, since the experiments
    start at rest at contact; ``estimate_initial_state=True`` estimates one per record (slower).

    Parameters
    ----------
    records : sequence of (torque, measurements)
        As the two first arguments of :func:`estimate_pem`, one pair per experiment.

    Returns
    -------
    PemResult
        ``x0`` has one row per record.
    """
    if len(records) < 1:
        raise InputError("input `records` is empty; allowed one or more (torque, measurements) pairs")
    return _estimate(list(records), nominal, x0, estimate_initial_state, output_noise_std, torque_noise_std, True,
                     bounds, sample_time, substeps, eps, max_iterations)  # fmt: skip


def _estimate(
    records: list[tuple[ArrayLike, ArrayLike]],
    nominal: Params | None,
    x0: ArrayLike,
    estimate_initial_state: bool,
    output_noise_std: ArrayLike | None,
    torque_noise_std: float,
    estimate_torque_noise: bool,
    bounds: tuple[float, float],
    sample_time: float,
    substeps: int,
    eps: float,
    max_iterations: int,
) -> PemResult:
    base = nominal if nominal is not None else Params.nominal()
    names = parameter_names(base)
    k = len(names)
    data = []
    for j, (torque, measurements) in enumerate(records):
        u = as_vector("torque", torque)
        y = as_float_array("measurements", measurements)
        if y.shape != (u.size + 1, 2) or not np.all(np.isfinite(y)):
            raise InputError(f"input `measurements` (record {j}) has shape {y.shape} or non-finite values; allowed ({u.size + 1}, 2) finite [Fcl, ω]")
        data.append((u, y))
    if not (np.isfinite(torque_noise_std) and torque_noise_std > 0):
        raise InputError(f"input `torque_noise_std` = {torque_noise_std}; allowed finite and > 0 [N·m]")
    lo, hi = bounds
    if not (0 < lo < 1 < hi):
        raise InputError(f"input `bounds` = {bounds}; allowed 0 < lower < 1 < upper")
    known_r = None if output_noise_std is None else as_vector("output_noise_std", output_noise_std) ** 2
    if known_r is not None and (known_r.shape != (2,) or np.any(known_r <= 0)):
        raise InputError("input `output_noise_std` must be two positive values [N, rad/s]")
    m = len(data)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        start = estimate_oem(data[0][0], data[0][1], nominal=base, x0=x0, estimate_initial_state=estimate_initial_state,
                             bounds=bounds, sample_time=sample_time, substeps=substeps, eps=eps)  # fmt: skip
    r0 = known_r if known_r is not None else np.diag(start.residual_covariance)
    # θ = [p̄ (k), log Q, log r1, log r2, x0 of each record (2m)]; `estimated` picks the free ones.
    x0_start = np.tile(start.x0 if estimate_initial_state else as_vector("x0", x0), m)
    theta0 = np.concatenate([np.clip(start.p_bar, lo * 1.0001, hi * 0.9999), [np.log(torque_noise_std**2)], np.log(r0), x0_start])
    estimated = np.array([True] * k + [estimate_torque_noise] + [known_r is None] * 2 + [estimate_initial_state] * (2 * m))
    all_scale = np.concatenate([np.maximum(start.standard_error, 1e-4), [1.0, 1.0, 1.0], np.tile([1e-3, 0.1], m)])
    x0_lower = np.tile([b[0] for b in _X0_BOUNDS], m)
    x0_upper = np.tile([b[1] for b in _X0_BOUNDS], m)
    all_lower = np.concatenate([np.full(k, lo), theta0[k:k + 3] - _LOG_VARIANCE_RANGE, x0_lower])
    all_upper = np.concatenate([np.full(k, hi), theta0[k:k + 3] + _LOG_VARIANCE_RANGE, x0_upper])

    def cost_and_gradient(theta: FloatArray) -> tuple[float, FloatArray]:
        total, gradient = 0.0, np.zeros(theta.size)
        for j, (u, y) in enumerate(data):
            first = k + 3 + 2 * j
            run = run_ekf(base, u, y, p_bar=theta[:k], nominal=base, x0=theta[first : first + 2],
                          torque_noise_variance=float(np.exp(theta[k])), output_noise_variance=np.exp(theta[k + 1:k + 3]),
                          sample_time=sample_time, substeps=substeps, eps=eps)  # fmt: skip
            assert run.gradient is not None
            g = np.asarray(run.gradient)  # order: p̄, x0, log Q, log r1, log r2
            total += float(run.cost)
            gradient[:k] += g[:k]
            gradient[k:k + 3] += g[k + 2:k + 5]
            gradient[first : first + 2] = g[k:k + 2]
        return total, gradient

    def solve(theta_start: FloatArray, free: NDArray[np.bool_]) -> tuple[FloatArray, Any]:
        scale, origin = all_scale[free], theta_start[free]

        def full(z: FloatArray) -> FloatArray:
            theta = theta_start.copy()
            theta[free] = origin + z * scale
            return theta

        def evaluate(z: FloatArray) -> tuple[float, FloatArray]:
            try:
                value, gradient = cost_and_gradient(full(z))
            except (InputError, ArithmeticError, ValueError):
                return 1e300, np.zeros(z.size)
            return value, gradient[free] * scale

        fit = minimize(evaluate, np.zeros(origin.size), jac=True, method="L-BFGS-B",
                       bounds=list(zip((all_lower[free] - origin) / scale, (all_upper[free] - origin) / scale)),
                       options={"maxiter": max_iterations, "ftol": 1e-13, "gtol": 1e-7})  # fmt: skip
        fit.evaluate = evaluate
        return full(fit.x), fit

    theta, fit = solve(theta0, estimated)
    scale = all_scale[estimated]
    information = _observed_information(lambda z: fit.evaluate(z)[1], fit.x)
    notes: list[str] = []
    eig = np.linalg.eigvalsh(information)
    condition = float(eig.max() / max(eig.min(), 1e-300)) if eig.max() > 0 else float("inf")
    if eig.min() <= 0 or condition > 1e12:
        notes.append(f"observed information is ill-conditioned or indefinite (condition number {condition:.2e})")
    covariance = np.linalg.pinv(information) * np.outer(scale, scale)
    standard_error = np.sqrt(np.maximum(np.diag(covariance)[:k], 0.0))
    at_bound = [n for n, v in zip(names, theta[:k]) if v <= lo * 1.001 or v >= hi * 0.999]
    if at_bound:
        notes.append("estimate at a bound: " + ", ".join(at_bound))
    if estimate_torque_noise and theta[k] <= all_lower[k] + 1e-6:
        notes.append("torque-noise variance Q at its lower bound: not identifiable from these data")
    if not fit.success:
        notes.append(f"L-BFGS-B stopped: {fit.message}")
    for note in notes:
        warnings.warn(note, RuntimeWarning, stacklevel=3)
    try:
        params = with_parameter_values(base, theta[:k] * parameter_values(base))
    except ValueError as error:
        notes.append(f"estimated parameters are not a valid parameter set: {error}")
        params = base
    initial = theta[k + 3:].reshape(m, 2)
    return PemResult(theta[:k].copy(), standard_error, initial[0].copy() if m == 1 else initial.copy(), params,
                     float(np.exp(theta[k])), np.exp(theta[k + 1:k + 3]), float(fit.fun), at_bound, condition, int(fit.nit), notes,
                     names)  # fmt: skip


def _observed_information(gradient: object, z: FloatArray, step: float = 1e-3) -> FloatArray:
    """Symmetrised central-difference Jacobian of the exact gradient (the Hessian of V)."""
    assert callable(gradient)
    columns = []
    for i in range(z.size):
        e = np.zeros(z.size)
        e[i] = step
        columns.append((gradient(z + e) - gradient(z - e)) / (2 * step))
    h = np.array(columns)
    return np.asarray(0.5 * (h + h.T), dtype=np.float64)
