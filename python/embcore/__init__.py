"""embcore: simulation, identification and control of automotive electromechanical brakes.

A Rust-accelerated implementation of C. F. Lee, *Brake force control and judder compensation
of an automotive electromechanical brake* (PhD thesis, University of Melbourne, 2013).
"""

from __future__ import annotations

from embcore import _core, control, judder
from embcore.errors import (
    EmbcoreError,
    InputError,
    IntegrationError,
    LogError,
    OutOfRangeError,
    ParameterError,
)
from embcore.model import (
    brake_torque,
    clamp_force,
    clamp_force_slope,
    karnopp_friction,
    motor_angle,
    smooth_friction,
    static_friction,
)
from embcore.friction import Friction
from embcore.io import read_log
from embcore.params import Params
from embcore.plant import OpenLoopResult, Plant, simulate_open_loop
from embcore.stiffness import Stiffness

__version__: str = _core.__version__
#: The commit this build of embcore was made from (``-dirty`` if its tracked files differed).
__git_hash__: str = _core.__git_hash__

__all__ = [
    "EmbcoreError",
    "Friction",
    "InputError",
    "IntegrationError",
    "LogError",
    "OpenLoopResult",
    "OutOfRangeError",
    "ParameterError",
    "Params",
    "Plant",
    "Stiffness",
    "brake_torque",
    "clamp_force",
    "clamp_force_slope",
    "control",
    "judder",
    "karnopp_friction",
    "motor_angle",
    "read_log",
    "simulate_open_loop",
    "smooth_friction",
    "static_friction",
]
