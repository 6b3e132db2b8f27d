"""Clamp-force control (Ch. 5): controllers, tuning, switching curves, set-point references, and
the closed-loop simulation (run by :mod:`embcore.sim`).

Model predictive control (the online NMPC, the explicit-MPC table with its axes, layouts, files
and C export, and the table controller) is the sub-room :mod:`embcore.control.mpc`.
"""

from __future__ import annotations

from .controllers import (
    CascadedPi,
    ClampForceController,
    Ntoc,
    NtocGains,
    PiGains,
    ScheduledLayer,
    TimeOptimalFeedback,
    friction_eps_for,
)
from .mpc import (
    ExplicitMpc,
    MpcSettings,
    Nmpc,
    NmpcBatchSolution,
    NmpcLaw,
    NmpcSolution,
    build_nmpc_table,
    build_table,
    error_layout,
    nmpc_cost,
    nmpc_solve,
    nmpc_solve_batch,
    nmpc_table_hash,
    thesis_layout,
)
from .reference import Piecewise, Ramp, Reference, Samples, Sine, Step, Triangle
from .time_optimal import AngleRamp, PontryaginCheck, TimeOptimalResult, time_optimal
from .switching import SwitchingCurveFit, exact_switching_curve, fit_switching_curve
from .tuning import lqr_gains, ntoc_gains_from_lqr, tune_baseline_pi

# The closed loop runs on the loop engine (embcore.sim); exported here too, where users look for it.
from embcore.sim import ClosedLoopResult, Sensors, simulate_closed_loop, start_run  # noqa: E402

__all__ = [
    "AngleRamp",
    "CascadedPi",
    "ClampForceController",
    "ClosedLoopResult",
    "ExplicitMpc",
    "MpcSettings",
    "Nmpc",
    "NmpcBatchSolution",
    "NmpcLaw",
    "NmpcSolution",
    "Ntoc",
    "NtocGains",
    "PiGains",
    "Piecewise",
    "Ramp",
    "Reference",
    "Samples",
    "ScheduledLayer",
    "Sensors",
    "Sine",
    "Step",
    "SwitchingCurveFit",
    "PontryaginCheck",
    "TimeOptimalFeedback",
    "TimeOptimalResult",
    "Triangle",
    "build_nmpc_table",
    "build_table",
    "error_layout",
    "exact_switching_curve",
    "fit_switching_curve",
    "friction_eps_for",
    "lqr_gains",
    "nmpc_cost",
    "nmpc_table_hash",
    "nmpc_solve",
    "nmpc_solve_batch",
    "ntoc_gains_from_lqr",
    "simulate_closed_loop",
    "start_run",
    "thesis_layout",
    "time_optimal",
    "tune_baseline_pi",
]
