"""Type stubs for the Rust extension ``embcore._core`` (hand-written; checked by stubtest)."""

from typing import Any, final

import numpy as np
from numpy.typing import NDArray

_F64 = NDArray[np.float64]
#: (first_move, levels, cost, iterations, evaluations, status, force_excess, speed_excess)
_NmpcTuple = tuple[float, list[float], float, int, int, str, float, float]

__all__ = [
    "ClosedLoopRun",
    "Controller",
    "Plant",
    "__version__",
    "brake_torque",
    "check_mpc_settings",
    "check_params",
    "clamp_force",
    "clamp_force_slope",
    "fit_switching_polynomial",
    "ident_ekf",
    "ident_ekf_cost",
    "ident_sensitivities",
    "karnopp_friction",
    "motor_angle",
    "nmpc_controller",
    "nmpc_cost",
    "nmpc_solve",
    "nmpc_solve_batch",
    "ntoc_controller",
    "pi_controller",
    "read_log",
    "simulate_open_loop",
    "smooth_friction",
    "static_friction",
    "switching_curve",
    "time_controller_steps",
    "toc_controller",
    "time_optimal_arc",
]

__version__: str

def check_params(params: Any) -> None: ...
def clamp_force(params: Any, motor_angle: _F64) -> _F64: ...
def clamp_force_slope(params: Any, motor_angle: _F64) -> _F64: ...
def motor_angle(params: Any, clamp_force: _F64) -> _F64: ...
def static_friction(params: Any, motor_angle: _F64) -> _F64: ...
def smooth_friction(
    params: Any, motor_angle: _F64, motor_speed: _F64, eps: float | None = None
) -> _F64: ...
def karnopp_friction(
    params: Any, motor_angle: _F64, motor_speed: _F64, motor_torque: _F64
) -> _F64: ...
def brake_torque(
    clamp_force: _F64,
    disc_angle: _F64,
    amplitudes: _F64,
    phases: _F64,
    mu: float,
    disc_radius: float,
) -> _F64: ...
def simulate_open_loop(
    params: Any,
    torque: _F64,
    dt: float,
    model: str = "full",
    x0: list[float] | None = None,
    friction: str = "karnopp",
    method: str = "euler",
    substeps: int = 1,
    integrator: str = "auto",
) -> dict[str, _F64]: ...

def time_optimal_arc(
    params: Any,
    mode: str,
    start: list[float] | tuple[float, float, float, float],
    duration: float,
    *,
    eps: float,
    step: float,
    speed_limit: float,
    start_time: float = 0.0,
    stop_at_speed_limit: bool = False,
    record_every: int = 0,
) -> tuple[float, list[float], bool, dict[str, _F64] | None]: ...

@final
class Plant:
    def __new__(
        cls,
        params: Any,
        model: str = "full",
        x0: list[float] | None = None,
        friction: str = "karnopp",
        method: str = "euler",
        substeps: int = 1,
        integrator: str = "auto",
    ) -> Plant: ...
    def advance(self, torque_reference: float, dt: float) -> None: ...
    def sample(self, torque_reference: float = 0.0) -> dict[str, float]: ...
    def reset(self) -> None: ...
    @property
    def time(self) -> float: ...
    @property
    def is_stuck(self) -> bool: ...

@final
class Controller:
    def step(
        self,
        clamp_force: float,
        motor_angle: float,
        motor_speed: float,
        reference: float,
        reference_rate: float = 0.0,
        reference_acceleration: float = 0.0,
    ) -> float: ...
    def reset(self) -> None: ...
    def active_layer(self) -> tuple[float, float] | None: ...
    def last_solution(self) -> _NmpcTuple | None: ...

def ntoc_controller(
    params: Any,
    ks: float,
    s_sat: float,
    omega_sat: float,
    kc: float,
    velocity_band: float,
    coefficients: list[float],
    law: str,
    friction_eps: float,
    contact_force: float,
    clearance: float,
    schedule: tuple[float, float, float, float, float] | None = None,
) -> Controller: ...
def pi_controller(
    force_gain: float, speed_kp: float, speed_ki: float, speed_limit: float, torque_limit: float, period: float
) -> Controller: ...
def toc_controller(params: Any, friction_eps: float, contact_force: float, clearance: float) -> Controller: ...
def switching_curve(params: Any, eps: float, final_angle: float, speed_extent: float) -> tuple[_F64, _F64]: ...
def fit_switching_polynomial(params: Any, eps: float, speed_extent: float) -> list[float]: ...
def check_mpc_settings(settings: Any) -> None: ...
def nmpc_controller(params: Any, settings: Any, contact_force: float) -> Controller: ...
def nmpc_solve(
    params: Any,
    settings: Any,
    reference: float,
    motor_speed: float,
    previous_torque: float,
    *,
    clamp_force: float | None = None,
    motor_angle: float | None = None,
    warm_start: list[float] | None = None,
) -> _NmpcTuple: ...
def nmpc_cost(
    params: Any,
    settings: Any,
    reference: float,
    motor_angle: float,
    motor_speed: float,
    previous_torque: float,
    levels: list[float],
) -> float: ...
def nmpc_solve_batch(
    params: Any,
    settings: Any,
    reference: _F64,
    motor_speed: _F64,
    previous_torque: _F64,
    *,
    clamp_force: _F64 | None = None,
    motor_angle: _F64 | None = None,
    warm_start: _F64 | None = None,
    threads: int | None = None,
) -> dict[str, Any]: ...
@final
class ClosedLoopRun:
    def __new__(
        cls,
        params: Any,
        controller: Controller,
        reference: dict[str, object],
        model: str = "full",
        friction: str = "karnopp",
        substeps: int = 1,
        integrator: str = "auto",
        x0: list[float] | None = None,
        control_period: float = 1e-3,
        reference_period: float = 1e-3,
        record_period: float = 1e-3,
        force_noise_std: float = 0.0,
        force_quantum: float = 0.0,
        counts_per_revolution: float | None = None,
        speed_noise_std: float = 0.0,
        seed: int = 0,
        log_path: str | None = None,
        scenario: str = "",
        metadata: dict[str, str] | None = None,
        rows_per_block: int = 500,
        preview_every: int = 10,
        flush_period: float = 1.0,
        channels: list[str] | None = None,
    ) -> ClosedLoopRun: ...
    def advance(self, duration: float, final_row: bool = False) -> dict[str, _F64]: ...
    def finish(self) -> None: ...
    @property
    def time(self) -> float: ...
    @property
    def logged_rows(self) -> int: ...

def read_log(
    path: str, channels: list[str] | None = None, start: float | None = None, end: float | None = None
) -> tuple[dict[str, _F64], str | None, dict[str, str], str | None]: ...
def time_controller_steps(controller: Controller, steps: int) -> float: ...
def ident_sensitivities(
    params: Any,
    p_bar: list[float],
    p_nom: list[float],
    x0: list[float],
    torque: _F64,
    sample_time: float = 1e-3,
    substeps: int = 4,
) -> tuple[_F64, _F64, _F64]: ...
def ident_ekf(
    params: Any,
    p_bar: list[float],
    p_nom: list[float],
    x0: list[float],
    p0: list[list[float]],
    q: float,
    r: list[float],
    torque: _F64,
    measurements_scaled: _F64,
    sample_time: float = 1e-3,
    substeps: int = 4,
    gradient: bool = True,
) -> tuple[_F64, _F64, _F64, _F64, _F64, float, _F64 | None]: ...
def ident_ekf_cost(
    params: Any,
    p_bar: list[float],
    p_nom: list[float],
    x0: list[float],
    p0: list[list[float]],
    q: float,
    r: list[float],
    torque: _F64,
    measurements_scaled: _F64,
    sample_time: float = 1e-3,
    substeps: int = 4,
) -> float: ...
