"""The identification model (Sec. 4.2): the control-oriented model discretised by L-stable
backward Euler (``substeps`` per sample), outputs h̄ = [Fcl/10⁴, ω/10²] (4.9), and the exact
sensitivities of the outputs to the normalised parameters p̄ = p / p_nom (4.8) and to the
initial state, from the Rust kernel. p_nom is Table 3.1 unless given.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore._arrays import as_vector
from embcore.errors import InputError
from embcore.params import Params

if TYPE_CHECKING:
    import polars as pl

__all__ = ["IDENTIFIED", "IdentificationRun", "fisher_information", "simulate_identification_model"]

#: The identified parameters, in the order of p̄ (J and N are known).
IDENTIFIED = ("k1", "k2", "TC", "Ts0", "Tv", "mu_s", "omega_s")

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class IdentificationRun:
    """Outputs and sensitivities of one simulated experiment (n + 1 samples).

    Attributes
    ----------
    outputs : ndarray, shape (n + 1, 2)
        h̄ = [Fcl/10⁴ N, ω/10² rad/s] (4.9).
    d_params : ndarray, shape (n + 1, 2, 7)
        ∂h̄/∂p̄ in the order of :data:`IDENTIFIED`.
    d_initial : ndarray, shape (n + 1, 2, 2)
        ∂h̄/∂x0.
    """

    outputs: FloatArray
    d_params: FloatArray
    d_initial: FloatArray


def _nominal_vector(p: Params) -> list[float]:
    return [float(getattr(p, name)) for name in IDENTIFIED]


def model_inputs(
    params: Params, p_bar: ArrayLike | None, nominal: Params | None, x0: ArrayLike, eps: float
) -> tuple[Params, FloatArray, list[float], FloatArray]:
    """Validate the common inputs of the identification kernels (errors name the argument):
    the model ``params`` at ``eps``, p̄ (default: ``params`` relative to ``nominal``), p_nom, x0."""
    base = params.replace(eps=eps)
    p_nom = _nominal_vector(nominal if nominal is not None else Params.nominal())
    bar = np.asarray(_nominal_vector(params)) / np.asarray(p_nom) if p_bar is None else as_vector("p_bar", p_bar)
    if bar.shape != (7,):
        raise InputError(f"input `p_bar` has shape {bar.shape}; allowed (7,) in the order {IDENTIFIED}")
    start = as_vector("x0", x0)
    if start.shape != (2,):
        raise InputError(f"input `x0` has shape {start.shape}; allowed (2,): [θ rad, ω rad/s]")
    return base, bar, p_nom, start


def parameter_table(p_bar: FloatArray, standard_error: FloatArray, params: Params, at_bound: list[str]) -> pl.DataFrame:
    """An estimate as a polars DataFrame: one row per parameter with its normalised value, its
    standard error, the physical value and whether it ended on a bound."""
    import polars as pl

    return pl.DataFrame({
        "parameter": list(IDENTIFIED),
        "p_bar": p_bar,
        "standard_error": standard_error,
        "value": [getattr(params, n) for n in IDENTIFIED],
        "at_bound": [n in at_bound for n in IDENTIFIED],
    })  # fmt: skip


def simulate_identification_model(
    params: Params,
    torque: ArrayLike,
    *,
    p_bar: ArrayLike | None = None,
    nominal: Params | None = None,
    x0: ArrayLike = (0.0, 0.0),
    sample_time: float = 1e-3,
    substeps: int = 4,
    eps: float = 10.0,
) -> IdentificationRun:
    """Simulate the identification model with sensitivities.

    Parameters
    ----------
    params : Params
        Supplies J, N, Tm_max and the parameters not identified.
    torque : array_like, shape (n,)
        Motor torque held for ``sample_time`` each [N·m].
    p_bar : array_like, shape (7,), optional
        Normalised parameters; default: those of ``params`` relative to ``nominal``.
    nominal : Params, optional
        The normalisation p_nom (default Table 3.1).
    eps : float
        tanh slope of the identification model's friction [s/rad] (SPEC §6 uses 10).
    """
    base, bar, p_nom, start = model_inputs(params, p_bar, nominal, x0, eps)
    u = as_vector("torque", torque)
    outputs, d_params, d_initial = _core.ident_sensitivities(
        base, bar.tolist(), p_nom, start.tolist(), u, sample_time, substeps
    )
    return IdentificationRun(outputs, d_params, d_initial)


def fisher_information(run: IdentificationRun, output_noise_std: ArrayLike, *, include_initial_state: bool = False) -> FloatArray:
    """Fisher information M = Σ_k (∂h̄/∂θ)_kᵀ R⁻¹ (∂h̄/∂θ)_k (4.11), R = diag(σ²) of the scaled
    outputs; ``output_noise_std`` in physical units [N, rad/s]. θ is p̄ (7), followed by x0 (2)
    with ``include_initial_state`` (its inverse is then the bound for an estimator that also
    estimates the initial state)."""
    sigma = as_vector("output_noise_std", output_noise_std) * np.array([1e-4, 1e-2])
    if sigma.shape != (2,) or np.any(sigma <= 0):
        raise InputError("input `output_noise_std` must be two positive values [N, rad/s]")
    d = np.concatenate([run.d_params, run.d_initial], axis=2) if include_initial_state else run.d_params
    weighted = d / sigma[None, :, None]
    return np.asarray(np.einsum("koi,koj->ij", weighted, weighted), dtype=np.float64)
