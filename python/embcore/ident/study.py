"""Repetition studies and identifiability (Sec. 4.3): many seeded experiments, one estimate
each, summarised against the truth and the Cramér–Rao bound; which parameters the experiment
cannot pin down.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from tqdm import tqdm  # type: ignore[import-untyped]

from embcore._arrays import as_vector
from embcore.params import Params

from .experiment import Experiment
from .model import IDENTIFIED, WEAK_RELATIVE_BOUND, fisher_information, simulate_identification_model

if TYPE_CHECKING:
    import polars as pl

__all__ = ["Identifiability", "Study", "identifiability", "normalised", "run_study"]

FloatArray = NDArray[np.float64]


class Estimate(Protocol):
    """What a study needs of an estimate (OEM and PEM results both have these)."""

    @property
    def p_bar(self) -> FloatArray: ...
    @property
    def standard_error(self) -> FloatArray: ...
    @property
    def at_bound(self) -> list[str]: ...


def normalised(params: Params, nominal: Params | None = None) -> FloatArray:
    """p̄ = p / p_nom of ``params`` (4.8), in the order of :data:`IDENTIFIED`."""
    base = nominal if nominal is not None else Params.nominal()
    return np.array([getattr(params, n) / getattr(base, n) for n in IDENTIFIED])


@dataclass(frozen=True)
class Identifiability:
    """Cramér–Rao analysis of one experiment at one parameter set.

    Attributes
    ----------
    relative_bound : ndarray (7,)
        Cramér–Rao std of each p̄_i over p̄_i.
    weakest_direction : ndarray (7,)
        Unit eigenvector of the smallest eigenvalue of M (in p̄ relative to the parameters).
    weak : list of str
        Parameters with ``relative_bound`` > :data:`WEAK_RELATIVE_BOUND`.
    condition_number : float
        Of M (relative parameters).
    """

    relative_bound: FloatArray
    weakest_direction: FloatArray
    weak: list[str]
    condition_number: float

    def dominant(self, count: int = 2) -> list[str]:
        """The parameters with the largest weights in the weakest direction."""
        return [IDENTIFIED[i] for i in np.argsort(-np.abs(self.weakest_direction))[:count]]


def identifiability(
    params: Params,
    torque: ArrayLike,
    *,
    output_noise_std: ArrayLike = (20.0, 1.0),
    include_initial_state: bool = True,
    nominal: Params | None = None,
    substeps: int = 8,
) -> Identifiability:
    """Cramér–Rao bounds of an experiment with input ``torque`` when ``params`` is the truth."""
    run = simulate_identification_model(params, as_vector("torque", torque), nominal=nominal, substeps=substeps)
    m = fisher_information(run, output_noise_std, include_initial_state=include_initial_state)
    bound = np.sqrt(np.diag(np.linalg.pinv(m))[:7])
    p_bar = normalised(params, nominal)
    relative = np.diag(p_bar) @ m[:7, :7] @ np.diag(p_bar)  # information in p̄_i/p̄_i,true
    eig, vec = np.linalg.eigh(relative)
    direction = vec[:, 0] * np.sign(vec[np.argmax(np.abs(vec[:, 0])), 0])
    weak = [n for n, b in zip(IDENTIFIED, bound / p_bar) if b > WEAK_RELATIVE_BOUND]
    return Identifiability(bound / p_bar, direction, weak, float(eig[-1] / max(eig[0], 1e-300)))


@dataclass(frozen=True)
class Study:
    """Estimates from repeated experiments.

    Attributes
    ----------
    name : str
    estimates : ndarray (runs, 7)
        p̄ of each run.
    standard_errors : ndarray (runs, 7)
        Each run's Cramér–Rao standard errors.
    at_bound : list of list of str
        Parameters at a bound, per run.
    seeds : list of int
    truth : ndarray (7,) or None
        p̄ of the truth, if known.
    seconds : float
        Wall time of the estimation [s].
    weak : list of str
        Parameters flagged weakly identifiable (kept out of :meth:`sum_of_variances`).
    """

    name: str
    estimates: FloatArray
    standard_errors: FloatArray
    at_bound: list[list[str]]
    seeds: list[int]
    truth: FloatArray | None
    seconds: float
    weak: list[str] = field(default_factory=list)

    @property
    def mean(self) -> FloatArray:
        return np.asarray(self.estimates.mean(axis=0))

    @property
    def variance(self) -> FloatArray:
        """Sample variance of each p̄_i (ddof = 1; NaN for a single run)."""
        if self.estimates.shape[0] < 2:
            return np.full(self.estimates.shape[1], np.nan)
        return np.asarray(self.estimates.var(axis=0, ddof=1))

    def log_det_covariance(self) -> float:
        """log det of the estimates' empirical covariance (all seven)."""
        return float(np.linalg.slogdet(np.cov(self.estimates.T))[1])

    def sum_of_variances(self, *, include_weak: bool = False) -> float:
        """Sum of the normalised estimate variances (the thesis' figure of merit), without the weak parameters unless ``include_weak``."""
        keep = [i for i, n in enumerate(IDENTIFIED) if include_weak or n not in self.weak]
        return float(self.variance[keep].sum())

    def to_polars(self) -> pl.DataFrame:
        """One row per run and parameter."""
        import polars as pl

        runs, k = self.estimates.shape
        return pl.DataFrame({
            "run": np.repeat(np.arange(runs), k),
            "seed": np.repeat(self.seeds, k),
            "parameter": list(IDENTIFIED) * runs,
            "p_bar": self.estimates.ravel(),
            "standard_error": self.standard_errors.ravel(),
            "at_bound": [n in b for b in self.at_bound for n in IDENTIFIED],
        })  # fmt: skip

    def summary(self) -> pl.DataFrame:
        """Per parameter: mean and variance of p̄ (as Tables 4.1/4.2), the mean over the truth,
        the spread over the mean Cramér–Rao bound, how many runs hit a bound, the weak flag."""
        import polars as pl

        truth = self.truth if self.truth is not None else np.full(7, np.nan)
        spread = np.sqrt(self.variance)
        bound = self.standard_errors.mean(axis=0)
        return pl.DataFrame({
            "parameter": list(IDENTIFIED),
            "mean": self.mean,
            "variance": self.variance,
            "truth": truth,
            "mean_over_truth": self.mean / truth,
            "spread_over_bound": spread / bound,
            "runs_at_bound": [sum(n in b for b in self.at_bound) for n in IDENTIFIED],
            "weak": [n in self.weak for n in IDENTIFIED],
        })  # fmt: skip


def run_study(
    experiments: Iterable[Experiment],
    estimator: Callable[[Experiment], Estimate],
    *,
    name: str = "study",
    truth: ArrayLike | None = None,
    weak: Iterable[str] = (),
    progress: bool = True,
) -> Study:
    """Estimate from each experiment (e.g. ``lambda e: estimate_oem(e.torque, e.measurements)``)."""
    rows, errors, bounds, seeds = [], [], [], []
    pending = list(experiments)
    start = time.perf_counter()
    for experiment in tqdm(pending, desc=name, disable=not progress, leave=False):
        result = estimator(experiment)
        rows.append(result.p_bar)
        errors.append(result.standard_error)
        bounds.append(list(result.at_bound))
        seeds.append(experiment.seed)
    seconds = time.perf_counter() - start
    t = None if truth is None else as_vector("truth", truth)
    return Study(name, np.array(rows), np.array(errors), bounds, seeds, t, seconds, list(weak))
