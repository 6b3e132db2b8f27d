"""Output-error method (Procedure 4.1, (4.12)).

Minimises ½ Σ_k r_kᵀ R⁻¹ r_k + (n/2)·log det R over the normalised parameters p̄ and the initial
state x0, with r = h̄(measured) − h̄(model) and R = (1/n) Σ r rᵀ. R is eliminated by relaxation
(Maine & Iliff): fix R, solve the weighted least-squares problem (scipy ``least_squares``, trust
region with bounds, the exact Jacobian from the Rust sensitivities), update R from the residuals,
until the cost stops changing. Standard errors are the Cramér–Rao bounds (JᵀR⁻¹J)⁻¹ at the
estimate.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares  # type: ignore[import-untyped]
from threadpoolctl import threadpool_limits  # type: ignore[import-untyped]

from embcore._arrays import as_float_array, as_vector
from embcore.errors import InputError, IntegrationError
from embcore.params import Params

from .model import WEAK_RELATIVE_BOUND, parameter_names, parameter_values, parameter_table, simulate_identification_model, with_parameter_values

if TYPE_CHECKING:
    import polars as pl

__all__ = ["OemResult", "estimate_oem", "estimate_oem_pooled"]

FloatArray = NDArray[np.float64]
_SCALE = np.array([1e-4, 1e-2])


@dataclass(frozen=True)
class OemResult:
    """An output-error estimate.

    Attributes
    ----------
    p_bar : ndarray (np,)
        Normalised estimate (relative to ``nominal``), order :attr:`names`.
    standard_error : ndarray (np,)
        Cramér–Rao standard errors of p̄ at the estimate.
    x0 : ndarray (2,) or (records, 2)
        Estimated initial state [rad, rad/s]; one row per record when pooled.
    params : Params
        ``nominal`` with the estimate substituted.
    residual_covariance : ndarray (2, 2)
        R of the scaled outputs at the estimate.
    at_bound : list of str
        Parameters that ended on a bound.
    condition_number : float
        Of the Fisher information at the estimate (large: ill-conditioned).
    iterations : int
        Relaxation iterations.
    warnings : list of str
    names : tuple of str
        The identified parameters (:func:`~embcore.ident.parameter_names` of the structure).
    cost : float
        (n/2)·log det R at the estimate (the OEM criterion with R eliminated).
    samples : int
        Samples fitted (n + 1 per record).
    """

    p_bar: FloatArray
    standard_error: FloatArray
    x0: FloatArray
    params: Params
    residual_covariance: FloatArray
    at_bound: list[str]
    condition_number: float
    iterations: int
    warnings: list[str] = field(default_factory=list)
    names: tuple[str, ...] = ()
    cost: float = float("nan")
    samples: int = 0

    @property
    def relative_bound(self) -> FloatArray:
        """Cramér–Rao standard error relative to the estimate, per parameter."""
        return np.asarray(self.standard_error / np.abs(self.p_bar), dtype=np.float64)

    @property
    def weak(self) -> list[str]:
        """Parameters these data barely determine: relative bound above
        :data:`~embcore.ident.model.WEAK_RELATIVE_BOUND`, or ended on a bound."""
        return [n for n, r in zip(self.names, self.relative_bound) if not r <= WEAK_RELATIVE_BOUND or n in self.at_bound]

    def to_polars(self) -> pl.DataFrame:
        """One row per parameter: normalised estimate, its standard error, the physical value."""
        return parameter_table(self.p_bar, self.standard_error, self.params, self.at_bound)


def estimate_oem(
    torque: ArrayLike,
    measurements: ArrayLike,
    *,
    nominal: Params | None = None,
    initial: ArrayLike | None = None,
    x0: ArrayLike = (0.0, 0.0),
    estimate_initial_state: bool = True,
    bounds: tuple[float, float] = (0.1, 10.0),
    sample_time: float = 1e-3,
    substeps: int = 8,
    eps: float = 10.0,
    max_relaxations: int = 20,
) -> OemResult:
    """Estimate the friction and stiffness parameters from one experiment.

    The parameters are those of ``nominal``'s model structure (:func:`~embcore.ident.parameter_names`):
    the thesis' seven by default, a table's forces or a polynomial's coefficients and LuGre's σ's
    for another calliper.

    Parameters
    ----------
    torque : array_like (n,)
        Measured motor torque, held for ``sample_time`` each [N·m].
    measurements : array_like (n + 1, 2)
        Measured [clamp force N, motor speed rad/s] at the n + 1 sample instants.
    nominal : Params, optional
        Table 3.1 by default: the model structure, the normalisation and the known J, N.
    initial : array_like (np,), optional
        Starting p̄ (default ones: the nominal set).
    x0 : array_like (2,)
        Initial state (or its starting guess with ``estimate_initial_state``).
    bounds : (float, float)
        Bounds of every p̄_i.
    substeps : int
        Backward-Euler steps per sample of the identification model. Its O(h) error is the
        largest model mismatch on full-order data: 8 keeps a noise-free fit's residuals at
        3 N and 0.07 rad/s (4: 6 N, 16: 1.4 N).
    eps : float
        tanh slope of the model's friction [s/rad].
    """
    return _fit([(torque, measurements)], nominal, initial, [x0], estimate_initial_state, bounds, sample_time, substeps, eps, max_relaxations)


def estimate_oem_pooled(
    records: Sequence[tuple[ArrayLike, ArrayLike]],
    *,
    nominal: Params | None = None,
    initial: ArrayLike | None = None,
    x0: ArrayLike = (0.0, 0.0),
    estimate_initial_state: bool = True,
    bounds: tuple[float, float] = (0.1, 10.0),
    sample_time: float = 1e-3,
    substeps: int = 8,
    eps: float = 10.0,
    max_relaxations: int = 20,
) -> OemResult:
    """One output-error estimate from several experiments: one parameter set and one R for all
    records, an initial state per record (``OemResult.x0`` has one row per record).

    ``records`` are (torque (n_r,), measurements (n_r + 1, 2)) pairs; ``x0`` (2,) or
    (records, 2) is the initial state or its guess; the rest as :func:`estimate_oem`.
    """
    if len(records) == 0:
        raise InputError("input `records` is empty; allowed one or more (torque, measurements) pairs")
    starts = as_float_array("x0", x0)
    if starts.shape == (2,):
        starts = np.tile(starts, (len(records), 1))
    if starts.shape != (len(records), 2):
        raise InputError(f"input `x0` has shape {starts.shape}; allowed (2,) or ({len(records)}, 2)")
    result = _fit(list(records), nominal, initial, list(starts), estimate_initial_state, bounds, sample_time, substeps, eps, max_relaxations)
    return replace(result, x0=result.x0.reshape(len(records), 2))


def _fit(
    records: list[tuple[ArrayLike, ArrayLike]],
    nominal: Params | None,
    initial: ArrayLike | None,
    x0: list[ArrayLike],
    estimate_initial_state: bool,
    bounds: tuple[float, float],
    sample_time: float,
    substeps: int,
    eps: float,
    max_relaxations: int,
) -> OemResult:
    """The relaxation of (4.12) over the stacked residuals of ``records``: θ = [p̄, x0 per record]."""
    base = nominal if nominal is not None else Params.nominal()
    names = parameter_names(base)
    npar, count = len(names), len(records)
    inputs, targets = [], []
    for i, (torque, measurements) in enumerate(records):
        label = "" if count == 1 else f" (record {i})"
        u = as_vector("torque", torque)
        y = as_float_array("measurements", measurements)
        if y.shape != (u.size + 1, 2):
            raise InputError(f"input `measurements`{label} has shape {y.shape}; allowed ({u.size + 1}, 2): n + 1 samples of [Fcl, ω]")
        if not np.all(np.isfinite(y)):
            raise InputError(f"input `measurements`{label} holds NaN or inf")
        inputs.append(u)
        targets.append(y * _SCALE)
    target = np.concatenate(targets)
    start = np.ones(npar) if initial is None else as_vector("initial", initial)
    if start.shape != (npar,):
        raise InputError(f"input `initial` has shape {start.shape}; allowed ({npar},) in the order {names}")
    lo, hi = bounds
    if not (0 < lo < 1 < hi):
        raise InputError(f"input `bounds` = {bounds}; allowed 0 < lower < 1 < upper")
    guesses = [as_vector("x0", g) for g in x0]
    guess = np.concatenate(guesses)
    theta = np.concatenate([np.clip(start, lo * 1.0001, hi * 0.9999), guess])
    state_lower, state_upper = np.tile([-10.0, -500.0], count), np.tile([60.0, 500.0], count)
    lower = np.concatenate([np.full(npar, lo), state_lower if estimate_initial_state else guess - 1e-12])
    upper = np.concatenate([np.full(npar, hi), state_upper if estimate_initial_state else guess + 1e-12])
    width = npar + 2 * count
    start_key = theta.tobytes()

    cache: dict[bytes, tuple[FloatArray, list[FloatArray]]] = {}

    def model(t: FloatArray) -> tuple[FloatArray, list[FloatArray]]:
        key = t.tobytes()  # least_squares asks for the residual and the Jacobian at each point
        if key not in cache:
            outputs, blocks = [], []
            try:
                for i, u in enumerate(inputs):
                    run = simulate_identification_model(base, u, p_bar=t[:npar], nominal=base, x0=t[npar + 2 * i:npar + 2 * i + 2],
                                                        sample_time=sample_time, substeps=substeps, eps=eps)  # fmt: skip
                    outputs.append(run.outputs)
                    blocks.append(np.concatenate([run.d_params, run.d_initial], axis=2))  # (n+1, 2, np + 2)
            except IntegrationError:
                if key == start_key:
                    raise
                # A trial point the implicit steps cannot follow (e.g. far too stiff bristles): a
                # non-finite residual makes the trust region shrink back towards the last point.
                outputs = [np.full((u.size + 1, 2), np.nan) for u in inputs]
                blocks = [np.zeros((u.size + 1, 2, npar + 2)) for u in inputs]
            cache.clear()
            cache[key] = (np.concatenate(outputs), blocks)
        return cache[key]

    def stacked_jacobian(whiten: FloatArray, blocks: list[FloatArray]) -> FloatArray:
        rows = []
        for i, block in enumerate(blocks):
            w = np.einsum("ij,kjp->kip", whiten, block).reshape(-1, npar + 2)
            full = np.zeros((w.shape[0], width))
            full[:, :npar] = w[:, :npar]
            full[:, npar + 2 * i:npar + 2 * i + 2] = w[:, npar:]
            rows.append(full)
        return np.concatenate(rows)

    covariance = np.diag(np.var(target - model(theta)[0], axis=0) + 1e-18)
    previous = np.inf
    iterations = 0
    # One BLAS thread for the whole fit (entering the limit scans the loaded libraries, ≈ 1 ms):
    # its SVDs are small, and a threaded OpenBLAS spins on a busy machine
    # (benchmarks/blas_threads.py: 2.06x with another core busy, 0.97x idle; same estimates).
    with threadpool_limits(limits=1, user_api="blas"):
        for iterations in range(1, max_relaxations + 1):
            whiten = np.linalg.inv(np.linalg.cholesky(covariance))

            def residual(t: FloatArray) -> FloatArray:
                return np.asarray(((target - model(t)[0]) @ whiten.T).ravel(), dtype=np.float64)

            def jacobian(t: FloatArray) -> FloatArray:
                return -stacked_jacobian(whiten, model(t)[1])

            fit = least_squares(residual, theta, jac=jacobian, bounds=(lower, upper), x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-10, max_nfev=200)
            theta = fit.x
            r = target - model(theta)[0]
            covariance = r.T @ r / r.shape[0]
            cost = 0.5 * r.shape[0] * np.log(np.linalg.det(covariance))
            if abs(previous - cost) <= 1e-9 * max(1.0, abs(cost)):
                break
            previous = cost
    whiten = np.linalg.inv(np.linalg.cholesky(covariance))
    j = stacked_jacobian(whiten, model(theta)[1])
    if not estimate_initial_state:
        j = j[:, :npar]
    information = j.T @ j
    notes: list[str] = []
    eig = np.linalg.eigvalsh(information)
    condition = float(eig.max() / max(eig.min(), 1e-300))
    if condition > 1e12:
        notes.append(f"Fisher information is ill-conditioned (condition number {condition:.2e})")
    covariance_theta = np.linalg.pinv(information)
    standard_error = np.sqrt(np.maximum(np.diag(covariance_theta)[:npar], 0.0))
    unexcited = np.linalg.norm(j[:, :npar], axis=0) == 0.0
    if np.any(unexcited):  # no information at all: unbounded, not the pseudo-inverse's 0
        standard_error[unexcited] = np.inf
        notes.append("not excited by these data: " + ", ".join(n for n, u in zip(names, unexcited) if u))
    at_bound = [n for n, v in zip(names, theta[:npar]) if v <= lo * 1.001 or v >= hi * 0.999]
    if at_bound:
        notes.append("estimate at a bound: " + ", ".join(at_bound))
    for note in notes:
        warnings.warn(note, RuntimeWarning, stacklevel=3)
    try:
        params = with_parameter_values(base, theta[:npar] * parameter_values(base))
    except ValueError as error:
        notes.append(f"estimated parameters are not a valid parameter set: {error}")
        params = base
    return OemResult(theta[:npar].copy(), standard_error, theta[npar:].copy(), params, covariance / np.outer(_SCALE, _SCALE),
                     at_bound, condition, iterations, notes, names, cost, r.shape[0])  # fmt: skip
