"""The adaptive feed-forward BTV compensator (AFC, Sec. 7.2): error system, decay-rate LMI with
bisection, gain tuning, the sampled loop, and the run-time compensator (Rust).

Compensator (7.2), scheduled by the disc angle θd, wheel speed ω_d and acceleration α_d::

    γ̂' = G·ϖ(θd)·e_b,   Fcl_r = Γ(ω_d, α_d)·Φ(θd)·γ̂ + Fcl_ff,   ŵ = Φ(θd)·γ̂   (7.7)

**Gains.** G is a scalar g or a diagonal with one entry for the offset and one per harmonic
(shared by its cos/sin pair): ``gain = (g_offset, g_1, …, g_n)``. Only pairwise-equal gains keep
Φ·G·ϖ = G·Dewᵀ independent of θd, which the error system below needs (Remark 7.2 allows any
diagonal; unequal gains in a pair make the error dynamics turn with θd).

**Error system (7.11)–(7.12)** with χ = [e_b, ė_b] and w̃ = ŵ − w (docs/modelling/readings.md#brackets-in-the-error-coordinates: (7.3) needs brackets,
B̄u = [0, 2·μ̂·rd·kp]ᵀ, Γ of (6.32))::

    χ' = A·χ + B̄u·Γ(ω_d, α_d)·w̃,     w̃' = S(ω_d)·w̃ + G·Dewᵀ·[1, 0]·χ

A_e does not depend on Tb_r, μ̂ or k̄. It is affine in α_d but contains ω_d² (through Γ), so the
thesis' four (ω_d, α_d) vertices do not bound it; :class:`DecayRateLmi` takes the vertices of the
acceleration range at ``speed_points`` speeds (2: the thesis' vertices; more: a grid).

**Decay-rate LMI (7.14), Procedure 7.1.** max α s.t. P ⪰ I, A_e,iᵀP + P·A_e,i + 2αP ⪯ 0 at every
point. With P normalised (P ⪰ I; a non-strict LMI is otherwise met by P → 0) feasibility is
monotone in α, so bisection finds the largest α: step 1, α_l = 0 (if α = 0 is infeasible the
bound is 0 and ``feasible`` False); step 2, α_u = the smallest decay of any single point
(−max Re λ(A_e,i)), which no common P can beat; step 3 (the thesis' assignments reversed: a
feasible midpoint raises α_l); step 4, stop at α_u − α_l < tolerance. Each test is one SDP (cvxpy,
Clarabel), compiled once with α and G as parameters; a solver's P (status optimal, or optimal
but inaccurate) is accepted only if the LMIs hold to a relative residual of 1e-7 (checked with
numpy). The state is scaled
ė_b → ė_b/√kp before solving (a similarity: α is unchanged) to balance the matrix entries.

**Sampled loop.** At constant ω_d, forward Euler in ŵ coordinates is
ŵ(k+1) = Φ(ω_d·ts)·(ŵ(k) + ts·G·Dewᵀ·e_b(k)) with Φ(ω_d·ts) = e^{S·ts}: the internal model is
exact at any ts, so compensated harmonics are cancelled exactly in steady state. With the exact
ZOH model (6.1) this gives an LTI loop whose sensitivity S(z) at the harmonics predicts the
steady normalised RMSE (:meth:`AfcDesign.predicted_normalised_rmse`).
"""

from __future__ import annotations

import importlib
import math
import time as _time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg  # type: ignore[import-untyped]
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore._arrays import as_float_array
from embcore.errors import EmbcoreError, InputError, ParameterError

from .corner import BrakeCorner, check_order
from .lpv import DEFAULT_WHEEL_SPEED_RANGE, check_positive

__all__ = [
    "DEFAULT_WHEEL_ACCELERATION_RANGE",
    "AfcCompensator",
    "AfcDesign",
    "DecayBound",
    "DecayRateLmi",
    "error_system_matrix",
    "frozen_decay_rate",
    "tune_gain",
]

FloatArray = NDArray[np.float64]

#: Acceleration range of Fig. 7.2: [−5, 0] rad/s².
DEFAULT_WHEEL_ACCELERATION_RANGE = (-5.0, 0.0)
#: The gain grid of Fig. 7.2 (0.25 … 10 in steps of 0.25).
GAIN_CANDIDATES: tuple[float, ...] = tuple(0.25 * k for k in range(1, 41))
#: Relative residual up to which a solver's P is accepted as satisfying (7.14b).
LMI_RESIDUAL = 1e-7


def gain_vector(order: int, gain: float | ArrayLike) -> FloatArray:
    """``gain`` as (g_offset, g_1, …, g_n): a scalar is repeated; entries finite and ≥ 0."""
    n = check_order(order)
    g = as_float_array("gain", gain).reshape(-1)
    if g.size == 1:
        g = np.full(n + 1, float(g[0]))
    if g.size != n + 1:
        raise InputError(f"input `gain` is invalid: has {g.size} elements; give one scalar or order + 1 = {n + 1} values")
    if not np.all(np.isfinite(g)) or np.any(g < 0):
        raise ParameterError(f"parameter `gain` = {g.tolist()} is invalid: allowed finite and ≥ 0 [1/s]")
    return g


def _state_gains(gain: FloatArray) -> FloatArray:
    """The diagonal of G over the 2n + 1 entries of w̃."""
    return np.concatenate([[gain[0]], np.repeat(gain[1:], 2)])


def _range(name: str, values: tuple[float, float], positive: bool) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in values)
    except (TypeError, ValueError):
        raise InputError(f"input `{name}` = {values!r} is invalid: allowed (lowest, highest)") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi and (lo > 0 or not positive)):
        allowed = "0 < lowest ≤ highest, finite" if positive else "lowest ≤ highest, finite"
        raise ParameterError(f"parameter `{name}` = ({lo}, {hi}) is invalid: allowed {allowed}")
    return lo, hi


def error_system_matrix(
    corner: BrakeCorner, order: int, gain: float | ArrayLike, wheel_speed: float, wheel_acceleration: float = 0.0
) -> FloatArray:
    """A_e(ω_d, α_d) of (7.12) on [e_b, ė_b, w̃], shape (2n + 3, 2n + 3)."""
    n = check_order(order)
    g = _state_gains(gain_vector(n, gain))
    w = 2 * n + 1
    bu_bar = np.array([[0.0], [corner.torque_gain * corner.kp]])  # (7.5)
    a = np.zeros((w + 2, w + 2))
    a[:2, :2] = corner.a
    a[:2, 2:] = bu_bar @ corner.gamma(n, wheel_speed, wheel_acceleration)  # B̄u·Γ (7.6)
    a[2:, 0] = g * corner.dew(n)[0]  # G·Dewᵀ·[1, 0]
    a[2:, 2:] = corner.exosystem(n, wheel_speed)
    return a


def frozen_decay_rate(
    corner: BrakeCorner, order: int, gain: float | ArrayLike, wheel_speed: float, wheel_acceleration: float = 0.0
) -> float:
    """−max Re λ(A_e) at frozen (ω_d, α_d) [1/s]: the actual decay of (7.11) at that point."""
    return float(-np.max(np.linalg.eigvals(error_system_matrix(corner, order, gain, wheel_speed, wheel_acceleration)).real))


@dataclass(frozen=True)
class DecayBound:
    """Result of Procedure 7.1.

    Attributes
    ----------
    alpha : float
        Largest α [1/s] for which (7.14b) is feasible (0 when it is infeasible at α = 0).
    feasible : bool
        Whether (7.14b) holds at α = 0 (quadratic stability over the points, (7.13)).
    upper : float
        α_u of step 2: the smallest single-point decay, −max Re λ(A_e,i) [1/s].
    lyapunov : ndarray or None
        P at ``alpha`` (in the unscaled coordinates [e_b, ė_b, w̃]); None if infeasible.
    gain : ndarray
        (g_offset, g_1, …, g_n).
    solves : int
        SDPs solved.
    solve_time : float
        Their total wall time [s].
    """

    alpha: float
    feasible: bool
    upper: float
    lyapunov: FloatArray | None
    gain: FloatArray
    solves: int
    solve_time: float


class DecayRateLmi:
    """The decay-rate LMI (7.14) of an order-n AFC over a (ω_d, α_d) region, solved by bisection.

    Parameters
    ----------
    corner : BrakeCorner
    order : int
        1–3.
    wheel_speed_range : (float, float)
        [rad/s] (default 0.5–10 Hz).
    wheel_acceleration_range : (float, float)
        [rad/s²] (default −5…0).
    speed_points : int
        Speeds at which the acceleration vertices are taken: 2 (the ends: the thesis' four
        vertices) or more (evenly spaced; A_e contains ω_d², so this is the safer reading).
    solver : str, optional
        cvxpy solver (default CLARABEL, else SCS).

    Attributes
    ----------
    points : list of (float, float)
        The (ω_d, α_d) at which A_e enters (7.14b).
    """

    def __init__(
        self,
        corner: BrakeCorner,
        order: int,
        wheel_speed_range: tuple[float, float] = DEFAULT_WHEEL_SPEED_RANGE,
        wheel_acceleration_range: tuple[float, float] = DEFAULT_WHEEL_ACCELERATION_RANGE,
        *,
        speed_points: int = 2,
        solver: str | None = None,
    ) -> None:
        cp: Any = importlib.import_module("cvxpy")  # partially typed: used untyped

        self.corner = corner
        self.order = check_order(order)
        lo, hi = _range("wheel_speed_range", wheel_speed_range, positive=True)
        a_lo, a_hi = _range("wheel_acceleration_range", wheel_acceleration_range, positive=False)
        if isinstance(speed_points, bool) or not isinstance(speed_points, int) or speed_points < 2:
            raise ParameterError(f"parameter `speed_points` = {speed_points!r} is invalid: allowed an integer ≥ 2")
        speeds = np.linspace(lo, hi, speed_points) if hi > lo else np.array([lo])
        accelerations = np.array([a_lo, a_hi]) if a_hi > a_lo else np.array([a_lo])
        self.points = [(float(w), float(a)) for w in speeds for a in accelerations]
        self.wheel_speed_range = (lo, hi)
        self.wheel_acceleration_range = (a_lo, a_hi)
        n = self.order
        d = 2 * n + 3
        # Similarity T = diag(1, 1/√kp, 1, …): x = T·ξ, A' = T·A·T⁻¹, P = Tᵀ·P'·T.
        self._scale = np.ones(d)
        self._scale[1] = 1.0 / math.sqrt(corner.kp)
        t, t_inv = np.diag(self._scale), np.diag(1.0 / self._scale)
        zero_gain = np.zeros(n + 1)
        self._base = [t @ error_system_matrix(corner, n, zero_gain, w, a) @ t_inv for w, a in self.points]
        # A_e = base + Σ_j g_j·E_j: E_j puts the j-th gain's Dewᵀ entries in column 0.
        dew = corner.dew(n)[0]
        self._directions = []
        for j in range(n + 1):
            e = np.zeros((d, d))
            rows = [2] if j == 0 else [2 + 2 * j - 1, 2 + 2 * j]
            for r in rows:
                e[r, 0] = dew[r - 2]
            self._directions.append(t @ e @ t_inv)
        self._p = cp.Variable((d, d), symmetric=True)
        self._alpha = cp.Parameter(nonneg=True)
        self._gain = cp.Parameter(n + 1, nonneg=True)
        constraints = [self._p >> np.eye(d)]
        for base in self._base:
            a = base + sum(self._gain[j] * e for j, e in enumerate(self._directions))
            m = a.T @ self._p + self._p @ a + 2.0 * self._alpha * self._p
            constraints.append(0.5 * (m + m.T) << 0)
        # Pure feasibility: the interior-point solver returns a central P (minimising tr P instead
        # pushes P onto the boundary, where the solver reports "inaccurate" near the optimum α).
        self._problem = cp.Problem(cp.Minimize(0), constraints)
        self._solver = solver if solver is not None else ("CLARABEL" if "CLARABEL" in cp.installed_solvers() else "SCS")

    def vertex_matrices(self, gain: float | ArrayLike) -> list[FloatArray]:
        """A_e at every point, unscaled [e_b, ė_b, w̃]."""
        g = gain_vector(self.order, gain)
        return [error_system_matrix(self.corner, self.order, g, w, a) for w, a in self.points]

    def _scaled(self, g: FloatArray) -> list[FloatArray]:
        return [base + sum(gj * e for gj, e in zip(g, self._directions)) for base in self._base]

    def _feasible(self, g: FloatArray, alpha: float) -> tuple[FloatArray | None, float]:
        """P' (scaled) if (7.14b) holds at α, and the solve time."""
        cp: Any = importlib.import_module("cvxpy")

        self._gain.value = g
        self._alpha.value = alpha
        start = _time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # "inaccurate": the residual check decides
                self._problem.solve(solver=self._solver)
        except cp.error.SolverError:
            return None, _time.perf_counter() - start
        elapsed = _time.perf_counter() - start
        p = self._p.value
        if self._problem.status not in ("optimal", "optimal_inaccurate") or p is None:
            return None, elapsed
        p = 0.5 * (p + p.T)
        scale = float(np.linalg.norm(p, 2))
        for a in self._scaled(g):
            m = a.T @ p + p @ a + 2.0 * alpha * p
            if np.max(np.linalg.eigvalsh(0.5 * (m + m.T))) > LMI_RESIDUAL * scale * max(1.0, float(np.linalg.norm(a, 2))):
                return None, elapsed
        if np.min(np.linalg.eigvalsh(p)) < 1.0 - 1e-6:
            return None, elapsed
        return p, elapsed

    def bound(self, gain: float | ArrayLike, *, tolerance: float = 1e-4) -> DecayBound:
        """The largest decay rate α of (7.14) for ``gain`` by bisection (Procedure 7.1, module docs)."""
        g = gain_vector(self.order, gain)
        tol = check_positive("tolerance", tolerance)
        upper = min(-float(np.max(np.linalg.eigvals(a).real)) for a in self._scaled(g))
        p, total = self._feasible(g, 0.0)
        solves = 1
        if p is None or upper <= 0:
            return DecayBound(0.0, p is not None, upper, self._unscale(p), g, solves, total)
        lo, hi, best = 0.0, upper, p
        while hi - lo >= tol:
            mid = 0.5 * (lo + hi)
            candidate, elapsed = self._feasible(g, mid)
            solves += 1
            total += elapsed
            if candidate is not None:
                lo, best = mid, candidate
            else:
                hi = mid
        return DecayBound(lo, True, upper, self._unscale(best), g, solves, total)

    def _unscale(self, p: FloatArray | None) -> FloatArray | None:
        if p is None:
            return None
        t = np.diag(self._scale)
        return np.asarray(t @ p @ t, dtype=np.float64)

    def sweep(self, gains: ArrayLike, *, tolerance: float = 1e-4) -> list[DecayBound]:
        """:meth:`bound` for each scalar gain g in ``gains`` (Fig. 7.2)."""
        return [self.bound(float(g), tolerance=tolerance) for g in as_float_array("gains", gains).reshape(-1)]


def tune_gain(
    lmi: DecayRateLmi,
    candidates: ArrayLike = GAIN_CANDIDATES,
    *,
    diagonal: bool = False,
    tolerance: float = 1e-4,
) -> DecayBound:
    """The gain that maximises the decay-rate bound of ``lmi``.

    Scalar: the best of ``candidates`` (the grid of Fig. 7.2). Diagonal: from that scalar, a
    pattern search on (g_offset, g_1, …, g_n) in log steps (×/÷ 2, 1.4, 1.19, 1.09) that keeps
    any improvement. Raises :class:`EmbcoreError` if no candidate is feasible (orders 2–3 over
    0.5–10 Hz: docs/modelling/readings.md#orders-2-and-3; narrow the region or choose the gain by the sampled loop).
    """
    bounds = lmi.sweep(candidates, tolerance=tolerance)
    best = max(bounds, key=lambda b: b.alpha)
    if best.alpha <= 0:
        lo, hi = lmi.wheel_speed_range
        raise EmbcoreError(
            f"decay-rate LMI (7.14) for order {lmi.order} over [{lo:.3g}, {hi:.3g}] rad/s is infeasible for every candidate gain"
        )
    if not diagonal:
        return best
    for factor in (2.0, 1.4, 1.19, 1.09):
        improved = True
        while improved:
            improved = False
            for j in range(lmi.order + 1):
                for f in (factor, 1.0 / factor):
                    g = best.gain.copy()
                    g[j] *= f
                    trial = lmi.bound(g, tolerance=tolerance)
                    if trial.alpha > best.alpha + tolerance:
                        best, improved = trial, True
    return best


@dataclass(frozen=True, eq=False)
class AfcDesign:
    """An AFC design: corner, order and gain (g_offset, g_1, …, g_n).

    Attributes
    ----------
    corner : BrakeCorner
    order : int
    gain : ndarray, shape (n + 1,)
    """

    corner: BrakeCorner
    order: int
    gain: FloatArray

    @classmethod
    def with_gain(cls, corner: BrakeCorner, order: int, gain: float | ArrayLike) -> AfcDesign:
        """A design with a chosen scalar or diagonal gain (entries > 0)."""
        n = check_order(order)
        g = gain_vector(n, gain)
        if np.any(g <= 0):
            raise ParameterError(f"parameter `gain` = {g.tolist()} is invalid: allowed > 0 for every entry [1/s]")
        return cls(corner, n, g)

    def error_system(self, wheel_speed: float, wheel_acceleration: float = 0.0) -> FloatArray:
        """A_e (7.12) at (ω_d, α_d)."""
        return error_system_matrix(self.corner, self.order, self.gain, wheel_speed, wheel_acceleration)

    def frozen_decay_rate(self, wheel_speed: float, wheel_acceleration: float = 0.0) -> float:
        """−max Re λ(A_e) at frozen (ω_d, α_d) [1/s]."""
        return frozen_decay_rate(self.corner, self.order, self.gain, wheel_speed, wheel_acceleration)

    def compensator(self, sample_time: float = 4e-3, *, acceleration_bandwidth: float = 10.0) -> AfcCompensator:
        """The run-time compensator (Rust), forward Euler at ``sample_time`` [s]."""
        return AfcCompensator(self, sample_time=sample_time, acceleration_bandwidth=acceleration_bandwidth)

    def _loop_parts(self, wheel_speed: float, sample_time: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """(Φp, Γp) of the exact ZOH model (6.1), R = e^{S·ts}, the Euler input ts·G·Dewᵀ, Γ."""
        ts = check_positive("sample_time", sample_time)
        c, n = self.corner, self.order
        m = scipy.linalg.expm(np.block([[c.a, c.bu], [np.zeros((1, 3))]]) * ts)
        rotation = scipy.linalg.expm(c.exosystem(n, wheel_speed) * ts)
        adapt = ts * (_state_gains(self.gain) * c.dew(n)[0]).reshape(-1, 1)
        return m[:2, :2], m[:2, 2:], rotation, adapt, c.gamma(n, wheel_speed, 0.0)

    def sampled_loop_matrix(self, wheel_speed: float, sample_time: float = 4e-3, *, plant_gain: float = 1.0) -> FloatArray:
        """The sampled closed loop on [x̄, ŵ] at constant ω_d (module docs); ``plant_gain`` scales
        the true output C·x̄ against the design's (μ/μ̂)."""
        phi, gam, rot, adapt, gamma = self._loop_parts(wheel_speed, sample_time)
        cg = check_positive("plant_gain", plant_gain) * self.corner.c
        return np.asarray(np.block([[phi, gam @ gamma], [rot @ adapt @ cg, rot]]), dtype=np.float64)

    def spectral_radius(self, wheel_speed: float, sample_time: float = 4e-3, *, plant_gain: float = 1.0) -> float:
        """max|eig| of :meth:`sampled_loop_matrix`: < 1 stable."""
        return float(np.max(np.abs(np.linalg.eigvals(self.sampled_loop_matrix(wheel_speed, sample_time, plant_gain=plant_gain)))))

    def sensitivity(
        self, frequencies: ArrayLike, wheel_speed: float, sample_time: float = 4e-3, *, plant_gain: float = 1.0
    ) -> NDArray[np.complex128]:
        """S(e^{jΩ·ts}) from a BTV d at the output to the sampled e_b, at ``frequencies`` Ω [rad/s],
        constant ω_d: the loop of :meth:`sampled_loop_matrix` driven by d through the adaptation,
        S = 1 + [g·C, 0]·(zI − A_cl)⁻¹·[0; R·ts·G·Dewᵀ] (= 1/(1 − P·K); finite at the internal
        model's poles, where it vanishes)."""
        f = as_float_array("frequencies", frequencies).reshape(-1)
        _, _, rot, adapt, _ = self._loop_parts(wheel_speed, sample_time)
        a_cl = self.sampled_loop_matrix(wheel_speed, sample_time, plant_gain=plant_gain)
        b = np.vstack([np.zeros((2, 1)), rot @ adapt])
        c = np.hstack([check_positive("plant_gain", plant_gain) * self.corner.c, np.zeros((1, rot.shape[0]))])
        eye = np.eye(a_cl.shape[0])
        out = np.empty(f.size, dtype=np.complex128)
        for i, z in enumerate(np.exp(1j * f * float(sample_time))):
            out[i] = 1.0 + (c @ np.linalg.solve(z * eye - a_cl, b))[0, 0]
        return out

    def predicted_normalised_rmse(
        self, amplitudes: ArrayLike, wheel_speed: float, sample_time: float = 4e-3, *, plant_gain: float = 1.0
    ) -> float:
        """Steady normalised RMSE of the sampled e_b for a fixed BTV at constant ω_d:
        sqrt(Σ_k |S(k·ω_d)|²·a_k² / Σ_k a_k²)."""
        a = as_float_array("amplitudes", amplitudes).reshape(-1)
        w = float(wheel_speed)
        s = self.sensitivity(w * np.arange(1, a.size + 1), w, sample_time, plant_gain=plant_gain)
        return float(np.sqrt(np.sum(np.abs(s) ** 2 * a**2) / np.sum(a**2)))


class AfcCompensator:
    """The AFC (7.2) run in Rust by forward Euler; usable standalone.

    :meth:`step` takes the measured brake torque, its reference, the disc angle and the measured
    wheel speed (α_d from the estimator (6.35)) and returns Fcl_r within [0, Fcl_max]; the
    simulator runs the same code.

    Parameters
    ----------
    design : AfcDesign
    sample_time : float
        ts [s] (the thesis: 4 ms).
    acceleration_bandwidth : float
        λ of (6.35) [rad/s]; λ·ts < 1.
    """

    def __init__(self, design: AfcDesign, *, sample_time: float = 4e-3, acceleration_bandwidth: float = 10.0) -> None:
        self.design = design
        self._rust = _core.AfcCompensator(
            design.corner.rust, design.order, [float(v) for v in design.gain], float(sample_time),
            float(acceleration_bandwidth), design.corner.params.Fcl_max,
        )

    @property
    def order(self) -> int:
        return self._rust.order

    @property
    def active_order(self) -> int:
        """Harmonics running (1..order)."""
        return self._rust.active_order

    def set_active_order(self, active_order: int) -> None:
        """Run the first ``active_order`` harmonics; those switched on start from zero."""
        self._rust.set_active_order(int(active_order))

    @property
    def sample_time(self) -> float:
        return self._rust.sample_time

    @property
    def gain(self) -> FloatArray:
        return np.array(self._rust.gain)

    @property
    def corner(self) -> BrakeCorner:
        return self.design.corner

    def step(self, measured_brake_torque: float, torque_reference: float, disc_angle: float, wheel_speed: float) -> float:
        """Fcl_r [N] for one sample from Tb [N·m], Tb_r [N·m], θd [rad] and ω_d [rad/s]."""
        return self._rust.step(measured_brake_torque, torque_reference, disc_angle, wheel_speed)

    def step_scheduled(self, brake_torque_error: float, disc_angle: float, wheel_speed: float, wheel_acceleration: float) -> float:
        """ū [N] from e_b [N·m] at known θd [rad], ω_d [rad/s], α_d [rad/s²] (no estimator, no limits)."""
        return self._rust.step_scheduled(brake_torque_error, disc_angle, wheel_speed, wheel_acceleration)

    def reset(self) -> None:
        """Zero γ̂ and restart the estimator."""
        self._rust.reset()

    def parameters(self) -> FloatArray:
        """γ̂ = [γ_0, γ_1,1, γ_1,2, …]."""
        return self._rust.parameters()

    def estimate(self, disc_angle: float) -> FloatArray:
        """ŵ = Φ(θd)·γ̂ (7.7)."""
        return self._rust.estimate(disc_angle)

    @property
    def acceleration_estimate(self) -> float:
        return self._rust.acceleration_estimate

    @property
    def saturated_steps(self) -> int:
        return self._rust.saturated_steps

    def time_steps(self, steps: int = 100_000) -> float:
        """Mean cost of one step [ns] (on a copy)."""
        return self._rust.time_steps(int(steps))

    @property
    def rust(self) -> _core.AfcCompensator:
        return self._rust
