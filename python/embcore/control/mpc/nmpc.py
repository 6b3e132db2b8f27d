"""Online nonlinear MPC for clamp-force control (Sec. 5.3, Problem 5.3, eq. 5.42), in Rust
(``rust/control/mpc/nmpc/``).

Problem 5.3: at each sample, with the measured state x(k) = (θ, ω), the held reference Fcl_r and
the previous command Tm(k−1), choose the torque levels u_i = Tm(k+i), i = 1..Hu, |u_i| ≤ Tm_max,
minimising

    W_P·e(k+Hp)² + Σ_{i=1}^{Hp−1} W_Q·e(k+i)² + Σ_{i=1}^{Hu} W_R·ΔTm(k+i)²  (+ state penalty)

with e = (Fcl − Fcl_r)/force_scale, ΔTm(k+i) = u_i − u_{i−1}, u_0 = Tm(k−1), u_i = u_Hu beyond
Hu. The prediction model is the control-oriented model (3.22) with the smooth friction (3.12),
stepped by Euler (3.25) at ``ts`` except the friction's Tv·ω and tanh(eps·ω) factors, which are
taken at the new speed (stable for any eps; plain Euler needs eps < 0.09 s/rad at 30 kN). The
state constraints Fcl ≤ force_limit and |ω| ≤ speed_limit enter as the quadratic penalty
ρ·Σ_i [(max(0, Fcl − F_lim)/force_scale)² + (max(0, |ω| − ω_lim)/(1 rad/s))²], ρ =
``constraint_weight``; the solution reports the largest predicted violations.

Solver: seeds from a grid over the torque box (its best points and its discrete local minima),
the hold and warm-start points and a break-away seed just past the stick band
|Tm − N·Fcl| < Ts, then projected Newton with exact second-order sensitivities from each
(see ``rust/control/mpc/nmpc/solver.rs``).

Force scaling: the thesis gives no unit for the force error; with e in units of 100 N the
thesis' weights reproduce the trends of Fig. 5.25–5.26 (docs/modelling/readings.md#unit-of-the-force-error-in-the-mpc-cost), so ``force_scale = 100``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore import _core
from embcore._arrays import as_float_array
from embcore.errors import InputError
from embcore.params import Params

from ..controllers import ClampForceController

__all__ = [
    "MpcSettings",
    "Nmpc",
    "NmpcBatchSolution",
    "NmpcSolution",
    "nmpc_cost",
    "nmpc_solve",
    "nmpc_solve_batch",
]

FloatArray = NDArray[np.float64]
SolveStatus = Literal["converged", "iteration_limit", "stalled", "failed"]

#: The batched solve's status codes.
STATUS_NAMES: tuple[SolveStatus, ...] = ("converged", "iteration_limit", "stalled", "failed")


# The thesis' settings (Sec. 5.3), written once in the Rust core.
_DEFAULTS = dict(_core.mpc_settings_defaults())


@dataclass(frozen=True)
class MpcSettings:
    """Problem 5.3 and the solver budget; validated by the Rust core on construction.

    Attributes
    ----------
    hp : int
        Prediction horizon Hp [samples], 1–200 (thesis: 10).
    hu : int
        Control horizon Hu [samples], 1–3 and ≤ Hp (thesis: 2).
    ts : float
        Sample time of the prediction model and the controller [s] (4 ms: 250 Hz).
    w_p, w_q, w_r : float
        Terminal, stage and move weights of (5.42) (thesis: 50, 1, 30), ≥ 0.
    force_scale : float
        Force-error unit [N]: e = (Fcl − Fcl_r)/force_scale (≈ 100 N reproduces the thesis'
        trends, docs/modelling/readings.md#unit-of-the-force-error-in-the-mpc-cost).
    force_limit : float
        State constraint Fcl ≤ force_limit [N].
    speed_limit : float
        State constraint |ω| ≤ speed_limit [rad/s].
    friction_eps : float
        tanh slope of the prediction model's friction [s/rad] (the controller's own smoothing).
    constraint_weight : float
        Weight ρ of the quadratic state-constraint penalty [-].
    seed_levels : int
        Levels per torque dimension of the seed grid (2–9).
    local_starts : int
        How many of the seed grid's best points, and of its best discrete local minima, are
        polished by projected Newton besides the warm start, the hold point and the break-away
        seed (1–3).
    max_iterations : int
        Newton iterations per local start (1–500).
    """

    hp: int = int(_DEFAULTS["hp"])
    hu: int = int(_DEFAULTS["hu"])
    ts: float = _DEFAULTS["ts"]
    w_p: float = _DEFAULTS["w_p"]
    w_q: float = _DEFAULTS["w_q"]
    w_r: float = _DEFAULTS["w_r"]
    force_scale: float = _DEFAULTS["force_scale"]
    force_limit: float = _DEFAULTS["force_limit"]
    speed_limit: float = _DEFAULTS["speed_limit"]
    friction_eps: float = _DEFAULTS["friction_eps"]
    constraint_weight: float = _DEFAULTS["constraint_weight"]
    seed_levels: int = int(_DEFAULTS["seed_levels"])
    local_starts: int = int(_DEFAULTS["local_starts"])
    max_iterations: int = int(_DEFAULTS["max_iterations"])

    def __post_init__(self) -> None:
        _core.check_mpc_settings(self)


@dataclass(frozen=True)
class NmpcSolution:
    """One solution of Problem 5.3.

    Attributes
    ----------
    first_move : float
        ΔTm(k+1) = u_1 − Tm(k−1) [N·m].
    torque : ndarray
        Optimal torque levels u_1..u_Hu [N·m].
    cost : float
        Optimal cost (5.42) with the state penalty.
    iterations : int
        Newton iterations over all local starts.
    evaluations : int
        Cost evaluations (seeds, line searches, Newton iterations).
    status : {"converged", "iteration_limit", "stalled", "failed"}
        "failed": the cost at the levels is not finite (never reported as converged).
    force_excess, speed_excess : float
        Largest predicted Fcl − force_limit [N] and |ω| − speed_limit [rad/s] (≤ 0: the state
        constraints are inactive).
    """

    first_move: float
    torque: FloatArray
    cost: float
    iterations: int
    evaluations: int
    status: SolveStatus
    force_excess: float
    speed_excess: float

    @property
    def constraints_active(self) -> bool:
        """Whether the optimal prediction violates a state constraint (penalty active)."""
        return self.force_excess > 0.0 or self.speed_excess > 0.0


def _solution(t: tuple[float, list[float], float, int, int, str, float, float]) -> NmpcSolution:
    status = t[5]
    assert status in STATUS_NAMES
    return NmpcSolution(
        first_move=t[0], torque=np.asarray(t[1], dtype=np.float64), cost=t[2], iterations=t[3],
        evaluations=t[4], status=status,
        force_excess=t[6], speed_excess=t[7],
    )


@dataclass(frozen=True)
class NmpcBatchSolution:
    """Solutions of a batch, one row per state (columns as :class:`NmpcSolution`).

    ``status`` holds codes 0 converged, 1 iteration limit, 2 stalled, 3 failed; ``motor_angle`` the
    states' angles [rad]; ``solve_time`` each solve's wall time [s].
    """

    first_move: FloatArray
    torque: FloatArray
    cost: FloatArray
    iterations: NDArray[np.int64]
    evaluations: NDArray[np.int64]
    status: NDArray[np.uint8]
    force_excess: FloatArray
    speed_excess: FloatArray
    motor_angle: FloatArray
    solve_time: FloatArray = field(repr=False)


def _state_kwargs(clamp_force: float | None, motor_angle: float | None) -> None:
    if (clamp_force is None) == (motor_angle is None):
        raise InputError("give exactly one of `clamp_force` [N] and `motor_angle` [rad]")


def nmpc_solve(
    params: Params,
    settings: MpcSettings,
    reference: float,
    *,
    motor_speed: float,
    previous_torque: float,
    clamp_force: float | None = None,
    motor_angle: float | None = None,
    warm_start: ArrayLike | None = None,
) -> NmpcSolution:
    """Solve Problem 5.3 once.

    Parameters
    ----------
    params : Params
        The prediction model's parameters.
    settings : MpcSettings
    reference : float
        Clamp-force reference Fcl_r [N].
    motor_speed : float
        ω(k) [rad/s].
    previous_torque : float
        Tm(k−1), the command applied over the previous sample [N·m].
    clamp_force, motor_angle : float
        The state's force [N] (mapped through the stiffness inverse, extended above Fcl_max
        along the same cubic) or its motor angle [rad]: exactly one.
    warm_start : array_like, optional
        Hu torque levels to seed the solver with (e.g. the previous solution shifted).

    Returns
    -------
    NmpcSolution
    """
    _state_kwargs(clamp_force, motor_angle)
    warm = None if warm_start is None else [float(x) for x in np.asarray(warm_start, dtype=np.float64).ravel()]
    return _solution(
        _core.nmpc_solve(
            params, settings, float(reference), float(motor_speed), float(previous_torque),
            clamp_force=None if clamp_force is None else float(clamp_force),
            motor_angle=None if motor_angle is None else float(motor_angle),
            warm_start=warm,
        )
    )


def nmpc_cost(
    params: Params,
    settings: MpcSettings,
    reference: float,
    *,
    motor_angle: float,
    motor_speed: float,
    previous_torque: float,
    torque: ArrayLike,
) -> float:
    """The cost (5.42) with the state penalty at the torque levels ``torque`` (length Hu)."""
    levels = [float(x) for x in np.asarray(torque, dtype=np.float64).ravel()]
    return _core.nmpc_cost(
        params, settings, float(reference), float(motor_angle), float(motor_speed), float(previous_torque), levels
    )


def nmpc_solve_batch(
    params: Params,
    settings: MpcSettings,
    reference: ArrayLike,
    *,
    motor_speed: ArrayLike,
    previous_torque: ArrayLike,
    clamp_force: ArrayLike | None = None,
    motor_angle: ArrayLike | None = None,
    warm_start: ArrayLike | None = None,
    threads: int | None = None,
) -> NmpcBatchSolution:
    """Solve independent Problems 5.3 in parallel with the GIL released.

    Arguments as :func:`nmpc_solve`, as equal-length 1-D arrays (``warm_start`` of shape
    (n, Hu)); ``threads`` defaults to all cores. Results do not depend on the thread count.
    """
    if (clamp_force is None) == (motor_angle is None):
        raise InputError("give exactly one of `clamp_force` [N] and `motor_angle` [rad]")
    warm = None if warm_start is None else np.ascontiguousarray(warm_start, dtype=np.float64)
    if warm is not None and warm.ndim != 2:
        raise InputError(f"input `warm_start` has shape {warm.shape}; allowed (n, hu)")
    out = _core.nmpc_solve_batch(
        params, settings,
        np.ascontiguousarray(as_float_array("reference", reference).ravel()),
        np.ascontiguousarray(as_float_array("motor_speed", motor_speed).ravel()),
        np.ascontiguousarray(as_float_array("previous_torque", previous_torque).ravel()),
        clamp_force=None if clamp_force is None else np.ascontiguousarray(as_float_array("clamp_force", clamp_force).ravel()),
        motor_angle=None if motor_angle is None else np.ascontiguousarray(as_float_array("motor_angle", motor_angle).ravel()),
        warm_start=warm,
        threads=threads,
    )
    return NmpcBatchSolution(**out)


class Nmpc(ClampForceController):
    """Online NMPC as a clamp-force controller (the same Rust code the simulator runs).

    Its state is its own previous command Tm(k−1) and the previous solution (the warm start);
    the feedback angle is θ(F) of the measured force above ``contact_force`` and the encoder
    angle below it. Run it at the rate of ``settings.ts`` (``control_rate = 1/ts``, 250 Hz by
    default).

    Parameters
    ----------
    params : Params
        The prediction model's parameters.
    settings : MpcSettings, optional
        Defaults: the thesis' Hp = 10, Hu = 2, W_P = 50, W_Q = 1, W_R = 30, ts = 4 ms.
    contact_force : float
        Below this measured force the encoder angle is the feedback [N].
    """

    def __init__(self, params: Params, settings: MpcSettings | None = None, *, contact_force: float = 50.0) -> None:
        self.params = params
        self.settings = settings if settings is not None else MpcSettings()
        self._controller = _core.nmpc_controller(params, self.settings, contact_force)

    @property
    def control_rate(self) -> float:
        """The rate the controller is designed for, 1/ts [Hz]."""
        return 1.0 / self.settings.ts

    def last_solution(self) -> NmpcSolution | None:
        """The solution behind the last command (None before the first step or after reset)."""
        t = self._controller.last_solution()
        return None if t is None else _solution(t)
