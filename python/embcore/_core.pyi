"""Type stubs for the Rust extension ``embcore._core`` (hand-written; checked by stubtest)."""

from typing import Any, final

import numpy as np
from numpy.typing import NDArray

_F64 = NDArray[np.float64]

__all__ = [
    "Plant",
    "__version__",
    "brake_torque",
    "check_params",
    "clamp_force",
    "clamp_force_slope",
    "karnopp_friction",
    "motor_angle",
    "simulate_open_loop",
    "smooth_friction",
    "static_friction",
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
    ) -> Plant: ...
    def advance(self, torque_reference: float, dt: float) -> None: ...
    def sample(self, torque_reference: float = 0.0) -> dict[str, float]: ...
    def reset(self) -> None: ...
    @property
    def time(self) -> float: ...
    @property
    def is_stuck(self) -> bool: ...
