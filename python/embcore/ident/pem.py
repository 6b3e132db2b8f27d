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
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize  # type: ignore[import-untyped]

from embcore._arrays import as_float_array, as_vector
from embcore.errors import InputError
from embcore.params import Params

from .ekf import run_ekf
from .model import IDENTIFIED
from .oem import estimate_oem

if TYPE_CHECKING:
    import polars as pl

__all__ = ["PemResult", "estimate_pem"]

FloatArray = NDArray[np.float64]
_X0_BOUNDS = ((-10.0, 60.0), (-500.0, 500.0))
#: log-variances may move this far (e¹⁴ ≈ 10⁶) from their starting values either way.
_LOG_VARIANCE_RANGE = 14.0


@dataclass(frozen=True)
class PemResult:
    """A prediction-error estimate.

    Attributes
    ----------
    p_bar : ndarray (7,)
        Normalised estimate (relative to ``nominal``), order :data:`IDENTIFIED`.
    standard_error : ndarray (7,)
        Standard errors of p̄ from the observed information at the optimum.
    x0 : ndarray (2,)
        Estimated initial state [rad, rad/s].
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

    @property
    def torque_noise_std(self) -> float:
        """√Q [N·m]."""
        return float(np.sqrt(self.torque_noise_variance))

    def to_polars(self) -> pl.DataFrame:
        """One row per parameter: normalised estimate, its standard error, the physical value."""
        import polars as pl

        return pl.DataFrame({
            "parameter": list(IDENTIFIED),
            "p_bar": self.p_bar,
            "standard_error": self.standard_error,
            "value": [getattr(self.params, n) for n in IDENTIFIED],
            "at_bound": [n in self.at_bound for n in IDENTIFIED],
        })  # fmt: skip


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
    base = nominal if nominal is not None else Params.nominal()
    u = as_vector("torque", torque)
    y = as_float_array("measurements", measurements)
    if y.shape != (u.size + 1, 2) or not np.all(np.isfinite(y)):
        raise InputError(f"input `measurements` has shape {y.shape} or non-finite values; allowed ({u.size + 1}, 2) finite [Fcl, ω]")
    if not (np.isfinite(torque_noise_std) and torque_noise_std > 0):
        raise InputError(f"input `torque_noise_std` = {torque_noise_std}; allowed finite and > 0 [N·m]")
    lo, hi = bounds
    if not (0 < lo < 1 < hi):
        raise InputError(f"input `bounds` = {bounds}; allowed 0 < lower < 1 < upper")
    known_r = None if output_noise_std is None else as_vector("output_noise_std", output_noise_std) ** 2
    if known_r is not None and (known_r.shape != (2,) or np.any(known_r <= 0)):
        raise InputError("input `output_noise_std` must be two positive values [N, rad/s]")

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        start = estimate_oem(u, y, nominal=base, x0=x0, estimate_initial_state=estimate_initial_state, bounds=bounds,
                             sample_time=sample_time, substeps=substeps, eps=eps)  # fmt: skip
    r0 = known_r if known_r is not None else np.diag(start.residual_covariance)
    # θ = [p̄ (7), x0 (2), log Q, log r1, log r2]; `free` picks the estimated entries.
    theta0 = np.concatenate([np.clip(start.p_bar, lo * 1.0001, hi * 0.9999), start.x0, [np.log(torque_noise_std**2)], np.log(r0)])
    estimated = np.array([True] * 7 + [estimate_initial_state] * 2 + [estimate_torque_noise] + [known_r is None] * 2)
    all_scale = np.concatenate([np.maximum(start.standard_error, 1e-4), [1e-3, 0.1], [1.0, 1.0, 1.0]])
    all_lower = np.concatenate([np.full(7, lo), [b[0] for b in _X0_BOUNDS], theta0[9:] - _LOG_VARIANCE_RANGE])
    all_upper = np.concatenate([np.full(7, hi), [b[1] for b in _X0_BOUNDS], theta0[9:] + _LOG_VARIANCE_RANGE])

    def solve(theta_start: FloatArray, free: NDArray[np.bool_]) -> tuple[FloatArray, object]:
        scale, origin = all_scale[free], theta_start[free]

        def full(z: FloatArray) -> FloatArray:
            theta = theta_start.copy()
            theta[free] = origin + z * scale
            return theta

        def evaluate(z: FloatArray) -> tuple[float, FloatArray]:
            theta = full(z)
            try:
                run = run_ekf(base, u, y, p_bar=theta[:7], nominal=base, x0=theta[7:9], torque_noise_variance=float(np.exp(theta[9])),
                              output_noise_variance=np.exp(theta[10:12]), sample_time=sample_time, substeps=substeps, eps=eps)  # fmt: skip
            except (InputError, ArithmeticError, ValueError):
                return 1e300, np.zeros(z.size)
            assert run.gradient is not None
            return float(run.cost), np.asarray(run.gradient)[free] * scale

        fit = minimize(evaluate, np.zeros(origin.size), jac=True, method="L-BFGS-B",
                       bounds=list(zip((all_lower[free] - origin) / scale, (all_upper[free] - origin) / scale)),
                       options={"maxiter": max_iterations, "ftol": 1e-13, "gtol": 1e-7})  # fmt: skip
        fit.evaluate = evaluate
        return full(fit.x), fit

    # Stage 1 holds Q at its guess: from the OEM point V falls as Q → 0 (the parameters have
    # absorbed the torque noise of this record), a local minimum on the bound; with Q held, the
    # parameters first move to where the filter explains that noise. Stage 2 frees everything.
    held = estimated.copy()
    held[9] = False
    theta, _ = solve(theta0, held)
    theta, fit = solve(theta, estimated)
    free, scale = estimated, all_scale[estimated]
    information = _observed_information(lambda z: fit.evaluate(z)[1], fit.x)
    notes: list[str] = []
    eig = np.linalg.eigvalsh(information)
    condition = float(eig.max() / max(eig.min(), 1e-300)) if eig.max() > 0 else float("inf")
    if eig.min() <= 0 or condition > 1e12:
        notes.append(f"observed information is ill-conditioned or indefinite (condition number {condition:.2e})")
    covariance = np.linalg.pinv(information) * np.outer(scale, scale)
    standard_error = np.sqrt(np.maximum(np.diag(covariance)[:7], 0.0))
    at_bound = [n for n, v in zip(IDENTIFIED, theta[:7]) if v <= lo * 1.001 or v >= hi * 0.999]
    if at_bound:
        notes.append("estimate at a bound: " + ", ".join(at_bound))
    if not fit.success:
        notes.append(f"L-BFGS-B stopped: {fit.message}")
    for note in notes:
        warnings.warn(note, RuntimeWarning, stacklevel=2)
    values = {n: float(theta[i] * getattr(base, n)) for i, n in enumerate(IDENTIFIED)}
    try:
        params = base.replace(**values)
    except ValueError as error:
        notes.append(f"estimated parameters are not a valid parameter set: {error}")
        params = base
    r = np.exp(theta[10:12])
    return PemResult(theta[:7].copy(), standard_error, theta[7:9].copy(), params, float(np.exp(theta[9])), r, float(fit.fun),
                     at_bound, condition, int(fit.nit), notes)  # fmt: skip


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
