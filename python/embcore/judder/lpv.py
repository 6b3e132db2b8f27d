"""Design and analysis of the LPV BTV compensator (Sec. 6.2): Kx by LQR (6.37), the observer
gain by the LMI (6.38) with cvxpy, and the compensator that runs them in Rust (6.33)–(6.41).

**Controller gain (6.37).** LQR on (A, Bu) with weights Q (on x̄, default I) and R (on ū,
default 1): ``Kx = −R⁻¹·Buᵀ·P`` for ``ū = Kx·x̂`` (6.37) prints it without the minus, docs/modelling/readings.md#sign-of-the-lqr-gain).

**Observer gain (6.38): the LMI we solve.** For the augmented state z = [x̄; w] with
A_aug(ω_d) = blockdiag(A, S(ω_d)), C_aug = [C, Dew], process noise Bw·v₁ and measurement noise
Dw·v₂ (independent unit white noises), the estimation error of the observer with gain L obeys
ė = (A_aug + L·C_aug)·e − Bw·v₁ − L·Dw·v₂. With W = P·L::

    min tr(N)  over  P = Pᵀ ≻ 0, W, N = Nᵀ (2×2)
    s.t.  [[N, [P·Bw, W·Dw]ᵀ], [[P·Bw, W·Dw], P]] ⪰ 0
          A_aug,iᵀ·P + P·A_aug,i + C_augᵀ·Wᵀ + W·C_aug + I ⪯ 0,   i = 1, 2 (ω_d at both ends)

and L = P⁻¹·W. The first constraint is tr(B_eᵀ·P·B_e) ≤ tr(N) with B_e = [Bw, L·Dw]; the second,
with the identity as the weight on the error (the "LᵀL" of (6.38), docs/modelling/readings.md#observer-lmi), makes P bound the
error's observability Gramian at both vertices, so tr(N) bounds the H2 norm from the noises to the
estimation error (E‖x̃‖² in steady state, (6.19)) for every frozen ω_d in the range (A_aug is
affine in ω_d). We read the printed ``P·Bw + W·Dw`` as the two noise channels side by side: a
single shared noise would let L = −Bw/Dw cancel it and make the problem degenerate.

**What sets σ.** With one vertex this is the steady Kalman filter. For a harmonic at Ω = k·ω_d
with process noise ν on w_k,2 and measurement noise Dw, the filter acts on the slowly varying
complex amplitude: a random walk of intensity ν²/2 per quadrature seen through noise of intensity
2·Dw², whose Kalman pole is √((ν²/2)/(2·Dw²)) = ν/(2·Dw). So the harmonic observer modes sit at
−σ ± jΩ with **σ ≈ ν/(2·Dw)** (0.5 s⁻¹ for Bw = Dw = 1), the offset Td, a random walk of intensity
b_d² seen through Dw², at **b_d/Dw** (1 s⁻¹), nearly independent of ω_d; the common P over the
vertices costs little because a constant L ≈ [·, −2σ, 0, …] gives decay σ at every speed. Hence the
tuning trends of Figs. 6.5–6.6: σ falls as Dw grows and rises with ν.

**Bw.** The thesis' nominal Bw = [0, 1, 1, 0, 1, …, 0, 1]ᵀ (x̄ = (0, 1), Td = 1, each harmonic
(0, 1)); Fig. 6.6 varies the harmonic entries as ν: Bw = [0, 1, 1, 0, ν, 0, ν]ᵀ.
"""

from __future__ import annotations

import importlib
import math
import time as _time
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.linalg  # type: ignore[import-untyped]
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore._arrays import as_float_array
from embcore.errors import EmbcoreError, InputError, ParameterError

from .corner import BrakeCorner, check_order

__all__ = [
    "DEFAULT_WHEEL_SPEED_RANGE",
    "LpvCompensator",
    "LpvDesign",
    "ObserverDecay",
    "ObserverNoise",
    "design_lpv",
    "lqr_gain",
    "observer_gain_lmi",
]

FloatArray = NDArray[np.float64]
Method = Literal["euler", "tustin", "tustin-prewarped"]

#: Design range of the wheel speed: 0.5–10 Hz [rad/s] (covers the thesis' 1–10 Hz cases).
DEFAULT_WHEEL_SPEED_RANGE = (2.0 * math.pi * 0.5, 2.0 * math.pi * 10.0)


def check_positive(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(f"parameter `{name}` = {value} is invalid: allowed finite and > 0")
    return v


def _non_negative(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        raise ParameterError(f"parameter `{name}` = {value} is invalid: allowed finite and ≥ 0")
    return v


@dataclass(frozen=True)
class ObserverNoise:
    """Noise shaping of the observer LMI (6.38): Bw and Dw.

    Attributes
    ----------
    motor_speed : float
        Bw entry on x̄₂ (the motor speed) [-].
    offset : float
        Bw entry on Td [-]; sets the offset decay ≈ offset/measurement.
    harmonic : float
        ν, the Bw entry on each harmonic's second state w_k,2 (Fig. 6.6) [-]; sets σ ≈ ν/(2·Dw).
    measurement : float
        Dw (Fig. 6.5) [-].
    """

    motor_speed: float = 1.0
    offset: float = 1.0
    harmonic: float = 1.0
    measurement: float = 1.0

    def __post_init__(self) -> None:
        _non_negative("noise.motor_speed", self.motor_speed)
        _non_negative("noise.offset", self.offset)
        check_positive("noise.harmonic", self.harmonic)
        check_positive("noise.measurement", self.measurement)

    def bw(self, order: int) -> FloatArray:
        """Bw = [0, motor_speed, offset, 0, ν, …, 0, ν]ᵀ, shape (2n+3, 1)."""
        n = check_order(order)
        b = np.zeros((2 * n + 3, 1))
        b[1, 0] = self.motor_speed
        b[2, 0] = self.offset
        b[4::2, 0] = self.harmonic
        return b


def lqr_gain(corner: BrakeCorner, q: float | ArrayLike = 1.0, r: float = 1.0) -> FloatArray:
    """Kx = −R⁻¹·Buᵀ·P (6.37) for ū = Kx·x̂, P from the CARE; ``q`` a scalar (·I) or 2×2."""
    qm = np.asarray(q, dtype=float)
    if qm.ndim == 0:
        qm = float(check_positive("q", float(qm))) * np.eye(2)
    if qm.shape != (2, 2) or not np.all(np.isfinite(qm)):
        raise InputError(f"input `q` is invalid: shape {qm.shape}; allowed a positive scalar or a finite 2×2 matrix")
    if np.min(np.linalg.eigvalsh(0.5 * (qm + qm.T))) < 0:
        raise InputError("input `q` is invalid: must be positive semi-definite")
    rv = check_positive("r", r)
    p = scipy.linalg.solve_continuous_are(corner.a, corner.bu, qm, np.array([[rv]]))
    return np.asarray(-(corner.bu.T @ p) / rv, dtype=np.float64).reshape(2)


@dataclass(frozen=True)
class LmiSolution:
    """The observer LMI's result: L, the bound tr(N), solver status and time [s]."""

    observer_gain: FloatArray
    bound: float
    status: str
    solve_time: float
    solver: str


def observer_gain_lmi(
    corner: BrakeCorner,
    order: int,
    wheel_speed_range: tuple[float, float] = DEFAULT_WHEEL_SPEED_RANGE,
    noise: ObserverNoise | None = None,
    *,
    solver: str | None = None,
) -> LmiSolution:
    """Solve the observer LMI (6.38) (module docs) over the two speed vertices with cvxpy.

    Parameters
    ----------
    corner : BrakeCorner
    order : int
        1–3.
    wheel_speed_range : (float, float)
        (lowest, highest) wheel speed [rad/s], 0 < lowest ≤ highest.
    noise : ObserverNoise, optional
        Bw, Dw (default all 1).
    solver : str, optional
        A cvxpy solver name; default CLARABEL, else SCS.

    Raises
    ------
    EmbcoreError
        If the solver reports the LMI infeasible or fails.
    """
    cp: Any = importlib.import_module("cvxpy")  # partially typed: used untyped

    n = check_order(order)
    lo, hi = _speed_range(wheel_speed_range)
    nz = noise if noise is not None else ObserverNoise()
    d = 2 * n + 3
    bw = nz.bw(n)
    dw = nz.measurement
    _, c_aug = corner.augmented(n, lo)
    p = cp.Variable((d, d), symmetric=True)
    w = cp.Variable((d, 1))
    big_n = cp.Variable((2, 2), symmetric=True)
    be = cp.hstack([p @ bw, dw * w])
    constraints = [p >> 1e-8 * np.eye(d), cp.bmat([[big_n, be.T], [be, p]]) >> 0]
    for speed in (lo, hi):
        a_aug, _ = corner.augmented(n, speed)
        m = a_aug.T @ p + p @ a_aug + c_aug.T @ w.T + w @ c_aug + np.eye(d)
        constraints.append(0.5 * (m + m.T) << 0)
    problem = cp.Problem(cp.Minimize(cp.trace(big_n)), constraints)
    name = solver if solver is not None else ("CLARABEL" if "CLARABEL" in cp.installed_solvers() else "SCS")
    start = _time.perf_counter()
    try:
        problem.solve(solver=name)
    except cp.error.SolverError as exc:
        raise EmbcoreError(f"observer LMI (6.38): solver {name} failed: {exc}") from None
    elapsed = _time.perf_counter() - start
    if problem.status not in ("optimal", "optimal_inaccurate") or p.value is None or w.value is None:
        raise EmbcoreError(
            f"observer LMI (6.38) for order {n} over [{lo:.3g}, {hi:.3g}] rad/s: status {problem.status}"
        )
    gain = np.linalg.solve(p.value, w.value).reshape(d)
    return LmiSolution(gain, float(problem.value), str(problem.status), elapsed, name)


def _speed_range(wheel_speed_range: tuple[float, float]) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in wheel_speed_range)
    except (TypeError, ValueError):
        raise InputError(f"input `wheel_speed_range` = {wheel_speed_range!r} is invalid: allowed (lowest, highest) [rad/s]") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
        raise ParameterError(
            f"parameter `wheel_speed_range` = ({lo}, {hi}) is invalid: allowed 0 < lowest ≤ highest, finite [rad/s]"
        )
    return lo, hi


@dataclass(frozen=True)
class ObserverDecay:
    """Decay rates σ = −Re(λ) of the observer modes at one wheel speed [s⁻¹].

    ``harmonics[k-1]``: the pair near ±j·k·ω_d; ``offset``: the real mode of Td;
    ``plant``: the two modes of x̄ (fast); ``eigenvalues``: all of A_aug + L·C_aug.
    """

    harmonics: tuple[float, ...]
    offset: float
    plant: tuple[float, float]
    eigenvalues: NDArray[np.complex128]


@dataclass(frozen=True, eq=False)
class LpvDesign:
    """A designed LPV compensator: corner, order, Kx (6.37) and L (6.38).

    Attributes
    ----------
    corner : BrakeCorner
    order : int
    kx : ndarray, shape (2,)
    observer_gain : ndarray, shape (2n+3,)
        L = [Lx; Lw].
    wheel_speed_range : (float, float)
        LMI vertices [rad/s].
    q, r : float or ndarray
        LQR weights.
    noise : ObserverNoise
    lmi : LmiSolution
    """

    corner: BrakeCorner
    order: int
    kx: FloatArray
    observer_gain: FloatArray
    wheel_speed_range: tuple[float, float]
    q: float | FloatArray
    r: float
    noise: ObserverNoise
    lmi: LmiSolution

    def observer_matrix(self, wheel_speed: float) -> FloatArray:
        """A_aug(ω_d) + L·C_aug: the estimation-error dynamics."""
        a, c = self.corner.augmented(self.order, wheel_speed)
        return a + self.observer_gain.reshape(-1, 1) @ c

    def compensator_matrices(self, wheel_speed: float, wheel_acceleration: float = 0.0) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(Ac, Bc, Cc) of (6.33) in numpy (independent of the Rust run-time code)."""
        c = self.corner
        n = self.order
        lx = self.observer_gain[:2].reshape(2, 1)
        lw = self.observer_gain[2:].reshape(-1, 1)
        kx = self.kx.reshape(1, 2)
        dew = c.dew(n)
        feed = c.gamma(n, wheel_speed, wheel_acceleration) - kx @ c.pi(n, wheel_speed)
        top = np.hstack([c.a + lx @ c.c + c.bu @ kx, lx @ dew + c.bu @ feed])
        bottom = np.hstack([lw @ c.c, c.exosystem(n, wheel_speed) + lw @ dew])
        return np.vstack([top, bottom]), -self.observer_gain.reshape(-1, 1), np.hstack([kx, feed])

    def closed_loop_matrix(self, wheel_speed: float, wheel_acceleration: float = 0.0) -> FloatArray:
        """A_cl of (6.18) on [x̄, x̂, ŵ] (the exosystem left out)."""
        ac, bc, cc = self.compensator_matrices(wheel_speed, wheel_acceleration)
        c = self.corner
        return np.block([[c.a, c.bu @ cc], [bc @ c.c, ac]])

    def decay_rates(self, wheel_speed: float) -> ObserverDecay:
        """σ of the observer modes from the closed-loop eigenvalues at ω_d (α_d = 0).

        By separation, eig(A_cl) = eig(A + Bu·Kx) ∪ eig(A_aug + L·C_aug); the harmonic modes are
        the pairs nearest ±j·k·ω_d, the offset mode the slowest real one.
        """
        w = float(wheel_speed)
        closed = np.linalg.eigvals(self.closed_loop_matrix(w))
        regulator = np.linalg.eigvals(self.corner.a + self.corner.bu @ self.kx.reshape(1, 2))
        # Remove the regulator's two modes, leaving the observer's.
        remaining = list(closed)
        for lam in regulator:
            i = int(np.argmin([abs(x - lam) for x in remaining]))
            remaining.pop(i)
        observer = np.array(remaining)
        harmonics = []
        for k in range(1, self.order + 1):
            upper = observer[observer.imag > 0]
            i = int(np.argmin(np.abs(upper.imag - k * w)))
            harmonics.append(float(-upper[i].real))
        real = observer[np.abs(observer.imag) < 1e-6 * max(1.0, w)]
        rates = np.sort(-real.real)
        offset = float(rates[0]) if rates.size else float("nan")
        plant = (float(rates[-2]), float(rates[-1])) if rates.size >= 3 else (float("nan"), float("nan"))
        return ObserverDecay(tuple(harmonics), offset, plant, observer)

    def compensator(
        self,
        method: Method = "tustin",
        sample_time: float = 1e-3,
        *,
        acceleration_bandwidth: float = 10.0,
    ) -> LpvCompensator:
        """The run-time compensator (Rust) with this design."""
        return LpvCompensator(self, method=method, sample_time=sample_time, acceleration_bandwidth=acceleration_bandwidth)

    def sampled_closed_loop(
        self, wheel_speed: float, sample_time: float, method: Method = "tustin", *, plant_gain: float = 1.0
    ) -> FloatArray:
        """The sampled closed loop: (6.1) discretised exactly (ZOH at ``sample_time``) under the
        discrete compensator (6.40)/(6.41) at fixed ω_d (α_d = 0), on [x̄, x_d].

        ``plant_gain`` scales the true output C·x̄ against the design's: μ/μ̂ for a friction
        mismatch (1/0.9 in the acceptance scenarios; 1: the design model).
        """
        ts = check_positive("sample_time", sample_time)
        g = check_positive("plant_gain", plant_gain)
        comp = self.compensator(method, ts, acceleration_bandwidth=min(10.0, 0.5 / ts))
        ad, bd, cd, dd = comp.discrete_matrices(wheel_speed, 0.0)
        c = self.corner
        m = scipy.linalg.expm(np.block([[c.a, c.bu], [np.zeros((1, 3))]]) * ts)
        phi, gam = m[:2, :2], m[:2, 2:]
        cg = g * c.c
        return np.asarray(np.block([[phi + gam * dd @ cg, gam @ cd], [bd @ cg, ad]]), dtype=np.float64)

    def spectral_radius(self, wheel_speed: float, sample_time: float, method: Method = "tustin", *, plant_gain: float = 1.0) -> float:
        """max|eig| of :meth:`sampled_closed_loop`: < 1 stable."""
        m = self.sampled_closed_loop(wheel_speed, sample_time, method, plant_gain=plant_gain)
        return float(np.max(np.abs(np.linalg.eigvals(m))))

    def sensitivity(
        self,
        frequencies: ArrayLike,
        wheel_speed: float,
        sample_time: float | None = None,
        method: Method = "tustin",
        *,
        plant_gain: float = 1.0,
    ) -> NDArray[np.complex128]:
        """S = 1/(1 − P·K) from a BTV at the output to e_b, at ``frequencies`` [rad/s], fixed ω_d.

        P is (6.1) from ū to C·x̄ and K the compensator from e_b to ū: continuous (6.33) when
        ``sample_time`` is None, else the exact ZOH plant with the discrete compensator at
        z = e^{jΩ·ts}. |S(k·ω_d)| is what remains of harmonic k in steady state. ``plant_gain``:
        as :meth:`sampled_closed_loop`.
        """
        f = as_float_array("frequencies", frequencies).reshape(-1)
        g = check_positive("plant_gain", plant_gain)
        c = self.corner
        if sample_time is None:
            ac, bc, cc = self.compensator_matrices(wheel_speed)
            a, bu, cp, d_k = c.a, c.bu, c.c, 0.0
            points = 1j * f
        else:
            ts = check_positive("sample_time", sample_time)
            comp = self.compensator(method, ts, acceleration_bandwidth=min(10.0, 0.5 / ts))
            ac, bc, cc, d_k = comp.discrete_matrices(wheel_speed, 0.0)
            m = scipy.linalg.expm(np.block([[c.a, c.bu], [np.zeros((1, 3))]]) * ts)
            a, bu, cp = m[:2, :2], m[:2, 2:], c.c
            points = np.exp(1j * f * ts)
        out = np.empty(f.size, dtype=np.complex128)
        for i, z in enumerate(points):
            plant = (cp @ np.linalg.solve(z * np.eye(2) - a, bu))[0, 0]
            gain = (cc @ np.linalg.solve(z * np.eye(ac.shape[0]) - ac, bc))[0, 0] + d_k
            out[i] = 1.0 / (1.0 - g * plant * gain)
        return out

    def predicted_normalised_rmse(
        self,
        amplitudes: ArrayLike,
        wheel_speed: float,
        sample_time: float | None = None,
        method: Method = "tustin",
        *,
        plant_gain: float = 1.0,
    ) -> float:
        """Steady normalised RMSE for a fixed-amplitude BTV at constant ω_d from :meth:`sensitivity`:
        sqrt(Σ_k |S(k·ω_d)|²·a_k² / Σ_k a_k²)."""
        a = as_float_array("amplitudes", amplitudes).reshape(-1)
        w = float(wheel_speed)
        s = self.sensitivity(w * np.arange(1, a.size + 1), w, sample_time, method, plant_gain=plant_gain)
        return float(np.sqrt(np.sum(np.abs(s) ** 2 * a**2) / np.sum(a**2)))


def design_lpv(
    corner: BrakeCorner,
    order: int,
    *,
    wheel_speed_range: tuple[float, float] = DEFAULT_WHEEL_SPEED_RANGE,
    q: float | ArrayLike = 1.0,
    r: float = 1.0,
    noise: ObserverNoise | None = None,
    solver: str | None = None,
) -> LpvDesign:
    """Design the LPV compensator: Kx by LQR (6.37), L by the LMI (6.38) (module docs).

    Parameters
    ----------
    corner : BrakeCorner
    order : int
        Harmonics compensated, 1–3.
    wheel_speed_range : (float, float)
        LMI vertices [rad/s] (default 0.5–10 Hz).
    q, r : float or array_like
        LQR weights on x̄ (scalar·I or 2×2) and ū; defaults Q = I, R = 1.
    noise : ObserverNoise, optional
        Bw, Dw (default 1).
    solver : str, optional
        cvxpy solver (default CLARABEL, else SCS).
    """
    n = check_order(order)
    kx = lqr_gain(corner, q, r)
    lmi = observer_gain_lmi(corner, n, wheel_speed_range, noise, solver=solver)
    qv: float | FloatArray = float(np.asarray(q)) if np.ndim(q) == 0 else as_float_array("q", q)
    return LpvDesign(corner, n, kx, lmi.observer_gain, _speed_range(wheel_speed_range), qv, float(r), noise or ObserverNoise(), lmi)


class LpvCompensator:
    """The LPV compensator (6.33) run in Rust, discretised every step from (ω_d, α̂_d).

    Usable standalone: :meth:`step` takes the measured brake torque, its reference and the
    measured wheel speed and returns the clamp-force reference; the simulator runs the same code.

    Parameters
    ----------
    design : LpvDesign
    method : {"tustin", "euler", "tustin-prewarped"}
        Tustin (6.41), forward Euler (6.40), or Tustin with each harmonic's scheduling speed
        prewarped (beyond the thesis: (6.41) maps jΩ to 2·atan(Ω·ts/2)/ts, so its internal model sits
        slightly below k·ω_d; prewarping puts it exactly on e^{±jkω_d·ts}).
    sample_time : float
        ts [s].
    acceleration_bandwidth : float
        λ of the estimator (6.35), double pole at −λ [rad/s]; λ·ts < 1.
    """

    def __init__(
        self, design: LpvDesign, *, method: Method = "tustin", sample_time: float = 1e-3, acceleration_bandwidth: float = 10.0
    ) -> None:
        self.design = design
        fcl_max = design.corner.params.Fcl_max
        self._rust = _core.LpvCompensator(
            design.corner.rust, design.order, [float(v) for v in design.kx], [float(v) for v in design.observer_gain],
            method, float(sample_time), float(acceleration_bandwidth), fcl_max,
        )

    @property
    def order(self) -> int:
        return self._rust.order

    @property
    def method(self) -> str:
        return self._rust.method

    @property
    def sample_time(self) -> float:
        return self._rust.sample_time

    @property
    def corner(self) -> BrakeCorner:
        return self.design.corner

    def step(self, measured_brake_torque: float, torque_reference: float, wheel_speed: float) -> float:
        """Fcl_r [N] (within [0, Fcl_max]) for one sample.

        Parameters
        ----------
        measured_brake_torque : float
            Tb from the torque sensor [N·m].
        torque_reference : float
            Tb_r [N·m].
        wheel_speed : float
            Measured ω_d [rad/s]; α_d comes from the estimator (6.35).
        """
        return self._rust.step(measured_brake_torque, torque_reference, wheel_speed)

    def step_scheduled(self, brake_torque_error: float, wheel_speed: float, wheel_acceleration: float) -> float:
        """ū [N] from e_b [N·m] for a known ω_d [rad/s] and α_d [rad/s²] (no estimator, no limits)."""
        return self._rust.step_scheduled(brake_torque_error, wheel_speed, wheel_acceleration)

    def reset(self) -> None:
        """Zero the compensator and restart the estimator."""
        self._rust.reset()

    def estimate(self) -> FloatArray:
        """[x̂, ŵ] = [x̄₁, x̄₂, T̂d, ŵ_1,1, ŵ_1,2, …] at the last step."""
        return self._rust.estimate()

    @property
    def acceleration_estimate(self) -> float:
        """α̂_d used at the last step [rad/s²]."""
        return self._rust.acceleration_estimate

    def continuous_matrices(self, wheel_speed: float, wheel_acceleration: float = 0.0) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(Ac, Bc, Cc) of (6.33) as the Rust core builds them."""
        return self._rust.continuous_matrices(wheel_speed, wheel_acceleration)

    def discrete_matrices(self, wheel_speed: float, wheel_acceleration: float = 0.0) -> tuple[FloatArray, FloatArray, FloatArray, float]:
        """(Ad, Bd, Cd, Dd) of (6.40)/(6.41) at (ω_d, α_d)."""
        return self._rust.discrete_matrices(wheel_speed, wheel_acceleration)

    def time_steps(self, steps: int = 100_000) -> float:
        """Mean cost of one step [ns] (on a copy)."""
        return self._rust.time_steps(int(steps))

    @property
    def rust(self) -> _core.LpvCompensator:
        """The Rust compensator (the simulator runs a copy)."""
        return self._rust
