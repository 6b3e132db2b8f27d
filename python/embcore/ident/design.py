"""Optimal experiment design (Problem 4.1): choose the torque input that makes the parameters
best determined, measured by the Fisher information M (4.11).

The input is piecewise constant, held for ``hold`` samples at ``sample_time``, |Tm| ≤ Tm_max,
from rest at contact. Criteria: D (minimise −log det M) or A (minimise trace M⁻¹). The state
constraints Fcl ≤ Fcl_limit and |ω| ≤ omega_limit are imposed by a quadratic exterior penalty
(scaled so that a 1 % violation costs about as much as the criterion changes near the optimum),
and reported. scipy L-BFGS-B with finite-difference gradients over the hold levels, from
several seeded random starts; ``warm_start`` continues from a shorter design (its levels, then
zeros).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize  # type: ignore[import-untyped]

from embcore._arrays import as_vector
from embcore.errors import InputError, IntegrationError
from embcore.params import Params

from .model import fisher_information, simulate_identification_model

if TYPE_CHECKING:
    import polars as pl

__all__ = ["DesignStudy", "ExperimentDesign", "design_experiment", "design_study"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ExperimentDesign:
    """A designed experiment.

    Attributes
    ----------
    levels : ndarray
        Torque of each hold [N·m].
    torque : ndarray
        The sample-by-sample input (levels repeated ``hold`` times) [N·m].
    criterion : {"D", "A"}
    value : float
        −log det M (D) or trace M⁻¹ (A) at the optimum.
    log_det : float
        log det M, for comparing designs whichever criterion was optimised.
    peak_force : float
        Largest clamp force of the designed trajectory [N].
    peak_speed : float
        Largest |ω| [rad/s].
    constraint_violation : float
        Largest relative violation of the force and speed limits (0 if met).
    """

    levels: FloatArray
    torque: FloatArray
    criterion: str
    value: float
    log_det: float
    peak_force: float
    peak_speed: float
    constraint_violation: float


def design_experiment(
    params: Params,
    duration: float = 0.3,
    *,
    criterion: Literal["D", "A"] = "D",
    hold: int = 20,
    sample_time: float = 1e-3,
    output_noise_std: ArrayLike = (20.0, 1.0),
    force_limit: float = 30e3,
    speed_limit: float = 300.0,
    starts: int = 4,
    seed: int = 0,
    warm_start: ExperimentDesign | None = None,
    max_iterations: int = 200,
) -> ExperimentDesign:
    """Solve Problem 4.1 for an experiment of ``duration`` seconds on the model ``params``."""
    if criterion not in ("D", "A"):
        raise InputError(f"input `criterion` = {criterion!r}; allowed 'D' or 'A'")
    n_levels = int(round(duration / (hold * sample_time)))
    if n_levels < 2:
        raise InputError(f"input `duration` = {duration} s; allowed ≥ {2 * hold * sample_time} s (two holds)")
    noise = as_vector("output_noise_std", output_noise_std)
    limit = params.Tm_max

    def trajectory(levels: FloatArray) -> tuple[float, float, float, float]:
        try:
            run = simulate_identification_model(params, np.repeat(np.clip(levels, -limit, limit), hold), sample_time=sample_time)
        except IntegrationError:  # e.g. driven past the peak of a softening stiffness curve
            return float("inf"), float("-inf"), float("inf"), float("inf")
        m = fisher_information(run, noise)
        sign, log_det = np.linalg.slogdet(m)
        force = run.outputs[:, 0] * 1e4
        speed = np.abs(run.outputs[:, 1]) * 1e2
        if sign <= 0 or not np.isfinite(log_det):
            return float("inf"), float("-inf"), float(force.max()), float(speed.max())
        value = -log_det if criterion == "D" else float(np.trace(np.linalg.inv(m)))
        return float(value), float(log_det), float(force.max()), float(speed.max())

    def cost(levels: FloatArray) -> float:
        if not np.all(np.isfinite(levels)):
            return 1e12
        value, _, force, speed = trajectory(levels)
        if not np.isfinite(value):
            return 1e12
        excess = max(0.0, force / force_limit - 1.0) ** 2 + max(0.0, speed / speed_limit - 1.0) ** 2
        return value + 1e4 * excess

    rng = np.random.default_rng(seed)
    candidates = []
    if warm_start is not None:
        previous = warm_start.levels[:n_levels]
        candidates.append(np.concatenate([previous, np.zeros(n_levels - previous.size)]))
    candidates += [rng.uniform(-limit, limit, n_levels) for _ in range(starts)]
    best = None
    for start in candidates:
        fit = minimize(cost, start, method="L-BFGS-B", bounds=[(-limit, limit)] * n_levels, options={"maxiter": max_iterations})
        if best is None or fit.fun < best.fun:
            best = fit
    assert best is not None
    levels = np.clip(best.x, -limit, limit)
    value, log_det, force, speed = trajectory(levels)
    violation = max(0.0, force / force_limit - 1.0, speed / speed_limit - 1.0)
    return ExperimentDesign(levels, np.repeat(levels, hold), criterion, value, log_det, force, speed, violation)


@dataclass(frozen=True)
class DesignStudy:
    """Optimal designs over experiment lengths (Figs. 4.1–4.2), each length warm-started from
    the previous optimum, so neither criterion can get worse with length.

    Attributes
    ----------
    lengths : ndarray
        Experiment lengths [s].
    designs : dict
        Criterion ("D", "A") → the designs, one per length.
    """

    lengths: FloatArray
    designs: dict[str, list[ExperimentDesign]]

    def values(self, criterion: str) -> FloatArray:
        """The optimised criterion at each length."""
        return np.array([d.value for d in self.designs[criterion]])

    def knee(self, criterion: str = "D") -> float:
        """The length beyond which longer experiments gain little: the point of the criterion
        curve farthest from the chord between its ends (the "Kneedle" rule) [s]."""
        x, y = self.lengths, self.values(criterion)
        if x.size < 3:
            return float(x[-1])
        xs, ys = (x - x[0]) / (x[-1] - x[0]), (y - y[0]) / (y[-1] - y[0] if y[-1] != y[0] else 1.0)
        return float(x[int(np.argmax(np.abs(ys - xs)))])

    def to_polars(self) -> pl.DataFrame:
        """One row per criterion and length: value, log det M, peak force and speed, violation."""
        import polars as pl

        rows = [
            {"criterion": c, "length": float(t), "value": d.value, "log_det": d.log_det, "peak_force": d.peak_force,
             "peak_speed": d.peak_speed, "constraint_violation": d.constraint_violation}
            for c, ds in self.designs.items() for t, d in zip(self.lengths, ds)
        ]  # fmt: skip
        return pl.DataFrame(rows)


def design_study(
    params: Params,
    lengths: ArrayLike = (0.1, 0.14, 0.18, 0.22, 0.26, 0.3, 0.34, 0.4),
    *,
    criteria: tuple[Literal["D", "A"], ...] = ("D", "A"),
    starts: int = 2,
    seed: int = 0,
    progress: bool = True,
    **options: Any,
) -> DesignStudy:
    """Solve Problem 4.1 for each length in increasing order, warm-starting each from the
    previous optimum (``starts`` random starts at the first length, one more at each later one;
    ``options`` go to :func:`design_experiment`)."""
    from tqdm import tqdm  # type: ignore[import-untyped]

    t = np.sort(as_vector("lengths", lengths))
    designs: dict[str, list[ExperimentDesign]] = {c: [] for c in criteria}
    with tqdm(total=t.size * len(criteria), desc="designs", disable=not progress, leave=False) as bar:
        for c in criteria:
            previous = None
            for i, length in enumerate(t):
                n_starts = starts if previous is None else 1
                previous = design_experiment(params, float(length), criterion=c, starts=n_starts, seed=seed + i,
                                             warm_start=previous, **options)  # fmt: skip
                designs[c].append(previous)
                bar.update()
    return DesignStudy(t, designs)
