"""Export embcore's models as Functional Mock-up Units (FMI 3.0 and 2.0 co-simulation).

An FMU is a zip file that every simulation tool of the field loads (Simulink, Dymola,
OpenModelica, CarMaker, Silver, FMPy): :func:`export_fmu` writes the plant, the closed loop, a
controller or a judder compensator alone, running the same Rust code as
:func:`embcore.simulate_open_loop` and :func:`embcore.sim.simulate_closed_loop`;
:func:`simulate_fmu` runs one through FMPy.
"""

from __future__ import annotations

from .export import (
    COMPENSATORS,
    CONTROLLERS,
    KINDS,
    FmuVariable,
    build_compensator,
    build_controller,
    default_rate,
    export_fmu,
    fmu_variables,
)
from .simulate import simulate_fmu

__all__ = [
    "COMPENSATORS",
    "CONTROLLERS",
    "KINDS",
    "FmuVariable",
    "build_compensator",
    "build_controller",
    "default_rate",
    "export_fmu",
    "fmu_variables",
    "simulate_fmu",
]
