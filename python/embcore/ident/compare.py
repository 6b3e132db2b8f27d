"""Model-structure selection: which calliper model do the data support?

:func:`compare_structures` fits each candidate structure (its stiffness kind — cubic (3.8),
polynomial, table at fixed angles — and its friction — the thesis' or LuGre) to the training
records with the pooled output-error method (:func:`~embcore.ident.estimate_oem_pooled`), then
scores it two ways:

* **validation RMSE**: the fitted model simulated open loop on held-out records it never saw
  (from rest at contact, as the experiments start), the root-mean-square error of the clamp
  force [N] and the motor speed [rad/s], and of both in the scaled outputs h̄ (4.9), by which
  the candidates are ranked;
* **information criteria** on the training fit: with R eliminated the Gaussian log-likelihood
  is −(N/2)·log det R̂ + const, so AIC = N·log det R̂ + 2k and BIC = N·log det R̂ + k·log N over
  the N sample instants of the training records (two outputs each), k the estimated parameters
  (the structure's and the initial states).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from embcore.errors import InputError, IntegrationError
from embcore.params import Params

from .experiment import Experiment
from .model import parameter_names, simulate_identification_model
from .oem import OemResult, estimate_oem_pooled

if TYPE_CHECKING:
    import polars as pl

__all__ = ["StructureComparison", "StructureScore", "compare_structures"]

FloatArray = NDArray[np.float64]
_SCALE = np.array([1e-4, 1e-2])


@dataclass(frozen=True)
class StructureScore:
    """One candidate's fit and scores.

    Attributes
    ----------
    name : str
    fit : OemResult
        The pooled estimate on the training records (``fit.params`` is the fitted calliper).
    parameters : int
        k: the estimated parameters (the structure's and two initial states per record).
    rmse_force, rmse_speed : float
        Validation RMSE of the clamp force [N] and the motor speed [rad/s].
    rmse : float
        Validation RMSE of both outputs in the scaled units h̄ (4.9).
    aic, bic : float
        Of the training fit.
    """

    name: str
    fit: OemResult
    parameters: int
    rmse_force: float
    rmse_speed: float
    rmse: float
    aic: float
    bic: float


@dataclass(frozen=True)
class StructureComparison:
    """The candidates, best (lowest validation RMSE) first."""

    scores: list[StructureScore]

    @property
    def best(self) -> StructureScore:
        """The candidate with the lowest validation RMSE."""
        return self.scores[0]

    def ranking(self, by: str = "rmse") -> list[str]:
        """Candidate names from best to worst by ``"rmse"``, ``"aic"`` or ``"bic"``."""
        if by not in ("rmse", "aic", "bic"):
            raise InputError(f"input `by` = {by!r}; allowed 'rmse', 'aic' or 'bic'")
        return [s.name for s in sorted(self.scores, key=lambda s: (getattr(s, by), s.name))]

    def to_polars(self) -> pl.DataFrame:
        """One row per candidate: parameters, validation RMSEs, AIC, BIC and the rank by each."""
        import polars as pl

        ranks = {by: {n: i + 1 for i, n in enumerate(self.ranking(by))} for by in ("rmse", "aic", "bic")}
        return pl.DataFrame({
            "structure": [s.name for s in self.scores],
            "parameters": [s.parameters for s in self.scores],
            "rmse_force": [s.rmse_force for s in self.scores],
            "rmse_speed": [s.rmse_speed for s in self.scores],
            "rmse": [s.rmse for s in self.scores],
            "aic": [s.aic for s in self.scores],
            "bic": [s.bic for s in self.scores],
            "rank_rmse": [ranks["rmse"][s.name] for s in self.scores],
            "rank_aic": [ranks["aic"][s.name] for s in self.scores],
            "rank_bic": [ranks["bic"][s.name] for s in self.scores],
            "warnings": [len(s.fit.warnings) for s in self.scores],
        })  # fmt: skip


def _validation_errors(params: Params, records: Sequence[Experiment], substeps: int, eps: float) -> tuple[float, float, float]:
    """RMSE of force [N], speed [rad/s] and both scaled (4.9) on ``records``; ∞ where the fitted
    model cannot be simulated on them."""
    residuals = []
    for e in records:
        try:
            run = simulate_identification_model(params, e.torque, nominal=params, sample_time=e.sample_time, substeps=substeps, eps=eps)
        except IntegrationError:
            return math.inf, math.inf, math.inf
        residuals.append(e.measurements - run.outputs / _SCALE)
    r = np.concatenate(residuals)
    scaled = r * _SCALE
    return float(np.sqrt(np.mean(r[:, 0] ** 2))), float(np.sqrt(np.mean(r[:, 1] ** 2))), float(np.sqrt(np.mean(scaled**2)))


def compare_structures(
    experiments: Sequence[Experiment],
    candidates: Mapping[str, Params],
    *,
    validation: Sequence[Experiment] | None = None,
    holdout: float = 0.3,
    substeps: int = 8,
    eps: float = 10.0,
    progress: bool = True,
    **options: Any,
) -> StructureComparison:
    """Fit each candidate structure and rank them by validation RMSE, with AIC and BIC.

    Parameters
    ----------
    experiments : sequence of Experiment
        The records. Without ``validation``, the last ``holdout`` fraction of them (at least one)
        is held out for validation and the rest trains.
    candidates : mapping of str to Params
        Name → the nominal :class:`~embcore.Params` of a structure: its stiffness kind (and a
        table's angles) and friction, the starting point and the normalisation of the fit, and
        the known J, N.
    validation : sequence of Experiment, optional
        Held-out records; then every record of ``experiments`` trains.
    holdout : float
        Fraction held out when ``validation`` is not given, in (0, 1).
    substeps, eps : int, float
        Of the identification model (:func:`~embcore.ident.estimate_oem`).
    progress : bool
        Show a progress bar over the candidates.
    **options
        Passed to :func:`~embcore.ident.estimate_oem_pooled` (``bounds``, ``max_relaxations``, …).

    Returns
    -------
    StructureComparison
        The candidates, best first.
    """
    from tqdm import tqdm  # type: ignore[import-untyped]

    if not candidates:
        raise InputError("input `candidates` is empty; allowed a mapping of names to Params")
    for name, nominal in candidates.items():
        if not isinstance(nominal, Params):
            raise InputError(f"candidate {name!r} is a {type(nominal).__name__}; allowed an embcore.Params")
    records = list(experiments)
    if validation is None:
        if not 0.0 < holdout < 1.0:
            raise InputError(f"input `holdout` = {holdout}; allowed 0 < holdout < 1")
        held = max(1, int(round(holdout * len(records))))
        if len(records) - held < 1:
            raise InputError(f"{len(records)} experiment(s) cannot be split into training and validation; give two or more, or `validation`")
        records, held_out = records[:-held], records[-held:]
    else:
        held_out = list(validation)
        if not held_out:
            raise InputError("input `validation` is empty; allowed one or more Experiment")
    samples = sum(e.measurements.shape[0] for e in records)
    scores = []
    for name, nominal in tqdm(candidates.items(), desc="structures", disable=not progress, leave=False):
        with warnings.catch_warnings(record=True):
            warnings.simplefilter("always", RuntimeWarning)
            fit = estimate_oem_pooled([(e.torque, e.measurements) for e in records], nominal=nominal, substeps=substeps,
                                      eps=eps, sample_time=records[0].sample_time, **options)  # fmt: skip
        k = len(parameter_names(nominal)) + (2 * len(records) if options.get("estimate_initial_state", True) else 0)
        force, speed, scaled = _validation_errors(fit.params, held_out, substeps, eps)
        fit_term = samples * math.log(float(np.linalg.det(fit.residual_covariance * np.outer(_SCALE, _SCALE))))
        scores.append(StructureScore(name, fit, k, force, speed, scaled, fit_term + 2 * k, fit_term + k * math.log(samples)))
    scores.sort(key=lambda s: (s.rmse, s.name))
    return StructureComparison(scores)
