"""Optimal experiment design (Problem 4.1): choose the torque input that makes the parameters
best determined, measured by the Fisher information M (4.11).

The input is piecewise constant, held for ``hold`` samples at ``sample_time``, |Tm| ≤ Tm_max,
from rest at contact. Criteria: D (minimise −log det M) or A (minimise trace M⁻¹). The state
constraints Fcl ≤ Fcl_limit and |ω| ≤ omega_limit are imposed by a quadratic exterior penalty on
each sample's relative violation (a 1 % violation at one sample costs about as much as the
criterion changes near the optimum), and reported.

The criterion is very multimodal in the hold levels (single local searches from random starts
end anywhere between −log det M ≈ −40 and −96 for the 0.3 s design), so the search is global
and, above all, the same on every machine:

1. a seeded screen: ``candidates`` random level vectors (and the warm start), each evaluated once;
2. a projected BFGS search from each of the ``starts`` best, ``max_iterations`` iterations each;
   the best result is the design.

Every number is computed in a fixed order without BLAS or SIMD-dispatched reductions: the
criterion, M and its Cholesky factor, and the central-difference gradient in the Rust core
(``_core.ident_design``); the optimiser's inner products by :func:`math.fsum` (exactly rounded,
so independent of summation order) and otherwise elementwise numpy operations, which are exactly
rounded on every CPU. So a design is bit-for-bit the same whatever numpy's CPU dispatch
(AVX2, AVX-512) or OpenBLAS kernel (tests/test_cpu_features.py). The core's only possibly
CPU-dependent calls are the C library's ``ln`` and ``tanh`` (glibc picks FMA variants of some
functions at run time: the same ones on every AVX2 or AVX-512 CPU). scipy's L-BFGS-B, used before, calls BLAS: its path, and with
it the local optimum reached, changed with ``OPENBLAS_CORETYPE`` (−78.38 by default, −76.61
with Sandybridge kernels, −75.81 with Prescott ones, from the same start).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore._arrays import as_vector
from embcore.errors import InputError
from embcore.params import Params

from .model import model_inputs

if TYPE_CHECKING:
    import polars as pl

__all__ = ["DesignStudy", "ExperimentDesign", "design_experiment", "design_study"]

FloatArray = NDArray[np.float64]

#: Relative step of the central differences of the criterion in the levels.
GRADIENT_STEP = 1e-6
#: Cost of a design whose M is singular or whose simulation fails (``_core.ident_design``).
INFEASIBLE_COST = 1e12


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


def _dot(a: FloatArray, b: FloatArray) -> float:
    """aᵀb, exactly rounded (independent of summation order and SIMD width)."""
    return math.fsum((a * b).tolist())


def _matvec(h: FloatArray, v: FloatArray) -> FloatArray:
    return np.array([_dot(row, v) for row in h])


@dataclass(frozen=True)
class _Problem:
    """The cost of Problem 4.1 as a function of the hold levels (Rust, deterministic)."""

    params: Params
    p_bar: list[float]
    p_nom: list[float]
    hold: int
    sample_time: float
    noise: list[float]
    criterion: Literal["D", "A"]
    force_limit: float
    speed_limit: float

    def evaluate(self, levels: FloatArray, gradient: bool = False) -> tuple[float, float, float, float, float, FloatArray | None]:
        """(cost, value, log det M, peak force, peak speed, ∂cost/∂levels if ``gradient``)."""
        return _core.ident_design(
            self, np.ascontiguousarray(levels, dtype=np.float64), substeps=4, gradient_step=GRADIENT_STEP if gradient else None
        )

    def cost(self, levels: FloatArray) -> float:
        return self.evaluate(levels)[0]

    def cost_and_gradient(self, levels: FloatArray) -> tuple[float, FloatArray]:
        cost, *_, gradient = self.evaluate(levels, gradient=True)
        assert gradient is not None
        return cost, gradient


def _local_search(problem: _Problem, start: FloatArray, limit: float, iterations: int) -> tuple[FloatArray, float]:
    """Projected BFGS on the box |levels| ≤ ``limit`` (variables on a bound with the gradient
    pushing outwards are held; Armijo backtracking along the projected path), from ``start``
    for at most ``iterations`` iterations. Stops early when the projected gradient is below
    1e-9·(1 + |cost|) or a line search cannot decrease the cost. Returns (levels, cost)."""
    x = np.clip(start, -limit, limit)
    f, g = problem.cost_and_gradient(x)
    n = x.size
    h = np.eye(n)  # inverse-Hessian approximation
    scaled = False
    for _ in range(iterations):
        if f >= INFEASIBLE_COST:
            break
        held = ((x <= -limit) & (g > 0)) | ((x >= limit) & (g < 0))
        projected = np.where(held, 0.0, g)
        if float(np.max(np.abs(projected))) <= 1e-9 * (1.0 + abs(f)):
            break
        direction = np.where(held, 0.0, -_matvec(np.where(held[:, None] | held[None, :], 0.0, h), projected))
        if _dot(projected, direction) >= 0.0:  # not a descent direction: restart from steepest descent
            h, scaled, direction = np.eye(n), False, -projected
        step = 1.0 if scaled else min(1.0, 1.0 / float(np.max(np.abs(direction))))
        for _ in range(40):
            trial = np.clip(x + step * direction, -limit, limit)
            trial_cost = problem.cost(trial)
            if trial_cost <= f + 1e-4 * _dot(g, trial - x):
                break
            step *= 0.5
        else:
            break
        trial_cost, trial_gradient = problem.cost_and_gradient(trial)
        s, y = trial - x, trial_gradient - g
        sy = _dot(s, y)
        if sy > 1e-12 * math.sqrt(_dot(s, s) * _dot(y, y)):
            if not scaled:
                h, scaled = np.eye(n) * (sy / _dot(y, y)), True
            hy = _matvec(h, y)
            rho = 1.0 / sy
            h = h - rho * (s[:, None] * hy[None, :] + hy[:, None] * s[None, :]) + (rho * rho * _dot(y, hy) + rho) * (s[:, None] * s[None, :])
        x, f, g = trial, trial_cost, trial_gradient
    return x, f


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
    candidates: int = 256,
) -> ExperimentDesign:
    """Solve Problem 4.1 for an experiment of ``duration`` seconds on the model ``params``.

    The result depends only on the arguments, not on the CPU or the BLAS library (see the
    module notes).

    Parameters
    ----------
    params : Params
        The model designed on (identification model, smooth friction at eps = 10 s/rad).
    duration : float
        Experiment length [s]; ``duration / (hold·sample_time)`` levels, at least two.
    criterion : {"D", "A"}
        Minimise −log det M (D) or trace M⁻¹ (A).
    hold : int
        Samples each level is held.
    sample_time : float
        [s].
    output_noise_std : array_like, shape (2,)
        Output noise standard deviations [N, rad/s] (R of M).
    force_limit, speed_limit : float
        Fcl ≤ force_limit [N], |ω| ≤ speed_limit [rad/s] (penalised, reported).
    starts : int
        Local searches, from the best ``starts`` screened candidates (and from the warm start).
    seed : int
        Seed of the random candidates.
    warm_start : ExperimentDesign, optional
        A shorter design whose levels (then zeros) are one more start, searched first.
    max_iterations : int
        Iterations of each local search.
    candidates : int
        Random level vectors (uniform in ±Tm_max) screened by their cost to pick the starts.

    Returns
    -------
    ExperimentDesign
    """
    if criterion not in ("D", "A"):
        raise InputError(f"input `criterion` = {criterion!r}; allowed 'D' or 'A'")
    n_levels = int(round(duration / (hold * sample_time)))
    if n_levels < 2:
        raise InputError(f"input `duration` = {duration} s; allowed ≥ {2 * hold * sample_time} s (two holds)")
    if starts < 1 or candidates < starts:
        raise InputError(f"inputs `starts` = {starts}, `candidates` = {candidates}; allowed 1 ≤ starts ≤ candidates")
    noise = as_vector("output_noise_std", output_noise_std)
    if noise.shape != (2,):
        raise InputError(f"input `output_noise_std` has shape {noise.shape}; allowed (2,) [N, rad/s]")
    limit = params.Tm_max
    base, p_bar, p_nom, _ = model_inputs(params, None, None, (0.0, 0.0), eps=10.0)
    problem = _Problem(base, p_bar.tolist(), p_nom, hold, sample_time, noise.tolist(), criterion, force_limit, speed_limit)
    rng = np.random.default_rng(seed)
    screened = [rng.uniform(-limit, limit, n_levels) for _ in range(candidates)]
    costs = [problem.cost(x) for x in screened]
    chosen = [screened[i] for i in sorted(range(candidates), key=lambda i: (costs[i], i))[:starts]]
    if warm_start is not None:
        previous = warm_start.levels[:n_levels]
        chosen.insert(0, np.concatenate([previous, np.zeros(n_levels - previous.size)]))
    best: tuple[FloatArray, float] | None = None
    for start in chosen:
        found = _local_search(problem, start, limit, max_iterations)
        if best is None or found[1] < best[1]:
            best = found
    assert best is not None
    levels = best[0]
    _, value, log_det, force, speed, _ = problem.evaluate(levels)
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
    previous optimum (``starts`` local searches from screened candidates at the first length, the
    warm start and one more at each later one; ``options`` go to :func:`design_experiment`)."""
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
