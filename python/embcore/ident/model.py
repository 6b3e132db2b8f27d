"""The identification model (Sec. 4.2): the control-oriented model discretised by L-stable
backward Euler (``substeps`` per sample), outputs h̄ = [Fcl/10⁴, ω/10²] (4.9), and the exact
sensitivities of the outputs to the normalised parameters p̄ = p / p_nom (4.8) and to the
initial state, from the Rust kernel.

The model structure is the calliper's (:attr:`Params.stiffness <embcore.Params.stiffness>`,
:attr:`Params.friction <embcore.Params.friction>`): its identified parameters are
:func:`parameter_names` — the thesis' seven, :data:`IDENTIFIED`, for the cubic and the thesis'
friction; a polynomial's ``c1..cd`` or a table's forces ``F1..F{n-1}`` at its fixed angles in
place of k1, k2; LuGre's ``sigma0``, ``sigma1`` after the friction's five. p_nom is Table 3.1
unless given (with the calliper's own curve and σ's for another structure: :func:`default_nominal`).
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

__all__ = [
    "IDENTIFIED",
    "WEAK_RELATIVE_BOUND",
    "IdentificationRun",
    "default_nominal",
    "fisher_information",
    "parameter_names",
    "parameter_values",
    "simulate_identification_model",
    "with_parameter_values",
]

#: The identified parameters of the thesis' structure, in the order of p̄ (J and N are known).
IDENTIFIED = ("k1", "k2", "TC", "Ts0", "Tv", "mu_s", "omega_s")

#: A parameter whose Cramér–Rao std exceeds this share of its value is flagged weak (docs/modelling/readings.md#identifiability).
WEAK_RELATIVE_BOUND = 0.15

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class IdentificationRun:
    """Outputs and sensitivities of one simulated experiment (n + 1 samples).

    Attributes
    ----------
    outputs : ndarray, shape (n + 1, 2)
        h̄ = [Fcl/10⁴ N, ω/10² rad/s] (4.9).
    d_params : ndarray, shape (n + 1, 2, np)
        ∂h̄/∂p̄ in the order of :func:`parameter_names` (:data:`IDENTIFIED` for the thesis).
    d_initial : ndarray, shape (n + 1, 2, 2)
        ∂h̄/∂x0.
    """

    outputs: FloatArray
    d_params: FloatArray
    d_initial: FloatArray


def parameter_names(params: Params) -> tuple[str, ...]:
    """The identified parameters of ``params``' model structure, in the order of p̄."""
    return tuple(_core.ident_structure(params)[0])


def parameter_values(params: Params) -> FloatArray:
    """The values of :func:`parameter_names` in ``params`` (physical units)."""
    return np.asarray(_core.ident_structure(params)[1], dtype=np.float64)


def default_nominal(params: Params) -> Params:
    """The normalisation p_nom for ``params``' structure: Table 3.1, with ``params``' stiffness
    curve and LuGre σ's where they are not the thesis' (the curve's own values are p̄ = 1)."""
    nominal = Params.nominal()
    if params.stiffness is not None:
        nominal = nominal.replace(stiffness=params.stiffness)
    if params.friction is not None:
        nominal = nominal.replace(friction=params.friction)
    return nominal


def check_same_structure(params: Params, nominal: Params) -> None:
    """Errors unless ``params`` and ``nominal`` have one model structure (parameter names, and a
    table's angles)."""
    names, expected = parameter_names(params), parameter_names(nominal)
    curve, reference = params.stiffness_curve, nominal.stiffness_curve
    if names != expected or (curve.kind == "table" and not np.array_equal(curve.motor_angle, reference.motor_angle)):
        raise InputError(
            f"input `nominal` has the model structure {expected} ({reference.describe()}); the model's is "
            f"{names} ({curve.describe()}): give a nominal of the same stiffness kind, table angles and friction"
        )


def with_parameter_values(base: Params, values: ArrayLike) -> Params:
    """``base`` with its identified parameters (:func:`parameter_names`) set to ``values``
    (physical units); a :class:`~embcore.errors.ParameterError` if they are not a valid set."""
    from embcore.friction import Friction
    from embcore.stiffness import Stiffness

    v = as_vector("values", values)
    names = parameter_names(base)
    if v.shape != (len(names),):
        raise InputError(f"input `values` has shape {v.shape}; allowed ({len(names)},) in the order {names}")
    named = dict(zip(names, v.tolist()))
    curve = base.stiffness_curve
    changes: dict[str, float | Stiffness | Friction | None] = {
        n: named[n] for n in ("TC", "Ts0", "Tv", "mu_s", "omega_s")
    }
    if curve.kind == "cubic":
        changes.update(k1=named["k1"], k2=named["k2"])
    elif curve.kind == "polynomial":
        changes["stiffness"] = Stiffness.polynomial([named[f"c{i}"] for i in range(1, len(curve.coefficients) + 1)])
    else:
        forces = [0.0] + [named[f"F{i}"] for i in range(1, len(curve.motor_angle))]
        changes["stiffness"] = Stiffness.table(curve.motor_angle, forces)
    if "sigma0" in named:
        changes["friction"] = Friction.lugre(named["sigma0"], named["sigma1"])
    return base.replace(**changes)


def model_inputs(
    params: Params, p_bar: ArrayLike | None, nominal: Params | None, x0: ArrayLike, eps: float
) -> tuple[Params, FloatArray, list[float], FloatArray]:
    """Validate the common inputs of the identification kernels (errors name the argument):
    the model ``params`` at ``eps``, p̄ (default: ``params`` relative to ``nominal``), p_nom, x0."""
    base = params.replace(eps=eps)
    reference = nominal if nominal is not None else default_nominal(params)
    check_same_structure(params, reference)
    p_nom = parameter_values(reference)
    names = parameter_names(params)
    bar = parameter_values(params) / p_nom if p_bar is None else as_vector("p_bar", p_bar)
    if bar.shape != (len(names),):
        raise InputError(f"input `p_bar` has shape {bar.shape}; allowed ({len(names)},) in the order {names}")
    start = as_vector("x0", x0)
    if start.shape != (2,):
        raise InputError(f"input `x0` has shape {start.shape}; allowed (2,): [θ rad, ω rad/s]")
    return base, bar, p_nom.tolist(), start


def parameter_table(p_bar: FloatArray, standard_error: FloatArray, params: Params, at_bound: list[str]) -> pl.DataFrame:
    """An estimate as a polars DataFrame: one row per parameter with its normalised value, its
    standard error, the physical value and whether it ended on a bound."""
    import polars as pl

    names = parameter_names(params)
    return pl.DataFrame({
        "parameter": list(names),
        "p_bar": p_bar,
        "standard_error": standard_error,
        "value": parameter_values(params),
        "at_bound": [n in at_bound for n in names],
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
    p_bar : array_like, shape (np,), optional
        Normalised parameters (order :func:`parameter_names`); default: those of ``params``
        relative to ``nominal``.
    nominal : Params, optional
        The normalisation p_nom, of ``params``' structure (default :func:`default_nominal`).
    eps : float
        tanh slope of the identification model's friction [s/rad] (docs/modelling/readings.md#identification-model uses 10).
    """
    base, bar, p_nom, start = model_inputs(params, p_bar, nominal, x0, eps)
    u = as_vector("torque", torque)
    outputs, d_params, d_initial = _core.ident_sensitivities(
        base, bar.tolist(), p_nom, start.tolist(), u, sample_time, substeps
    )
    return IdentificationRun(outputs, d_params, d_initial)


def fisher_information(run: IdentificationRun, output_noise_std: ArrayLike, *, include_initial_state: bool = False) -> FloatArray:
    """Fisher information M = Σ_k (∂h̄/∂θ)_kᵀ R⁻¹ (∂h̄/∂θ)_k (4.11), R = diag(σ²) of the scaled
    outputs; ``output_noise_std`` in physical units [N, rad/s]. θ is p̄ (np), followed by x0 (2)
    with ``include_initial_state`` (its inverse is then the bound for an estimator that also
    estimates the initial state)."""
    sigma = as_vector("output_noise_std", output_noise_std) * np.array([1e-4, 1e-2])
    if sigma.shape != (2,) or np.any(sigma <= 0):
        raise InputError("input `output_noise_std` must be two positive values [N, rad/s]")
    d = np.concatenate([run.d_params, run.d_initial], axis=2) if include_initial_state else run.d_params
    weighted = d / sigma[None, :, None]
    return np.asarray(np.einsum("koi,koj->ij", weighted, weighted), dtype=np.float64)
